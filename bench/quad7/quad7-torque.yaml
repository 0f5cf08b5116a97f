# quad7.urdf asked for quad7-ee's end-effector position with 1 mN m torque limits on every joint
# (no collision rows): out of reach within them. Every start ends in a long closest approach,
# 1700-3700 evaluations at about 4 ms each (the torque rows): 35 s on 2 threads, "not reached
# within the limits" (docs/refine.md, "Solver": the rounds' budget). Not among bench_plan.py's rows
# for that reason.
# `build/apps/aerom plan bench/quad7/quad7-torque.yaml --out out/quad7-torque`
name: quad7-torque
robot: quad7.urdf
mode: free
q0_deg: [0, 20, -10, 30, 10, 0, -20]
T_s: 6
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: initial
end_effector:
  frame: tool0
  target: {position_m: [0.25, 0.1, -0.6]}
  constrain: position
limits:
  q_deg: robot
  qdot_max_deg_s: 60
  qddot_max_deg_s2: 60
  torque_max_Nm: 0.001
trajectory:
  formulation: general
  degree: 9
cost:
  gamma1: 1
  gamma2: 0
search:
  threads: 2
