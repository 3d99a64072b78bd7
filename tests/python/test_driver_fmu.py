"""The driver FMU, SingleTrackDriver, through fmpy: both archives (FMI 2.0
and FMI 3.0) validate and declare docs/driver.md's interface; their outputs
over scripted input sequences on both courses, with the defaults and with
random parameter sets, are those of the independent implementation in
driver_reference.py; every parameter is settable through fmpy's start
values and refused out of its range; FMU states resume identically; and the
two versions give identical results.

`cargo xtask fmu` writes `target/fmu/SingleTrackDriver.fmu` (FMI 2.0) and
`target/fmu/SingleTrackDriver-fmi3.fmu` (FMI 3.0); `SINGLETRACK_DRIVER_FMU`
points the tests at another FMI 2.0 archive and `SINGLETRACK_DRIVER_FMU3` at
another FMI 3.0 one (by default the one beside the FMI 2.0 archive).

How close the FMU must come to the reference, as a fraction of each
output's range (`delta_max`, 1, `F_B_max`, the course's length, 1 m, pi,
`v_ref`): on the closed track both compute the samples of the centre line
exactly (each from its segment's closed form), so the outputs agree to
rounding, except that the speed profile jumps from a curve's speed back to
`v_ref` within one sample interval at a curve's exit, a slope of up to
(22 - 10) m/s per 0.1 m, so the rounding of `s` over a lap (1e-13 m)
shows in `v_target` and so in `F_B` at some 1e-11 of their range:
TRACK_TOLERANCE. On the lane change the samples come from an arc length
that each implementation integrates its own way (docs/driver.md: "on a
grid in x fine enough that the sampled arc length has converged"): a
sample's position may differ by what that convergence leaves, and the
outputs by as much; LANE_CHANGE_TOLERANCE bounds it.
"""

from __future__ import annotations

import contextlib
import math
import os
import pathlib
import shutil

import numpy as np
import pytest

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import driver_reference as ref
from fmu_helpers import Archive, log_fmi3, report

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_DRIVER_FMU = REPO / "target" / "fmu" / "SingleTrackDriver.fmu"
DRIVER_FMU3_NAME = "SingleTrackDriver-fmi3.fmu"

#: docs/fmu.md's identity of the driver: FMI 2.0 guid = FMI 3.0 instantiationToken.
TOKEN = "{70c49fe2-ed34-408d-b6b6-f508a488608c}"

#: Agreement with the reference, |fmu - reference| / the output's range:
#: the closed track's samples are exact in both implementations, but the
#: speed profile is steep at a curve's exit (see the module's docstring).
TRACK_TOLERANCE = 1e-11
#: The lane change's samples rest on each implementation's own integration
#: of the arc length (see the module's docstring).
LANE_CHANGE_TOLERANCE = 1e-8


def output_ranges(p: dict) -> dict:
    """The scale of each real output, against which a difference is measured."""
    length = ref.track_length(p) if p["course"] == ref.TRACK else ref.Course(p).length
    return {"delta": p["delta_max"], "phi": 1.0, "F_B": p["F_B_max"], "s": length,
            "e_lat": 1.0, "e_psi": math.pi, "v_target": p["v_ref"]}


def tolerance_of(p: dict) -> float:
    return TRACK_TOLERANCE if p["course"] == ref.TRACK else LANE_CHANGE_TOLERANCE

#: docs/driver.md "Variables": the units of the inputs, outputs and parameters.
UNITS = {
    "x": "m", "y": "m", "psi": "rad", "v": "m/s", "w_mot": "rad/s",
    "delta": "rad", "phi": "1", "F_B": "N", "s": "m", "e_lat": "m",
    "e_psi": "rad", "v_target": "m/s",
    "v_ref": "m/s", "a_y_max": "m/s2", "a_brake": "m/s2", "k_stanley": "1/s",
    "k_soft": "m/s", "t_preview": "s", "steering_rate": "rad/s", "delta_max": "rad",
    "kp": "s/m", "ki": "1/m", "F_B_max": "N", "w_up": "rad/s", "w_down": "rad/s",
    "t_shift": "s", "l_f": "m", "wheelbase": "m", "K_us": "s2/m", "w_car": "m",
    "lane_offset": "m", "into": "m", "x_start": "m", "x_end": "m",
    "R_1": "m", "R_2": "m", "R_3": "m", "R_4": "m", "L_1": "m", "L_2": "m",
}
REAL_OUTPUTS = ("delta", "phi", "F_B", "s", "e_lat", "e_psi", "v_target")
#: The Integer variables.
INTEGERS = ("gear", *ref.INTEGER_PARAMETERS)


