# Case 3 re-orientation (rpy (-5, 5, -5) deg to zero) with the slow limits of the other cases,
# 10 deg/s and 5 deg/s^2, degree 12: expected out of reach. The refine tries to meet the final
# attitude exactly; when every start stalls it minimizes the attitude error within the exact
# limits and reports the closest approach ("not reached within the limits").
name: case3-slow
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [-10, 30, 40, 60, 30, 75]
qf_deg: [10, 20, 50, 75, 45, 90]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [-5, 5, -5]}
  desired: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: desired
  constrain_attitude: true
limits:
  q_deg: robot
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
trajectory:
  formulation: general
  degree: 12
  search_half_width_deg: 90
cost:
  gamma1: 1
  gamma2: 1
  M1: paper
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
  w_base_angle: 100             # per degree of final attitude error
  w_base_position: 0            # not reachable: reported
search:
  algorithm: hpso
  particles: 30
  k_max: 100
  seed: 1
  threads: 2
refine:
  candidates: 1                 # two starts, one per core: the search best and the straight line
  late_starts: 0
  random_starts: 0
