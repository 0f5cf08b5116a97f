#!/usr/bin/python3
"""The robot and its drifting base in 3D, from an `aerom plan` output folder.

Usage: scripts/view_case.py DIR [DIR ...] [--robot URDF] [--instants N] [--no-video] [--fps F] [--max-video-s S]

Writes into each DIR:
  snapshots.png, snapshots.svg  the robot at N instants (default 8) overlaid, fainter = earlier, with
                                the base frame triads, the end-effector path and the target
  motion.mp4                    the motion (matplotlib + ffmpeg; motion.gif through Pillow without
                                ffmpeg), at real time or sped up to last at most S s (default 6)
  view.html                     the interactive page: open it in a browser (works offline)
The robot is the one the plan used (summary.json's robot_file), or --robot. See aerom.view: this
is its command line (aerom.view.main), as `python3 -m aerom.view` is.
"""
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(here, "..", "build", "python")))
import aerom.view  # noqa: E402

if __name__ == "__main__":
    sys.exit(aerom.view.main())
