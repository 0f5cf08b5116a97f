# A case on a robot aerom was not tuned on (quad7.urdf: 3 kg quadrotor, 7 joints, one continuous):
# reach an end-effector position in 6 s within speed, acceleration and 0.5 N m torque limits,
# keeping 1 cm from a box near the target and between the robot's own bodies, with the least base
# disturbance. `build/apps/aerom plan bench/quad7/quad7-ee.yaml --out out/quad7-ee`; docs/refine.md
# ("Solver") gives what it measured.
name: quad7-ee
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
  torque_max_Nm: 0.5
trajectory:
  formulation: general
  degree: 9
cost:
  gamma1: 1
  gamma2: 0
constraints:
  collision:
    margin_m: 0.01
obstacles:
  - name: crate
    box: {size_m: [0.1, 0.1, 0.1], position_m: [0.15, 0.05, -0.55], rpy_deg: [0, 0, 30]}
search:
  threads: 2
