#!/usr/bin/python3
"""Plan benchmark (issue: the planner scales): wall time, evaluations, convergence and optimum of
`Case.plan()` as the number of joints, the Bezier degree and the thread count grow, and for every
example case.

Rows (each planned in this process, one after another, on an otherwise idle machine):
  chains   generated n-link chains (bench/chain_robot.py), general formulation, degree 12,
           case2-general's settings, n = 3, 6, 12, 24, 48 (--joints)
  degrees  case2-general at degrees 8..24 (--degrees)
  threads  case2-general and the 12-link chain on 1 and 2 threads (search and refine)
  examples every examples/*.yaml as shipped
  others   bench/quad7's quad7-ee and quad7-far: a robot and cases the planner was not tuned on (a
           3 kg quadrotor with a 7-joint arm; docs/refine.md)
Columns: wall s (the plan: summary.json wall_time_s.total), search s, refine s, refine evaluations
of the winner and of all starts, converged (every refined start ended on NLopt's tolerances, none
at max_evaluations or stopped as cycling), the objective (Gamma by the reference integration, CVODE
rtol 1e-12; the peak attitude for peak_attitude cases) and the verdict.
Usage: bench/bench_plan.py [--only chains|degrees|threads|examples|others] [--joints 3 6 12] [--starts]
       [--variables control_points|smooth]   (refine.variables of every general-formulation case)
(--starts: after each row, every refined start's evaluations, wall time and NLopt status; the
winner's time excludes the accuracy check's continuation, which runs after its start, alongside
the starts still running or after them: docs/refine.md)
Environment: AEROM_PYTHON_DIR (default build/python) picks the module, so two builds can be
compared in one run of this script (the README names the commits).
"""
import argparse
import os
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import aerom  # noqa: E402
import chain_robot  # noqa: E402


def run(label, case, starts=False):
    t0 = time.perf_counter()
    s = case.plan().summary
    wall = time.perf_counter() - t0
    r = s.refine
    cands = [c for c in r.candidates if c.refined] if r else []
    # Every solve of every refined start ended on NLopt's tolerances, none at max_evaluations or
    # stopped as cycling (docs/refine.md).
    converged = all("MAXEVAL" not in c.status and "CYCLING" not in c.status for c in cands) if cands else None
    # Gamma by the reference integration (summary.json cost); the peak objective as refined.
    objective = s.cost.total if not r or r.objective == "cost" else r.best.objective
    timing = s.wall_time_s
    row = {
        "label": label,
        "wall_s": timing.total,
        "search_s": timing.search,
        "refine_s": timing.refine,
        "call_s": wall,
        "evals_best": r.best.evaluations if r else 0,
        "evals_all": sum(c.evaluations for c in cands),
        "converged": converged,
        "objective": objective,
        "verdict": r.verdict if r else "",
    }
    print(f"| {label} | {row['wall_s']:.3f} | {row['search_s']:.3f} | {row['refine_s']:.3f} | {row['evals_best']} | {row['evals_all']} | "
          f"{'yes' if converged else ('-' if converged is None else 'no')} | {objective:.6g} | {row['verdict']} |",
          flush=True)
    if starts:
        for c in cands:
            print(f"  start {c.label}: {c.evaluations} evaluations, {c.seconds:.3f} s, {c.status}", flush=True)
    return row


def header(title):
    print(f"\n{title}\n")
    print("| plan | wall s | search s | refine s | refine evals (winner) | refine evals (all starts) | converged | objective | verdict |")
    print("|---|---|---|---|---|---|---|---|---|")


# --variables: refine.variables for every general-formulation case (None: each case's own).
VARIABLES = None


def parse(text, name, base_dir, **overrides):
    if VARIABLES is not None:
        doc = yaml.safe_load(text)
        if (doc.get("trajectory") or {}).get("formulation") == "general":
            doc.setdefault("refine", {})["variables"] = VARIABLES
            text = yaml.safe_dump(doc, sort_keys=False)
    return aerom.parse_case(text, name, base_dir, **overrides)


def load(path, **overrides):
    return parse(open(path).read(), os.path.basename(path), os.path.dirname(path), **overrides)


def chain_case(n, degree=12, threads=2, tmp=None):
    urdf = os.path.join(tmp, f"chain{n}.urdf")
    if not os.path.exists(urdf):
        with open(urdf, "w") as f:
            f.write(chain_robot.chain_urdf(n))
    return parse(chain_robot.chain_case(n, urdf, degree, threads), f"chain{n}.yaml", tmp)


def with_degree(path, degree):
    text = open(path).read().replace("degree: 12", f"degree: {degree}")
    return parse(text, os.path.basename(path), os.path.dirname(path))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=["chains", "degrees", "threads", "examples", "others"], action="append")
    ap.add_argument("--joints", type=int, nargs="+", default=[3, 6, 12, 24, 48])
    ap.add_argument("--degrees", type=int, nargs="+", default=[8, 10, 12, 16, 20, 24])
    ap.add_argument("--starts", action="store_true", help="print every refined start after its row")
    ap.add_argument("--variables", choices=["control_points", "smooth"],
                    help="refine.variables for every general-formulation case (default: each case's own)")
    args = ap.parse_args()
    global VARIABLES
    VARIABLES = args.variables
    only = set(args.only or ["chains", "degrees", "threads", "examples", "others"])
    print(f"aerom module: {aerom.__file__}" + (f"; refine.variables: {VARIABLES}" if VARIABLES else ""))
    case2g = os.path.join(ROOT, "examples", "case2-general.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        if "chains" in only:
            header("Chains (degree 12, 2 threads)")
            for n in args.joints:
                run(f"chain n={n}", chain_case(n, tmp=tmp), args.starts)
        if "degrees" in only:
            header("case2-general against the degree (2 threads)")
            for m in args.degrees:
                run(f"case2-general degree {m}", with_degree(case2g, m), args.starts)
        if "threads" in only:
            header("Threads")
            for t in (1, 2):
                run(f"case2-general, {t} thread(s)", load(case2g, threads=t), args.starts)
            for t in (1, 2):
                run(f"chain n=12, {t} thread(s)", chain_case(12, threads=t, tmp=tmp), args.starts)
        if "examples" in only:
            header("Example cases (as shipped)")
            for name in sorted(os.listdir(os.path.join(ROOT, "examples"))):
                if name.endswith(".yaml") and not name.startswith("_"):
                    run(name[:-5], load(os.path.join(ROOT, "examples", name)), args.starts)
        if "others" in only:
            header("A robot the planner was not tuned on (bench/quad7, as shipped)")
            quad7 = os.path.join(ROOT, "bench", "quad7")
            for name in ("quad7-ee", "quad7-far"):  # quad7-torque takes 35 s: its own command
                run(name, load(os.path.join(quad7, name + ".yaml")), args.starts)


if __name__ == "__main__":
    main()