# --- The two archives --------------------------------------------------------------

def driver_archive_file(version: str) -> pathlib.Path:
    fmu2 = pathlib.Path(os.environ.get("SINGLETRACK_DRIVER_FMU", DEFAULT_DRIVER_FMU))
    if version == "2.0":
        return fmu2
    return pathlib.Path(os.environ.get("SINGLETRACK_DRIVER_FMU3", fmu2.parent / DRIVER_FMU3_NAME))


def open_driver_archive(version: str, tmp_path_factory) -> Archive:
    path = driver_archive_file(version)
    variable = "SINGLETRACK_DRIVER_FMU" if version == "2.0" else "SINGLETRACK_DRIVER_FMU3"
    if not path.is_file():
        pytest.fail(f"the driver's FMI {version} FMU is not at {path}: build it with "
                    f"`cargo xtask fmu` (or point {variable} at an existing one)", pytrace=False)
    target = tmp_path_factory.mktemp(f"SingleTrackDriver_fmi{version[0]}")
    fmpy.extract(str(path), unzipdir=str(target))
    return Archive(version, str(path), fmpy.read_model_description(str(path)), str(target))


@pytest.fixture(scope="session")
def driver_fmi2(tmp_path_factory):
    archive = open_driver_archive("2.0", tmp_path_factory)
    yield archive
    shutil.rmtree(archive.unzipdir, ignore_errors=True)


@pytest.fixture(scope="session")
def driver_fmi3(tmp_path_factory):
    archive = open_driver_archive("3.0", tmp_path_factory)
    yield archive
    shutil.rmtree(archive.unzipdir, ignore_errors=True)


@pytest.fixture(scope="session", params=["fmi2", "fmi3"])
def driver(request) -> Archive:
    """Each driver archive in turn."""
    return request.getfixturevalue(f"driver_{request.param}")


# --- One instance, driven step by step ----------------------------------------------

class DriverInstance:
    """A driver instance through fmpy's low-level API, the same for both
    versions: parameters and inputs set, then step(h, inputs) -> outputs."""

    def __init__(self, archive: Archive):
        self.archive = archive
        md = archive.model_description
        kind = FMU3Slave if archive.is_fmi3 else FMU2Slave
        self.fmu = kind(guid=md.guid, unzipDirectory=archive.unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="driver")
        if archive.is_fmi3:
            self.fmu.instantiate(loggingOn=True, logMessage=log_fmi3)
        else:
            self.fmu.instantiate(loggingOn=True)
        self.vr = {name: v.valueReference for name, v in archive.variables.items()}
        self.time = 0.0

    def _accessors(self, integer: bool):
        """The getter and setter of Reals or of Integers, of this version."""
        fmu = self.fmu
        if self.archive.is_fmi3:
            return (fmu.getInt32, fmu.setInt32) if integer else (fmu.getFloat64, fmu.setFloat64)
        return (fmu.getInteger, fmu.setInteger) if integer else (fmu.getReal, fmu.setReal)

    def set(self, values: dict):
        for integer in (False, True):
            chosen = {n: v for n, v in values.items() if (n in INTEGERS) == integer}
            if chosen:
                cast = int if integer else float
                self._accessors(integer)[1]([self.vr[n] for n in chosen],
                                            [cast(v) for v in chosen.values()])

    def get(self, names) -> dict:
        values = {}
        for integer in (False, True):
            chosen = [n for n in names if (n in INTEGERS) == integer]
            if chosen:
                got = self._accessors(integer)[0]([self.vr[n] for n in chosen])
                values.update(zip(chosen, got))
        return values

    def enter_initialization(self, values: dict):
        if self.archive.is_fmi3:
            self.set(values)
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.set(values)
            self.fmu.enterInitializationMode()

    def start(self, parameters: dict, inputs: dict) -> dict:
        """Parameters and the inputs' values set, initialised; the outputs."""
        self.enter_initialization({**parameters, **inputs})
        self.fmu.exitInitializationMode()
        return self.outputs()

    def outputs(self) -> dict:
        return self.get([*REAL_OUTPUTS, "gear"])

    def step(self, h: float, inputs: dict) -> dict:
        self.set(inputs)
        # Not promising to stay ahead: the state tests set states back.
        self.fmu.doStep(self.time, h, False)
        self.time += h
        return self.outputs()

    def free(self):
        with contextlib.suppress(Exception):
            self.fmu.terminate()
        self.fmu.freeInstance()


