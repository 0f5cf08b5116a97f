"""aerom.sweep: parameter studies of aerom plans on Dask distributed.

A study spec (YAML) names a base case file and axes; each row of the study is one plan of the
base case with one value per axis. Rows run on a ``dask.distributed`` cluster: a ``LocalCluster``
with one single-threaded worker process per core by default, or an existing scheduler
(``scheduler="tcp://HOST:8786"``), so the same spec runs on a cluster unchanged. Results go to a
tidy table, one row per run, written as each run finishes::

    DIR/results.csv   row, status, error, params (JSON), one column per axis, then the outputs
    DIR/study.json    the spec as read, the expanded row count, and the versions of aerom, Dask,
                      distributed, pandas, NumPy and Python

A rerun into the same DIR skips the rows already in results.csv (``retry_failed`` runs the failed
ones again); a DIR holding another study is refused. A row whose plan fails is recorded with its
error (status ``error``); it never aborts the study.

Spec::

    case: ../case2.yaml          # required: the base case file, relative to the spec
    sampling: grid               # grid (every combination, default) | each (one axis at a time,
                                 # the others at the base case's values) | random
    draws: 100                   # random only: rows drawn
    seed: 1                      # random only: the draws' seed
    threads_per_row: 1           # plan threads inside a row (default 1: one row per core)
    set:                         # optional: case fields (dotted paths) set in every row
      search.iterations: 10
    axes:                        # required: name -> values
      payload_kg: [0, 1, 2]      # grid: a list, {linspace: [first, last, count]} or (integers)
                                 # {range: [start, stop]} (stop excluded); random: a list
                                 # (choices) or {low: a, high: b}
      seed: [1, 2, 3]            # the search seed (search.seed and the refine's random starts)
      algorithm: [hpso, pso]     # the search algorithm
      body.6.mass_scale: [0.8, 1.2]      # body i (0 = base, 1..n links): mass_scale, mass (kg),
      body.2.inertia_scale: [0.8, 1.2]   # inertia_scale (every principal moment), com_m ([x, y, z])
      cost.gamma2: [0, 1]        # any other name: a case field by its dotted path

Axis kinds: ``payload_kg`` adds a point mass at the end-effector frame origin to the last link
(``Robot.with_payload``: combined mass, CoM and inertia by the parallel-axis theorem);
``body.I.*`` edit body I through ``Robot.with_body``; ``seed`` and ``algorithm`` are the case's
overrides; any other name sets that field of the case file (checked by the case parser: a wrong
name is the row's error, naming the field).

Outputs per row (units as in summary.json): search_objective, search_violation and
search_evaluations (the search's best, on the search's discretization), gamma, gamma1, gamma2, final_attitude_deg,
peak_attitude_deg, final_position_m, peak_position_m (base disturbance from the initial pose),
attitude_error_to_desired_deg (empty without a desired pose), ee_position_error_m and
ee_attitude_error_deg (empty without an end-effector target), limits_respected, verdict, x (the
final decision vector, JSON), search_s, refine_s, wall_s, worker.
"""
import copy
import itertools
import json
import math
import os
import platform
import random
import sys
import time
import traceback

import yaml

from . import _core

OUTPUTS = ["search_objective", "search_violation", "search_evaluations", "gamma", "gamma1", "gamma2", "final_attitude_deg", "peak_attitude_deg", "final_position_m",
           "peak_position_m", "attitude_error_to_desired_deg", "ee_position_error_m", "ee_attitude_error_deg",
           "limits_respected", "verdict", "x", "search_s", "refine_s", "wall_s", "worker"]
# Columns that depend on the machine and the moment, not on the inputs.
TIMING_COLUMNS = ["search_s", "refine_s", "wall_s", "worker"]
BODY_FIELDS = ("mass_scale", "mass", "inertia_scale", "com_m")


class StudyError(ValueError):
    """A bad spec or output folder: the message names the file, the field and the reason."""


class _StrictLoader(yaml.SafeLoader):
    """yaml.SafeLoader refusing duplicate keys (PyYAML keeps the last one without a word)."""


