#!/usr/bin/python3
"""Study 1: does HPSO beat PSO and GA on its own problem? The search algorithms on case2-general
and case3-general at an equal evaluation budget, over seeds, before and after refine.

For each case, aerom.sweep runs (on a LocalCluster) every algorithm (hpso with the corrected
schedules, hpso with paper_literal, pso, ga, and pagmo's pso, sga, de, sade, cmaes), population 30
and 300 iterations (9030 evaluations; k_max 100000, so no run stops early on a stall), one row per
seed:
  search stage   refine off: the search's best fitness (objective + penalty, search discretization)
  after refine   refine on, polishing the search's best alone (no straight-line or structured
                 starts, so the start the search found decides): Gamma, and for case3-general
                 whether the target attitude was reached
The test-function benchmark (`aerom search-bench`, Rastrigin and Rosenbrock in 10 dimensions, the
same budget) is put beside it in the same table format. Writes OUT/algorithms.md, box plots
OUT/algorithms.png/.svg, the sweeps' tables under OUT/<case>-<stage>/ and the specs it ran under
OUT/specs/.

Usage: scripts/study_algorithms.py [--out out/studies/algorithms] [--seeds 25] [--workers N]
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))

import aerom.sweep as sweep  # noqa: E402

ALGORITHMS = ["hpso", "hpso-literal", "pso", "ga", "pagmo-pso", "pagmo-sga", "pagmo-de", "pagmo-sade", "pagmo-cmaes"]
CASES = ["case2-general", "case3-general"]


def specs(out, seeds):
    """The sweeps: per case and stage, one spec for the algorithms and one for paper_literal."""
    os.makedirs(os.path.join(out, "specs"), exist_ok=True)
    made = []
    for case in CASES:
        for stage in ("search", "refined"):
            fixed = {"search.k_max": 100000, "search.particles": 30, "search.iterations": 300}
            if stage == "search":
                fixed["refine.enabled"] = False
            else:
                fixed.update({"refine.candidates": 1, "refine.straight_line": False, "refine.late_starts": 0,
                              "refine.random_starts": 0})
            for variant in ("algorithms", "literal"):
                spec = {"case": os.path.join(ROOT, "examples", f"{case}.yaml"), "set": dict(fixed),
                        "axes": {"seed": {"range": [1, seeds + 1]}}}
                if variant == "algorithms":
                    spec["axes"] = {"algorithm": [a for a in ALGORITHMS if a != "hpso-literal"], **spec["axes"]}
                else:
                    spec["set"]["search.paper_literal"] = True
                path = os.path.join(out, "specs", f"{case}-{stage}-{variant}.yaml")
                with open(path, "w") as f:
                    yaml.safe_dump(spec, f, sort_keys=False)
                made.append((case, stage, variant, path, os.path.join(out, f"{case}-{stage}-{variant}")))
    return made


def quartiles(v):
    v = np.asarray(v, dtype=float)
    return np.median(v), np.percentile(v, 25), np.percentile(v, 75), v.min()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "studies", "algorithms"))
    ap.add_argument("--seeds", type=int, default=25)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--aerom", default=os.path.join(ROOT, "build", "apps", "aerom"))
    a = ap.parse_args()
    if not 1 <= a.seeds <= 10000:
        print("study_algorithms: --seeds: expected 1..10000", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    results = {}
    for case, stage, variant, spec, folder in specs(a.out, a.seeds):
        s = sweep.run_study(spec, folder, workers=a.workers, progress=False)
        print(f"{case} {stage} {variant}: {s['rows']} rows, {s['ran']} run ({s['failed']} failed), {s['seconds']:.1f} s",
              flush=True)
        df = sweep.read_results(folder)
        if variant == "literal":
            df["algorithm"] = "hpso-literal"
        for alg, g in df.groupby("algorithm"):
            results[(case, stage, alg)] = g

    lines = ["# Study 1: search algorithms on the planner's own problems", "",
             f"`scripts/study_algorithms.py --seeds {a.seeds}`: population 30, 300 iterations (9030 evaluations) for every "
             "algorithm, seeds 1..N. Search stage: the best fitness (objective + penalty on the search's "
             "discretization; lower is better). After refine: the search's best polished alone (SLSQP with exact "
             "gradients and exact limits), Gamma of the plan; `reached` counts the plans that meet every constraint "
             "(limits, and case3-general's target attitude).", "",
             "| problem | stage | algorithm | median | 25 % | 75 % | best | reached |", "|---|---|---|---|---|---|---|---|"]
    box = {}
    for case in CASES:
        for stage in ("search", "refined"):
            for alg in ALGORITHMS:
                g = results.get((case, stage, alg))
                if g is None:
                    continue
                ok = g[g.status == "ok"]
                failed = len(g) - len(ok)
                if stage == "search":
                    v = (ok.search_objective + ok.search_violation).to_numpy()
                    reached = int((ok.search_violation == 0).sum())
                else:
                    v = ok.gamma.to_numpy()
                    reached = int(((ok.verdict == "reached") | (ok.verdict == "within the limits")).sum())
                box[(case, stage, alg)] = v
                med, q1, q3, best = quartiles(v) if len(v) else (float("nan"),) * 4
                lines.append(f"| {case} | {stage} | {alg} | {med:.5g} | {q1:.5g} | {q3:.5g} | {best:.5g} | "
                             f"{reached}/{len(g)}{f' ({failed} failed)' if failed else ''} |")
    # The test functions, same format (aerom search-bench, 10 dimensions, the same budget).
    bench_algs = ["hpso", "pso", "ga", "pagmo-pso", "pagmo-sga", "pagmo-de", "pagmo-sade", "pagmo-cmaes"]
    for fn in ("rastrigin", "rosenbrock"):
        cmd = [a.aerom, "search-bench", "--function", fn, "--dim", "10", "--evals", "9030", "--seeds", str(a.seeds),
               "--json"] + sum((["--algorithm", x] for x in bench_algs), [])
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print(f"study_algorithms: error: {' '.join(cmd)} failed: {r.stderr.strip()}", file=sys.stderr)
            return 1
        out = json.loads(r.stdout)
        for row in out["results"] if isinstance(out, dict) and "results" in out else out:
            errs = row.get("errors") or row.get("final_errors")
            med, q1, q3, best = quartiles(errs)
            lines.append(f"| {fn} (10-D) | search | {row['algorithm']} | {med:.4g} | {q1:.4g} | {q3:.4g} | {best:.4g} | - |")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams["svg.fonttype"] = "none"
    fig, axes = plt.subplots(2, 2, figsize=(13, 8))
    for i, case in enumerate(CASES):
        for j, stage in enumerate(("search", "refined")):
            ax = axes[i][j]
            algs = [x for x in ALGORITHMS if (case, stage, x) in box and len(box[(case, stage, x)])]
            ax.boxplot([box[(case, stage, x)] for x in algs], labels=algs, showfliers=True)
            ax.set_yscale("log")
            ax.set_title(f"{case}: {'search best fitness' if stage == 'search' else 'Gamma after refine'}", fontsize=10)
            ax.tick_params(axis="x", labelrotation=35, labelsize=8)
            ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.suptitle(f"Search algorithms at 9030 evaluations, {a.seeds} seeds each", fontsize=11)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(a.out, f"algorithms.{ext}"), dpi=150)
    plt.close(fig)
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "algorithms.md"), "w") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
