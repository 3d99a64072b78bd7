"""Standstill and low speed (docs/model.md, "Beyond the note"), scenario by
scenario through fmpy on the packaged FMU: a parked car stays put, throttle
pulls it away at the clutch-slip torque, the brakes stop it exactly and hold
it, at crawl speed it follows the kinematic model's circle, the blend into
that model is continuous, and a stop-and-go cycle runs cleanly ten times.

Every expected value is computed here from docs/model.md's formulas and the FMU's
parameter defaults (the `params` fixture), written out again in this file,
or, for the crawl and the passage through v_blend, by reference_model's
low-speed extension; never from the FMU's output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference_model as ref
from fmu_helpers import report

STATES = ("x", "y", "v", "beta", "psi", "w_z")
#: The states' nominals in the model description: the FMU's absolute
#: tolerance is its rtol times these.
NOMINALS = {"x": 1.0, "y": 1.0, "v": 10.0, "beta": 0.1, "psi": 0.1, "w_z": 0.1}

#: A car at rest at the origin, heading along x.
AT_REST = {"x": 0.0, "y": 0.0, "v": 0.0, "beta": 0.0, "psi": 0.0, "w_z": 0.0}

#: Everything off, first gear: parked.
PARKED = {"delta": 0.0, "F_B": 0.0, "phi": 0.0, "v_wind": 0.0, "gear": 1}


# --- docs/model.md's longitudinal formulas, by hand ----------------------------------

def f_R(v: float, p: dict) -> float:
    """Rolling resistance coefficient, V = 3.6 v in km/h."""
    q = 3.6 * v / 100.0
    return p["f_R0"] + p["f_R1"] * q + p["f_R4"] * q**4


def engine_speed(v: float, gear: int, p: dict) -> float:
    """The speed the torque is evaluated at: max(w_mot, w_idle) (clutch slip)."""
    return max(v * p[f"i_g{gear}"] * p["i_t"] / p["R"], p["w_idle"])


def M_mot(phi: float, w: float) -> float:
    f1 = 1.0 - math.exp(-3.0 * phi)
    f2 = -37.8 + 1.54 * w - 0.0019 * w**2
    f3 = -34.9 - 0.04775 * w
    return f1 * f2 + (1.0 - f1) * f3


def axle_loads(p: dict) -> tuple[float, float]:
    L = p["l_f"] + p["l_r"]
    return p["m"] * p["l_r"] * p["g"] / L, p["m"] * p["l_f"] * p["g"] / L


def straight_acceleration(v: float, phi: float, F_B: float, gear: int, p: dict) -> float:
    """v' = (F_lr + F_lf - F_Ax)/m on a straight line (delta = beta = 0)."""
    F_zf, F_zr = axle_loads(p)
    M_wheel = p[f"i_g{gear}"] * p["i_t"] * M_mot(phi, engine_speed(v, gear, p))
    F_lf = -2.0 / 3.0 * F_B - f_R(v, p) * F_zf
    F_lr = M_wheel / p["R"] - 1.0 / 3.0 * F_B - f_R(v, p) * F_zr
    F_Ax = 0.5 * p["c_w"] * p["rho"] * p["A"] * v**2
    return (F_lr + F_lf - F_Ax) / p["m"]


def idle_speed_limit(gear: int, p: dict) -> float:
    """The road speed below which the engine turns at w_idle (clutch slips)."""
    return p["w_idle"] * p["R"] / (p[f"i_g{gear}"] * p["i_t"])


def rk4_speed(v0: float, t_end: float, dt: float, accel) -> tuple[float, float]:
    """(v, x) at t_end of v' = accel(v), x' = v by fixed-step RK4."""
    v, x = v0, 0.0
    for _ in range(round(t_end / dt)):
        k1 = accel(v)
        k2 = accel(v + 0.5 * dt * k1)
        k3 = accel(v + 0.5 * dt * k2)
        k4 = accel(v + dt * k3)
        # x' = v is linear in the stage speeds
        x += dt * (v + dt / 6.0 * (k1 + k2 + k3))
        v += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return v, x


