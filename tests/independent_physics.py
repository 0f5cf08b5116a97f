#!/usr/bin/python3
"""The written trajectory against physics computed without aerom's model.

A plan of tests/data/odd6.urdf (turned inertial frames, a fixed battery and camera, axes that are
not unit or not coordinate axes, a continuous joint), free base, fixed base, and fixed base in a
gravity field off the vertical, from a turned and moved initial base pose, is simulated by `aerom simulate` (CVODE Adams, rtol 1e-12), and its
trajectory.csv is checked by this file's own URDF reading and forward kinematics, which merge no
link (every URDF link's <inertial> on its own):
  - the end-effector column is the tool frame's origin (floating point: 1e-12 m);
  - free base: the system CoM stays where it was (100 rtol x 1 m: 1e-10 m), and the angular
    momentum about it is zero;
  - the joint torques are the virtual work of the bodies' momentum rates less their weights, the
    base held (a free base takes no generalized force, so holding it changes nothing).
The momentum and the momentum rates come from central differences of the sampled poses, whose
error is O(h^2): each is measured at h = 4 ms and h/2 and must shrink by at least 3x (4x for an
exact model; a wrong one leaves a floor). The angular momentum must end below 1e-5 of its scale;
the torques, Richardson-extrapolated from both, within 1e-6 of their peak (CVODE's 1e-12 in the
pose, twice differenced at 2 ms, is 2.5e-7). Without the inertial frames' rotation in this
file's model, or with the axes left unnormalized, the checks fail (1e-3 to 50 of their scale).

Usage: independent_physics.py AEROM SOURCE_DIR
"""
import csv
import math
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

sys.path.append(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from checks import check, tally  # noqa: E402

aerom, src = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
urdf = os.path.join(src, "tests", "data", "odd6.urdf")


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def axis_angle(a, t):
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def vee_log(R):
    th = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    return w if th < 1e-12 else w * th / math.sin(th)


def origin_of(el):
    o = el.find("origin")
    xyz, rpy = np.zeros(3), np.zeros(3)
    if o is not None:
        if o.get("xyz"):
            xyz = np.array([float(v) for v in o.get("xyz").split()])
        if o.get("rpy"):
            rpy = np.array([float(v) for v in o.get("rpy").split()])
    return xyz, rpy_matrix(*rpy)


class Urdf:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.inertials = {}
        for link in root.findall("link"):
            inertial = link.find("inertial")
            if inertial is None:
                continue
            xyz, R = origin_of(inertial)
            i = inertial.find("inertia")
            g = {k: float(i.get(k, 0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            inertia = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]],
                                [g["ixz"], g["iyz"], g["izz"]]])
            self.inertials[link.get("name")] = (float(inertial.find("mass").get("value")), xyz, R @ inertia @ R.T)
        self.joints, children = {}, {}
        for j in root.findall("joint"):
            parent, child = j.find("parent").get("link"), j.find("child").get("link")
            xyz, R = origin_of(j)
            axis = j.find("axis")
            self.joints[child] = dict(type=j.get("type"), parent=parent, xyz=xyz, R=R,
                                      axis=np.array([float(v) for v in axis.get("xyz").split()])
                                      if axis is not None else np.array([1.0, 0, 0]))
            children.setdefault(parent, []).append(child)
        self.root = next(link.get("name") for link in root.findall("link") if link.get("name") not in self.joints)
        self.order = []
        stack = [self.root]
        while stack:
            for c in children.get(stack.pop(), []):
                self.order.append(c)
                stack.append(c)
        self.moving = [c for c in self.order if self.joints[c]["type"] in ("revolute", "continuous")]
        # The base body: the root and the links fixed to it; its CoM is where aerom's base frame B
        # has its origin (axes the root link's).
        base = [self.root] + [c for c in self.order if self.joints[c]["type"] == "fixed"
                              and self.fixed_to_root(c)]
        frames = self.placements(np.eye(3), np.zeros(3), np.zeros(len(self.moving)))
        mass = sum(self.inertials[b][0] for b in base if b in self.inertials)
        self.base_com = sum(self.inertials[b][0] * (frames[b][1] + frames[b][0] @ self.inertials[b][1])
                            for b in base if b in self.inertials) / mass

    def fixed_to_root(self, link):
        while link != self.root:
            if self.joints[link]["type"] != "fixed":
                return False
            link = self.joints[link]["parent"]
        return True

    def placements(self, R_root, p_root, q):
        frames = {self.root: (R_root, p_root)}
        for c in self.order:
            j = self.joints[c]
            Rp, pp = frames[j["parent"]]
            R, p = Rp @ j["R"], pp + Rp @ j["xyz"]
            if c in self.moving:
                R = R @ axis_angle(j["axis"], q[self.moving.index(c)])
            frames[c] = (R, p)
        return frames

    def bodies(self, R_base, p_base_com, q):
        """(mass, CoM, R, inertia about the CoM in inertial axes) of every URDF link with mass."""
        frames = self.placements(R_base, p_base_com - R_base @ self.base_com, q)
        return [(m, frames[n][1] + frames[n][0] @ xyz, frames[n][0], frames[n][0] @ I @ frames[n][0].T)
                for n, (m, xyz, I) in self.inertials.items() if m > 0], frames


