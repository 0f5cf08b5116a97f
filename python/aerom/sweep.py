"""aerom.sweep: parameter studies of aerom plans on Dask distributed.

A study spec (YAML) names a base case file and axes; each row of the study is one plan of the
base case with one value per axis. Rows run on a ``dask.distributed`` cluster: a ``LocalCluster``
with one single-threaded worker process per core by default, or an existing scheduler
(``scheduler="tcp://HOST:8786"``), so the same spec runs on a cluster unchanged. Results go to a
tidy table, one row per run, written as each run finishes::

    DIR/results.csv   row, status, error, params (JSON), one column per axis, then the outputs
    DIR/study.json    the spec as read, the expanded row count, and the versions of aerom, Dask,
                      distributed, pandas, NumPy and Python

A rerun into the same DIR skips the rows already done (``retry_failed`` runs the failed ones
again, replacing their lines). A study is identified by its spec, the contents (SHA-256) of its
base case and robot files and the aerom version: a DIR holding another study, or this study with
any of those changed, is refused naming what changed (``restart`` starts it afresh). DIR must be
new, empty or a study's (marked by ``.aerom-study``, or holding its study.json): a folder aerom did
not make is refused, and nothing is written into it. DIR is locked while a study runs in it. A row
whose plan fails is recorded with its error (status ``error``); it never aborts the study, but the
study's exit status says so.

On a scheduler (``scheduler=ADDRESS``), every worker is checked before any row runs: it must
import aerom at the study's version (a worker plugin checks those that join later). A worker
needs aerom importable by its Python: ``cmake --install build`` on that machine, or the worker
started with ``PYTHONPATH=<build>/python``. A row whose worker dies is run again elsewhere
(Dask's ``retries``); each row is in the table once.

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

Axis kinds: ``payload_kg`` adds a point mass at the end-effector frame origin to the link it is fixed to
(``Robot.with_payload``: combined mass, CoM and inertia by the parallel-axis theorem);
``body.I.*`` edit body I through ``Robot.with_body``; ``seed`` and ``algorithm`` are the case's
overrides; any other name sets that field of the case file (checked by the case parser: a wrong
name is the row's error, naming the field).

Outputs per row (units as in summary.json): search_objective, search_violation and
search_evaluations (the search's best, on the search's discretization), gamma, gamma1, gamma2 (by
the reference integration, CVODE), gamma_refine_discretization (the same plan's Gamma on the
refine's own discretization), final_attitude_deg,
peak_attitude_deg, final_position_m, peak_position_m (base disturbance from the initial pose),
angle_turned_deg (the angle the base turned through, every turn counted),
attitude_error_to_desired_deg (empty without a desired pose), ee_position_error_m and
ee_attitude_error_deg (empty without an end-effector target, or for one given as a position), limits_respected,
peak_torque_Nm (each joint's exact peak |tau|, N m, JSON), torque_respected (empty without
``limits.torque_max_Nm``), clearance_m, clearance_pair and collision_respected (the smallest
distance of the 1 ms check, the pair, and whether it keeps the margin; empty without
``constraints.collision``), verdict, x (the
plan's control points, rad, joint-major: n rows of m + 1, flattened, JSON; Case.decision turns
them back into the decision vector), search_s, refine_s, wall_s, worker.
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

OUTPUTS = ["search_objective", "search_violation", "search_evaluations", "gamma", "gamma1", "gamma2",
           "gamma_refine_discretization", "final_attitude_deg", "peak_attitude_deg", "final_position_m",
           "peak_position_m", "angle_turned_deg", "attitude_error_to_desired_deg", "ee_position_error_m", "ee_attitude_error_deg",
           "limits_respected", "peak_torque_Nm", "torque_respected", "clearance_m", "clearance_pair",
           "collision_respected", "verdict", "x", "search_s", "refine_s", "wall_s", "worker"]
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
    except UnicodeDecodeError as e:
        raise StudyError(f"{path}: not UTF-8 text (byte {e.start}: {e.reason})") from None
    except yaml.YAMLError as e:
        raise StudyError(f"{path}: not valid YAML: {e}") from None


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


MAX_ROWS = 1_000_000  # one cap for every sampling mode


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_axis_value(name, v, field):
    """The value's type for the axis kinds aerom knows; other axes are case fields, which the case
    parser checks per row."""
    if name == "seed":
        if not _is_int(v) or not 0 <= v < 2 ** 64:
            raise StudyError(f"{field}: {v!r} is not an integer in 0..2^64-1")
    elif name == "algorithm":
        if not isinstance(v, str) or not v:
            raise StudyError(f"{field}: {v!r} is not an algorithm name")
    elif name == "payload_kg":
        if not _is_number(v) or v < 0:
            raise StudyError(f"{field}: {v!r} is not a number >= 0")
    elif name.startswith("body.") and name.endswith(".com_m"):
        if not isinstance(v, list) or len(v) != 3 or not all(_is_number(x) for x in v):
            raise StudyError(f"{field}: {v!r} is not a list of 3 numbers")
    elif name.startswith("body."):
        if not _is_number(v) or v <= 0:
            raise StudyError(f"{field}: {v!r} is not a number > 0")
    elif isinstance(v, float) and not math.isfinite(v):
        raise StudyError(f"{field}: {v} is not finite")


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
            if set(values) != {"low", "high"}:
                raise StudyError(f"{field}: expected a list of values, {{linspace: [first, last, count]}}, "
                                 f"{{range: [start, stop]}} or (sampling: random) {{low, high}}; "
                                 f"got a mapping with {', '.join(map(str, values)) or 'no keys'}")
            if sampling != "random":
                raise StudyError(f"{field}: a range {{low, high}} needs sampling: random")
            lo, hi = values["low"], values["high"]
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in (lo, hi)) or lo > hi:
                raise StudyError(f"{field}: low and high must be finite numbers with low <= high")
        elif not isinstance(values, list) or not values:
            raise StudyError(f"{field}: expected a non-empty list of values")
        else:
            for k, v in enumerate(values):
                _check_axis_value(name, v, f"{field}[{k}]")
    rows = 1
    if sampling == "grid":
        for values in axes.values():
            rows *= len(values)
    elif sampling == "each":
        rows = sum(len(values) for values in axes.values())
    else:
        rows = draws
    if rows > MAX_ROWS:
        raise StudyError(f"{path}: axes: sampling {sampling} gives {rows} rows (at most {MAX_ROWS})")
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
    """The table's outputs of a plan, read from its typed summary (aerom.PlanSummary)."""
    s = report.summary
    b = s.base_disturbance
    d = s.base_final_to_desired
    ee = s.end_effector
    out = {
        "search_objective": s.search.best_objective, "search_violation": s.search.best_violation,
        "search_evaluations": s.search.evaluations,
        "gamma": s.cost.total, "gamma1": s.cost.gamma1, "gamma2": s.cost.gamma2,
        "gamma_refine_discretization": s.cost_refine_discretization.total,
        "final_attitude_deg": b.final_attitude_deg, "peak_attitude_deg": b.peak_attitude_deg,
        "final_position_m": b.final_position_m, "peak_position_m": b.peak_position_m,
        "angle_turned_deg": b.angle_turned_deg,
        "attitude_error_to_desired_deg": d.attitude_error_deg if d else None,
        "ee_position_error_m": ee.final.position_error_m if ee else None,
        "ee_attitude_error_deg": ee.final.attitude_error_deg if ee else None,
        "limits_respected": s.limits.respected,
        "peak_torque_Nm": json.dumps([float(v) for v in s.joint_torques.exact_peak_abs_Nm]),
        "torque_respected": s.joint_torques.respected,
        "clearance_m": s.collision.minimum.distance_m if s.collision else None,
        "clearance_pair": s.collision.minimum.pair if s.collision else None,
        "collision_respected": s.collision.respected if s.collision else None,
        "verdict": s.refine.verdict if s.refine else None,
        "x": json.dumps([float(v) for v in report.control_points.ravel()]),
        "search_s": s.wall_time_s.search, "refine_s": s.wall_time_s.refine,
        "wall_s": s.wall_time_s.total,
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
    """results.csv: one line per study row (its latest run). New rows are appended and flushed as
    they finish (nothing is lost if the study is stopped); when a run replaces an earlier line (a
    retried row, or lines left twice by an older aerom), the file is rewritten atomically at close."""

    def __init__(self, path, axes):
        import csv
        self.path = path
        self.columns = ["row", "status", "error", "params"] + list(axes) + OUTPUTS
        self.lines = {}  # params -> the row's cells, in file order
        self._rewrite = False
        if os.path.exists(path):
            try:
                with open(path, newline="", encoding="utf-8") as f:
                    reader = csv.DictReader(f)
                    if reader.fieldnames != self.columns:
                        old = reader.fieldnames or []
                        added = [c for c in self.columns if c not in old]
                        if added and [c for c in self.columns if c in old] == old:
                            raise StudyError(f"{path}: written by an earlier aerom, without the column(s) "
                                             f"{', '.join(added)}; give a new --out or --restart")
                        raise StudyError(f"{path}: its columns are not this study's; give a new --out or --restart")
                    for r in reader:
                        self._rewrite |= r["params"] in self.lines
                        self.lines[r["params"]] = r
            except (UnicodeDecodeError, csv.Error) as e:
                raise StudyError(f"{path}: not a results table ({e}); give a new --out or --restart") from None
        self._file = self._writer = None  # opened at the first row: a study stopped before any row writes nothing

    def status(self, params_key):
        r = self.lines.get(params_key)
        return r["status"] if r else None

    def add(self, row):
        cell = {}
        for c in self.columns:
            v = row.get(c)
            if isinstance(v, (list, dict)):
                v = json.dumps(v)
            elif isinstance(v, float):
                v = repr(v)
            cell[c] = "" if v is None else str(v)
        self._rewrite |= row["params"] in self.lines
        self.lines[row["params"]] = cell
        if self._file is None:
            import csv
            self._file = open(self.path, "a", newline="", encoding="utf-8")
            self._writer = csv.DictWriter(self._file, fieldnames=self.columns)
            if self._file.tell() == 0:
                self._writer.writeheader()
        self._writer.writerow(cell)
        self._file.flush()

    def close(self):
        import csv
        if self._file is not None:
            self._file.close()
        if not self._rewrite:
            return
        tmp = self.path + ".tmp"
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=self.columns)
            w.writeheader()
            for r in sorted(self.lines.values(), key=lambda r: int(r["row"])):
                w.writerow(r)
        os.replace(tmp, self.path)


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


