# limit_windows: 1000 is in its range, but the windows were not in the refine's work cap: with
# 10000 evaluations per solve such a plan would run for hours. The rows count now.
robot: ../../../examples/robots/zhao2022_aerom.urdf
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
trajectory: {formulation: general, degree: 12}
refine: {limit_windows: 1000, max_evaluations: 10000}
