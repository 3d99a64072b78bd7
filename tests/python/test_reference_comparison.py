"""The packaged FMU against an independent high-accuracy reference on open-loop
maneuvers: coasting, full throttle through the gears, braking, steering
(step, sine, double lane change), a side-wind gust and braking in a turn,
with both lateral tyre models.

The reference is reference_model.py (docs/model.md's equations of motion I in
NumPy, not the FMU's Rust code), integrated twice by unrelated scipy methods,
DOP853 (explicit Runge-Kutta, order 8) and Radau (implicit Radau IIA, order
5), at rtol = atol = 1e-12 and restarted at every communication point: the
inputs are piecewise constant and change only there, so each restart begins
a smooth piece, and each compared value is the end of an integration step.

Every maneuver stays where docs/model.md's equations hold exactly (low speed
extension, point 5): v >= 2 m/s, well above v_blend = 1 m/s, and the engine
turning at or above idle, so that neither the low-speed blend nor the clutch
slip at w_idle takes part. Expected values all come from the reference.

Both archives run every maneuver: each against the reference, and the FMI 3.0
archive's trajectory against the FMI 2.0 one's, which must be the same bits.
The two faces hand the same calls to the same core (fmi3EnterInitializationMode
takes fmi2SetupExperiment's tolerance and start time, fmi3DoStep fmi2DoStep's
communication point and step), and fmpy drives both through the same loop:
the same inputs set at the same communication points, the same steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest

import reference_model as ref
from fmu_helpers import simulation

#: Communication step of fmpy [s]; the inputs change only on this grid.
STEP = 0.01
#: A coarser communication step, on which the FMU's integrator takes many
#: internal steps, so that its error control rather than the step grid
#: decides the accuracy; used on the maneuvers whose inputs change on it.
COARSE_STEP = 0.1
#: The FMU's relative tolerance (fmi2SetupExperiment); its absolute
#: tolerance is this times each state's nominal.
FMU_RTOL = 1e-9
#: Scale of each state's error: 1 m, 1 m/s and 0.01 rad (0.57 deg) or
#: 0.01 rad/s, an error of 1e-6 of which no user could ever notice.
SCALE = {"x": 1.0, "y": 1.0, "v": 1.0, "beta": 0.01, "psi": 0.01, "w_z": 0.01}
#: The FMU at rtol 1e-9 must reproduce the exact solution to 1e-7 of each
#: state's scale at every communication point. Its error per internal step is
#: ~1e-9 * max(|state|, nominal); over at most 15 s (some thousand steps) of
#: damped dynamics the global error grows some ten times (measured: at most
#: 2.7e-8 of scale, w_z of step_steer_AT on the 0.1 s grid).
FMU_BOUND = 1e-7
#: Both references solve to rtol = atol = 1e-12: their global errors are some
#: 1e-12 of the states' magnitudes (x up to ~300 m), so they must agree to
#: 1e-8 of the scale, ten times below FMU_BOUND: the reference's own
#: error is then no part of the FMU's measured one.
REFERENCE_AGREEMENT = 1e-8
#: The lowest speed any maneuver reaches [m/s]; below v_blend = 1 m/s the FMU
#: blends into a kinematic model that the reference does not cover.
V_MIN = 2.0
#: Sensible upshift engine speed [rad/s]: 4000 to 4600 rpm, near the maximum
#: of the full-load torque f2 (at 405 rad/s) and below its zero (~785 rad/s).
UPSHIFT_ENGINE_SPEED = (420.0, 480.0)

METHODS = ref.METHODS  # ("DOP853", "Radau")
TAG = {"DOP853": "D", "Radau": "R"}


@dataclass(frozen=True)
class Maneuver:
    """Initial state, input schedule [(t_k, {input: value})], duration and
    tyre model; `shows(trajectory)` checks (on the reference) that the
    maneuver does what its name says, `shown` says what that is."""

    start: dict
    schedule: list
    stop_time: float
    shown: str
    shows: Callable[[dict], bool]
    tyre: int = ref.PACEJKA


def sampled_sine(amplitude: float, frequency: float, stop_time: float):
    """delta = amplitude * sin(2 pi f t) sampled at every communication point
    and held until the next: |delta'| = 2 pi f * amplitude stays below the
    driver's 0.5 rad/s for the values used here."""
    n = int(round(stop_time / STEP))
    return [(k * STEP, {"delta": amplitude * math.sin(2 * math.pi * frequency * k * STEP)})
            for k in range(n)]


def at(t: float) -> int:
    """Index of the communication point at time t."""
    return int(round(t / STEP))