def _sha256(path):
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def study_identity(spec):
    """What a study is: its spec as read, the contents of its base case and robot files, and the
    aerom version. A rerun with any of them changed is another study."""
    doc = _case_document(spec["case_path"])
    robot = spec["set"].get("robot", doc.get("robot") if isinstance(doc, dict) else None)
    robot_path = None
    if isinstance(robot, str):
        robot_path = os.path.normpath(os.path.join(os.path.dirname(spec["case_path"]), robot))
    return {"spec": {k: spec[k] for k in ("sampling", "draws", "seed", "threads_per_row", "set", "axes")},
            "spec_path": spec["spec_path"], "spec_sha256": _sha256(spec["spec_path"]),
            "case_path": spec["case_path"], "case_sha256": _sha256(spec["case_path"]),
            "robot_path": robot_path,
            "robot_sha256": _sha256(robot_path) if robot_path and os.path.isfile(robot_path) else None,
            "aerom": getattr(_core, "__version__", "?")}


_IDENTITY_NAMES = {"spec": "the spec's axes or settings", "spec_sha256": "the spec file",
                   "case_path": "the base case's path", "case_sha256": "the base case file",
                   "robot_path": "the robot's path", "robot_sha256": "the robot file", "aerom": "the aerom version"}


STUDY_MARK = ".aerom-study"


