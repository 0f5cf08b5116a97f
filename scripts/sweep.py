#!/usr/bin/python3
"""Run a study spec on Dask distributed: aerom.sweep from the command line.

Usage: scripts/sweep.py SPEC.yaml --out DIR [--scheduler tcp://HOST:8786] [--workers N]
                        [--in-process] [--retry-failed] [--quiet]
The spec schema and the output table: python/aerom/sweep.py (its docstring) and the README.
Uses the module from build/python unless aerom is installed.
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))

import aerom.sweep  # noqa: E402

if __name__ == "__main__":
    sys.exit(aerom.sweep.main())
