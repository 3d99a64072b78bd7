"""The packaged FMU against the independent reference on cars whose every
parameter is moved off its default, each to a value of its own, so that a
parameter read in another's place (c_w and c_y, C_f and C_r, cAT2_f and cAT2_r
share their defaults) shows as a difference. And the two regimes the other
comparisons leave out: below v_blend (the blend into the kinematic model)
and a car sliding tail first (|beta| > pi/2), both from docs/model.md's
"Beyond the note", computed by reference_model's extension.

- The right-hand side: at random states and inputs of each car (below and
  above v_blend, forwards and tail first, every gear), Model Exchange's
  derivatives and every output equal the reference's to rounding.
- The trajectories: Co-Simulation at rtol 1e-9 on four maneuvers per car
  (every gear with steering, a gust and braking; the engine at idle in fifth
  gear; a crawl below v_blend; a spin into tail first and back), against the
  reference integrated by DOP853 at rtol = atol = 1e-12, restarted at every
  communication point and at each change of heading.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import reference_model as ref
from fmu_helpers import get_reals, report

STATES = ref.STATE_NAMES
DERIVATIVES = tuple(f"der({n})" for n in STATES)
REAL_INPUTS = ("delta", "F_B", "phi", "v_wind")

#: Each parameter of a car is its default times a factor drawn from
#: 1 +- [3 %, 15 %] (sign at random), the gear ratios +-[3 %, 10 %] so that
#: they keep their order, and g +-[1 %, 3 %]: cars a designer could build.
#: The seeds make the cars the same in every run.
SEEDS = (1, 2, 3, 4)
SPREAD = {"default": (0.03, 0.15), "gear": (0.03, 0.10), "g": (0.01, 0.03)}
#: Two parameters of one car, or one parameter of two cars, differ by at
#: least this (relative), so that a swap moves the model by as much.
DISTINCT = 0.005


def off_default_car(seed: int, defaults: dict, others=()) -> dict:
    """A car of seed `seed`; a value too close to another of this car, or to
    the same parameter of one of `others`, is drawn again."""
    rng = np.random.default_rng(seed)
    car = {}
    for name, default in defaults.items():
        if name == "tyreModel":
            continue
        kind = "gear" if name.startswith("i_g") else "g" if name == "g" else "default"
        low, high = SPREAD[kind]
        taken = [*car.values(), *(other[name] for other in others)]
        while True:
            value = default * (1.0 + rng.choice([-1.0, 1.0]) * rng.uniform(low, high))
            if all(relative_difference(value, t) >= DISTINCT for t in taken):
                break
        car[name] = value
    return car


def relative_difference(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b))


@pytest.fixture(scope="module")
def cars(params):
    made = {}
    for seed in SEEDS:
        made[seed] = off_default_car(seed, params, made.values())
    return made


def test_every_parameter_of_every_car_is_off_its_default_and_apart_from_the_others(
        cars, params):
    for seed, car in cars.items():
        assert set(car) == set(params) - {"tyreModel"}
        for name, value in car.items():
            assert relative_difference(value, params[name]) >= 0.009, (seed, name)
        values = sorted(car.items(), key=lambda item: item[1])
        for (a, x), (b, y) in zip(values, values[1:]):
            assert relative_difference(x, y) >= DISTINCT, f"car {seed}: {a} = {x}, {b} = {y}"
        for i in range(1, 5):
            assert car[f"i_g{i}"] > car[f"i_g{i + 1}"], f"car {seed}: gears out of order"
    for name in params:
        if name != "tyreModel":
            across = sorted(car[name] for car in cars.values())
            assert all(relative_difference(x, y) >= DISTINCT for x, y in zip(across, across[1:])), \
                f"{name} of two cars: {across}"


# --- The right-hand side at random points ------------------------------------------------

#: Random operating points per car and tyre model.
POINTS_PER_CAR = 25
#: Derivatives and outputs agree to rounding: the two evaluate the same
#: formulas in another order (a few ulps of the largest term, some 1e3 N for
#: a force); relative to max(|value|, its scale) some 1e-15 (measured: 3e-15).
RHS_RTOL = 1e-12
SCALES = {
    "der(x)": 10.0, "der(y)": 10.0, "der(v)": 1.0, "der(beta)": 1.0, "der(psi)": 0.1,
    "der(w_z)": 1.0, "a_x": 1.0, "a_y": 1.0, "alpha_f": 0.1, "alpha_r": 0.1,
    "F_sf": 1000.0, "F_sr": 1000.0, "F_lf": 1000.0, "F_lr": 1000.0,
    "w_mot": 100.0, "M_mot": 100.0, "delta_w": 1.0,
}


def random_point(rng, car: dict) -> dict:
    """A state and inputs: speeds from a crawl (a tenth of v_blend) to 40
    m/s, half the points below v_blend; half the side slip angles anywhere
    in (-pi, pi), so about a quarter tail first; inputs anywhere in their
    ranges."""
    v_blend = car["v_blend"]
    v = rng.uniform(0.1 * v_blend, v_blend) if rng.random() < 0.5 else rng.uniform(v_blend, 40.0)
    while True:
        beta = rng.uniform(-math.pi, math.pi) if rng.random() < 0.5 else rng.normal(0.0, 0.1)
        if abs(math.cos(beta)) > 1e-3:  # clear of the heading's event
            break
    return {
        "x": rng.uniform(-100, 100), "y": rng.uniform(-100, 100), "v": v, "beta": beta,
        "psi": rng.uniform(-4, 4), "w_z": rng.normal(0.0, 0.5),
        "delta": rng.uniform(-0.5, 0.5), "F_B": rng.choice([0.0, rng.uniform(0, 15000)]),
        "phi": rng.uniform(0, 1), "v_wind": rng.normal(0.0, 10.0), "gear": int(rng.integers(1, 6)),
    }


@pytest.fixture(scope="module")
def rhs_table(error_table):
    return error_table(
        "off-default cars: Model Exchange's derivatives and outputs against reference_model",
        columns=["worst"],
        legend=[f"|FMU - reference| / max(|reference|, scale) over {POINTS_PER_CAR} random points "
                f"per car and tyre model; bound {RHS_RTOL:g}"])


@pytest.mark.parametrize("tyre_name, tyre", [("AT", ref.AT), ("Pacejka", ref.PACEJKA)])
@pytest.mark.parametrize("seed", SEEDS)
def test_derivatives_and_outputs_equal_the_reference_everywhere(
        open_model, variables, cars, rhs_table, seed, tyre_name, tyre):
    car = cars[seed]
    rng = np.random.default_rng(100 + seed)
    worst, where = 0.0, ""
    failures = []
    kinds = {"below v_blend": 0, "tail first": 0}
    for _ in range(POINTS_PER_CAR):
        point = random_point(rng, car)
        kinds["below v_blend"] += point["v"] < car["v_blend"]
        kinds["tail first"] += ref.tail_first(point["beta"])
        with open_model({**car, "tyreModel": tyre, **point}) as fmu:
            # der(x) .. der(w_z) are variables too: what fmi2GetDerivatives gives.
            got = get_reals(fmu, variables, DERIVATIVES + ref.OUTPUT_NAMES)
        u = {n: point[n] for n in ref.INPUT_NAMES}
        state = [point[n] for n in STATES]
        expected = dict(zip(DERIVATIVES, ref.rhs_extended(state, u, car, tyre,
                                                           ref.tail_first(point["beta"]))))
        expected.update(ref.outputs_extended(state, u, car, tyre))
        for name, value in expected.items():
            error = abs(got[name] - value) / max(abs(value), SCALES[name])
            if not error <= worst:  # NaN too
                worst, where = error, name
            if not error <= RHS_RTOL:
                failures.append(f"{name}: FMU {got[name]!r}, reference {value!r} at {point}")
    rhs_table.add(f"car {seed}, {tyre_name}", "worst", worst, where, RHS_RTOL)
    assert kinds["below v_blend"] >= 5 and kinds["tail first"] >= 3, kinds
    assert not failures, "\n".join(failures[:5])


# --- Trajectories -----------------------------------------------------------------------

STEP = 0.01
#: As in test_reference_comparison: errors are measured in 1 m, 1 m/s,
#: 0.01 rad and 0.01 rad/s.
SCALE = {"x": 1.0, "y": 1.0, "v": 1.0, "beta": 0.01, "psi": 0.01, "w_z": 0.01}
#: The FMU's relative tolerance and the bound on |FMU - reference| / scale.
#: On smooth pieces, at rtol 1e-9, the global error is a few 1e-9 of the
#: states' sizes grown over some seconds of damped dynamics: measured at
#: most 3e-8 of scale (psi, every gear, car 2); bound 1e-7.
SMOOTH = (1e-9, 1e-7)
#: Co-Simulation decides the heading at each evaluation, so its integrator
#: steps through the jump of the forces where cos(beta) crosses 0 under its
#: error control, and the spin amplifies that error: at rtol 1e-9 it is up
#: to 1e-3 of scale, at 1e-12 (converged, every car) 1.4e-6 (w_z, car 2);
#: bound 5e-6.
THROUGH_JUMPS = (1e-12, 5e-6)


def sine(amplitude, frequency, start, stop):
    n = int(round((stop - start) / STEP))
    return [(round(start + k * STEP, 9),
             {"delta": amplitude * math.sin(2 * math.pi * frequency * k * STEP)})
            for k in range(n)]


#: name: (start state, schedule, stop time, what it must show on the
#: reference, the FMU's rtol and the bound)
MANEUVERS = {
    # Through all five gears, steering, a side-wind gust and braking: every
    # parameter of Gerdts's equations but w_idle and v_blend takes part.
    "every gear, steering, gust, braking": (
        {"v": 6.0},
        [(0.0, {"phi": 0.8, "gear": 1}), *sine(0.03, 0.4, 0.0, 9.0),
         (0.8, {"gear": 2}), (2.0, {"gear": 3}), (3.0, {"v_wind": 12.0}),
         (4.0, {"gear": 4}), (5.0, {"v_wind": -8.0}), (6.0, {"gear": 5, "v_wind": 0.0}),
         (7.0, {"phi": 0.0, "F_B": 3000.0}), (8.5, {"F_B": 0.0})],
        9.0, "every gear", SMOOTH),
    # Fifth gear at 5 m/s: the engine below idle, the torque at w_idle.
    "engine at idle in fifth gear": (
        {"v": 5.0}, [(0.0, {"phi": 0.4, "gear": 5, "delta": 0.05})], 4.0, "at idle", SMOOTH),
    # A crawl below v_blend in a turn, at the throttle that holds the speed
    # on a straight line: the blend of both models.
    "crawl below v_blend": (
        {"v": "crawl"}, [(0.0, {"phi": "crawl", "gear": 1, "delta": 0.25})], 6.0,
        "below v_blend", SMOOTH),
    # A spin at full lock: tail first, then forwards again.
    "spin into tail first and back": (
        {"v": 30.0, "w_z": 2.5}, [(0.0, {"delta": 0.5, "gear": 3})], 4.0,
        "tail first and back", THROUGH_JUMPS),
}


#: The crawl's speed, of v_blend.
CRAWL = 0.4


def crawl_throttle(v: float, car: dict, tyre: int) -> float:
    """The pedal at which the car holds speed v on a straight line in first
    gear: the drive at w_idle balances rolling resistance and drag."""
    def acceleration(phi):
        u = {**ref.DEFAULT_INPUTS, "phi": phi, "gear": 1}
        f = ref.forces({"v": v, "beta": 0.0, "w_z": 0.0}, u, car, tyre)
        return (f.F_lr + f.F_lf - f.F_Ax) / car["m"]
    return brentq(acceleration, 0.0, 1.0, xtol=1e-14)


def with_crawl(start: dict, schedule, car: dict, tyre: int):
    """The start state and schedule with the crawl's speed and pedal put in."""
    state = dict(start)
    if state.get("v") == "crawl":
        state["v"] = CRAWL * car["v_blend"]
    phi = crawl_throttle(CRAWL * car["v_blend"], car, tyre)
    schedule = [(t, {n: phi if x == "crawl" else x for n, x in u.items()}) for t, u in schedule]
    return state, schedule