def _check_study_folder(out_dir):
    """DIR must be new, empty, or a study's: marked by STUDY_MARK, or holding a study.json (which
    _check_identity then reads). A study never writes into a folder aerom did not make, nor with
    --restart deletes a results.csv from one."""
    try:
        entries = os.listdir(out_dir)
    except OSError as e:
        raise StudyError(f"{out_dir}: cannot read the output folder: {e.strerror}") from None
    if entries and STUDY_MARK not in entries and "study.json" not in entries:
        raise StudyError(f"{out_dir}: not a study folder ({len(entries)} entries, no study.json); "
                         "give a new or empty --out")


def _check_identity(out_dir, identity, rows):
    path = os.path.join(out_dir, "study.json")
    if not os.path.exists(path):
        return
    try:
        with open(path, encoding="utf-8") as f:
            old = json.load(f)
        if not isinstance(old, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError, UnicodeDecodeError) as e:
        raise StudyError(f"{path}: not a study record ({e}); give a new --out, or --restart to start afresh") from None
    if "identity" not in old:
        raise StudyError(f"{path}: written by an older aerom without the study's identity; --restart to start afresh")
    changed = [name for key, name in _IDENTITY_NAMES.items() if old["identity"].get(key) != identity[key]]
    if old.get("rows") != rows and not changed:
        changed.append("the row count")
    if changed:
        raise StudyError(f"{out_dir}: holds another study: {', '.join(changed)} changed since it ran; "
                         "give a new --out, or --restart to discard its results and start afresh")


