#!/usr/bin/python3
"""Every figure of scripts/plot_case.py, on plans of the eleven examples (what scripts/run-cases.sh
draws) and of a one-joint arm (tests/data/case-one-joint.yaml), read at a glance:
  - no two tick labels of a y axis alike (a log axis over a flat curve labelled all six 8.0396e2);
  - no legend box over a plotted point (of any axes of the figure);
  - every legend entry drawn in the figure with the same colour, line style and marker (limit
    lines were drawn in each joint's colour while the legend showed grey).
And scripts/integrator_work_precision.py, whose figure the main job draws, names a failed aerom run.
Usage (ctest): test_figures.py AEROM_EXECUTABLE, with AEROM_SOURCE_DIR set.
"""
import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SRC = os.environ["AEROM_SOURCE_DIR"]
sys.path.insert(0, os.path.join(SRC, "scripts"))
import plot_case  # noqa: E402

CASES = [(c, os.path.join(SRC, "examples", c + ".yaml"))
         for c in ["case1", "case2", "case3", "case2-general", "case3-general", "case2-zero", "case3-slow", "case4-ee",
                   "case4-ee-general", "case5-collision", "case6-torque"]]
# The least arm: its joint figures have one panel (a second, empty one failed to draw).
CASES.append(("one-joint", os.path.join(SRC, "tests", "data", "case-one-joint.yaml")))
sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # checks.py, after the build's aerom
from checks import check, tally  # noqa: E402


def line_style(line):
    return (mcolors.to_rgba(line.get_color(), line.get_alpha()), line.get_linestyle(), line.get_marker())


def drawn_points(fig):
    """Display coordinates of every plotted point inside its axes (lines and scatter offsets)."""
    pts = []
    for ax in fig.axes:
        box = ax.get_window_extent()
        for ln in ax.get_lines():
            x, y = ln.get_xdata(orig=False), ln.get_ydata(orig=False)
            if len(x) == 0:
                continue
            tr = ln.get_transform()
            xy = tr.transform(np.column_stack([np.asarray(x, float), np.asarray(y, float)]))
            pts.append(xy[(xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)])
    return np.vstack(pts) if pts else np.zeros((0, 2))


def check_figure(case, stem, fig):
    fig.canvas.draw()
    where = f"{case}/{stem}"
    for k, ax in enumerate(fig.axes):
        lo, hi = sorted(ax.get_ylim())
        labels = [t.get_text() for t in ax.get_yticklabels(which="both")
                  if t.get_visible() and t.get_text() and lo <= t.get_position()[1] <= hi]
        check(len(labels) == len(set(labels)), f"{where} axes {k}: y tick labels repeat: {labels}")
    points = drawn_points(fig)
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)
    drawn = {line_style(ln) for ax in fig.axes for ln in ax.get_lines() if len(ln.get_xdata()) > 0}
    for lg in legends:
        box = lg.get_window_extent()
        inside = ((points[:, 0] > box.x0) & (points[:, 0] < box.x1) & (points[:, 1] > box.y0) & (points[:, 1] < box.y1))
        check(not inside.any(), f"{where}: the legend covers {int(inside.sum())} plotted points")
        for handle, text in zip(lg.legend_handles if hasattr(lg, "legend_handles") else lg.legendHandles, lg.get_texts()):
            if not hasattr(handle, "get_linestyle") or not hasattr(handle, "get_marker"):
                continue  # a scatter's or a patch's handle: its artist is the same object's style
            check(line_style(handle) in drawn, f"{where}: legend entry '{text.get_text()}' is drawn nowhere in its style "
                                               f"{line_style(handle)}")


def main():
    aerom = sys.argv[1]
    work = tempfile.mkdtemp(prefix="aerom-figures-")
    try:
        for case, path in CASES:
            out = os.path.join(work, case)
            r = subprocess.run([aerom, "plan", path, "--out", out, "--quiet"],
                               capture_output=True, text=True)
            if r.returncode != 0:
                check(False, f"{case}: plan failed: {r.stderr}")
                continue
            figures = plot_case.figures(out)
            stems = [s for s, _ in figures]
            check(stems[:4] == ["convergence", "joint_angles", "joint_velocities", "joint_accelerations"],
                  f"{case}: the figures {stems}")
            for stem, fig in figures:
                check_figure(case, stem, fig)
                if case == "one-joint" and stem.startswith("joint_"):
                    titles = [ax.get_title().split("\n")[0] for ax in fig.axes]
                    check(titles == ["(a) joint 1"], f"{case}: {stem} panels {titles}")
                if case == "case6-torque" and stem == "joint_torques":
                    # The torque limits are drawn: +-0.3 N m as horizontal lines in every panel.
                    for ax in fig.axes:
                        levels = {round(float(line.get_ydata()[0]), 12) for line in ax.get_lines()
                                  if len(line.get_ydata()) > 0 and len(set(map(float, line.get_ydata()))) == 1}
                        check({0.3, -0.3} <= levels, f"{case}: joint_torques panel '{ax.get_title()}' draws the limits ({levels})")
                plt.close(fig)
        # The integrator study with a robot aerom refuses: exit 1, the reason named, no traceback.
        study = os.path.join(SRC, "scripts", "integrator_work_precision.py")
        r = subprocess.run(["/usr/bin/python3", study, "--aerom", aerom, "--robot", os.path.join(work, "none.urdf"),
                            "--out", os.path.join(work, "study")], capture_output=True, text=True)
        check(r.returncode == 1 and "none.urdf" in r.stderr and "integrator_work_precision: error: aerom simulate"
              in r.stderr and "Traceback" not in r.stderr, f"the study's failed simulate named ({r.stderr.strip()})")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return tally()


if __name__ == "__main__":
    sys.exit(main())