@contextlib.contextmanager
def driver_instance(archive: Archive):
    instance = DriverInstance(archive)
    try:
        yield instance
    finally:
        instance.free()


# --- Scripted inputs -----------------------------------------------------------------

#: The communication steps, in turn (the driver handles a variable step).
STEPS = (0.01, 0.02, 0.005, 0.013)


def lane_change_script(p: dict, n: int = 1500):
    """A car weaving along the lane change's centre line, from before its
    start to past its end, with a heading off the course's, a speed with a
    deep drop (the PI saturates both ways) and an engine speed that calls for
    shifts up and down."""
    x0, x1 = p["x_start"] - 10.0, p["x_end"] + 20.0
    t = 0.0
    script = []
    for k in range(n):
        h = STEPS[k % len(STEPS)]
        x = x0 + (x1 - x0) * k / (n - 1)
        f, fp, _ = ref.lane_change_centre_line(min(max(x, p["x_start"]), p["x_end"]), p)
        v = 22.0 + 6.0 * math.sin(2 * math.pi * t / 5.0) - (15.0 if 6.0 < t < 9.0 else 0.0)
        script.append((h, {
            "x": x,
            "y": f + 0.6 * math.sin(2 * math.pi * t / 3.1),
            "psi": math.atan(fp) + 0.08 * math.sin(2 * math.pi * t / 2.3),
            "v": v,
            "w_mot": 325.0 + 300.0 * math.sin(2 * math.pi * t / 4.0),
        }))
        t += h
    return script


def track_script(p: dict, laps: float = 1.4, n: int = 2500):
    """A car going round the closed track beside its centre line (up to
    1.2 m either side), its heading unwrapped over the laps and off the
    course's, at a speed and engine speed that vary on their own."""
    length = ref.track_length(p)
    t = 0.0
    script = []
    for k in range(n):
        h = STEPS[k % len(STEPS)]
        s = laps * length * k / (n - 1)
        x, y, theta, _ = ref.track_point(s, p)
        theta += 2 * math.pi * math.floor(s / length)
        offset = 1.2 * math.sin(2 * math.pi * k / 400.0)
        script.append((h, {
            "x": x - offset * math.sin(theta),
            "y": y + offset * math.cos(theta),
            "psi": theta + 0.1 * math.sin(2 * math.pi * t / 1.7),
            "v": 14.0 + 10.0 * math.sin(2 * math.pi * t / 7.0),
            "w_mot": 325.0 + 300.0 * math.sin(2 * math.pi * t / 4.0),
        }))
        t += h
    return script


def script_for(p: dict):
    return lane_change_script(p) if p["course"] == ref.LANE_CHANGE else track_script(p)


# --- Random parameter sets -----------------------------------------------------------

def random_parameters(course: int, seed: int) -> dict:
    """A parameter set drawn within what a car and a course make sensible
    (and within the model description's ranges); the track's radii are
    drawn until they fit the straights."""
    rng = np.random.default_rng(seed)
    u = rng.uniform
    p = {
        "course": course,
        "v_ref": u(10.0, 35.0), "a_y_max": u(2.0, 8.0), "a_brake": u(1.5, 7.0),
        "k_stanley": u(0.5, 6.0), "k_soft": u(0.3, 3.0), "t_preview": u(0.0, 0.5),
        "steering_rate": u(0.2, 2.0), "delta_max": u(0.2, 0.5),
        "kp": u(0.05, 1.0), "ki": u(0.0, 0.3), "F_B_max": u(2000.0, 15000.0),
        "w_up": u(380.0, 600.0), "w_down": u(120.0, 250.0), "t_shift": u(0.2, 2.0),
        "gear_start": int(rng.integers(1, 6)),
        "l_f": u(0.9, 1.6), "wheelbase": u(2.2, 3.2), "K_us": u(-1e-3, 5e-3),
        "w_car": u(1.5, 2.2), "lane_offset": u(2.5, 4.5), "into": u(0.0, 10.0),
        "x_start": u(-100.0, -5.0), "x_end": u(130.0, 300.0),
        "L_1": u(100.0, 400.0), "L_2": u(40.0, 200.0),
    }
    while True:
        p.update({f"R_{i}": u(15.0, 120.0) for i in range(1, 5)})
        _, _, l3, l4 = ref.track_straights(ref.parameters(**p))
        if l3 >= 0.0 and l4 >= 0.0:
            return p


