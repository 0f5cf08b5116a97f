#!/usr/bin/python3
"""Figures of an `aerom plan` output folder, the counterparts of the paper's Figs. 6-16.

Usage: scripts/plot_case.py DIR

Writes into DIR, each as PNG (150 dpi) and SVG:
  convergence          search best fitness per iteration, then the refine winner's objective per
                       evaluation (and its constraint violation below); paper Figs. 6, 9, 13
  joint_angles         q_i(t) in deg, i = 1-3 and 4-6, joint limits; paper Figs. 7, 10, 14
  joint_velocities     qdot_i(t) in deg/s with the velocity limits; paper Figs. 8, 11, 15
  joint_accelerations  qddot_i(t) in deg/s^2 with the acceleration limits (no paper counterpart)
  joint_torques        tau_i(t) in N m, the motors' torques of the planned motion (free-floating
                       inverse dynamics, cost/dynamics.hpp; no paper counterpart), with the
                       torque limits where the case has them
  base_attitude        roll, pitch, yaw (deg, R = Rz(yaw) Ry(pitch) Rx(roll)) and the target
                       attitude where the case has one; paper Figs. 12a, 16a (free base only)
  base_position        base CoM position (m, inertial); paper Figs. 12b, 16b (free base only)
  end_effector_path    for a case with an end-effector target: the end-effector path in the
                       inertial frame (x-y and x-z), its start, the target, where the plan ends
                       and where the naive baseline (fixed-base inverse kinematics) ends
Curves that coincide stay visible: each joint has its own colour, line style and staggered markers.
Velocity and acceleration limits are always drawn; joint-angle limits far outside the plotted
range are named in the panel title instead (drawn, they would flatten the curves). The paper plots case 1 without base panels (fixed base): a fixed-base case gets none.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

plt.rcParams["svg.fonttype"] = "none"  # SVG text stays text: searchable and editable

DEG = 180.0 / math.pi
STYLES = [("-", "o"), ("--", "s"), (":", "^")]  # per joint within a panel
COLOURS = ["C0", "C1", "C2"]
# The paper's figure numbers per case: convergence, joint angles, joint velocities, base pose.
PAPER_FIGURES = {"case1": (6, 7, 8, None), "case2": (9, 10, 11, 12), "case3": (13, 14, 15, 16)}


def read_csv(path):
    with open(path) as f:
        rows = [r for r in csv.reader(f) if r]
    header = rows[0]
    cols = {h: [] for h in header}
    for r in rows[1:]:
        for h, v in zip(header, r):
            cols[h].append(v)
    out = {}
    for h, v in cols.items():
        try:
            out[h] = np.array([float(x) for x in v])
        except ValueError:
            out[h] = np.array(v)
    return out


def paper_ref(name, which, part=""):
    key = next((k for k in PAPER_FIGURES if name == k or name.startswith(k + "-")), None)
    if key is None or PAPER_FIGURES[key][which] is None:
        return ""
    return f" (cf. paper Fig. {PAPER_FIGURES[key][which]}{part})"


def save(fig, d, stem, written):
    # bbox "tight": the legends sit outside the axes, beside the data, never over it.
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(d, f"{stem}.{ext}"), dpi=150, bbox_inches="tight")
    plt.close(fig)
    written.append(stem)


LIMIT_STYLE = dict(color="0.45", lw=0.9, ls=(0, (6, 3)))  # every limit line, and its legend entry


def readable_yscale(ax, values):
    """Log where the values are positive and span more than 1.5 decades, else linear with an
    offset, so that ticks stay distinct on flat curves (a log axis over 803.958..803.960 labels
    all its ticks 8.0396e2)."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) and v.min() > 0 and v.max() / v.min() > 30:
        ax.set_yscale("log")
    else:
        fmt = matplotlib.ticker.ScalarFormatter(useOffset=True, useMathText=True)
        fmt.set_powerlimits((-3, 4))
        ax.yaxis.set_major_formatter(fmt)


