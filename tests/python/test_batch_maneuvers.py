"""The batch studies' maneuvers (examples/batch_maneuvers.py) and plots
(examples/batch_plots.py), checked against what they stand for, computed
independently:

- the lane change's nominal variant is LaneChange.ssp through the plain
  master loop (in_a_system.run_loop), bit for bit, and its figures are that
  run's by double_lane_change's and in_a_system's rules;
- the step steer's figures are those of reference_model's integration of
  docs/model.md for the same input (the pedal solved here from the torque
  curve), and at a small amplitude its steady yaw rate is the linear
  bicycle model's;
- cog_shift and tyre_peak reach the FMU (read back through the instance)
  and move the steady yaw rate as the linear bicycle model's understeer
  gradient says;
- braking's stopping distance and time are those of docs/model.md's
  longitudinal equation solved with scipy;
- settings a maneuver cannot run are refused with a ValueError that says
  what would be right;
- the plots draw from a small study run through the runner, and their
  statistics (cone-hit counts, the Wilson interval) are the closed forms.
"""

from __future__ import annotations

import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import reference_model as ref

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
sys.path.insert(0, str(EXAMPLES))

import batch_maneuvers as bm  # noqa: E402
import batch_plots  # noqa: E402
import batch_runner as br  # noqa: E402
import double_lane_change as dlc  # noqa: E402
import in_a_system as ias  # noqa: E402

KMH = 1 / 3.6
DRIVER_FMU = pathlib.Path(os.environ.get("SINGLETRACK_DRIVER_FMU",
                                         REPO / "target" / "fmu" / "SingleTrackDriver.fmu"))
SYSTEMS = pathlib.Path(os.environ.get("SINGLETRACK_SYSTEMS", REPO / "target" / "system"))


# --- Instances, as the runner makes them ------------------------------------------------

@pytest.fixture(scope="module")
def driver_unzipdir(tmp_path_factory) -> str:
    if not DRIVER_FMU.is_file():
        pytest.fail(f"the driver FMU is not at {DRIVER_FMU}: build it with `cargo xtask fmu` "
                    "(or point SINGLETRACK_DRIVER_FMU at it)", pytrace=False)
    folder = tmp_path_factory.mktemp("driver")
    import fmpy
    fmpy.extract(str(DRIVER_FMU), unzipdir=str(folder))
    return str(folder)


@pytest.fixture(scope="module")
def units(unzipdir, driver_unzipdir):
    br.reinstall_logger()  # fmpy's one logger may be another test module's by now
    made = {"car": br.Instance("car", unzipdir), "driver": br.Instance("driver", driver_unzipdir)}
    yield made
    for unit in made.values():
        unit.free()


def run(units, maneuver: str, **values):
    """One variant through one maneuver as the runner runs it: the units
    reset, the settings' defaults filled in."""
    m = bm.MANEUVERS[maneuver]
    mine = {role: units[role] for role in m.fmus}
    for unit in mine.values():
        unit.reset()
    ticks = []
    figures, series = m.run(mine, {**m.settings, **values}, ticks.append)
    assert len(ticks) == len(series["time"]) - 1, "tick after every communication step"
    return figures, series


# --- The lane change -------------------------------------------------------------------------