# --- Running both ---------------------------------------------------------------------

def run_fmu(archive: Archive, p: dict, script) -> list[dict]:
    """The FMU's outputs before the first step and after each."""
    with driver_instance(archive) as instance:
        first = script[0][1]
        rows = [instance.start(p, {k: first[k] for k in ("x", "y", "psi")})]
        rows += [instance.step(h, inputs) for h, inputs in script]
    return rows


def run_reference(p: dict, script) -> list[dict]:
    driver = ref.Driver(**p)
    first = script[0][1]
    rows = [driver.initialize(first["x"], first["y"], first["psi"])]
    rows += [driver.step(h, **inputs) for h, inputs in script]
    return rows


def worst_difference(fmu_rows, ref_rows, p: dict) -> tuple[float, str, int]:
    """The largest |fmu - reference| / range over the real outputs and the
    step where it is; the gears must be equal."""
    ranges = output_ranges(p)
    worst = (0.0, "", -1)
    for k, (got, want) in enumerate(zip(fmu_rows, ref_rows, strict=True)):
        assert got["gear"] == want["gear"], (
            f"gear {got['gear']} after step {k}, the reference's is {want['gear']}")
        for name in REAL_OUTPUTS:
            error = abs(got[name] - want[name]) / ranges[name]
            if not error <= worst[0]:
                worst = (error, name, k)
    return worst


CASES = [
    ("lane change, defaults", {"course": ref.LANE_CHANGE}),
    ("track, defaults", {"course": ref.TRACK}),
    *[(f"lane change, random set {seed}", random_parameters(ref.LANE_CHANGE, seed)) for seed in (1, 2)],
    *[(f"track, random set {seed}", random_parameters(ref.TRACK, seed)) for seed in (3, 4)],
]


# --- The tests ------------------------------------------------------------------------

def test_fmpy_validation_finds_no_problems(driver):
    assert validate_fmu(driver.path) == []


def test_identity_and_interface_are_docs_driver_md(driver):
    md = driver.model_description
    assert md.modelName == "SingleTrackDriver"
    assert md.guid == TOKEN  # FMI 3.0: fmpy reads the instantiationToken into guid
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == "SingleTrackDriver"
    assert md.modelExchange is None
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.canGetAndSetFMUstate
    assert md.coSimulation.canSerializeFMUstate
    expected = {**ref.INPUTS, **ref.OUTPUTS, **{n: vr for n, (vr, _) in ref.PARAMETERS.items()}}
    # FMI 3.0's independent variable, the time, is no variable of the driver's.
    variables = {name: v for name, v in driver.variables.items() if v.causality != "independent"}
    got = {name: v.valueReference for name, v in variables.items()}
    assert got == expected
    integer = "Int32" if driver.is_fmi3 else "Integer"
    for name, v in variables.items():
        causality = ("input" if name in ref.INPUTS else "output" if name in ref.OUTPUTS
                     else "parameter")
        assert v.causality == causality, name
        if name in ("gear", *ref.INTEGER_PARAMETERS):
            assert v.type == integer, name
            continue
        assert v.type == ("Float64" if driver.is_fmi3 else "Real"), name
        unit = v.unit if v.unit is not None else getattr(v.declaredType, "unit", None)
        assert unit == UNITS[name], name
        if causality == "parameter":
            assert v.variability == "fixed", name
    for name, (_vr, default) in ref.PARAMETERS.items():
        assert float(driver.variables[name].start) == default, name
    for name in ref.INPUTS:
        assert float(driver.variables[name].start) == 0.0, name
    outputs = md.outputs
    assert sorted(u.variable.name for u in outputs) == sorted(ref.OUTPUTS)
    for unknown in outputs:  # a sampled controller: no direct feedthrough
        assert unknown.dependencies == [], unknown.variable.name


@pytest.mark.parametrize("label, parameters", CASES, ids=[c[0] for c in CASES])
def test_outputs_are_the_reference_s_over_scripted_inputs(driver, label, parameters):
    p = ref.parameters(**parameters)
    script = script_for(p)
    expected = run_reference(p, script)
    got = run_fmu(driver, p, script)
    error, name, step = worst_difference(got, expected, p)
    tolerance = tolerance_of(p)
    report(f"driver FMI {driver.version} vs driver_reference, {label}: worst difference "
           f"{error:.1e} of the range ({name}, step {step}) over {len(script)} steps, "
           f"bound {tolerance:.0e}")
    assert error <= tolerance, f"{name} after step {step}: {got[step][name]} vs {expected[step][name]}"
    # The script does what it is for: shifts both ways, saturates the PI, and
    # (the track) counts a lap.
    gears = [row["gear"] for row in expected]
    assert any(b > a for a, b in zip(gears, gears[1:])) and any(b < a for a, b in zip(gears, gears[1:]))
    assert any(row["phi"] == 1.0 for row in expected) or any(
        row["F_B"] == p["F_B_max"] for row in expected)
    if p["course"] == ref.TRACK:
        assert expected[-1]["s"] > ref.track_length(p)


