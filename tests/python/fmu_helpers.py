"""Helpers for the Python tests that are not fixtures: the two archives, the
capture of the FMU's log, value access by name through fmpy's low-level API
(FMI 2.0 and FMI 3.0), fmpy's input array for piecewise-constant inputs, and
simulation and instance helpers for either archive."""

from __future__ import annotations

import contextlib
import ctypes
import functools
from dataclasses import dataclass

import numpy as np

import fmpy
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Model, FMU3Slave, _FMU3
from fmpy.logging import addLoggerProxy

import reference_model as ref

# --- The FMU's log ------------------------------------------------------------
#
# fmpy formats the FMU's printf-style messages in a small native proxy that
# forwards them to ONE process-wide Python logger (a static pointer inside
# fmpy's logging library); every fmpy instance created with the default
# callbacks goes through it. We install our own logger there once, for the
# whole session, and keep it alive in this module: passing `logger=` to
# simulate_fmu would replace the static pointer with a callback that dies
# with that simulation and leave a dangling pointer for the next instance.
# So no test passes `logger=`; all read LOG instead.

LOG: list[tuple[int, str, str]] = []  # (status, category, message)


def _record(_env, _instance, status, category, message):
    entry = (int(status), (category or b"").decode("utf-8", "replace"),
             (message or b"").decode("utf-8", "replace"))
    LOG.append(entry)
    print(f"[FMU status={entry[0]} {entry[1]}] {entry[2]}")


_LOGGER = fmi2CallbackLoggerTYPE(_record)
_PROXY_INSTALLER = fmi2CallbackFunctions()
_PROXY_INSTALLER.logger = _LOGGER
addLoggerProxy(ctypes.byref(_PROXY_INSTALLER))


def log_fmi3(environment, status, category, message):
    """FMI 3.0's logger (fmi3LogMessageCallback), recording into LOG as the
    FMI 2.0 one does. FMI 3.0 passes the finished message, so there is no
    proxy: fmpy keeps the callback with the instance it is given to, which
    makes `logger=log_fmi3` safe for FMI 3.0 (and only there)."""
    _record(environment, None, status, category, message)


# --- Figures for the terminal summary --------------------------------------------
#
# pytest captures what a test prints; figures reported here are printed by
# conftest's pytest_terminal_summary at the end of every run, `-q` included.

FIGURES: list[str] = []


def report(line: str) -> None:
    """Adds one line of measured figures (expected vs got) to the run's summary."""
    FIGURES.append(line)


# --- Values by name -------------------------------------------------------------

#: The setter and C type of each variable type of the two archives: FMI 3.0
#: sets an Enumeration through fmi3SetInt64.
_SETTERS = {
    "Real": ("fmi2SetReal", ctypes.c_double),
    "Integer": ("fmi2SetInteger", ctypes.c_int),
    "Float64": ("fmi3SetFloat64", ctypes.c_double),
    "Int32": ("fmi3SetInt32", ctypes.c_int32),
    "Enumeration": ("fmi3SetInt64", ctypes.c_int64),
}


def set_values(fmu, variables, values: dict):
    """Set variables by name through the setter of their type (FMI 2.0 or
    FMI 3.0, as the variables are); returns the status of each call (a
    warning is returned, an error raises FMICallException)."""
    statuses = {}
    for name, value in values.items():
        var = variables[name]
        if var.type not in _SETTERS:
            raise TypeError(f"{name} is a {var.type}, which no test sets")
        setter, c_type = _SETTERS[var.type]
        vr = (ctypes.c_uint32 * 1)(var.valueReference)
        val = (c_type * 1)(value)
        if setter.startswith("fmi3"):
            statuses[name] = getattr(fmu, setter)(fmu.component, vr, 1, val, 1)
        else:
            statuses[name] = getattr(fmu, setter)(fmu.component, vr, 1, val)
    return statuses


def get_reals(fmu, variables, names) -> dict:
    """Real (FMI 2.0) or Float64 (FMI 3.0) variables by name."""
    vrs = [variables[n].valueReference for n in names]
    values = fmu.getFloat64(vrs) if isinstance(fmu, _FMU3) else fmu.getReal(vrs)
    return dict(zip(names, values))


# --- Piecewise-constant inputs for fmpy ------------------------------------------

def input_signals(schedule, stop_time: float) -> np.ndarray:
    """fmpy's structured input array for a piecewise-constant schedule
    [(t_k, {input: value}), ...]: every input of the FMU is present; an input
    changes at t_k (a repeated time is an input event for fmpy, which then
    steps exactly to t_k) and is held until the next change."""
    times = sorted({0.0, *[t for t, _ in schedule if 0.0 < t < stop_time]})
    pieces = [ref.schedule_inputs(schedule, t) for t in times]
    dtype = [("time", np.double)] + [
        (n, np.int32 if n == "gear" else np.double) for n in ref.INPUT_NAMES]
    rows = []
    for k, (t0, u) in enumerate(zip(times, pieces)):
        t1 = times[k + 1] if k + 1 < len(times) else stop_time
        values = tuple(u[n] for n in ref.INPUT_NAMES)
        rows.append((t0, *values))
        rows.append((t1, *values))
    return np.array(rows, dtype=dtype)