class _Lock:
    """DIR/.lock, held (flock) while a study runs in DIR: a second study into it is refused at once."""

    def __init__(self, out_dir):
        import fcntl
        self.path = os.path.join(out_dir, ".lock")
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            raise StudyError(f"{out_dir}: another study is running in it ({self.path} is locked); "
                             "wait for it, or give another --out") from None

    def release(self):
        os.close(self._fd)  # closing drops the flock


def run_study(spec_path, out_dir, scheduler=None, workers=None, in_process=False, retry_failed=False,
              progress=True, restart=False):
    """Runs (or resumes) a study; returns a summary dict (rows, ran, skipped, failed, failed_before,
    seconds). failed: rows of this run that failed; failed_before: failed rows left from an earlier
    run and not retried.

    in_process: run the rows one after another in this process (no Dask), the reference the
    cluster runs are compared with. Otherwise on `scheduler` (an address) or a LocalCluster of
    `workers` single-threaded processes (default: one per core). restart: discard DIR's results."""
    if not in_process and not scheduler:
        start_worker_server()
    spec = load_spec(spec_path)
    rows = expand(spec)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise StudyError(f"{out_dir}: --out names a file, not a folder")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise StudyError(f"{out_dir}: cannot make the output folder: {e.strerror}") from None
    _check_study_folder(out_dir)
    lock = _Lock(out_dir)
    try:
        open(os.path.join(out_dir, STUDY_MARK), "a").close()
        identity = study_identity(spec)
        if restart:
            for name in ("results.csv", "study.json"):
                if os.path.exists(os.path.join(out_dir, name)):
                    os.remove(os.path.join(out_dir, name))
        _check_identity(out_dir, identity, len(rows))
        table = _Table(os.path.join(out_dir, "results.csv"), spec["axes"])
        try:
            return _run_rows_of_study(spec, rows, out_dir, identity, table, scheduler, workers, in_process,
                                      retry_failed, progress)
        finally:
            table.close()
    finally:
        lock.release()