#: A point of each course where the outputs depend on most parameters: the
#: car off the centre line, heading off the course's, slower than the target,
#: the engine fast enough to shift up.
OPERATING_POINTS = {
    ref.LANE_CHANGE: {"x": 20.0, "y": 0.8, "psi": 0.05, "v": 15.0, "w_mot": 500.0},
    ref.TRACK: {"x": 195.0, "y": -0.5, "psi": 0.1, "v": 20.0, "w_mot": 150.0},
}
#: A value for each parameter, away from its default and within its range.
CHANGED = {
    "course": 2, "v_ref": 30.0, "a_y_max": 6.0, "a_brake": 3.0, "k_stanley": 2.0,
    "k_soft": 2.5, "t_preview": 0.4, "steering_rate": 1.5, "delta_max": 0.3,
    "kp": 0.5, "ki": 0.2, "F_B_max": 12000.0, "w_up": 480.0, "w_down": 180.0,
    "t_shift": 0.37, "gear_start": 2, "l_f": 1.4, "wheelbase": 2.9, "K_us": 3e-3,
    "w_car": 2.0, "lane_offset": 4.0, "into": 2.0, "x_start": -70.0, "x_end": 150.0,
    "R_1": 25.0, "R_2": 70.0, "R_3": 90.0, "R_4": 45.0, "L_1": 190.0, "L_2": 90.0,
}


@pytest.mark.parametrize("name", sorted(CHANGED))
def test_every_parameter_is_settable_through_fmpy_s_start_values(driver, name):
    """fmpy.simulate_fmu with the parameter's start value (and the inputs'
    start values at an operating point): the FMU reports the value it was
    given and steps as the reference does with it."""
    value = CHANGED[name]
    course = value if name == "course" else (
        ref.TRACK if name.startswith(("R_", "L_", "a_")) else ref.LANE_CHANGE)
    p = ref.parameters(**{"course": course, name: value})
    point = OPERATING_POINTS[course]
    result = fmpy.simulate_fmu(
        driver.unzipdir, model_description=driver.model_description, start_time=0.0,
        stop_time=2.0, output_interval=0.01, start_values={**p, **point},
        output=[*REAL_OUTPUTS, "gear", name], **driver.logger)
    assert result[name][-1] == value
    reference = ref.Driver(**p)
    rows = [reference.initialize(point["x"], point["y"], point["psi"])]
    # fmpy steps from k * 0.01 to (k + 1) * 0.01: h is their difference.
    rows += [reference.step((k + 1) * 0.01 - k * 0.01, **point) for k in range(len(result) - 1)]
    fmu_rows = [{output: result[output][k] for output in (*REAL_OUTPUTS, "gear")}
                for k in range(len(result))]
    error, output, step = worst_difference(fmu_rows, rows, p)
    assert error <= tolerance_of(p), (
        f"{output} at step {step}: {fmu_rows[step][output]} vs {rows[step][output]}")


def out_of_range_values(variable):
    """Values just outside the model description's min and max."""
    values = []
    integer = variable.type in ("Integer", "Int32")
    for bound, sign in ((variable.min, -1), (variable.max, 1)):
        if bound is None:
            continue
        bound = float(bound)
        values.append(int(bound) + sign if integer else bound + sign * max(abs(bound), 1.0) * 1e-3)
    return values


def refused(archive: Archive, values: dict) -> bool:
    """Whether an instance refuses `values` as start values: the setter's
    status or ExitInitializationMode's is an error."""
    with driver_instance(archive) as instance:
        try:
            instance.enter_initialization(values)
            instance.fmu.exitInitializationMode()
        except FMICallException:
            return True
    return False


@pytest.mark.parametrize("name", sorted(ref.PARAMETERS))
def test_every_parameter_is_refused_out_of_its_range(driver, name):
    variable = driver.variables[name]
    assert variable.min is not None and variable.max is not None, (
        f"{name} declares no range (min {variable.min}, max {variable.max})")
    assert float(variable.min) <= ref.DEFAULTS[name] <= float(variable.max)
    for value in out_of_range_values(variable):
        assert refused(driver, {name: value}), f"{name} = {value} accepted"
    assert not refused(driver, {name: ref.DEFAULTS[name]})


