#!/usr/bin/python3
"""The reproduction table: the paper's reported numbers beside aerom's, from `aerom plan` outputs.

Usage: scripts/reproduction_table.py OUT_DIR   (reads OUT_DIR/<case>/summary.json)
Prints a Markdown table. Paper values: Zhao et al., Appl. Sci. 2022, 12, 10892, Section 5.2.
"""
import json
import math
import os
import sys

PAPER = {
    "case1": {"cost": 0.7362, "stop": "N = 267 (k_eq = 101 > k_max)",
              "dq": [-6.07e-8, 1.01e-8, 1.07e-8, 0.311e-8, 2.49e-8, 0.1e-8],
              "att": None, "pos": None},
    "case2": {"cost": 1.0789, "stop": "N = 278 (k_eq = 101 > k_max)",
              "dq": [0.01e-7, 0.11e-7, 0.51e-7, 2.09e-7, -3.73e-7, 4.1e-7],
              "att": [-5.3e-3, 5.5e-3, -6.4e-3], "pos": [4.1e-4, 3.3e-3, 2.7e-4]},
    "case3": {"cost": 1.1895, "stop": "N = 285 (k_eq = 101 > k_max)",
              "dq": [1.27e-10, 1.07e-10, -0.11e-10, -0.47e-10, -1.51e-10, -2.21e-10],
              "att": [-5.77e-3, -6.21e-3, -3.56e-6], "pos": [-1.34e-5, 4.49e-6, -8.92e-6]},
}
CASES = ["case1", "case2", "case3", "case2-general", "case3-general", "case2-zero", "case3-slow", "case4-ee",
         "case4-ee-general"]


def vec(v, fmt="{:.3g}"):
    return "(" + ", ".join(fmt.format(x) for x in v) + ")"


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    out = sys.argv[1]
    print("| case | quantity | paper | aerom |")
    print("|---|---|---|---|")
    missing = []
    for c in CASES:
        path = os.path.join(out, c, "summary.json")
        if not os.path.isfile(path):
            missing.append(c)
            continue
        with open(path) as f:
            s = json.load(f)
        p = PAPER.get(c.split("-")[0] if c.endswith("-general") else c)
        paper = PAPER.get(c)
        cost = s["cost"]
        rows = [
            ("final cost Gamma", f"{paper['cost']}" if paper else "-",
             f"{cost['total']:.6g} (Gamma_1 {cost['gamma1']:.4g}, Gamma_2 {cost['gamma2']:.4g}; {cost['norm']} norm)"),
            ("search stop", paper["stop"] if paper else "-",
             f"iteration {s['search']['iterations']} ({s['search']['stop_reason']}), {s['search']['evaluations']} evaluations"),
            ("max abs dq (deg)", f"{max(abs(x) for x in paper['dq']):.3g}" if paper else "-",
             f"{max(abs(x) for x in s['dq_deg']):.3g}"),
            ("final qdot, qddot", "0 (Figs. 8, 11, 15: ~1e-13..1e-19)",
             f"{max(abs(x) for x in s['qdot_final_deg_s']):.3g} deg/s, {max(abs(x) for x in s['qddot_final_deg_s2']):.3g} deg/s^2"),
        ]
        mode = s["inputs"]["mode"]
        if mode == "free":
            b = s["base_final"]
            rows += [
                ("final base rpy (deg)", vec(paper["att"]) if paper and paper["att"] else "-", vec(b["rpy_deg"], "{:.4g}")),
                ("final base position (m)", vec(paper["pos"]) if paper and paper["pos"] else "-",
                 vec(b["position_m"], "{:.4g}")),
            ]
            if s.get("base_final_to_desired"):
                rows.append(("final attitude error to the desired pose (deg, CVODE rtol 1e-12)",
                             f"{math.sqrt(sum(x * x for x in paper['att'])):.4g}" if paper and paper["att"] else "-",
                             f"{s['base_final_to_desired']['attitude_error_deg']:.3g}"))
            rows += [
                ("peak disturbance from the initial pose", "order 1e-3 deg, 1e-3 m",
                 f"{s['base_disturbance']['peak_attitude_deg']:.4g} deg, {s['base_disturbance']['peak_position_m']:.4g} m"),
            ]
        else:
            rows.append(("base", "controlled (fixed)", "fixed: pose unchanged"))
        ee = s.get("end_effector")
        if ee:
            def miss(f):  # "0.1 m, 2 deg", or "0.1 m" for a target given as a position
                a = f["attitude_error_deg"]
                return f"{f['position_error_m']:.3g} m" + ("" if a is None else f", {a:.3g} deg")
            f = ee["final"]
            rows.append((f"end effector to the target at t_f ({ee['constrain']} constrained; CVODE rtol 1e-12)",
                         "- (the paper gives q^f instead)",
                         miss(f)))
            nv = ee.get("naive")
            if nv:
                rows.append(("naive baseline: fixed-base IK of the target as q^f, same planner", "-",
                             f"misses by {miss(nv['final'])}; "
                             f"base {nv['base_disturbance']['final_attitude_deg']:.3g} deg; "
                             f"Gamma_1 {nv['cost']['gamma1']:.4g}; {nv['wall_time_s']:.3f} s"))
        margin = min(min(j["margin_qdot_deg_s"] / l, j["margin_qddot_deg_s2"] / a)
                     for j, l, a in zip(s["limits"]["joints"], s["inputs"]["limits"]["qdot_max_deg_s"],
                                        s["inputs"]["limits"]["qddot_max_deg_s2"]))
        rows.append(("limits respected (exact extrema)", "-",
                     ("yes" if s["limits"]["respected"] else "NO") + f" (smallest margin {100 * margin:.3g} % of a limit)"))
        r = s.get("refine")
        if r:
            rows.append(("refine", "-", f"{r['verdict']}; winner {r['winner']}; "
                         f"{'improved on' if r['improved_on_search'] else 'did not improve on'} the search; "
                         f"{r['best']['status']}"))
        rows.append(("wall time search + refine", "-",
                     f"{s['wall_time_s']['search']:.3f} + {s['wall_time_s']['refine']:.3f} s"))
        for q, pv, av in rows:
            print(f"| {c} | {q} | {pv} | {av} |")
    if missing:
        print(f"\nmissing summaries: {', '.join(missing)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
