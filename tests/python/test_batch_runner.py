"""The batch runner (examples/batch_runner.py, examples/batch.py) against
docs/batch.md: a study on a Dask LocalCluster gives the serial loop's
results bit for bit; a variant the FMU refuses or that runs past the time
limit is recorded and the others complete; a resumed or grown study runs only
what is missing; a folder of another maneuver is refused; an external cluster
started without the repository gets the code and the FMU shipped, loading
the FMU once per worker process; unknown names are refused; the command line
prints its progress and summary.

The runner is tested with a maneuver of its own, `swerve` (below): the car
alone at a constant steering angle for a short time, so that a study of a
dozen variants takes a fraction of a second; the shipped maneuvers are
tested in test_batch_maneuvers.py.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pyarrow.parquet as pq
import pytest

import fmpy
from fmpy.fmi1 import FMICallException

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
# On a worker of an external cluster this module comes in the code archive,
# next to batch_runner: the repository is not on its path there.
try:
    import batch_runner as br
except ImportError:
    sys.path.insert(0, str(EXAMPLES))
    import batch_runner as br

FMU = pathlib.Path(os.environ.get("SINGLETRACK_FMU", REPO / "target" / "fmu" / "SingleTrack.fmu"))
DRIVER_FMU = pathlib.Path(os.environ.get("SINGLETRACK_DRIVER_FMU",
                                         FMU.parent / "SingleTrackDriver.fmu"))
FMUS = {"car": FMU, "driver": DRIVER_FMU}
PYTHON = sys.executable
#: The columns that say where and how fast a run ran, not what it computed.
WHERE = ["seconds", "worker", "pid"]


# --- A maneuver of the tests' own --------------------------------------------------

@dataclass(frozen=True)
class Maneuver:
    """batch_maneuvers.Maneuver's fields, which are all the runner uses."""
    name: str
    fmus: tuple
    settings: dict
    figures: tuple
    series: tuple
    run: Callable


RECORDED = ("v", "a_y", "w_z")


def swerve(units, variant, tick):
    """The car from `speed_kmh` with the road wheels at `steer_deg` for
    `stop_s` seconds in steps of `step_s`: the peak |a_y|, the final speed,
    the number of steps, and v, a_y, w_z at every step."""
    car = units["car"]
    start = {n.split(".", 1)[1]: v for n, v in variant.items() if n.startswith("car.")}
    start.setdefault("v", variant["speed_kmh"] / 3.6)
    car.begin(start)
    car.end_initialization()
    car.set({"delta": math.radians(variant["steer_deg"])})
    h = variant["step_s"]
    steps = round(variant["stop_s"] / h)
    rows = [car.get(RECORDED)]
    for k in range(steps):
        car.do_step(k * h, h)
        rows.append(car.get(RECORDED))
        tick((k + 1) * h)
    rows = np.array(rows)
    figures = {"peak_a_y_mps2": float(np.abs(rows[:, 1]).max()), "final_v_mps": float(rows[-1, 0]),
               "steps": steps}
    return figures, {"time": np.arange(steps + 1) * h, **{n: rows[:, i] for i, n in enumerate(RECORDED)}}


SETTINGS = {"speed_kmh": 60.0, "steer_deg": 2.0, "stop_s": 0.4, "step_s": 0.01}
FIGURES = ("peak_a_y_mps2", "final_v_mps", "steps")
MANEUVERS = {"swerve": Maneuver("swerve", ("car",), SETTINGS, FIGURES, RECORDED, swerve),
             "swerve_again": Maneuver("swerve_again", ("car",), SETTINGS, FIGURES, RECORDED, swerve)}


# --- Helpers ------------------------------------------------------------------------

def write_study(folder: pathlib.Path, text: str, name: str = "study.toml") -> pathlib.Path:
    path = folder / name
    path.write_text(text)
    return path


MONTE_CARLO = """
name = "swerves"
description = "the runner's test study"
maneuver = "swerve"
[fixed]
"car.tyreModel" = 1
[grid]
speed_kmh = [50, 70]
[random]
seed = 7
samples = {samples}
[random.variables]
"car.m" = {{ uniform = [0.85, 1.15], relative = true }}
steer_deg = {{ normal = [2.0, 0.3] }}
"""


def monte_carlo(folder, samples=4):
    return br.load_study(write_study(folder, MONTE_CARLO.format(samples=samples)))


def run(study, out, **options):
    options = {"serial": True, "progress": False, "maneuvers": MANEUVERS, **options}
    return br.run_study(study, out, FMUS, **options)


