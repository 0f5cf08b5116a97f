"""Random robots and cases aerom does not ship, planned by `aerom plan`, and what became of them.

Each case k (seeded by k alone) has its own generated URDF: a UAV body of 1.5-80 kg with an offset,
rotated inertial frame and a collision box, and a serial arm of 2-8 joints (10-16 with --big),
each about a coordinate axis or a random unit vector, with a random origin, 15 % of them
continuous, links of 0.05-2 kg (scaled with the body) with rotated inertias. Then one case of a kind:

  plain      q0 -> q^f, random limits (general or paper formulation)
  attitude   a final base attitude to reach, the one a seeded waypoint path of the arm ends at
  ee         an end-effector pose target, the pose the arm's own motion ends at (free base)
  eepos      the same target as a position
  torque     random torque limits
  gravity    a fixed base under gravity with torque limits (some below the arm's weight at rest)
  obstacle   a sphere where the straight line's middle configuration puts the end effector

For the made targets (attitude, ee, eepos) the velocity and acceleration limits are set 1.2 times
above the peaks of the motion that made them, and every joint stays in its range: a motion within
the limits reaches the target (in the general formulation at degree 10 or 12, in which that
motion can be written), so any verdict but "reached" is a failure. The targets are written
with all 17 digits (a target rounded to 1e-5 is one no motion reaches exactly). Every case is
planned once by `aerom plan CASE --out DIR --quiet` under a timeout. A case refused with an error
naming its file (an obstacle the start configuration touches) is counted as refused; any other
error (the solver's), a crash, a timeout, a made target not reached, or a plan within the limits of
a case the parser said no motion keeps within them (its certificates: docs/case-files.md) is a
failure, and the script exits 1 if there is any.

Usage: /usr/bin/python3 bench/random_cases.py [--count 60] [--start 0] [--kinds plain,ee,...]
       [--big] [--timeout 300] [--work DIR] [--aerom build/apps/aerom]
Environment: AEROM_PYTHON_DIR (default build/python) picks the module that makes the targets.
Units: radians in the URDF, degrees in the case files where the field says so, metres, kilograms.
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))

import numpy as np  # noqa: E402

import aerom  # noqa: E402

KINDS = ("plain", "attitude", "ee", "eepos", "torque", "gravity", "obstacle")
MADE = ("attitude", "ee", "eepos")  # targets a motion within the limits reaches


def box_inertia(mass, size):
    """Principal moments (kg m^2) of a solid box of the three edges `size` (m)."""
    a, b, c = size
    return (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)


def triple(rng, scale):
    return " ".join(f"{rng.uniform(-scale, scale):.6g}" for _ in range(3))


def random_robot(rng, name, big):
    """URDF text and the joint types of a random AEROM."""
    n = rng.randint(10, 16) if big else rng.randint(2, 8)
    body_mass = rng.choice([1.5, 3.0, 8.0, 20.0, 80.0])
    ib = box_inertia(body_mass, [rng.uniform(0.3, 1.0) * rng.uniform(0.2, 1.0) for _ in range(3)])
    out = ['<?xml version="1.0"?>', f'<robot name="{name}">', '  <link name="body">',
           f'    <inertial><origin xyz="{triple(rng, 0.05)}" rpy="{triple(rng, 0.5)}"/><mass value="{body_mass}"/>',
           f'      <inertia ixx="{ib[0]:.6g}" ixy="0" ixz="0" iyy="{ib[1]:.6g}" iyz="0" izz="{ib[2]:.6g}"/></inertial>',
           '    <collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision>', '  </link>']
    link_length = rng.uniform(0.4, 1.5) / n
    parent, kinds = "body", []
    for i in range(1, n + 1):
        mass = rng.uniform(0.05, 2.0) * math.sqrt(body_mass / 20)
        inertia = box_inertia(mass, [rng.uniform(0.3, 1.0) * link_length for _ in range(3)])
        if rng.random() < 0.5:
            axis = rng.choice(["1 0 0", "0 1 0", "0 0 1", "0 0 -1"])
        else:
            v = np.array([rng.gauss(0, 1) for _ in range(3)])
            axis = " ".join(f"{x:.6g}" for x in v / np.linalg.norm(v))
        kinds.append("continuous" if rng.random() < 0.15 else "revolute")
        half_range = math.radians(rng.uniform(60, 180))
        origin = f"{rng.uniform(-0.05, 0.05):.4g} {rng.uniform(-0.05, 0.05):.4g} {-link_length if i > 1 else -0.15:.4g}"
        rpy = triple(rng, 0.6) if rng.random() < 0.5 else "0 0 0"
        limit = ('<limit effort="20" velocity="1.0"/>' if kinds[-1] == "continuous" else
                 f'<limit lower="{-half_range:.6g}" upper="{half_range:.6g}" effort="20" velocity="1.0"/>')
        out += [f'  <joint name="j{i}" type="{kinds[-1]}"><parent link="{parent}"/><child link="l{i}"/>',
                f'    <origin xyz="{origin}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>',
                f'  <link name="l{i}"><inertial><origin xyz="0 0 {-link_length / 2:.4g}" rpy="{triple(rng, 0.3)}"/>'
                f'<mass value="{mass:.5g}"/>',
                f'    <inertia ixx="{inertia[0]:.6g}" ixy="0" ixz="0" iyy="{inertia[1]:.6g}" iyz="0" '
                f'izz="{inertia[2]:.6g}"/></inertial></link>']
        parent = f"l{i}"
    out += [f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/><child link="tool"/>'
            f'<origin xyz="0 0 {-link_length / 2:.4g}"/></joint>', '  <link name="tool"/>', '</robot>']
    return "\n".join(out) + "\n", kinds


def rpy_deg(R):
    """Roll, pitch, yaw (deg) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    return [math.degrees(math.atan2(R[2, 1], R[2, 2])), math.degrees(pitch), math.degrees(math.atan2(R[1, 0], R[0, 0]))]


