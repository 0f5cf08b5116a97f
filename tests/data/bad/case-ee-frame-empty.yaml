# An empty end-effector frame was taken as the robot's tip (tool0) without a word.
robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
T_s: 20
end_effector:
  frame: ''
  target: {position_m: [1.05, 0.2, -0.9], rpy_deg: [165, -15, 50]}
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