def test_the_nominal_lane_change_is_lane_change_ssp_in_the_plain_master_loop_bit_for_bit(units, params):
    figures, series = run(units, "lane_change")
    system = ias.read_ssp(SYSTEMS / "LaneChange.ssp")
    v = 80 * KMH  # the SSD binds 22.2222 m/s, the maneuver 80 km/h exactly
    loop = ias.run_loop(system, 0.01, 9.0, parameters={"car": {"v": v}, "driver": {"v_ref": v}},
                        record={"car": ("x", "y", "psi", "v", "w_z", "a_y", "beta"),
                                "driver": ("delta",)})
    n = len(series["time"])
    # The run ends once the car is a body length past the last cones.
    assert series["x"][-1] >= 125 + dlc.LENGTH > series["x"][-2]
    assert n < len(loop["time"])
    assert np.array_equal(series["time"], loop["time"][:n])
    for name in ("x", "y", "psi", "v", "w_z", "a_y", "beta"):
        assert np.array_equal(series[name], loop[f"car.{name}"][:n]), name
    assert np.array_equal(series["delta"], loop["driver.delta"][:n])
    assert units["car"].get(("gear",)) == [4]  # 80 km/h: 288 rad/s in fourth, within 200 .. 450

    expected = ias.key_figures("LaneChange", loop, system.bindings["driver"])
    assert figures["cones_hit"] == dlc.cones_hit(ias.as_car_run(loop)) == expected["cones hit"]
    assert figures["max_deviation_m"] == pytest.approx(expected["largest distance [m]"], abs=1e-12)
    assert figures["peak_a_y_mps2"] == expected["peak a_y [m/s2]"]
    on = (loop["car.x"] >= 0) & (loop["car.x"] <= 125)
    assert figures["peak_steering_deg"] == pytest.approx(math.degrees(np.abs(loop["driver.delta"][on]).max()))
    t_exit = np.interp(125.0, loop["car.x"], loop["time"])
    assert figures["exit_speed_kmh"] == pytest.approx(np.interp(t_exit, loop["time"], loop["car.v"]) * 3.6)


def test_a_lane_change_counts_the_cones_of_the_drivers_layout_for_its_width(units):
    """A wider car in lanes laid out for it: the figure is double_lane_change's
    rule for that width on the run's path."""
    figures, series = run(units, "lane_change", **{"driver.w_car": 2.0, "car.tyreModel": 1})
    assert figures["cones_hit"] == dlc.cones_hit(series, width=2.0)
    assert dlc.cones(2.0)[1, 1] - dlc.cones(2.0)[0, 1] == pytest.approx(1.1 * 2.0 + 0.25)


# --- The step steer ----------------------------------------------------------------------------

def cruise_pedal(v, gear, p):
    """The pedal that holds v on the straight: v' = 0 solved for phi."""
    return brentq(lambda phi: ref.straight_line_rate(v, phi, 0.0, gear, p), 0.0, 1.0, xtol=1e-15)


def reference_step_steer(p, speed, amplitude, gear, times, tyre=ref.PACEJKA):
    """reference_model's step steer: the pedal held at the cruise pedal, the
    steering a staircase of 20 steps from 1.0 s to 1.1 s (examples/step_steer.py's
    ramp), sampled like the maneuver's series: at each communication point the
    state and the outputs with the input of the step that ends there."""
    phi = cruise_pedal(speed, gear, p)
    schedule = [(0.0, {"delta": 0.0, "phi": phi, "gear": gear, "F_B": 0.0, "v_wind": 0.0})]
    schedule += [(1.0 + (k - 1) * 0.005, {"delta": amplitude * k / 20}) for k in range(1, 21)]
    out = ref.integrate({"v": speed}, schedule, times[-1], p, tyre, t_eval=times, rtol=1e-10, atol=1e-10)
    out["delta"] = np.array([ref.schedule_inputs(schedule, t - 1e-9)["delta"] if t > 0 else 0.0
                             for t in times])
    # a_y after a step, with that step's input (the next one is set before the next step)
    out["a_y"] = np.array([ref.outputs({n: out[n][k] for n in ("v", "beta", "w_z")},
                                       ref.schedule_inputs(schedule, times[k] - 1e-9), p, tyre)["a_y"]
                           for k in range(len(times))])
    return out


