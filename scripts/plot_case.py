#!/usr/bin/python3
"""Figures like the paper's Figs. 6-16 from an `aerom plan` output folder.

Usage: scripts/plot_case.py DIR
Writes DIR/convergence.png, DIR/joint_angles.png, DIR/joint_velocities.png, DIR/base_attitude.png,
DIR/base_position.png (joint and attitude angles in degrees, as the paper plots them).
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    return {h: data[:, i] for i, h in enumerate(header)}


def joint_panels(t, cols, data, ylabel, title, path):
    n = len(cols)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=False)
    halves = [cols[: (n + 1) // 2], cols[(n + 1) // 2:]]
    for ax, part in zip(axes, halves):
        for c in part:
            ax.plot(t, data[c] * 180.0 / math.pi, label=c)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def single_panel(t, cols, data, ylabel, title, path):
    fig, ax = plt.subplots(figsize=(6, 4))
    for c in cols:
        ax.plot(t, data[c], label=c)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    d = sys.argv[1]
    for f in ("summary.json", "trajectory.csv", "convergence.csv"):
        if not os.path.isfile(os.path.join(d, f)):
            print(f"plot_case: {d}: missing {f} (run aerom plan first)", file=sys.stderr)
            return 1
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    name = s["case"]
    tr = read_csv(os.path.join(d, "trajectory.csv"))
    cv = read_csv(os.path.join(d, "convergence.csv"))
    t = tr["t"]
    n = sum(1 for k in tr if k.startswith("q") and k[1:].isdigit())

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(cv["iteration"], cv["best"], "b-")
    ax.set_xlabel("iteration")
    ax.set_ylabel("best fitness")
    ax.set_title(f"{name}: HPSO convergence (stop: {s['search']['stop_reason']}, "
                 f"{s['search']['iterations']} iterations)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "convergence.png"), dpi=110)
    plt.close(fig)

    joint_panels(t, [f"q{i}" for i in range(1, n + 1)], tr, "joint angle (deg)", f"{name}: joint angles",
                 os.path.join(d, "joint_angles.png"))
    joint_panels(t, [f"qd{i}" for i in range(1, n + 1)], tr, "joint velocity (deg/s)", f"{name}: joint velocities",
                 os.path.join(d, "joint_velocities.png"))

    single_panel(t, ("roll", "pitch", "yaw"), tr, "base attitude (deg), R = Rz(yaw) Ry(pitch) Rx(roll)",
                 f"{name}: UAV attitude", os.path.join(d, "base_attitude.png"))
    single_panel(t, ("px", "py", "pz"), tr, "base CoM position (m), inertial", f"{name}: UAV position",
                 os.path.join(d, "base_position.png"))
    print(f"plot_case: wrote 5 PNGs into {d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
