#!/usr/bin/python3
"""Benchmark of aerom.sweep on this machine (issue: studies at scale).

1. The start-up of the study's LocalCluster (aerom.sweep.local_cluster, single-threaded workers),
   its workers started each way multiprocessing can: forkserver (the study's), spawn and fork. Each
   is timed in a new interpreter that has imported aerom.sweep and distributed, from the call to
   the first task run: what a `scripts/sweep.py` run pays.
2. The 100-row payload sweep of case 2 (examples/studies/payload.yaml): wall time in one process
   (`in_process=True`), on the LocalCluster (start-up included: the first cluster of this process)
   and on one already up (the `--scheduler` path), and the speedups; and the start-up of that
   second cluster, its workers forked from the fork server the first one started.
3. Dask overhead per row: a trivial row (returns at once) mapped over N rows on that cluster, wall
   time per row once it is up.
4. The machine's ceiling for the speedup: the same rows split over plain forked processes (no
   Dask, no scheduler, no start-up beyond a fork), against all rows in one forked process; and the
   start-up that the goal (1.7x with start-up, within 5 s) would allow at that ceiling, whatever a
   row costs, beside the study's measured start-up.
5. The same sweep end to end, as a user runs it: `scripts/sweep.py` in a new interpreter (imports,
   cluster start-up and shutdown included), `--in-process` against `--workers N`.
Usage: bench/bench_sweep.py [--workers N] [--rows 1000]
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYTHON_DIR = os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python"))
sys.path.insert(0, PYTHON_DIR)

import aerom.sweep as sweep  # noqa: E402

# A new interpreter timing one cluster's start-up (startup_seconds).
STARTUP = """import sys
sys.path.insert(0, sys.argv[1])
import bench_sweep
cluster, client, seconds = bench_sweep.timed_cluster(int(sys.argv[2]), sys.argv[3])
print(seconds)
client.close()
cluster.close()
"""


def trivial(i):
    return i


def timed_cluster(workers, method="forkserver"):
    """(cluster, client, seconds): a study's LocalCluster, from the call to a first task run on
    every worker."""
    from distributed import Client
    t0 = time.monotonic()
    cluster = sweep.local_cluster(workers, method)
    client = Client(cluster)
    client.run(lambda: __import__("aerom.sweep"))
    return cluster, client, time.monotonic() - t0


def startup_seconds(workers, method):
    """timed_cluster's start-up in a new interpreter (with aerom.sweep imported, as in sweep.py)."""
    out = subprocess.run([sys.executable, "-c", STARTUP, os.path.dirname(os.path.abspath(__file__)), str(workers), method],
                         check=True, capture_output=True, text=True, env={**os.environ, "AEROM_PYTHON_DIR": PYTHON_DIR}).stdout
    return float(out.split()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--rows", type=int, default=1000)
    a = ap.parse_args()
    cold = {}
    for method in ("forkserver", "spawn", "fork"):
        cold[method] = startup_seconds(a.workers, method)
        print(f"LocalCluster of {a.workers} workers, {method}: start-up {cold[method]:.2f} s")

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
        from distributed import as_completed
        running, client, later = timed_cluster(a.workers)
        t = time.monotonic()
        s3 = sweep.run_study(spec, os.path.join(work, "running"), scheduler=running.scheduler_address, progress=False)
        up = time.monotonic() - t
        t = time.monotonic()
        for f in as_completed(client.map(trivial, range(a.rows), pure=False)):
            f.result()
        per_row = (time.monotonic() - t) / a.rows
        client.close()
        running.close()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"payload sweep, {s1['rows']} rows of case 2 (paper formulation): one process {one:.2f} s, "
          f"LocalCluster of {a.workers} workers {many:.2f} s (start-up included): {one / many:.2f}x"
          f"{'' if s1['failed'] == s2['failed'] == s3['failed'] == 0 else ' (FAILED ROWS)'}")
    print(f"a later LocalCluster of this process (the fork server up): start-up {later:.2f} s")
    print(f"the same on a LocalCluster already up (--scheduler): {up:.2f} s: {one / up:.2f}x")
    print(f"Dask overhead per row on that cluster: trivial row {1e3 * per_row:.2f} ms ({a.rows} rows)")
    serial, split = plain_processes(spec, 1), plain_processes(spec, a.workers)
    ceiling = serial / split
    print(f"the same rows in plain forked processes (no Dask): 1 process {serial:.2f} s, {a.workers} processes "
          f"{split:.2f} s: {ceiling:.2f}x (the ceiling on this machine)")
    # The goal (1.7x, start-up included, within 5 s) at any row cost: the rows take at least T1/c
    # on the cluster (c the ceiling), so T = S + T1/c at best; T1 >= 1.7 T and T <= 5 s then need
    # the start-up S <= 5 (1 - 1.7/c).
    budget = 5 * (1 - 1.7 / ceiling)
    print(f"start-up that 1.7x within 5 s allows at any row cost, at that ceiling: 5 (1 - 1.7/{ceiling:.2f}) = "
          f"{budget:.2f} s; the study's LocalCluster starts in {cold['forkserver']:.2f} s"
          f"{' (over it)' if cold['forkserver'] > budget else ''}")
    cli_one, cli_many = command_seconds(spec, ["--in-process"]), command_seconds(spec, ["--workers", str(a.workers)])
    print(f"scripts/sweep.py end to end: --in-process {cli_one:.2f} s, --workers {a.workers} {cli_many:.2f} s: "
          f"{cli_one / cli_many:.2f}x")
    return 0


def command_seconds(spec, options):
    """Wall time of `scripts/sweep.py SPEC --out NEW --quiet OPTIONS` in a new interpreter."""
    work = tempfile.mkdtemp(prefix="aerom_bench_sweep_")
    try:
        t = time.monotonic()
        subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "sweep.py"), spec, "--out", os.path.join(work, "out"),
                        "--quiet"] + options, check=True, capture_output=True, env={**os.environ, "AEROM_PYTHON_DIR": PYTHON_DIR})
        return time.monotonic() - t
    finally:
        shutil.rmtree(work, ignore_errors=True)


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
