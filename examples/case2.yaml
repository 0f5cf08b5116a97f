# Paper case 2 (Section 5.2.2): free-floating base, cost Gamma_1 + Gamma_2 with Gamma_1 the base
# pose deviation from its initial pose. Paper formulation.
name: case2
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: initial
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
  M1: paper                     # [E3 O3; O3 E3/sin(pi/360)]: 1 on position (m), 114.59 on attitude (rad)
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
search:
  algorithm: hpso
  particles: 30
  iterations: 300
  k_max: 100
  seed: 1
  threads: 2