def _no_duplicates(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{key}'", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _no_duplicates)


def _load_yaml(path):
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.load(f, Loader=_StrictLoader)
    except OSError as e:
        raise StudyError(f"{path}: cannot read: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise StudyError(f"{path}: not valid YAML: {e}") from None


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def load_spec(path):
    """Reads and validates a study spec; StudyError names the field."""
    spec = _load_yaml(path)
    if not isinstance(spec, dict):
        raise StudyError(f"{path}: expected a mapping at the top level")
    known = {"case", "sampling", "draws", "seed", "threads_per_row", "set", "axes"}
    for k in spec:
        if k not in known:
            raise StudyError(f"{path}: {k}: unknown key")
    if not isinstance(spec.get("case"), str):
        raise StudyError(f"{path}: case: missing (the base case file, relative to the spec)")
    case_path = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), spec["case"]))
    if not os.path.isfile(case_path):
        raise StudyError(f"{path}: case: {case_path} is not a file")
    sampling = spec.get("sampling", "grid")
    if sampling not in ("grid", "each", "random"):
        raise StudyError(f"{path}: sampling: '{sampling}' is not one of grid, each, random")
    draws = spec.get("draws")
    if sampling == "random":
        if not _is_int(draws) or not 1 <= draws <= 1_000_000:
            raise StudyError(f"{path}: draws: expected an integer in 1..1000000 for sampling: random")
    elif draws is not None:
        raise StudyError(f"{path}: draws: applies to sampling: random only")
    seed = spec.get("seed", 1)
    if not _is_int(seed) or seed < 0:
        raise StudyError(f"{path}: seed: expected an integer >= 0")
    threads = spec.get("threads_per_row", 1)
    if not _is_int(threads) or not 1 <= threads <= 1024:
        raise StudyError(f"{path}: threads_per_row: expected an integer in 1..1024")
    fixed = spec.get("set", {})
    if not isinstance(fixed, dict):
        raise StudyError(f"{path}: set: expected a mapping of case fields (dotted paths) to values")
    for name in fixed:
        if name in ("payload_kg", "seed", "algorithm") or name.startswith("body."):
            raise StudyError(f"{path}: set.{name}: only case fields can be set; give {name} as an axis")
    axes = spec.get("axes")
    if not isinstance(axes, dict) or not axes:
        raise StudyError(f"{path}: axes: missing (name -> values)")
    for name, values in axes.items():
        field = f"{path}: axes.{name}"
        if name.startswith("body."):
            parts = name.split(".")
            if len(parts) != 3 or not parts[1].isdigit() or parts[2] not in BODY_FIELDS:
                raise StudyError(f"{field}: expected body.INDEX.FIELD, FIELD one of {', '.join(BODY_FIELDS)}")
        if isinstance(values, dict) and set(values) == {"range"}:
            rg = values["range"]
            if not isinstance(rg, list) or len(rg) != 2 or not all(_is_int(v) for v in rg) or not 0 < rg[1] - rg[0] <= 1_000_000:
                raise StudyError(f"{field}: range: expected [start, stop], integers with 0 < stop - start <= 1000000")
            axes[name] = values = list(range(rg[0], rg[1]))
        if isinstance(values, dict) and set(values) == {"linspace"}:
            ls = values["linspace"]
            if (not isinstance(ls, list) or len(ls) != 3 or not _is_int(ls[2]) or not 1 <= ls[2] <= 1_000_000
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in ls[:2])):
                raise StudyError(f"{field}: linspace: expected [first, last, count], count an integer in 1..1000000")
            a, b, n = float(ls[0]), float(ls[1]), ls[2]
            axes[name] = values = [a + (b - a) * k / (n - 1) if n > 1 else a for k in range(n)]
        if isinstance(values, dict):
            if sampling != "random" or set(values) != {"low", "high"}:
                raise StudyError(f"{field}: a range {{low, high}} needs sampling: random")
            lo, hi = values["low"], values["high"]
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in (lo, hi)) or lo > hi:
                raise StudyError(f"{field}: low and high must be finite numbers with low <= high")
        elif not isinstance(values, list) or not values:
            raise StudyError(f"{field}: expected a non-empty list of values")
        else:
            for v in values:
                if isinstance(v, float) and not math.isfinite(v):
                    raise StudyError(f"{field}: {v} is not finite")
    rows = 1
    if sampling == "grid":
        for values in axes.values():
            rows *= len(values)
        if rows > 1_000_000:
            raise StudyError(f"{path}: axes: the grid has {rows} rows (at most 1000000)")
    for name in axes:
        if name in fixed:
            raise StudyError(f"{path}: axes.{name}: also in set")
    return {"spec_path": os.path.abspath(path), "case_path": case_path, "sampling": sampling, "draws": draws,
            "seed": seed, "threads_per_row": threads, "set": fixed, "axes": axes}