def quaternion_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def measure(model, path, gravity):
    rows = list(csv.DictReader(open(path)))
    n = len(model.moving)
    col = lambda names: np.array([[float(r[k]) for k in names] for r in rows])  # noqa: E731
    t = col(["t"])[:, 0]
    Q = col([f"q{k + 1}" for k in range(n)])
    P, QUAT = col(["px", "py", "pz"]), col(["qw", "qx", "qy", "qz"])
    EE, TAU = col(["ee_px", "ee_py", "ee_pz"]), col([f"tau{k + 1}" for k in range(n)])
    h = t[1] - t[0]
    states = [model.bodies(quaternion_matrix(*QUAT[k]), P[k], Q[k]) for k in range(len(t))]
    B = [s[0] for s in states]
    ee_error = max(np.linalg.norm(states[k][1]["tool0"][1] - EE[k]) for k in range(len(t)))
    coms = np.array([sum(m * c for m, c, _, _ in b) / sum(m for m, _, _, _ in b) for b in B])

    def momenta(k):  # (m v, I Omega) per body, central differences
        return [(m * (B[k + 1][i][1] - B[k - 1][i][1]) / (2 * h),
                 I @ vee_log(B[k + 1][i][2] @ B[k - 1][i][2].T) / (2 * h))
                for i, (m, c, R, I) in enumerate(B[k])]

    L, L_scale = [], 0.0
    for k in range(1, len(t) - 1):
        total = np.zeros(3)
        for (mv, Iw), (m, c, _, _) in zip(momenta(k), B[k]):
            total += Iw + np.cross(c - coms[k], mv)
            L_scale = max(L_scale, np.linalg.norm(Iw) + np.linalg.norm(np.cross(c - coms[k], mv)))
        L.append(np.linalg.norm(total))
    # Virtual work at 41 times on the coarse run's grid, so that both runs have them.
    tau_fd, tau_csv = [], []
    for time in t[-1] * np.arange(25, 1476, 36) / 1500:
        k = int(round(time / h))
        after, before = momenta(k + 1), momenta(k - 1)
        tau = np.zeros(n)
        for j in range(n):
            e = 1e-6
            qp, qm = Q[k].copy(), Q[k].copy()
            qp[j] += e
            qm[j] -= e
            bp = model.bodies(quaternion_matrix(*QUAT[k]), P[k], qp)[0]
            bm = model.bodies(quaternion_matrix(*QUAT[k]), P[k], qm)[0]
            for i in range(len(B[k])):
                dc = (bp[i][1] - bm[i][1]) / (2 * e)
                dtheta = vee_log(bp[i][2] @ bm[i][2].T) / (2 * e)
                weight = B[k][i][0] * gravity
                tau[j] += ((after[i][0] - before[i][0]) / (2 * h) - weight) @ dc + \
                    (after[i][1] - before[i][1]) / (2 * h) @ dtheta
        tau_fd.append(tau)
        tau_csv.append(TAU[k])
    tau_fd, tau_csv = np.array(tau_fd), np.array(tau_csv)
    return dict(ee=ee_error, com=np.max(np.linalg.norm(coms - coms[0], axis=1)), L=max(L) / L_scale,
                tau_fd=tau_fd, tau=tau_csv, tau_error=np.max(np.abs(tau_fd - tau_csv)) / np.max(np.abs(tau_csv)),
                pose_moves=np.max(np.abs(P - P[0])) + np.max(np.abs(QUAT - QUAT[0])))


