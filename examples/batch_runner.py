"""The batch runner: a study (a grid and random draws over the car's and the
driver's parameters, initial states and a maneuver's settings) expanded into
variants, each run through the FMUs, serially or on a Dask cluster, with the
results in Parquet. docs/batch.md is the specification; examples/batch.py is
its command line.

The pieces, in the order a run goes through them:

- `load_study` reads a study file (TOML) into a `Study`; `expand` turns it
  into its variants, in a fixed order, each with its `run` index and `key`.
- `run_study` runs the variants that the output folder does not hold yet:
  serially in this process, or as Dask tasks on a `LocalCluster` or an
  existing cluster, a few tasks per worker thread in flight at a time.
- `Instance`: one FMI 2.0 Co-Simulation instance, instantiated once and reset
  between runs, its log collected per instance. On a Dask worker, `FmuPlugin`
  brings the FMUs' bytes, unzips them once per worker process, and each worker
  thread makes one Instance per FMU on first use.
- `execute` is one run: the instances reset, the maneuver run under a
  wall-clock limit, and whatever goes wrong recorded as the run's status and
  message instead of stopping the study.
- `Store` appends the results to Parquet (runs/ and series/) in chunks,
  atomically; `read_runs` and `read_series` read them back.
"""

from __future__ import annotations

import collections
import ctypes
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import pathlib
import shutil
import sys
import tempfile
import threading
import time
import tomllib
import zipfile

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

from fmu_values import ByName

# --- The FMU's log, per instance ------------------------------------------------
#
# fmpy formats the FMU's printf-style messages in a small native proxy that
# forwards them to ONE process-wide Python logger (a static pointer in fmpy's
# logging library), whichever instance logged. So the runner installs one
# logger for the process, the first time an Instance is made, and routes each
# message by the instance name the FMU passes back to the Instance of that
# name. The callback objects live in this module for the life of the process:
# the native proxy keeps a bare pointer to them.

_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
_BY_NAME: dict[str, "Instance"] = {}
_NAMES = itertools.count()
_INSTALL = threading.Lock()
_INSTALLED: list = []
#: How many Instances (each a library load and an fmi2Instantiate) this
#: process has made, per role: a Dask worker process makes one per FMU and thread.
LOADS: collections.Counter = collections.Counter()


def _route(_environment, instance_name, status, category, message) -> None:
    name = (instance_name or b"").decode("utf-8", "replace")
    text = (message or b"").decode("utf-8", "replace")
    label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
    line = f"{label} {(category or b'').decode('utf-8', 'replace')}: {text}"
    instance = _BY_NAME.get(name)
    if instance is not None:
        instance.messages.append(line)


def install_logger() -> None:
    """Makes the runner's router the process's FMU logger (once per process;
    again after someone else installed theirs, see `reinstall_logger`)."""
    with _INSTALL:
        if not _INSTALLED:
            reinstall_logger()


