"""The batch runner's throughput for `cargo xtask bench`: how many lane
changes (car + driver, the Monte Carlo study's variants and time steps)
a plain serial loop and a Dask cluster of 1 and 2 worker processes run per
second, what Dask costs per task, how much memory a worker holds, and from
those the projected wall time of a 100 000-run study on N workers.

    python batch_bench.py CAR_FMU DRIVER_FMU [--samples S] [--repeats R] [--tasks T]

Each measurement runs the shipped Monte Carlo study with S samples per speed
(7 speeds: 7 S runs) through `batch_runner.run_study`, into a fresh folder
each time, R times; the figures are the medians. What is measured:

Besides the wall time per run, the runs' own times (the runner's `seconds`:
the maneuver alone, where it ran) show what the worker process costs the
maneuver itself.

- `serial`: the runner's serial mode (this process, one instance per FMU,
  reset between runs), Parquet output included.
- `dask_1`, `dask_2`: the runner on a `distributed.LocalCluster` of 1 and 2
  worker processes (one thread each) started once beforehand (its start-up
  time is reported apart); the runner ships the FMUs in its worker plugin
  and collects the results into Parquet in this process, the client.

- `dask_2_single`: the 2-worker cluster again with one run per task
  (`runs_per_task=1`), to show what grouping the runs into tasks saves.

The modes take turns, round by round (Dask 1, Dask 2, Dask 2 with a task
per run, serial), so that a change of the machine's load falls on each alike.
- the overhead per run: Dask's time per run with 1 worker minus the serial
  loop's; the scheduler's own cost per task: T trivial tasks (`client.map`
  of a function that returns its argument) per second on each cluster.
- memory: each worker's resident set (psutil) before the first study and
  after each repeat, so its growth over the runs shows; the client's.
- the client's CPU time per run (psutil) during the Dask runs: the one
  process that receives every result and writes the Parquet files (with a
  LocalCluster it hosts the scheduler too), net of what it spends idle (its
  CPU time per second with the cluster idle, measured for 5 s: the
  scheduler's heartbeats and monitoring of the workers, a cost per second
  and per worker, not per run), and of that its main thread's, where the
  runner stores the results.

The projection for n runs on N workers is

    T(N) = n * max(c / N, s / K(N), k)

with c the time per run of one Dask worker (the runner's own fixed costs per
study included), s the scheduler's time per trivial task, K(N) the runs per
task the runner gives a study of n runs on N workers (batch_runner.task_size;
s / K is the throughput above which adding workers gains nothing) and k the
client's CPU time per run with the runner's grouping (it handles every
result in one process; with a LocalCluster, k holds the scheduler's share
too, so the bound is on the safe side); the cluster's start-up is not
included. Prints one JSON object (a single line) on stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import statistics
import sys
import tempfile
import threading
import time
import tomllib

import psutil

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples"))
import batch_maneuvers  # noqa: E402
import batch_runner  # noqa: E402

STUDY = REPO / "examples" / "studies" / "lane_change_monte_carlo.toml"
#: The study sizes of the projection, and its worker counts.
PROJECTED_RUNS = 100_000
PROJECTED_WORKERS = (1, 2, 8, 32, 128)
MB = 1024 * 1024


def rss_mb() -> float:
    """This process's resident set [MB] (run in a worker by `client.run`)."""
    return psutil.Process().memory_info().rss / MB


def identity(x):
    """A task that does nothing: what the scheduler costs by itself."""
    return x


def cpu_seconds() -> tuple[float, float]:
    """This process's CPU time so far (user + system) [s]: all threads, and
    the main thread's alone (where the runner stores each result; the other
    threads run Dask's event loop: the client's communication and, with a
    LocalCluster, the scheduler)."""
    process = psutil.Process()
    times = process.cpu_times()
    main = threading.main_thread().native_id
    own = next((t.user_time + t.system_time for t in process.threads() if t.id == main), math.nan)
    return times.user + times.system, own


def run_once(study, fmus: dict, scratch: pathlib.Path, label: str, **options) -> dict:
    """One run of the study into a fresh folder: wall time [s], runs, and the
    client's CPU time [s]; fails unless every run is ok (a benchmark of
    failing runs would measure the wrong thing)."""
    out = pathlib.Path(tempfile.mkdtemp(prefix=f"{label}_", dir=scratch))
    cpu, main_cpu = cpu_seconds()
    start = time.perf_counter()
    batch_runner.run_study(study, out, fmus=fmus, progress=False, **options)
    wall = time.perf_counter() - start
    cpu_after, main_after = cpu_seconds()
    runs = batch_runner.read_runs(out)
    statuses = runs.column("status").to_pylist()
    bad = [s for s in statuses if s != "ok"]
    if bad:
        messages = [m for m in runs.column("message").to_pylist() if m][:3]
        raise SystemExit(f"{label}: {len(bad)} of {len(statuses)} runs did not finish ok "
                         f"(first messages: {messages}); the benchmark needs them all ok")
    return {"wall_s": wall, "runs": len(statuses),
            "run_s": statistics.median(runs.column("seconds").to_pylist()),
            "client_cpu_s": cpu_after - cpu,
            "client_main_thread_cpu_s": main_after - main_cpu}


