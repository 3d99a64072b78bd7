"""Variables of an FMI 2.0 instance set and got by name, for the example
masters (in_a_system.FmuUnit) and the batch runner (batch_runner.Instance).

A class that mixes `ByName` in has `slave` (an fmpy FMU2Slave, instantiated)
and `variables` (name -> fmpy ModelVariable). The value-reference and value
arrays of a tuple of names are built once and kept: a master sets and gets
the same names at every communication step.
"""

from __future__ import annotations

from ctypes import c_double, c_int, c_uint


class ByName:
    """set(values) and get(names) by variable name, Reals and Integers apart."""

    slave = None
    variables: dict = {}

    @property
    def label(self) -> str:
        """What the messages call this instance: its instance name."""
        return self.slave.instanceName

    def is_integer(self, name: str) -> bool:
        return self.variables[name].type in ("Integer", "Enumeration")

    def _arrays(self, names: tuple):
        """The value references and value buffers of `names`, Reals and
        Integers apart, and where each name's value is in them."""
        buffers = self.__dict__.setdefault("_value_arrays", {})
        if names not in buffers:
            unknown = [n for n in names if n not in self.variables]
            if unknown:
                raise KeyError(f"the {self.label} has no variable {', '.join(unknown)}; "
                               f"its variables are {', '.join(sorted(self.variables))}")
            reals = [n for n in names if not self.is_integer(n)]
            integers = [n for n in names if self.is_integer(n)]
            buffers[names] = (
                (c_uint * len(reals))(*(self.variables[n].valueReference for n in reals)),
                (c_double * len(reals))(),
                (c_uint * len(integers))(*(self.variables[n].valueReference for n in integers)),
                (c_int * len(integers))(),
                [(False, reals.index(n)) if n in reals else (True, integers.index(n)) for n in names])
        return buffers[names]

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
