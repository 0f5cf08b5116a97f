#!/usr/bin/python3
"""Study 2: how the base disturbance of case 2 depends on the inertial parameters.

Runs three sweeps (aerom.sweep on a LocalCluster) into OUT (default out/studies/sensitivity):
  payload/        case 2 (paper formulation), a point payload 0-5 kg at the end effector (100 rows)
  inertia/        case 2 (paper formulation), one parameter at a time: each body's mass and
                  principal moments -20..+20 %, and a mass at link 6's CoM, 4 -> 9 kg
  inertia-general/ the same on case2-general, re-planned (search and refine) in every row
and draws the CVODES sensitivities of the nominal plans (aerom.sensitivity, wrt="inertia",
rtol 1e-12) as tangents of the final base attitude: d theta / d m_i, and for a scale s of a body's
mass or moments m_i d theta/d m_i and sum_k I_k d theta / d I_k (theta = |log R(T)|).
Writes sensitivity.png/.svg, payload.png/.svg, sensitivity.md (the table "which inertia error moves
the final attitude most", and the agreement of sweep and tangent), and prints the table.

Usage: scripts/study_sensitivity.py [--out DIR] [--workers N] [--skip-general]
"""
import argparse
import json
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))

import aerom  # noqa: E402
import aerom.sweep as sweep  # noqa: E402

STUDIES = os.path.join(ROOT, "examples", "studies")
BODY_NAMES = ["base_link", "link1", "link2", "link3", "link4", "link5", "link6"]


def final_angle_and_gradient(case_path, threads):
    """The nominal plan's final attitude angle (deg) and its CVODES gradient over the inertial
    parameters (deg per kg, deg per kg m^2), with the parameter values."""
    case = aerom.load_case(case_path, threads=threads)
    report = case.plan()
    robot = case.robot
    s = aerom.sensitivity(robot, report.control_points, case.T, wrt="inertia", rtol=1e-12, atol=1e-14)
    r = s["values"][3:6]
    theta = float(np.linalg.norm(r))
    grad = (r @ s["jacobian"][3:6, :]) / theta  # d|r|/dp
    values = {}
    for i, name in enumerate(BODY_NAMES):
        b = robot.body(i)
        lam = np.linalg.eigvalsh(b["inertia"])
        values[f"{name}.mass"] = b["mass"]
        for k in range(3):
            values[f"{name}.I{k + 1}"] = lam[k]
    params = s["parameters"]
    deg = 180.0 / math.pi
    return theta * deg, {p: g * deg for p, g in zip(params, grad)}, values, report


def tangent(kind, body, grad, values):
    """d theta/d (axis value) at the nominal point, deg per unit of the axis."""
    name = BODY_NAMES[body]
    if kind == "mass":
        return grad[f"{name}.mass"]
    if kind == "mass_scale":
        return values[f"{name}.mass"] * grad[f"{name}.mass"]
    if kind == "inertia_scale":
        return sum(values[f"{name}.I{k}"] * grad[f"{name}.I{k}"] for k in (1, 2, 3))
    raise ValueError(kind)