def _run_rows_of_study(spec, rows, out_dir, identity, table, scheduler, workers, in_process, retry_failed,
                       progress):
    todo, failed_before = [], 0
    for i, p in enumerate(rows):
        status = table.status(_params_key(p))
        if status == "ok":
            continue
        if status == "error" and not retry_failed:
            failed_before += 1
            continue
        todo.append((i, p))
    t0 = time.monotonic()
    client = cluster = resource = None
    if todo and not in_process:
        client, cluster, resource = _connect(scheduler, workers)
    try:
        # study.json after the workers are checked: a study stopped by a bad worker records nothing.
        record = {"identity": identity, "spec": identity["spec"], "spec_path": spec["spec_path"],
                  "case_path": spec["case_path"], "rows": len(rows), "versions": versions()}
        tmp = os.path.join(out_dir, "study.json.tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(record, f, indent=2)
            f.write("\n")
        os.replace(tmp, os.path.join(out_dir, "study.json"))
        bar = _Progress(len(todo), enabled=progress)
        failed = 0
        if in_process:
            for i, p in todo:
                r = run_row(spec["case_path"], i, p, spec["threads_per_row"], spec["set"])
                table.add(r)
                failed += r["status"] != "ok"
                bar.step(r["status"] == "ok")
        elif todo:
            failed = _run_on_dask(spec, todo, table, bar, client, resource)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return {"rows": len(rows), "ran": len(todo), "skipped": len(rows) - len(todo) - failed_before, "failed": failed,
            "failed_before": failed_before, "seconds": time.monotonic() - t0}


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


class WorkerCheckError(StudyError):
    """A worker that cannot run aerom rows: the message names its address and the remedy."""


def _remedy(address, answer, version):
    if answer.get("ok"):
        why = f"has aerom {answer.get('version')}, the study runs {version}"
    else:
        why = f"cannot import aerom ({answer.get('error')})"
    return (f"worker {address} {why}; install aerom {version} there (cmake --install build, for its Python "
            f"{answer.get('python')}) or start the worker with PYTHONPATH=<aerom build>/python")


def _check_workers(client, version):
    """Every worker of the cluster imports aerom at `version`, else WorkerCheckError (before any
    row runs). Workers that join later are checked by a worker plugin as they join: a bad one posts
    an event on the topic aerom-worker-check (the study prints it as a warning) and is given no
    row. Returns the resource name the rows ask for."""
    def probe():
        # Runs on a worker (client.run, and the plugin below). A nested function travels with its
        # code (cloudpickle pickles it by value), so a worker without aerom can still run it and
        # say so; a module-level one would be pickled by reference to aerom.sweep.
        import importlib
        import sys as worker_sys
        try:
            module = importlib.import_module("aerom")
            return {"ok": True, "version": getattr(module, "__version__", None), "python": worker_sys.executable}
        except Exception as e:  # noqa: BLE001 - what the worker lacks is the answer
            return {"ok": False, "error": f"{type(e).__name__}: {e}", "python": worker_sys.executable}

    answers = client.run(probe)
    if not answers:
        raise WorkerCheckError(f"the scheduler {client.scheduler.address} has no worker")
    bad = [_remedy(a, r, version) for a, r in sorted(answers.items()) if not (r.get("ok") and r.get("version") == version)]
    if bad:
        raise WorkerCheckError("; ".join(bad))
    from distributed.diagnostics.plugin import WorkerPlugin

    class AeromWorkerCheck(WorkerPlugin):
        """On each worker, now and as it joins: one that imports aerom at the study's version gets
        the resource `aerom-VERSION` (one unit per thread), which every row asks for, so the
        scheduler sends rows to checked workers only; one that does not posts an event and gets
        no row."""
        name = "aerom-worker-check"

        def __init__(self, version, probe):
            self.version, self.probe = version, probe

        async def setup(self, worker):
            answer = self.probe()
            if answer.get("ok") and answer.get("version") == self.version:
                await worker.set_resources(**{"aerom-" + self.version: worker.state.nthreads})
            else:
                # Posted once the worker's stream to the scheduler is up: setup runs while the
                # worker registers, and an event sent then is lost.
                event = {"address": worker.address, "answer": answer}
                worker.loop.call_later(1.0, worker.log_event, "aerom-worker-check", event)

    client.register_worker_plugin(AeromWorkerCheck(version, probe), name="aerom-worker-check")
    return "aerom-" + version


def _connect(scheduler, workers):
    """(client, cluster, resource): the cluster a study runs on; resource, which every row asks
    for, is None on the LocalCluster (its workers are this process's forks)."""
    from distributed import Client
    if not scheduler:
        cluster = local_cluster(workers)
        return Client(cluster), cluster, None
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError) as e:
        raise StudyError(f"--scheduler {scheduler}: cannot connect ({type(e).__name__}: {e})") from None
    try:
        resource = _check_workers(client, getattr(_core, "__version__", "?"))
    except BaseException:
        client.close()
        raise
    return client, None, resource


