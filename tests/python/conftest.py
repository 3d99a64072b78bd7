"""Fixtures shared by the Python test suite: where the two archives are (FMI
2.0 and FMI 3.0), their parameter defaults (so that hand computations use the
FMU's own start values), a simulation helper with piecewise-constant inputs,
helpers that open one Co-Simulation or Model Exchange instance through fmpy's
low-level API, and a capture of the FMU's log.

`cargo xtask fmu` writes `target/fmu/SingleTrack.fmu` (FMI 2.0) and
`target/fmu/SingleTrack-fmi3.fmu` (FMI 3.0); `SINGLETRACK_FMU` points the
suite at another FMI 2.0 archive and `SINGLETRACK_FMU3` at another FMI 3.0
one (by default the FMI 3.0 archive beside the FMI 2.0 one).

A test that is the same for both versions takes the fixture `archive`, which
runs it once per archive (ids `fmi2` and `fmi3`); the fixtures without a
version in their name (`fmu_path`, `model_description`, `simulate`,
`open_instance`, ...) are those of the FMI 2.0 archive.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil

import pytest

import fmpy

import reference_model as ref
from fmu_helpers import (FIGURES, LOG, Archive, instance_opener, model_opener, simulation)

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_FMU = REPO / "target" / "fmu" / "SingleTrack.fmu"
#: The FMI 3.0 archive's file name, beside the FMI 2.0 one.
FMU3_NAME = "SingleTrack-fmi3.fmu"


# --- The FMU's log (captured in fmu_helpers.LOG) -------------------------------

@pytest.fixture
def fmu_log():
    """The FMU's log messages of this test, as (status, category, message)."""
    LOG.clear()
    yield LOG
    LOG.clear()


# --- The two archives ------------------------------------------------------------

def archive_file(version: str) -> pathlib.Path:
    """Where the archive of FMI `version` ("2.0" or "3.0") is."""
    fmu2 = pathlib.Path(os.environ.get("SINGLETRACK_FMU", DEFAULT_FMU))
    if version == "2.0":
        return fmu2
    return pathlib.Path(os.environ.get("SINGLETRACK_FMU3", fmu2.parent / FMU3_NAME))


def open_archive(version: str, tmp_path_factory) -> Archive:
    """The archive of FMI `version`, its model description read and the
    archive extracted once (fmpy simulates a directory too)."""
    path = archive_file(version)
    variable = "SINGLETRACK_FMU" if version == "2.0" else "SINGLETRACK_FMU3"
    if not path.is_file():
        pytest.fail(
            f"FMI {version} FMU not found at {path}: build it with `cargo xtask fmu` "
            f"(or point {variable} at an existing one)",
            pytrace=False,
        )
    target = tmp_path_factory.mktemp(f"SingleTrack_fmi{version[0]}")
    fmpy.extract(str(path), unzipdir=str(target))
    return Archive(version, str(path), fmpy.read_model_description(str(path)), str(target))


@pytest.fixture(scope="session")
def fmi2_archive(tmp_path_factory):
    archive = open_archive("2.0", tmp_path_factory)
    yield archive
    shutil.rmtree(archive.unzipdir, ignore_errors=True)


@pytest.fixture(scope="session")
def fmi3_archive(tmp_path_factory):
    archive = open_archive("3.0", tmp_path_factory)
    yield archive
    shutil.rmtree(archive.unzipdir, ignore_errors=True)


@pytest.fixture(scope="session", params=["fmi2", "fmi3"])
def archive(request) -> Archive:
    """Each archive in turn: a test that takes it runs once per FMI version."""
    return request.getfixturevalue(f"{request.param}_archive")


@pytest.fixture(scope="session")
def fmu_path(fmi2_archive) -> str:
    return fmi2_archive.path


@pytest.fixture(scope="session")
def model_description(fmi2_archive):
    return fmi2_archive.model_description


@pytest.fixture(scope="session")
def unzipdir(fmi2_archive):
    """The FMI 2.0 FMU extracted once per session."""
    return fmi2_archive.unzipdir


@pytest.fixture(scope="session")
def variables(fmi2_archive):
    """name -> ScalarVariable of the model description."""
    return fmi2_archive.variables


def start_value(variable):
    """A variable's start value as the Python number it stands for."""
    if variable.type in ("Integer", "Int32", "Int64", "Enumeration"):
        return int(variable.start)
    if variable.type == "Boolean":
        return variable.start in ("true", "1", True)
    return float(variable.start)


@pytest.fixture(scope="session")
def params(model_description) -> dict:
    """Every parameter's default (start value), named like docs/model.md."""
    return {v.name: start_value(v) for v in model_description.modelVariables
            if v.causality == "parameter"}


@pytest.fixture(scope="session")
def default_state(model_description) -> dict:
    """The states' start values (the DefaultExperiment's initial condition)."""
    return {v.name: start_value(v) for v in model_description.modelVariables
            if v.name in ref.STATE_NAMES}


# --- Simulating with piecewise-constant inputs ----------------------------------

@pytest.fixture(scope="session")
def simulate(fmi2_archive):
    """simulate(start_values, schedule, stop_time, step, rtol, output) -> {name: array}

    fmu_helpers.simulation of the FMI 2.0 archive: fmpy.simulate_fmu on the
    Co-Simulation FMU with piecewise-constant inputs."""
    return simulation(fmi2_archive)


@pytest.fixture(scope="session")
def simulate_archive(archive):
    """The same as `simulate`, once per archive."""
    return simulation(archive)


# --- One instance through fmpy's low-level API -------------------------------------

@pytest.fixture(scope="session")
def open_instance(fmi2_archive):
    """open_instance(start_values, initialise=True, rtol=None, guid=None)

    A context manager yielding an fmpy FMU2Slave, instantiated with logging
    on, start values set before initialisation, and (by default) in step
    mode at t = 0 (fmu_helpers.instance_opener). The instance is freed on exit."""
    return instance_opener(fmi2_archive)


@pytest.fixture(scope="session")
def open_model(fmi2_archive):
    """open_model(start_values, until="continuous-time mode", rtol=None)

    A context manager yielding an fmpy FMU2Model (Model Exchange) in the
    phase `until` (fmu_helpers.model_opener). The instance is freed on exit."""
    return model_opener(fmi2_archive)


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