def results(out):
    """The runs table without the columns of where and how fast, as rows."""
    return br.read_runs(out).drop(WHERE).to_pylist()


def same_rows(a, b):
    """Rows equal bit for bit (NaN equal to NaN)."""
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for k in x:
            both_nan = isinstance(x[k], float) and isinstance(y[k], float) and math.isnan(x[k]) and math.isnan(y[k])
            assert both_nan or x[k] == y[k], (k, x[k], y[k])


def same_series(out_a, out_b, runs):
    for r in runs:
        a, b = br.read_series(out_a, r), br.read_series(out_b, r)
        assert a.keys() == b.keys()
        for name in a:
            np.testing.assert_array_equal(a[name], b[name], err_msg=f"run {r} {name}")


def cli(*arguments, **options):
    return subprocess.run([PYTHON, str(EXAMPLES / "batch.py"), *map(str, arguments),
                           "--maneuvers", __file__, "--fmu", FMU],
                          capture_output=True, text=True, timeout=120, **options)


@pytest.fixture(scope="module", autouse=True)
def restore_the_suites_fmu_logger():
    """The runner installs its own FMU logger in this process (fmpy has one
    per process); the rest of the suite records the log through
    fmu_helpers' logger, so that one is put back after these tests."""
    yield
    try:
        import fmu_helpers
    except ImportError:
        return
    from fmpy.fmi2 import fmi2CallbackFunctions
    from fmpy.logging import addLoggerProxy
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmu_helpers._LOGGER
    addLoggerProxy(ctypes.byref(callbacks))
    _KEPT.append(callbacks)  # the native proxy keeps a bare pointer into it


_KEPT: list = []


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 worker processes of one thread each, as the runner's default."""
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


# --- (a) Dask gives the serial loop's results ------------------------------------------

def test_a_local_cluster_gives_the_serial_results_bit_for_bit(tmp_path, client):
    study = monte_carlo(tmp_path, samples=4)
    serial = run(study, tmp_path / "serial")
    dask = run(study, tmp_path / "dask", serial=False, client=client)
    assert (serial.ok, dask.ok, serial.error + dask.error + serial.timeout + dask.timeout) == (8, 8, 0)
    same_rows(results(tmp_path / "serial"), results(tmp_path / "dask"))
    same_series(tmp_path / "serial", tmp_path / "dask", range(8))
    # Tasks of three runs each (the last of two), one after the other on a worker's instances.
    grouped = run(study, tmp_path / "grouped", serial=False, client=client, runs_per_task=3)
    assert grouped.ok == 8
    same_rows(results(tmp_path / "serial"), results(tmp_path / "grouped"))
    same_series(tmp_path / "serial", tmp_path / "grouped", range(8))
    workers = set(br.read_runs(tmp_path / "dask").column("worker").to_pylist())
    assert workers <= set(client.nthreads()) and "serial" not in workers
    # Each worker process that ran variants unzipped the FMU once and made
    # one car instance, whatever number of runs it did.
    states = client.run(br.process_state)
    for worker in workers:
        assert states[worker]["unzips"] == 1 and states[worker]["loads"] == {"car": 1}, states

    # A reset instance behaves as a new one: each variant on an instance of
    # its own, never reset, gives the same figures and series.
    rows = {r["run"]: r for r in results(tmp_path / "serial")}
    folder = tmp_path / "fresh"
    fmpy.extract(str(FMU), unzipdir=str(folder))
    defaults = br.known_defaults(MANEUVERS["swerve"], FMUS)
    for variant in br.expand(study, defaults):
        car = br.Instance("car", str(folder))
        try:
            figures, series = swerve({"car": car}, {**SETTINGS, **variant.values}, lambda t: None)
        finally:
            car.free()
        for name in FIGURES:
            assert figures[name] == rows[variant.run][name]
        stored = br.read_series(tmp_path / "serial", variant.run)
        for name, values in series.items():
            np.testing.assert_array_equal(values, stored[name])


