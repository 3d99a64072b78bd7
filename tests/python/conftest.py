"""Fixtures shared by the Python test suite: where the FMU is, its parameter
defaults (so that hand computations use the FMU's own start values), a
simulation helper with piecewise-constant inputs, helpers that open one
Co-Simulation or Model Exchange instance through fmpy's low-level API, and a
capture of the FMU's log.

The FMU is built by `cargo xtask fmu` into `target/fmu/SingleTrack.fmu`;
`SINGLETRACK_FMU` points the suite at another file.
"""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import shutil

import pytest

import fmpy
from fmpy.fmi2 import FMU2Model, FMU2Slave

import reference_model as ref
from fmu_helpers import FIGURES, LOG, input_signals, result_as_dict, set_values

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_FMU = REPO / "target" / "fmu" / "SingleTrack.fmu"


# --- The FMU's log (captured in fmu_helpers.LOG) -------------------------------

@pytest.fixture
def fmu_log():
    """The FMU's log messages of this test, as (status, category, message)."""
    LOG.clear()
    yield LOG
    LOG.clear()


# --- The FMU ------------------------------------------------------------------

@pytest.fixture(scope="session")
def fmu_path() -> str:
    path = pathlib.Path(os.environ.get("SINGLETRACK_FMU", DEFAULT_FMU))
    if not path.is_file():
        pytest.fail(
            f"FMU not found at {path}: build it with `cargo xtask fmu` "
            "(or point SINGLETRACK_FMU at an existing SingleTrack.fmu)",
            pytrace=False,
        )
    return str(path)


@pytest.fixture(scope="session")
def model_description(fmu_path):
    return fmpy.read_model_description(fmu_path)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    """The FMU extracted once per session (fmpy simulates a directory too)."""
    target = tmp_path_factory.mktemp("SingleTrack_fmu")
    fmpy.extract(fmu_path, unzipdir=str(target))
    yield str(target)
    shutil.rmtree(target, ignore_errors=True)


@pytest.fixture(scope="session")
def variables(model_description):
    """name -> ScalarVariable of the model description."""
    return {v.name: v for v in model_description.modelVariables}


def _start_value(variable):
    if variable.type == "Integer":
        return int(variable.start)
    if variable.type == "Boolean":
        return variable.start in ("true", "1", True)
    return float(variable.start)


@pytest.fixture(scope="session")
def params(model_description) -> dict:
    """Every parameter's default (start value), named like docs/model.md."""
    return {v.name: _start_value(v) for v in model_description.modelVariables
            if v.causality == "parameter"}


@pytest.fixture(scope="session")
def default_state(model_description) -> dict:
    """The states' start values (the DefaultExperiment's initial condition)."""
    return {v.name: _start_value(v) for v in model_description.modelVariables
            if v.name in ref.STATE_NAMES}


# --- Simulating with piecewise-constant inputs ----------------------------------

@pytest.fixture(scope="session")
def simulate(unzipdir, model_description):
    """simulate(start_values, schedule, stop_time, step, rtol, output) -> {name: array}

    Runs fmpy.simulate_fmu on the Co-Simulation FMU with communication step
    `step`, the FMU's relative tolerance `rtol` (None: fmpy passes the
    DefaultExperiment's), states and parameters from `start_values` and the
    inputs of a piecewise-constant `schedule` (see input_signals; without one
    the inputs keep their start values)."""

    def run(start_values=None, schedule=(), stop_time=10.0, step=0.01,
            rtol=None, output=None):
        kwargs = {}
        if schedule:
            kwargs["input"] = input_signals(schedule, stop_time)
        result = fmpy.simulate_fmu(
            unzipdir,
            model_description=model_description,
            start_time=0.0,
            stop_time=stop_time,
            output_interval=step,
            relative_tolerance=rtol,
            start_values=dict(start_values or {}),
            output=output,
            **kwargs,
        )
        return result_as_dict(result)

    return run


# --- One instance through fmpy's low-level API -------------------------------------

