# Case 5: case2-general's motion with a collision constraint (docs/collision.md). A post (a sphere
# of 6 cm radius) stands where the straight-line motion carries the gripper through it, and every
# pair of the robot's bodies that are not neighbours (the UAV body, rotor arms and discs, the arm
# links, the gripper) and every body with the post keeps at least 2 cm apart over the whole motion,
# at the distance's exact minima in the refine (collision.hpp). summary.json's `collision` gives
# the plan's smallest distance and the straight line's, both checked at 1 ms.
name: case5-collision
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
  formulation: general
  degree: 12
  search_half_width_deg: 30
cost:
  gamma1: 1
  gamma2: 0
  M1: paper
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
  collision:
    margin_m: 0.02
obstacles:
  - name: post
    sphere: {radius_m: 0.06, position_m: [0.97, -0.044, -1.015]}
search:
  algorithm: hpso
  particles: 30
  k_max: 100
  seed: 1
  threads: 2
refine:
  candidates: 1
  late_starts: 0
  random_starts: 0