def test_radii_that_do_not_fit_the_straights_are_refused(driver, fmu_log):
    """docs/driver.md: a negative L_3 or L_4 is refused at
    ExitInitializationMode, naming both."""
    p = {"course": ref.TRACK, "L_1": 50.0, "R_2": 200.0}
    _, _, l3, l4 = ref.track_straights(ref.parameters(**p))
    assert l3 < 0.0
    with driver_instance(driver) as instance:
        instance.enter_initialization(p)
        with pytest.raises(FMICallException):
            instance.fmu.exitInitializationMode()
    messages = " ".join(m for _, _, m in fmu_log)
    assert "L_3" in messages and "L_4" in messages, fmu_log


def run_with_states(archive: Archive, p: dict, script, split: int):
    """The outputs after `split` steps and onwards three ways: straight on;
    after setting back an FMU state taken at `split`; in a fresh instance
    that deserialized that state."""
    with driver_instance(archive) as first:
        first_inputs = script[0][1]
        first.start(p, {k: first_inputs[k] for k in ("x", "y", "psi")})
        for h, inputs in script[:split]:
            first.step(h, inputs)
        time = first.time
        state = first.fmu.getFMUState()
        serialized = first.fmu.serializeFMUState(state)
        straight = [first.step(h, inputs) for h, inputs in script[split:]]
        first.fmu.setFMUState(state)
        first.fmu.freeFMUState(state)
        first.time = time
        again = [first.step(h, inputs) for h, inputs in script[split:]]
    with driver_instance(archive) as second:
        second.start(ref.parameters(), {})
        restored = second.fmu.deserializeFMUState(serialized)
        second.fmu.setFMUState(restored)
        second.fmu.freeFMUState(restored)
        second.time = time
        resumed = [second.step(h, inputs) for h, inputs in script[split:]]
    return straight, again, resumed


@pytest.mark.parametrize("course", [ref.LANE_CHANGE, ref.TRACK], ids=["lane change", "track"])
def test_fmu_states_resume_identically(driver, course):
    """A state taken mid-run (the track: within the first lap, so the lap
    count is in it) and set back, or serialized and resumed in another
    instance, continues bit for bit as the run did."""
    p = ref.parameters(**random_parameters(course, 5))
    script = script_for(p)
    straight, again, resumed = run_with_states(driver, p, script, split=len(script) // 2)
    assert again == straight
    assert resumed == straight


@pytest.mark.parametrize("label, parameters", CASES[:2], ids=[c[0] for c in CASES[:2]])
def test_fmi2_and_fmi3_give_identical_outputs(driver_fmi2, driver_fmi3, label, parameters):
    p = ref.parameters(**parameters)
    script = script_for(p)
    assert run_fmu(driver_fmi3, p, script) == run_fmu(driver_fmi2, p, script)


def docs_parameter_table() -> dict:
    """docs/driver.md's parameter table: name -> (value reference, default)."""
    text = (REPO / "docs" / "driver.md").read_text()
    table = text.split("Parameters (variability fixed):", 1)[1]
    rows = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or len(cells) < 3 or not cells[1][:1].isdigit():
            if rows and not line.startswith("|"):
                break
            continue
        names, vrs, defaults = cells[0], cells[1], cells[2]
        if ".." in names:  # R_1 .. R_4 | 124 .. 127 | 30, 60, 100, 40
            first, last = (n.strip() for n in names.split(".."))
            stem = first.rstrip("0123456789")
            count = int(last[len(stem):]) - int(first[len(stem):]) + 1
            names = [f"{stem}{int(first[len(stem):]) + i}" for i in range(count)]
            vrs = [int(vrs.split("..")[0]) + i for i in range(count)]
            defaults = [d.strip() for d in defaults.split(",")]
        else:
            names, vrs, defaults = [names], [int(vrs)], [defaults]
        for name, vr, default in zip(names, vrs, defaults, strict=True):
            rows[name] = (vr, float(default))
    return rows


def test_the_reference_s_parameters_are_those_of_docs_driver_md():
    """driver_reference.py types the table in; this keeps it in step with the
    specification."""
    assert docs_parameter_table() == {n: (vr, float(d)) for n, (vr, d) in ref.PARAMETERS.items()}