def test_a_a_few_tasks_per_worker_thread_are_in_flight_not_the_whole_study(tmp_path, client, monkeypatch):
    study = br.load_study(write_study(tmp_path, """
name = "window"
maneuver = "swerve"
[grid]
speed_kmh = [40, 45, 50, 55, 60, 65, 70, 75, 80, 85]
stop_s = [0.1, 0.2, 0.3]
"""))
    counts = {"submitted": 0, "stored": 0, "most": 0}

    class Counting:
        """The client, counting the tasks it was given and not yet stored."""
        def __getattr__(self, name):
            return getattr(client, name)

        def submit(self, *arguments, **options):
            counts["submitted"] += 1
            counts["most"] = max(counts["most"], counts["submitted"] - counts["stored"])
            return client.submit(*arguments, **options)

    record = br.record

    def counted(*arguments):
        counts["stored"] += 1
        record(*arguments)

    monkeypatch.setattr(br, "record", counted)
    summary = run(study, tmp_path / "out", serial=False, client=Counting())
    threads = sum(client.nthreads().values())
    assert summary.ok == counts["submitted"] == counts["stored"] == 30
    assert counts["most"] == 4 * threads < 30


def test_a_tasks_hold_runs_enough_for_eight_per_worker_thread_and_at_most_sixteen():
    # docs/batch.md: as many runs per task as keep about eight tasks per
    # worker thread, between 1 and 16.
    assert br.task_size(1400, 2) == 16  # 87 by the eight tasks, capped
    assert br.task_size(200, 2) == 12   # 200 // 16
    assert br.task_size(64, 2) == 4
    assert br.task_size(30, 2) == 1
    assert br.task_size(5, 8) == 1
    assert br.task_size(100_000, 64) == 16


def test_a_the_study_expands_in_the_documented_order_with_common_draws(tmp_path):
    study = monte_carlo(tmp_path, samples=3)
    defaults = br.known_defaults(MANEUVERS["swerve"], FMUS)
    variants = br.expand(study, defaults)
    m0 = float(fmpy.read_model_description(str(FMU)).modelVariables[
        [v.name for v in fmpy.read_model_description(str(FMU)).modelVariables].index("m")].start)
    mass = np.random.default_rng([7, 0]).uniform(0.85, 1.15, 3) * m0
    steer = np.random.default_rng([7, 1]).normal(2.0, 0.3, 3)
    # Each value typed as its name's default: tyreModel an Integer, the speed a float.
    expected = [{"car.tyreModel": 1, "speed_kmh": float(s), "car.m": float(mass[i]),
                 "steer_deg": float(steer[i])}
                for s in (50, 70) for i in range(3)]
    assert [v.values for v in variants] == expected
    assert [v.run for v in variants] == list(range(6))
    import hashlib
    assert [v.key for v in variants] == [
        hashlib.sha256(json.dumps(e, sort_keys=True).encode()).hexdigest()[:16] for e in expected]


def test_a_a_value_is_typed_as_its_default_so_that_60_and_60_0_are_one_variant(tmp_path):
    defaults = br.known_defaults(MANEUVERS["swerve"], FMUS)
    as_int = br.expand(br.load_study(write_study(tmp_path, """
name = "int_speed"
maneuver = "swerve"
[fixed]
"car.tyreModel" = 2.0
[grid]
speed_kmh = [60]
""")), defaults)
    as_float = br.expand(br.load_study(write_study(tmp_path, """
name = "float_speed"
maneuver = "swerve"
[fixed]
"car.tyreModel" = 2
[grid]
speed_kmh = [60.0]
""")), defaults)
    assert as_int[0].key == as_float[0].key
    assert as_int[0].values == {"car.tyreModel": 2, "speed_kmh": 60.0}
    assert type(as_int[0].values["car.tyreModel"]) is int
    assert type(as_int[0].values["speed_kmh"]) is float
    with pytest.raises(br.StudyError, match=r"car.tyreModel = 1.5: .*Integer variable; give it a whole number"):
        br.expand(br.load_study(write_study(tmp_path, """
name = "half_a_tyre"
maneuver = "swerve"
[fixed]
"car.tyreModel" = 1.5
""")), defaults)


def test_a_an_instance_that_cannot_be_reset_is_instantiated_again(tmp_path):
    folder = tmp_path / "car"
    fmpy.extract(str(FMU), unzipdir=str(folder))
    car = br.Instance("car", str(folder))
    loads = br.LOADS["car"]
    try:
        variant = {**SETTINGS, "stop_s": 0.1}
        reference = swerve({"car": car}, variant, lambda t: None)[0]

        def refuse():
            raise FMICallException("fmi2Reset", 3)
        car.slave.reset = refuse
        car.reset()
        assert swerve({"car": car}, variant, lambda t: None)[0] == reference
        assert br.LOADS["car"] == loads  # the same library, no new load
    finally:
        car.free()


# --- (b), (c) Failure isolation --------------------------------------------------------