def expand(spec):
    """The rows of a study: a list of {axis: value}, in a fixed order."""
    names = list(spec["axes"])
    if spec["sampling"] == "grid":
        return [dict(zip(names, combo)) for combo in itertools.product(*(spec["axes"][n] for n in names))]
    if spec["sampling"] == "each":  # the row's other axes are None: left at the base case's value
        return [{m: (v if m == n else None) for m in names} for n in names for v in spec["axes"][n]]
    rng = random.Random(spec["seed"])
    rows = []
    for _ in range(spec["draws"]):
        row = {}
        for n in names:
            v = spec["axes"][n]
            row[n] = rng.uniform(v["low"], v["high"]) if isinstance(v, dict) else rng.choice(v)
        rows.append(row)
    return rows


def _params_key(params):
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


def _set_field(doc, dotted, value):
    node = doc
    *sections, key = dotted.split(".")
    for p in sections:
        if node.get(p) is None:
            node[p] = {}
        elif not isinstance(node[p], dict):
            raise ValueError(f"{dotted}: '{p}' is not a section of the case")
        node = node[p]
    node[key] = value


_case_cache = {}


def _case_document(case_path):
    """The base case's YAML, read once per process (and again when the file changes)."""
    stamp = os.stat(case_path).st_mtime_ns
    hit = _case_cache.get(case_path)
    if hit is None or hit[0] != stamp:
        hit = _case_cache[case_path] = (stamp, _load_yaml(case_path))
    return hit[1]


def build_case(case_path, params, threads=1, fixed=None):
    """The base case with the spec's `set` fields and one row's values applied (an aerom.Case)."""
    doc = copy.deepcopy(_case_document(case_path))
    for name, value in (fixed or {}).items():
        _set_field(doc, name, value)
    overrides = {}
    robot_edits = []
    for name, value in params.items():
        if value is None:  # sampling: each - this axis stays at the base case's value
            continue
        if name == "payload_kg":
            robot_edits.append(("payload", None, value))
        elif name == "seed":
            if not _is_int(value) or value < 0:
                raise ValueError(f"seed: expected an integer >= 0, got {value!r}")
            overrides["seed"] = value
        elif name == "algorithm":
            overrides["algorithm"] = str(value)
        elif name.startswith("body."):
            _, index, field = name.split(".")
            robot_edits.append((field, int(index), value))
        else:
            _set_field(doc, name, value)
    # libyaml's emitter where PyYAML has it (Debian's does): the same text, a few ms less per row.
    text = yaml.dump(doc, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)
    case = _core.parse_case(text, source_name=f"{case_path} (study row)", base_dir=os.path.dirname(case_path),
                            threads=threads, **overrides)
    if robot_edits:
        robot = case.robot
        for field, index, value in robot_edits:
            if field == "payload":
                robot = robot.with_payload(float(value))
                continue
            if not 0 <= index <= robot.nq:
                raise ValueError(f"body.{index}: the robot has bodies 0..{robot.nq}")
            body = robot.body(index)
            if field == "mass_scale":
                robot = robot.with_body(index, mass=body["mass"] * float(value))
            elif field == "mass":
                robot = robot.with_body(index, mass=float(value))
            elif field == "inertia_scale":
                inertia = [[float(value) * x for x in r] for r in body["inertia"]]
                robot = robot.with_body(index, inertia=inertia)
            elif field == "com_m":
                robot = robot.with_body(index, com=[float(x) for x in value])
        case = case.with_robot(robot)
    return case


