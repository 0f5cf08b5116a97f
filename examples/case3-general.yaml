# Case 3 in the general formulation (degree 8): the joints end exactly at q_f (pinned), and the
# refine step constrains the final base attitude to the desired zero attitude (SLSQP, exact). The final base position is decided by momentum conservation (the system CoM is
# fixed), so it is reported, not constrained.
name: case3-general
robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [-10, 30, 40, 60, 30, 75]
qf_deg: [10, 20, 50, 75, 45, 90]
T_s: 20
base:
  initial: {position_m: [0, 0, 0], rpy_deg: [-5, 5, -5]}
  desired: {position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}
  reference: desired
  constrain_attitude: true
limits:                         # re-orienting the base needs large interior swings: faster joints
  q_deg: robot                  # than the other cases (still within common servo ratings)
  qdot_max_deg_s: 30
  qddot_max_deg_s2: 20
trajectory:
  formulation: general
  degree: 8
  search_half_width_deg: 90
cost:
  gamma1: 1
  gamma2: 1
  M1: paper
  M2: paper
  norm: paper
constraints:
  scheme: penalty
  w_dq: 100
  w_base_angle: 100             # per degree of final attitude error
  w_base_position: 0            # not reachable: reported
search:
  algorithm: hpso
  particles: 30
  k_max: 100
  seed: 1
  threads: 2
refine:
  candidates: 1                 # three starts on a 2-core machine: the search best, the straight
  late_starts: 1                # line and one late start (with 2 late and 2 random starts more
  random_starts: 0              # the same Gamma, 2144.02, at about twice the refine time)
