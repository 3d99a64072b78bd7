"""The car and the driver in a system: the lane change and a lap of the
track, co-simulated from the SSP archives and OSP files that `cargo xtask fmu`
writes into target/system/, and the coupling error of the communication step.

    .venv/bin/python examples/in_a_system.py [--systems DIR] [--master M] [--out DIR]

runs both systems (LaneChange.ssp, Track.ssp) with both tyre models through
one master (`loop`, the plain master loop below, by default; `libcosim-ssp`,
`libcosim-osp`, `fmpy-ssp`), prints the key figures (cones hit, distance of
the CoG from the centre line, lap time), measures the coupling error of the
steps 1 .. 50 ms against the 0.1 ms run (`--no-study` skips it) and writes
in_a_system.png (the paths, cones and lane edges), coupling_error.png and
in_a_system.csv.

The masters, each on the same files:

- `loop`: this module's master loop (fmpy's FMU2Slave for each component of
  the SSD): libcosim's fixed-step algorithm written out: the inputs are
  exchanged during initialisation, then every step each component steps from
  t to t + h with the inputs of t, and the outputs are transferred; its time
  grid is libcosim's, integer nanoseconds. `first_step="fmpy"` reproduces
  what fmpy's SSP runner does instead (see `run_fmpy_ssp`).
- `libcosim-ssp`, `libcosim-osp`: libcosimpy's CosimExecution from the SSP
  archive and from OspSystemStructure.xml. libcosim's SSP loader applies the
  bindings of parameters and inputs only, so the car's bound initial state
  (outputs) is set here through the execution's initial values.
- `fmpy-ssp`: fmpy.ssp.simulation.simulate_ssp (what fmpy.ssp.simulate
  exports), which reads the SSD's components and connections but not its
  parameter bindings (they are passed as its `parameter_set`), feeds 0 to
  every input in the first step and reports the connectors only.
"""

from __future__ import annotations

import argparse
import atexit
import math
import os
import pathlib
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field

import numpy as np

import fmpy
from fmpy.fmi2 import FMU2Slave

import double_lane_change as dlc
from fmu_values import ByName
import singletrack as st

DEFAULT_SYSTEMS = st.REPO / "target" / "system"
SYSTEMS = ("LaneChange", "Track")
MASTERS = ("loop", "libcosim-ssp", "libcosim-osp", "fmpy-ssp")
#: Communication steps of the coupling-error study [s] and its reference.
STUDY_STEPS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
REFERENCE_STEP = 0.0001
#: How long the study runs each system [s]: the lane change to its end, the
#: track for one lap (about 46.5 s) and a little more.
STUDY_STOP = {"LaneChange": 9.0, "Track": 50.0}
NANO = 1_000_000_000

#: What a run records: the car's motion and the driver's commands and arc length.
RECORD = {"car": ("x", "y", "psi", "v", "w_z", "a_y", "w_mot"),
          "driver": ("delta", "phi", "F_B", "gear", "s")}

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


# --- The system as the SSD describes it -----------------------------------------------

@dataclass
class System:
    """One SSP archive, extracted: its components (name -> extracted FMU
    folder), connections (start component, connector, end component,
    connector), every component's parameter bindings (name -> value, typed as
    the binding says), and the DefaultExperiment's stop time."""
    name: str
    path: pathlib.Path
    components: dict
    connections: list
    bindings: dict
    stop_time: float
    folder: str = field(repr=False, default="")

    def model_description(self, component: str):
        return fmpy.read_model_description(self.components[component])


_EXTRACTED: dict[str, System] = {}


