"""The examples in examples/ run, write their CSV and PNG, and their key
figures agree with what the physics says, computed here independently:

- steady-state circle: understeer and side slip gradients within 10 % of the
  linear bicycle model from docs/model.md's parameters at low lateral
  acceleration; the whole steering and side slip curves against steady
  states solved from reference_model's equations of motion;
- step steer: response times, peaks and steady values against
  reference_model's trajectory for the same input, and the steady yaw rate
  against the linear bicycle model;
- double lane change: the Pacejka car passes the cones, and no car pulls
  more lateral acceleration than its tyre laws can give;
- 0-100 and 100-0 km/h: times and distances against a longitudinal ODE of
  the torque curve solved here, and energy bounds;
- mass variation: the steady yaw rate against the linear bicycle model, mass
  by mass.
"""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

import reference_model as ref
from fmu_helpers import report

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))

import acceleration_braking  # noqa: E402
import double_lane_change  # noqa: E402
import mass_variation  # noqa: E402
import singletrack as st  # noqa: E402
import steady_state_circle  # noqa: E402
import step_steer  # noqa: E402

G_PER = math.degrees(1) * 9.81  # rad/(m/s2) -> deg/g


def linear_understeer(p, tyre=ref.PACEJKA):
    """K = m/L (l_r/c_f - l_f/c_r), written out again from docs/model.md's stiffnesses."""
    c_f, c_r = ref.cornering_stiffness("f", p, tyre), ref.cornering_stiffness("r", p, tyre)
    L = p["l_f"] + p["l_r"]
    return p["m"] / L * (p["l_r"] / c_f - p["l_f"] / c_r)


# --- Every script runs from the command line ------------------------------------

@pytest.mark.parametrize("script", ["steady_state_circle", "step_steer", "double_lane_change",
                                    "acceleration_braking", "mass_variation"])
