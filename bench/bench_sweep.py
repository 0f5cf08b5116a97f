#!/usr/bin/python3
"""Benchmark of aerom.sweep on this machine (issue: studies at scale).

1. Dask overhead per row: a trivial row (returns at once) mapped over N rows on the study's
   LocalCluster (aerom.sweep.local_cluster: single-threaded forked workers), wall time per row
   after the cluster is up; and the start-up time of that cluster, spawned and forked.
2. The 100-row payload sweep of case 2 (examples/studies/payload.yaml): wall time in one process
   (`in_process=True`), on the LocalCluster (start-up included) and on one already up (the
   `--scheduler` path), and the speedups.
3. The machine's ceiling for that speedup: the same rows split over plain forked processes (no
   Dask, no scheduler, no start-up beyond a fork), against all rows in one forked process.
Usage: bench/bench_sweep.py [--workers N] [--rows 1000]
"""
import argparse
import os
import shutil
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))

import aerom.sweep as sweep  # noqa: E402


def trivial(i):
    return i


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--rows", type=int, default=1000)
    a = ap.parse_args()
    from distributed import Client, as_completed
    for method in ("spawn", "fork"):  # start-up of the same cluster, workers spawned or forked
        t0 = time.monotonic()
        cluster = sweep.local_cluster(a.workers, method)
        client = Client(cluster)
        client.run(lambda: __import__("aerom.sweep"))
        startup = time.monotonic() - t0
        if method == "spawn":
            client.close()
            cluster.close()
            print(f"LocalCluster of {a.workers} workers, spawned: start-up {startup:.2f} s")
    t1 = time.monotonic()
    for f in as_completed(client.map(trivial, range(a.rows), pure=False)):
        f.result()
    per_row = (time.monotonic() - t1) / a.rows
    client.close()
    cluster.close()
    print(f"LocalCluster of {a.workers} workers, forked: start-up {startup:.2f} s; trivial row: {1e3 * per_row:.2f} ms "
          f"per row ({a.rows} rows)")

    spec = os.path.join(ROOT, "examples", "studies", "payload.yaml")
    sweep.versions()  # imports pandas (about 0.8 s) here, so neither timed run pays it
    work = tempfile.mkdtemp(prefix="aerom_bench_sweep_")
    try:
        t = time.monotonic()
        s1 = sweep.run_study(spec, os.path.join(work, "one"), in_process=True, progress=False)
        one = time.monotonic() - t
        t = time.monotonic()
        s2 = sweep.run_study(spec, os.path.join(work, "cluster"), workers=a.workers, progress=False)
        many = time.monotonic() - t
        # The same on a cluster that is already up (`--scheduler ADDRESS`): no start-up.
        from distributed import Client as _Client
        running = sweep.local_cluster(a.workers)
        _Client(running).close()
        t = time.monotonic()
        s3 = sweep.run_study(spec, os.path.join(work, "running"), scheduler=running.scheduler_address, progress=False)
        up = time.monotonic() - t
        running.close()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"payload sweep, {s1['rows']} rows of case 2 (paper formulation): one process {one:.2f} s, "
          f"LocalCluster of {a.workers} workers {many:.2f} s (start-up included): {one / many:.2f}x"
          f"{'' if s1['failed'] == s2['failed'] == s3['failed'] == 0 else ' (FAILED ROWS)'}")
    print(f"the same on a LocalCluster already up (--scheduler): {up:.2f} s: {one / up:.2f}x")
    serial, split = plain_processes(spec, 1), plain_processes(spec, a.workers)
    print(f"the same rows in plain forked processes (no Dask): 1 process {serial:.2f} s, {a.workers} processes "
          f"{split:.2f} s: {serial / split:.2f}x (the ceiling on this machine)")
    return 0


def _rows_in_child(spec, rows):
    for i, p in rows:
        r = sweep.run_row(spec["case_path"], i, p, spec["threads_per_row"], spec["set"])
        if r["status"] != "ok":
            raise SystemExit(f"row {i}: {r['error']}")


def plain_processes(spec_path, n):
    """Wall time of the study's rows split round-robin over n forked processes, started at once."""
    import multiprocessing
    spec = sweep.load_spec(spec_path)
    rows = list(enumerate(sweep.expand(spec)))
    sweep.run_row(spec["case_path"], 0, rows[0][1], spec["threads_per_row"], spec["set"])  # warm, then fork
    ctx = multiprocessing.get_context("fork")
    t = time.monotonic()
    procs = [ctx.Process(target=_rows_in_child, args=(spec, rows[k::n])) for k in range(n)]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
    if any(p.exitcode != 0 for p in procs):
        raise SystemExit("bench_sweep: a plain process failed")
    return time.monotonic() - t


if __name__ == "__main__":
    sys.exit(main())