def _outputs(report):
    s = report
    b = s["base_disturbance"]
    d = s.get("base_final_to_desired")
    ee = s.get("end_effector")
    out = {
        "search_objective": s["search"]["best_objective"], "search_violation": s["search"]["best_violation"],
        "search_evaluations": s["search"]["evaluations"],
        "gamma": s["cost"]["total"], "gamma1": s["cost"]["gamma1"], "gamma2": s["cost"]["gamma2"],
        "final_attitude_deg": b["final_attitude_deg"], "peak_attitude_deg": b["peak_attitude_deg"],
        "final_position_m": b["final_position_m"], "peak_position_m": b["peak_position_m"],
        "attitude_error_to_desired_deg": d["attitude_error_deg"] if d else None,
        "ee_position_error_m": ee["final"]["position_error_m"] if ee else None,
        "ee_attitude_error_deg": ee["final"]["attitude_error_deg"] if ee else None,
        "limits_respected": bool(s["limits"]["respected"]),
        "verdict": s["refine"]["verdict"] if s.get("refine") else None,
        "x": json.dumps([float(v) for v in report["control_points"].ravel()]),
        "search_s": s["wall_time_s"]["search"], "refine_s": s["wall_time_s"]["refine"],
        "wall_s": s["wall_time_s"]["total"],
    }
    for k, v in out.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"output {k} is not finite")
    return out


def run_row(case_path, index, params, threads=1, fixed=None):
    """One row: build the case, plan it, return the table row. Never raises: a failure is the
    row's status and error."""
    row = {"row": index, "status": "ok", "error": "", "params": _params_key(params), **params}
    try:
        report = build_case(case_path, params, threads, fixed).plan()
        row.update(_outputs(report))
    except Exception as e:  # noqa: BLE001 - the row records every failure
        row["status"] = "error"
        row["error"] = f"{type(e).__name__}: {e}".strip()
        if not isinstance(e, (ValueError, RuntimeError)):
            row["error"] += " | " + traceback.format_exc(limit=3).replace("\n", " ")
    row["worker"] = f"{platform.node()}:{os.getpid()}"
    return row


def run_rows(case_path, rows, threads=1, fixed=None):
    """run_row over (index, params) pairs, in order: one Dask task."""
    return [run_row(case_path, i, p, threads, fixed) for i, p in rows]


def versions():
    import numpy
    out = {"aerom": getattr(_core, "__version__", "?"), "python": platform.python_version(), "numpy": numpy.__version__}
    for name in ("dask", "distributed", "pandas"):
        try:
            out[name] = __import__(name).__version__
        except ImportError:
            out[name] = None
    return out


class _Table:
    """results.csv, appended row by row (flushed each time), with the columns fixed up front."""

    def __init__(self, path, axes):
        import csv
        self.path = path
        self.columns = ["row", "status", "error", "params"] + list(axes) + OUTPUTS
        new = not os.path.exists(path)
        self.done = {}
        if not new:
            with open(path, newline="", encoding="utf-8") as f:
                reader = csv.DictReader(f)
                if reader.fieldnames != self.columns:
                    raise StudyError(f"{path}: its columns are not this study's; give a new --out")
                for r in reader:
                    self.done[r["params"]] = r["status"]
        self._file = open(path, "a", newline="", encoding="utf-8")
        self._writer = csv.DictWriter(self._file, fieldnames=self.columns)
        if new:
            self._writer.writeheader()
            self._file.flush()

    def add(self, row):
        cell = {}
        for c in self.columns:
            v = row.get(c)
            if isinstance(v, (list, dict)):
                v = json.dumps(v)
            elif isinstance(v, float):
                v = repr(v)
            cell[c] = "" if v is None else v
        self._writer.writerow(cell)
        self._file.flush()
        self.done[row["params"]] = row["status"]

    def close(self):
        self._file.close()