#: Steering pulses of a double lane change: left and back straight (lane
#: offset ~3.5 m), then right and back straight into the first lane.
DOUBLE_LANE_CHANGE = [
    (0.0, {"phi": 0.1}),
    (1.0, {"delta": 0.03}), (2.0, {"delta": -0.03}), (3.0, {"delta": 0.0}),
    (4.0, {"delta": -0.03}), (5.0, {"delta": 0.03}), (6.0, {"delta": 0.0}),
]
STEP_STEER = [(0.0, {"phi": 0.1}), (1.0, {"delta": 0.04})]
#: Constant steering 0.03 rad, then 3000 N of braking for 2 s, then throttle.
BRAKING_IN_TURN = [(0.0, {"phi": 0.1, "delta": 0.03}),
                   (3.0, {"F_B": 3000.0, "phi": 0.0}),
                   (5.0, {"F_B": 0.0, "phi": 0.1})]


def _settles_into_a_left_turn(r):
    last_second = r["w_z"][at(5.0):]
    return (r["w_z"][at(1.0)] == 0.0 and last_second.min() > 0.15
            and np.ptp(last_second) < 0.01)


def _lane_changed_and_back(r):
    return r["y"].max() > 3.0 and abs(r["y"][-1]) < 1.5


def _turns_while_braking(r):
    braking = slice(at(3.0), at(5.0) + 1)
    return r["v"][braking][0] - r["v"][braking][-1] > 4.0 and r["w_z"][braking].min() > 0.1


MANEUVERS = {
    "coasting": Maneuver(
        {"v": 20.0, "psi": 0.5}, [], 10.0,
        "slows down from 20 m/s, straight on a heading of 0.5 rad",
        lambda r: np.all(np.diff(r["v"]) < 0) and r["v"][-1] < 13.0 and r["y"][-1] > 50.0),
    "full_throttle_upshifts": Maneuver(
        {"v": 5.0},
        [(0.0, {"phi": 1.0, "gear": 1}), (0.4, {"gear": 2}), (2.1, {"gear": 3}),
         (4.75, {"gear": 4})], 10.0,
        "accelerates from 5 to over 30 m/s through gears 1 to 4",
        lambda r: np.all(np.diff(r["v"]) > 0) and r["v"][-1] > 30.0),
    "straight_braking": Maneuver(
        {"v": 30.0},
        [(0.0, {"F_B": 5000.0, "gear": 4}), (3.0, {"gear": 3}), (4.2, {"gear": 2}),
         (4.8, {"F_B": 0.0})], 7.0,
        "brakes from 30 m/s to below 7 m/s at 5000 N, shifting down 4-3-2, then coasts",
        lambda r: np.all(np.diff(r["v"]) < 0) and r["v"][at(4.8)] < 7.0),
    "step_steer": Maneuver(
        {"v": 20.0}, STEP_STEER, 6.0,
        "yaws left, settling at over 0.15 rad/s, after a 0.04 rad steering step",
        _settles_into_a_left_turn),
    "sine_steer": Maneuver(
        {"v": 20.0}, [(0.0, {"phi": 0.1}), *sampled_sine(0.04, 0.5, 10.0)], 10.0,
        "yaws left and right alternately (0.04 rad at 0.5 Hz)",
        lambda r: r["w_z"].max() > 0.2 and r["w_z"].min() < -0.2),
    "double_lane_change": Maneuver(
        {"v": 20.0}, DOUBLE_LANE_CHANGE, 8.0,
        "moves over by more than 3 m and back to within 1.5 m",
        _lane_changed_and_back),
    "side_wind_gust": Maneuver(
        {"v": 25.0},
        [(0.0, {"phi": 0.15, "gear": 4}), (2.0, {"v_wind": 15.0}), (4.0, {"v_wind": 0.0})], 8.0,
        "is pushed to the right by a 2 s gust of 15 m/s from the left",
        lambda r: r["y"][at(2.0)] == 0.0 and r["y"][-1] < -0.5),
    "braking_in_turn": Maneuver(
        {"v": 20.0}, BRAKING_IN_TURN, 8.0,
        "loses over 4 m/s while yawing left at over 0.1 rad/s",
        _turns_while_braking),
    "step_steer_AT": Maneuver(
        {"v": 20.0}, STEP_STEER, 6.0,
        "yaws left, settling at over 0.15 rad/s, after a 0.04 rad steering step (AT tyres)",
        _settles_into_a_left_turn, tyre=ref.AT),
    "double_lane_change_AT": Maneuver(
        {"v": 20.0}, DOUBLE_LANE_CHANGE, 8.0,
        "moves over by more than 3 m and back to within 1.5 m (AT tyres)",
        _lane_changed_and_back, tyre=ref.AT),
    "braking_in_turn_AT": Maneuver(
        {"v": 20.0}, BRAKING_IN_TURN, 8.0,
        "loses over 4 m/s while yawing left at over 0.1 rad/s (AT tyres)",
        _turns_while_braking, tyre=ref.AT),
}