@pytest.mark.parametrize("runs_per_task", [1, 4], ids=["a_task_per_run", "one_task_for_all"])
def test_b_a_refused_parameter_is_recorded_and_the_others_complete(tmp_path, client, runs_per_task):
    path = write_study(tmp_path, """
name = "with_a_bad_mass"
maneuver = "swerve"
[grid]
"car.m" = [1100.0, -5.0, 1300.0, 1400.0]
""")
    study = br.load_study(path)
    summary = run(study, tmp_path / "dask", serial=False, client=client, runs_per_task=runs_per_task)
    assert (summary.ok, summary.error, summary.timeout) == (3, 1, 0)
    rows = {r["car.m"]: r for r in results(tmp_path / "dask")}
    bad = rows[-5.0]
    assert bad["status"] == "error"
    minimum = next(v.min for v in fmpy.read_model_description(str(FMU)).modelVariables if v.name == "m")
    assert "FMICallException" in bad["message"]
    assert "m = -5" in bad["message"] and f"[{minimum}," in bad["message"], bad["message"]
    assert all(math.isnan(bad[f]) for f in FIGURES)
    assert not (tmp_path / "dask" / "series" / f"run={bad['run']}").exists()
    # The runs after the failure, on instances reset after it, are those of a clean serial loop.
    good = br.load_study(path, grid_overrides={"car.m": [1100.0, 1300.0, 1400.0]})
    run(good, tmp_path / "serial")
    clean = {r["car.m"]: r for r in results(tmp_path / "serial")}
    for m in (1100.0, 1300.0, 1400.0):
        assert rows[m]["status"] == "ok"
        for name in FIGURES:
            assert rows[m][name] == clean[m][name]
    assert summary.failures[0][1] == "error" and "m = -5" in summary.failures[0][2]


@pytest.mark.parametrize("runs_per_task", [1, 3], ids=["a_task_per_run", "one_task_for_all"])
def test_c_a_run_past_the_time_limit_is_a_timeout_and_the_others_complete(tmp_path, client, runs_per_task):
    study = br.load_study(write_study(tmp_path, """
name = "one_long_run"
maneuver = "swerve"
[grid]
stop_s = [0.2, 100000.0, 0.3]
"""))
    summary = run(study, tmp_path / "out", serial=False, client=client, time_limit=1.0,
                  runs_per_task=runs_per_task)
    assert (summary.ok, summary.error, summary.timeout) == (2, 0, 1)
    rows = {r["stop_s"]: r for r in results(tmp_path / "out")}
    assert rows[100000.0]["status"] == "timeout"
    assert "TimeLimit" in rows[100000.0]["message"] and "time limit of 1 s" in rows[100000.0]["message"]
    assert rows[0.2]["steps"] == 20 and rows[0.3]["steps"] == 30


# --- (d) Resume ------------------------------------------------------------------------

def rewrite_runs(out, keep):
    """The runs table of `out` cut to the rows whose run is in `keep`, as one part."""
    table = br.read_runs(out)
    mask = [r in keep for r in table.column("run").to_pylist()]
    shutil.rmtree(out / "runs")
    (out / "runs").mkdir()
    pq.write_table(table.filter(mask), out / "runs" / "part-00000.parquet")


def test_d_a_rerun_runs_only_the_dropped_variants(tmp_path):
    study = monte_carlo(tmp_path, samples=4)
    out = tmp_path / "out"
    run(study, out)
    first = results(out)
    kept = {0, 2, 3, 6}
    rewrite_runs(out, kept)
    before = {r["run"]: r["seconds"] for r in br.read_runs(out).to_pylist()}
    summary = run(study, out)
    assert (summary.skipped, summary.ok) == (4, 4)
    same_rows(results(out), first)
    after = {r["run"]: r["seconds"] for r in br.read_runs(out).to_pylist()}
    assert all(after[r] == before[r] for r in kept)  # the kept rows are the earlier ones
    again = run(study, out)
    assert (again.skipped, again.ran) == (8, 0)


def test_d_retry_failed_runs_the_failures_again_and_the_new_row_supersedes(tmp_path):
    study = br.load_study(write_study(tmp_path, """
name = "retry"
maneuver = "swerve"
[grid]
stop_s = [0.2, 0.3]
"""))
    out = tmp_path / "out"
    # No time at all: every run is past its limit at its first tick.
    assert run(study, out, time_limit=0.0).timeout == 2
    assert run(study, out, time_limit=60.0).ran == 0  # failures are results: skipped
    retried = run(study, out, time_limit=60.0, retry_failed=True)
    assert (retried.skipped, retried.ok) == (0, 2)
    assert [(r["stop_s"], r["status"], r["steps"]) for r in results(out)] == [(0.2, "ok", 20), (0.3, "ok", 30)]
    assert sum(pq.read_table(p).num_rows for p in (out / "runs").glob("part-*.parquet")) == 4