def read_ssp(path) -> System:
    """The system of an SSP archive (extracted once per process, removed at exit)."""
    path = pathlib.Path(path).resolve()
    if str(path) in _EXTRACTED:
        return _EXTRACTED[str(path)]
    folder = tempfile.mkdtemp(prefix=f"{path.stem}_")
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    with zipfile.ZipFile(path) as archive:
        archive.extractall(folder)
    root = ET.parse(os.path.join(folder, "SystemStructure.ssd")).getroot()
    system = root.find("ssd:System", NS)
    components, bindings = {}, {}
    for component in system.findall("ssd:Elements/ssd:Component", NS):
        name = component.get("name")
        unzipped = os.path.join(folder, "fmus", name)
        fmpy.extract(os.path.join(folder, component.get("source")), unzipdir=unzipped)
        components[name] = unzipped
        bindings[name] = {}
        for parameter in component.findall(
                "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/"
                "ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
            (value,) = list(parameter)
            kind = value.tag.split("}")[1]
            if kind not in ("Real", "Integer"):
                raise ValueError(f"{path.name}: {name}.{parameter.get('name')} is bound as {kind}; "
                                 "the car's and the driver's parameters are Real or Integer")
            bindings[name][parameter.get("name")] = (float if kind == "Real" else int)(value.get("value"))
    connections = [(c.get("startElement"), c.get("startConnector"),
                    c.get("endElement"), c.get("endConnector"))
                   for c in system.findall("ssd:Connections/ssd:Connection", NS)]
    experiment = root.find("ssd:DefaultExperiment", NS)
    result = System(path.stem, path, components, connections, bindings,
                    float(experiment.get("stopTime")), folder)
    _EXTRACTED[str(path)] = result
    return result


def locate_systems(folder=None) -> pathlib.Path:
    """The folder of the systems: `folder`, else $SINGLETRACK_SYSTEMS, else target/system."""
    folder = pathlib.Path(folder or os.environ.get("SINGLETRACK_SYSTEMS") or DEFAULT_SYSTEMS)
    if not (folder / "LaneChange.ssp").is_file():
        raise SystemExit(f"no LaneChange.ssp in {folder}: write the systems with `cargo xtask fmu` "
                         "(or pass --systems / set SINGLETRACK_SYSTEMS)")
    return folder


# --- The plain master loop -----------------------------------------------------------

class FmuUnit(ByName):
    """One FMI 2.0 Co-Simulation instance through fmpy's FMU2Slave, with its
    variables got and set by name (arrays built once per list of names)."""

    def __init__(self, name: str, unzipdir: str, start_values: dict):
        description = fmpy.read_model_description(unzipdir)
        self.variables = {v.name: v for v in description.modelVariables}
        self.slave = FMU2Slave(guid=description.guid, unzipDirectory=unzipdir,
                               modelIdentifier=description.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)  # no tolerance: each FMU's default, as libcosim
        self.set(start_values)

    def enter_initialization(self) -> None:
        self.slave.enterInitializationMode()

    def exit_initialization(self) -> None:
        self.slave.exitInitializationMode()

    def do_step(self, t: float, h: float) -> None:
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


def time_grid(step: float, stop: float, first_step: str):
    """The communication points (t, h) of a run.

    libcosim counts time in integer nanoseconds and hands the FMUs
    t = n / 1e9 and h = (n + dn) / 1e9 - n / 1e9; fmpy's SSP runner adds the
    step to a float time while it is below the stop time."""
    if first_step == "fmpy":
        t = 0.0
        while t < stop:
            yield t, step
            t += step
        return
    dn, n_stop = round(step * NANO), round(stop * NANO)
    for n in range(0, n_stop, dn):
        yield n / NANO, (n + dn) / NANO - n / NANO


def run_loop(system: System, step: float, stop: float | None = None, parameters=None,
             units=None, first_step: str = "libcosim", record=RECORD, record_every: int = 1) -> dict:
    """The system through the plain master loop: {"component.name": array,
    "time": array}, sampled at every communication point from t = 0.

    `parameters` ({component: {name: value}}) override the SSD's bindings;
    `units` ({component: factory(start_values) -> unit}) replace a
    component by another object with FmuUnit's methods (e.g. a reference
    implementation). `first_step="libcosim"` follows libcosim's fixed-step
    algorithm (the connected inputs exchanged twice during initialisation,
    once more after it); `"fmpy"` follows fmpy's SSP runner: nothing exchanged
    before the first step, whose inputs are all 0, and float time.
    `record_every` keeps every so many communication points only."""
    stop = system.stop_time if stop is None else stop
    bindings = {c: {**values, **(parameters or {}).get(c, {})} for c, values in system.bindings.items()}
    made = {}
    try:
        for name, folder in system.components.items():
            factory = (units or {}).get(name)
            made[name] = factory(bindings[name]) if factory else FmuUnit(name, folder, bindings[name])
        incoming = {name: [] for name in made}  # end unit -> [(start unit, output, input)]
        for start, output, end, input_ in system.connections:
            incoming[end].append((start, output, input_))
        outputs = {name: tuple(dict.fromkeys([o for s, o, _ in sum(incoming.values(), []) if s == name]
                                             + list(record.get(name, ()))))
                   for name in made}

        def exchange():
            values = {name: dict(zip(outputs[name], unit.get(outputs[name])))
                      for name, unit in made.items()}
            for end, links in incoming.items():
                made[end].set({i: values[s][o] for s, o, i in links})
            return values

        log = {"time": []} | {f"{c}.{n}": [] for c, names in record.items() for n in names}

        def keep(t, values):
            log["time"].append(t)
            for c, names in record.items():
                for n in names:
                    log[f"{c}.{n}"].append(values[c][n])

        for unit in made.values():
            unit.enter_initialization()
        if first_step == "fmpy":
            for unit in made.values():
                unit.exit_initialization()
            values = {name: dict(zip(outputs[name], unit.get(outputs[name])))
                      for name, unit in made.items()}
            for end, links in incoming.items():
                made[end].set({i: 0 for _, _, i in links})
        else:
            for _ in made:
                exchange()
            for unit in made.values():
                unit.exit_initialization()
            values = exchange()
        keep(0.0, values)
        for k, (t, h) in enumerate(time_grid(step, stop, first_step), start=1):
            for unit in made.values():
                unit.do_step(t, h)
            values = exchange()
            if k % record_every == 0:
                keep(t + h, values)
    finally:
        for unit in made.values():
            unit.free()
    return {name: np.asarray(values) for name, values in log.items()}


# --- libcosim and fmpy's SSP runner ----------------------------------------------------

def run_libcosim(path, step: float | None = None, stop: float | None = None,
                 parameters=None, record=RECORD) -> dict:
    """The system through libcosimpy: from an SSP archive (`step` overrides
    the SSD's fixed-step master; None keeps it) or an OspSystemStructure.xml
    (its BaseStepSize). Sampled at every step, as run_loop."""
    from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableCausality
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    path = pathlib.Path(path)
    if path.suffix == ".ssp":
        execution = (CosimExecution.from_ssp_file(str(path)) if step is None else
                     CosimExecution.from_ssp_file(str(path), step_size=round(step * NANO)))
        if stop is None:
            stop = read_ssp(path).stop_time
    else:
        execution = CosimExecution.from_osp_config_file(str(path))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    variables = {c: {v.name.decode(): v for v in execution.slave_variables(i)} for c, i in index.items()}
    values_to_set = {}
    if path.suffix == ".ssp":
        # libcosim's SSP loader applies the bindings of parameters and inputs
        # only: it warns on the car's initial states (outputs) and keeps their
        # start values. Set them as the SSD binds them.
        for component, bindings in read_ssp(path).bindings.items():
            values_to_set[component] = {
                n: v for n, v in bindings.items()
                if variables[component][n].causality == CosimVariableCausality.OUTPUT.value}
    for component, values in (parameters or {}).items():
        values_to_set.setdefault(component, {}).update(values)
    for component, values in values_to_set.items():
        for name, value in values.items():
            v = variables[component][name]
            if isinstance(value, int):
                ok = execution.integer_initial_value(index[component], v.reference, value)
            else:
                ok = execution.real_initial_value(index[component], v.reference, float(value))
            assert ok, f"libcosim refused {component}.{name} = {value}"
    log = {"time": []} | {f"{c}.{n}": [] for c, names in record.items() for n in names}
    integer = {c: {n: variables[c][n].type == 1 for n in names} for c, names in record.items()}

    def keep(t_ns):
        log["time"].append(t_ns / NANO)
        for c, names in record.items():
            reals = [n for n in names if not integer[c][n]]
            ints = [n for n in names if integer[c][n]]
            for n, value in zip(reals, observer.last_real_values(
                    index[c], [variables[c][n].reference for n in reals])):
                log[f"{c}.{n}"].append(value)
            for n, value in zip(ints, observer.last_integer_values(
                    index[c], [variables[c][n].reference for n in ints])):
                log[f"{c}.{n}"].append(value)

    assert execution.step(), "libcosim's first step failed"
    # The observer keeps the values after each step: t = 0 is not observed.
    status = execution.status()
    keep(status.current_time)
    stop_ns = round(stop * NANO) if stop is not None else None
    while status.current_time < stop_ns:
        assert execution.step(), f"libcosim's step at {status.current_time / NANO} s failed"
        status = execution.status()
        keep(status.current_time)
    assert CosimExecutionState(status.state) != CosimExecutionState.ERROR
    del execution, observer
    return {name: np.asarray(values) for name, values in log.items()}


def fmpy_parameter_set(system: System, parameters=None):
    """The SSD's own bindings (and `parameters` over them) as the
    ParameterSet that fmpy's runner takes, named "component.variable"."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    values = {c: {**b, **(parameters or {}).get(c, {})} for c, b in system.bindings.items()}
    return ParameterSet(parameters=[
        Parameter(name=f"{c}.{n}", type="Integer" if isinstance(v, int) else "Real", value=v)
        for c, named in values.items() for n, v in named.items()])


def run_fmpy_ssp(system: System, step: float, stop: float | None = None, parameters=None) -> dict:
    """The system through fmpy.ssp.simulate.simulate_ssp. Its rows are the
    connectors after each step, stamped with the step's start time: returned
    here stamped with its end, as run_loop's (t = 0 is not reported)."""
    # fmpy.ssp.simulate re-exports it but parses sys.argv when imported
    from fmpy.ssp.simulation import simulate_ssp

    stop = system.stop_time if stop is None else stop
    rows = simulate_ssp(str(system.path), stop_time=stop, step_size=step,
                        parameter_set=fmpy_parameter_set(system, parameters))
    result = {name: np.asarray(rows[name]) for name in rows.dtype.names if name != "time"}
    result["time"] = np.asarray(rows["time"]) + step
    return result


def run(master: str, systems: pathlib.Path, name: str, step: float | None = None,
        parameters=None) -> dict:
    """One system through one master by its name (the command line's --master)."""
    system = read_ssp(systems / f"{name}.ssp")
    if master == "libcosim-ssp":  # without a step of its own, libcosim takes the SSD's
        return run_libcosim(system.path, step, parameters=parameters)
    if master == "libcosim-osp":
        return run_libcosim(systems / name / "OspSystemStructure.xml", parameters=parameters,
                            stop=system.stop_time)
    step = system_step(system) if step is None else step
    if master == "loop":
        return run_loop(system, step, parameters=parameters)
    if master == "fmpy-ssp":
        return run_fmpy_ssp(system, step, parameters=parameters)
    raise ValueError(f"unknown master {master!r}: loop, libcosim-ssp, libcosim-osp or fmpy-ssp")


def system_step(system: System) -> float:
    """The fixed step of the SSD's OMSimulator annotation (the one step the file gives)."""
    root = ET.parse(os.path.join(system.folder, "SystemStructure.ssd")).getroot()
    for element in root.iter():
        if element.tag.endswith("FixedStepMaster") and element.get("stepSize"):
            return float(element.get("stepSize"))
    return 0.01


# --- The courses, for distances and pictures --------------------------------------------

class Polyline:
    """A centre line as a fine polyline (x, y): the signed distance of a
    point from it (left positive) and the arc length of its foot. The
    nearest segment is one of the two beside the nearest vertex (the line is
    smooth and sampled finely); a closed line (last point = first) wraps."""

    def __init__(self, x, y, closed: bool = False):
        from scipy.spatial import cKDTree

        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        self.closed = closed
        self.dx, self.dy = np.diff(self.x), np.diff(self.y)
        self.length2 = self.dx**2 + self.dy**2
        self.s = np.concatenate([[0.0], np.cumsum(np.sqrt(self.length2))])
        vertices = len(self.x) - 1 if closed else len(self.x)
        self.tree = cKDTree(np.column_stack([self.x[:vertices], self.y[:vertices]]))

    def project(self, qx, qy) -> tuple[np.ndarray, np.ndarray]:
        """(s, e) of each point (qx, qy): the nearer segment's foot."""
        qx, qy = np.atleast_1d(np.asarray(qx, float)), np.atleast_1d(np.asarray(qy, float))
        _, vertex = self.tree.query(np.column_stack([qx, qy]))
        segments = len(self.dx)
        if self.closed:
            candidates = ((vertex - 1) % segments, vertex % segments)
        else:
            candidates = (np.clip(vertex - 1, 0, segments - 1), np.clip(vertex, 0, segments - 1))
        best = None
        for i in candidates:
            t = np.clip(((qx - self.x[i]) * self.dx[i] + (qy - self.y[i]) * self.dy[i])
                        / self.length2[i], 0.0, 1.0)
            fx, fy = self.x[i] + t * self.dx[i], self.y[i] + t * self.dy[i]
            distance2 = (qx - fx) ** 2 + (qy - fy) ** 2
            s = self.s[i] + t * (self.s[i + 1] - self.s[i])
            e = (self.dx[i] * (qy - fy) - self.dy[i] * (qx - fx)) / np.sqrt(self.length2[i])
            if best is None:
                best = (distance2, s, e)
            else:
                closer = distance2 < best[0]
                best = (np.where(closer, distance2, best[0]), np.where(closer, s, best[1]),
                        np.where(closer, e, best[2]))
        return best[1], best[2]


def track_centre_line(p: dict, ds: float = 0.05) -> Polyline:
    """The track of docs/driver.md from its driver parameters `p`: straights
    and left quarter circles, anticlockwise from the origin."""
    radii = [p[f"R_{i}"] for i in range(1, 5)]
    straights = [p["L_1"], p["L_2"], p["L_1"] + radii[0] - radii[1] - radii[2] + radii[3],
                 radii[0] + p["L_2"] + radii[1] - radii[2] - radii[3]]
    x, y, heading = [0.0], [0.0], 0.0
    for straight, radius in zip(straights, radii):
        n = max(1, math.ceil(straight / ds))
        x0, y0 = x[-1], y[-1]
        for k in range(1, n + 1):
            x.append(x0 + straight * k / n * math.cos(heading))
            y.append(y0 + straight * k / n * math.sin(heading))
        n = math.ceil(math.pi / 2 * radius / ds)
        cx, cy = x[-1] - radius * math.sin(heading), y[-1] + radius * math.cos(heading)
        for k in range(1, n + 1):
            angle = heading + math.pi / 2 * k / n
            x.append(cx + radius * math.sin(angle))
            y.append(cy - radius * math.cos(angle))
        heading += math.pi / 2
    x[-1], y[-1] = 0.0, 0.0  # closed: the last point is the first
    return Polyline(x, y, closed=True)


def track_length(p: dict) -> float:
    """The lap length: the straights and the quarter circles."""
    r = [p[f"R_{i}"] for i in range(1, 5)]
    return (2 * p["L_1"] + 2 * p["L_2"] + 2 * r[0] - 2 * r[2]) + math.pi / 2 * sum(r)


def lane_change_centre_line() -> Polyline:
    """The lane change's centre line (that of examples/double_lane_change.py,
    whose lanes are docs/driver.md's defaults), from before the start to past
    the end."""
    x = np.arange(-60.0, 220.0, 0.05)
    return Polyline(x, dlc.centre_line(x))


# --- Key figures -------------------------------------------------------------------

def as_car_run(result: dict) -> dict:
    """The car's x, y, psi of a result, named as double_lane_change's runs."""
    return {n: result[f"car.{n}"] for n in ("x", "y", "psi")}


def crossing(t, values, level: float) -> float:
    """The first time `values` reaches `level`, linear between samples (NaN if never)."""
    above = np.nonzero(np.asarray(values) >= level)[0]
    if not len(above) or above[0] == 0:
        return math.nan
    k = above[0]
    return float(t[k - 1] + (level - values[k - 1]) / (values[k] - values[k - 1]) * (t[k] - t[k - 1]))


def key_figures(name: str, result: dict, driver: dict) -> dict:
    """Cones hit and the CoG's distance from the centre line for the lane
    change (x from 0 to 125 m); the lap time (the driver's s reaching the lap
    length; from a master that reports the connectors only, the front axle's
    projection a step earlier) and the CoG's distance over the lap for the
    track; the peak lateral acceleration where the result has it."""
    x, y = result["car.x"], result["car.y"]
    if name == "LaneChange":
        on_course = (x >= 0.0) & (x <= 125.0)
        _, e = lane_change_centre_line().project(x[on_course], y[on_course])
        figures = {"cones hit": dlc.cones_hit(as_car_run(result)),
                   "largest distance [m]": float(np.abs(e).max()),
                   "RMS distance [m]": float(np.sqrt(np.mean(e**2)))}
        if "car.a_y" in result:
            figures["peak a_y [m/s2]"] = float(np.abs(result["car.a_y"][on_course]).max())
        return figures
    if "driver.s" not in result:
        result = with_front_axle_s(result, driver)
    lap_time = crossing(result["time"], result["driver.s"], track_length(driver))
    in_lap = result["time"] <= (lap_time if not math.isnan(lap_time) else result["time"][-1])
    _, e = track_centre_line(driver).project(x[in_lap], y[in_lap])
    figures = {"lap time [s]": lap_time,
               "largest distance [m]": float(np.abs(e).max()),
               "RMS distance [m]": float(np.sqrt(np.mean(e**2)))}
    if "car.a_y" in result:
        figures["peak a_y [m/s2]"] = float(np.abs(result["car.a_y"][in_lap]).max())
    return figures


def path_error(name: str, result: dict, driver: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, s, e) of the CoG over the maneuver: its arc length along the
    centre line and signed distance from it (left positive); for the
    lane change from x = 0 to 125 m, for the track over the first lap."""
    t, x, y = result["time"], result["car.x"], result["car.y"]
    if name == "LaneChange":
        keep = (x >= 0.0) & (x <= 125.0)
        s, e = lane_change_centre_line().project(x[keep], y[keep])
        return t[keep], s, e
    track = track_centre_line(driver)
    lap = track.s[-1]  # the polyline's own lap, within 2e-5 m of the arcs'
    s, e = track.project(x, y)
    s = np.unwrap(s, period=lap)
    s -= lap * round(s[0] / lap)
    keep = s <= lap
    return t[keep], s[keep], e[keep]


# --- The coupling error of the communication step ----------------------------------------

#: What the study records: the car's position and the driver's arc length.
STUDY_RECORD = {"car": ("x", "y", "psi"), "driver": ("s",)}


def coupling_study(systems: pathlib.Path, steps=STUDY_STEPS, reference=REFERENCE_STEP,
                   tyre: int = st.PACEJKA) -> list[dict]:
    """Each system at each communication step against the same system at
    `reference` (the closed loop integrated together, with the same FMUs, in
    the plain loop), recorded every millisecond: the largest and RMS distance
    of the CoG from the centre line, the largest lateral deviation of the
    path from the reference's at the same arc length, the lap time and the
    cones hit."""
    rows = []
    for name in SYSTEMS:
        system = read_ssp(systems / f"{name}.ssp")
        driver = system.bindings["driver"]
        parameters = {"car": {"tyreModel": tyre}}
        stop = STUDY_STOP[name]
        reference_run = run_loop(system, reference, stop, parameters=parameters, record=STUDY_RECORD,
                                 record_every=round(0.001 / reference))
        _, s_ref, e_ref = path_error(name, reference_run, driver)
        for step in (reference, *steps):
            run_h = reference_run if step == reference else run_loop(
                system, step, stop, parameters=parameters, record=STUDY_RECORD,
                record_every=max(1, round(0.001 / step)))
            _, s, e = path_error(name, run_h, driver)
            inside = (s >= s_ref[0]) & (s <= s_ref[-1])
            row = {"system": name, "step [s]": step,
                   "largest distance [m]": float(np.abs(e).max()),
                   "RMS distance [m]": float(np.sqrt(np.mean(e**2))),
                   "path deviation [m]": float(np.abs(e[inside] - np.interp(s[inside], s_ref, e_ref)).max())}
            if name == "LaneChange":
                row["cones hit"] = dlc.cones_hit(as_car_run(run_h))
            else:
                row["lap time [s]"] = crossing(run_h["time"], run_h["driver.s"], track_length(driver))
            rows.append(row)
        reference_row = next(r for r in rows if r["system"] == name and r["step [s]"] == reference)
        for row in rows:
            if row["system"] == name:
                for key in ("largest distance [m]", "lap time [s]"):
                    if key in row:
                        row[f"{key.split(' [')[0]} difference [{key.split('[')[1]}"] = \
                            row[key] - reference_row[key]
    return rows


def study_table(rows: list[dict]) -> list[str]:
    """The study as a Markdown table, one row per step, the README's."""
    by_step = {}
    for row in rows:
        by_step.setdefault(row["step [s]"], {})[row["system"]] = row
    lines = ["| step | lane change: path deviation | largest distance (difference) | cones hit "
             "| lap: path deviation | largest distance (difference) | lap time (difference) |",
             "|---|---|---|---|---|---|---|"]
    for step, pair in sorted(by_step.items()):
        lc, tr = pair["LaneChange"], pair["Track"]
        lines.append(
            f"| {step * 1000:g} ms | {lc['path deviation [m]'] * 1000:.2f} mm "
            f"| {lc['largest distance [m]']:.4f} m ({lc['largest distance difference [m]'] * 1000:+.2f} mm) "
            f"| {lc['cones hit']} "
            f"| {tr['path deviation [m]'] * 1000:.2f} mm "
            f"| {tr['largest distance [m]']:.4f} m ({tr['largest distance difference [m]'] * 1000:+.2f} mm) "
            f"| {tr['lap time [s]']:.3f} s ({tr['lap time difference [s]'] * 1000:+.1f} ms) |")
    return lines


def masters_table(results: dict, drivers: dict) -> list[str]:
    """The masters × maneuvers table of the README: `results` is
    {(master, system, tyre): result}, `drivers` {system: driver parameters}.
    The last column compares each master's runs with the plain loop's at
    every communication point both report."""
    names = {"loop": "plain loop", "libcosim-ssp": "libcosim, SSP", "libcosim-osp": "libcosim, OSP",
             "fmpy-ssp": "fmpy's SSP runner"}
    lines = ["| master | lane change: cones hit | largest distance | lap time | largest distance "
             "| against the plain loop |",
             "|---|---|---|---|---|---|"]
    for master in MASTERS:
        figures = {(name, tyre): key_figures(name, results[(master, name, tyre)], drivers[name])
                   for name in SYSTEMS for tyre in (st.PACEJKA, st.AT)}

        def pair(name, key, form):
            return " / ".join(form.format(figures[(name, tyre)][key]) for tyre in (st.PACEJKA, st.AT))

        apart = [difference_from(results[("loop", name, tyre)], results[(master, name, tyre)])
                 for name in SYSTEMS for tyre in (st.PACEJKA, st.AT)]
        against = ("—" if master == "loop" else "identical bits" if max(apart) == 0
                   else f"the CoG {max(apart) * 1000:.1f} mm apart at most")
        lines.append(f"| {names[master]} | {pair('LaneChange', 'cones hit', '{}')} "
                     f"| {pair('LaneChange', 'largest distance [m]', '{:.3f}')} m "
                     f"| {pair('Track', 'lap time [s]', '{:.2f}')} s "
                     f"| {pair('Track', 'largest distance [m]', '{:.3f}')} m | {against} |")
    return lines


def difference_from(loop: dict, other: dict) -> float:
    """How far apart two runs of the same step are: 0 when every variable
    both report is the same in every bit at every communication point both
    report, else the largest distance between the CoG positions [m]."""
    step = loop["time"][1] - loop["time"][0]  # the points by their index: float time differs in bits
    _, first, second = np.intersect1d(np.rint(loop["time"] / step), np.rint(other["time"] / step),
                                      return_indices=True)
    common = [k for k in loop if k in other and k != "time"]
    if all(np.array_equal(np.asarray(loop[k])[first], np.asarray(other[k])[second]) for k in common):
        return 0.0
    return float(np.hypot(loop["car.x"][first] - other["car.x"][second],
                          loop["car.y"][first] - other["car.y"][second]).max())


def with_front_axle_s(result: dict, driver: dict) -> dict:
    """A result with the driver's s as the projection of the front axle one
    step earlier (what the driver outputs after a step is the projection of
    the car at its start), for a master that reports the connectors only."""
    track = track_centre_line(driver)
    front_x = result["car.x"] + driver["l_f"] * np.cos(result["car.psi"])
    front_y = result["car.y"] + driver["l_f"] * np.sin(result["car.psi"])
    s, _ = track.project(front_x, front_y)
    s = np.unwrap(s, period=track.s[-1])
    s -= track.s[-1] * round(s[0] / track.s[-1])
    return {**result, "driver.s": np.concatenate([s[:1], s[:-1]])}


#: The accuracies the README's recommendation is given for: the path's
#: deviation from the 0.1 ms path [m], the lap time's error [s].
PATH_ACCURACIES = (0.05, 0.01, 0.002)
LAP_TIME_ACCURACIES = (0.1, 0.01)


def recommendation_table(rows: list[dict]) -> list[str]:
    """For each accuracy, the largest step of the study that gives it on
    both maneuvers (and what it gives), as a Markdown table."""
    def at(name, step, key):
        return next(r[key] for r in rows if r["system"] == name and r["step [s]"] == step)

    lines = ["| wanted | the largest step measured that gives it |", "|---|---|"]
    for accuracy in PATH_ACCURACIES:
        good = [h for h in STUDY_STEPS if max(at(n, h, "path deviation [m]") for n in SYSTEMS) <= accuracy]
        h = max(good) if good else None
        lines.append(f"| the path within {accuracy * 1000:g} mm of the 0.1 ms path | " + (
            f"{h * 1000:g} ms (lane change {at('LaneChange', h, 'path deviation [m]') * 1000:.1f} mm, "
            f"lap {at('Track', h, 'path deviation [m]') * 1000:.1f} mm) |" if h else "none |"))
    for accuracy in LAP_TIME_ACCURACIES:
        good = [h for h in STUDY_STEPS if abs(at("Track", h, "lap time difference [s]")) <= accuracy]
        h = max(good) if good else None
        lines.append(f"| the lap time within {accuracy * 1000:g} ms of the 0.1 ms lap's | " + (
            f"{h * 1000:g} ms ({at('Track', h, 'lap time difference [s]') * 1000:+.1f} ms) |" if h else "none |"))
    return lines


# --- Pictures -------------------------------------------------------------------

def plot_systems(runs: dict, driver_track: dict, path) -> None:
    """The lane change (paths, cones, lane edges) above; the lap (the track
    with its lane edges) and the CoG's distance from the centre line over
    the lap below. `runs` is {(system, tyre): result}."""
    fig = st.plt.figure(figsize=(10.0, 8.6), constrained_layout=True)
    st.plt.rcParams.update({"axes.grid": True, "grid.alpha": 0.35, "font.size": 9.5})
    grid = fig.add_gridspec(2, 2, height_ratios=[1.0, 1.35])
    top = fig.add_subplot(grid[0, :])
    lap_ax, distance_ax = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    colours = {st.PACEJKA: "tab:blue", st.AT: "tab:orange"}

    centre = lane_change_centre_line()
    top.plot(centre.x, centre.y, ":", color="0.4", lw=1, label="centre line")
    for x0, x1, y_right, y_left in dlc.lanes():
        for y_edge in (y_right, y_left):
            top.plot([x0, x1], [y_edge, y_edge], color="tab:red", lw=0.8, alpha=0.4)
    cones = dlc.cones()
    top.plot(cones[:, 0], cones[:, 1], "^", color="tab:red", markersize=6, label="cones")
    for tyre in (st.PACEJKA, st.AT):
        result = runs[("LaneChange", tyre)]
        figures = key_figures("LaneChange", result, {})
        top.plot(result["car.x"], result["car.y"], color=colours[tyre],
                 label=f"CoG, {st.TYRE_NAMES[tyre]} tyres: {figures['cones hit']} cones hit")
        corners = dlc.body_corners(result["car.x"], result["car.y"], result["car.psi"])
        every = max(1, round(0.25 / (result["time"][1] - result["time"][0])))
        for k in range(0, len(result["time"]), every):
            if 0 <= result["car.x"][k] <= 125:
                outline = np.vstack([corners[:, :, k], corners[:1, :, k]])
                top.plot(outline[:, 0], outline[:, 1], color=colours[tyre], lw=0.5, alpha=0.5)
    top.set(xlabel="x [m]", ylabel="y [m]", xlim=(-10, 140), ylim=(-2.5, 6.0),
            title="LaneChange.ssp: ISO 3888-1 double lane change at 80 km/h, car and driver FMUs")
    top.legend(loc="upper right", fontsize=8, ncols=2)

    track = track_centre_line(driver_track)
    normal_x, normal_y = -np.gradient(track.y), np.gradient(track.x)
    norm = np.hypot(normal_x, normal_y)
    for side in (-1.75, 1.75):
        lap_ax.plot(track.x + side * normal_x / norm, track.y + side * normal_y / norm,
                    color="0.5", lw=0.6)
    lap_ax.plot(track.x, track.y, ":", color="0.4", lw=0.8, label="centre line, lane 3.5 m")
    lap = track_length(driver_track)
    for tyre in (st.PACEJKA, st.AT):
        result = runs[("Track", tyre)]
        figures = key_figures("Track", result, driver_track)
        lap_ax.plot(result["car.x"], result["car.y"], color=colours[tyre], lw=1,
                    label=f"{st.TYRE_NAMES[tyre]}: lap {figures['lap time [s]']:.2f} s")
        _, s, e = path_error("Track", result, driver_track)
        distance_ax.plot(s, e, color=colours[tyre], lw=1,
                         label=f"{st.TYRE_NAMES[tyre]}: largest {figures['largest distance [m]']:.2f} m")
    for limit in (-0.875, 0.875):
        distance_ax.axhline(limit, color="tab:red", lw=0.8, alpha=0.6)
    distance_ax.text(10, 0.80, "body at the lane's edge (±0.875 m)", fontsize=8, color="tab:red", va="top")
    lap_ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal",
               title=f"Track.ssp: one lap of {lap:.2f} m, anticlockwise from (0, 0)")
    lap_ax.legend(loc="center", fontsize=8)
    distance_ax.set(xlabel="arc length along the centre line [m]",
                    ylabel="distance of the CoG from the centre line [m] (left +)",
                    xlim=(0, lap), ylim=(-1.0, 1.0), title="the lap: within the lane")
    distance_ax.legend(loc="lower right", fontsize=8)
    st.save_figure(fig, path)


