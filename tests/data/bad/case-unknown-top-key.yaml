# Found by fuzz_case_file (LeakSanitizer): an unknown top-level key used to throw from a destructor
# after the result existed, leaking it. Now the error alone.
name: case1
robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: fixed
q0_deg: [0, 30, 30, 20, 50, 30]
qf_deg: [10, 0, 60, 10, 30, 20]
T_s: 20
limits:
  q_deg: robot                  # +-170 deg
  qdot_max_deg_s: 10            # the paper gives none: our defaults (docs/case-files.md)
  qddot_max_deg_s2: 5
trajectory:
  formulation: paper
  search_half_width_deg: 30     # search box around q_f
c(ost:
  gamma1: 0
  gamma2: 1
  M2: paper                     # 1/sin(pi/360) E6
  norm: paper                   # ||M x||
constraints:
  scheme: penalty
  w_dq: 100                     # per degree of ||dq||
search:                         # the paper's HPSO settings
  algorithm: hpso
  particles: 30
  iterations: 300
  w0: 0.9
  wf: 0.1
  c10: 2.0
  c1f: 0.1
  c20: 0.1
  c2f: 2.0
  pc: 0.75
  pm: 0.15
  k_max: 100
  seed: 1
  threads: 2
