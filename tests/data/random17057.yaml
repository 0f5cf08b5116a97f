# bench/random_cases.py case 17057 (--start 17000): a generated 6-joint arm on a 1.5 kg body, the
# base fixed under gravity, T = 8 s at degree 8. No curve of the degree keeps the velocity and
# acceleration limits of joints 2 and 4 (the case warns, with the factors), and Gamma_1 of a fixed
# base is 0 for every motion.
name: random17057
robot: random17057.urdf
mode: fixed
q0_deg: [23.898, 12.795, -30.245, 7.169, -33.545, -24.536]
qf_deg: [17.527, -18.246, -13.938, 37.19, -48.693, -12.417]
T_s: 8
gravity_m_s2: [0, 0, -9.80665]
limits:
  q_deg: robot
  qdot_max_deg_s: 40
  qddot_max_deg_s2: 2
  torque_max_Nm: 20.0
trajectory: {formulation: general, degree: 8}
cost: {gamma1: 1, gamma2: 0}
search: {seed: 17057, threads: 2}