def summarise(rounds: list[dict], idle_cpu_per_s: float = 0.0) -> dict:
    """The medians of the repeats: wall time, time per run, runs per second,
    and the client's CPU time per run, net of what it spends idle
    (`idle_cpu_per_s` times the wall time) and in all."""
    runs = rounds[0]["runs"]
    wall = statistics.median(r["wall_s"] for r in rounds)
    return {"runs": runs, "repeats": len(rounds), "wall_s": wall,
            "walls_s": [r["wall_s"] for r in rounds],
            "per_run_s": wall / runs, "runs_per_s": runs / wall,
            # the maneuver alone, as the runner times it where it runs
            "run_median_s": statistics.median(r["run_s"] for r in rounds),
            "client_cpu_per_run_s": statistics.median(
                r["client_cpu_s"] - idle_cpu_per_s * r["wall_s"] for r in rounds) / runs,
            "client_cpu_gross_per_run_s":
                statistics.median(r["client_cpu_s"] for r in rounds) / runs,
            "client_main_thread_cpu_per_run_s":
                statistics.median(r["client_main_thread_cpu_s"] for r in rounds) / runs}


class Cluster:
    """A LocalCluster of `workers` one-thread processes and its client,
    with the time it took to start and its workers' memory."""

    def __init__(self, workers: int):
        from distributed import Client, LocalCluster

        start = time.perf_counter()
        self.workers = workers
        self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                    dashboard_address=None)
        self.client = Client(self.cluster)
        self.client.wait_for_workers(workers)
        self.startup_s = time.perf_counter() - start
        self.idle_cpu_per_s = self.idle_cpu()
        self.rss_before = self.worker_rss()
        self.rounds, self.rss_after, self.single = [], [], []

    def idle_cpu(self, seconds: float = 5.0) -> float:
        """The client process's CPU time per second while the cluster is idle
        [s/s]: with a LocalCluster the scheduler's heartbeats and monitoring
        of its workers, which go on whether runs come in or not."""
        time.sleep(1.0)  # the workers' registration settles
        before, _ = cpu_seconds()
        time.sleep(seconds)
        after, _ = cpu_seconds()
        return (after - before) / seconds

    def worker_rss(self) -> list[float]:
        return sorted(self.client.run(rss_mb).values())

    def run(self, study, fmus, scratch) -> None:
        self.rounds.append(run_once(study, fmus, scratch, f"dask{self.workers}",
                                    client=self.client))
        self.rss_after.append(self.worker_rss())

    def run_single(self, study, fmus, scratch) -> None:
        """The study in tasks of one run each."""
        self.single.append(run_once(study, fmus, scratch, f"dask{self.workers}_single",
                                    client=self.client, runs_per_task=1))

    def trivial_task_s(self, tasks: int, repeats: int) -> float:
        """The median time per task of `tasks` tasks that do nothing."""
        times = []
        for _ in range(repeats):
            begin = time.perf_counter()
            self.client.gather(self.client.map(identity, range(tasks), pure=False))
            times.append((time.perf_counter() - begin) / tasks)
        return statistics.median(times)

    def report(self, tasks: int, repeats: int) -> dict:
        result = summarise(self.rounds, self.idle_cpu_per_s)
        runs, after, workers = result["runs"], self.rss_after, self.workers
        result.update({
            "workers": workers,
            "client_idle_cpu_per_s": self.idle_cpu_per_s,
            "runs_per_task": batch_runner.task_size(runs, workers),
            "startup_s": self.startup_s,
            "trivial_tasks": tasks,
            "scheduler_per_task_s": self.trivial_task_s(tasks, repeats),
            "worker_rss_before_mb": self.rss_before,
            "worker_rss_after_mb": after[-1],
            "worker_rss_after_each_repeat_mb": after,
            # from the end of the first study to the end of the last: what
            # the instances and the runner keep growing by, run after run
            "worker_growth_mb_per_1000_runs": (
                1000 * statistics.mean(after[-1][w] - after[0][w] for w in range(workers))
                / (runs * (len(after) - 1) / workers) if len(after) > 1 else math.nan),
        })
        return result

    def close(self) -> None:
        self.client.close()
        self.cluster.close()


