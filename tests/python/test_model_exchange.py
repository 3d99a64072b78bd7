"""The FMU as Model Exchange, integrated by fmpy's own solvers instead of the
FMU's: the same open-loop maneuvers as test_reference_comparison, stop and
go with its events, a parked car, and the same again with a fixed-step Euler.

In Model Exchange the importer's solver integrates fmi2GetDerivatives and
finds the events from the event indicator, so these tests check what
Co-Simulation hides: that the derivatives are the trajectory's (CVode at a
tight tolerance reproduces both the Co-Simulation run and the independent
reference; Euler's error halves with its step), that the one event
indicator marks exactly the stops and the pull-aways (counted on fmpy's
record of events and on the FMU's "came to rest" / "pulled away" messages),
and that the event iteration leaves the car at exactly v = 0 when a solver
overshoots the stop.

fmpy's CVode loop, as used here: an input signal with a repeated time is an
input event (fmpy integrates to it and applies the new inputs in event
mode); between two rows with different times fmpy interpolates linearly,
and CVode's root finder locates the indicator's zero crossings; with
record_events=True, fmpy records the point before and the point after each
event, so repeated times in the result are the events.

Two things of fmpy's (0.3) ME loop shape the runs:

- Its CVode root function sets *every* input, the Integer `gear` too, in
  continuous-time mode, at CVode's trial times, which run past the end of
  the step to the next input event. FMI 2.0 lets a discrete input change
  only in event mode: the FMU accepts `gear` set to the value it holds and
  refuses a new one (docs/fmu.md: every function follows the state machine), so
  on a maneuver that shifts gear CVode stops with "the rootfinding routine
  failed". The runs here therefore give CVode a root function that sets
  only the Real inputs: fmpy applies the discrete ones at initialization
  and at every input event anyway, the only times they change, so the
  simulation is the same.
- Its CVode right-hand side sets no inputs: the derivative sees the inputs
  of the last root-function call, i.e. of the last internal step's end. With
  piecewise-constant inputs that is exact; along a ramp it lags one internal
  step, so a ramped trajectory is compared with nothing but its events.

Expected values come from reference_model.py (DOP853 at 1e-12), from the
Co-Simulation run of the same inputs (the FMU's own integrator, at rtol
1e-9), and from docs/model.md's straight-line formulas by hand (test_low_speed).

The maneuvers and stop and go also run through the FMI 3.0 archive, whose
CVode trajectories must be the FMI 2.0 ones bit for bit: fmpy's FMI 3.0 loop
makes the same calls in the same order (fmi3GetContinuousStateDerivatives
for fmi2GetDerivatives, fmi3UpdateDiscreteStates for fmi2NewDiscreteStates,
the same nominals for CVode's absolute tolerances), and both faces hand them
to the same core, so CVode sees the same numbers and takes the same steps.
"""

from __future__ import annotations

import collections
import math
import re
import time
from unittest import mock

import numpy as np
import pytest

import fmpy
import fmpy.sundials

import reference_model as ref
import test_low_speed as low_speed
from fmu_helpers import LOG, input_signals, report, result_as_dict
from test_reference_comparison import (FMU_BOUND, FMU_RTOL, MANEUVERS, SCALE, Runs,
                                       assert_same_bits, scaled_errors)

STATES = ref.STATE_NAMES
#: Output grid [s] of every CVode run, the communication step of the
#: Co-Simulation runs compared with.
STEP = 0.01
#: CVode's relative tolerance; fmpy sets its absolute tolerance per state to
#: this times the state's nominal (1 m, 10 m/s, 0.1 rad, 0.1 rad/s).
ME_RTOL = 1e-10
#: Bound on |ME - CS| and |ME - reference| / scale (the Co-Simulation FMU,
#: at rtol 1e-9, meets FMU_BOUND against the reference). CVode's BDF methods keep
#: each step's error below ~1e-10 of the state; their global error is a few
#: ten times that (v ~ 30 m/s: up to ~1e-7 m/s), and x, which integrates v
#: over 10 s without damping, collects up to ~6e-7 m of it (full-throttle
#: upshifts, the narrowest margin); the Co-Simulation runs (~1e-9 of scale)
#: and the reference (1e-12) add nothing visible.
ME_BOUND = 1e-6


# --- fmpy's CVode, setting only Real inputs in continuous-time mode --------------

class _RealInputsOnly:
    """fmpy's Input, restricted to the continuous (Real) inputs: what its
    CVode root function may set in continuous-time mode."""

    def __init__(self, signals):
        self._signals = signals

    def apply(self, time, continuous=True, discrete=True, after_event=False):
        self._signals.apply(time, continuous=continuous, discrete=False, after_event=after_event)


class RealInputsCVodeSolver(fmpy.sundials.CVodeSolver):
    """fmpy's CVodeSolver whose root function leaves the discrete inputs to
    the event iteration (see the module docstring); nothing else differs."""

    def __init__(self, *args, input, **kwargs):
        super().__init__(*args, input=_RealInputsOnly(input), **kwargs)


