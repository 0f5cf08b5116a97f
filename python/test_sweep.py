#!/usr/bin/python3
"""Tests of aerom.sweep (run by ctest with PYTHONPATH set to the package's folder): a 2-worker
LocalCluster study gives the table the in-process run gives, a rerun skips the done rows, a
failing row is recorded with its error, and bad specs are refused naming the field."""
import json
import math
import os
import shutil
import sys
import tempfile

import aerom.sweep as sweep

SRC = os.environ["AEROM_SOURCE_DIR"]
sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # checks.py, after the build's aerom
from checks import check, tally  # noqa: E402


def write(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path


def fork_servers():
    """{pid: thread count} of this process's multiprocessing fork servers (Linux /proc)."""
    out = {}
    for d in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{d}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{d}/cmdline") as f:
                cmd = f.read()
            if ppid == os.getpid() and "multiprocessing.forkserver" in cmd:
                out[int(d)] = len(os.listdir(f"/proc/{d}/task"))
        except (OSError, ValueError, IndexError):
            continue  # gone meanwhile
    return out


def main():
    work = tempfile.mkdtemp(prefix="aerom_sweep_")
    try:
        case = os.path.join(SRC, "examples", "case2.yaml")
        spec = write(os.path.join(work, "tiny.yaml"), f"""case: {case}
set: {{search.particles: 6, search.iterations: 5}}
axes:
  payload_kg: [0, 3]
  cost.gamma2: [1.0, -1.0]
""")
        # In-process reference, then the same spec on a 2-worker LocalCluster.
        a = sweep.run_study(spec, os.path.join(work, "a"), in_process=True, progress=False)
        b = sweep.run_study(spec, os.path.join(work, "b"), workers=2, progress=False)
        check(a["ran"] == 4 and b["ran"] == 4, f"4 rows each: {a} {b}")
        # The workers came from one fork server, which has no thread but its own (it forks them).
        servers = fork_servers()
        check(list(servers.values()) == [1], f"one single-threaded fork server: {servers}")
        ta = sweep.read_results(os.path.join(work, "a")).drop(columns=sweep.TIMING_COLUMNS)
        tb = sweep.read_results(os.path.join(work, "b")).drop(columns=sweep.TIMING_COLUMNS)
        check(list(ta.columns) == list(tb.columns), "same columns")
        check(ta.equals(tb), "the cluster's table equals the in-process one (bit for bit, timings aside):\n"
              f"{ta.compare(tb) if ta.shape == tb.shape else (ta.shape, tb.shape)}")
        # The two rows with a negative weight fail with the field-naming error; the others plan.
        ok = ta[ta.status == "ok"]
        bad = ta[ta.status == "error"]
        check(len(ok) == 2 and len(bad) == 2, f"2 ok, 2 failed: {ta[['row', 'status', 'error']]}")
        check(all("cost.gamma2: must be >= 0" in e for e in bad.error), f"the error names the field: {list(bad.error)}")
        check(all(ok.limits_respected) and all(ok.verdict == "reached"), "the ok rows are reached plans")
        heavy = ok[ok.payload_kg == 3].final_attitude_deg.iloc[0]
        light = ok[ok.payload_kg == 0].final_attitude_deg.iloc[0]
        check(heavy > light, f"a 3 kg payload turns the base more: {heavy} vs {light}")
        # The angle turned through bounds every attitude change on the way (a geodesic is no longer
        # than the path): to the quadrature's and CVODE's rounding.
        check(all(ok.angle_turned_deg >= ok.peak_attitude_deg * (1 - 1e-6)) and all(ok.angle_turned_deg > 0),
              f"angle turned >= peak attitude change: {ok[['angle_turned_deg', 'peak_attitude_deg']]}")
        # Without collision constraints or torque limits those columns are empty; the torque peaks are there.
        check(ok.clearance_m.isna().all() and ok.collision_respected.isna().all() and ok.torque_respected.isna().all(),
              f"no clearance or torque verdict without their constraints: {ok[['clearance_m', 'torque_respected']]}")
        peaks = [json.loads(v) for v in ok.peak_torque_Nm]
        check(all(len(p) == 6 and all(math.isfinite(t) and t > 0 for t in p) for p in peaks), f"six torque peaks per row: {peaks}")
        # A collision case with torque limits: the row carries the 1 ms check's clearance and the verdicts.
        # (hex3, a 3-joint arm, whose straight line passes 9.6 mm from the ball: a light plan, also
        # under the sanitizers.)
        col_case = write(os.path.join(work, "col.yaml"), f"""robot: {SRC}/tests/data/hex3.urdf
mode: free
q0_deg: [0, 10, 0]
qf_deg: [60, 40, 30]
T_s: 5
limits: {{q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 60, torque_max_Nm: 0.005}}
trajectory: {{formulation: general, degree: 8}}
constraints: {{collision: {{margin_m: 0.02}}}}
obstacles: [{{sphere: {{radius_m: 0.09, position_m: [0.3, 0.15, -0.2]}}}}]
refine: {{candidates: 0, late_starts: 0, random_starts: 0}}
""")
        col_spec = write(os.path.join(work, "col-study.yaml"), f"case: {col_case}\naxes:\n  seed: [1]\n")
        sweep.run_study(col_spec, os.path.join(work, "col"), in_process=True, progress=False)
        col = sweep.read_results(os.path.join(work, "col"))
        check(list(col.status) == ["ok"], f"the collision row plans: {list(col.error)}")
        row = col.iloc[0]
        check(row.clearance_m >= 0.02 and row.collision_respected and row.clearance_pair != "", f"clearance {row.clearance_m} "
              f"({row.clearance_pair}), respected {row.collision_respected}")
        check(bool(row.torque_respected) and max(json.loads(row.peak_torque_Nm)) <= 0.005,
              f"torque limits respected: {row.peak_torque_Nm}")
        # Resume: a rerun runs nothing; --retry-failed runs the failed rows again (and they fail again).
        again = sweep.run_study(spec, os.path.join(work, "b"), workers=2, progress=False)
        check(again["ran"] == 0, f"rerun runs nothing: {again}")
        check(again["failed_before"] == 2 and again["skipped"] == 2, f"failed rows are not counted done: {again}")
        code = sweep.main([spec, "--out", os.path.join(work, "b"), "--workers", "2", "--quiet"])
        check(code == 1, f"exit status 1 while failed rows remain (got {code})")
        retry = sweep.run_study(spec, os.path.join(work, "a"), in_process=True, retry_failed=True, progress=False)
        check(retry["ran"] == 2 and retry["failed"] == 2, f"retry runs the 2 failed rows: {retry}")
        with open(os.path.join(work, "a", "results.csv")) as f:
            lines = f.read().splitlines()
        check(len(lines) == 5, f"results.csv: a header and one line per row after a retry (got {len(lines)} lines)")
        check(len(sweep.read_results(os.path.join(work, "a"))) == 4, "the table keeps one row per study row")
        # A study folder from an earlier aerom, whose table lacks a column added since, is named as such.
        old = os.path.join(work, "a-old")
        shutil.copytree(os.path.join(work, "a"), old)
        import csv
        with open(os.path.join(old, "results.csv"), newline="") as f:
            rows = list(csv.reader(f))
        drop = rows[0].index("angle_turned_deg")
        with open(os.path.join(old, "results.csv"), "w", newline="") as f:
            csv.writer(f).writerows([r[:drop] + r[drop + 1:] for r in rows])
        try:
            sweep.run_study(spec, old, in_process=True, progress=False)
            check(False, "a table without angle_turned_deg was resumed")
        except sweep.StudyError as e:
            check("written by an earlier aerom, without the column(s) angle_turned_deg" in str(e) and "--restart" in str(e), str(e))
        # `python3 -m aerom.sweep` is the same command (it had run nothing and exited 0): a rerun of
        # the done study "a" in a separate interpreter says so, without runpy's warning.
        import subprocess
        r = subprocess.run([sys.executable, "-m", "aerom.sweep", spec, "--out", os.path.join(work, "a"), "--in-process",
                            "--quiet"], capture_output=True, text=True)
        check(r.returncode == 1 and "4 rows: 0 run (0 failed), 2 already done, 2 failed before" in r.stdout
              and "RuntimeWarning" not in r.stderr, f"python3 -m aerom.sweep: {r.returncode} {r.stdout!r} {r.stderr!r}")
        # A folder holding another study is refused.
        other = write(os.path.join(work, "other.yaml"), f"case: {case}\naxes:\n  payload_kg: [1]\n")
        try:
            sweep.run_study(other, os.path.join(work, "a"), in_process=True, progress=False)
            check(False, "another study into the same folder was accepted")
        except sweep.StudyError as e:
            check("holds another study" in str(e) and "the spec" in str(e), str(e))
        # The study's identity includes its base case's contents: an edited case is refused.
        own_case = os.path.join(work, "case2.yaml")
        with open(case) as f:
            text = f.read()
        write(own_case, text.replace("robot: robots/", f"robot: {SRC}/examples/robots/"))
        edited = write(os.path.join(work, "edited.yaml"), f"case: {own_case}\nset: {{search.iterations: 2, search.particles: 6}}\n"
                       "axes:\n  payload_kg: [0]\n")
        first = sweep.run_study(edited, os.path.join(work, "e"), in_process=True, progress=False)
        write(own_case, text.replace("robot: robots/", f"robot: {SRC}/examples/robots/").replace("T_s: 20", "T_s: 5"))
        try:
            sweep.run_study(edited, os.path.join(work, "e"), in_process=True, progress=False)
            check(False, "a rerun after editing the base case was accepted")
        except sweep.StudyError as e:
            check("the base case file changed" in str(e) and "--restart" in str(e), str(e))
        fresh = sweep.run_study(edited, os.path.join(work, "e"), in_process=True, progress=False, restart=True)
        check(first["ran"] == 1 and fresh["ran"] == 1 and fresh["skipped"] == 0, f"--restart runs it afresh: {fresh}")
        # A folder locked by a running study is refused at once.
        lock = sweep._Lock(os.path.join(work, "e"))
        try:
            sweep.run_study(edited, os.path.join(work, "e"), in_process=True, progress=False)
            check(False, "a second study into a locked folder was accepted")
        except sweep.StudyError as e:
            check("another study is running in it" in str(e), str(e))
        finally:
            lock.release()
        # Bad spec files and folder states: one line naming the file, exit 2, no traceback.
        latin1 = os.path.join(work, "latin1.yaml")
        with open(latin1, "wb") as f:
            f.write(f"case: {case}\naxes:\n  payload_kg: [1]\n# caf\xe9\n".encode("latin-1"))
        a_file = write(os.path.join(work, "a-file"), "x")
        os.makedirs(os.path.join(work, "corrupt"))
        write(os.path.join(work, "corrupt", "study.json"), "{not json")
        foreign = os.path.join(work, "notes")
        os.makedirs(foreign)
        write(os.path.join(foreign, "results.csv"), "a user's own table\n")
        for argv, want in [([latin1, "--out", os.path.join(work, "x1")], "not UTF-8"),
                           ([spec, "--out", foreign], "not a study folder (1 entries, no study.json)"),
                           ([spec, "--out", foreign, "--restart"], "not a study folder"),
                           ([spec, "--out", a_file], "names a file, not a folder"),
                           ([spec, "--out", os.path.join(work, "corrupt")], "not a study record")]:
            import contextlib
            import io
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                code = sweep.main(argv + ["--in-process", "--quiet"])
            check(code == 2 and want in err.getvalue() and "Traceback" not in err.getvalue(),
                  f"{want}: exit 2 and one line ({code}, {err.getvalue().strip()})")
        check(os.listdir(foreign) == ["results.csv"] and open(os.path.join(foreign, "results.csv")).read()
              == "a user's own table\n", f"a folder aerom did not make is left as it was ({os.listdir(foreign)})")
        # Bad specs name the field.
        for text, want in [
            (f"case: {case}\naxes:\n  payload_kg: [1]\n  payload_kg: [2]\n", "duplicate key 'payload_kg'"),
            (f"case: {case}\naxes:\n  payload_kg: [1]\ncolour: red\n", "colour: unknown key"),
            (f"case: {case}\naxes:\n  body.x.mass: [1]\n", "axes.body.x.mass: expected body.INDEX.FIELD"),
            (f"case: {case}\naxes:\n  payload_kg: []\n", "axes.payload_kg: expected a non-empty list"),
            (f"case: {case}\nsampling: random\naxes:\n  payload_kg: {{low: 0, high: 5}}\n", "draws: expected an integer"),
            (f"case: {case}\naxes:\n  payload_kg: {{low: 0, high: 5}}\n", "axes.payload_kg: a range {low, high} needs sampling: random"),
            (f"case: {case}\naxes:\n  T_s: {{values: [3, 5]}}\n",
             "axes.T_s: expected a list of values, {linspace: [first, last, count]}, {range: [start, stop]} or "
             "(sampling: random) {low, high}; got a mapping with values"),
            (f"case: nowhere.yaml\naxes:\n  payload_kg: [1]\n", "case: "),
            (f"case: {case}\naxes:\n  payload_kg: [heavy]\n", "axes.payload_kg[0]: 'heavy' is not a number >= 0"),
            (f"case: {case}\naxes:\n  seed: [1, 2.5]\n", "axes.seed[1]: 2.5 is not an integer"),
            (f"case: {case}\naxes:\n  body.2.com_m: [[0, 0]]\n", "axes.body.2.com_m[0]: [0, 0] is not a list of 3 numbers"),
            (f"case: {case}\nsampling: each\naxes:\n  payload_kg: {{range: [0, 600000]}}\n  seed: {{range: [0, 600000]}}\n",
             "sampling each gives 1200000 rows (at most 1000000)"),
        ]:
            p = write(os.path.join(work, "bad.yaml"), text)
            try:
                sweep.load_spec(p)
                check(False, f"accepted: {want}")
            except sweep.StudyError as e:
                check(want in str(e) and p in str(e), f"{want!r} in {e}")
        # Random draws are reproducible from the seed.
        p = write(os.path.join(work, "random.yaml"),
                  f"case: {case}\nsampling: random\ndraws: 5\nseed: 3\naxes:\n  payload_kg: {{low: 0, high: 5}}\n")
        check(sweep.expand(sweep.load_spec(p)) == sweep.expand(sweep.load_spec(p)), "random rows reproducible")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return tally()


if __name__ == "__main__":
    sys.exit(main())