def result_as_dict(result) -> dict:
    return {name: np.asarray(result[name]) for name in result.dtype.names}


# --- The two archives -------------------------------------------------------------

@dataclass(frozen=True)
class Archive:
    """One packaged FMU as fmpy sees it: its FMI version ("2.0" or "3.0"),
    the archive's file, its model description and the folder it is
    extracted to."""

    version: str
    path: str
    model_description: object
    unzipdir: str

    @functools.cached_property
    def variables(self) -> dict:
        """name -> model variable."""
        return {v.name: v for v in self.model_description.modelVariables}

    @property
    def is_fmi3(self) -> bool:
        return self.version == "3.0"

    @property
    def logger(self) -> dict:
        """simulate_fmu's logger argument: FMI 3.0's log_fmi3, none for FMI
        2.0, whose messages reach LOG through the proxy installed above."""
        return {"logger": log_fmi3} if self.is_fmi3 else {}


def simulation(archive: Archive):
    """run(start_values, schedule, stop_time, step, rtol, output) -> {name: array}

    Runs fmpy.simulate_fmu on the archive's Co-Simulation FMU with
    communication step `step`, the FMU's relative tolerance `rtol` (None:
    fmpy passes the DefaultExperiment's), states and parameters from
    `start_values` and the inputs of a piecewise-constant `schedule` (see
    input_signals; without one the inputs keep their start values)."""

    def run(start_values=None, schedule=(), stop_time=10.0, step=0.01,
            rtol=None, output=None):
        kwargs = dict(archive.logger)
        if schedule:
            kwargs["input"] = input_signals(schedule, stop_time)
        result = fmpy.simulate_fmu(
            archive.unzipdir,
            model_description=archive.model_description,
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


@contextlib.contextmanager
def _instantiated(archive: Archive, kind, interface, guid=None):
    """An instance of fmpy's class `kind` for the archive's `interface`
    ("coSimulation" or "modelExchange"), instantiated with logging on in
    every category; freed on exit."""
    md = archive.model_description
    fmu = kind(guid=guid or md.guid, unzipDirectory=archive.unzipdir,
               modelIdentifier=getattr(md, interface).modelIdentifier, instanceName="pytest")
    try:
        if archive.is_fmi3:
            fmu.instantiate(loggingOn=True, logMessage=log_fmi3)
        else:
            fmu.instantiate(loggingOn=True)
    except Exception:
        fmu.freeLibrary()
        raise
    try:
        fmu.setDebugLogging(True, [])  # nCategories = 0: all categories
        yield fmu
    finally:
        fmu.freeInstance()


def enter_initialization_mode(fmu, archive: Archive, start_values=None, rtol=None):
    """Start values set, then initialization mode at t = 0 with relative
    tolerance `rtol`: FMI 2.0 through fmi2SetupExperiment, FMI 3.0 through
    fmi3EnterInitializationMode's arguments."""
    if archive.is_fmi3:
        set_values(fmu, archive.variables, start_values or {})
        fmu.enterInitializationMode(tolerance=rtol, startTime=0.0)
    else:
        fmu.setupExperiment(tolerance=rtol, startTime=0.0)
        set_values(fmu, archive.variables, start_values or {})
        fmu.enterInitializationMode()


def instance_opener(archive: Archive):
    """open_(start_values, initialise=True, rtol=None, guid=None)

    A context manager yielding an fmpy FMU2Slave or FMU3Slave of the
    archive, instantiated with logging on, start values set before
    initialisation, and (by default) in step mode at t = 0. The instance is
    freed on exit."""

    @contextlib.contextmanager
    def open_(start_values=None, initialise=True, rtol=None, guid=None):
        kind = FMU3Slave if archive.is_fmi3 else FMU2Slave
        with _instantiated(archive, kind, "coSimulation", guid) as fmu:
            if initialise:
                enter_initialization_mode(fmu, archive, start_values, rtol)
                fmu.exitInitializationMode()
            yield fmu

    return open_


#: The phases model_opener can leave an instance in.
MODEL_PHASES = ("instantiated", "initialization mode", "continuous-time mode")


def model_opener(archive: Archive):
    """open_(start_values, until="continuous-time mode", rtol=None)

    A context manager yielding an fmpy FMU2Model or FMU3Model (Model
    Exchange) of the archive, instantiated with logging on and start values
    set before initialisation, in the phase `until`: "instantiated",
    "initialization mode", or (the default) "continuous-time mode" at t = 0,
    after the event iteration that settles the discrete state. The instance
    is freed on exit."""

    @contextlib.contextmanager
    def open_(start_values=None, until="continuous-time mode", rtol=None):
        if until not in MODEL_PHASES:
            raise ValueError(f"until = {until!r}: one of {MODEL_PHASES}")
        kind = FMU3Model if archive.is_fmi3 else FMU2Model
        with _instantiated(archive, kind, "modelExchange") as fmu:
            if until != "instantiated":
                enter_initialization_mode(fmu, archive, start_values, rtol)
            if until == "continuous-time mode":
                fmu.exitInitializationMode()
                update = fmu.updateDiscreteStates if archive.is_fmi3 else fmu.newDiscreteStates
                while update()[0]:
                    pass
                fmu.enterContinuousTimeMode()
            yield fmu

    return open_
