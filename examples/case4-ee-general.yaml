# Case 4 in the general formulation (degree 10): the interior control points and q(T) are the
# decision (30 variables), so the path can keep the base disturbance (Gamma_1) low while the end
# effector meets the pose target exactly; otherwise case4-ee. From case 2's q0
# (end effector at [0.908, -0.188, -1.105] m), the target [1.05, 0.20, -0.90] m, rpy [165, -15, 50]
# deg is 0.48 m away, near the fixed-base pose of case 2's q^f ([1.057, 0.186, -0.876] m, rpy
# [166.8, -15.2, 51.8] deg), so the fixed-base arm reaches it. The base drifts and turns while the
# arm moves: the naive baseline (fixed-base inverse kinematics of the target as q^f) misses it;
# the planner meets it exactly at t_f with the base pose from the integration.
name: case4-ee-general
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: initial
end_effector:
  frame: tool0
  target: {position_m: [1.05, 0.20, -0.90], rpy_deg: [165, -15, 50]}
  constrain: pose
limits:
  q_deg: robot
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
trajectory:
  formulation: general
  degree: 10
  search_half_width_deg: 30
cost:
  gamma1: 1
  gamma2: 0                     # the base disturbance alone, with the target met exactly
  M1: paper
  M2: paper
  norm: paper
search:
  algorithm: hpso
  particles: 30
  k_max: 50
  seed: 1
  threads: 2
refine:
  candidates: 1
  late_starts: 1
  random_starts: 0
