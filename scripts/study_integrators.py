#!/usr/bin/python3
"""Study 3: the integrator inside the planner. Does the plan change beyond the integration error?

Plans case2-general and case3-general (aerom.sweep on a LocalCluster) with every fixed-step
method the refine can differentiate (rk4, lie, magnus4, magnus6: integrator.method, which the
refine uses too) at refine.steps 6, 12, 24 and 48 (the refine's maximum step T/steps; the search
keeps its default discretization). For each plan it measures
  - the integration error of its own setting on its own path: the final base attitude by that
    method and step against CVODE Adams at rtol 1e-12 (rad; `aerom.simulate`),
  - the cost's integration error at the plan: Gamma by its own setting minus Gamma by the
    reference setting (magnus6 at refine.steps 48),
  - its optimality gap against the reference plan, both measured by the reference setting, and
    the largest control-point difference (rad).
Verdict: a gap within twice the cost's integration error is the reference's optimum to the
integration error; a larger gap means the optimizer landed on another optimum (better or worse).
Writes OUT/integrators.md and prints it.

Usage: scripts/study_integrators.py [--out out/studies/integrators] [--workers N]
"""
import argparse
import json
import os
import sys

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))

import aerom  # noqa: E402
import aerom.sweep as sweep  # noqa: E402

CASES = ["case2-general", "case3-general"]
METHODS = ["rk4", "lie", "magnus4", "magnus6"]
STEPS = [6, 12, 24, 48]


def final_rotation(robot, P, T, base_rpy, **kw):
    _, pose, _ = aerom.simulate(robot, P, T, samples=[0.0, T], base_rpy_deg=base_rpy, **kw)
    w, v = pose[-1, 0], pose[-1, 1:4]
    return w, v


def angle_between(a, b):
    """Angle (rad) between two unit quaternions given as (w, v)."""
    (wa, va), (wb, vb) = a, b
    dot = abs(wa * wb + float(np.dot(va, vb)))
    return 2 * np.arccos(min(1.0, dot))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "studies", "integrators"))
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args()
    os.makedirs(os.path.join(a.out, "specs"), exist_ok=True)
    lines = ["# Study 3: the integrator inside the planner", "",
             "`scripts/study_integrators.py`: each plan's own integration error (final attitude by its method and "
             "refine step against CVODE Adams rtol 1e-12) beside how far the plan is from the reference plan "
             "(magnus6, refine.steps 48): the largest control-point difference and the relative change of Gamma.", "",
             "| case | method | refine.steps | Gamma (own setting) | cost integration error | gap to the reference "
             "plan | final-attitude integration error (rad) | max control-point change (rad) | verdict | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for case in CASES:
        case_path = os.path.join(ROOT, "examples", f"{case}.yaml")
        spec = {"case": case_path, "axes": {"integrator.method": METHODS, "refine.steps": STEPS}}
        spec_path = os.path.join(a.out, "specs", f"{case}.yaml")
        with open(spec_path, "w") as f:
            yaml.safe_dump(spec, f, sort_keys=False)
        folder = os.path.join(a.out, case)
        s = sweep.run_study(spec_path, folder, workers=a.workers, progress=False)
        print(f"{case}: {s['rows']} rows, {s['ran']} run ({s['failed']} failed), {s['seconds']:.1f} s", flush=True)
        df = sweep.read_results(folder)
        base = aerom.load_case(case_path)
        robot, T = base.robot, base.T
        rpy = base.inputs["base"]["initial"]["rpy_deg"]
        ref = df[(df["integrator.method"] == "magnus6") & (df["refine.steps"] == 48)].iloc[0]
        judge = sweep.build_case(case_path, {"integrator.method": "magnus6", "refine.steps": 48})
        m = base.control_points(base.straight_line()).shape[1] - 1

        def decision(x_json):
            P = np.array(json.loads(x_json)).reshape(robot.nq, m + 1)
            return P[:, 3:m - 2].ravel()  # the general formulation's interior points, joint-major

        g_ref = judge.cost(decision(ref.x))["total"]
        for _, r in df.iterrows():
            if r.status != "ok":
                lines.append(f"| {case} | {r['integrator.method']} | {r['refine.steps']} | failed: {r.error} ||||||")
                continue
            P = np.array(json.loads(r.x)).reshape(robot.nq, m + 1)
            exact = final_rotation(robot, P, T, rpy, integrator="cvode-adams", rtol=1e-12, atol=1e-14)
            own = final_rotation(robot, P, T, rpy, integrator=r["integrator.method"], steps=int(r["refine.steps"]))
            err = angle_between(exact, own)
            g_judged = judge.cost(decision(r.x))["total"]
            e_cost = r.gamma - g_judged
            gap = g_judged - g_ref
            dx = float(np.max(np.abs(np.array(json.loads(r.x)) - np.array(json.loads(ref.x)))))
            if r["integrator.method"] == "magnus6" and r["refine.steps"] == 48:
                verdict = "reference"
            elif abs(gap) <= 2 * abs(e_cost) + 1e-9 * g_ref:
                verdict = "the reference's optimum, to the integration error"
            else:
                verdict = "a better optimum" if gap < 0 else "a worse optimum"
            lines.append(f"| {case} | {r['integrator.method']} | {r['refine.steps']} | {r.gamma:.8g} | {e_cost:+.2e} | "
                         f"{gap:+.2e} | {err:.2e} | {dx:.2e} | {verdict} | {r.wall_s:.2f} |")
    lines += ["", "Gamma of every plan is also measured by the reference setting; the gap is that value minus the "
              "reference plan's. A gap within twice the cost integration error (own setting minus reference setting at "
              "the same plan) cannot be told from the reference optimum at that setting's accuracy."]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "integrators.md"), "w") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
