robot: ../one_joint.urdf
mode: free
q0_deg: [0]
qf_deg: [60]
T_s: 4
limits: {qdot_max_deg_s: 45, qddot_max_deg_s2: 45}
search: {particles: 6, iterations: 5, threads: 2}
constraints:
  collision: {margin_m: 0.01}
