robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
T_s: 20
end_effector:
  target: {position_m: [1, 0, -1]}
  constrain: pose
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
