"""Imported once by the fork server that aerom.sweep's LocalCluster workers are forked from, never
by a study's own process (aerom.sweep.start_worker_server). It imports what a worker needs as it
starts, so that no worker imports it again: distributed, aerom.sweep, and the packages whose
versions a worker reports to the scheduler when it registers (NumPy, pandas and lz4:
distributed.versions; pandas the slowest of them). The server must have no thread but its own
when it forks (python/test_sweep.py checks it)."""
import os

# pandas imports numexpr, which starts a thread pool (one thread per core) unless told otherwise. A
# worker runs one row at a time and calls no numexpr.
os.environ["NUMEXPR_NUM_THREADS"] = "1"

import distributed  # noqa: E402,F401
import numpy  # noqa: E402,F401
import pandas  # noqa: E402,F401

try:
    import lz4  # noqa: F401
except ImportError:  # optional in distributed too
    pass

import aerom.sweep  # noqa: E402,F401