def shows(kind: str, r: dict, car: dict, schedule) -> str | None:
    """Why the reference run is not what the maneuver claims, or None."""
    if r["v"].min() <= 0.05:
        return f"v down to {r['v'].min()}"
    if kind == "every gear":
        gears = {u["gear"] for _, u in schedule if "gear" in u}
        return None if gears == {1, 2, 3, 4, 5} and r["v"].min() > car["v_blend"] else \
            f"gears {gears}, v down to {r['v'].min()}"
    if kind == "at idle":
        w_note = r["v"] * car["i_g5"] * car["i_t"] / car["R"]
        return None if w_note.max() < car["w_idle"] and r["v"].min() > car["v_blend"] else \
            f"engine up to {w_note.max()} rad/s against w_idle {car['w_idle']}"
    if kind == "below v_blend":
        return None if r["v"].max() < car["v_blend"] and r["v"].min() > 0.1 * car["v_blend"] \
            else f"v in [{r['v'].min()}, {r['v'].max()}]"
    if kind == "tail first and back":
        flips = len(r["heading_changes"])
        return None if flips >= 2 and np.abs(r["beta"]).max() > math.pi / 2 else \
            f"{flips} changes of heading, |beta| up to {np.abs(r['beta']).max()}"
    raise ValueError(kind)