def plot_coupling_error(rows: list[dict], path) -> None:
    """Path deviation and lap-time error over the communication step, log-log."""
    fig, (left, right) = st.figure(1, 2, size=(10.0, 4.2))
    studied = [r for r in rows if r["step [s]"] != REFERENCE_STEP]
    for name, marker in (("LaneChange", "o"), ("Track", "s")):
        own = [r for r in studied if r["system"] == name]
        h = np.array([r["step [s]"] for r in own]) * 1000
        left.loglog(h, [r["path deviation [m]"] for r in own], marker + "-",
                    label={"LaneChange": "lane change", "Track": "lap"}[name])
    track = [r for r in studied if r["system"] == "Track"]
    h = np.array([r["step [s]"] for r in track]) * 1000
    right.loglog(h, [abs(r["lap time difference [s]"]) for r in track], "s-", color="tab:orange",
                 label="|lap time − lap time at 0.1 ms|")
    # a line of slope 1 through the lane change's 10 ms point: the order of the coupling
    lc = {r["step [s]"]: r["path deviation [m]"] for r in studied if r["system"] == "LaneChange"}
    h_line = np.array([1, 50])
    left.loglog(h_line, lc[0.01] * h_line / 10, ":", color="0.4", label="∝ step")
    for ax in (left, right):
        ax.set_xlabel("communication step [ms]")
        ax.set_xticks([1, 2, 5, 10, 20, 50], labels=["1", "2", "5", "10", "20", "50"])
    left.set(ylabel="largest lateral deviation from the 0.1 ms path [m]",
             title="path: deviation from the closed loop at 0.1 ms")
    right.set(ylabel="lap time error [s]", title="lap time")
    left.legend(fontsize=8)
    right.legend(fontsize=8)
    st.save_figure(fig, path)