def test_the_step_steers_figures_are_those_of_the_equations_of_motion(units, params):
    figures, series = run(units, "step_steer")
    assert units["car"].get(("gear",)) == [4]
    expected_series = reference_step_steer(params, 80 * KMH, math.radians(2.0), 4, series["time"])
    for name in ("v", "beta", "w_z", "a_y"):
        scale = np.abs(expected_series[name]).max()
        assert np.abs(series[name] - expected_series[name]).max() <= 2e-4 * scale, name
    assert np.array_equal(series["delta"], expected_series["delta"])
    expected = bm.step_steer_figures(expected_series, math.radians(2.0))
    for name in ("yaw_rate_response_s", "yaw_rate_peak_time_s"):
        assert figures[name] == pytest.approx(expected[name], abs=2e-3), name
    for name in ("steady_yaw_rate_degps", "peak_yaw_rate_degps", "yaw_rate_overshoot_pct",
                 "steady_a_y_mps2", "peak_a_y_mps2", "steady_side_slip_deg", "yaw_rate_gain_per_s"):
        assert figures[name] == pytest.approx(expected[name], rel=1e-3), name
    # The steady values are the means over the last second, written out here.
    last = expected_series["time"] >= 5.0 - 1e-9
    assert figures["steady_yaw_rate_degps"] == pytest.approx(
        math.degrees(expected_series["w_z"][last].mean()), rel=1e-3)
    assert figures["yaw_rate_gain_per_s"] == pytest.approx(
        expected_series["w_z"][last].mean() / math.radians(2.0), rel=1e-3)
    assert figures["spun"] == 0


def linear_yaw_rate(p, delta, v, tyre=ref.PACEJKA):
    """docs/model.md's linear bicycle model: w_z = delta v / (L + K v^2)."""
    c_f, c_r = ref.cornering_stiffness("f", p, tyre), ref.cornering_stiffness("r", p, tyre)
    L = p["l_f"] + p["l_r"]
    K = p["m"] / L * (p["l_r"] / c_f - p["l_f"] / c_r)
    return delta * v / (L + K * v * v)


#: (cog_shift [m], tyre_peak): the CoG 0.2 m forwards and 0.1 m backwards,
#: the tyres 10 % weaker and stronger.
SHAPES = [(0.0, 1.0), (-0.2, 1.0), (0.1, 1.0), (0.0, 0.9), (0.0, 1.1)]


@pytest.mark.parametrize("shift, peak", SHAPES, ids=[f"shift{s:+}-peak{p}" for s, p in SHAPES])
def test_cog_shift_and_tyre_peak_reach_the_fmu_and_move_the_understeer_as_the_linear_model_says(
        units, params, shift, peak):
    amplitude = math.radians(0.25)  # below 1 m/s2 at 80 km/h: the tyres' linear range
    figures, series = run(units, "step_steer", amplitude_deg=0.25, cog_shift=shift, tyre_peak=peak)
    got = dict(zip(("l_f", "l_r", "D_f", "D_r", "cAT1_f", "cAT1_r"),
                   units["car"].get(("l_f", "l_r", "D_f", "D_r", "cAT1_f", "cAT1_r"))))
    assert got["l_f"] == params["l_f"] + shift and got["l_r"] == params["l_r"] - shift
    assert got["l_f"] + got["l_r"] == pytest.approx(params["l_f"] + params["l_r"], abs=1e-15)
    for name in ("D_f", "D_r", "cAT1_f", "cAT1_r"):
        assert got[name] == params[name] * peak, name
    shaped = {**params, **got}
    v = float(series["v"][series["time"] >= 5.0].mean())
    linear = linear_yaw_rate(shaped, amplitude, v)
    assert math.radians(figures["steady_yaw_rate_degps"]) == pytest.approx(linear, rel=5e-3)
    # ... and the change's effect is more than three times that tolerance.
    assert abs(linear / linear_yaw_rate(params, amplitude, v) - 1) > 3 * 5e-3 or (shift, peak) == (0.0, 1.0)


def linear_steady_lateral_acceleration(p, delta, v):
    """a_y = v w_z of the linear bicycle model's steady state."""
    return v * linear_yaw_rate(p, delta, v)


