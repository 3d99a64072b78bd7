"""The car and the driver co-simulated: the systems `LaneChange.ssp` and
`Track.ssp` that `cargo xtask fmu` writes into target/system/
(`SINGLETRACK_SYSTEMS` points the tests at another folder), run by four
masters:

- `libcosim-ssp`: libcosimpy's CosimExecution from the SSP archive;
- `libcosim-osp`: the same from `<system>/OspSystemStructure.xml`;
- `fmpy-ssp`: fmpy.ssp.simulate.simulate_ssp, given the SSD's own
  parameter bindings as its `parameter_set` (it reads no bindings itself);
- `loop`: the plain master loop of examples/in_a_system.py, which follows
  libcosim's fixed-step algorithm (inputs exchanged during initialisation;
  each step every FMU steps from t to t + h with the inputs of t, then the
  outputs are transferred; time in integer nanoseconds).

What is checked, each against a computation of its own:

- the lane change at 80 km/h hits no cone (Pacejka tyres, the car's default):
  the cones of docs/driver.md's lanes against the car's 1.75 m x 4.4 m body
  (driver_reference's corners); a lap of the track completes within its lane
  (3.5 m wide: the CoG within 0.875 m of the centre line, driver_reference's
  course) on both tyre models, the lap time from the driver's `s` reaching the
  lap length;
- the masters agree: libcosim from either file and the plain loop give
  identical bits; fmpy's runner gives the plain loop's bits when the loop
  does what the runner does (no exchange before the first step, 0 for every
  input in it, float time), and stays within a bound of the others;
- the system is the closed loop of docs/model.md's car and docs/driver.md's
  driver: the plain loop with driver_reference in place of the driver FMU,
  and a closed loop of reference_model and driver_reference alone, agree with
  the FMUs' system;
- every parameter of both FMUs is set through each master (read back from
  the instances it made), and a changed mass or tyre model changes the
  result as the independent closed loop predicts;
- the example regenerates its pictures, and the coupling-error table it
  prints is the README's.
"""

from __future__ import annotations

import math
import os
import pathlib
import subprocess
import sys

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import driver_reference as dr
import reference_model as ref
from fmu_helpers import report

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
sys.path.insert(0, str(EXAMPLES))

import in_a_system as sy  # noqa: E402

SYSTEMS = ("LaneChange", "Track")
MASTERS = ("loop", "libcosim-ssp", "libcosim-osp", "fmpy-ssp")
#: The car's body (examples/double_lane_change.py): 4.4 m long, the CoG
#: 0.1 m ahead of its middle, 1.75 m wide.
FRONT, REAR, WIDTH = 2.3, 2.1, 1.75
#: The track's lane, centred on the centre line.
LANE = 3.5
#: The connectors fmpy's runner reports.
CONNECTORS = ("car.x", "car.y", "car.psi", "car.v", "car.w_mot",
              "driver.delta", "driver.phi", "driver.F_B", "driver.gear")


# --- The systems and their runs -----------------------------------------------------

@pytest.fixture(scope="module")
def systems() -> pathlib.Path:
    folder = pathlib.Path(os.environ.get("SINGLETRACK_SYSTEMS", REPO / "target" / "system"))
    missing = [f for f in ("LaneChange.ssp", "Track.ssp", "LaneChange/OspSystemStructure.xml",
                           "Track/OspSystemStructure.xml") if not (folder / f).is_file()]
    if missing:
        pytest.fail(f"{', '.join(missing)} not found in {folder}: write the systems with "
                    "`cargo xtask fmu` (or point SINGLETRACK_SYSTEMS at them)", pytrace=False)
    return folder


_RUNS: dict = {}


def run(systems, master: str, name: str, tyre: int = ref.PACEJKA, **car) -> dict:
    """One system through one master, the car's tyre model (and other car
    parameters) overriding the SSD's bindings; each run made once per worker."""
    key = (master, name, tyre, tuple(sorted(car.items())))
    if key not in _RUNS:
        _RUNS[key] = sy.run(master, systems, name, parameters={"car": {"tyreModel": tyre, **car}})
    return _RUNS[key]


