# A finite end-effector penalty weight of 1e308 is a valid input: the search fitnesses near the
# largest double once overflowed the convergence log's mean ("convergence.csv: column mean is not
# finite"). It plans like case4-ee (the refine meets the target exactly, whatever the weight).
robot: ../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
T_s: 20
end_effector:
  target: {position_m: [1.05, 0.2, -0.9], rpy_deg: [165, -15, 50]}
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
trajectory: {formulation: paper, search_half_width_deg: 30}
constraints: {w_ee_position: 1e308}
search: {particles: 6, iterations: 3, threads: 1}