class _Progress:
    def __init__(self, total, stream=sys.stderr, enabled=True):
        self.total, self.stream, self.enabled = total, stream, enabled
        self.done, self.failed, self.t0 = 0, 0, time.monotonic()
        self.tty = enabled and hasattr(stream, "isatty") and stream.isatty()
        self._last_line = -1

    def step(self, ok):
        self.done += 1
        self.failed += 0 if ok else 1
        if not self.enabled:
            return
        dt = time.monotonic() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} rows"
                f" ({self.failed} failed), {rate:.1f} rows/s, {left:.0f} s left")
        if self.tty:
            self.stream.write("\r" + line + ("\n" if self.done == self.total else ""))
        else:  # a log file: plain lines, about every 10 %
            tenth = (10 * self.done) // max(self.total, 1)
            if tenth == self._last_line and self.done != self.total:
                return
            self._last_line = tenth
            self.stream.write(line + "\n")
        self.stream.flush()


def run_study(spec_path, out_dir, scheduler=None, workers=None, in_process=False, retry_failed=False,
              progress=True):
    """Runs (or resumes) a study; returns a summary dict (rows, ran, skipped, failed, seconds).

    in_process: run the rows one after another in this process (no Dask), the reference the
    cluster runs are compared with. Otherwise on `scheduler` (an address) or a LocalCluster of
    `workers` single-threaded processes (default: one per core)."""
    if not in_process and not scheduler:
        start_worker_server()
    spec = load_spec(spec_path)
    rows = expand(spec)
    os.makedirs(out_dir, exist_ok=True)
    study_json = os.path.join(out_dir, "study.json")
    record = {"spec": {k: spec[k] for k in ("sampling", "draws", "seed", "threads_per_row", "set", "axes")},
              "spec_path": spec["spec_path"], "case_path": spec["case_path"], "rows": len(rows)}
    if os.path.exists(study_json):
        with open(study_json, encoding="utf-8") as f:
            old = json.load(f)
        if {k: old.get(k) for k in ("spec", "case_path", "rows")} != {k: record[k] for k in ("spec", "case_path", "rows")}:
            raise StudyError(f"{out_dir}: holds another study (study.json differs); give a new --out")
    record["versions"] = versions()
    tmp = study_json + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(record, f, indent=2)
        f.write("\n")
    os.replace(tmp, study_json)

    table = _Table(os.path.join(out_dir, "results.csv"), spec["axes"])
    todo = []
    for i, p in enumerate(rows):
        status = table.done.get(_params_key(p))
        if status == "ok" or (status == "error" and not retry_failed):
            continue
        todo.append((i, p))
    bar = _Progress(len(todo), enabled=progress)
    t0 = time.monotonic()
    failed = 0
    try:
        if in_process:
            for i, p in todo:
                r = run_row(spec["case_path"], i, p, spec["threads_per_row"], spec["set"])
                table.add(r)
                failed += r["status"] != "ok"
                bar.step(r["status"] == "ok")
        elif todo:
            failed = _run_on_dask(spec, todo, table, bar, scheduler, workers)
    finally:
        table.close()
    return {"rows": len(rows), "ran": len(todo), "skipped": len(rows) - len(todo), "failed": failed,
            "seconds": time.monotonic() - t0}


# The LocalCluster's workers are forked from multiprocessing's fork server: one single-threaded
# process per Python process, started on first use, which imports once what a worker needs
# (aerom._fork_server). A plain fork of this process would need no server, but would fork a
# process whose Dask threads (the event loop, the offload pool) may hold a lock at that moment,
# which the child then waits on for ever: a sanitized sweep test hung so (clang 14's ASan
# allocator has no fork handler). A spawned worker imports everything itself (bench_sweep.py).