def me_simulation(archive):
    """simulate_me(start_values, signal, stop_time, solver, step, ...) -> {name: array}

    fmpy.simulate_fmu on the archive's FMU as Model Exchange: `solver`
    "CVode" (at relative tolerance `rtol`, output every `step` s) or "Euler"
    (fixed step `step`, which fmpy's Euler also takes as its output
    interval); `signal` is fmpy's input array (None: the inputs keep their
    start values). With `debug_logging` the FMU's event messages reach
    fmu_helpers.LOG; `fmi_call_logger` hears every FMI call."""

    def run(start_values, signal=None, stop_time=10.0, solver="CVode", step=STEP,
            rtol=ME_RTOL, record_events=True, debug_logging=False, fmi_call_logger=None,
            output=STATES):
        with mock.patch.object(fmpy.sundials, "CVodeSolver", RealInputsCVodeSolver):
            result = fmpy.simulate_fmu(
                archive.unzipdir,
                model_description=archive.model_description,
                fmi_type="ModelExchange",
                solver=solver,
                start_time=0.0,
                stop_time=stop_time,
                output_interval=step,
                step_size=step if solver == "Euler" else None,
                relative_tolerance=rtol,
                start_values=dict(start_values),
                input=signal,
                output=list(output),
                record_events=record_events,
                debug_logging=debug_logging,
                fmi_call_logger=fmi_call_logger,
                **archive.logger,
            )
        return result_as_dict(result)

    return run


@pytest.fixture(scope="module")
def simulate_me(fmi2_archive):
    """me_simulation of the FMI 2.0 archive."""
    return me_simulation(fmi2_archive)


def event_indices(t: np.ndarray) -> np.ndarray:
    """Indices of the points recorded just before an event: fmpy records an
    event's instant twice (before and after it), and nothing else twice."""
    return np.flatnonzero(np.diff(t) == 0.0)


def without_pre_event_points(result: dict) -> dict:
    """The result with only the point after each event, one per instant."""
    keep = np.ones(len(result["time"]), dtype=bool)
    keep[event_indices(result["time"])] = False
    return {name: values[keep] for name, values in result.items()}


# --- 1. The maneuvers, as Model Exchange ------------------------------------------

class ModelExchangeRuns:
    """Each maneuver of test_reference_comparison run once through fmpy's
    CVode per archive, recording events; the wall time of each run is kept."""

    def __init__(self, archives):
        self.simulate_me = {archive.version: me_simulation(archive) for archive in archives}
        self._results: dict[tuple[str, str], dict] = {}
        self.seconds: dict[tuple[str, str], float] = {}

    def __call__(self, name: str, version: str = "2.0") -> dict:
        if (name, version) not in self._results:
            m = MANEUVERS[name]
            signal = input_signals(m.schedule, m.stop_time) if m.schedule else None
            start = time.perf_counter()
            self._results[name, version] = self.simulate_me[version](
                {**m.start, "tyreModel": m.tyre}, signal, stop_time=m.stop_time)
            self.seconds[name, version] = time.perf_counter() - start
        return self._results[name, version]


@pytest.fixture(scope="module")
def model_exchange(fmi2_archive, fmi3_archive):
    runs = ModelExchangeRuns([fmi2_archive, fmi3_archive])
    yield runs
    if runs.seconds:
        slowest = max(runs.seconds, key=runs.seconds.get)
        report(f"Model Exchange, fmpy CVode at rtol {ME_RTOL:g}: {len(runs.seconds)} runs of the "
               f"maneuvers (both archives) in {sum(runs.seconds.values()):.2f} s (slowest "
               f"{slowest[0]}, FMI {slowest[1]}, {runs.seconds[slowest]:.2f} s)")


@pytest.fixture(scope="module")
def co_simulation_and_reference(fmi2_archive, fmi3_archive, params):
    """The Co-Simulation runs (rtol FMU_RTOL) through both archives and the
    DOP853 references of test_reference_comparison's maneuvers, on the same grid."""
    return Runs([fmi2_archive, fmi3_archive], params)


@pytest.fixture(scope="module")
def me_table(error_table):
    return error_table(
        f"Model Exchange (fmpy CVode, rtol {ME_RTOL:g}) against Co-Simulation "
        f"(rtol {FMU_RTOL:g}) and the reference",
        columns=["ME-CS", "ME-ref", "CS-ref", "ME-ref relative"],
        legend=[
            "worst over the states and the 0.01 s grid, tagged with the state:",
            f"ME-CS, ME-ref, CS-ref: |a - b| / scale, bound {ME_BOUND:g} (CS-ref {FMU_BOUND:g}); "
            "scales: x, y 1 m; v 1 m/s;",
            "beta, psi 0.01 rad; w_z 0.01 rad/s (test_reference_comparison's);",
            "ME-ref relative: |ME - ref| / max(|ref|, scale), reported only;",
            "reference: DOP853 at rtol = atol = 1e-12; each cell the worse of the FMI 2.0 and 3.0"
            " archives; '!' = above bound",
        ])


def input_event_times(schedule, stop_time: float) -> list[float]:
    """The instants at which a maneuver's inputs change, t = 0 excepted:
    the input events of fmpy's signal (fmu_helpers.input_signals)."""
    return sorted({t for t, _ in schedule if 0.0 < t < stop_time})


def worst(errors: dict) -> tuple[str, float]:
    state = max(errors, key=errors.get)
    return state, errors[state]


