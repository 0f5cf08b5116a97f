# The least AEROM (tests/data/one_joint.urdf): one joint swung 60 deg in 4 s, with a torque limit.
# python/test_figures.py draws its figures (one panel per joint figure). It has no base section: the
# base starts at the origin, level, and is its own reference (plot_case.py read inputs.base, which a
# case without one lacked).
name: one-joint
robot: one_joint.urdf
mode: free
q0_deg: [0]
qf_deg: [60]
T_s: 4
limits: {q_deg: robot, qdot_max_deg_s: 45, qddot_max_deg_s2: 45, torque_max_Nm: [0.5]}
trajectory: {formulation: general, degree: 8, search_half_width_deg: 30}
search: {particles: 10, seed: 1, threads: 2}
refine: {candidates: 1, late_starts: 1, random_starts: 1}
