# quad7.urdf asked for a pose out of its reach (0.83 m beyond it at best) within narrowed joint
# ranges: the plan ends "not reached within the limits" with its closest approach, and the naive
# baseline (a second plan, docs/case-files.md) costs more than the case's own plan here.
# `build/apps/aerom plan bench/quad7/quad7-far.yaml --out out/quad7-far`
name: quad7-far
robot: quad7.urdf
mode: free
q0_deg: [0, 20, -10, 30, 10, 0, -20]
T_s: 5
end_effector:
  target: {position_m: [0.9, 0.4, -0.3], rpy_deg: [180, 0, 45]}
  constrain: pose
limits:
  q_deg: {min: [-90, -90, -90, -90, -90, -720, -90], max: [90, 90, 90, 90, 90, 720, 90]}
  qdot_max_deg_s: 60
  qddot_max_deg_s2: 60
trajectory:
  formulation: general
  degree: 8
search:
  threads: 2
