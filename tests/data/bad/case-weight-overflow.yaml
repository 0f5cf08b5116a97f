# Every number is finite, but a cost weight of 1e308 overflows the cost: the plan used to end in
# "refine: candidate 'search #1' has a non-finite objective or constraint", naming neither the file
# nor the field.
robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
trajectory: {formulation: paper, search_half_width_deg: 30}
cost: {gamma1: 1e308, gamma2: 1}
search: {particles: 6, iterations: 3, threads: 1}