def one_at_a_time(df, axis):
    sel = df[df[axis].notna()] if axis in df else df.iloc[0:0]
    sel = sel[sel.status == "ok"]
    return sel[axis].astype(float).to_numpy(), sel.final_attitude_deg.to_numpy(), sel.peak_attitude_deg.to_numpy()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "studies", "sensitivity"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--skip-general", action="store_true", help="paper formulation only (the general sweep takes minutes)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    runs = [("payload", "payload.yaml"), ("inertia", "inertia.yaml")]
    if not a.skip_general:
        runs.append(("inertia-general", "inertia-general.yaml"))
    for folder, spec in runs:
        s = sweep.run_study(os.path.join(STUDIES, spec), os.path.join(a.out, folder), workers=a.workers, progress=False)
        print(f"{folder}: {s['rows']} rows, {s['ran']} run ({s['failed']} failed), {s['seconds']:.1f} s")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams["svg.fonttype"] = "none"

    formulations = [("paper", os.path.join(ROOT, "examples", "case2.yaml"), "inertia")]
    if not a.skip_general:
        formulations.append(("general", os.path.join(ROOT, "examples", "case2-general.yaml"), "inertia-general"))
    lines = ["# Study 2: the final base attitude of case 2 against the inertial parameters", "",
             "Sweeps by `scripts/study_sensitivity.py` (aerom.sweep); tangents: CVODES sensitivities of the nominal",
             "plan (rtol 1e-12). theta = final attitude change from the initial attitude (deg).", ""]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    table = []
    for form, case_path, folder in formulations:
        theta0, grad, values, _ = final_angle_and_gradient(case_path, threads=2)
        df = sweep.read_results(os.path.join(a.out, folder))
        # Mass at link 6's CoM: curve and tangent.
        m, fin, peak = one_at_a_time(df, "body.6.mass")
        order = np.argsort(m)
        m, fin, peak = m[order], fin[order], peak[order]
        slope = tangent("mass", 6, grad, values)
        m0 = values["link6.mass"]
        ax = axes[0]
        fs, ps = (("C0", "o", "-"), ("C1", "x", ":")) if form == "paper" else (("C2", "s", "--"), ("C3", "+", ":"))
        ax.plot(m - m0, fin, color=fs[0], marker=fs[1], ls=fs[2], mfc="none", label=f"{form}: final (sweep)")
        ax.plot(m - m0, peak, color=ps[0], marker=ps[1], ls=ps[2], ms=8, label=f"{form}: peak (sweep)")
        dm = np.linspace(m.min() - m0, m.max() - m0, 2)
        ax.plot(dm, theta0 + slope * dm, "k:" if form == "paper" else "k-.", lw=1.2,
                label=f"{form}: CVODES tangent at the nominal plan ({slope:.3g} deg/kg)")
        lines.append(f"- {form}: mass at link 6's CoM: CVODES tangent {slope:.4g} deg/kg at the nominal plan; sweep "
                     f"{fin[-1] - theta0:+.4g} deg at {m[-1] - m0:+.4g} kg, tangent {slope * (m[-1] - m0):+.4g} deg")
        near = np.abs(m - m0 - 0.5) < 1e-9
        if near.any():
            lines.append(f"- {form}: mass at link 6's CoM: sweep {fin[near][0] - theta0:+.6g} deg at +0.5 kg, tangent "
                         f"{0.5 * slope:+.6g} deg")
        # +-20 % on each body's mass and moments.
        for body in range(7):
            for kind in ("mass_scale", "inertia_scale"):
                axis = f"body.{body}.{kind}"
                sc, f_, _ = one_at_a_time(df, axis)
                if len(sc) == 0:
                    continue
                t = tangent(kind, body, grad, values)
                d_lo = f_[np.argmin(sc)] - theta0
                d_hi = f_[np.argmax(sc)] - theta0
                table.append((form, BODY_NAMES[body], "mass" if kind == "mass_scale" else "principal moments",
                              d_lo, d_hi, -0.2 * t, 0.2 * t))
                if form == "paper":
                    axes[1].plot(100 * (sc - 1), f_ - theta0, "o", color=f"C{body}", ms=4,
                                 label=f"{BODY_NAMES[body]} {'mass' if kind == 'mass_scale' else 'moments'}"
                                 if abs(d_hi) > 0.01 else None, mfc="none" if kind == "inertia_scale" else None)
                    axes[1].plot([-20, 20], [-0.2 * t, 0.2 * t], color=f"C{body}", lw=0.8,
                                 ls="-" if kind == "mass_scale" else "--")
        lines.append(f"- {form}: nominal final attitude {theta0:.6g} deg")
    axes[0].set_xlabel("mass added at link 6's CoM (kg)")
    axes[0].set_ylabel("base attitude change (deg)")
    axes[0].set_title("(a) case 2: final and peak attitude vs added mass", fontsize=10)
    axes[0].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("error on the parameter (%)")
    axes[1].set_ylabel("change of the final attitude (deg)")
    axes[1].set_title("(b) paper formulation, +-20 % per body\nmarkers: sweep; lines: CVODES tangents", fontsize=10)
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(a.out, f"sensitivity.{ext}"), dpi=150)
    plt.close(fig)

    # The payload at the end effector (no CVODES tangent: it moves the last link's CoM too).
    df = sweep.read_results(os.path.join(a.out, "payload"))
    ok = df[df.status == "ok"].sort_values("payload_kg")
    fig, ax = plt.subplots(figsize=(6.5, 4.4))
    ax.plot(ok.payload_kg, ok.final_attitude_deg, "-", label="final attitude change")
    ax.plot(ok.payload_kg, ok.peak_attitude_deg, "--", label="peak attitude change")
    ax.set_xlabel("payload at the end effector (kg)")
    ax.set_ylabel("deg")
    ax.set_title("case 2 (paper formulation): base attitude vs payload (100 plans)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(a.out, f"payload.{ext}"), dpi=150)
    plt.close(fig)
    # The paper formulation's plan does not depend on the search here (x = q^f): every row's x is
    # the full case's.
    full = aerom.load_case(os.path.join(ROOT, "examples", "case2.yaml"), threads=2).plan()
    same = all(np.array_equal(np.array(json.loads(x)), full.control_points.ravel()) for x in ok.x)
    lines.append(f"- payload sweep: {len(ok)} plans; final attitude {ok.final_attitude_deg.iloc[0]:.4g} deg at 0 kg, "
                 f"{ok.final_attitude_deg.iloc[-1]:.4g} deg at 5 kg; every row's plan equals the full case 2 plan "
                 f"(10 search iterations instead of 300): {'yes' if same else 'NO'}")

    lines += ["", "Which inertia error moves the final attitude most (change of the final attitude, deg; sweep and "
              "CVODES tangent), largest first:", "",
              "| formulation | body | parameter | -20 % (sweep) | +20 % (sweep) | -20 % (tangent) | +20 % (tangent) |",
              "|---|---|---|---|---|---|---|"]
    for form in [f for f, _, _ in formulations]:
        rows = sorted([r for r in table if r[0] == form], key=lambda r: -max(abs(r[3]), abs(r[4])))
        for r in rows:
            lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:+.4g} | {r[4]:+.4g} | {r[5]:+.4g} | {r[6]:+.4g} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "sensitivity.md"), "w") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