def rotation(qw, qx, qy, qz):
    return np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
                     [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
                     [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)]])


def peaks_deg(P, T):
    """Peak |qdot| (deg/s) and |qddot| (deg/s^2) of the Bezier curve with control points P (rad)."""
    u = np.linspace(0, 1, 2001)

    def value(Q):
        d = Q.shape[1] - 1
        return Q @ np.array([math.comb(d, k) * u**k * (1 - u) ** (d - k) for k in range(d + 1)])

    D1 = (P.shape[1] - 1) * np.diff(P, axis=1)
    D2 = (D1.shape[1] - 1) * np.diff(D1, axis=1)
    return math.degrees(np.abs(value(D1)).max() / T), math.degrees(np.abs(value(D2)).max() / T**2)


def making_path(rng, q0, qf, paper):
    """The motion a made target comes from (rad): the quintic, or a degree-10 curve via a waypoint."""
    if paper:
        return np.array([q0] * 3 + [qf] * 3).T
    w = np.clip((q0 + qf) / 2 + np.radians([rng.uniform(-20, 20) for _ in q0]), -1.0, 1.0)
    return np.array([q0] * 3 + [w] * 5 + [qf] * 3).T


def end_pose(robot, P, T):
    """Base rotation and end-effector pose (inertial) at T of the free-floating motion P, by CVODE."""
    _, pose, _ = aerom.simulate(robot, P, float(T), integrator="cvode-adams", rtol=1e-13, atol=1e-15,
                                samples=[float(T)])
    qw, qx, qy, qz, px, py, pz = np.array(pose)[-1]
    Rb = rotation(qw, qx, qy, qz)
    _, Te = robot.forward_kinematics(P[:, -1])
    Te = np.array(Te)
    return Rb, np.array([px, py, pz]) + Rb @ Te[:3, 3], Rb @ Te[:3, :3]