def legend_outside(ax, **kw):
    """The legend to the right of the axes, outside the plotted data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8, **kw)


def style(k, n_samples):
    ls, marker = STYLES[k % len(STYLES)]
    every = max(1, n_samples // 10)
    return dict(color=COLOURS[k % len(COLOURS)], ls=ls, marker=marker, markersize=4,
                markevery=(k * every // len(STYLES), every))


def limit_lines(ax, data_lo, data_hi, limits, unit, always):
    """limits: [(joint_label, lo, hi)]. Drawn (all in LIMIT_STYLE, each value once, named by the
    joints it belongs to where the joints differ) when `always` or near the data; otherwise
    returned as a note for the panel title (drawing them would flatten the curves)."""
    span = max(data_hi - data_lo, 1.0)
    owners = {}
    for label, lo, hi in limits:
        for v in (lo, hi):
            if v is not None:
                owners.setdefault(v, []).append(label)
    far, drawn = set(), False
    differ = len(owners) > 2
    for v, labels in sorted(owners.items()):
        if always or data_lo - span <= v <= data_hi + span:
            ax.axhline(v, **LIMIT_STYLE)
            if differ:
                ax.annotate(", ".join(labels), xy=(1.0, v), xycoords=("axes fraction", "data"), xytext=(2, 0),
                            textcoords="offset points", fontsize=6, color="0.35", va="center")
            drawn = True
        else:
            far.add(v)
    if drawn:
        ax.plot([], [], label="limits", **LIMIT_STYLE)
    if not far:
        return ""
    return "limits " + ", ".join(f"{v:g}" for v in sorted(far)) + f" {unit} off the plotted range"


def joint_figure(t, tr, prefix, n, scale, ylabel, title, limits_of, unit, always_draw_limits):
    # Two panels of about half the joints each; one for a one-joint arm.
    halves = [h for h in (list(range(0, (n + 1) // 2)), list(range((n + 1) // 2, n))) if h]
    fig, axes = plt.subplots(1, len(halves), figsize=(13 if len(halves) == 2 else 7, 4.2), squeeze=False)
    for ax, part, letter in zip(axes[0], halves, "ab"):
        lo, hi, lims = math.inf, -math.inf, []
        for k, i in enumerate(part):
            y = tr[f"{prefix}{i + 1}"] * scale
            ax.plot(t, y, label=f"joint {i + 1}", **style(k, len(t)))
            lo, hi = min(lo, y.min()), max(hi, y.max())
            if limits_of is not None:
                llo, lhi = limits_of(i)
                lims.append((f"joint {i + 1}", llo, lhi))
        note = limit_lines(ax, lo, hi, lims, unit, always_draw_limits) if lims else ""
        joints = f"joints {part[0] + 1}-{part[-1] + 1}" if len(part) > 1 else f"joint {part[0] + 1}"
        ax.set_title(f"({letter}) {joints}" + (f"\n{note}" if note else ""), fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        readable_yscale(ax, [lo, hi])
        legend_outside(ax)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def column(table, name):
    """A CSV column as floats, empty cells NaN (convergence.csv leaves a split empty where an
    algorithm does not give it)."""
    v = table.get(name)
    if v is None:
        return None
    return np.array([float(x) if str(x) != "" else np.nan for x in v], dtype=float)


def convergence_figure(name, s, cv, rcv):
    """Search and refine on the same objective (Gamma: the search's best objective, without its
    penalty, and the refine's objective), their violations below: the search's weighted penalty
    and the refine's |h|. The search's fitness (objective + penalty) is drawn dashed."""
    have_refine = rcv is not None and len(rcv.get("evaluation", [])) > 0
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True)
    ax, vax = axes
    it = np.asarray(cv["iteration"], dtype=float)
    fitness = np.asarray(cv["best"], dtype=float)
    objective = column(cv, "best_objective")
    penalty = column(cv, "best_violation")
    algo = s["search"]["algorithm"]
    values = []
    split = objective is not None and np.isfinite(objective).any()
    if split:
        ax.plot(it, objective, "b-", label=f"search ({algo}): best's objective")
        values += list(objective)
        if np.nanmax(penalty) > 0:
            ax.plot(it, fitness, "b--", lw=0.9, label=f"search ({algo}): best's fitness (objective + penalty)")
            values += list(fitness)
    else:
        ax.plot(it, fitness, "b--", lw=0.9, label=f"search ({algo}): best's fitness (objective + penalty)")
        values += list(fitness)
    last = it[-1] if len(it) else 0
    floor = 1e-17
    drawn_violation = False
    if split and np.nanmax(penalty) > 0:
        vax.semilogy(it, np.maximum(penalty, floor), "b-", label="search: best's penalty (weighted)")
        drawn_violation = True
    if have_refine:
        x = last + np.asarray(rcv["evaluation"], dtype=float)
        winner = s["refine"]["winner"]
        ax.plot(x, rcv["objective"], "r-", lw=0.9, label=f"refine ({winner}): objective")
        values += list(rcv["objective"])
        ax.axvline(last + 0.5, color="gray", ls=":", lw=1, label="search | refine")
        vio = np.maximum(np.asarray(rcv["constraint_violation"], dtype=float), floor)
        vax.semilogy(x, vio, "r-", lw=0.9, label="refine: |h| (rad or m; row excess)")
        vax.axvline(last + 0.5, color="gray", ls=":", lw=1, label="search | refine")
        drawn_violation = True
    if not drawn_violation:
        vax.text(0.5, 0.5, "no violation: the search's best is feasible and no refine ran", ha="center", va="center",
                 transform=vax.transAxes, fontsize=9, color="dimgray")
        vax.set_yticks([])
    else:
        vax.set_ylabel(f"violation\n(zeros at {floor:g})", fontsize=9)
        vax.grid(True, which="both", alpha=0.3)
        legend_outside(vax)
    readable_yscale(ax, values)
    dashed = any(ln.get_linestyle() == "--" for ln in ax.get_lines())
    ax.set_ylabel("objective Gamma" + (" (fitness dashed)" if dashed else ""))
    ax.grid(True, which="both", alpha=0.3)
    legend_outside(ax)
    vax.set_xlabel("search iteration, then refine evaluation")
    fig.suptitle(f"{name}: convergence{paper_ref(name, 0)}", fontsize=11)  # clear of the axis offset
    fig.text(0.5, 0.005, f"search stop: {s['search']['stop_reason']} after {s['search']['iterations']} iterations"
             + (f"; refine: {s['refine']['verdict']}" if s.get("refine") else ""),
             ha="center", va="bottom", fontsize=8, color="dimgray")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def target_attitude(s):
    base = s["inputs"]["base"]
    if base.get("constrain_attitude") or base.get("reference") == "desired":
        return base.get("desired")
    return None


def base_figure(name, t, tr, cols, labels, ylabel, title, target=None, target_note=None):
    fig, ax = plt.subplots(figsize=(8.5, 4.4))
    values = []
    for k, (c, lab) in enumerate(zip(cols, labels)):
        ax.plot(t, tr[c], label=lab, **style(k, len(t)))
        values += [tr[c].min(), tr[c].max()]
    if target is not None:
        if len(set(target)) == 1:  # one line, not three drawn over each other
            ax.axhline(target[0], color="black", lw=0.9, ls=(0, (6, 3)),
                       label=f"target ({', '.join(labels)}): {target[0]:g}")
        else:  # each target in its component's colour, named so
            for k, v in enumerate(target):
                ax.axhline(v, color=COLOURS[k], lw=0.9, ls=(0, (6, 3)), label=f"{labels[k]} target: {v:g}")
        values += list(target)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title + (f"\n{target_note}" if target_note else ""), fontsize=10)
    ax.grid(True, alpha=0.3)
    readable_yscale(ax, [min(values), max(values)] if values else [])
    legend_outside(ax)
    fig.tight_layout()
    return fig


def end_effector_figure(name, tr, ee):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    x, y, z = tr["ee_px"], tr["ee_py"], tr["ee_pz"]
    tgt = ee["target"]["position_m"]
    fin = ee["final"]
    naive = ee.get("naive")
    for ax, (a, b, la, lb) in zip(axes, ((x, y, "x", "y"), (x, z, "x", "z"))):
        ia, ib = "xyz".index(la), "xyz".index(lb)
        ax.plot(a, b, "C0-", label="planned path (free-floating, CVODE)")
        ax.plot(a[0], b[0], "ko", label="start")
        ax.plot(tgt[ia], tgt[ib], "r*", markersize=14, label="target")
        ax.plot(fin["position_m"][ia], fin["position_m"][ib], "C0s", markerfacecolor="none", markersize=9,
                label=f"plan ends: {fin['position_error_m']:.2g} m from the target")
        if naive:
            nf = naive["final"]
            ax.plot(nf["position_m"][ia], nf["position_m"][ib], "C3x", markersize=10, mew=2,
                    label=f"naive baseline ends: {nf['position_error_m']:.2g} m")
        ax.set_xlabel(f"{la} (m, inertial)")
        ax.set_ylabel(f"{lb} (m, inertial)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper center", bbox_to_anchor=(1.1, -0.15), ncol=3)
    fig.suptitle(f"{name}: end-effector path ({ee['frame']}), target constrained: {ee['constrain']}", fontsize=11)
    fig.tight_layout()
    return fig


def figures(d):
    """[(stem, figure)] of the plan folder d; ValueError naming a missing input."""
    for f in ("summary.json", "trajectory.csv", "convergence.csv"):
        if not os.path.isfile(os.path.join(d, f)):
            raise ValueError(f"{d}: missing {f} (run aerom plan first)")
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    name = s["case"]
    tr = read_csv(os.path.join(d, "trajectory.csv"))
    cv = read_csv(os.path.join(d, "convergence.csv"))
    rpath = os.path.join(d, "refine_convergence.csv")
    rcv = read_csv(rpath) if os.path.isfile(rpath) else None
    t = tr["t"]
    n = sum(1 for k in tr if k.startswith("q") and k[1:].isdigit())
    lim = s["inputs"]["limits"]
    out = [("convergence", convergence_figure(name, s, cv, rcv)),
           ("joint_angles", joint_figure(t, tr, "q", n, DEG, "joint angle (deg)", f"{name}: joint angles{paper_ref(name, 1)}",
                                         lambda i: (lim["q_min_deg"][i], lim["q_max_deg"][i]), "deg", False)),
           ("joint_velocities", joint_figure(t, tr, "qd", n, DEG, "joint velocity (deg/s)",
                                             f"{name}: joint velocities{paper_ref(name, 2)}",
                                             lambda i: (-lim["qdot_max_deg_s"][i], lim["qdot_max_deg_s"][i]), "deg/s", True)),
           ("joint_accelerations", joint_figure(t, tr, "qdd", n, DEG, "joint acceleration (deg/s$^2$)",
                                                f"{name}: joint accelerations",
                                                lambda i: (-lim["qddot_max_deg_s2"][i], lim["qddot_max_deg_s2"][i]),
                                                "deg/s^2", True))]
    if "tau1" in tr:
        model = "free-floating inverse dynamics" if s["inputs"]["mode"] == "free" else "fixed base"
        # Torque limits (limits.torque_max_Nm, null for a joint without one) drawn like the others.
        tmax = lim.get("torque_max_Nm")
        torque_limits = None if tmax is None else (lambda i: (None if tmax[i] is None else -tmax[i], tmax[i]))
        out.append(("joint_torques", joint_figure(t, tr, "tau", n, 1.0, "joint torque (N m)",
                                                  f"{name}: joint torques ({model}, no gravity)", torque_limits, "N m",
                                                  tmax is not None)))
    if s["inputs"]["mode"] == "free":
        target = target_attitude(s)
        note = None
        if target is not None and s.get("base_final_to_desired"):
            note = f"final attitude {s['base_final_to_desired']['attitude_error_deg']:.3g} deg from the target (CVODE)"
        out.append(("base_attitude", base_figure(name, t, tr, ("roll", "pitch", "yaw"), ("roll", "pitch", "yaw"),
                                                 "base attitude (deg)", f"{name}: UAV attitude{paper_ref(name, 3, 'a')}",
                                                 target["rpy_deg"] if target is not None else None, note)))
        base = s["inputs"]["base"]
        pos_target = base["desired"]["position_m"] if base.get("constrain_position") else None
        out.append(("base_position", base_figure(name, t, tr, ("px", "py", "pz"), ("x", "y", "z"),
                                                 "base CoM position (m, inertial)",
                                                 f"{name}: UAV position{paper_ref(name, 3, 'b')}", pos_target)))
    if s.get("end_effector"):
        out.append(("end_effector_path", end_effector_figure(name, tr, s["end_effector"])))
    return out


def main():
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 2
    d = sys.argv[1]
    try:
        figs = figures(d)
    except ValueError as e:
        print(f"plot_case: {e}", file=sys.stderr)
        return 1
    written = []
    for stem, fig in figs:
        save(fig, d, stem, written)
    print(f"plot_case: wrote {', '.join(written)} (PNG and SVG) into {d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
