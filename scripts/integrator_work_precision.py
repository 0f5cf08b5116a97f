#!/usr/bin/python3
"""Work-precision study of the base-pose integrators (issue 3).

Paper robot, paper case 2 motion (q0 -> qf in T = 20 s on the quintic, the only curve of the paper
formulation with dq = 0; examples/trajectories/case2_quintic.json).

Reference: the Lie-group method (RKMK4) at 25600 steps. Why it is trusted: it is 4th order and its
error at 25600 steps is estimated by comparing with 12800 steps (Richardson: err(N) ~ |x_N - x_2N| / 15),
and it is cross-checked against classical RK4 at 25600 steps, an independent discretisation; both
figures are printed and written to the CSV header.

Runs `aerom simulate` for CVODE Adams and BDF at rtol 1e-4 .. 1e-12 (atol = rtol * 1e-2) and for
RK4, the Lie method (RKMK4), Magnus4 and Magnus6 at 8 .. 3200 steps; records the final-pose error (attitude: angle of
R_ref^T R in rad; position: m), the twist evaluations (the cost unit: one call of the base twist
map) and the in-process wall time of the integration. Writes CSV, PNG and SVG, prints the method that
reaches 1e-10 (attitude and position) with the fewest twist evaluations.

Usage: scripts/integrator_work_precision.py [--aerom build/apps/aerom] [--out out/integrator_work_precision]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def quat_to_R(q):
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rotation_angle(Ra, Rb):
    """Angle of Ra^T Rb (rad), accurate for tiny angles (via the skew part)."""
    D = Ra.T @ Rb
    s = 0.5 * np.linalg.norm([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    c = 0.5 * (np.trace(D) - 1.0)
    return math.atan2(s, c)


class StudyFailed(Exception):
    pass


def run(aerom, robot, traj, integrator, workdir, rtol=None, steps=None, repeat=5):
    """Runs simulate `repeat` times (wall time: the minimum), returns the summary of the last run."""
    out = os.path.join(workdir, f"{integrator}_{rtol or steps}")
    cmd = [aerom, "simulate", "--robot", robot, "--trajectory", traj, "--integrator", integrator,
           "--samples", "2", "--out", out]
    if rtol is not None:
        cmd += ["--rtol", repr(rtol), "--atol", repr(rtol * 1e-2), "--max-steps", "1000000"]
    if steps is not None:
        cmd += ["--steps", str(steps)]
    best = math.inf
    for _ in range(repeat):
        if subprocess.run(cmd, stdout=subprocess.DEVNULL).returncode != 0:  # aerom named the reason on stderr
            raise StudyFailed(f"aerom simulate --integrator {integrator} failed: {' '.join(cmd)}")
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        best = min(best, s["wall_time_us"])
    s["wall_time_us"] = best
    return s


def final_pose(summary):
    f = summary["base_final"]
    return quat_to_R(f["quaternion_wxyz"]), np.array(f["position_m"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aerom", default=os.path.join(ROOT, "build", "apps", "aerom"))
    ap.add_argument("--robot", default=os.path.join(ROOT, "examples", "robots", "zhao2022_aerom.urdf"))
    ap.add_argument("--trajectory", default=os.path.join(ROOT, "examples", "trajectories", "case2_quintic.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "integrator_work_precision"))
    ap.add_argument("--target", type=float, default=1e-10)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    with tempfile.TemporaryDirectory() as work:
        ref = run(args.aerom, args.robot, args.trajectory, "lie", work, steps=25600, repeat=1)
        half = run(args.aerom, args.robot, args.trajectory, "lie", work, steps=12800, repeat=1)
        rk = run(args.aerom, args.robot, args.trajectory, "rk4", work, steps=25600, repeat=1)
        R_ref, p_ref = final_pose(ref)
        Rh, ph = final_pose(half)
        Rk, pk = final_pose(rk)
        richardson = max(rotation_angle(R_ref, Rh), np.linalg.norm(p_ref - ph)) / 15.0
        cross = max(rotation_angle(R_ref, Rk), np.linalg.norm(p_ref - pk))
        print(f"reference: lie 25600 steps; Richardson error estimate {richardson:.2e}, "
              f"vs rk4 25600 steps {cross:.2e}")

        rows = []
        for integ in ("cvode-adams", "cvode-bdf"):
            for k in range(4, 13):
                s = run(args.aerom, args.robot, args.trajectory, integ, work, rtol=10.0 ** -k)
                rows.append((integ, f"rtol=1e-{k}", s))
        for integ in ("rk4", "lie", "magnus4", "magnus6"):
            for steps in (8, 12, 16, 25, 50, 100, 200, 400, 800, 1600, 3200):
                s = run(args.aerom, args.robot, args.trajectory, integ, work, steps=steps)
                rows.append((integ, f"steps={steps}", s))

    table = []
    for integ, setting, s in rows:
        R, p = final_pose(s)
        ea, ep = rotation_angle(R_ref, R), float(np.linalg.norm(p - p_ref))
        table.append((integ, setting, s["counters"]["twist_evaluations"], s["counters"]["steps"],
                      s["wall_time_us"], ea, ep))

    csv_path = os.path.join(args.out, "integrator_work_precision.csv")
    with open(csv_path, "w") as f:
        f.write(f"# reference: lie 25600 steps; richardson_error={richardson:.3e}; vs_rk4_25600={cross:.3e}\n")
        f.write("method,setting,twist_evaluations,steps,wall_time_us,attitude_error_rad,position_error_m\n")
        for r in table:
            f.write(f"{r[0]},{r[1]},{r[2]},{r[3]},{r[4]:.3f},{r[5]:.6e},{r[6]:.6e}\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams["svg.fonttype"] = "none"
    # Attitude (rad) and position (m) errors on separate rows: one axis never mixes units.
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5), sharex="col")
    styles = {"cvode-adams": "o-", "cvode-bdf": "s--", "rk4": "^-", "lie": "v:", "magnus4": "d-.", "magnus6": "p-"}
    floor = max(richardson, 1e-16)
    for integ, style in styles.items():
        sel = [r for r in table if r[0] == integ]
        for row, (col, unit) in enumerate(((5, "rad"), (6, "m"))):
            err = [max(r[col], floor) for r in sel]
            axes[row][0].loglog([r[2] for r in sel], err, style, label=integ, markersize=5)
            axes[row][1].loglog([r[4] for r in sel], err, style, label=integ, markersize=5)
    for row, what in enumerate(("final attitude error (rad)", "final position error (m)")):
        for col, xl in enumerate(("twist evaluations", "wall time per trajectory (us)")):
            ax = axes[row][col]
            ax.axhline(args.target, color="gray", ls=":", lw=1, label=f"target {args.target:g}" if row == col == 0 else None)
            ax.axhline(floor, color="black", ls="--", lw=0.8,
                       label="reference error (Richardson)" if row == col == 0 else None)
            if row == 1:
                ax.set_xlabel(xl)
            ax.set_ylabel(what)
            ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Base-pose integration: paper robot, case 2 quintic motion (T = 20 s)\n"
                 "errors below the reference's own error are drawn at that floor", fontsize=11)
    fig.tight_layout()
    png_path = os.path.join(args.out, "integrator_work_precision.png")
    fig.savefig(png_path, dpi=150)
    fig.savefig(os.path.splitext(png_path)[0] + ".svg")

    print(f"{'method':12s} {'setting':12s} {'twist evals':>11s} {'wall us':>9s} {'att err rad':>12s} {'pos err m':>12s}")
    for r in table:
        print(f"{r[0]:12s} {r[1]:12s} {r[2]:11d} {r[4]:9.1f} {r[5]:12.3e} {r[6]:12.3e}")
    ok = [r for r in table if r[5] <= args.target and r[6] <= args.target]
    if not ok:
        print(f"verdict: no run reached {args.target:g}")
        return 1
    best = min(ok, key=lambda r: r[2])
    fastest = min(ok, key=lambda r: r[4])
    print(f"verdict: {best[0]} ({best[1]}) reaches {args.target:g} with the fewest twist evaluations: "
          f"{best[2]} ({best[4]:.1f} us); fastest in wall time: {fastest[0]} ({fastest[1]}, {fastest[4]:.1f} us)")
    print(f"wrote {csv_path} and {png_path}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except StudyFailed as e:
        print(f"integrator_work_precision: error: {e}", file=sys.stderr)
        sys.exit(1)