def random_case(rng, k, urdf_path, kinds, kind):
    """Case-file text of case k of the given kind."""
    robot = aerom.Robot(urdf_path)
    n = len(kinds)
    q0 = [round(rng.uniform(-40, 40), 3) for _ in range(n)]
    qf = [round(max(-55, min(55, x + rng.uniform(-35, 35))), 3) for x in q0]
    T = rng.choice([4, 8, 12, 20, 30])
    vmax, amax = rng.choice([5, 10, 20, 40]), rng.choice([2, 5, 10, 20])
    paper = kind in ("plain", "ee") and rng.random() < 0.35
    free = kind != "gravity" and (kind in MADE or rng.random() < 0.75)
    lines = [f"name: random{k}", f"robot: {os.path.basename(urdf_path)}", f"mode: {'free' if free else 'fixed'}",
             f"q0_deg: {json.dumps(q0)}"]
    extra = []
    if kind in MADE:
        q0r, qfr = np.radians(q0), np.radians(qf)
        P = making_path(rng, q0r, qfr, paper)  # paper: an "ee" case only
        v, a = peaks_deg(P, T)
        vmax, amax = max(vmax, 1.2 * v), max(amax, 1.2 * a)
        Rb, pe, Re = end_pose(robot, P, T)
        if kind == "attitude":
            lines.append(f"qf_deg: {json.dumps(qf)}")
            extra.append("base:\n  desired: {position_m: [0, 0, 0], rpy_deg: %s}\n  constrain_attitude: true"
                         % json.dumps(rpy_deg(Rb)))
        else:
            target = f"position_m: {json.dumps(pe.tolist())}"
            if kind == "ee":
                target += f", rpy_deg: {json.dumps(rpy_deg(Re))}"
            extra.append(f"end_effector:\n  frame: tool\n  target: {{{target}}}\n"
                         f"  constrain: {'pose' if kind == 'ee' else 'position'}\n  naive_baseline: false")
    else:
        lines.append(f"qf_deg: {json.dumps(qf)}")
    lines.append(f"T_s: {T}")
    if kind == "gravity":
        lines.append("gravity_m_s2: [0, 0, -9.80665]")
    lines += extra
    limits = f"limits:\n  q_deg: robot\n  qdot_max_deg_s: {vmax!r}\n  qddot_max_deg_s2: {amax!r}"
    if kind == "torque":
        limits += f"\n  torque_max_Nm: {rng.choice([0.05, 0.2, 1.0])}"
    if kind == "gravity":
        limits += f"\n  torque_max_Nm: {rng.choice([2.0, 5.0, 20.0])}"
    lines.append(limits)
    if paper:
        lines.append("trajectory: {formulation: paper}")
    else:
        # A made target's path is of degree 10: a degree it can be written in (elevation is exact).
        degree = rng.choice([10, 12]) if kind in MADE else rng.choice([6, 8, 10, 12])
        lines.append(f"trajectory: {{formulation: general, degree: {degree}}}")
    lines.append(f"cost: {{gamma1: 1, gamma2: {1 if paper else rng.choice([0, 1])}}}")
    if kind == "obstacle":
        _, Te = robot.forward_kinematics(np.radians((np.array(q0) + np.array(qf)) / 2))
        lines.append("constraints: {collision: {margin_m: 0.01}}")
        lines.append(f"obstacles:\n  - sphere: {{radius_m: 0.04, position_m: {json.dumps(np.array(Te)[:3, 3].tolist())}}}")
    lines.append(f"search: {{seed: {k}, threads: 2}}")
    return "\n".join(lines) + "\n"


