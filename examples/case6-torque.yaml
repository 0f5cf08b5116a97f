# Case 2 in the general formulation with motor torque limits: case2-general (degree 12, the
# disturbance Gamma_1 alone) with |tau_i(t)| <= 0.3 N m on every joint, below the peaks of
# case2-general's plan on joints 1 and 2. The torques are the free-floating inverse dynamics of the
# motion (docs/dynamics.md); the refine holds each limit at the torque's extremum in every time
# window. The README compares the two plans: what the limit costs in Gamma_1.
name: case6-torque
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: initial
limits:
  q_deg: robot
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
  torque_max_Nm: 0.3             # every motor; case2-general's plan peaks at 0.45, 0.59, 0.39, 0.10, 0.16, 0.002 N m
trajectory:
  formulation: general
  degree: 12
  search_half_width_deg: 30
cost:
  gamma1: 1
  gamma2: 0                     # the disturbance alone: the point of this case is the base
  M1: paper                     # [E3 O3; O3 E3/sin(pi/360)]: 1 on position (m), 114.59 on attitude (rad)
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
search:
  algorithm: hpso
  particles: 30
  k_max: 100
  seed: 1
  threads: 2
refine:
  candidates: 1                 # two starts, one per core of a 2-core machine: the search best and
  late_starts: 0                # the straight line (with late_starts: 1 the late start ends within
  random_starts: 0              # 0.01 % of the same Gamma here)
