# An end-effector target of 1e308 m ended in "refine: the NLP functions ... are not finite",
# naming no file or field: beyond 3 R (the reach bound) from the base no motion reaches.
robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
T_s: 20
end_effector:
  target: {position_m: [1e308, 0, 0], rpy_deg: [165, -15, 50]}
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
