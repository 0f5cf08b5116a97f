#!/usr/bin/env python3
"""Compare two runs of bench/random_cases.py on the same cases (the same --start and --count,
--work A and --work B), plan by plan, as the planner ranks plans: the verdict, then the geometric
excess (joint ranges, collision margin; m or rad), then the factor the actuator limits are exceeded
by, then the objective (Gamma by the reference integration, CVODE rtol 1e-12: summary.json
refine.accuracy_check). Prints every plan that differs beyond 1e-6 relative, and the counts and
summed wall times and evaluations.

Usage: /usr/bin/python3 bench/compare_campaigns.py A B
"""
import glob
import json
import os
import sys


def load(work):
    plans = {}
    for path in glob.glob(os.path.join(work, "case*", "plan", "summary.json")):
        case = path.split(os.sep)[-3]
        with open(path) as f:
            s = json.load(f)
        r = s.get("refine")
        if not r:
            continue
        best = r["best"]
        plans[case] = {
            "verdict": r["verdict"],
            "objective": r.get("accuracy_check", {}).get("objective_reference", best["objective"]),
            "excess": best["limit_excess_factor"],
            "geometric": best["geometric_excess"],
            "wall": s["wall_time_s"]["total"],
            "evaluations": sum(c["evaluations"] for c in r["candidates"]),
        }
    return plans


def differs(x, y, rtol=1e-6):
    return abs(x - y) > rtol * max(abs(x), abs(y), 1e-12)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = load(sys.argv[1]), load(sys.argv[2])
    common = sorted(set(a) & set(b), key=lambda c: int(c[4:]))
    if not common:
        sys.exit(f"no plan in both {sys.argv[1]} and {sys.argv[2]}")
    counts = {"better": 0, "worse": 0, "same": 0, "other verdict": 0}
    for case in common:
        x, y = a[case], b[case]
        if x["verdict"] != y["verdict"]:
            counts["other verdict"] += 1
            print(f"{case}: verdict {x['verdict']!r} -> {y['verdict']!r}")
            continue
        for key in ("geometric", "excess", "objective"):
            if differs(x[key], y[key]):
                tag = "better" if y[key] < x[key] else "worse"
                break
        else:
            tag = "same"
        counts[tag] += 1
        if tag != "same":
            rel = (y["objective"] - x["objective"]) / max(abs(x["objective"]), 1e-12)
            print(f"{case}: {tag}: objective {x['objective']:.6g} -> {y['objective']:.6g} ({100 * rel:+.2f} %), "
                  f"limit excess {x['excess']:.4g} -> {y['excess']:.4g}, geometric {x['geometric']:.3g} -> {y['geometric']:.3g}")
    print(f"{len(common)} plans in both: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    print(f"wall s (summed): {sum(a[c]['wall'] for c in common):.1f} -> {sum(b[c]['wall'] for c in common):.1f}; "
          f"evaluations: {sum(a[c]['evaluations'] for c in common)} -> {sum(b[c]['evaluations'] for c in common)}")


if __name__ == "__main__":
    main()