def simpson(f, a: float, b: float, n: int = 2000) -> float:
    """Composite Simpson rule of f on [a, b] with n (even) intervals."""
    h = (b - a) / n
    total = f(a) + f(b)
    total += 4.0 * sum(f(a + (2 * k - 1) * h) for k in range(1, n // 2 + 1))
    total += 2.0 * sum(f(a + 2 * k * h) for k in range(1, n // 2))
    return total * h / 3.0


def braking_time_and_distance(v0: float, F_B: float, gear: int, p: dict) -> tuple[float, float]:
    """Time and distance to stop from v0 with brake F_B, phi = 0, straight:
    t = integral dv/|v'|, x = integral v dv/|v'| from 0 to v0, the speed
    being the integration variable, so the stop needs no locating. The
    integrand has a kink where the engine speed reaches w_idle; Simpson's
    rule is applied on each smooth piece."""
    a = lambda v: straight_acceleration(v, 0.0, F_B, gear, p)  # noqa: E731
    assert all(a(v) < 0 for v in np.linspace(0.0, v0, 101))  # decelerates all the way
    kink = idle_speed_limit(gear, p)
    pieces = [(0.0, min(kink, v0))] + ([(kink, v0)] if kink < v0 else [])
    t = sum(simpson(lambda v: -1.0 / a(v), lo, hi) for lo, hi in pieces)
    x = sum(simpson(lambda v: -v / a(v), lo, hi) for lo, hi in pieces)
    return t, x


def kinematic_radius(delta: float, p: dict) -> float:
    """The CoG's path radius of the kinematic single track model."""
    L = p["l_f"] + p["l_r"]
    return math.hypot(p["l_r"], L / math.tan(delta))


def kinematic_side_slip(delta: float, p: dict) -> float:
    return -math.atan(p["l_r"] * math.tan(delta) / (p["l_f"] + p["l_r"]))


def circle_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle through points (algebraic fit): solves
    x^2 + y^2 = 2 a x + 2 b y + c; returns the centre (a, b) and the radius."""
    A = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    (a, b, c), *_ = np.linalg.lstsq(A, x**2 + y**2, rcond=None)
    return a, b, math.sqrt(c + a**2 + b**2)


def zero_runs(v: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [start, end) of the maximal runs with v exactly 0."""
    at_rest = np.concatenate([[False], v == 0.0, [False]])
    edges = np.flatnonzero(np.diff(at_rest.astype(int)))
    return list(zip(edges[::2], edges[1::2]))


# --- 1. Parked ------------------------------------------------------------------

def test_parked_car_with_all_inputs_zero_stays_exactly_at_rest_for_60_s(simulate, params):
    result = simulate({**AT_REST, **PARKED}, [(0.0, PARKED)], stop_time=60.0, step=0.01)
    assert len(result["time"]) == 6001 and result["time"][-1] == pytest.approx(60.0)
    # At rest the engine drags (f3 at w_idle < 0) and nothing pushes: the car
    # is held, so nothing may move, not even by rounding: exactly zero.
    assert M_mot(0.0, params["w_idle"]) < 0.0
    for name in STATES + ("a_x", "a_y"):
        moved = np.flatnonzero(result[name] != 0.0)
        assert moved.size == 0, (
            f"{name} = {result[name][moved[0]]!r} at t = {result['time'][moved[0]]} s")


# --- 2. Pulling away ------------------------------------------------------------

def test_full_throttle_pulls_away_from_rest_at_the_idle_speed_torque(simulate, params):
    p = params
    result = simulate({**AT_REST, **PARKED}, [(0.0, dict(PARKED, phi=1.0))],
                      stop_time=1.0, step=0.01)
    t, v = result["time"], result["v"]
    # docs/model.md: torque at max(w_mot, w_idle); at rest the engine turns at w_idle.
    F_zf, F_zr = axle_loads(p)
    M_wheel = p["i_g1"] * p["i_t"] * M_mot(1.0, p["w_idle"])
    expected = (M_wheel / p["R"] - f_R(0.0, p) * (F_zf + F_zr)) / p["m"]  # 2.856 m/s2
    # The whole first 0.5 s is at w_idle: v stays below the clutch's limit.
    v_idle = idle_speed_limit(1, p)  # 1.65 m/s
    assert 0.5 * expected < v_idle

    assert v[0] == 0.0
    assert np.all(v[1:6] > 0.0), f"v at t = {t[:6]}: {v[:6]}"  # moving from the first step on
    assert np.all(np.diff(v[: np.searchsorted(t, 0.5 + 1e-9)]) > 0.0)

    # Mean acceleration over 0.5 s. Against the value at rest it differs only
    # by the growth of f_R with speed (f_R1 term: ~1 N at 1.4 m/s) and air
    # drag (~0.5 N), ~0.05 % of the ~3500 N net force (measured: 0.023 %),
    # and by the integrator (rtol 1e-6): bound 0.1 %.
    k = np.searchsorted(t, 0.5 - 1e-9)
    assert t[k] == pytest.approx(0.5)
    assert v[k] / t[k] == pytest.approx(expected, rel=1e-3)
    # The same speed, integrated by hand with drag and f_R(v): the FMU's
    # integrator at rtol 1e-6 over 50 steps: 1e-4 relative.
    v_hand, _ = rk4_speed(0.0, 0.5, 1e-3, lambda u: straight_acceleration(u, 1.0, 0.0, 1, p))
    assert v[k] == pytest.approx(v_hand, rel=1e-4)
    # The a_x output on (0, 0.5]: the acceleration at each instant (straight,
    # so a_x = v'), within the same 0.1 % of the value at rest (measured: 0.05 %).
    a_x = result["a_x"][1 : k + 1]
    report(f"pull away: expected {expected:.6f} m/s2, v(0.5)/0.5 = {v[k] / t[k]:.6f}, "
          f"a_x on (0, 0.5] in [{a_x.min():.6f}, {a_x.max():.6f}], "
          f"v(0.5) = {v[k]:.6f} vs hand RK4 {v_hand:.6f}, v(0.01) = {v[1]:.3e}")
    np.testing.assert_allclose(a_x, expected, rtol=1e-3)


# --- 3. Braking to a stop -----------------------------------------------------------

def test_braking_from_15_m_s_stops_exactly_holds_and_matches_hand_integration(simulate, params):
    # Fifth gear, as a driver coasting at 15 m/s might be in: the engine speed
    # (156 rad/s at 15 m/s) falls to w_idle at 8.0 m/s, so the run passes
    # through both branches of max(w_mot, w_idle) and the hand integration
    # checks the clutch-slip drag too, while the brakes dominate.
    p, v0, F_B, gear = params, 15.0, 8000.0, 5
    inputs = dict(PARKED, F_B=F_B, gear=gear)
    step = 0.01
    result = simulate({**AT_REST, "v": v0, **inputs}, [(0.0, inputs)], stop_time=8.0, step=step)
    t, v, x = result["time"], result["v"], result["x"]
    t_stop, x_stop = braking_time_and_distance(v0, F_B, gear, p)  # ~2.2 s, ~17 m
    assert 0.0 < idle_speed_limit(gear, p) < v0

    stopped = np.flatnonzero(v == 0.0)
    assert stopped.size > 0, f"never stopped: v(8 s) = {v[-1]}"
    first = stopped[0]
    # Once stopped, exactly 0 from there on: >= 5 s (the run ends at 8 s).
    assert np.all(v[first:] == 0.0), f"moved again at t = {t[first:][v[first:] != 0.0][:3]}"
    assert t[-1] - t[first] >= 5.0
    assert np.all(v >= 0.0)
    assert np.all(np.diff(x) >= 0.0), "the car rolled backwards"
    assert np.all(result["y"] == 0.0) and np.all(result["psi"] == 0.0)

    # Stopping time: the stop lies between the last moving point and the first
    # at rest; extrapolating from the last moving point with its a_x (= v' on
    # a straight line) places it within (a'/a) * step^2 ~ 1e-6 s.
    last = first - 1
    t_stop_fmu = t[last] + v[last] / -result["a_x"][last]
    assert t[last] < t_stop_fmu <= t[first]
    # Both are within the integrator's tolerance (1e-6) of the truth (the
    # extrapolation's ~1e-6 s is 5e-7 of it), the hand integration's Simpson
    # error (2000 intervals) is < 1e-9: bound 1e-6 (measured: 4e-9).
    assert t_stop_fmu == pytest.approx(t_stop, rel=1e-6)
    # Distance: x after the stop (held since), same reasoning (measured: 2e-9).
    assert x[-1] == pytest.approx(x_stop, rel=1e-6)
    assert x[first] == x[-1]
    report(f"stop: expected t = {t_stop:.9f} s, x = {x_stop:.9f} m; "
          f"FMU t = {t_stop_fmu:.9f} s (first v = 0 at {t[first]:.2f} s), x = {x[-1]:.9f} m")


# --- 4. Full lock at crawl speed ----------------------------------------------------

def crawl_throttle(v: float, gear: int, p: dict) -> float:
    """phi at which the drive at w_idle balances rolling resistance at speed
    v (straight): f1(phi) f2 + (1 - f1) f3 = f_R m g R / (i_g i_t)."""
    w = p["w_idle"]
    f2 = -37.8 + 1.54 * w - 0.0019 * w**2
    f3 = -34.9 - 0.04775 * w
    M_needed = f_R(v, p) * p["m"] * p["g"] * p["R"] / (p[f"i_g{gear}"] * p["i_t"])
    return -math.log(1.0 - (M_needed - f3) / (f2 - f3)) / 3.0


def test_full_lock_at_crawl_speed_drives_the_kinematic_models_circle(simulate, params):
    p, v0, delta = params, 0.3, 0.3
    phi = crawl_throttle(v0, 1, p)  # ~0.144
    assert 0.14 < phi < 0.15
    inputs = dict(PARKED, delta=delta, phi=phi)
    result = simulate({**AT_REST, "v": v0, **inputs}, [(0.0, inputs)], stop_time=40.0, step=0.02)
    t, v = result["time"], result["v"]
    expected = kinematic_radius(delta, p)  # 8.41 m
    window = (t >= 1.0) & (t <= 40.0)
    assert np.all(v[window] > 0.1) and np.all(v[window] < p["v_blend"]), \
        f"not crawling: v in [{v[window].min()}, {v[window].max()}]"
    travelled = np.sum(np.hypot(np.diff(result["x"][window]), np.diff(result["y"][window])))
    assert travelled / expected > 1.0  # more than one radian of arc to fit
    cx, cy, radius = circle_fit(result["x"][window], result["y"][window])
    # At crawl speed the tyres' part of the blend needs lateral forces for
    # v^2/r ~ 0.01 m/s2 only, slip angles ~1e-4 rad (against delta = 0.3):
    # the path is the kinematic one to ~1e-3 (measured: 4.5e-4). The
    # algebraic fit on > 1 rad of noise-free arc adds nothing visible.
    assert radius == pytest.approx(expected, rel=1e-3)
    # The fit is a circle indeed: every point within 1 cm of it.
    distance = np.hypot(result["x"][window] - cx, result["y"][window] - cy)
    assert np.max(np.abs(distance - radius)) < 0.01

    # The same crawl by reference_model's independent low-speed extension
    # (docs/model.md, "Standstill and low speed"), DOP853 at 1e-12: the FMU,
    # at the default experiment's rtol 1e-6 (atol 1e-6 * nominal), must
    # follow it to what its error control gives, 2e-5 of each state's
    # nominal over 40 s (measured: beta 5.2e-7 rad, 5e-6 of its nominal 0.1).
    reference = ref.integrate_extended({**AT_REST, "v": v0}, [(0.0, inputs)], 40.0, p, ref.PACEJKA,
                                       t_eval=t)
    errors = {n: float(np.max(np.abs(result[n] - reference[n]))) / NOMINALS[n] for n in STATES}
    too_large = {n: f"{e:.2e}" for n, e in errors.items() if not e <= 2e-5}
    assert not too_large, f"crawl, |FMU - reference| / nominal above 2e-5: {too_large}"
    _, _, reference_radius = circle_fit(reference["x"][window], reference["y"][window])
    # The radius through the same points differs by the positions' error,
    # ~1e-7 m of 8.4 m: 1e-8 relative (measured: 4e-11).
    assert radius == pytest.approx(reference_radius, rel=1e-8)
    report(f"crawl: phi = {phi:.5f}, radius kinematic {expected:.6f} m, reference "
           f"{reference_radius:.9f} m, fitted {radius:.9f} m, "
           f"v in [{v[window].min():.4f}, {v[window].max():.4f}] m/s, |FMU - reference| / nominal "
           + ", ".join(f"{n} {e:.1e}" for n, e in errors.items()))


# --- 5. Continuity through v_blend ------------------------------------------------------

CONTINUOUS = ("a_x", "a_y", "F_sf", "F_sr", "alpha_f", "alpha_r", "w_z", "beta")


def test_outputs_are_continuous_when_accelerating_through_v_blend_while_steering(simulate, params):
    p, v0, delta, step = params, 0.2, 0.1, 0.001
    inputs = dict(PARKED, delta=delta, phi=0.5)
    beta0 = kinematic_side_slip(delta, p)  # start on the kinematic model
    w_z0 = v0 * math.cos(beta0) * math.tan(delta) / (p["l_f"] + p["l_r"])
    # 0.65 s: through v_blend (at ~0.4 s) but not yet to the engine's idle
    # limit (1.65 m/s, ~0.72 s), where the torque law has a kink of its own.
    result = simulate({**AT_REST, "v": v0, "beta": beta0, "w_z": w_z0, **inputs},
                      [(0.0, inputs)], stop_time=0.65, step=step)
    t, v = result["time"], result["v"]
    assert v[0] < p["v_blend"] < v[-1] < idle_speed_limit(1, p)
    assert np.all(np.diff(v) > 0)
    crossing = int(np.searchsorted(v, p["v_blend"]))  # first point at or above v_blend
    assert 0.1 < t[crossing] < 0.6
    # A jump J between consecutive points shows in the second difference
    # d2[k] = s[k+1] - 2 s[k] + s[k-1] as ~J, while a smooth signal's is
    # s'' h^2 (h = 1 ms). Around the crossing (+-20 ms) the second differences
    # must stay of the size they have in the same run away from it (+-50 ms
    # off, and from t = 50 ms on: before that the state settles from the
    # kinematic values to the blend's equilibrium in a few ms). The blend's
    # weight is only C1 in v (its second derivative jumps from -6/v_blend^2
    # to 0 at v_blend), so s'' itself may change at the crossing, by a factor
    # of a few (here at most ~4); bound: 10 times the largest second
    # difference elsewhere. That admits no jump above ~2e-4 of any signal's
    # size (~1e-6 for w_z and beta), where a discontinuous weight would jump
    # by a sizeable fraction of the signal, and even a weight with a kink
    # (C0 only) would break it (F_sf's slope jumping by F_sf v'/v_blend
    # ~ 400 N/s gives d2 ~ 0.4 N against a bound of ~0.04 N).
    near = (np.abs(t[1:-1] - t[crossing]) <= 0.020 + 1e-9)
    elsewhere = (np.abs(t[1:-1] - t[crossing]) >= 0.050) & (t[1:-1] >= 0.050)
    measured = {}
    for name in CONTINUOUS:
        s = result[name]
        second = np.abs(np.diff(s, 2))  # second[k] is centred on point k + 1
        around, typical = np.max(second[near]), np.max(second[elsewhere])
        measured[name] = (around, typical, np.max(np.abs(s)))
        report(f"through v_blend, {name}: |d2| near v_blend {around:.2e}, elsewhere {typical:.2e} "
              f"(ratio {around / typical:.2f}), signal size {np.max(np.abs(s)):.2e}")
    too_big = {n: r for n, r in measured.items() if not r[0] <= 10.0 * r[1]}
    assert not too_big, f"jumps near v_blend at t = {t[crossing]} s (near, elsewhere, size): {too_big}"

    # And the values: reference_model's low-speed extension, DOP853 at 1e-12,
    # against the FMU at the default rtol 1e-6. The 1 ms communication steps
    # keep the integrator's steps far shorter than its tolerance needs, so
    # its error is far below it: measured 6e-11 of a state's nominal (beta);
    # bound 1e-8.
    reference = ref.integrate_extended({**AT_REST, "v": v0, "beta": beta0, "w_z": w_z0},
                                       [(0.0, inputs)], 0.65, p, ref.PACEJKA, t_eval=t)
    errors = {n: float(np.max(np.abs(result[n] - reference[n]))) / NOMINALS[n] for n in STATES}
    report("through v_blend, |FMU - reference| / nominal: "
           + ", ".join(f"{n} {e:.1e}" for n, e in errors.items()))
    too_large = {n: f"{e:.2e}" for n, e in errors.items() if not e <= 1e-8}
    assert not too_large, f"through v_blend, |FMU - reference| / nominal above 1e-8: {too_large}"


# --- 6. Stop and go --------------------------------------------------------------------

def stop_and_go_schedule(p: dict, cycles: int, period: float, step: float):
    """An open-loop schedule of `cycles` cycles of `period` s: full throttle
    from rest in gear 1, second above 8 m/s, third above 12 m/s, to 15 m/s;
    brake 8000 N to rest (+0.5 s margin); release and wait in gear 1. The
    phase durations come from the straight-line equations by hand (RK4),
    rounded up to the communication grid."""
    dt = 1e-3
    v, t, shifts = 0.0, 0.0, []
    gear = 1
    while v < 15.0:
        if gear == 1 and v >= 8.0 or gear == 2 and v >= 12.0:
            gear += 1
            shifts.append((t, gear))
        v, _ = rk4_speed(v, dt, dt, lambda u, g=gear: straight_acceleration(u, 1.0, 0.0, g, p))
        t += dt
    accelerate = t
    braking, _ = braking_time_and_distance(v, 8000.0, gear, p)
    grid = lambda s: math.ceil(s / step - 1e-9) * step  # noqa: E731
    brake_end = grid(accelerate) + grid(braking) + 0.5
    assert period - brake_end >= 2.0  # time left to wait
    schedule = []
    for c in range(cycles):
        t0 = c * period
        schedule.append((round(t0, 9), dict(PARKED, phi=1.0)))
        schedule += [(round(t0 + grid(ts), 9), {"gear": g}) for ts, g in shifts]
        schedule.append((round(t0 + grid(accelerate), 9), {"phi": 0.0, "F_B": 8000.0}))
        schedule.append((round(t0 + brake_end, 9), {"F_B": 0.0, "gear": 1}))
    return schedule, accelerate, braking


def test_ten_stop_and_go_cycles_run_without_warnings_and_stop_ten_times(simulate, params, fmu_log):
    cycles, period, step = 10, 12.0, 0.01
    schedule, accelerate, braking = stop_and_go_schedule(params, cycles, period, step)
    result = simulate({**AT_REST, **PARKED}, schedule, stop_time=cycles * period, step=step)
    t, v = result["time"], result["v"]
    assert t[-1] == pytest.approx(cycles * period)

    problems = [entry for entry in fmu_log if entry[0] != 0]
    assert not problems, f"FMU log: {problems[:5]}"
    assert np.all(v >= 0.0), f"v = {v.min()} at t = {t[np.argmin(v)]}"
    assert np.all(np.diff(result["x"]) >= 0.0)

    runs = zero_runs(v)
    # The first run is the rest at t = 0 (before the first step pulls away);
    # then each cycle ends in one stop.
    stops = [(i, j) for i, j in runs if i > 0]
    assert len(stops) == cycles, f"{len(stops)} stops at t = {[t[i] for i, _ in stops]}"
    for c in range(cycles):
        in_cycle = (t >= c * period) & (t < (c + 1) * period)
        top = np.max(v[in_cycle])
        assert top >= 14.0, f"cycle {c}: top speed {top} m/s"
        i, j = stops[c]
        assert c * period + accelerate < t[i] < (c + 1) * period
        # Stopped after the brake was applied and until the next cycle's throttle.
        assert t[j - 1] == pytest.approx(min((c + 1) * period, t[-1]), abs=1.5 * step)
    report(f"stop-and-go: accelerate {accelerate:.3f} s, brake {braking:.3f} s, "
          f"top speeds {[round(float(np.max(v[(t >= c * period) & (t < (c + 1) * period)])), 3) for c in range(cycles)]}, "
          f"stops at {[round(float(t[i]), 2) for i, _ in stops]}")