def test_example_script_writes_its_csv_and_png(script, fmu_path, tmp_path):
    done = subprocess.run([sys.executable, str(EXAMPLES / f"{script}.py"), "--fmu", fmu_path,
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "wrote" in done.stdout, done.stdout
    csv = (tmp_path / f"{script}.csv").read_text().splitlines()
    assert len(csv) > 100 and "time [s]" in csv[0]
    assert (tmp_path / f"{script}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- Steady-state circular driving -------------------------------------------------

@pytest.fixture(scope="module")
def circle_runs(fmu_path):
    return {tyre: steady_state_circle.drive(fmu_path, tyre) for tyre in (ref.PACEJKA, ref.AT)}


def test_understeer_gradient_is_the_linear_bicycle_models_at_low_lateral_acceleration(
        circle_runs, params):
    figures = steady_state_circle.key_figures(circle_runs[ref.PACEJKA], params)
    expected = linear_understeer(params) * G_PER
    got = figures["understeer gradient [deg/g]"]
    report(f"examples: understeer gradient expected {expected:.4f} deg/g (linear bicycle model), "
           f"got {got:.4f} deg/g ({100 * (got / expected - 1):+.1f} %)")
    assert got == pytest.approx(expected, rel=0.10)
    slip = params["m"] * params["l_f"] / (ref.cornering_stiffness("r", params, ref.PACEJKA)
                                          * (params["l_f"] + params["l_r"])) * G_PER
    assert figures["side slip gradient [deg/g]"] == pytest.approx(slip, rel=0.10)
    radius = steady_state_circle.RADIUS
    L = params["l_f"] + params["l_r"]
    assert figures["steering angle at a_y = 0 [deg]"] == pytest.approx(math.degrees(L / radius), rel=0.02)
    assert figures["side slip at a_y = 0 [deg]"] == pytest.approx(
        math.degrees(-params["l_r"] / radius), rel=0.05)
    assert figures["max radius error [m] (a_y <= 2 m/s2)"] < 0.1


def steady_cornering(p, tyre, v, radius):
    """(delta, beta, a_y) of steady cornering at speed v on a circle, solved
    from reference_model's equations of motion I: v' = beta' = w_z' = 0 with
    w_z = v/R, for delta, beta and the pedal (fourth gear)."""
    u = dict(ref.DEFAULT_INPUTS, gear=4)
    w_z = v / radius

    def residual(unknowns):
        delta, beta, phi = unknowns
        rates = ref.rhs_eom1([0, 0, v, beta, 0, w_z], {**u, "delta": delta, "phi": phi}, p, tyre)
        return [rates[2], rates[3] * 10, rates[5]]

    L = p["l_f"] + p["l_r"]
    delta, beta, phi = fsolve(residual, [L / radius, -p["l_r"] / radius, 0.2], xtol=1e-12)
    assert np.abs(residual([delta, beta, phi])).max() < 1e-8
    a_y = ref.outputs({"v": v, "beta": beta, "w_z": w_z}, {**u, "delta": delta, "phi": phi},
                      p, tyre)["a_y"]
    return delta, beta, a_y


@pytest.mark.parametrize("tyre", [ref.PACEJKA, ref.AT], ids=["Pacejka", "AT"])
def test_steering_and_side_slip_over_lateral_acceleration_are_steady_states(
        circle_runs, params, tyre):
    # The speed rises slowly (0.1 m/s2), so the recorded curve is quasi-steady:
    # at each speed it is the steady state of the equations of motion.
    run = circle_runs[tyre]
    worst = 0.0
    for v in (8.0, 12.0, 16.0, 18.0) + ((22.0, 24.0) if tyre == ref.PACEJKA else ()):
        delta, beta, a_y = steady_cornering(params, tyre, v, steady_state_circle.RADIUS)
        got_delta = np.interp(v, run["v"], run["delta"])
        got_beta = np.interp(v, run["v"], run["beta"])
        got_a_y = np.interp(v, run["v"], run["a_y"])
        assert got_a_y == pytest.approx(a_y, rel=0.01), f"a_y at {v} m/s"
        assert got_delta == pytest.approx(delta, rel=0.01), f"delta at {v} m/s"
        assert got_beta == pytest.approx(beta, abs=math.radians(0.05)), f"beta at {v} m/s"
        worst = max(worst, abs(got_delta / delta - 1))
    report(f"examples: circle, {'Pacejka' if tyre == ref.PACEJKA else 'AT'} tyres: steering angle "
           f"vs steady states of the equations of motion, worst {100 * worst:.2f} % (limit 1 %)")


# --- Step steer -------------------------------------------------------------------

@pytest.fixture(scope="module")
def step_run(fmu_path):
    return step_steer.run(fmu_path)


def test_step_steer_figures_are_those_of_the_equations_of_motion(step_run, params):
    out = step_run
    schedule = step_steer.schedule(out["delta_in"], out["phi_in"])
    expected = ref.integrate({"v": step_steer.SPEED}, schedule, step_steer.STOP, params,
                             ref.PACEJKA, t_eval=out["time"], rtol=1e-10, atol=1e-10)
    expected["delta"] = np.array([ref.schedule_inputs(schedule, t - 1e-12)["delta"]
                                  for t in out["time"]])
    expected["delta"][0] = 0.0
    expected["a_y"] = np.array([
        ref.outputs({n: expected[n][k] for n in ("v", "beta", "w_z")},
                    ref.schedule_inputs(schedule, out["time"][k] + 1e-12), params, ref.PACEJKA)["a_y"]
        for k in range(len(out["time"]))])
    expected.update(delta_in=out["delta_in"])
    got, want = step_steer.key_figures(out), step_steer.key_figures(expected)
    for signal in ("w_z", "a_y"):
        for name in ("response time", "peak response time"):
            assert got[signal][name] == pytest.approx(want[signal][name], abs=2e-3), (signal, name)
        for name in ("steady", "peak", "overshoot"):
            assert got[signal][name] == pytest.approx(want[signal][name], rel=1e-3), (signal, name)
    report(f"examples: step steer yaw rate response time expected {want['w_z']['response time']:.4f} s, "
           f"got {got['w_z']['response time']:.4f} s; peak response time expected "
           f"{want['w_z']['peak response time']:.4f} s, got {got['w_z']['peak response time']:.4f} s; "
           f"overshoot expected {100 * want['w_z']['overshoot']:.2f} %, "
           f"got {100 * got['w_z']['overshoot']:.2f} %")


def test_step_steer_steady_yaw_rate_is_near_the_linear_bicycle_models(step_run, params):
    figures = step_steer.key_figures(step_run)
    v = float(step_run["v"][-1])
    L = params["l_f"] + params["l_r"]
    linear = step_run["delta_in"] * v / (L + linear_understeer(params) * v * v)
    # 4 m/s2 is past the tyres' linear range by a few per cent of side force.
    assert figures["w_z"]["steady"] == pytest.approx(linear, rel=0.05)
    assert figures["a_y"]["steady"] == pytest.approx(v * figures["w_z"]["steady"], rel=0.01)
    assert 0.0 < figures["w_z"]["overshoot"] < 0.3
    assert figures["w_z"]["response time"] < figures["w_z"]["peak response time"]


# --- Double lane change ------------------------------------------------------------

@pytest.mark.parametrize("tyre", [ref.PACEJKA, ref.AT], ids=["Pacejka", "AT"])
def test_double_lane_change_stays_within_what_the_tyres_give(fmu_path, params, tyre):
    figures = double_lane_change.key_figures(double_lane_change.drive(fmu_path, tyre))
    if tyre == ref.PACEJKA:
        peaks = params["D_f"] + params["D_r"]
    else:
        peaks = (params["cAT1_f"] + params["cAT1_r"]) * math.pi / 2
    # Side forces at their peaks on both axles, plus the front's rolling
    # resistance turned sideways by at most 0.1 rad of steering.
    bound = (peaks + 0.1 * 0.02 * params["m"] * params["g"]) / params["m"]
    got = figures["peak lateral acceleration [m/s2]"]
    report(f"examples: lane change, {'Pacejka' if tyre == ref.PACEJKA else 'AT'}: peak a_y {got:.3f} m/s2 "
           f"<= tyre bound {bound:.3f} m/s2, cones hit {figures['cones hit']}")
    assert got <= bound
    if tyre == ref.PACEJKA:
        assert figures["cones hit"] == 0
        assert figures["largest distance from the centre line [m]"] < 0.4


# --- Acceleration and braking -------------------------------------------------------

def expected_acceleration(p, shift_at, target):
    """0 to `target`: solve v' in each gear until the engine reaches shift_at."""
    t, x, v, gear = 0.0, 0.0, 0.0, 1
    while True:
        def reached_target(_, z):
            return z[1] - target
        reached_target.terminal = True

        def shift(_, z, gear=gear):
            return z[1] * p[f"i_g{gear}"] * p["i_t"] / p["R"] - shift_at
        shift.terminal = True
        sol = solve_ivp(lambda _, z: [z[1], ref.straight_line_rate(z[1], 1.0, 0.0, gear, p)],
                        (t, t + 60), [x, v], events=[reached_target, shift], rtol=1e-10, atol=1e-10)
        t, (x, v) = sol.t[-1], sol.y[:, -1]
        if sol.t_events[0].size:
            return t, x, gear
        gear += 1


def expected_braking(p, v0, F_B, gear):
    def stopped(_, z):
        return z[1]
    stopped.terminal = True
    sol = solve_ivp(lambda _, z: [z[1], ref.straight_line_rate(z[1], 0.0, F_B, gear, p)],
                    (0, 60), [0.0, v0], events=stopped, rtol=1e-10, atol=1e-10)
    return sol.t[-1], sol.y[0, -1]


def test_0_to_100_and_100_to_0_follow_from_the_torque_curve(fmu_path, params):
    up = acceleration_braking.accelerate(fmu_path)
    t_100 = st.crossing_time(up["time"], up["v"], acceleration_braking.TARGET)
    gear = int(up["gear"][np.searchsorted(up["time"], t_100)])
    down = acceleration_braking.brake(fmu_path, gear)
    got = acceleration_braking.key_figures(up, down)
    target = 100 / 3.6
    t_exp, x_exp, gear_exp = expected_acceleration(params, acceleration_braking.SHIFT_AT, target)
    # The script shifts at the first 0.01 s sample past 6000 rpm.
    assert got["0-100 km/h time [s]"] == pytest.approx(t_exp, abs=0.02)
    assert got["0-100 km/h distance [m]"] == pytest.approx(x_exp, rel=0.01)
    assert got["gear at 100 km/h"] == gear_exp
    # Energy bound: no faster than the engine's peak power (found on a grid
    # of the full-load curve) delivered from the start.
    w = np.linspace(100.0, 800.0, 7001)
    p_max = float(np.max(w * (-37.8 + 1.54 * w - 0.0019 * w * w)))
    assert got["0-100 km/h time [s]"] > params["m"] * target**2 / (2 * p_max)
    F_B = params["m"] * params["g"]
    t_stop, x_stop = expected_braking(params, target, F_B, gear)
    assert got["100-0 km/h time [s]"] == pytest.approx(t_stop, rel=1e-3)
    assert got["100-0 km/h distance [m]"] == pytest.approx(x_stop, rel=1e-3)
    # Rolling resistance and drag add to the brakes: shorter than v0^2/(2 F_B/m).
    assert got["100-0 km/h distance [m]"] < target**2 / (2 * F_B / params["m"])
    report(f"examples: 0-100 km/h expected {t_exp:.3f} s / {x_exp:.2f} m (torque curve ODE; "
           f"power bound > {params['m'] * target**2 / (2 * p_max):.2f} s), got "
           f"{got['0-100 km/h time [s]']:.3f} s / {got['0-100 km/h distance [m]']:.2f} m; "
           f"100-0 expected {t_stop:.3f} s / {x_stop:.2f} m, got {got['100-0 km/h time [s]']:.3f} s / "
           f"{got['100-0 km/h distance [m]']:.2f} m")


# --- Mass variation ------------------------------------------------------------------

def test_heavier_cars_turn_less_as_the_linear_bicycle_model_says(fmu_path, params):
    runs = mass_variation.run(fmu_path, masses=(1000.0, 1400.0, 1800.0))
    steady = []
    for m, out in runs.items():
        figures = step_steer.key_figures(out)
        v = float(out["v"][-1])
        pm = {**params, "m": m}
        linear = out["delta_in"] * v / (pm["l_f"] + pm["l_r"] + linear_understeer(pm) * v * v)
        assert figures["w_z"]["steady"] == pytest.approx(linear, rel=0.06), m
        steady.append(figures["w_z"]["steady"])
    assert steady[0] > steady[1] > steady[2]
    report(f"examples: mass variation, steady yaw rate 1000/1400/1800 kg "
           + " / ".join(f"{math.degrees(w):.3f}" for w in steady) + " deg/s")