EACH_MANEUVER = pytest.mark.parametrize("name", MANEUVERS)


# --- Runs, each computed once per module ------------------------------------------

class Runs:
    """The FMU's trajectories of each maneuver through each archive and the
    references', computed on first use: {name: array} on the communication
    grid."""

    def __init__(self, archives, params):
        self.simulate = {archive.version: simulation(archive) for archive in archives}
        self.params = params
        self._fmu, self._reference = {}, {}

    @staticmethod
    def grid(m: Maneuver, step: float = STEP) -> np.ndarray:
        """fmpy's communication points, start_time + n * step."""
        return np.arange(int(round(m.stop_time / step)) + 1) * step

    def fmu(self, name: str, step: float = STEP, version: str = "2.0") -> dict:
        """The maneuver run through the archive of FMI `version`, every output recorded."""
        if (name, step, version) not in self._fmu:
            m = MANEUVERS[name]
            self._fmu[name, step, version] = self.simulate[version](
                {**m.start, "tyreModel": m.tyre}, m.schedule,
                stop_time=m.stop_time, step=step, rtol=FMU_RTOL)
        return self._fmu[name, step, version]

    def reference(self, name: str, method: str = "DOP853", step: float = STEP) -> dict:
        if (name, method, step) not in self._reference:
            m = MANEUVERS[name]
            self._reference[name, method, step] = ref.integrate(
                m.start, m.schedule, m.stop_time, self.params, m.tyre,
                t_eval=self.grid(m, step), method=method, restart_at_outputs=True)
        return self._reference[name, method, step]


@pytest.fixture(scope="module")
def runs(fmi2_archive, fmi3_archive, params):
    return Runs([fmi2_archive, fmi3_archive], params)


@pytest.fixture(scope="module")
def worst_errors(error_table):
    return error_table(
        f"worst |error| / scale over all communication points, FMU at rtol {FMU_RTOL:g}",
        columns=[*ref.STATE_NAMES, "DOP853-Radau"],
        legend=[
            "state columns: FMU against the worse of the two references, D = DOP853, R = Radau"
            f" (rtol = atol = 1e-12), the worse of the FMI 2.0 and 3.0 archives; bound {FMU_BOUND:g}",
            f"DOP853-Radau: the references against each other, worst state; bound {REFERENCE_AGREEMENT:g}",
            "scales: x, y 1 m; v 1 m/s; beta, psi 0.01 rad; w_z 0.01 rad/s; '!' = above bound",
        ])


def scaled_errors(a: dict, b: dict) -> dict:
    """max over the communication points of |a - b| / scale, per state."""
    return {n: float(np.max(np.abs(a[n] - b[n])) / SCALE[n]) for n in ref.STATE_NAMES}


def engine_speed_of_the_note(trajectory: dict, m: Maneuver, params) -> np.ndarray:
    """v * i_g(mu) * i_t / R at every communication point, mu being the gear in
    force on the step that ends there, at t = 0 the first one (docs/model.md,
    without the max(., w_idle))."""
    gears = [ref.schedule_inputs(m.schedule, max(t - STEP / 2, 0.0))["gear"]
             for t in trajectory["time"]]
    ratios = np.array([ref.gear_ratio(g, params) for g in gears])
    return trajectory["v"] * ratios * params["i_t"] / params["R"]


# --- The maneuvers are what they claim, where the reference holds ------------------

@EACH_MANEUVER
def test_maneuver_does_what_its_name_says(runs, name):
    m = MANEUVERS[name]
    assert m.shows(runs.reference(name)), f"{name} should show: {m.shown}"


@EACH_MANEUVER
def test_maneuver_keeps_speed_above_2_m_s_and_engine_at_or_above_idle(runs, params, name):
    m = MANEUVERS[name]
    reference, fmu = runs.reference(name), runs.fmu(name)
    assert reference["v"].min() >= V_MIN, f"reference v down to {reference['v'].min():.3f} m/s"
    assert fmu["v"].min() >= V_MIN, f"FMU v down to {fmu['v'].min():.3f} m/s"
    # The engine speed of Gerdts's law at or above w_idle: the clutch slip
    # max(w_mot, w_idle) is inactive, so there is no kink in the right-hand side.
    w_mot = engine_speed_of_the_note(reference, m, params)
    assert w_mot.min() >= params["w_idle"], f"engine down to {w_mot.min():.1f} rad/s"


def test_full_throttle_upshifts_happen_between_4000_and_4600_rpm(runs, params):
    m = MANEUVERS["full_throttle_upshifts"]
    reference = runs.reference("full_throttle_upshifts")
    w_mot = engine_speed_of_the_note(reference, m, params)
    shifts = [t for t, u in m.schedule if t > 0.0 and "gear" in u]
    assert len(shifts) == 3
    low, high = UPSHIFT_ENGINE_SPEED
    for t in shifts:
        assert low <= w_mot[at(t)] <= high, \
            f"shift at {t} s at {w_mot[at(t)]:.0f} rad/s"