def tyre_limit(p):
    """The largest steady lateral acceleration the magic formula carries,
    each axle at its peak D with its static share of the load: min(D_f L/(m l_r), D_r L/(m l_f))."""
    L = p["l_f"] + p["l_r"]
    return min(p["D_f"] * L / (p["m"] * p["l_r"]), p["D_r"] * L / (p["m"] * p["l_f"]))


@pytest.mark.parametrize("speed, amplitude", [(100, 0.5), (100, 5.0), (60, 1.0), (120, 3.0)])
def test_a_step_steer_past_the_tyres_limit_does_not_settle_and_has_no_steady_figures(
        units, params, speed, amplitude):
    figures, series = run(units, "step_steer", speed_kmh=speed, amplitude_deg=amplitude)
    asked = linear_steady_lateral_acceleration(params, math.radians(amplitude), speed * KMH)
    steady = ("steady_yaw_rate_degps", "yaw_rate_overshoot_pct", "yaw_rate_response_s",
              "steady_a_y_mps2", "steady_side_slip_deg", "yaw_rate_gain_per_s")
    if asked > 1.5 * tyre_limit(params):
        assert figures["spun"] == 1
        assert all(math.isnan(figures[name]) for name in steady)
        assert figures["peak_a_y_mps2"] <= tyre_limit(params) * 1.05
    else:
        assert asked < 0.5 * tyre_limit(params)
        assert figures["spun"] == 0 and all(math.isfinite(figures[name]) for name in steady)


def test_a_value_the_fmu_refuses_raises_the_fmus_error_with_its_reason_logged(units):
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException, match="fmi2SetReal"):
        run(units, "braking", **{"car.m": 0.5})  # the model description's least mass is 1 kg
    assert any("m = 0.5 is outside its range" in line for line in units["car"].messages)


# --- Braking -------------------------------------------------------------------------------

def test_braking_stops_where_the_longitudinal_equation_says(units, params):
    figures, series = run(units, "braking")
    assert units["car"].get(("gear", "F_B", "phi")) == [4, 15000.0, 0.0]  # 100 km/h: fourth gear
    v0 = 100 * KMH

    def stopped(_, z):
        return z[1]
    stopped.terminal = True
    sol = solve_ivp(lambda _, z: [z[1], ref.straight_line_rate(z[1], 0.0, 15000.0, 4, params)],
                    (0, 60), [0.0, v0], events=stopped, rtol=1e-11, atol=1e-11)
    t_stop, x_stop = sol.t[-1], sol.y[0, -1]
    assert figures["stopping_time_s"] == pytest.approx(t_stop, rel=1e-3)
    assert figures["stopping_distance_m"] == pytest.approx(x_stop, rel=1e-3)
    assert figures["mean_deceleration_mps2"] == pytest.approx(v0 / t_stop, rel=1e-3)
    # The run ends at the first point below 0.1 m/s.
    assert series["v"][-1] < 0.1 <= series["v"][-2]


# --- Settings a maneuver cannot run ---------------------------------------------------------

@pytest.mark.parametrize("maneuver, values, says", [
    ("lane_change", {"speed_kmh": 0.0}, r"speed_kmh = 0\.0.*positive"),
    ("step_steer", {"speed_kmh": -20.0}, r"speed_kmh = -20\.0.*positive"),
    ("step_steer", {"speed_kmh": 300.0}, r"speed_kmh = 300: no pedal holds it in gear 5"),
    ("step_steer", {"cog_shift": 3.0}, r"cog_shift = 3\.0 m.*past an axle.*\[-1\.18016, 1\.36484\] m"),
    ("lane_change", {"cog_shift": -1.5}, r"cog_shift = -1\.5 m.*past an axle"),
    ("braking", {"tyre_peak": 0.0}, r"tyre_peak = 0\.0.*positive factor"),
    ("step_steer", {"amplitude_deg": 40.0}, r"amplitude_deg = 40.*±28\.65 deg"),
    ("step_steer", {"stop_s": 2.0}, r"stop_s = 2\.0 s.*at least 2\.1 s"),
    ("braking", {"brake_N": 20000.0}, r"brake_N = 20000\.0 N.*at most.*15000 N"),
    ("braking", {"step_s": 0.0}, r"step_s = 0\.0 s.*positive"),
])
def test_a_setting_the_maneuver_cannot_run_is_refused_saying_what_would_be_right(
        units, maneuver, values, says):
    with pytest.raises(ValueError, match=says):
        run(units, maneuver, **values)