def measure(study, fmus, scratch, repeats: int, tasks: int) -> dict:
    """The three modes in rounds (Dask 1, Dask 2, serial, then again), so
    that a change of the machine's load in the meantime falls on each mode
    alike; both clusters are started first and stay up (idle between their
    turns)."""
    clusters = {}
    try:
        for workers in (1, 2):
            clusters[workers] = Cluster(workers)
        serial, client_rss = [], math.nan
        for round_ in range(repeats):
            for cluster in clusters.values():
                cluster.run(study, fmus, scratch)
            clusters[2].run_single(study, fmus, scratch)
            if round_ == 0:  # before this process ever ran the FMUs itself
                client_rss = rss_mb()
            serial.append(run_once(study, fmus, scratch, "serial", serial=True))
        return {"serial": summarise(serial),
                "dask_1": clusters[1].report(tasks, repeats),
                "dask_2": clusters[2].report(tasks, repeats),
                "dask_2_single": {**summarise(clusters[2].single, clusters[2].idle_cpu_per_s),
                                  "workers": 2, "runs_per_task": 1},
                "client_rss_mb": client_rss}
    finally:
        for cluster in clusters.values():
            cluster.close()


def projection(per_run_s: float, scheduler_s: float, client_s: float) -> list[dict]:
    """T(N) = n max(c / N, s / K(N), k) for the projected worker counts, and
    which term sets it."""
    rows = []
    for n_workers in PROJECTED_WORKERS:
        runs_per_task = batch_runner.task_size(PROJECTED_RUNS, n_workers)
        terms = {"workers": per_run_s / n_workers, "scheduler": scheduler_s / runs_per_task,
                 "client": client_s}
        bound = max(terms, key=terms.get)
        seconds = PROJECTED_RUNS * terms[bound]
        rows.append({"workers": n_workers, "runs_per_task": runs_per_task, "seconds": seconds,
                     "bound": bound})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("car", help="the car's FMU (SingleTrack.fmu)")
    parser.add_argument("driver", help="the driver's FMU (SingleTrackDriver.fmu)")
    parser.add_argument("--samples", type=int, default=20,
                        help="Monte Carlo samples per speed (7 speeds; default 20: 140 runs)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of each measurement")
    parser.add_argument("--tasks", type=int, default=1000, help="trivial tasks per repeat")
    arguments = parser.parse_args()
    fmus = {"car": str(pathlib.Path(arguments.car).resolve()),
            "driver": str(pathlib.Path(arguments.driver).resolve())}
    study = batch_runner.load_study(STUDY, samples=arguments.samples)
    with open(STUDY, "rb") as file:
        fixed = tomllib.load(file).get("fixed", {})
    settings = {**batch_maneuvers.MANEUVERS["lane_change"].settings, **fixed}
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="batch_bench_") as scratch:
        measured = measure(study, fmus, pathlib.Path(scratch), arguments.repeats, arguments.tasks)
    load_after = os.getloadavg()[0]
    serial, dask_1, dask_2 = measured["serial"], measured["dask_1"], measured["dask_2"]
    single = measured["dask_2_single"]
    overhead = dask_1["per_run_s"] - serial["per_run_s"]
    scheduler = min(dask_1["scheduler_per_task_s"], dask_2["scheduler_per_task_s"])
    client = statistics.median([dask_1["client_cpu_per_run_s"], dask_2["client_cpu_per_run_s"]])
    client_main = statistics.median([dask_1["client_main_thread_cpu_per_run_s"],
                                     dask_2["client_main_thread_cpu_per_run_s"]])
    report = {
        "maneuver": "lane_change",
        "study": STUDY.name,
        "samples_per_speed": arguments.samples,
        "step_s": settings["step_s"],
        "stop_s": settings["stop_s"],
        "cores": os.cpu_count(),
        # the machine's 1-minute load average before and after: how much else ran
        "load_average": [load_before, load_after],
        "client_rss_mb": measured["client_rss_mb"],
        "serial": serial,
        "dask_1": dask_1,
        "dask_2": dask_2,
        "dask_2_single": single,
        "overhead_per_run_s": overhead,
        "scheduler_per_task_s": scheduler,
        "client_cpu_per_run_s": client,
        "client_main_thread_cpu_per_run_s": client_main,
        "projection": {
            "runs": PROJECTED_RUNS,
            "model": "T(N) = n * max(c / N, s / K(N), k)",
            "c_per_run_s": dask_1["per_run_s"],
            "s_scheduler_per_task_s": scheduler,
            "k_client_per_run_s": client,
            "rows": projection(dask_1["per_run_s"], scheduler, client),
        },
    }
    print(json.dumps(report), flush=True)


if __name__ == "__main__":
    main()