def test_d_the_command_killed_part_way_resumes_and_runs_each_variant_once(tmp_path):
    path = write_study(tmp_path, """
name = "many"
maneuver = "swerve"
[grid]
speed_kmh = [40, 50, 60, 70, 80]
steer_deg = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
stop_s = [0.2, 0.3, 0.4, 0.5, 0.6]
""")
    out = tmp_path / "out"
    command = [PYTHON, str(EXAMPLES / "batch.py"), path, "--out", out, "--serial", "--no-progress",
               "--maneuvers", __file__, "--fmu", FMU]
    process = subprocess.Popen(list(map(str, command)), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not list((out / "runs").glob("part-*.parquet")) and process.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.005)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert process.returncode == -signal.SIGKILL, "the study finished before it was killed"
    done = len(br.read_runs(out))
    assert 0 < done < 200
    finished = cli(path, "--out", out, "--serial", "--no-progress")
    assert finished.returncode == 0, finished.stderr
    assert f"skipped {done}" in finished.stdout and f"ok {200 - done}," in finished.stdout
    keys = [k for p in (out / "runs").glob("part-*.parquet") for k in pq.read_table(p).column("key").to_pylist()]
    assert len(keys) == len(set(keys)) == 200
    assert sorted(br.read_runs(out).column("run").to_pylist()) == list(range(200))
    assert all(s == "ok" for s in br.read_runs(out).column("status").to_pylist())
    assert len(list((out / "series").glob("run=*/part-0.parquet"))) == 200


def test_d_a_grown_study_runs_only_its_new_samples(tmp_path):
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    run(monte_carlo(tmp_path, samples=2), out)
    first = {r["key"]: r for r in br.read_runs(out).to_pylist()}
    grown = monte_carlo(tmp_path, samples=4)
    summary = run(grown, out)
    assert (summary.skipped, summary.ok) == (4, 4)
    # The first draws are kept: the earlier variants are among the grown ones, unchanged.
    rows = br.read_runs(out).to_pylist()
    assert {r["key"] for r in rows} >= set(first)
    for r in rows:
        if r["key"] in first:
            assert r["seconds"] == first[r["key"]]["seconds"]
    # Renumbered into the grown study's order, with their series: as a fresh run of it.
    run(grown, fresh)
    same_rows(results(out), results(fresh))
    same_series(out, fresh, range(8))


def test_d_a_cut_grid_keeps_the_other_results_apart(tmp_path):
    path = write_study(tmp_path, """
name = "cut"
maneuver = "swerve"
[grid]
speed_kmh = [40, 50, 60]
""")
    out = tmp_path / "out"
    run(br.load_study(path), out)
    by_speed = {r["speed_kmh"]: r for r in results(out)}
    summary = run(br.load_study(path, grid_overrides={"speed_kmh": [60, 70]}), out)
    assert (summary.skipped, summary.ok) == (1, 1)
    rows = results(out)
    # This study's variants first (60, 70), then the earlier ones it does not have (40, 50).
    assert [(r["run"], r["speed_kmh"]) for r in rows] == [(0, 60), (1, 70), (2, 40), (3, 50)]
    for r in rows:
        if r["speed_kmh"] in by_speed:
            assert r["final_v_mps"] == by_speed[r["speed_kmh"]]["final_v_mps"]
        series = br.read_series(out, r["run"])
        assert series["v"][0] == r["speed_kmh"] / 3.6 and series["v"][-1] == r["final_v_mps"]


# --- (e) Another maneuver into the same folder ---------------------------------------------

def test_e_a_rerun_with_another_maneuver_into_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "out"
    run(monte_carlo(tmp_path, samples=1), out)
    other = br.load_study(write_study(tmp_path, 'name = "other"\nmaneuver = "swerve_again"\n', "other.toml"))
    with pytest.raises(br.StudyError, match="maneuver swerve, not swerve_again"):
        run(other, out)
    refused = cli(tmp_path / "other.toml", "--out", out, "--serial")
    assert refused.returncode != 0 and "another folder" in refused.stderr
    assert len(br.read_runs(out)) == 2


# --- (f) An external cluster -----------------------------------------------------------