# --- The command line ----------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", help="the folder of LaneChange.ssp and Track.ssp "
                                          "(default: $SINGLETRACK_SYSTEMS or target/system)")
    parser.add_argument("--master", choices=MASTERS, default="loop")
    parser.add_argument("--out", type=pathlib.Path, default=st.DEFAULT_OUT,
                        help="folder for the CSVs and PNGs (default: target/examples)")
    parser.add_argument("--images", type=pathlib.Path, help="copy the PNGs here too")
    parser.add_argument("--no-study", action="store_true", help="skip the coupling-error study")
    arguments = parser.parse_args()
    systems = locate_systems(arguments.systems)
    arguments.out.mkdir(parents=True, exist_ok=True)
    runs = {}
    for name in SYSTEMS:
        driver = read_ssp(systems / f"{name}.ssp").bindings["driver"]
        for tyre in (st.PACEJKA, st.AT):
            runs[(name, tyre)] = run(arguments.master, systems, name,
                                     parameters={"car": {"tyreModel": tyre}})
            figures = key_figures(name, runs[(name, tyre)], driver)
            print(f"{name} ({arguments.master}), {st.TYRE_NAMES[tyre]} tyres: " + ", ".join(
                f"{key} {value:.3f}" if isinstance(value, float) else f"{key} {value}"
                for key, value in figures.items()))
    columns = {}
    longest = max(len(r["time"]) for r in runs.values())
    columns["time [s]"] = max((r["time"] for r in runs.values()), key=len)
    for (name, tyre), result in runs.items():
        for key, values in result.items():
            if key != "time":
                padded = np.full(longest, math.nan)
                padded[:len(values)] = values
                columns[f"{name} {st.TYRE_NAMES[tyre]} {key}"] = padded
    st.write_csv(arguments.out / "in_a_system.csv", columns)
    plot_systems(runs, read_ssp(systems / "Track.ssp").bindings["driver"], arguments.out / "in_a_system.png")
    pictures = ["in_a_system.png"]
    if not arguments.no_study:
        rows = coupling_study(systems)
        print("coupling error (Pacejka tyres, plain loop), against the closed loop at 0.1 ms:")
        for line in study_table(rows):
            print(line)
        print("the step for an accuracy:")
        for line in recommendation_table(rows):
            print(line)
        st.write_csv(arguments.out / "coupling_error.csv",
                     {key: [row.get(key, math.nan) for row in rows]
                      for key in dict.fromkeys(k for row in rows for k in row)})
        plot_coupling_error(rows, arguments.out / "coupling_error.png")
        pictures.append("coupling_error.png")
    if arguments.images:
        arguments.images.mkdir(parents=True, exist_ok=True)
        for picture in pictures:
            shutil.copyfile(arguments.out / picture, arguments.images / picture)
    print(f"  wrote {arguments.out / 'in_a_system.csv'}, " + ", ".join(pictures))


if __name__ == "__main__":
    main()
