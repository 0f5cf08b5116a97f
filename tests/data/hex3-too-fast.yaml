# hex3's joint 1 turns 40 deg in 4.6 s within 10 deg/s and 20 deg/s^2: a rest-to-rest motion can
# (4.5 s at least), no degree-8 curve can (leastLimitScales). Used by Planning.WithEveryStartOver...
# (tests/test_planning.cpp) and python/test_python.py.
name: hex3-too-fast
robot: hex3.urdf
mode: free
q0_deg: [0, 10, 0]
qf_deg: [40, -20, 30]
T_s: 4.6
limits: {q_deg: robot, qdot_max_deg_s: 10, qddot_max_deg_s2: 20}
trajectory: {formulation: general, degree: 8}
