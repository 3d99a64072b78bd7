"""Runs a batch study: every variant of a study file through the FMUs, on a
Dask cluster (a LocalCluster on this machine by default), results in Parquet.

    .venv/bin/python examples/batch.py examples/studies/handling_map.toml --out target/batch/handling_map

prints a progress bar while it runs and a summary at the end. A rerun into
the same folder skips the variants already there; --retry-failed runs the
failed ones again. docs/batch.md specifies the study files, the variant names
and the output folder.

The exit status is 0 when the study ran, whether or not some variants failed
(a failed variant is a result, recorded with its message); 2 when the study
cannot run (an unknown name, a malformed file, a folder of another study).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pathlib
import signal
import sys

import batch_runner as br

REPO = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_FMUS = {"car": ("SINGLETRACK_FMU", REPO / "target" / "fmu" / "SingleTrack.fmu"),
                "driver": ("SINGLETRACK_DRIVER_FMU", REPO / "target" / "fmu" / "SingleTrackDriver.fmu")}


def assignment(text: str) -> tuple[str, str]:
    name, equals, value = text.partition("=")
    if not equals or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: write NAME=VALUE")
    return name.strip(), value.strip()


def parse_arguments(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="Run every variant of a study through the FMUs on a Dask cluster; "
                    "results in Parquet (see docs/batch.md).")
    parser.add_argument("study", type=pathlib.Path, help="the study file (TOML)")
    parser.add_argument("--out", type=pathlib.Path,
                        help="the output folder (default: target/batch/<study name>)")
    parser.add_argument("--scheduler", help="the address of a running Dask scheduler "
                                            "(default: a LocalCluster on this machine)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the LocalCluster, one thread each (default 2)")
    parser.add_argument("--time-limit", type=float, default=60.0,
                        help="wall-clock seconds a run may take before it is recorded as "
                             "timeout (default 60)")
    parser.add_argument("--samples", type=int, help="draws per grid point, replacing the study's")
    parser.add_argument("--grid", type=assignment, action="append", default=[],
                        metavar="NAME=V1,V2,...", help="replace or add a grid axis")
    parser.add_argument("--set", type=assignment, action="append", default=[],
                        metavar="NAME=VALUE", help="give every variant this value")
    parser.add_argument("--serial", action="store_true",
                        help="run the variants one after the other in this process, no Dask")
    parser.add_argument("--retry-failed", action="store_true",
                        help="run the variants recorded as error or timeout again")
    parser.add_argument("--runs-per-task", type=int, metavar="K",
                        help="runs per Dask task (default: chosen from the study's size, "
                             "at most 16, so that each worker thread gets about eight tasks)")
    parser.add_argument("--series-every", type=int, default=1, metavar="K",
                        help="keep every K-th row of the time series (default 1: all)")
    parser.add_argument("--fmu", help="the car FMU (default: $SINGLETRACK_FMU or "
                                      "target/fmu/SingleTrack.fmu)")
    parser.add_argument("--driver-fmu", help="the driver FMU (default: $SINGLETRACK_DRIVER_FMU "
                                             "or target/fmu/SingleTrackDriver.fmu)")
    parser.add_argument("--maneuvers", default="batch_maneuvers", metavar="MODULE",
                        help="the module (a name or a .py file) whose MANEUVERS the study's "
                             "maneuver is looked up in (default: batch_maneuvers)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser.parse_args(argv)


def maneuvers_of(module: str) -> dict:
    """MANEUVERS of a module given by name or as a .py file."""
    if module.endswith(".py"):
        path = pathlib.Path(module).resolve()
        sys.path.insert(0, str(path.parent))
        module = path.stem
    return importlib.import_module(module).MANEUVERS


def fmu_files(arguments) -> dict:
    given = {"car": arguments.fmu, "driver": arguments.driver_fmu}
    return {role: pathlib.Path(given[role] or os.environ.get(variable) or default)
            for role, (variable, default) in DEFAULT_FMUS.items()}


def stop_on_sigterm(*_):
    """SIGTERM ends the run as Ctrl-C does: the results so far are written."""
    raise SystemExit(128 + signal.SIGTERM)


def main(argv=None) -> int:
    arguments = parse_arguments(argv)
    signal.signal(signal.SIGTERM, stop_on_sigterm)
    out = arguments.out
    try:
        grid = {name: [br.parse_value(v) for v in values.split(",")]
                for name, values in arguments.grid}
        values = {name: br.parse_value(value) for name, value in arguments.set}
        study = br.load_study(arguments.study, samples=arguments.samples,
                              grid_overrides=grid, set_values=values)
        out = out or REPO / "target" / "batch" / study.name
        summary = br.run_study(study, out, fmus=fmu_files(arguments),
                               scheduler=arguments.scheduler, workers=arguments.workers,
                               time_limit=arguments.time_limit, serial=arguments.serial,
                               progress=not arguments.no_progress,
                               series_every=arguments.series_every,
                               retry_failed=arguments.retry_failed,
                               runs_per_task=arguments.runs_per_task,
                               maneuvers=maneuvers_of(arguments.maneuvers))
    except br.StudyError as error:
        print(f"batch: {error}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, SystemExit):
        print(f"batch: stopped; the results so far are in {out}: the same command again "
              "runs the rest", file=sys.stderr)
        raise
    print(summary.format())
    return 0


if __name__ == "__main__":
    sys.exit(main())
