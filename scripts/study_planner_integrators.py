#!/usr/bin/python3
"""Study 3: the integrator inside the planner. Does the plan change beyond the integration error?

Plans case2-general and case3-general (aerom.sweep on a LocalCluster) with every fixed-step
method the refine can differentiate (rk4, lie, magnus4, magnus6: integrator.method, which the
refine uses too) at refine.steps 6, 12, 24 and 48 (the refine's maximum step T/steps; the search
keeps its default discretization). For each plan it measures
  - the cost's integration error at the plan: Gamma by its own setting minus Gamma by the
    reference setting (magnus6 at refine.steps 48),
  - its optimality gap against the reference plan, both measured by the reference setting, and
    the largest control-point difference (rad).
Verdict: a gap within twice the cost's integration error is the reference's optimum to the
integration error; a plan within 1e-3 rad of the reference's control points is the same optimum,
moved by the cost's error and the refine's stopping tolerances; otherwise the optimizer landed on
another local optimum (better or worse).
Writes OUT/integrators.md and prints it.

Usage: scripts/study_planner_integrators.py [--out out/studies/integrators] [--workers N]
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "studies", "integrators"))
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args()
    os.makedirs(os.path.join(a.out, "specs"), exist_ok=True)
    lines = ["# Study 3: the integrator inside the planner", "",
             "`scripts/study_planner_integrators.py`: each plan's cost integration error (Gamma by its own setting minus Gamma by "
             "the reference setting, magnus6 at refine.steps 48, at the same plan) beside its gap to the reference "
             "plan (both plans' Gamma by the reference setting) and the largest control-point difference.", "",
             "| case | method | refine.steps | Gamma (own setting) | cost integration error | gap to the reference "
             "plan | max control-point change (rad) | verdict | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for case in CASES:
        case_path = os.path.join(ROOT, "examples", f"{case}.yaml")
        # The accuracy check off: this study measures what each fixed discretization gives, which
        # the check would otherwise refine until CVODE agrees.
        spec = {"case": case_path, "set": {"refine.accuracy_check": False},
                "axes": {"integrator.method": METHODS, "refine.steps": STEPS}}
        spec_path = os.path.join(a.out, "specs", f"{case}.yaml")
        with open(spec_path, "w") as f:
            yaml.safe_dump(spec, f, sort_keys=False)
        folder = os.path.join(a.out, case)
        s = sweep.run_study(spec_path, folder, workers=a.workers, progress=False)
        print(f"{case}: {s['rows']} rows, {s['ran']} run ({s['failed']} failed), {s['seconds']:.1f} s", flush=True)
        df = sweep.read_results(folder)
        base = aerom.load_case(case_path)
        robot = base.robot
        ref = df[(df["integrator.method"] == "magnus6") & (df["refine.steps"] == 48)].iloc[0]
        judge = sweep.build_case(case_path, {"integrator.method": "magnus6", "refine.steps": 48})
        m = base.control_points(base.straight_line()).shape[1] - 1

        def decision(x_json):
            # The table's x is the plan's control points; the formulation maps them back (a free
            # end's points included, which slicing the interior would miss).
            return judge.decision(np.array(json.loads(x_json)).reshape(robot.nq, m + 1))

        g_ref = judge.cost(decision(ref.x), integration="refine").total  # the judge's Magnus6 at 48 steps
        for _, r in df.iterrows():
            if r.status != "ok":
                lines.append(f"| {case} | {r['integrator.method']} | {r['refine.steps']} | failed: {r.error} |||||")
                continue
            g_judged = judge.cost(decision(r.x), integration="refine").total
            # Its own setting: the refine's discretization (summary.json cost_refine_discretization).
            e_cost = r.gamma_refine_discretization - g_judged
            gap = g_judged - g_ref
            dx = float(np.max(np.abs(np.array(json.loads(r.x)) - np.array(json.loads(ref.x)))))
            if r["integrator.method"] == "magnus6" and r["refine.steps"] == 48:
                verdict = "reference"
            elif abs(gap) <= 2 * abs(e_cost) + 1e-9 * g_ref:
                verdict = "the reference's optimum, to the integration error"
            elif dx <= 1e-3:
                verdict = "the reference's optimum, moved by at most 1e-3 rad"
            else:
                verdict = "another local optimum (" + ("better" if gap < 0 else "worse") + ")"
            lines.append(f"| {case} | {r['integrator.method']} | {r['refine.steps']} | {r.gamma_refine_discretization:.8g} | {e_cost:+.2e} | "
                         f"{gap:+.2e} | {dx:.2e} | {verdict} | {r.wall_s:.2f} |")
    lines += ["", "refine.steps sets the refine's maximum step T/steps, and the steps also stop at the 36 quadrature "
              "nodes (12 panels x 3): below 36, every setting steps between the nodes alone, which is why 6, 12 and 24 "
              "give the same plan.", "", "Gamma of every plan is also measured by the reference setting; the gap is that value minus the "
              "reference plan's. A gap within twice the cost integration error (own setting minus reference setting at "
              "the same plan) cannot be told from the reference optimum at that setting's accuracy."]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "integrators.md"), "w") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