def _run_on_dask(spec, todo, table, bar, client, resource=None):
    from distributed import as_completed
    late = []  # workers that joined and failed the check (events of the worker plugin)
    client.subscribe_topic("aerom-worker-check", lambda event: late.append(event[1]))
    failed = 0
    # Rows go to the workers in chunks of about 1/12 of a worker's share (at most 64): the
    # scheduler runs in this process, on the same cores as the workers, and a task costs it a
    # few ms (bench/bench_sweep.py), while a chunk's rows still finish close together. A chunk
    # whose worker dies is run again elsewhere (retries).
    slots = sum(client.nthreads().values()) or 1
    size = max(1, min(64, len(todo) // (12 * slots)))
    chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
    futures = {client.submit(run_rows, spec["case_path"], chunk, spec["threads_per_row"], spec["set"], pure=False,
                             retries=3, resources={resource: 1} if resource else None): chunk for chunk in chunks}
    pending = as_completed(futures)
    try:
        warned = 0
        for fut in pending:
            for e in late[warned:]:
                print(f"sweep: warning: {_remedy(e['address'], e['answer'], getattr(_core, '__version__', '?'))}; "
                      "it gets no row", file=sys.stderr)
            warned = len(late)
            try:
                rows = fut.result()
            except Exception as e:  # noqa: BLE001 - a chunk lost after its retries is its rows' error
                rows = [{"row": i, "status": "error", "error": f"worker failed: {type(e).__name__}: {e}",
                         "params": _params_key(p), **p} for i, p in futures[fut]]
            for r in rows:
                table.add(r)
                failed += r["status"] != "ok"
                bar.step(r["status"] == "ok")
    finally:
        for f in futures:
            f.cancel()
        client.unsubscribe_topic("aerom-worker-check")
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
    ap.add_argument("--restart", action="store_true", help="discard DIR's results and run the study afresh")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    if a.workers is not None and not 1 <= a.workers <= 4096:
        print("sweep: --workers: expected 1..4096", file=sys.stderr)
        return 2
    try:
        s = run_study(a.spec, a.out, scheduler=a.scheduler, workers=a.workers, in_process=a.in_process,
                      retry_failed=a.retry_failed, progress=not a.quiet, restart=a.restart)
    except StudyError as e:
        print(f"sweep: error: {e}", file=sys.stderr)
        return 2
    before = (f", {s['failed_before']} failed before and not retried (--retry-failed runs them)"
              if s["failed_before"] else "")
    print(f"sweep: {s['rows']} rows: {s['ran']} run ({s['failed']} failed), {s['skipped']} already done{before}; "
          f"{s['seconds']:.2f} s -> {os.path.join(a.out, 'results.csv')}")
    # Non-zero while any row of the study is failed: the table is not the study's yet.
    return 1 if s["failed"] or s["failed_before"] else 0


if __name__ == "__main__":
    # `python3 -m aerom.sweep`, as scripts/sweep.py: the package's own module runs (imported under
    # its name, so that what the workers get are aerom.sweep's functions, not this __main__
    # copy's), and multiprocessing is kept from importing this copy again in each worker (by its
    # name or path: with neither it does not, and runpy would warn that aerom.sweep is loaded).
    import aerom.sweep
    __spec__ = None
    del __file__
    sys.exit(aerom.sweep.main())
