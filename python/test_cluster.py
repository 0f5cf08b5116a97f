#!/usr/bin/python3
"""aerom.sweep on a real Dask cluster: a scheduler and worker processes on 127.0.0.1 on free ports
(Debian's /usr/bin/dask), as a user runs one (scripts/dask-local-cluster.sh).

Checks: the cluster's table equals the in-process one bit for bit (timings aside); a worker that
cannot import aerom stops the study before any row (exit 2, naming the worker); a worker killed
(kill -9) mid-study loses nothing, each row is in the table once; a second study into a folder in
use is refused at once; pickled aerom.Case objects map over the cluster with the user's own
function. Every process the test starts is stopped by it.
"""
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import aerom
import aerom.sweep as sweep

SRC = os.environ["AEROM_SOURCE_DIR"]
PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(aerom.__file__)))
procs = []
sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # checks.py, after the build's aerom
from checks import check, tally  # noqa: E402


def start(args, env=None, cwd=None, log=None):
    p = subprocess.Popen(args, env=env, cwd=cwd, stdout=log or subprocess.DEVNULL, stderr=subprocess.STDOUT)
    procs.append(p)
    return p


def worker_env(with_aerom):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if with_aerom:
        env["PYTHONPATH"] = PYTHON_DIR
    return env


def start_worker(address, work, name, with_aerom=True):
    # --no-nanny: the worker is this one process, so kill -9 ends it for good.
    return start(["/usr/bin/dask", "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                  "--name", name, "--local-directory", os.path.join(work, name)],
                 env=worker_env(with_aerom), cwd="/", log=open(os.path.join(work, name + ".log"), "w"))


def wait_for(predicate, seconds, what):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    print(f"timed out waiting for {what}")
    return False


def results_lines(d):
    path = os.path.join(d, "results.csv")
    if not os.path.exists(path):
        return 0
    with open(path) as f:
        return max(0, len(f.read().splitlines()) - 1)


def sweep_cli(spec, out, address, extra=()):
    return [sys.executable, os.path.join(SRC, "scripts", "sweep.py"), spec, "--out", out, "--scheduler", address,
            "--quiet", *extra]


def start_slow_study(work, name, case, address, rows, wait_rows):
    """A payload study of `rows` rows (a 30 x 100 search of case 2, 3030 evaluations: about 0.06 s
    for one Case.plan() on 2 threads here), started in the background on the cluster; returns once
    `wait_rows` rows are in its table: (DIR, its log, the process)."""
    spec, out, log = (os.path.join(work, name + ext) for ext in (".yaml", "", ".log"))
    with open(spec, "w") as f:
        f.write(f"case: {case}\nset: {{search.particles: 30, search.iterations: 100, search.k_max: 1000}}\n"
                f"axes:\n  payload_kg: {{linspace: [0, 5, {rows}]}}\n")
    process = start(sweep_cli(spec, out, address), log=open(log, "w"))
    wait_for(lambda: results_lines(out) >= wait_rows, 120, f"{wait_rows} rows of {name}")
    return out, log, process


def plan_gamma(case):
    """A user's own function, mapped over pickled cases."""
    report = case.plan()
    return case.name, report.summary.cost.total


def main():
    from distributed import Client
    work = tempfile.mkdtemp(prefix="aerom-cluster-")
    try:
        scheduler_file = os.path.join(work, "scheduler.json")
        start(["/usr/bin/dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
               "--scheduler-file", scheduler_file], log=open(os.path.join(work, "scheduler.log"), "w"))
        if not wait_for(lambda: os.path.exists(scheduler_file) and os.path.getsize(scheduler_file) > 0, 30, "the scheduler"):
            check(False, "the scheduler started")
            return 1
        with open(scheduler_file) as f:
            address = json.load(f)["address"]
        good = [start_worker(address, work, f"good-{k}") for k in range(2)]
        client = Client(address, timeout="30s")
        client.wait_for_workers(2, timeout=60)

        case = os.path.join(SRC, "examples", "case2.yaml")
        spec = os.path.join(work, "spec.yaml")
        with open(spec, "w") as f:
            f.write(f"case: {case}\nset: {{search.particles: 6, search.iterations: 8}}\n"
                    "axes:\n  payload_kg: {linspace: [0, 5, 12]}\n  seed: [1, 2]\n")

        # 1. The cluster's table equals the in-process one, bit for bit.
        ref = sweep.run_study(spec, os.path.join(work, "ref"), in_process=True, progress=False)
        r = subprocess.run(sweep_cli(spec, os.path.join(work, "cluster"), address), capture_output=True, text=True)
        check(r.returncode == 0, f"sweep on the cluster exits 0 ({r.stderr.strip()})")
        ta = sweep.read_results(os.path.join(work, "ref")).drop(columns=sweep.TIMING_COLUMNS)
        tb = sweep.read_results(os.path.join(work, "cluster")).drop(columns=sweep.TIMING_COLUMNS)
        check(ref["ran"] == 24 and ta.equals(tb), "the cluster's table equals the in-process one (timings aside)")
        check(len(set(sweep.read_results(os.path.join(work, "cluster")).worker)) == 2, "both workers ran rows")

        # 2. A worker that cannot import aerom stops the study before any row.
        bad = start_worker(address, work, "bad", with_aerom=False)
        client.wait_for_workers(3, timeout=60)
        bad_address = [a for a, w in client.scheduler_info()["workers"].items() if w.get("name") == "bad"]
        r = subprocess.run(sweep_cli(spec, os.path.join(work, "refused"), address), capture_output=True, text=True)
        check(r.returncode == 2, f"a worker without aerom: exit 2 (got {r.returncode})")
        check(bool(bad_address) and bad_address[0] in r.stderr and "cannot import aerom" in r.stderr
              and "PYTHONPATH" in r.stderr and "Traceback" not in r.stderr,
              f"the error names the worker and the remedy ({r.stderr.strip()})")
        refused = os.path.join(work, "refused")
        check(not os.path.exists(os.path.join(refused, "results.csv")) and not os.path.exists(os.path.join(refused, "study.json")),
              "nothing recorded by the refused study")
        bad.kill()
        bad.wait()
        wait_for(lambda: len(client.scheduler_info()["workers"]) == 2, 30, "the bad worker to leave")

        # 2b. A worker without aerom that joins mid-study gets no row, and the study says so.
        late_dir, late_log, running = start_slow_study(work, "late", case, address, rows=80, wait_rows=1)
        late_bad = start_worker(address, work, "late-bad", with_aerom=False)
        client.wait_for_workers(3, timeout=60)
        rows_at_join = results_lines(late_dir)
        running.wait(timeout=300)
        check(rows_at_join < 80, f"the late worker joined mid-study ({rows_at_join} of 80 rows done then)")
        with open(late_log) as f:
            log = f.read()
        table = sweep.read_results(late_dir)
        late_address = [a for a, w in client.scheduler_info()["workers"].items() if w.get("name") == "late-bad"]
        check(running.returncode == 0 and len(table) == 80 and all(table.status == "ok"),
              f"a bad worker joining mid-study fails no row (exit {running.returncode}, {len(table)} rows)")
        check(bool(late_address) and f"worker {late_address[0]} cannot import aerom" in log and "it gets no row" in log,
              f"the late worker is named in a warning ({log.strip()})")
        check(all(w.split(":")[-1] != str(late_bad.pid) for w in table.worker), "no row ran on the late worker")
        late_bad.kill()
        late_bad.wait()
        wait_for(lambda: len(client.scheduler_info()["workers"]) == 2, 30, "the late worker to leave")

        # 3. kill -9 of a worker mid-study: its rows run elsewhere, each row once; and a second
        #    study into the folder meanwhile is refused at once.
        killed, killed_log, running = start_slow_study(work, "killed", case, address, rows=60, wait_rows=2)
        lines_at_kill = results_lines(killed)
        os.kill(good[0].pid, signal.SIGKILL)
        good[0].wait()
        second = subprocess.run(sweep_cli(os.path.join(work, "killed.yaml"), killed, address), capture_output=True, text=True)
        check(second.returncode == 2 and "another study is running in it" in second.stderr,
              f"a second study into the folder in use is refused ({second.returncode}, {second.stderr.strip()})")
        running.wait(timeout=300)
        with open(killed_log) as f:
            log = f.read()
        check(running.returncode == 0, f"the study survives a killed worker (exit {running.returncode}: {log.strip()})")
        table = sweep.read_results(killed)
        with open(os.path.join(killed, "results.csv")) as f:
            raw = f.read().splitlines()
        check(lines_at_kill < 60, f"the worker was killed mid-study ({lines_at_kill} of 60 rows done)")
        check(len(raw) == 61 and sorted(table.row) == list(range(60)) and all(table.status == "ok"),
              f"every row once, all ok ({len(raw) - 1} lines, statuses {sorted(set(table.status))})")

        # 4. Pickled cases with the user's own function (the README's example).
        cases = [aerom.load_case(os.path.join(SRC, "examples", c + ".yaml")) for c in ("case2", "case3")]
        heavy = cases[0].with_robot(cases[0].robot.with_payload(2.0))
        futures = client.map(plan_gamma, cases + [heavy], pure=False)
        remote = client.gather(futures)
        local = [plan_gamma(pickle.loads(pickle.dumps(c))) for c in cases + [heavy]]
        here = [plan_gamma(c) for c in cases + [heavy]]
        check(remote == here and local == here, f"client.map over pickled cases: {remote} vs {here}")
        check(remote[2][1] != remote[0][1], "the payload edit travels with the pickled case")
        client.close()
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        shutil.rmtree(work, ignore_errors=True)
    return tally()


if __name__ == "__main__":
    sys.exit(main())