@pytest.fixture(scope="session")
def open_instance(unzipdir, model_description, variables):
    """open_instance(start_values, initialise=True, rtol=None, guid=None)

    A context manager yielding an fmpy FMU2Slave, instantiated with logging
    on, start values set before initialisation, and (by default) in step
    mode at t = 0. The instance is freed on exit."""

    @contextlib.contextmanager
    def open_(start_values=None, initialise=True, rtol=None, guid=None):
        fmu = FMU2Slave(
            guid=guid or model_description.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=model_description.coSimulation.modelIdentifier,
            instanceName="pytest",
        )
        try:
            fmu.instantiate(loggingOn=True)
        except Exception:
            fmu.freeLibrary()
            raise
        try:
            fmu.setDebugLogging(True, [])  # nCategories = 0: all categories
            if initialise:
                fmu.setupExperiment(tolerance=rtol, startTime=0.0)
                set_values(fmu, variables, start_values or {})
                fmu.enterInitializationMode()
                fmu.exitInitializationMode()
            yield fmu
        finally:
            fmu.freeInstance()

    return open_


@pytest.fixture(scope="session")
def open_model(unzipdir, model_description, variables):
    """open_model(start_values, until="continuous-time mode", rtol=None)

    A context manager yielding an fmpy FMU2Model (Model Exchange),
    instantiated with logging on and start values set before
    initialisation, in the phase `until`: "instantiated", "initialization
    mode", or (the default) "continuous-time mode" at t = 0, after the event
    iteration that settles the discrete state. The instance is freed on exit."""

    phases = ("instantiated", "initialization mode", "continuous-time mode")

    @contextlib.contextmanager
    def open_(start_values=None, until="continuous-time mode", rtol=None):
        if until not in phases:
            raise ValueError(f"until = {until!r}: one of {phases}")
        fmu = FMU2Model(
            guid=model_description.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=model_description.modelExchange.modelIdentifier,
            instanceName="pytest",
        )
        try:
            fmu.instantiate(loggingOn=True)
        except Exception:
            fmu.freeLibrary()
            raise
        try:
            fmu.setDebugLogging(True, [])  # nCategories = 0: all categories
            if until != "instantiated":
                fmu.setupExperiment(tolerance=rtol, startTime=0.0)
                set_values(fmu, variables, start_values or {})
                fmu.enterInitializationMode()
            if until == "continuous-time mode":
                fmu.exitInitializationMode()
                new_discrete_states_needed = True
                while new_discrete_states_needed:
                    new_discrete_states_needed = fmu.newDiscreteStates()[0]
                fmu.enterContinuousTimeMode()
            yield fmu
        finally:
            fmu.freeInstance()

    return open_


# --- Tables of worst errors, printed in pytest's terminal summary ---------------------
#
# pytest captures what a test prints; a table that tests fill and the session
# prints at its end shows in every run, `-q` included, passed or failed.

class ErrorTable:
    """A table of worst errors: add(row, column, value, tag, limit) keeps per
    cell the largest value seen (with its tag, e.g. which reference it is
    measured against); a value above its limit is marked '!'."""

    def __init__(self, title: str, columns, legend=()):
        self.title = title
        self.columns = list(columns)
        self.legend = list(legend)
        self.rows: list[str] = []
        self.cells: dict[tuple[str, str], tuple[float, str, float]] = {}

    def add(self, row: str, column: str, value: float, tag: str = "",
            limit: float = float("inf")):
        if row not in self.rows:
            self.rows.append(row)
        if column not in self.columns:
            self.columns.append(column)
        old = self.cells.get((row, column))
        if old is None or not value <= old[0]:  # NaN wins too
            self.cells[(row, column)] = (float(value), tag, limit)

    def lines(self) -> list[str]:
        def cell(row, column):
            if (row, column) not in self.cells:
                return "-"
            value, tag, limit = self.cells[(row, column)]
            return f"{value:.1e}{(' ' + tag) if tag else ''}{' !' if not value <= limit else ''}"

        first = max([len("maneuver"), *map(len, self.rows)])
        body = [[cell(r, c) for c in self.columns] for r in self.rows]
        widths = [max([len(c), *(len(b[i]) for b in body)]) for i, c in enumerate(self.columns)]
        out = ["maneuver".ljust(first) + "".join(f"  {c:>{w}}" for c, w in zip(self.columns, widths))]
        for r, b in zip(self.rows, body):
            out.append(r.ljust(first) + "".join(f"  {v:>{w}}" for v, w in zip(b, widths)))
        return out + self.legend


_ERROR_TABLES: dict[str, ErrorTable] = {}


