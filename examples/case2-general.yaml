# Case 2 in the general formulation (degree 12): P0 = P1 = P2 = q0 and P10 = P11 = P12 = qf
# pinned, P3..P9 free (42 variables), so the path shape can trade joint deviation for base disturbance.
# Otherwise the inputs of paper case 2. (Gamma_1 + Gamma_2, Gamma_1 the base
# pose deviation from its initial pose.)
name: case2-general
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