# --- The plots, from a small study run through the runner ----------------------------------

def test_wilson_interval_is_the_closed_form_at_zero_and_all_hits():
    z2 = 1.959963984540054 ** 2
    assert batch_plots.wilson_interval(0, 20) == pytest.approx((0.0, z2 / (20 + z2)))
    assert batch_plots.wilson_interval(20, 20) == pytest.approx((20 / (20 + z2), 1.0))
    low, high = batch_plots.wilson_interval(10, 20)  # symmetric about 1/2
    assert low + high == pytest.approx(1.0) and 0.29 < low < 0.3


@pytest.fixture(scope="module")
def small_studies(tmp_path_factory, fmu_path):
    """Both shipped studies at a tiny size, serial through the runner."""
    out = tmp_path_factory.mktemp("studies")
    fmus = {"car": fmu_path, "driver": str(DRIVER_FMU)}
    monte_carlo = br.load_study(EXAMPLES / "studies" / "lane_change_monte_carlo.toml", samples=3,
                                grid_overrides={"speed_kmh": [70, 90]})
    handling = br.load_study(EXAMPLES / "studies" / "handling_map.toml",
                             grid_overrides={"speed_kmh": [60, 100], "amplitude_deg": [1, 5]})
    for study in (monte_carlo, handling):
        br.run_study(study, out / study.name, fmus, serial=True, progress=False)
    return out


def test_the_lane_change_plot_counts_the_runs_cone_hits(small_studies, tmp_path):
    folder = small_studies / "lane_change_monte_carlo"
    table = br.read_runs(folder).to_pydict()
    assert table["status"] == ["ok"] * 6
    runs, failed = batch_plots.read_results(folder)
    rows = batch_plots.cone_statistics(runs)
    for row in rows:
        mine = [c for s, c in zip(table["speed_kmh"], table["cones_hit"]) if s == row["speed"]]
        assert (row["n"], row["hits"]) == (3, sum(c > 0 for c in mine))
        assert row["mean_cones"] == pytest.approx(sum(mine) / 3)
    path = batch_plots.plot(folder, tmp_path / "mc.png")
    assert path.stat().st_size > 20_000 and failed == 0


def test_the_handling_map_plots_from_the_command_line(small_studies, tmp_path):
    folder = small_studies / "handling_map"
    runs, _ = batch_plots.read_results(folder)
    assert len(runs["run"]) == 8  # 2 tyre models x 2 speeds x 2 amplitudes
    speeds, amplitudes, values, unsettled = batch_plots.handling_grid(runs, ref.AT, "steady_a_y_mps2")
    assert list(speeds) == [60, 100] and list(amplitudes) == [1, 5]
    at = {(s, a): (v, spun) for s, a, v, spun, t in zip(runs["speed_kmh"], runs["amplitude_deg"],
                                                       runs["steady_a_y_mps2"], runs["spun"],
                                                       runs["car.tyreModel"]) if t == ref.AT}
    for i, a in enumerate(amplitudes):
        for j, s in enumerate(speeds):
            v, spun = at[(s, a)]
            assert unsettled[i, j] == bool(spun)
            assert (math.isnan(v) and math.isnan(values[i, j])) or values[i, j] == v
    done = subprocess.run([sys.executable, str(EXAMPLES / "batch_plots.py"), str(folder),
                           "--out", str(tmp_path / "map.png")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "map.png").stat().st_size > 20_000