@pytest.fixture(scope="session")
def error_table():
    """error_table(title, columns, legend) -> the session's ErrorTable of
    that title (created on first use), printed after the test session."""

    def get(title: str, columns=(), legend=()) -> ErrorTable:
        if title not in _ERROR_TABLES:
            _ERROR_TABLES[title] = ErrorTable(title, columns, legend)
        return _ERROR_TABLES[title]

    return get


# --- Figures and tables from pytest-xdist's workers -------------------------------
#
# Each worker fills its own FIGURES and tables; at its end it hands them to
# the controller, which merges them, so the summary is the same with or
# without workers.

# --- How many tests ran: --expected-test-count FILE ---------------------------------
#
# pytest exits 0 when tests are skipped, or when a file is no longer collected
# (renamed, or a parametrization that came out empty). With this option (which
# `cargo xtask test` passes) the run fails on any skip and when fewer tests
# pass than the number committed in FILE; a developer's partial run does not
# pass it.

def pytest_addoption(parser):
    parser.addoption(
        "--expected-test-count", metavar="FILE", default=None,
        help="fail on any skipped test and when fewer tests pass than the number in FILE")


_PASSED: set[str] = set()
_SKIPPED: dict[str, str] = {}
_COUNT_VERDICT: list[str] = []


def pytest_runtest_logreport(report):
    """Each test's outcome; on the controller, pytest-xdist replays the workers' reports here."""
    if report.skipped:  # a skip in any phase, an xfail too
        # A skip's longrepr is (file, line, reason).
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        _SKIPPED[report.nodeid] = str(reason)
    elif report.when == "call" and report.passed:
        _PASSED.add(report.nodeid)


def expected_test_count(path: pathlib.Path) -> int:
    """The number in FILE: its one line that is not a # comment."""
    lines = [line.strip() for line in path.read_text().splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    if len(lines) != 1 or not lines[0].isdigit():
        raise pytest.UsageError(
            f"{path} should hold the number of Python tests that must pass, one whole "
            f"number on a line of its own (beside # comments), not {lines!r}")
    return int(lines[0])


def check_test_count(session):
    path = pathlib.Path(session.config.getoption("expected_test_count"))
    expected = expected_test_count(path)
    problems = []
    if _SKIPPED:
        problems.append(f"{len(_SKIPPED)} tests skipped, and none may be: "
                        + "; ".join(f"{n}: {why}" for n, why in sorted(_SKIPPED.items())[:5]))
    if len(_PASSED) < expected:
        problems.append(f"{len(_PASSED)} tests passed, fewer than the {expected} of {path}: "
                        "a test file is no longer collected, or tests were removed "
                        "(if on purpose, lower the number there)")
    if problems:
        _COUNT_VERDICT.extend(problems)
        if session.exitstatus == pytest.ExitCode.OK:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED
    else:
        more = len(_PASSED) - expected
        _COUNT_VERDICT.append(
            f"{len(_PASSED)} tests passed, none skipped; expected at least {expected}"
            + (f" ({more} more: raise the number in {path})" if more else ""))


def pytest_sessionfinish(session):
    workeroutput = getattr(session.config, "workeroutput", None)
    if workeroutput is None and session.config.getoption("expected_test_count"):
        check_test_count(session)
    if workeroutput is not None:
        workeroutput["figures"] = json.dumps({
            "lines": FIGURES,
            "tables": [{"title": t.title, "columns": t.columns, "legend": t.legend,
                        "cells": [[r, c, *cell] for (r, c), cell in t.cells.items()]}
                       for t in _ERROR_TABLES.values()],
        })


def pytest_testnodedown(node, error):
    handed = json.loads(getattr(node, "workeroutput", {}).get("figures", "{}"))
    FIGURES.extend(handed.get("lines", []))
    for t in handed.get("tables", []):
        table = _ERROR_TABLES.setdefault(t["title"], ErrorTable(t["title"], t["columns"], t["legend"]))
        for row, column, value, tag, limit in t["cells"]:
            table.add(row, column, value, tag, limit)


def pytest_terminal_summary(terminalreporter):
    if _COUNT_VERDICT:
        terminalreporter.write_sep("=", "test count")
        for line in _COUNT_VERDICT:
            terminalreporter.write_line(line)
    if FIGURES:
        terminalreporter.write_sep("=", "measured figures: expected vs got")
        for line in FIGURES:
            terminalreporter.write_line(line)
    for table in _ERROR_TABLES.values():
        if table.rows:
            terminalreporter.write_sep("=", table.title)
            for line in table.lines():
                terminalreporter.write_line(line)
