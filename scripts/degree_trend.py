#!/usr/bin/python3
"""Gamma_1 against the Bezier degree for a general-formulation case (the planner issue's trend).

Plans the case at each degree in-process (aerom.parse_case with trajectory.degree replaced, then
Case.plan) and prints a Markdown table: degree, variables, Gamma_1, exact limits, verdict, wall
time. Example:
    /usr/bin/python3 scripts/degree_trend.py examples/case2-general.yaml --degrees 8 10 12 14
"""
import argparse
import os
import sys

import yaml

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(here, "..", "build", "python")))
import aerom  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", help="a general-formulation case file")
    ap.add_argument("--degrees", type=int, nargs="+", default=[8, 10, 12, 14])
    a = ap.parse_args()
    with open(a.case) as f:
        spec = yaml.safe_load(f)
    if spec.get("trajectory", {}).get("formulation") != "general":
        sys.exit(f"aerom: error: {a.case}: trajectory.formulation: the trend needs the general formulation")
    base_dir = os.path.dirname(os.path.abspath(a.case))
    print(f"Gamma_1 against the degree, {a.case} (every other field as in the file)\n")
    print("| degree | variables | Gamma_1 | Gamma | exact limits | refine verdict | wall time (s) |")
    print("|---|---|---|---|---|---|---|")
    for d in a.degrees:
        spec["trajectory"]["degree"] = d
        case = aerom.parse_case(yaml.safe_dump(spec), f"{a.case} (degree {d})", base_dir)
        s = case.plan().summary
        print(f"| {d} | {case.decision_size} | {s.cost.gamma1:.4f} | {s.cost.total:.4f} | "
              f"{'respected' if s.limits.respected else 'VIOLATED'} | {s.refine.verdict} | "
              f"{s.wall_time_s.total:.2f} |", flush=True)


if __name__ == "__main__":
    main()