def start_worker_server():
    """Starts the fork server the LocalCluster's workers come from, if it is not running. It
    imports its modules while the caller goes on: run_study calls this first, so that the server's
    imports and this process's (the spec, pandas, distributed) run side by side."""
    import multiprocessing
    import multiprocessing.forkserver
    # Set before the server starts; Dask sets its own list later (on its first forkserver
    # context), which only a restarted server would use.
    multiprocessing.get_context("forkserver").set_forkserver_preload(["aerom._fork_server"])
    # Python 3.11's fork server takes neither this process's sys.path nor its main script (the
    # arguments are passed but unused), only the environment: it finds aerom where this process
    # did through PYTHONPATH, set for the moment the server starts (workers get sys.path from
    # multiprocessing, as spawned ones do).
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = here if not old else here + os.pathsep + old
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        if old is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = old


def local_cluster(workers=None, method="forkserver"):
    """The LocalCluster a study runs on: `workers` single-threaded worker processes (default: one
    per core), started by `method` (multiprocessing's; forkserver by default, see above)."""
    import dask
    from distributed import LocalCluster
    if method == "forkserver":
        start_worker_server()
    with dask.config.set({"distributed.worker.multiprocessing-method": method}):
        return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                            dashboard_address=None, silence_logs=40)


def _run_on_dask(spec, todo, table, bar, scheduler, workers):
    from distributed import Client, as_completed
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = local_cluster(workers)
        client = Client(cluster)
    failed = 0
    try:
        # Rows go to the workers in chunks of about 1/12 of a worker's share (at most 64): the
        # scheduler runs in this process, on the same cores as the workers, and a task costs it a
        # few ms (bench/bench_sweep.py), while a chunk's rows still finish close together.
        slots = sum(client.nthreads().values()) or 1
        size = max(1, min(64, len(todo) // (12 * slots)))
        chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
        futures = {client.submit(run_rows, spec["case_path"], chunk, spec["threads_per_row"], spec["set"], pure=False): chunk
                   for chunk in chunks}
        for fut in as_completed(futures):
            try:
                rows = fut.result()
            except Exception as e:  # noqa: BLE001 - a lost worker is its rows' error, not the study's
                rows = [{"row": i, "status": "error", "error": f"worker failed: {type(e).__name__}: {e}",
                         "params": _params_key(p), **p} for i, p in futures[fut]]
            for r in rows:
                table.add(r)
                failed += r["status"] != "ok"
                bar.step(r["status"] == "ok")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return failed


def read_results(out_dir):
    """results.csv as a pandas DataFrame, one row per study row (the latest run of each), sorted."""
    import pandas
    df = pandas.read_csv(os.path.join(out_dir, "results.csv"), keep_default_na=False, na_values=[""])
    df = df.drop_duplicates(subset="params", keep="last").sort_values("row").reset_index(drop=True)
    return df


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="sweep", description="Run a study spec on Dask distributed (aerom.sweep).")
    ap.add_argument("spec", help="the study spec (YAML)")
    ap.add_argument("--out", required=True, help="output folder: results.csv and study.json")
    ap.add_argument("--scheduler", help="address of an existing Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    ap.add_argument("--in-process", action="store_true", help="run the rows here, one after another (no Dask)")
    ap.add_argument("--retry-failed", action="store_true", help="run the rows that failed before again")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    if a.workers is not None and not 1 <= a.workers <= 4096:
        print("sweep: --workers: expected 1..4096", file=sys.stderr)
        return 2
    try:
        s = run_study(a.spec, a.out, scheduler=a.scheduler, workers=a.workers, in_process=a.in_process,
                      retry_failed=a.retry_failed, progress=not a.quiet)
    except StudyError as e:
        print(f"sweep: error: {e}", file=sys.stderr)
        return 1
    print(f"sweep: {s['rows']} rows: {s['ran']} run ({s['failed']} failed), {s['skipped']} already done; "
          f"{s['seconds']:.2f} s -> {os.path.join(a.out, 'results.csv')}")
    return 0
