# pagmo-sga's sbx crossover pairs parents: 7 particles ended in pagmo's raw exception.
robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
search: {algorithm: pagmo-sga, particles: 7}
