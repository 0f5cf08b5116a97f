# Case 2 with the final base attitude driven back to the initial one (a closed loop in attitude):
# general formulation, degree 12, the case 2 limits (10 deg/s, 5 deg/s^2). The refine constrains
# log(R_0^T R(T)) = 0 exactly and minimizes Gamma_1 (the disturbance on the way) under it; the
# peak disturbance on the way is reported. The base position is fixed by the system CoM, so it is
# reported, not constrained.
name: case2-zero
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  desired: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: initial
  constrain_attitude: true
limits:
  q_deg: robot
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
trajectory:
  formulation: general
  degree: 12
  search_half_width_deg: 30
cost:
  gamma1: 1
  gamma2: 0.01
  M1: paper
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
  w_base_angle: 100
  w_base_position: 0
search:
  algorithm: hpso
  particles: 30
  k_max: 100
  seed: 1
  threads: 2
refine:
  candidates: 1
  late_starts: 1
  random_starts: 0