@pytest.mark.parametrize("name", MANEUVERS)
def test_model_exchange_matches_co_simulation_and_reference_to_1e_6_of_scale(
        model_exchange, co_simulation_and_reference, me_table, archive, name):
    m = MANEUVERS[name]
    recorded = model_exchange(name, archive.version)
    # Every maneuver stays above 2 m/s (test_reference_comparison): its only
    # events are its input changes, no state event.
    events = recorded["time"][event_indices(recorded["time"])]
    expected_events = input_event_times(m.schedule, m.stop_time)
    assert len(events) == len(expected_events), \
        f"{len(events)} events, expected the {len(expected_events)} input changes"
    np.testing.assert_allclose(events, expected_events, rtol=0, atol=1e-12)

    me = without_pre_event_points(recorded)
    cs = co_simulation_and_reference.fmu(name, version=archive.version)
    reference = co_simulation_and_reference.reference(name, "DOP853")
    np.testing.assert_allclose(me["time"], reference["time"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(cs["time"], reference["time"], rtol=0, atol=1e-12)

    against_cs = scaled_errors(me, cs)
    against_reference = scaled_errors(me, reference)
    relative = {n: float(np.max(np.abs(me[n] - reference[n])
                                / np.maximum(np.abs(reference[n]), SCALE[n]))) for n in STATES}
    for column, errors, limit in [
            ("ME-CS", against_cs, ME_BOUND),
            ("ME-ref", against_reference, ME_BOUND),
            ("CS-ref", scaled_errors(cs, reference), FMU_BOUND),
            ("ME-ref relative", relative, math.inf)]:
        state, value = worst(errors)
        me_table.add(name, column, value, state, limit)

    too_large = {f"{s} vs {against}": f"{e:.2e}"
                 for against, errors in [("CS", against_cs), ("reference", against_reference)]
                 for s, e in errors.items() if not e < ME_BOUND}
    assert not too_large, f"|ME - CS or reference| / scale above {ME_BOUND:g}: {too_large}"


@pytest.mark.parametrize("name", MANEUVERS)
def test_fmi3_model_exchange_gives_the_fmi2_trajectory_bit_for_bit(model_exchange, name):
    # Events included: fmpy records the points before and after each event.
    assert_same_bits(model_exchange(name, "3.0"), model_exchange(name, "2.0"), name)


# --- 2. fmpy's Euler: first order in its step ----------------------------------------

#: Euler's two steps [s]: both divide the 0.01 s grid, on which the inputs
#: change, so Euler steps exactly to every change.
EULER_STEPS = (2e-3, 1e-3)
#: Forward Euler's global error is C h + O(h^2): halving h halves it, up to
#: the second-order term, which changes the ratio by a relative ~c h with c
#: a few 1/s (the yaw dynamics' rates): within 10 % of 2 for these steps.
#: A derivative that is not the trajectory's leaves an error that does not
#: shrink with h, and the ratio falls towards 1.
EULER_RATIO = (1.8, 2.2)


@pytest.mark.parametrize("name", ["step_steer", "braking_in_turn"])
def test_euler_error_against_the_reference_halves_with_the_step(
        simulate_me, co_simulation_and_reference, name):
    m = MANEUVERS[name]
    reference = co_simulation_and_reference.reference(name, "DOP853")
    errors = {}
    for h in EULER_STEPS:
        result = simulate_me({**m.start, "tyreModel": m.tyre},
                             input_signals(m.schedule, m.stop_time), stop_time=m.stop_time,
                             solver="Euler", step=h, record_events=False)
        on_grid = {n: v[:: round(STEP / h)] for n, v in result.items()}
        np.testing.assert_allclose(on_grid["time"], reference["time"], rtol=0, atol=1e-9)
        errors[h] = scaled_errors(on_grid, reference)
    coarse, fine = EULER_STEPS
    ratios = {n: errors[coarse][n] / errors[fine][n] for n in STATES}
    report(f"Euler {name}: worst |error| / scale at h = {coarse:g} s: "
           f"{ {n: float(f'{e:.2e}') for n, e in errors[coarse].items()} }, "
           f"ratio to h = {fine:g} s: { {n: round(r, 4) for n, r in ratios.items()} }")
    # Euler's error (>= 1e-4 of scale here) dwarfs the reference's (1e-8).
    assert min(errors[fine].values()) > 1e3 * 1e-8
    low, high = EULER_RATIO
    off = {n: f"{r:.3f}" for n, r in ratios.items() if not low <= r <= high}
    assert not off, f"error ratio h = {coarse:g} s over h = {fine:g} s outside [{low}, {high}]: {off}"


# --- 3. and 5. Stop and go -------------------------------------------------------------

#: Cycles in which the throttle and the brake are input events.
CYCLES = 3
#: Start of the first cycle and length of each [s].
FIRST_CYCLE, PERIOD = 0.5, 5.0
#: Full throttle in first gear for THROTTLE s (to ~8.2 m/s, the engine at
#: ~415 rad/s, near its torque maximum); then 8000 N of braking for BRAKE s
#: (the car stops after ~1 s, at 8 to 9 m/s2); then everything off until the
#: next cycle.
THROTTLE, BRAKE = 1.5, 2.0
#: In the last cycle the throttle ramps from 0 to 1 over RAMP s instead of
#: jumping, so the car pulls away where the ramp reaches the throttle at
#: which the drive overcomes the rolling resistance: a state event.
RAMP = 1.0
BRAKE_FORCE = 8000.0
STOP_AND_GO_END = FIRST_CYCLE + (CYCLES + 1) * PERIOD

PARKED = low_speed.PARKED  # all inputs 0, first gear
AT_REST = low_speed.AT_REST
MODE_CHANGE = re.compile(r"the car (came to rest|pulled away) at t = (\S+) s")


def cycle_start(c: int) -> float:
    return FIRST_CYCLE + c * PERIOD


def input_table(points) -> np.ndarray:
    """fmpy's input array through points [(t, inputs)]: a repeated time is a
    jump (an input event), between two different times fmpy interpolates."""
    dtype = [("time", np.double)] + [
        (n, np.int32 if n == "gear" else np.double) for n in ref.INPUT_NAMES]
    return np.array([(t, *(u[n] for n in ref.INPUT_NAMES)) for t, u in points], dtype=dtype)


def stop_and_go_signal() -> np.ndarray:
    throttle = dict(PARKED, phi=1.0)
    braking = dict(PARKED, F_B=BRAKE_FORCE)
    points = [(0.0, PARKED)]
    for c in range(CYCLES):
        t = cycle_start(c)
        points += [(t, PARKED), (t, throttle),
                   (t + THROTTLE, throttle), (t + THROTTLE, braking),
                   (t + THROTTLE + BRAKE, braking), (t + THROTTLE + BRAKE, PARKED)]
    t = cycle_start(CYCLES)
    points += [(t, PARKED), (t + RAMP, throttle),  # the ramp: no repeated time
               (t + THROTTLE, throttle), (t + THROTTLE, braking),
               (t + THROTTLE + BRAKE, braking), (t + THROTTLE + BRAKE, PARKED),
               (STOP_AND_GO_END, PARKED)]
    return input_table(points)


#: Input events by hand: throttle on, brake on, brake off in each of the
#: CYCLES cycles; brake on and off in the ramped one.
INPUT_EVENTS = 3 * CYCLES + 2
#: State events: one stop per cycle, and the ramped cycle's pull-away.
STATE_EVENTS = (CYCLES + 1) + 1


class StopAndGoExpectation:
    """The stop-and-go run's times by hand, from docs/model.md's straight-line
    equations (test_low_speed): on a straight line the low-speed blend's
    two parts have the same acceleration, so they hold at any speed."""

    def __init__(self, p: dict):
        accelerate = lambda u: low_speed.straight_acceleration(u, 1.0, 0.0, 1, p)  # noqa: E731
        # RK4 at 1e-4 s: halving the step changes the top speed by ~5e-9 m/s
        # (the kink where the engine leaves w_idle costs RK4 its order), the
        # stop by ~1e-9 s at the brakes' ~8 m/s2.
        self.top_speed, _ = low_speed.rk4_speed(0.0, THROTTLE, 1e-4, accelerate)
        # Simpson's rule on 2000 intervals per smooth piece: < 1e-9 s.
        braking, _ = low_speed.braking_time_and_distance(self.top_speed, BRAKE_FORCE, 1, p)
        self.stops = [cycle_start(c) + THROTTLE + braking for c in range(CYCLES)]
        self.pull_aways = [cycle_start(c) for c in range(CYCLES)]
        # At rest, straight and without brakes the drive pulls the car away
        # once phi passes the crawl throttle of v = 0 (drive = f_R0 m g).
        self.pull_away_throttle = low_speed.crawl_throttle(0.0, 1, p)
        self.ramp_pull_away = cycle_start(CYCLES) + RAMP * self.pull_away_throttle
        self.brake_on = [cycle_start(c) + THROTTLE for c in range(CYCLES + 1)]
        self.brake_off = [t + BRAKE for t in self.brake_on]


def mode_changes(log) -> list[tuple[str, float]]:
    """("came to rest" | "pulled away", t) of each mode change the FMU logged."""
    changes = []
    for _status, category, message in log:
        match = MODE_CHANGE.fullmatch(message)
        if match:
            assert category == "logEvents", f"{message!r} in category {category}"
            changes.append((match.group(1), float(match.group(2))))
    return changes


def logged(run):
    """Runs `run()` and returns its result with the FMU's log of that run."""
    LOG.clear()
    result = run()
    log = list(LOG)
    LOG.clear()
    return result, log


class StopAndGoRun:
    def __init__(self, result: dict, log: list):
        self.result, self.log = result, log
        self.changes = mode_changes(log)
        self.stops = [t for kind, t in self.changes if kind == "came to rest"]
        self.pull_aways = [t for kind, t in self.changes if kind == "pulled away"]


#: fmpy's Euler step [s] for the stop-and-go run.
EULER_STEP = 1e-3


def run_stop_and_go(archive, kind: str) -> StopAndGoRun:
    """The stop-and-go inputs run through the archive as Model Exchange
    (`kind` "cvode", or "euler" at 1e-3 s) or as Co-Simulation ("cs"), with
    the FMU's log of the run."""
    signal = stop_and_go_signal()
    start = {**AT_REST, **PARKED}
    if kind == "cs":
        run = lambda: result_as_dict(fmpy.simulate_fmu(  # noqa: E731
            archive.unzipdir, model_description=archive.model_description,
            fmi_type="CoSimulation", start_time=0.0, stop_time=STOP_AND_GO_END,
            output_interval=STEP, relative_tolerance=FMU_RTOL, start_values=start, input=signal,
            output=list(STATES), debug_logging=True, **archive.logger))
    else:
        solver = {"cvode": ("CVode", STEP), "euler": ("Euler", EULER_STEP)}[kind]
        run = lambda: me_simulation(archive)(  # noqa: E731
            start, signal, stop_time=STOP_AND_GO_END, solver=solver[0], step=solver[1],
            debug_logging=True)
    return StopAndGoRun(*logged(run))


@pytest.fixture(scope="module")
def stop_and_go(fmi2_archive, params):
    """The stop-and-go inputs run through the FMI 2.0 archive as Model
    Exchange (CVode, and Euler at 1e-3 s) and as Co-Simulation, each with the
    FMU's log of its run."""
    runs, seconds = {}, {}
    for key in ("cvode", "euler", "cs"):
        begin = time.perf_counter()
        runs[key] = run_stop_and_go(fmi2_archive, key)
        seconds[key] = time.perf_counter() - begin
    runs["expected"] = StopAndGoExpectation(params)
    report("stop-and-go run times: " + ", ".join(f"{k} {s:.2f} s" for k, s in seconds.items()))
    return runs


def test_stop_and_go_table_has_the_hand_counted_input_events():
    t = stop_and_go_signal()["time"]
    assert np.all(np.diff(t) >= 0.0)
    assert len(event_indices(t)) == INPUT_EVENTS


def test_stop_and_go_as_model_exchange_has_exactly_the_input_events_stops_and_ramp_pull_away(
        stop_and_go):
    run, expected = stop_and_go["cvode"], stop_and_go["expected"]
    t = run.result["time"]
    events = t[event_indices(t)]
    report(f"stop-and-go ME (CVode): events expected {INPUT_EVENTS} input + {STATE_EVENTS} state "
           f"= {INPUT_EVENTS + STATE_EVENTS}, got {len(events)}")
    assert len(events) == INPUT_EVENTS + STATE_EVENTS, f"events at t = {events.tolist()}"
    # Each event is either an input change or a logged mode change at its
    # instant (the FMU logs the time fmpy set before the event).
    inputs = sorted([*expected.pull_aways, *expected.brake_on, *expected.brake_off])
    states = sorted([*run.stops, expected.ramp_pull_away])
    np.testing.assert_allclose(events, sorted([*inputs, *states]), rtol=0, atol=1e-9)
    assert not [entry for entry in run.log if entry[0] != 0], "warnings or errors logged"


def test_stop_and_go_as_model_exchange_logs_one_stop_and_one_pull_away_per_cycle(stop_and_go):
    run, expected = stop_and_go["cvode"], stop_and_go["expected"]
    kinds = [kind for kind, _ in run.changes]
    assert kinds == ["pulled away", "came to rest"] * (CYCLES + 1), run.changes
    # Input-event pull-aways at the throttle's instant, exactly (fmpy steps to it).
    assert run.pull_aways[:CYCLES] == expected.pull_aways
    # The ramped pull-away, found by CVode's root finder: it locates the
    # crossing to ~100 ulp of t (~1e-12 s), and the FMU's rest acceleration
    # and the hand formula differ by rounding only (~1e-15 m/s2 against a
    # slope of a few m/s3 along the ramp): 1e-9 s is a generous bound.
    assert run.pull_aways[CYCLES] == pytest.approx(expected.ramp_pull_away, abs=1e-9)
    for stop, on, off in zip(run.stops, expected.brake_on, expected.brake_off):
        assert on < stop < off, f"stop at {stop} s outside the braking {on}..{off} s"


def test_stop_and_go_as_model_exchange_never_rolls_backwards(stop_and_go):
    result = stop_and_go["cvode"].result
    t, v = result["time"], result["v"]
    before = event_indices(t)
    after = before + 1
    assert np.all(v[after] >= 0.0), f"v after events: {v[after][v[after] < 0.0]}"
    # After each stop the event iteration has set v to exactly 0.
    stops = [i for i in after if v[i - 1] <= 0.0 and v[i - 2] > 0.0]
    assert len(stops) == CYCLES + 1
    assert np.all(v[stops] == 0.0)
    # Elsewhere v is at most CVode's location error below 0: at the root v
    # has just crossed 0, by |v'| (~8 m/s2) times the root tolerance
    # (~1e-12 s); CVode's absolute tolerance on v, 1e-10 * 10 m/s, bounds it.
    assert v.min() >= -1e-9, f"v = {v.min()} at t = {t[np.argmin(v)]} s"
    assert np.all(np.diff(result["x"]) >= -1e-9)


def test_stop_and_go_stop_times_agree_with_co_simulation_and_hand_computation(stop_and_go):
    me, cs, expected = stop_and_go["cvode"], stop_and_go["cs"], stop_and_go["expected"]
    assert [kind for kind, _ in cs.changes] == ["pulled away", "came to rest"] * (CYCLES + 1)
    assert cs.pull_aways[:CYCLES] == expected.pull_aways
    # Both integrators locate the instant where v = 0 to rounding; what moves
    # a stop is the error in the speed before it, over the brakes' ~8 m/s2:
    # at CS's rtol 1e-9 up to ~1e-6 m/s, ~1.5e-7 s (at rtol 1e-12 CS meets
    # the hand times to ~1e-10 s), for ME at 1e-10 ~1e-8 s; the hand times
    # are good to ~1e-9 s (StopAndGoExpectation). 1e-6 s bounds all with a
    # margin. The ramped cycle is left out: there
    # Co-Simulation holds the throttle over each 0.01 s step, and fmpy's CVode
    # right-hand side lags the ramp by an internal step; neither is the ramp.
    for c in range(CYCLES):
        assert me.stops[c] == pytest.approx(cs.stops[c], abs=1e-6), f"cycle {c}"
        assert me.stops[c] == pytest.approx(expected.stops[c], abs=1e-6), f"cycle {c}"
    # Co-Simulation pulls away at the first communication point at which the
    # held throttle exceeds the pull-away throttle; Model Exchange at the
    # crossing itself, before it.
    first_point_after = (math.floor(expected.ramp_pull_away / STEP) + 1) * STEP
    assert cs.pull_aways[CYCLES] == pytest.approx(first_point_after, abs=1e-9)
    assert me.pull_aways[CYCLES] < cs.pull_aways[CYCLES]
    report("stop-and-go stop times [s]: hand " + ", ".join(f"{t:.9f}" for t in expected.stops)
           + "; ME " + ", ".join(f"{t:.9f}" for t in me.stops[:CYCLES])
           + "; CS " + ", ".join(f"{t:.9f}" for t in cs.stops[:CYCLES])
           + f"; ramp pull-away hand {expected.ramp_pull_away:.12f}, ME {me.pull_aways[CYCLES]:.12f},"
           f" CS {cs.pull_aways[CYCLES]:.2f}")


@pytest.mark.parametrize("kind", ["cvode", "cs"])
def test_stop_and_go_through_fmi3_is_the_fmi2_run_bit_for_bit_with_the_same_mode_changes(
        stop_and_go, fmi3_archive, kind):
    """The stops are state events, located by CVode's root finder on the
    event indicator (Model Exchange) or by the FMU's own integrator
    (Co-Simulation); the mode changes are logged with their times."""
    fmi3, fmi2 = run_stop_and_go(fmi3_archive, kind), stop_and_go[kind]
    assert_same_bits(fmi3.result, fmi2.result, f"stop and go, {kind}")
    assert fmi3.changes == fmi2.changes
    assert len(fmi3.changes) == 2 * (CYCLES + 1)


def test_stop_and_go_with_euler_logs_one_stop_and_one_pull_away_per_cycle(stop_and_go):
    run, expected, cvode = stop_and_go["euler"], stop_and_go["expected"], stop_and_go["cvode"]
    t = run.result["time"]
    # fmpy's Euler compares each step's indicator with the one of the step
    # before, and does not read it again after an event: after a pull-away
    # at an input event it compares the rolling indicator (> 0) with the
    # stopped one from before the event (< 0) and reports one more event,
    # at which nothing changes. So the mode changes, which the FMU logs,
    # are counted here, not fmpy's events.
    kinds = [kind for kind, _ in run.changes]
    assert kinds == ["pulled away", "came to rest"] * (CYCLES + 1), run.changes
    assert run.pull_aways[:CYCLES] == expected.pull_aways
    # Euler sees the indicator at step ends only, evaluated with the inputs
    # of the previous step end (fmpy sets the inputs after each step): the
    # ramped pull-away comes within two steps after the crossing.
    assert expected.ramp_pull_away < run.pull_aways[CYCLES] <= expected.ramp_pull_away + 2 * EULER_STEP + 1e-9
    # The stops: seen at the end of the step in which v falls through 0,
    # and moved by Euler's own error in the speed (first order: ~7e-3 m/s
    # short after the throttle, ~8e-4 s earlier at the brakes' ~8 m/s2):
    # within three steps of CVode's.
    for euler_stop, cvode_stop in zip(run.stops[:CYCLES], cvode.stops[:CYCLES]):
        assert euler_stop == pytest.approx(cvode_stop, abs=3 * EULER_STEP)
    report(f"stop-and-go ME (Euler {EULER_STEP:g} s): fmpy events {len(event_indices(t))} "
           f"(the {INPUT_EVENTS + STATE_EVENTS} of CVode plus {CYCLES} after the input-event "
           f"pull-aways expected), mode changes {len(run.changes)}, v down to {run.result['v'].min():.2e} "
           "before the stop events")


def test_stop_and_go_with_euler_resets_the_overshot_speed_to_exactly_zero(stop_and_go):
    result = stop_and_go["euler"].result
    t, v = result["time"], result["v"]
    before = event_indices(t)
    stops = before[(v[before] <= 0.0) & (v[before - 1] > 0.0)]
    assert len(stops) == CYCLES + 1
    # Euler steps past the stop (v < 0 before the event) and the event
    # iteration puts the car at rest exactly.
    assert np.all(v[stops] < 0.0), f"v before the stop events: {v[stops]}"
    assert np.all(v[stops + 1] == 0.0), f"v after the stop events: {v[stops + 1]}"
    # A negative speed is never kept: only the points before stop events have one.
    negative = np.flatnonzero(v < 0.0)
    assert set(negative) == set(stops), f"v < 0 at t = {t[sorted(set(negative) - set(stops))]}"


# --- 4. Parked ----------------------------------------------------------------------------

#: fmpy limits CVode's step to a fiftieth of the run; when every derivative
#: is 0 its error estimate is 0 and the steps grow to that at once, each
#: needing one derivative: 50 steps, plus the start and the Jacobian, ~60
#: evaluations. Three per maximal step is a bound that still says "idle".
PARKED_DERIVATIVE_CALLS = 3 * 50


def test_parked_car_as_model_exchange_has_no_event_stays_exactly_at_rest_and_costs_cvode_little(
        simulate_me):
    calls = collections.Counter()

    def count(message: str):
        calls[message.split("(", 1)[0]] += 1

    result, log = logged(lambda: simulate_me(
        {**AT_REST, **PARKED}, stop_time=60.0, debug_logging=True, fmi_call_logger=count,
        output=STATES + ("a_x", "a_y")))
    t = result["time"]
    assert len(t) == 6001 and t[-1] == pytest.approx(60.0)
    assert len(event_indices(t)) == 0, f"events at t = {t[event_indices(t)]}"
    assert mode_changes(log) == []
    # Held by rolling resistance and engine drag, nothing moves, not even by rounding.
    for name in STATES + ("a_x", "a_y"):
        moved = np.flatnonzero(result[name] != 0.0)
        assert moved.size == 0, f"{name} = {result[name][moved[0]]!r} at t = {t[moved[0]]} s"
    report(f"parked 60 s as Model Exchange: {calls['fmi2GetDerivatives']} fmi2GetDerivatives, "
           f"{calls['fmi2GetEventIndicators']} fmi2GetEventIndicators (bound "
           f"{PARKED_DERIVATIVE_CALLS} derivatives)")
    assert 0 < calls["fmi2GetDerivatives"] <= PARKED_DERIVATIVE_CALLS


# --- A spinning car: the heading's events ----------------------------------------------

#: A car yawing at 2 rad/s at 25 m/s, the wheel turned and the brakes on: it
#: spins, slides tail first (cos(beta) < 0) for some seconds, turns forwards
#: again and comes to rest (checked below, on the Co-Simulation run).
SPIN = {"v": 25.0, "w_z": 2.0, "delta": 0.3, "F_B": 2000.0, "gear": 3}
SPIN_STOP_TIME = 6.0
#: Where the car slides tail first its friction forces turn round and the
#: drive is cut: Model Exchange holds that heading between events, so the
#: solver integrates a smooth right-hand side up to the crossing of
#: cos(beta) = 0, which the second event indicator marks. Co-Simulation
#: decides the heading at each evaluation and its integrator steps through
#: the jump with its error control; at rtol 1e-12 it has converged (1e-11
#: gives the same to 2e-6 of scale), so it is the reference here. The spin
#: amplifies CVode's own error, and the car ends it below v_blend, where
#: beta relaxes fast: measured, the worst is 3.3e-5 of the scale (beta,
#: 3.3e-7 rad of up to 3 rad); the bound is six times that.
SPIN_BOUND = 2e-4
#: The Co-Simulation reference's tolerance.
SPIN_CS_RTOL = 1e-12
HEADING_CHANGE = re.compile(
    r"the car (turned tail first|faces forwards again|came to rest) at t = (\S+) s")


def heading_changes(log) -> list[tuple[str, float]]:
    """(change, t) of each heading change and stop the FMU logged."""
    return [(m.group(1), float(m.group(2))) for _s, _c, message in log
            if (m := HEADING_CHANGE.fullmatch(message))]


def test_a_spinning_car_turns_tail_first_and_back_at_events_and_matches_co_simulation(
        simulate, simulate_me, params):
    cs = simulate(SPIN, stop_time=SPIN_STOP_TIME, step=STEP, rtol=SPIN_CS_RTOL)
    me, log = logged(lambda: simulate_me(SPIN, stop_time=SPIN_STOP_TIME, debug_logging=True))
    events = heading_changes(log)
    assert [kind for kind, _ in events] == [
        "turned tail first", "faces forwards again", "came to rest"], events
    # Each heading event lies where Co-Simulation's cos(beta) changes sign,
    # between two of its communication points.
    cos_beta = np.cos(cs["beta"])
    crossings = np.flatnonzero(np.sign(cos_beta[1:]) != np.sign(cos_beta[:-1]))
    assert len(crossings) == 2, cs["time"][crossings]
    for (kind, t), k in zip(events[:2], crossings):
        assert cs["time"][k] <= t <= cs["time"][k + 1], f"{kind} at {t} s, CS between " \
            f"{cs['time'][k]} and {cs['time'][k + 1]} s"
    grid = without_pre_event_points(me)
    on_grid = np.abs(grid["time"] / STEP - np.round(grid["time"] / STEP)) < 1e-9
    me_on_grid = {name: values[on_grid] for name, values in grid.items()}
    np.testing.assert_allclose(me_on_grid["time"], cs["time"], rtol=0, atol=1e-12)
    errors = scaled_errors(me_on_grid, cs)
    report(f"spinning car as Model Exchange (CVode, rtol {ME_RTOL:g}) against Co-Simulation: "
           f"heading events at {events[0][1]:.6f} s and {events[1][1]:.6f} s, worst "
           + ", ".join(f"{s} {e:.1e}" for s, e in errors.items()) + " of scale")
    too_large = {s: f"{e:.2e}" for s, e in errors.items() if not e < SPIN_BOUND}
    assert not too_large, f"|ME - CS| / scale above {SPIN_BOUND:g}: {too_large}"

    # Both against the independent reference (reference_model's extension,
    # which restarts where cos(beta) crosses 0, and blends below v_blend), up
    # to the last point before the car slows below v_blend / 10: the
    # reference's car rolls, it does not stop.
    rolling = np.flatnonzero(cs["v"] < 0.1 * params["v_blend"])[0]
    t_eval = cs["time"][:rolling]
    start = {n: SPIN.get(n, 0.0) for n in STATES}
    inputs = {n: SPIN[n] for n in ("delta", "F_B", "gear")}
    reference = ref.integrate_extended(start, [(0.0, inputs)], t_eval[-1], params, ref.PACEJKA,
                                       t_eval=t_eval)
    assert len(reference["heading_changes"]) == 2, reference["heading_changes"]
    # Where the heading changes: the events CVode located against the
    # reference's. A state error e moves the crossing by e / |d cos(beta)/dt|
    # (~2 rad/s here): ME's 3e-7 rad give some 1e-7 s; bound 1e-6 s.
    shifts = [abs(t - t_ref) for (_, t), t_ref in zip(events[:2], reference["heading_changes"])]
    assert all(shift <= 1e-6 for shift in shifts), (events, reference["heading_changes"])
    versus_reference = {
        "ME": scaled_errors({n: v[:rolling] for n, v in me_on_grid.items()}, reference),
        "CS": scaled_errors({n: v[:rolling] for n, v in cs.items()}, reference),
    }
    report("spinning car against reference_model while it rolls at >= v_blend / 10: heading "
           f"events off by {max(shifts):.1e} s; worst |- reference| / scale "
           + "; ".join(f"{k} " + ", ".join(f"{s} {e:.1e}" for s, e in errors.items())
                       for k, errors in versus_reference.items()))
    # CS at rtol 1e-12 to 5e-6 of scale as in test_off_default_cars' spin;
    # ME at CVode's 1e-10, whose error the spin amplifies, to SPIN_BOUND.
    for interface, bound in (("CS", 5e-6), ("ME", SPIN_BOUND)):
        too_large = {s: f"{e:.2e}" for s, e in versus_reference[interface].items()
                     if not e <= bound}
        assert not too_large, f"|{interface} - reference| / scale above {bound:g}: {too_large}"


def test_a_spinning_car_through_fmi3_is_the_fmi2_run_bit_for_bit_with_the_same_heading_events(
        simulate_me, fmi3_archive):
    """The heading's event indicator, cos(beta), crosses 0 twice: CVode's root
    finder locates both crossings at the same instants through both archives."""
    runs = {version: logged(lambda run=run: run(SPIN, stop_time=SPIN_STOP_TIME, debug_logging=True))
            for version, run in (("2.0", simulate_me), ("3.0", me_simulation(fmi3_archive)))}
    assert_same_bits(runs["3.0"][0], runs["2.0"][0], "spinning car")
    events = {version: heading_changes(log) for version, (_, log) in runs.items()}
    assert events["3.0"] == events["2.0"]
    assert [kind for kind, _ in events["3.0"]] == [
        "turned tail first", "faces forwards again", "came to rest"]


# --- 6. fmpy's own CVode loop, which sets the unchanged gear in continuous time ----

@pytest.mark.parametrize("name", ["step_steer", "braking_in_turn_AT"])
def test_fmpy_cvode_setting_an_unchanged_gear_in_continuous_time_runs_as_if_it_did_not(
        unzipdir, model_description, model_exchange, name):
    """fmpy's unpatched CVode root function sets every input of the signal,
    the constant `gear` column too, in continuous-time mode: the FMU takes the
    value it holds as a no-op (docs/fmu.md), so the run is the one whose root
    function sets only the Real inputs, bit for bit."""
    m = MANEUVERS[name]
    signal = input_signals(m.schedule, m.stop_time)
    assert len(set(signal["gear"])) == 1, "a constant gear column"
    LOG.clear()
    result = fmpy.simulate_fmu(
        unzipdir, model_description=model_description, fmi_type="ModelExchange",
        solver="CVode", start_time=0.0, stop_time=m.stop_time, output_interval=STEP,
        relative_tolerance=ME_RTOL, start_values={**m.start, "tyreModel": m.tyre},
        input=signal, output=list(STATES), record_events=True)
    # fmi2Warning = 1, fmi2Error = 3: a refused gear would be an error here.
    assert not [entry for entry in LOG if entry[0] >= 1], LOG
    plain, real_inputs_only = result_as_dict(result), model_exchange(name)
    for state in ("time", *STATES):
        np.testing.assert_array_equal(plain[state], real_inputs_only[state], err_msg=state)