model = Urdf(urdf)
with tempfile.TemporaryDirectory() as work:
    for mode, gravity in (("free", None), ("fixed", None), ("fixed", [0.4, -0.3, -9.80665])):
        label = mode + (" in gravity" if gravity else "")
        case = os.path.join(work, f"odd6-{mode}-{bool(gravity)}.yaml")
        with open(case, "w") as f:
            f.write(f"""robot: {urdf}
mode: {mode}
gravity_m_s2: {gravity if gravity else "null"}
q0_deg: [10, -20, 30, 0, 15, -10]
qf_deg: [-40, 35, -25, 120, -30, 45]
T_s: 6
base: {{initial: {{position_m: [0.3, -0.2, 1.0], rpy_deg: [10, -5, 30]}}}}
limits: {{q_deg: robot, qdot_max_deg_s: robot, qddot_max_deg_s2: 40}}
trajectory: {{formulation: general, degree: 8}}
""")
        plan = os.path.join(work, f"plan-{mode}-{bool(gravity)}")
        subprocess.run([aerom, "plan", case, "--out", plan, "--quiet"], check=True, stdout=subprocess.DEVNULL)
        runs = []
        for samples in (1501, 3001):
            out = os.path.join(work, f"sim-{mode}-{bool(gravity)}-{samples}")
            subprocess.run([aerom, "simulate", "--robot", urdf, "--trajectory", os.path.join(plan, "trajectory.json"),
                            "--samples", str(samples), "--rtol", "1e-12", "--atol", "1e-14", "--out", out],
                           check=True, stdout=subprocess.DEVNULL)
            runs.append(measure(model, os.path.join(out, "trajectory.csv"), np.array(gravity or [0.0, 0.0, 0.0])))
        coarse, fine = runs
        # Richardson: (4 D(h/2) - D(h)) / 3 cancels the h^2 term of both central differences.
        extrapolated = (4 * fine["tau_fd"] - coarse["tau_fd"]) / 3
        tau_error = np.max(np.abs(extrapolated - fine["tau"])) / np.max(np.abs(fine["tau"]))
        print(f"{label}: end effector {fine['ee']:.3e} m, CoM drift {fine['com']:.3e} m, |L| / scale "
              f"{coarse['L']:.3e}, {fine['L']:.3e}; torques {coarse['tau_error']:.3e}, {fine['tau_error']:.3e}, "
              f"extrapolated {tau_error:.3e} of the peak")
        check(fine["ee"] <= 1e-12, f"{label}: end effector {fine['ee']:.3e} m from the tool frame's own FK")
        check(coarse["tau_error"] >= 3 * fine["tau_error"] and tau_error <= 1e-6,
              f"{label}: torques against virtual work {coarse['tau_error']:.3e}, {fine['tau_error']:.3e} at h, h/2, "
              f"{tau_error:.3e} extrapolated")
        if mode == "free":
            check(fine["com"] <= 1e-10, f"free: system CoM moved {fine['com']:.3e} m")
            check(fine["L"] <= 1e-5 and coarse["L"] >= 3 * fine["L"],
                  f"free: angular momentum {coarse['L']:.3e}, {fine['L']:.3e} of its scale at h, h/2")
            check(coarse["pose_moves"] > 1e-2, "free: the base moved (the motion disturbs it)")
        else:
            check(fine["pose_moves"] == 0.0, f"{label}: the base pose moved by {fine['pose_moves']:.3e}")
sys.exit(tally())
