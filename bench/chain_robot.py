"""Generated revolute chains for the plan benchmark (bench/bench_plan.py): an 80 kg UAV base
carrying n revolute links, and a case file that moves every joint.

The chain is deterministic in n (no random numbers): link i (1-based) has mass 0.3-2 kg
(0.3 + 1.7 frac(0.618 i)), length 1.5 m / n (a reach of 1.5 m whatever n), a solid-rod inertia
of radius 0.03 m about its CoM, and a joint axis cycling z, y, x in its own frame; the chain
hangs 0.30 m below the base CoM. Joint limits +-170 deg, 0.5 rad/s in the URDF. The case is
case2-general's (T = 20 s, qdot <= 10 deg/s, qddot <= 5 deg/s^2, general formulation, Gamma_1 in
the paper norm, w_dq 100, HPSO with its coefficients) with q0_i = 10 sin(i) deg and
qf_i = q0_i + 20 cos(1.7 i) deg, so every joint moves by up to 20 deg.

Units: metres, kilograms, radians in the URDF; degrees in the case file where the field says so.
"""
import math

BASE_MASS_KG = 80.0
BASE_INERTIA = (44.0, 43.0, 26.0)  # kg m^2, the example robot's principal moments
REACH_M = 1.5
ROD_RADIUS_M = 0.03
AXES = ("0 0 1", "0 1 0", "1 0 0")


def link_mass(i):
    """Mass of link i (1-based), kg, in [0.3, 2]."""
    return 0.3 + 1.7 * math.modf(0.618 * i)[0]


def chain_urdf(n):
    """The URDF text of an n-link chain (n >= 1)."""
    if n < 1:
        raise ValueError(f"chain_urdf: n must be >= 1, got {n}")
    length = REACH_M / n
    bx, by, bz = BASE_INERTIA
    out = [
        '<?xml version="1.0"?>',
        f'<robot name="chain{n}">',
        '  <link name="base_link">',
        '    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="%g"/>' % BASE_MASS_KG,
        f'      <inertia ixx="{bx}" ixy="0" ixz="0" iyy="{by}" iyz="0" izz="{bz}"/></inertial>',
        '  </link>',
    ]
    parent = "base_link"
    for i in range(1, n + 1):
        m = link_mass(i)
        across = m * (3 * ROD_RADIUS_M**2 + length**2) / 12
        along = m * ROD_RADIUS_M**2 / 2
        offset = -0.30 if i == 1 else -length
        out += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/><child link="link{i}"/>',
            f'    <origin xyz="0 0 {offset!r}" rpy="0 0 0"/>',
            f'    <axis xyz="{AXES[(i - 1) % 3]}"/>',
            '    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="50" velocity="0.5"/>',
            '  </joint>',
            f'  <link name="link{i}">',
            f'    <inertial><origin xyz="0 0 {-length / 2!r}" rpy="0 0 0"/><mass value="{m!r}"/>',
            f'      <inertia ixx="{across!r}" ixy="0" ixz="0" iyy="{across!r}" iyz="0" izz="{along!r}"/></inertial>',
            '  </link>',
        ]
        parent = f"link{i}"
    out += [
        '  <joint name="tool_joint" type="fixed">',
        f'    <parent link="{parent}"/><child link="tool0"/>',
        f'    <origin xyz="0 0 {-length!r}" rpy="0 0 0"/>',
        '  </joint>',
        '  <link name="tool0"/>',
        '</robot>',
    ]
    return "\n".join(out) + "\n"


def chain_case(n, robot_path, degree=12, threads=2):
    """The case YAML text for the n-link chain whose URDF is at robot_path."""
    q0 = [10 * math.sin(i) for i in range(1, n + 1)]
    qf = [a + 20 * math.cos(1.7 * i) for i, a in zip(range(1, n + 1), q0)]
    fmt = lambda v: "[" + ", ".join(f"{x:.6f}" for x in v) + "]"
    return f"""name: chain{n}-degree{degree}
robot: {robot_path}
mode: free
q0_deg: {fmt(q0)}
qf_deg: {fmt(qf)}
T_s: 20
base:
  initial: {{position_m: [0, 0, 0], rpy_deg: [0, 0, 0]}}
  reference: initial
limits:
  q_deg: robot
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
trajectory:
  formulation: general
  degree: {degree}
  search_half_width_deg: 30
cost: {{gamma1: 1, gamma2: 0, M1: paper, M2: paper, norm: paper}}
constraints: {{scheme: penalty, w_dq: 100}}
search: {{algorithm: hpso, particles: 30, iterations: 300, k_max: 100, seed: 1, threads: {threads}}}
refine: {{candidates: 1, late_starts: 0, random_starts: 0, threads: {threads}}}
"""