def driver_parameters(systems, name: str) -> dict:
    """The driver's parameters as the SSD binds them."""
    return dr.parameters(**sy.read_ssp(systems / f"{name}.ssp").bindings["driver"])


def car_parameters(systems, name: str) -> dict:
    return dict(sy.read_ssp(systems / f"{name}.ssp").bindings["car"])


# --- Independent measures of a run --------------------------------------------------------

def cones(p: dict) -> np.ndarray:
    """The cones along the edges of docs/driver.md's three lanes: five a side
    on the 15 m and 25 m lanes, nine on the 30 m one (ISO 3888-1's spacing)."""
    points = []
    for x0, x1, y_right, y_left in dr.cone_lanes(p):
        for x in np.linspace(x0, x1, 9 if x1 - x0 > 25 else 5):
            points += [(x, y_right), (x, y_left)]
    return np.array(points)


def cones_inside_body(result: dict, p: dict) -> int:
    """How many cones the body covered at some sample: a cone is inside the
    rectangle of driver_reference.car_corners when it lies on the inner side
    of all four edges."""
    hit = 0
    x, y, psi = result["car.x"], result["car.y"], result["car.psi"]
    for cx, cy in cones(p):
        for k in np.nonzero(np.abs(x - cx) < FRONT + REAR)[0]:
            corners = dr.car_corners(x[k], y[k], psi[k], FRONT, REAR, WIDTH)
            ring = [corners[0], corners[2], corners[3], corners[1]]  # around the body
            sides = [(bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
                     for (ax, ay), (bx, by) in zip(ring, ring[1:] + ring[:1])]
            if all(side <= 0 for side in sides) or all(side >= 0 for side in sides):
                hit += 1
                break
    return hit


def distances(result: dict, p: dict, until: float = math.inf) -> np.ndarray:
    """The CoG's signed distance from the course's centre line (driver_reference)
    at every sample up to the time `until`."""
    course = dr.Course(p)
    keep = result["time"] <= until
    return np.array([course.project(x, y).e for x, y in zip(result["car.x"][keep], result["car.y"][keep])])


def lap_time(result: dict, p: dict) -> float:
    """When the driver's s reaches the lap length; from fmpy's runner, which
    reports the connectors only, when the front axle's projection (one step
    earlier than the driver's s, which reflects the inputs of its step) does."""
    length = dr.track_length(p)
    if "driver.s" in result:
        return sy.crossing(result["time"], result["driver.s"], length)
    course, laps, previous, s = dr.Course(p), 0, None, []
    for x, y, psi in zip(result["car.x"], result["car.y"], result["car.psi"]):
        here = course.project(x + p["l_f"] * math.cos(psi), y + p["l_f"] * math.sin(psi)).s
        if previous is not None and here < previous - length / 2:
            laps += 1
        previous = here
        s.append(laps * length + here)
    step = result["time"][1] - result["time"][0]
    return sy.crossing(result["time"], np.array(s), length) + step


# --- The maneuvers ---------------------------------------------------------------------

@pytest.mark.parametrize("master", MASTERS)
def test_the_lane_change_at_80_km_h_hits_no_cone(systems, master):
    result = run(systems, master, "LaneChange")
    p = driver_parameters(systems, "LaneChange")
    hit = cones_inside_body(result, p)
    on_course = (result["car.x"] >= 0) & (result["car.x"] <= 125)
    largest = np.abs(distances(result, p)[on_course]).max()
    report(f"system: lane change ({master}), Pacejka: {hit} cones hit, CoG within "
           f"{largest:.3f} m of the centre line")
    assert result["car.x"][-1] > 125.0, "the car did not leave the last lane"
    assert hit == 0
    assert sy.key_figures("LaneChange", result, p)["cones hit"] == 0  # the example's count agrees


@pytest.mark.parametrize("tyre", [ref.PACEJKA, ref.AT], ids=["Pacejka", "AT"])
@pytest.mark.parametrize("master", MASTERS)
def test_a_lap_of_the_track_completes_within_its_lane(systems, master, tyre):
    result = run(systems, master, "Track", tyre)
    p = driver_parameters(systems, "Track")
    lap = lap_time(result, p)
    stop = sy.read_ssp(systems / "Track.ssp").stop_time
    assert lap < stop, f"no lap in {stop} s"
    e = distances(result, p, until=lap)
    report(f"system: lap ({master}), {'AT' if tyre == ref.AT else 'Pacejka'}: {lap:.3f} s, "
           f"CoG within {np.abs(e).max():.3f} m of the centre line (lane: {LANE / 2 - WIDTH / 2} m)")
    assert np.abs(e).max() + WIDTH / 2 <= LANE / 2
    # The lap: the driver's speed profile bounds it from below, v_ref on the
    # straights and sqrt(a_y_max R) in the curves.
    radii = [p[f"R_{i}"] for i in range(1, 5)]
    fastest = sum(dr.track_straights(p)) / p["v_ref"] + sum(
        math.pi / 2 * r / min(p["v_ref"], math.sqrt(p["a_y_max"] * r)) for r in radii)
    assert fastest < lap < 1.15 * fastest


# --- The masters agree -----------------------------------------------------------------

def differing(a: dict, b: dict, names, offset_a: int = 0, offset_b: int = 0) -> list[str]:
    """The variables whose values differ in any bit between two runs, compared
    sample by sample from the given offsets."""
    n = min(len(a["time"]) - offset_a, len(b["time"]) - offset_b)
    assert n > 100
    return [name for name in names
            if not np.array_equal(np.asarray(a[name][offset_a:offset_a + n]),
                                  np.asarray(b[name][offset_b:offset_b + n]))]


@pytest.mark.parametrize("name", SYSTEMS)
def test_libcosim_from_either_file_and_the_plain_loop_give_identical_bits(systems, name):
    loop = run(systems, "loop", name)
    names = [n for n in loop if n != "time"]
    for master in ("libcosim-ssp", "libcosim-osp"):
        other = run(systems, master, name)
        # libcosim's observer reports after each step; the loop from t = 0.
        assert np.array_equal(other["time"], loop["time"][1:len(other["time"]) + 1])
        assert len(other["time"]) == len(loop["time"]) - 1
        assert differing(loop, other, names, offset_a=1) == [], master


@pytest.mark.parametrize("name", SYSTEMS)
def test_fmpy_s_runner_is_the_plain_loop_that_starts_as_it_does(systems, name):
    system = sy.read_ssp(systems / f"{name}.ssp")
    fmpy_run = run(systems, "fmpy-ssp", name)
    as_fmpy = sy.run_loop(system, sy.system_step(system), parameters={"car": {"tyreModel": ref.PACEJKA}},
                          first_step="fmpy")
    assert np.array_equal(fmpy_run["time"], as_fmpy["time"][1:])
    assert differing(as_fmpy, fmpy_run, CONNECTORS, offset_a=1) == []
    # Against libcosim's start (the inputs exchanged before the first step):
    # a first step of 10 ms with every command 0 and the car in first gear.
    loop = run(systems, "loop", name)
    p = driver_parameters(systems, name)
    n = min(len(loop["time"]), len(as_fmpy["time"]))
    position = np.hypot(loop["car.x"][:n] - as_fmpy["car.x"][:n], loop["car.y"][:n] - as_fmpy["car.y"][:n])
    speed = np.abs(loop["car.v"][:n] - as_fmpy["car.v"][:n])
    e_loop, e_fmpy = distances(loop, p), distances(as_fmpy, p)
    lateral = np.abs(e_loop[:n] - e_fmpy[:n])
    report(f"system: {name}, fmpy's start against libcosim's: position {position.max():.3g} m, "
           f"speed {speed.max():.3g} m/s, distance from the line {lateral.max():.3g} m apart at most")
    # The first step's 10 ms: the car rolls in first gear with the pedal
    # released, decelerated by at most its drag at 80 km/h; the driver, which
    # saw a car standing at the origin, answers with the full pedal for one step.
    assert speed.max() < 0.2
    assert position.max() < 0.5
    assert lateral.max() < 0.02
    if name == "Track":
        assert abs(lap_time(loop, p) - lap_time(fmpy_run, p)) < 0.05


# --- The system is the closed loop of the two specifications -------------------------------

class ReferenceDriver:
    """driver_reference's Driver with the unit methods of the plain loop."""

    def __init__(self, start_values: dict):
        self.driver = dr.Driver(**start_values)
        self.inputs = dict.fromkeys(dr.INPUTS, 0.0)  # the inputs' start values
        self.outputs: dict = {}

    def set(self, values: dict) -> None:
        self.inputs.update(values)

    def get(self, names) -> list:
        return [self.outputs[n] for n in names]

    def enter_initialization(self) -> None:
        self.outputs = self.driver.initialize(self.inputs["x"], self.inputs["y"], self.inputs["psi"])

    def exit_initialization(self) -> None:
        self.outputs = self.driver.initialize(self.inputs["x"], self.inputs["y"], self.inputs["psi"])

    def do_step(self, t: float, h: float) -> None:
        self.outputs = self.driver.step(h, **self.inputs)

    def free(self) -> None:
        pass


def closed_loop_of_the_references(car: dict, driver: dict, tyre: int, stop: float, h: float,
                                  start: str = "libcosim") -> dict:
    """reference_model's car and driver_reference's driver, coupled as
    libcosim couples the FMUs: the driver steps with the car at t, the car
    integrates over the step with the commands of t (scipy's DOP853 at 1e-10).
    `start="fmpy"` starts as fmpy's SSP runner does: the driver initialised
    and first stepped with every input 0, the car's first step with every
    command 0 (the gear 0 clamped to 1)."""
    p = dict(car)
    state = np.array([car.get(n, 0.0) for n in ref.STATE_NAMES], dtype=float)
    d = dr.Driver(**driver)
    log = {k: [] for k in ("time", "car.x", "car.y", "car.psi", "car.v", "car.a_y", "driver.s")}
    if start == "fmpy":
        d.initialize(0.0, 0.0, 0.0)
        seen, commands = (0.0, 0.0, 0.0, 0.0, 0.0), {"delta": 0.0, "phi": 0.0, "F_B": 0.0, "gear": 1}
    else:
        commands = d.initialize(car["x"], car["y"], car["psi"])
        seen = None
    # The car's w_mot at t is that of the gear it stepped to t in (before
    # the first step: the driver's first gear, exchanged at initialisation).
    car_gear = commands["gear"]
    k, t = 0, 0.0
    while (t < stop) if start == "fmpy" else (k < round(stop / h)):
        u = {"delta": commands["delta"], "phi": commands["phi"], "F_B": commands["F_B"],
             "gear": commands["gear"], "v_wind": 0.0}
        x, y, v, beta, psi, w_z = state
        inputs = seen or (x, y, psi, v, ref.engine_speed(v, car_gear, p))
        new_commands = d.step(h, *inputs)
        seen, car_gear = None, u["gear"]
        solution = solve_ivp(lambda _, z: ref.rhs_eom1(z, u, p, tyre), (k * h, (k + 1) * h), state,
                             method="DOP853", rtol=1e-10, atol=1e-10)
        state = solution.y[:, -1]
        a_y = ref.outputs(dict(zip(ref.STATE_NAMES, state)), u, p, tyre)["a_y"]
        commands = new_commands
        k, t = k + 1, t + h
        for key, value in (("time", k * h), ("car.x", state[0]), ("car.y", state[1]),
                           ("car.psi", state[4]), ("car.v", state[2]), ("car.a_y", a_y),
                           ("driver.s", commands["s"])):
            log[key].append(value)
    return {key: np.array(values) for key, values in log.items()}


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_reference_driver_in_the_loop_drives_as_the_driver_fmu(systems, name):
    system = sy.read_ssp(systems / f"{name}.ssp")
    with_fmu = run(systems, "loop", name)
    with_reference = sy.run_loop(system, sy.system_step(system), parameters={"car": {"tyreModel": ref.PACEJKA}},
                                 units={"driver": ReferenceDriver})
    worst = {n: float(np.abs(with_fmu[n] - with_reference[n]).max())
             for n in ("car.x", "car.y", "car.psi", "driver.delta", "driver.phi", "driver.F_B")}
    report(f"system: {name}, driver FMU against driver_reference in the loop: "
           + ", ".join(f"{n} {w:.1e}" for n, w in worst.items()))
    assert np.array_equal(with_fmu["driver.gear"], with_reference["driver.gear"])
    assert worst["car.x"] < 1e-6 and worst["car.y"] < 1e-6 and worst["driver.delta"] < 1e-8


LANE_CHANGE_VARIANTS = {"default": {}, "AT tyres": {"tyreModel": ref.AT}, "m = 1500 kg": {"m": 1500.0}}


def references_run(systems, variant: str, start: str = "libcosim") -> dict:
    """The closed loop of the references for a variant of the lane change's
    car, started as libcosim (and the plain loop) or as fmpy's runner starts."""
    key = ("references", variant, start)
    if key not in _RUNS:
        car = {**car_parameters(systems, "LaneChange"), **LANE_CHANGE_VARIANTS[variant]}
        system = sy.read_ssp(systems / "LaneChange.ssp")
        _RUNS[key] = closed_loop_of_the_references(car, driver_parameters(systems, "LaneChange"),
                                                   car["tyreModel"], system.stop_time,
                                                   sy.system_step(system), start)
    return _RUNS[key]


@pytest.mark.parametrize("variant", LANE_CHANGE_VARIANTS)
@pytest.mark.parametrize("master", MASTERS)
def test_a_changed_car_changes_the_lane_change_as_the_closed_loop_of_the_references_predicts(
        systems, master, variant):
    car = {**car_parameters(systems, "LaneChange"), **LANE_CHANGE_VARIANTS[variant]}
    # fmpy's runner starts otherwise (see above): the references started so.
    start = "fmpy" if master == "fmpy-ssp" else "libcosim"
    expected = references_run(systems, variant, start)
    got = run(systems, master, "LaneChange", car.pop("tyreModel"),
              **{k: v for k, v in LANE_CHANGE_VARIANTS[variant].items() if k != "tyreModel"})
    if master == "loop":
        got = {k: v[1:] for k, v in got.items()}  # from the first step's end, as the others
    n = min(len(got["time"]), len(expected["time"]))
    assert np.allclose(got["time"][:n], expected["time"][:n], rtol=0, atol=1e-9)
    path = np.hypot(got["car.x"][:n] - expected["car.x"][:n], got["car.y"][:n] - expected["car.y"][:n]).max()
    message = f"system: lane change, {variant} ({master}) against the references' closed loop: " \
              f"path {path:.2e} m apart"
    if "car.a_y" in got:
        peak, peak_expected = np.abs(got["car.a_y"][:n]).max(), np.abs(expected["car.a_y"][:n]).max()
        message += f", peak a_y {peak:.4f} against {peak_expected:.4f} m/s2"
        assert peak == pytest.approx(peak_expected, rel=1e-6)
    report(message)
    # Measured with driver_reference in the loop in place of the driver FMU:
    # 6e-11 m; the car's integrator meets its 1e-6 tolerance with room to spare.
    assert path < 1e-6
    # A variant moves the path by far more than that.
    if variant != "default":
        default = references_run(systems, "default", start)
        assert np.hypot(expected["car.x"] - default["car.x"], expected["car.y"] - default["car.y"]).max() > 0.05


def test_the_tyre_model_changes_the_lane_change_as_the_tyre_laws_say(systems, params):
    pacejka = run(systems, "loop", "LaneChange", ref.PACEJKA)
    at = run(systems, "loop", "LaneChange", ref.AT)
    p = driver_parameters(systems, "LaneChange")
    on = lambda r: (r["car.x"] >= 0) & (r["car.x"] <= 125)  # noqa: E731
    peak = {tyre: np.abs(r["car.a_y"][on(r)]).max() for tyre, r in (("Pacejka", pacejka), ("AT", at))}
    # The largest lateral acceleration each tyre law carries, axle by axle.
    L = params["l_f"] + params["l_r"]
    limit_at = min(params["cAT1_f"] * math.pi / 2 * L / (params["m"] * params["l_r"]),
                   params["cAT1_r"] * math.pi / 2 * L / (params["m"] * params["l_f"]))
    hit_at = cones_inside_body(at, p)
    largest = {t: np.abs(distances(r, p)[on(r)]).max() for t, r in (("Pacejka", pacejka), ("AT", at))}
    report(f"system: lane change peak a_y Pacejka {peak['Pacejka']:.2f}, AT {peak['AT']:.2f} m/s2 "
           f"(AT's limit {limit_at:.2f}); CoG within {largest['Pacejka']:.2f} / {largest['AT']:.2f} m; "
           f"AT: {hit_at} cones hit")
    assert peak["AT"] < limit_at < peak["Pacejka"]
    assert largest["AT"] > 1.5 * largest["Pacejka"]


# --- Every parameter through each master ------------------------------------------------------

def changed_parameters(system: sy.System) -> dict:
    """A legal value other than the bound one for every value both FMUs'
    bindings set: a Real 1 % larger (1 % smaller where that passes its max;
    0 becomes 0.01), the tyre model the other one, the first gear one lower;
    the course kept (it chooses the system)."""
    changed = {}
    for component, bindings in system.bindings.items():
        variables = {v.name: v for v in system.model_description(component).modelVariables}
        changed[component] = {}
        for name, value in bindings.items():
            if name == "tyreModel":
                value = 3 - value
            elif name == "gear_start":
                value = value - 1
            elif isinstance(value, float):
                top = variables[name].max
                value = 0.01 if value == 0 else (
                    value * 0.99 if top is not None and value * 1.01 > float(top) else value * 1.01)
            changed[component][name] = value
    return changed


def bound_values(system: sy.System) -> dict:
    """The names each component binds, to read back."""
    return {c: tuple(b) for c, b in system.bindings.items()}


@pytest.mark.parametrize("master", MASTERS)
def test_every_parameter_of_both_fmus_is_set_through_each_master(systems, master, monkeypatch):
    system = sy.read_ssp(systems / "LaneChange.ssp")
    for component, bindings in system.bindings.items():
        description = system.model_description(component)
        parameters = {v.name for v in description.modelVariables if v.causality == "parameter"}
        assert parameters <= set(bindings), f"{component}: unbound {sorted(parameters - set(bindings))}"
    changed = changed_parameters(system)
    names = bound_values(system)
    read: dict = {}
    if master == "loop":
        original = sy.FmuUnit.exit_initialization

        def exit_and_read(unit):
            original(unit)
            read[unit.slave.instanceName] = dict(zip(names[unit.slave.instanceName],
                                                     unit.get(names[unit.slave.instanceName])))
        monkeypatch.setattr(sy.FmuUnit, "exit_initialization", exit_and_read)
        sy.run_loop(system, 0.01, stop=0.02, parameters=changed)
    elif master == "fmpy-ssp":
        import fmpy.ssp.simulation as runner

        class FMU2Probe(runner.FMU2Slave):  # fmpy loads the functions by the class name's "FMU2"
            def exitInitializationMode(self):
                super().exitInitializationMode()
                variables = {v.name: v for v in fmpy.read_model_description(self.unzipDirectory).modelVariables}
                read[self.instanceName] = {
                    n: (self.getInteger([variables[n].valueReference])[0]
                        if variables[n].type == "Integer" else self.getReal([variables[n].valueReference])[0])
                    for n in names[self.instanceName]}

        monkeypatch.setattr(runner, "FMU2Slave", FMU2Probe)
        sy.run_fmpy_ssp(system, 0.01, stop=0.02, parameters=changed)
    else:
        path = system.path if master == "libcosim-ssp" else systems / "LaneChange" / "OspSystemStructure.xml"
        record = {c: names[c] for c in names}
        result = sy.run_libcosim(path, stop=0.01, parameters=changed, record=record)
        read = {c: {n: result[f"{c}.{n}"][0] for n in names[c]} for c in names}
    for component in names:
        # The car's initial states (x, y, psi, v) are bound too, and move.
        wrong = {n: (read[component][n], changed[component][n]) for n in names[component]
                 if read[component][n] != changed[component][n]
                 and not (component == "car" and n in ref.STATE_NAMES)}
        assert wrong == {}, f"{master}, {component}: (read, set) {wrong}"
    report(f"system: {master} set {sum(map(len, names.values()))} bound values of both FMUs")


# --- The example and the README -----------------------------------------------------------

def readme_section() -> str:
    text = (REPO / "README.md").read_text()
    start = text.index("## In a system")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def test_the_example_draws_the_systems_and_the_coupling_error_the_readme_shows(systems, tmp_path):
    done = subprocess.run([sys.executable, str(EXAMPLES / "in_a_system.py"), "--systems", str(systems),
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    for picture in ("in_a_system.png", "coupling_error.png"):
        assert (tmp_path / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"examples/img/{picture}" in readme_section()
    table = [line for line in done.stdout.splitlines() if line.startswith("|")]
    # The study's table (a row per step and the 0.1 ms one), then the step for an accuracy.
    assert len(table) == 2 + 1 + len(sy.STUDY_STEPS) + 2 + len(sy.PATH_ACCURACIES) + len(sy.LAP_TIME_ACCURACIES)
    section = readme_section()
    missing = [line for line in table if line not in section]
    assert missing == [], "the README's coupling-error tables are not what the example prints now:\n" \
        + "\n".join(table)
    # What the table shows: the closed loop at 0.1 ms passes both maneuvers,
    # and the coupling error falls with the step.
    rows = [r for r in _csv_rows(tmp_path / "coupling_error.csv")]
    by = {(r["system"], float(r["step [s]"])): r for r in rows}
    assert float(by[("LaneChange", sy.REFERENCE_STEP)]["cones hit"]) == 0
    assert float(by[("Track", sy.REFERENCE_STEP)]["largest distance [m]"]) + WIDTH / 2 <= LANE / 2
    for name in SYSTEMS:
        deviation = [float(by[(name, h)]["path deviation [m]"]) for h in sy.STUDY_STEPS]
        report(f"system: {name} path deviation from the 0.1 ms run, "
               + ", ".join(f"{h * 1000:g} ms {d * 1000:.2f} mm" for h, d in zip(sy.STUDY_STEPS, deviation)))
        assert deviation[0] < deviation[3] < deviation[-1]


def test_the_readme_s_table_of_the_masters_is_what_they_give(systems):
    results = {(master, name, tyre): run(systems, master, name, tyre)
               for master in MASTERS for name in SYSTEMS for tyre in (ref.PACEJKA, ref.AT)}
    drivers = {name: sy.read_ssp(systems / f"{name}.ssp").bindings["driver"] for name in SYSTEMS}
    table = sy.masters_table(results, drivers)
    missing = [line for line in table if line not in readme_section()]
    assert missing == [], "the README's table of the masters is not what they give now:\n" + "\n".join(table)


def _csv_rows(path):
    import csv
    with open(path) as file:
        return list(csv.DictReader(file))
