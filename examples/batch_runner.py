"""The batch runner: a study (a grid and random draws over the car's and the
driver's parameters, initial states and a maneuver's settings) expanded into
variants, each run through the FMUs, serially or on a Dask cluster, with the
results in Parquet. docs/batch.md is the specification; examples/batch.py is
its command line.

The pieces, in the order a run goes through them:

- `Instance`: one FMI 2.0 Co-Simulation instance, instantiated once and reset
  between runs, its log collected per instance.
"""

from __future__ import annotations

import ctypes
import itertools
import threading
from ctypes import c_double, c_int, c_uint

import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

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


class Instance:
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
        self.messages: list[str] = []
        self.name = f"{role}{next(_NAMES)}"
        _BY_NAME[self.name] = self
        self._buffers: dict = {}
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

    def is_integer(self, name: str) -> bool:
        return self.variables[name].type in ("Integer", "Enumeration")

    def _instantiate(self) -> None:
        self.slave.instantiate(loggingOn=True)
        self.slave.setDebugLogging(True, [])  # no categories given: all of them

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

    def _arrays(self, names: tuple):
        """The value references and value buffers of `names`, Reals and
        Integers apart, and where each name's value is in them."""
        if names not in self._buffers:
            unknown = [n for n in names if n not in self.variables]
            if unknown:
                raise KeyError(f"the {self.role} has no variable {', '.join(unknown)}; "
                               f"its variables are {', '.join(sorted(self.variables))}")
            reals = [n for n in names if not self.is_integer(n)]
            integers = [n for n in names if self.is_integer(n)]
            self._buffers[names] = (
                (c_uint * len(reals))(*(self.variables[n].valueReference for n in reals)),
                (c_double * len(reals))(),
                (c_uint * len(integers))(*(self.variables[n].valueReference for n in integers)),
                (c_int * len(integers))(),
                [(False, reals.index(n)) if n in reals else (True, integers.index(n)) for n in names])
        return self._buffers[names]

    def set(self, values: dict) -> None:
        """Sets `values` (name -> value) in one fmi2SetReal and one
        fmi2SetInteger call; Integer variables are given as int."""
        if not values:
            return
        real_refs, reals, int_refs, ints, order = self._arrays(tuple(values))
        for (integer, k), value in zip(order, values.values()):
            if integer:
                ints[k] = int(value)
            else:
                reals[k] = float(value)
        if len(real_refs):
            self.slave.fmi2SetReal(self.slave.component, real_refs, len(real_refs), reals)
        if len(int_refs):
            self.slave.fmi2SetInteger(self.slave.component, int_refs, len(int_refs), ints)

    def get(self, names: tuple) -> list:
        """The values of `names`, in order (Reals as float, Integers as int)."""
        real_refs, reals, int_refs, ints, order = self._arrays(tuple(names))
        if len(real_refs):
            self.slave.fmi2GetReal(self.slave.component, real_refs, len(real_refs), reals)
        if len(int_refs):
            self.slave.fmi2GetInteger(self.slave.component, int_refs, len(int_refs), ints)
        return [ints[k] if integer else reals[k] for integer, k in order]

    def do_step(self, t: float, h: float) -> None:
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self) -> None:
        """fmi2FreeInstance and the library unloaded; the Instance is unusable after."""
        _BY_NAME.pop(self.name, None)
        try:
            self.slave.freeInstance()
        finally:
            self.slave = None