def reinstall_logger() -> None:
    """Installs the router as the process's FMU logger, whatever was there."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(_route)
    keep = callbacks.logger
    addLoggerProxy(ctypes.byref(callbacks))
    _INSTALLED.append((callbacks, keep))


class Instance(ByName):
    """One FMI 2.0 Co-Simulation instance of an unzipped FMU, through fmpy's
    FMU2Slave: instantiated once with logging on, reset between runs, its
    variables set and got by name (the value-reference arrays built once per
    tuple of names), and what the FMU logged since the last reset in
    `messages` ("<status> <category>: <message>").

    `role` is "car" or "driver": the prefix of the variant's names that go to
    this instance."""

    def __init__(self, role: str, unzipdir: str):
        install_logger()
        description = fmpy.read_model_description(unzipdir)
        self.role = role
        self.unzipdir = str(unzipdir)
        self.guid = description.guid
        self.variables = {v.name: v for v in description.modelVariables}
        self.defaults = {v.name: self._typed(v, v.start) for v in description.modelVariables
                         if v.start is not None}
        self.categories = [c.name for c in description.logCategories if c.name != "logAll"]
        self.messages: list[str] = []
        LOADS[role] += 1
        self.name = f"{role}{next(_NAMES)}"
        _BY_NAME[self.name] = self
        self.slave = FMU2Slave(guid=description.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier=description.coSimulation.modelIdentifier,
                               instanceName=self.name)
        self._instantiate()

    @staticmethod
    def _typed(variable, value):
        if variable.type in ("Integer", "Enumeration"):
            return int(value)
        if variable.type == "Boolean":
            return value in (True, "true", "1", 1)
        return float(value)

    @property
    def label(self) -> str:
        return self.role

    def _instantiate(self) -> None:
        self.slave.instantiate(loggingOn=True)
        # Every category but the per-step ones ("logAll": solver statistics
        # of each step), which would cost a Python call per step.
        if self.categories:
            self.slave.setDebugLogging(True, self.categories)

    def reset(self) -> None:
        """fmi2Reset, and the log cleared. An instance that cannot be reset
        (fmi2Reset fails, e.g. after fmi2Fatal) is freed and instantiated
        again from the same loaded library: no unzip, no new library load."""
        self.messages.clear()
        try:
            self.slave.reset()
        except Exception:
            try:
                self.slave.fmi2FreeInstance(self.slave.component)
            except Exception:
                pass
            self._instantiate()
        self.messages.clear()

    def begin(self, start_values: dict, tolerance: float | None = None) -> None:
        """fmi2SetupExperiment (start time 0, `tolerance` or the FMU's own),
        the start values set by name, then fmi2EnterInitializationMode."""
        self.slave.setupExperiment(tolerance=tolerance, startTime=0.0)
        self.set(start_values)
        self.slave.enterInitializationMode()

    def end_initialization(self) -> None:
        self.slave.exitInitializationMode()

    def do_step(self, t: float, h: float) -> None:
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self) -> None:
        """fmi2FreeInstance and the library unloaded; the Instance is unusable after."""
        _BY_NAME.pop(self.name, None)
        try:
            self.slave.freeInstance()
        finally:
            self.slave = None


# --- Studies and their variants --------------------------------------------------

ROLES = ("car", "driver")
#: The distributions a random variable may have, and their two numbers.
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "sd")}


class StudyError(ValueError):
    """A study that cannot run as written (an unknown name, a malformed
    table, an output folder of another study); the message says what to change."""


class TimeLimit(Exception):
    """Raised by a run's `tick` once the run is past its wall-clock limit."""


@dataclasses.dataclass
class Study:
    """A study file, read: `fixed` (name -> value), `grid` (name -> list of
    values, in the order written), `seed`, `samples` and `random` (name ->
    {"uniform" | "normal": [a, b], "relative": bool}); `samples` is 0 without
    a [random] table."""
    name: str
    description: str
    maneuver: str
    fixed: dict
    grid: dict
    seed: int | None
    samples: int
    random: dict
    path: str = ""

    def names(self) -> list[str]:
        """The variant values' names: the fixed ones, the grid's, the random ones."""
        return list(dict.fromkeys([*self.fixed, *self.grid, *self.random]))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Variant:
    """One variant: its index in the study's order, its key (what resume
    matches on) and its values (name -> value, as the study gives them)."""
    run: int
    key: str
    values: dict


def _scalar(name: str, value, where: str):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StudyError(f"{where}: {name} = {value!r} is not a number; "
                         "every value of a study is an integer or a float")
    return value


def parse_value(text: str):
    """A value from the command line: an integer if it reads as one, else a float."""
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            raise StudyError(f"{text!r} is not a number; give an integer or a float") from None


def load_study(path, samples: int | None = None, grid_overrides: dict | None = None,
               set_values: dict | None = None) -> Study:
    """The study of a TOML file. `samples` replaces [random].samples;
    `grid_overrides` (name -> list) replaces or adds grid axes (an added axis
    goes last, i.e. fastest); `set_values` (name -> value) adds fixed values
    and removes the name from the grid and the random variables. The names
    are checked against the maneuver and the FMUs by `expand`."""
    path = pathlib.Path(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise StudyError(f"no study file {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise StudyError(f"{path} is not valid TOML: {e}") from None
    where = path.name
    known = {"name", "description", "maneuver", "fixed", "grid", "random"}
    if extra := sorted(set(data) - known):
        raise StudyError(f"{where}: unknown key(s) {', '.join(extra)}; a study has {', '.join(sorted(known))}")
    for required in ("name", "maneuver"):
        if not isinstance(data.get(required), str):
            raise StudyError(f"{where}: `{required}` (a string) is missing")
    fixed = {n: _scalar(n, v, f"{where} [fixed]") for n, v in data.get("fixed", {}).items()}
    grid = {}
    for n, values in data.get("grid", {}).items():
        if not isinstance(values, list) or not values:
            raise StudyError(f"{where} [grid]: {n} must be a non-empty list of values")
        grid[n] = [_scalar(n, v, f"{where} [grid]") for v in values]
    random_table = dict(data.get("random", {}))
    seed, count, variables = None, 0, {}
    if random_table:
        seed, count = random_table.pop("seed", None), random_table.pop("samples", None)
        variables = random_table.pop("variables", {})
        if extra := sorted(random_table):
            raise StudyError(f"{where} [random]: unknown key(s) {', '.join(extra)}; "
                             "it has seed, samples and [random.variables]")
        if not isinstance(seed, int) or not isinstance(count, int) or count < 0:
            raise StudyError(f"{where} [random]: seed and samples must be integers (samples >= 0)")
        for n, spec in variables.items():
            kinds = [k for k in DISTRIBUTIONS if k in spec]
            extra = sorted(set(spec) - set(DISTRIBUTIONS) - {"relative"})
            if len(kinds) != 1 or extra or len(spec[kinds[0]]) != 2:
                raise StudyError(f"{where} [random.variables]: {n} = {spec!r}; write "
                                 "{ uniform = [low, high] } or { normal = [mean, sd] }, "
                                 "optionally with relative = true")
            variables[n] = {kinds[0]: [float(x) for x in spec[kinds[0]]],
                            "relative": bool(spec.get("relative", False))}
    if samples is not None:
        if not variables:
            raise StudyError(f"{where} has no [random] table: --samples needs random variables")
        count = int(samples)
    for n, values in (grid_overrides or {}).items():
        grid[n] = [_scalar(n, v, "--grid") for v in values]
    for n, value in (set_values or {}).items():
        fixed[n] = _scalar(n, value, "--set")
        grid.pop(n, None)
        variables.pop(n, None)
    return Study(name=data["name"], description=data.get("description", ""),
                 maneuver=data["maneuver"], fixed=fixed, grid=grid, seed=seed,
                 samples=count if variables else 0, random=variables, path=str(path))


def model_defaults(fmus: dict) -> dict:
    """"car.m" -> start value, ... for every variable with a start value of
    each FMU's model description (the parameters, initial states and inputs)."""
    defaults = {}
    for role, fmu in fmus.items():
        for v in fmpy.read_model_description(str(fmu)).modelVariables:
            if v.start is not None and v.causality != "independent":
                defaults[f"{role}.{v.name}"] = Instance._typed(v, v.start)
    return defaults


def known_defaults(maneuver, fmus: dict) -> dict:
    """Every name a study of `maneuver` may give, with its default: the
    maneuver's settings and the variables of the FMUs the maneuver uses."""
    return {**dict(maneuver.settings),
            **model_defaults({role: fmus[role] for role in maneuver.fmus})}


def variant_key(values: dict) -> str:
    """The first 16 hex digits of the sha256 of the values' canonical JSON
    (sorted names; floats as Python's repr, which json writes)."""
    return hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:16]


def draws(study: Study, defaults: dict) -> dict:
    """name -> the `samples` draws of each random variable: the i-th variable
    (0-based, in the order written) from its own stream
    numpy.random.default_rng([seed, i]), so that more samples keep the first
    ones; `relative` ones times their default."""
    out = {}
    for i, (name, spec) in enumerate(study.random.items()):
        rng = np.random.default_rng([study.seed, i])
        if "uniform" in spec:
            values = rng.uniform(*spec["uniform"], study.samples)
        else:
            values = rng.normal(*spec["normal"], study.samples)
        if spec["relative"]:
            values = values * float(defaults[name])
        out[name] = [float(x) for x in values]
    return out


def check_names(study: Study, defaults: dict) -> None:
    """Refuses a study with a name that is neither a setting of its maneuver
    nor a variable of the FMUs it uses, listing the known names."""
    unknown = [n for n in study.names() if n not in defaults]
    if unknown:
        settings = sorted(n for n in defaults if "." not in n)
        variables = {role: sorted(n.split(".", 1)[1] for n in defaults if n.startswith(role + "."))
                     for role in ROLES}
        lines = [f"{study.name}: unknown name(s) {', '.join(unknown)}.",
                 f"The settings of the maneuver {study.maneuver}: {', '.join(settings) or '(none)'}."]
        for role, names in variables.items():
            if names:
                lines.append(f"The {role}'s variables (as {role}.<name>): {', '.join(names)}.")
        raise StudyError("\n".join(lines))


def typed_like(name: str, value, default):
    """`value` as the type of its name's default: an int for an Integer
    variable (refused when it is not a whole number), a float otherwise, so
    that `60` and `60.0` are one variant with one key."""
    if isinstance(default, int) and not isinstance(default, bool):
        if float(value) != int(value):
            raise StudyError(f"{name} = {value!r}: {name} is an Integer variable; "
                             "give it a whole number")
        return int(value)
    return float(value)


def expand(study: Study, defaults: dict) -> list[Variant]:
    """The study's variants in order: the grid points with the first [grid]
    key slowest, and at each grid point the samples 0 .. samples - 1 (the same
    draws at every point); one variant per grid point without [random].
    `defaults` holds every known name (see `known_defaults`)."""
    check_names(study, defaults)
    drawn = draws(study, defaults)
    samples = range(study.samples) if study.random else [None]
    variants = []
    for point in itertools.product(*study.grid.values()):
        for sample in samples:
            values = dict(study.fixed)
            values.update(zip(study.grid, point))
            if sample is not None:
                values.update({n: d[sample] for n, d in drawn.items()})
            values = {n: typed_like(n, v, defaults[n]) for n, v in values.items()}
            variants.append(Variant(len(variants), variant_key(values), values))
    return variants


# --- One run -------------------------------------------------------------------------

def _failure_message(error: BaseException, units: dict) -> str:
    """The exception as `type: message`, then what the FMUs logged other
    than OK (the refusal's reason: the parameter and its range)."""
    lines = [f"{type(error).__name__}: {error}"]
    for role, unit in units.items():
        lines += [f"{role}: {m}" for m in unit.messages if not m.startswith("OK ")]
    return "\n".join(lines)


def execute(units: dict, maneuver, variant: Variant, time_limit: float | None,
            series_every: int = 1) -> dict:
    """One run of `variant` on `units` (role -> Instance): the instances
    reset, the maneuver run with `tick` raising TimeLimit past `time_limit`
    seconds of wall-clock time; any exception is the run's status ("timeout"
    for TimeLimit, "error" otherwise) and message, and the instances are
    reset after a failure so that the next run starts clean. Returns
    {"status", "message", "figures", "series", "seconds"}; the series are
    kept every `series_every`-th row (the first always)."""
    start = time.perf_counter()

    def tick(t: float) -> None:
        if time_limit is not None and time.perf_counter() - start > time_limit:
            raise TimeLimit(f"past the time limit of {time_limit:g} s of wall-clock time "
                            f"at t = {t:g} s of simulated time")

    for unit in units.values():
        unit.reset()
    values = {**dict(maneuver.settings), **variant.values}
    try:
        figures, series = maneuver.run(units, values, tick)
        status, message = "ok", ""
        series = {n: np.asarray(a, dtype=np.float64)[::series_every] for n, a in series.items()}
    except Exception as error:  # every failure of a run is a result of the study
        status = "timeout" if isinstance(error, TimeLimit) else "error"
        message = _failure_message(error, units)
        figures, series = {}, None
        for unit in units.values():
            unit.reset()
    return {"status": status, "message": message, "figures": figures, "series": series,
            "seconds": time.perf_counter() - start}


# --- The FMUs on the workers --------------------------------------------------------

#: This process's unzipped FMUs (role -> folder) and its threads' instances.
_PROCESS = {"unzipdirs": {}, "unzips": 0}
_THREAD = threading.local()


def unzip_fmus(blobs: dict, folder) -> dict:
    """Extracts each FMU's bytes (role -> bytes) into folder/<role>; counts it."""
    unzipdirs = {}
    for role, data in blobs.items():
        target = os.path.join(folder, role)
        shutil.rmtree(target, ignore_errors=True)
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            archive.extractall(target)
        unzipdirs[role] = target
    _PROCESS["unzipdirs"] = unzipdirs
    _PROCESS["unzips"] += 1
    return unzipdirs


def thread_units(roles) -> dict:
    """This thread's Instances of `roles`, made on first use from the
    process's unzipped FMUs."""
    units = getattr(_THREAD, "units", None)
    if units is None:
        units = _THREAD.units = {}
    made = {}
    for role in roles:
        if role not in _PROCESS["unzipdirs"]:
            raise RuntimeError(f"this process has no {role} FMU: the worker plugin that "
                               "brings the FMUs was not set up here")
        where = (role, _PROCESS["unzipdirs"][role], _PROCESS.get("plugin"))
        if where not in units:
            units[where] = Instance(role, where[1])
        made[role] = units[where]
    return made


def process_state() -> dict:
    """What this process loaded: its pid, the unzips and the Instances per role."""
    return {"pid": os.getpid(), "unzips": _PROCESS["unzips"], "loads": dict(LOADS)}


try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # the serial runner needs no Dask
    WorkerPlugin = object


class FmuPlugin(WorkerPlugin):
    """A Dask worker plugin holding the FMUs' bytes: each worker process
    (one that is running and any that joins later) unzips them once into its
    local directory; the worker threads then make their Instances from there."""

    def __init__(self, blobs: dict):
        self.blobs = blobs
        digest = hashlib.sha256(b"".join(blobs[r] for r in sorted(blobs))).hexdigest()[:12]
        self.name = f"singletrack-fmus-{digest}"

    def setup(self, worker):
        # Registered again (another study on the same cluster, same FMUs):
        # the process keeps what it unzipped and the instances made from it.
        if _PROCESS.get("plugin") != self.name:
            unzip_fmus(self.blobs, os.path.join(worker.local_directory, self.name))
            _PROCESS["plugin"] = self.name


def run_on_worker(maneuver, variants: list[Variant], time_limit, series_every) -> list[dict]:
    """Runs as one Dask task, one after the other on this worker thread's
    instances: a result per variant, each run isolated from the others."""
    from distributed import get_worker
    units = thread_units(maneuver.fmus)
    address, pid = get_worker().address, os.getpid()
    results = []
    for variant in variants:
        result = execute(units, maneuver, variant, time_limit, series_every)
        result["worker"], result["pid"] = address, pid
        results.append(result)
    return results


# --- The Parquet store -----------------------------------------------------------------

RUN_COLUMNS = ("run", "key")
RESULT_COLUMNS = ("status", "message")
TAIL_COLUMNS = ("seconds", "worker", "pid")


def _write_atomically(table: pa.Table, path: pathlib.Path) -> None:
    """Writes `table` to `path` through a temporary file in the same folder
    and a rename, so that a reader (or a resumed study) never sees half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, temporary = tempfile.mkstemp(prefix=".writing-", suffix=".parquet", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, temporary)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


def _part_number(path: pathlib.Path) -> int:
    return int(path.stem.split("-")[1])


def _parts(out) -> list[pathlib.Path]:
    folder = pathlib.Path(out) / "runs"
    return sorted(folder.glob("part-*.parquet"), key=_part_number) if folder.is_dir() else []


def read_runs(out) -> pa.Table:
    """The runs table of an output folder: one row per key, the latest row
    written for it (a retried or renumbered run supersedes the earlier one),
    in the order of `run`."""
    tables = [pq.read_table(p) for p in _parts(out)]
    if not tables:
        return pa.table({"run": pa.array([], pa.int64()), "key": pa.array([], pa.string())})
    # Parts of grown or changed studies may lack columns (null there) or
    # have a value column as int64 in one part and float64 in another.
    table = pa.concat_tables(tables, promote_options="permissive")
    keys = table.column("key").to_pylist()
    latest = {key: i for i, key in enumerate(keys)}
    table = table.take(sorted(latest.values()))
    return table.take(pa.compute.sort_indices(table, [("run", "ascending")]))


def read_series(out, run: int) -> dict:
    """The time series of run `run`: {"time": array, name: array}."""
    path = pathlib.Path(out) / "series" / f"run={int(run)}" / "part-0.parquet"
    if not path.is_file():
        raise FileNotFoundError(f"no series of run {run} in {out} (only ok runs have series)")
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}


class Store:
    """The output folder of a study: study.json, runs/part-NNNNN.parquet
    (the rows buffered and written every `chunk` rows or `seconds` seconds,
    and by `flush`) and series/run=<run>/part-0.parquet."""

    def __init__(self, out, study: Study, maneuver, variants: list[Variant],
                 chunk: int = 64, seconds: float = 5.0):
        self.out = pathlib.Path(out)
        self.maneuver = maneuver
        self.chunk, self.seconds = chunk, seconds
        self.rows: list[dict] = []
        self.last_flush = time.monotonic()
        parts = _parts(self.out)
        self.next_part = _part_number(parts[-1]) + 1 if parts else 0
        self.names = study.names()
        # A name's column is int64 when every variant's value is an int, else float64.
        self.types = {n: pa.int64() if all(isinstance(v.values.get(n), int) for v in variants)
                      else pa.float64() for n in self.names}
        self.written = 0

    def schema(self) -> pa.Schema:
        fields = [pa.field("run", pa.int64()), pa.field("key", pa.string())]
        fields += [pa.field(n, self.types[n]) for n in self.names]
        fields += [pa.field("status", pa.string()), pa.field("message", pa.string())]
        for f in self.maneuver.figures:
            fields.append(pa.field(f, pa.float64()))
        fields += [pa.field("seconds", pa.float64()), pa.field("worker", pa.string()),
                   pa.field("pid", pa.int64())]
        return pa.schema(fields)

    def add(self, variant: Variant, result: dict) -> None:
        """One run's result: its series written now (ok runs), its row buffered."""
        if result["status"] == "ok" and result["series"] is not None:
            self.write_series(variant.run, result["series"])
        row = {"run": variant.run, "key": variant.key}
        row.update({n: variant.values.get(n) for n in self.names})
        row["status"], row["message"] = result["status"], result["message"]
        for f in self.maneuver.figures:
            value = result["figures"].get(f, math.nan)
            row[f] = math.nan if value is None else float(value)
        row["seconds"], row["worker"], row["pid"] = result["seconds"], result["worker"], result["pid"]
        self.rows.append(row)
        if len(self.rows) >= self.chunk or time.monotonic() - self.last_flush >= self.seconds:
            self.flush()

    def add_rows(self, rows: list[dict], schema: pa.Schema) -> None:
        """Rows written as they are, in their own schema (earlier results
        with a new run index, whose columns may be another study's)."""
        self.flush()
        table = pa.Table.from_pylist(rows, schema=schema)
        _write_atomically(table, self.out / "runs" / f"part-{self.next_part:05d}.parquet")
        self.next_part += 1

    def write_series(self, run: int, series: dict) -> None:
        table = pa.table({n: pa.array(np.asarray(a, dtype=np.float64)) for n, a in series.items()})
        _write_atomically(table, self.out / "series" / f"run={run}" / "part-0.parquet")

    def flush(self) -> None:
        self.last_flush = time.monotonic()
        if not self.rows:
            return
        schema = self.schema()
        columns = {f.name: [r.get(f.name) for r in self.rows] for f in schema}
        table = pa.table({n: pa.array(v, schema.field(n).type) for n, v in columns.items()},
                         schema=schema)
        _write_atomically(table, self.out / "runs" / f"part-{self.next_part:05d}.parquet")
        self.next_part += 1
        self.written += len(self.rows)
        self.rows = []


def fmu_identity(fmus: dict) -> dict:
    """role -> {"file", "guid", "sha256"} of each FMU."""
    out = {}
    for role, path in fmus.items():
        data = pathlib.Path(path).read_bytes()
        out[role] = {"file": str(path), "guid": fmpy.read_model_description(str(path)).guid,
                     "sha256": hashlib.sha256(data).hexdigest()}
    return out


def claim_folder(out, study: Study, fmus: dict) -> None:
    """Writes study.json, after refusing a folder that holds another
    maneuver's results or results of other FMUs."""
    out = pathlib.Path(out)
    identity = fmu_identity(fmus)
    record = out / "study.json"
    if record.is_file():
        earlier = json.loads(record.read_text())
        if earlier["study"]["maneuver"] != study.maneuver:
            raise StudyError(f"{out} holds results of the maneuver {earlier['study']['maneuver']}, "
                             f"not {study.maneuver}: write this study into another folder (--out)")
        for role, now in identity.items():
            before = earlier["fmus"].get(role)
            if before and before["sha256"] != now["sha256"]:
                raise StudyError(f"{out} holds results of another {role} FMU ({before['file']}, "
                                 f"sha256 {before['sha256'][:12]}...) than {now['file']} "
                                 f"(sha256 {now['sha256'][:12]}...): write into another folder (--out)")
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps({"study": study.as_dict(), "fmus": identity}, indent=2)
    fd, temporary = tempfile.mkstemp(prefix=".study-", dir=out)
    with os.fdopen(fd, "w") as f:
        f.write(text + "\n")
    os.replace(temporary, record)


def renumber(store: Store, done: pa.Table, variants: list[Variant]) -> None:
    """Gives the earlier results their run index in this expansion (a grown
    study reorders its variants): the series folders moved, the rows
    written again with the new index (they supersede the old ones). Results
    of variants this study does not have (a grid cut with --grid, say) go
    after this study's, in their earlier order, so that no two results in
    the folder share a run index."""
    index = {v.key: v.run for v in variants}
    earlier = sorted(done.to_pylist(), key=lambda r: r["run"])
    for r in earlier:
        if r["key"] not in index:
            index[r["key"]] = len(index)
    rows = [r for r in earlier if r["run"] != index[r["key"]]]
    if not rows:
        return
    series = store.out / "series"
    moving = series / ".renumbering"
    moving.mkdir(parents=True, exist_ok=True)
    for r in rows:
        old = series / f"run={r['run']}"
        if old.is_dir():
            old.rename(moving / r["key"])
    for r in rows:
        r["run"] = index[r["key"]]
        parked = moving / r["key"]
        if parked.is_dir():
            shutil.rmtree(series / f"run={r['run']}", ignore_errors=True)
            parked.rename(series / f"run={r['run']}")
    shutil.rmtree(moving, ignore_errors=True)
    store.add_rows(rows, done.schema)


# --- The summary ---------------------------------------------------------------------

@dataclasses.dataclass
class Summary:
    """What a call of run_study did: the runs by status (skipped: already in
    the folder), its wall time and rate, the key figures' (min, mean, max)
    over the study's ok runs, and the first failures (run, status, message)."""
    study: str
    out: str
    ok: int = 0
    error: int = 0
    timeout: int = 0
    skipped: int = 0
    wall_seconds: float = 0.0
    figures: dict = dataclasses.field(default_factory=dict)
    failures: list = dataclasses.field(default_factory=list)
    total: int = 0

    @property
    def ran(self) -> int:
        return self.ok + self.error + self.timeout

    @property
    def runs_per_second(self) -> float:
        return self.ran / self.wall_seconds if self.wall_seconds > 0 else math.nan

    def format(self) -> str:
        lines = [f"{self.study}: {self.total} variants in {self.out}",
                 f"  ok {self.ok}, error {self.error}, timeout {self.timeout}, skipped {self.skipped}",
                 f"  {self.ran} runs in {self.wall_seconds:.1f} s: {self.runs_per_second:.2f} runs/s"]
        if self.figures:
            lines.append("  key figures over the study's ok runs (min / mean / max):")
            width = max(map(len, self.figures))
            for name, (lo, mean, hi) in self.figures.items():
                lines.append(f"    {name:<{width}}  {lo:.6g} / {mean:.6g} / {hi:.6g}")
        if self.failures:
            lines.append(f"  failures (first {len(self.failures)}):")
            for run, status, message in self.failures:
                first, *rest = message.splitlines() or [""]
                lines.append(f"    run {run} {status}: {first}")
                lines += [f"      {line}" for line in rest]
        return "\n".join(lines)


MAX_FAILURES = 5


def summarise(summary: Summary, out, maneuver, variants: list[Variant]) -> Summary:
    """Fills the figures and failures from the folder's rows of these variants."""
    keys = {v.key for v in variants}
    rows = [r for r in read_runs(out).to_pylist() if r["key"] in keys]
    for name in maneuver.figures:
        values = np.array([r.get(name) for r in rows if r["status"] == "ok"], dtype=float)
        values = values[np.isfinite(values)]
        if values.size:
            summary.figures[name] = (float(values.min()), float(values.mean()), float(values.max()))
    summary.failures = [(r["run"], r["status"], r["message"]) for r in rows
                        if r["status"] != "ok"][:MAX_FAILURES]
    return summary


# --- Running a study -----------------------------------------------------------------

def find_maneuver(name: str, maneuvers: dict | None = None):
    """The maneuver `name` of `maneuvers` (by default batch_maneuvers.MANEUVERS)."""
    if maneuvers is None:
        import batch_maneuvers
        maneuvers = batch_maneuvers.MANEUVERS
    if name not in maneuvers:
        raise StudyError(f"no maneuver {name!r}; the maneuvers are {', '.join(sorted(maneuvers))}")
    return maneuvers[name]


def code_archive(maneuver, folder) -> str:
    """A zip of the modules a worker needs to run `maneuver`, for
    client.upload_file: this module, the maneuver's module, and the modules of
    this module's folder (examples/) that this process has imported (the
    helpers the maneuvers use). The command line itself (__main__) stays home."""
    import inspect
    here = pathlib.Path(__file__).resolve()
    files = {here}
    module = inspect.getmodule(maneuver.run)
    if module is not None and getattr(module, "__file__", None):
        files.add(pathlib.Path(module.__file__).resolve())
    for loaded in list(sys.modules.values()):
        path = getattr(loaded, "__file__", None)
        if path and path.endswith(".py") and loaded.__name__ != "__main__" \
                and pathlib.Path(path).resolve().parent == here.parent:
            files.add(pathlib.Path(path).resolve())
    digest = hashlib.sha256(b"".join(f.read_bytes() for f in sorted(files))).hexdigest()[:12]
    archive = pathlib.Path(folder) / f"singletrack_batch_{digest}.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for f in sorted(files):
            z.write(f, f.name)
    return str(archive)


def window_size(client) -> int:
    """How many tasks are kept in flight: four per worker thread, so that a
    worker never waits for the next task while the client holds the rest."""
    threads = sum(client.nthreads().values())
    return 4 * max(threads, 1)


#: The most runs one task holds: a task of the lane change then takes a
#: couple of seconds, and a worker lost costs no more than that.
MOST_RUNS_PER_TASK = 16


def task_size(runs: int, threads: int) -> int:
    """How many runs make one task when the study does not say: as many as
    keep eight tasks per worker thread for the whole study (so that the
    workers stay evenly loaded to the end), at most MOST_RUNS_PER_TASK.
    Dask spends a few milliseconds of scheduler and client time per task
    whatever it holds, as much as a short run costs: tasks of several runs
    share it."""
    return max(1, min(MOST_RUNS_PER_TASK, runs // (8 * max(threads, 1))))


def run_serial(maneuver, fmus: dict, todo: list[Variant], store: Store, bar, time_limit,
               series_every, summary: Summary) -> None:
    """The plain loop in this process: one Instance per FMU, reset between runs."""
    # This process may have run other fmpy code since the router was
    # installed (simulate_fmu with a logger, say), which took fmpy's one
    # logger over: take it back for this study's messages.
    reinstall_logger()
    folder = tempfile.mkdtemp(prefix="singletrack-batch-")
    units = {}
    try:
        for role in maneuver.fmus:
            unzipped = os.path.join(folder, role)
            fmpy.extract(str(fmus[role]), unzipdir=unzipped)
            units[role] = Instance(role, unzipped)
        for variant in todo:
            result = execute(units, maneuver, variant, time_limit, series_every)
            result["worker"], result["pid"] = "serial", os.getpid()
            record(store, variant, result, bar, summary)
    finally:
        for unit in units.values():
            unit.free()
        shutil.rmtree(folder, ignore_errors=True)


def record(store: Store, variant: Variant, result: dict, bar, summary: Summary) -> None:
    """One result stored, counted in the summary and shown on the progress bar."""
    store.add(variant, result)
    setattr(summary, result["status"], getattr(summary, result["status"]) + 1)
    if result["status"] != "ok":
        bar.set_postfix(error=summary.error, timeout=summary.timeout, refresh=False)
    bar.update(1)


def run_dask(client, maneuver, fmus: dict, todo: list[Variant], store: Store, bar, time_limit,
             series_every, summary: Summary, ship_code: bool, task_runs: int | None = None) -> None:
    """The runs as Dask tasks of `task_runs` runs each (`task_size`'s
    choice when None), at most `window_size` tasks in flight: each finished task's
    results are stored and the next task submitted in its place."""
    from distributed import as_completed
    if ship_code:
        with tempfile.TemporaryDirectory() as folder:
            client.upload_file(code_archive(maneuver, folder))
    blobs = {role: pathlib.Path(fmus[role]).read_bytes() for role in maneuver.fmus}
    client.register_plugin(FmuPlugin(blobs))
    size = task_runs or task_size(len(todo), sum(client.nthreads().values()))
    chunks = (todo[i:i + size] for i in range(0, len(todo), size))
    by_key = {}

    def submit():
        chunk = next(chunks, None)
        if chunk is None:
            return None
        first = chunk[0]
        future = client.submit(run_on_worker, maneuver, chunk, time_limit, series_every,
                               key=f"runs-{first.run}-{first.key}-{len(chunk)}", pure=False)
        by_key[future.key] = chunk
        return future

    first = [f for f in (submit() for _ in range(window_size(client))) if f is not None]
    running = as_completed(first)
    for future in running:
        chunk = by_key.pop(future.key)
        try:
            results = future.result()
        except Exception as error:  # the task itself failed: its worker died, say
            results = [{"status": "error", "message": f"{type(error).__name__}: {error}",
                        "figures": {}, "series": None, "seconds": math.nan,
                        "worker": "", "pid": None} for _ in chunk]
        future.release()
        for variant, result in zip(chunk, results):
            record(store, variant, result, bar, summary)
        following = submit()
        if following is not None:
            running.add(following)


def run_study(study: Study, out, fmus: dict, scheduler: str | None = None, workers: int = 2,
              time_limit: float | None = 60.0, serial: bool = False, progress: bool = True,
              series_every: int = 1, retry_failed: bool = False, maneuvers: dict | None = None,
              client=None, runs_per_task: int | None = None) -> Summary:
    """Runs the variants of `study` that `out` does not hold yet (and with
    `retry_failed`, those that failed) and returns the Summary.

    `fmus`: role -> FMU file. Serially in this process with `serial`; else on
    the Dask cluster at `scheduler` (the code shipped with upload_file), or
    given as `client`, or on a LocalCluster of `workers` processes of one
    thread each, in tasks of `runs_per_task` runs (None: chosen from the
    study's size and the workers by `task_size`).
    `maneuvers` replaces batch_maneuvers.MANEUVERS."""
    from tqdm import tqdm
    if series_every < 1:
        raise StudyError(f"series_every = {series_every}: keep every 1st, 2nd, ... row (>= 1)")
    if runs_per_task is not None and runs_per_task < 1:
        raise StudyError(f"runs_per_task = {runs_per_task}: a task holds at least one run")
    task_runs = runs_per_task
    maneuver = find_maneuver(study.maneuver, maneuvers)
    missing = [r for r in maneuver.fmus if r not in fmus or not pathlib.Path(fmus[r]).is_file()]
    if missing:
        raise StudyError(f"the maneuver {maneuver.name} needs the {' and '.join(missing)} FMU: "
                         f"no such file {', '.join(str(fmus.get(r)) for r in missing)}")
    fmus = {role: fmus[role] for role in maneuver.fmus}
    variants = expand(study, known_defaults(maneuver, fmus))
    claim_folder(out, study, fmus)
    store = Store(out, study, maneuver, variants)
    done = read_runs(out)
    renumber(store, done, variants)
    status = dict(zip(done.column("key").to_pylist(),
                      done.column("status").to_pylist() if "status" in done.column_names else []))
    todo = [v for v in variants if v.key not in status
            or (retry_failed and status[v.key] != "ok")]
    summary = Summary(study=study.name, out=str(out), skipped=len(variants) - len(todo),
                      total=len(variants))
    start = time.perf_counter()
    bar = tqdm(total=len(todo), disable=not progress, unit="run", desc=study.name,
               file=sys.stderr, dynamic_ncols=True)
    try:
        if todo and serial:
            run_serial(maneuver, fmus, todo, store, bar, time_limit, series_every, summary)
        elif todo:
            from distributed import Client, LocalCluster
            if client is not None:
                run_dask(client, maneuver, fmus, todo, store, bar, time_limit, series_every,
                         summary, ship_code=False, task_runs=task_runs)
            elif scheduler:
                with Client(scheduler) as own:
                    run_dask(own, maneuver, fmus, todo, store, bar, time_limit, series_every,
                             summary, ship_code=True, task_runs=task_runs)
            else:
                with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, Client(cluster) as own:
                    run_dask(own, maneuver, fmus, todo, store, bar, time_limit, series_every,
                             summary, ship_code=False, task_runs=task_runs)
    finally:
        store.flush()
        bar.close()
    summary.wall_seconds = time.perf_counter() - start
    return summarise(summary, out, maneuver, variants)
