# Paper case 3 (Section 5.2.3): free-floating base starting at rpy (-5, 5, -5) deg, asked to end at
# the zero pose; cost Gamma_1 + Gamma_2 (the paper writes "Gamma_1 + Gamma_1"), Gamma_1 measured
# from the desired pose. Paper formulation: the curve is fixed by dq = 0, so the final base pose is
# whatever momentum conservation gives; it is reported, not constrained.
name: case3
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [-10, 30, 40, 60, 30, 75]
qf_deg: [10, 20, 50, 75, 45, 90]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [-5, 5, -5]}
  desired: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: desired
limits:
  q_deg: robot
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
trajectory:
  formulation: paper
  search_half_width_deg: 30
cost:
  gamma1: 1
  gamma2: 1
  M1: paper
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
  w_base_angle: 0               # not reachable in this formulation (see above)
  w_base_position: 0
search:
  algorithm: hpso
  particles: 30
  iterations: 300
  k_max: 100
  seed: 1
  threads: 2
