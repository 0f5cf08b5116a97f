#!/usr/bin/python3
"""The robot and its drifting base in 3D, from an `aerom plan` output folder.

Usage: scripts/view_case.py DIR [DIR ...] [--robot URDF] [--instants N] [--no-video] [--fps F] [--max-video-s S]

Writes into each DIR:
  snapshots.png, snapshots.svg  the robot at N instants (default 8) overlaid, fainter = earlier, with
                                the base frame triads, the end-effector path and the target
  motion.mp4                    the motion (matplotlib + ffmpeg; motion.gif through Pillow without
                                ffmpeg), at real time or sped up to last at most S s (default 6)
  view.html                     the interactive page: open it in a browser (works offline)
The robot is the one the plan used (summary.json's robot_file), or --robot. See aerom.view.
"""
import argparse
import os
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(here, "..", "build", "python")))
import aerom.view  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", metavar="DIR", help="a plan folder written by `aerom plan --out DIR`")
    ap.add_argument("--robot", help="the URDF (default: the one recorded in DIR/summary.json)")
    ap.add_argument("--instants", type=int, default=8, help="snapshots drawn (2..50, default 8)")
    ap.add_argument("--no-video", action="store_true", help="skip motion.mp4")
    ap.add_argument("--fps", type=int, default=12, help="video frames per second (1..60, default 12)")
    ap.add_argument("--max-video-s", type=float, default=6.0,
                    help="speed the video up so that it lasts at most this long (s, default 6)")
    a = ap.parse_args()
    if not 1 <= a.fps <= 60:
        ap.error("--fps: must be in [1, 60]")
    if not (0.5 <= a.max_video_s <= 600):
        ap.error("--max-video-s: must be in [0.5, 600]")
    status = 0
    for d in a.dirs:
        if not os.path.isdir(d):
            print(f"view_case: error: {d}: not a folder", file=sys.stderr)
            status = 2
            continue
        start = time.perf_counter()
        try:
            w = aerom.view.write_views(d, robot_file=a.robot, instants=a.instants, video=not a.no_video,
                                       fps=a.fps, max_video_s=a.max_video_s)
        except aerom.view.ViewError as e:
            print(f"view_case: error: {e}", file=sys.stderr)
            status = 2
            continue
        video = f", {os.path.basename(w['video'][0])} (x{w['video'][1]:.3g})" if "video" in w else ""
        print(f"{d}: snapshots.png/.svg ({len(w['snapshots'])} instants){video}, view.html "
              f"in {time.perf_counter() - start:.1f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