def test_f_an_external_cluster_gets_the_code_and_the_fmu_and_loads_it_once_per_process(tmp_path):
    from distributed import Client
    study_path = write_study(tmp_path, MONTE_CARLO.format(samples=3))
    cluster = tmp_path / "cluster"
    cluster.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    dask = str(pathlib.Path(PYTHON).parent / "dask")
    scheduler_file = cluster / "scheduler.json"
    processes = [subprocess.Popen([dask, "scheduler", "--scheduler-file", str(scheduler_file),
                                   "--no-dashboard", "--host", "127.0.0.1"],
                                  cwd=cluster, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 30
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        processes.append(subprocess.Popen(
            [dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
             "--local-directory", str(cluster)],
            cwd=cluster, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(address) as client:
            client.wait_for_workers(2, timeout=60)
            out = tmp_path / "external"
            finished = cli(study_path, "--out", out, "--scheduler", address, "--no-progress")
            assert finished.returncode == 0, finished.stderr
            assert "ok 6," in finished.stdout
            run(br.load_study(study_path), tmp_path / "serial")
            same_rows(results(out), results(tmp_path / "serial"))
            same_series(out, tmp_path / "serial", range(6))
            # Where the workers found the code, and what each process loaded.
            where = client.run(lambda: __import__("batch_runner").__file__)
            assert all(".zip" in path for path in where.values()), where
            states = client.run(lambda: __import__("batch_runner").process_state())
            assert len(states) == 2 and len({s["pid"] for s in states.values()}) == 2
            for state in states.values():
                assert state["unzips"] == 1 and state["loads"] == {"car": 1}, state
            assert set(br.read_runs(out).column("pid").to_pylist()) <= {s["pid"] for s in states.values()}
            client.shutdown()  # the scheduler and its workers, in order
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in reversed(processes):
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


# --- (g) Names -----------------------------------------------------------------------------

def test_g_unknown_names_are_refused_with_the_known_ones(tmp_path):
    path = write_study(tmp_path, """
name = "typos"
maneuver = "swerve"
[fixed]
"car.mass" = 1200.0
[grid]
sped_kmh = [50, 60]
""")
    study = br.load_study(path)
    with pytest.raises(br.StudyError) as refusal:
        br.expand(study, br.known_defaults(MANEUVERS["swerve"], FMUS))
    message = str(refusal.value)
    assert "car.mass" in message and "sped_kmh" in message
    for setting in SETTINGS:
        assert setting in message
    with_start = [v.name for v in fmpy.read_model_description(str(FMU)).modelVariables if v.start is not None]
    assert "m" in with_start and "tyreModel" in with_start
    listed = message.split("The car's variables (as car.<name>): ")[1].split(".\n")[0].rstrip(".")
    assert sorted(listed.split(", ")) == sorted(with_start)
    refused = cli(path, "--out", tmp_path / "out", "--serial")
    assert refused.returncode == 2 and "unknown name(s) car.mass, sped_kmh" in refused.stderr
    assert not (tmp_path / "out").exists()  # refused before anything ran


# --- (h) The command line's output ---------------------------------------------------------

def test_h_the_command_prints_its_progress_and_summary(tmp_path):
    path = write_study(tmp_path, """
name = "printed"
maneuver = "swerve"
[grid]
"car.m" = [1100.0, -5.0, 1300.0]
stop_s = [0.2, 0.3]
""")
    out = tmp_path / "out"
    shown = cli(path, "--out", out, "--workers", "2")
    assert shown.returncode == 0, shown.stderr  # failed variants are results
    assert "6/6" in shown.stderr and "100%" in shown.stderr
    rows = results(out)
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 4
    lines = shown.stdout.splitlines()
    assert lines[0] == f"printed: 6 variants in {out}"
    assert lines[1] == "  ok 4, error 2, timeout 0, skipped 0"
    peak = [r["peak_a_y_mps2"] for r in ok]
    figure = next(line for line in lines if line.strip().startswith("peak_a_y_mps2"))
    assert figure.split()[1:] == [f"{min(peak):.6g}", "/", f"{np.mean(peak):.6g}", "/", f"{max(peak):.6g}"]
    assert "failures (first 2):" in shown.stdout and "m = -5" in shown.stdout
    quiet = cli(path, "--out", out, "--serial", "--no-progress")
    assert quiet.returncode == 0 and "%|" not in quiet.stderr
    assert "ok 0, error 0, timeout 0, skipped 6" in quiet.stdout