# --- The FMU against the references -----------------------------------------------

@EACH_MANEUVER
@pytest.mark.parametrize("method", METHODS)
def test_fmu_states_match_reference_to_1e_7_of_their_scale(runs, worst_errors, archive, name, method):
    fmu, reference = runs.fmu(name, version=archive.version), runs.reference(name, method)
    # The same communication points: fmpy steps exactly to each input change.
    np.testing.assert_allclose(fmu["time"], reference["time"], rtol=0, atol=1e-12)
    errors = scaled_errors(fmu, reference)
    for state, error in errors.items():
        worst_errors.add(name, state, error, TAG[method], FMU_BOUND)
    too_large = {s: f"{e:.2e}" for s, e in errors.items() if not e < FMU_BOUND}
    assert not too_large, f"|FMU - {method}| / scale above {FMU_BOUND:g}: {too_large}"


@EACH_MANEUVER
def test_dop853_and_radau_references_agree_to_1e_8_of_scale(runs, worst_errors, name):
    errors = scaled_errors(runs.reference(name, "DOP853"), runs.reference(name, "Radau"))
    worst = max(errors, key=errors.get)
    worst_errors.add(name, "DOP853-Radau", errors[worst], worst, REFERENCE_AGREEMENT)
    too_large = {s: f"{e:.2e}" for s, e in errors.items() if not e < REFERENCE_AGREEMENT}
    assert not too_large, f"|DOP853 - Radau| / scale above {REFERENCE_AGREEMENT:g}: {too_large}"


def changes_on_the_coarse_grid(name: str) -> bool:
    return all(abs(t / COARSE_STEP - round(t / COARSE_STEP)) < 1e-9
               for t, _ in MANEUVERS[name].schedule)


COARSE_MANEUVERS = [name for name in MANEUVERS if changes_on_the_coarse_grid(name)]


def test_most_maneuvers_also_run_on_the_coarse_grid():
    assert len(COARSE_MANEUVERS) >= 8, COARSE_MANEUVERS


@pytest.mark.parametrize("name", COARSE_MANEUVERS)
def test_fmu_with_100_ms_steps_matches_reference_to_1e_7_of_scale(runs, worst_errors, archive, name):
    # With 0.1 s between communication points the integrator takes several
    # steps per interval (the yaw dynamics' time constants are ~0.1 s), so the
    # tolerance, not the grid, bounds the error; the bound stays FMU_BOUND.
    fmu = runs.fmu(name, COARSE_STEP, archive.version)
    reference = runs.reference(name, "DOP853", COARSE_STEP)
    np.testing.assert_allclose(fmu["time"], reference["time"], rtol=0, atol=1e-12)
    errors = scaled_errors(fmu, reference)
    for state, error in errors.items():
        worst_errors.add(f"{name} @ {COARSE_STEP:g} s", state, error, TAG["DOP853"], FMU_BOUND)
    too_large = {s: f"{e:.2e}" for s, e in errors.items() if not e < FMU_BOUND}
    assert not too_large, f"|FMU - DOP853| / scale above {FMU_BOUND:g} at {COARSE_STEP} s: {too_large}"


# --- FMI 3.0 against FMI 2.0 ------------------------------------------------------

EACH_GRID = [(name, STEP) for name in MANEUVERS] + [(name, COARSE_STEP) for name in COARSE_MANEUVERS]


def assert_same_bits(fmi3: dict, fmi2: dict, what: str):
    """Every recorded variable (time included) of the FMI 3.0 run is the FMI
    2.0 run's, bit for bit; tyreModel, an Enumeration in FMI 3.0, is recorded
    as Int64 there and as Integer in FMI 2.0, the same numbers."""
    assert sorted(fmi3) == sorted(fmi2), f"{what}: other variables recorded"
    differing = {}
    for variable in fmi2:
        unequal = np.flatnonzero(fmi3[variable] != fmi2[variable])
        if unequal.size:
            k = unequal[0]
            differing[variable] = (f"{unequal.size} of {len(fmi2[variable])} points, first at "
                                   f"t = {fmi2['time'][k]}: {fmi3[variable][k]!r} != {fmi2[variable][k]!r}")
    assert not differing, f"{what}: FMI 3.0 differs from FMI 2.0 in {differing}"


@pytest.mark.parametrize("name, step", EACH_GRID)
def test_fmi3_co_simulation_gives_the_fmi2_trajectory_bit_for_bit(runs, name, step):
    assert_same_bits(runs.fmu(name, step, "3.0"), runs.fmu(name, step, "2.0"),
                     f"{name} at {step:g} s")