def outcome(rc, elapsed, timeout, case, out_dir, stderr):
    """(class, verdict): ok | refused (the case, with an error naming its file: an obstacle at q0)
    | error (any other error, such as the solver's) | crash | timeout | contradicted (a plan within
    limits the case said no motion keeps), and the refine's verdict."""
    last = (stderr.strip().splitlines() or [""])[-1]
    if elapsed >= timeout:
        return "timeout", ""
    if rc == 1 and last.startswith(f"aerom: error: {case}: "):
        return "refused", last
    if rc == 1 and last.startswith("aerom: error:"):
        return "error", last
    if rc != 0:
        return "crash", f"exit {rc}: {last}"
    summary = json.load(open(os.path.join(out_dir, "summary.json")))
    verdict = summary["refine"]["verdict"] if summary.get("refine") else "unrefined"
    # A case whose certificates say no motion keeps its limits (T against the rest-to-rest time or
    # Eq. 20's quintic, the degree's linear programs, torques at rest: refine.limits_certificate,
    # and a warning of the case for each), whose plan keeps them all the same, contradicts them.
    certificate = summary["refine"]["limits_certificate"] if summary.get("refine") else {"unattainable": False}
    if certificate["unattainable"] and summary["limits"]["respected"]:
        return "contradicted", " / ".join(summary["case_warnings"]) or "refine.limits_certificate: unattainable"
    return "ok", verdict


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=60)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--big", action="store_true", help="10-16 joints instead of 2-8")
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--work", default=None, help="folder for the robots, cases and plans (default: a temporary one)")
    ap.add_argument("--aerom", default=os.path.join(ROOT, "build", "apps", "aerom"))
    ap.add_argument("--variables", choices=["control_points", "smooth"],
                    help="refine.variables of the general-formulation cases (default: aerom's); the same "
                         "robots and cases either way, to compare the two")
    args = ap.parse_args()
    kinds = args.kinds.split(",")
    for kind in kinds:
        if kind not in KINDS:
            ap.error(f"--kinds: unknown kind '{kind}' (one of {', '.join(KINDS)})")
    if args.count < 1:
        ap.error("--count: must be >= 1")
    work = args.work or tempfile.mkdtemp(prefix="aerom-random-")
    rows, failures = [], []
    for k in range(args.start, args.start + args.count):
        rng = random.Random(k)
        kind = kinds[k % len(kinds)]
        folder = os.path.join(work, f"case{k}")
        os.makedirs(folder, exist_ok=True)
        urdf_text, joint_kinds = random_robot(rng, f"random{k}", args.big)
        urdf = os.path.join(folder, "robot.urdf")
        with open(urdf, "w") as f:
            f.write(urdf_text)
        case = os.path.join(folder, "case.yaml")
        text = random_case(rng, k, urdf, joint_kinds, kind)
        if args.variables and "formulation: general" in text:
            text += f"refine: {{variables: {args.variables}}}\n"
        with open(case, "w") as f:
            f.write(text)
        out_dir = os.path.join(folder, "plan")
        t0 = time.monotonic()
        try:
            p = subprocess.run([args.aerom, "plan", case, "--out", out_dir, "--quiet"], capture_output=True,
                               text=True, timeout=args.timeout)
            rc, stderr = p.returncode, p.stderr
        except subprocess.TimeoutExpired:
            rc, stderr = -1, ""
        elapsed = time.monotonic() - t0
        with open(os.path.join(folder, "plan.stderr"), "w") as f:
            f.write(stderr)
        cls, verdict = outcome(rc, elapsed, args.timeout, case, out_dir, stderr)
        made_missed = cls == "ok" and kind in MADE and verdict != "reached"
        if cls in ("error", "crash", "timeout", "contradicted") or made_missed:
            failures.append((k, kind, cls, verdict))
        rows.append((k, kind, len(joint_kinds), cls, verdict, elapsed))
        print(f"case {k}: {kind}, {len(joint_kinds)} joints: {cls} {verdict} ({elapsed:.2f} s)", flush=True)
    print(f"\n{len(rows)} cases in {work}; by kind (plans: verdict counts; wall s of `aerom plan`, median / max):")
    print("| kind | cases | joints | verdicts | refused | error, crash, timeout or contradiction | wall s |")
    print("|---|---|---|---|---|---|---|")
    for kind in kinds:
        mine = [r for r in rows if r[1] == kind]
        if not mine:
            continue
        verdicts = {}
        for r in mine:
            if r[3] == "ok":
                verdicts[r[4]] = verdicts.get(r[4], 0) + 1
        wall = [r[5] for r in mine if r[3] == "ok"]
        print(f"| {kind} | {len(mine)} | {min(r[2] for r in mine)}-{max(r[2] for r in mine)} | "
              + "; ".join(f"{v}: {c}" for v, c in sorted(verdicts.items()))
              + f" | {sum(r[3] == 'refused' for r in mine)} | {sum(r[3] in ('error', 'crash', 'timeout', 'contradicted') for r in mine)} | "
              + (f"{statistics.median(wall):.2f} / {max(wall):.2f}" if wall else "-") + " |")
    if failures:
        print("\nfailures:")
        for k, kind, cls, verdict in failures:
            print(f"  case {k} ({kind}): {cls} {verdict}")
        sys.exit(1)
    print("\nno failures: no error, crash or timeout, every made target reached, and no plan within limits"
          " the case said no motion keeps")


if __name__ == "__main__":
    main()