@pytest.fixture(scope="module")
def trajectory_table(error_table):
    return error_table(
        "off-default cars: worst |FMU - reference| / scale",
        columns=list(STATES),
        legend=["reference: reference_model.integrate_extended, DOP853 at 1e-12; FMU at rtol "
                f"{SMOOTH[0]:g} (bound {SMOOTH[1]:g}), the spin at {THROUGH_JUMPS[0]:g} "
                f"(bound {THROUGH_JUMPS[1]:g}); '!' = above bound"])


@pytest.mark.parametrize("maneuver", MANEUVERS)
@pytest.mark.parametrize("seed", SEEDS)
def test_trajectory_matches_the_reference(simulate, cars, trajectory_table, seed, maneuver):
    car = cars[seed]
    tyre = ref.PACEJKA if seed % 2 else ref.AT
    start, schedule, stop_time, kind, (fmu_rtol, bound) = MANEUVERS[maneuver]
    state, schedule = with_crawl(start, schedule, car, tyre)
    grid = np.arange(int(round(stop_time / STEP)) + 1) * STEP
    reference = ref.integrate_extended(state, schedule, stop_time, car, tyre, t_eval=grid)
    why_not = shows(kind, reference, car, schedule)
    assert why_not is None, f"{maneuver}, car {seed}: not {kind}: {why_not}"
    fmu = simulate({**car, "tyreModel": tyre, **state}, schedule, stop_time=stop_time,
                   step=STEP, rtol=fmu_rtol)
    np.testing.assert_allclose(fmu["time"], grid, rtol=0, atol=1e-12)
    errors = {n: float(np.max(np.abs(fmu[n] - reference[n])) / SCALE[n]) for n in STATES}
    for n, e in errors.items():
        trajectory_table.add(f"{maneuver}, car {seed}", n, e, "", bound)
    if kind == "tail first and back":
        report(f"{maneuver}, car {seed}: heading changes at {reference['heading_changes']} s, "
               f"max |beta| {np.abs(reference['beta']).max():.3f} rad")
    too_large = {n: f"{e:.2e}" for n, e in errors.items() if not e <= bound}
    assert not too_large, \
        f"{maneuver}, car {seed}, rtol {fmu_rtol:g}: |FMU - reference| / scale above {bound:g}: " \
        f"{too_large}"
