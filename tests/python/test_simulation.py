"""Simulating the FMU with fmpy as a user would: the DefaultExperiment, start
values for parameters and initial states, the tyre model switch. Expected
values come from reference_model.py (docs/model.md's equations integrated by
scipy at rtol 1e-12), never from the FMU's own output. Every test runs on
both archives, FMI 2.0 and FMI 3.0."""

import numpy as np
import pytest

import fmpy

import reference_model as ref

# The FMU integrates at rtol 1e-6 by default, with atol = rtol * nominal
# (10 m/s for v). Over the DefaultExperiment's 10 s (about 600 communication
# steps of 16 ms) its global error in v stays far below 1e-3 m/s; 1e-3 m/s is
# still 0.01 % of the speed, so a wrong force of more than ~1 N would show.
V_TOL_DEFAULT_RTOL = 1e-3  # m/s


def test_default_simulation_coasts_in_third_gear_from_20_to_about_12_m_s(archive, params, default_state):
    result = fmpy.simulate_fmu(archive.path)  # every setting from the model description

    t, v = result["time"], result["v"]
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(10.0, abs=1e-9)
    assert v[0] == 20.0
    # Straight-line coasting in third gear, phi = 0: v' = (F_lr - F_Ax + F_lf)/m
    # with engine drag f3, rolling resistance and air drag (reference_model).
    expected = ref.integrate(default_state, [], 10.0, params, ref.PACEJKA)["v"][-1]
    assert 11.0 < expected < 13.0  # "about 12 m/s", docs/fmu.md
    assert v[-1] == pytest.approx(expected, abs=V_TOL_DEFAULT_RTOL)
    # Coasting never leaves the regime of Gerdts's equations.
    assert np.all(v > params["v_blend"])
    assert np.all(result["w_mot"] > params["w_idle"])
    assert np.all(np.diff(v) < 0)


def test_states_parameters_and_tyre_model_can_be_set_by_name(archive):
    # tyreModel: an Integer in FMI 2.0, an Enumeration (set as Int64) in FMI 3.0.
    result = fmpy.simulate_fmu(archive.path, start_values={"v": 20, "tyreModel": 1, "m": 1500},
                               stop_time=1.0, output=["v", "m", "tyreModel"])
    assert result["time"][-1] == pytest.approx(1.0)
    assert result["v"][0] == 20.0
    assert result["m"][0] == 1500.0
    assert result["tyreModel"][0] == 1


def test_heavier_car_coasts_as_hand_computation_predicts(simulate_archive, params, default_state):
    heavy = dict(params, m=1500.0)
    result = simulate_archive({"m": 1500.0}, stop_time=10.0, step=0.01)

    # At t = 0: a_x = (F_lr - F_Ax + F_lf)/m, where the engine and air drag
    # do not scale with m but rolling resistance does.
    a0_heavy = ref.outputs(default_state, ref.DEFAULT_INPUTS, heavy, ref.PACEJKA)["a_x"]
    a0_default = ref.outputs(default_state, ref.DEFAULT_INPUTS, params, ref.PACEJKA)["a_x"]
    assert a0_heavy > a0_default  # a heavier car loses speed more slowly
    assert result["a_x"][0] == pytest.approx(a0_heavy, rel=1e-9)

    expected = ref.integrate(default_state, [], 10.0, heavy, ref.PACEJKA)["v"][-1]
    default = ref.integrate(default_state, [], 10.0, params, ref.PACEJKA)["v"][-1]
    assert expected - default > 0.5  # m/s: an effect far above the tolerance
    assert result["v"][-1] == pytest.approx(expected, abs=V_TOL_DEFAULT_RTOL)


def test_initial_states_can_be_set_by_name(simulate_archive):
    start = {"x": 3.0, "y": -4.0, "v": 17.0, "beta": 0.01, "psi": 2.5, "w_z": -0.05}
    result = simulate_archive(start, stop_time=0.1, step=0.01)
    for name, value in start.items():
        assert result[name][0] == value, name


def test_every_parameter_can_be_set_before_initialisation(archive, simulate_archive, params):
    failures = []
    for var in archive.model_description.modelVariables:
        if var.causality != "parameter":
            continue
        if var.name == "tyreModel":
            value = 1  # the other code: AT
        else:
            value = params[var.name] * 1.01  # admissible: inside every min/max
        try:
            result = simulate_archive({var.name: value}, stop_time=0.02, step=0.01,
                              output=[var.name, "v"])
        except Exception as error:  # collect all, report together
            failures.append(f"{var.name} = {value}: {error}")
            continue
        if result[var.name][-1] != pytest.approx(value, rel=1e-15):
            failures.append(f"{var.name}: set {value}, read back {result[var.name][-1]}")
        if not np.all(np.isfinite(result["v"])):
            failures.append(f"{var.name} = {value}: v = {result['v']}")
    assert failures == []


@pytest.fixture(scope="module")
def cornering_runs(simulate_archive):
    """AT and Pacejka, the same steering step (0.04 rad, large for 20 m/s)."""
    schedule = [(0.0, {"delta": 0.04, "phi": 0.2})]
    runs = {}
    for tyre in (ref.AT, ref.PACEJKA):
        runs[tyre] = simulate_archive({"tyreModel": tyre}, schedule, stop_time=3.0,
                              step=0.01, rtol=1e-8)
    return schedule, runs


def test_tyre_models_differ_in_cornering_at_large_steer(cornering_runs, params, default_state):
    # Both laws have the same slope at alpha = 0 but the arctangent saturates
    # earlier: at delta = 0.04 rad from 20 m/s the slip angles reach
    # 0.05..0.08 rad, where the two lateral forces differ by tens of per cent
    # (reference: w_z(3 s) = 0.167 rad/s with AT, 0.257 rad/s with Pacejka).
    schedule, runs = cornering_runs
    expected = {tyre: ref.integrate(default_state, schedule, 3.0, params, tyre)
                for tyre in runs}
    difference = abs(expected[ref.AT]["w_z"][-1] - expected[ref.PACEJKA]["w_z"][-1])
    assert difference > 0.02  # rad/s
    for tyre, result in runs.items():
        got = result["w_z"][-1]
        assert got == pytest.approx(expected[tyre]["w_z"][-1], abs=difference / 100), \
            f"tyreModel {tyre}"


def test_fmpy_command_line_simulates_to_the_default_stop_time(archive, tmp_path):
    """`fmpy simulate SingleTrack.fmu` with default settings, as a user types it."""
    import subprocess
    import sys

    output = tmp_path / "result.csv"
    completed = subprocess.run(
        [sys.executable, "-m", "fmpy.cli", "simulate", archive.path, "--output-file", str(output)],
        capture_output=True, text=True, timeout=120,
    )
    assert completed.returncode == 0, completed.stderr
    rows = np.genfromtxt(output, delimiter=",", names=True)
    assert rows["time"][-1] == pytest.approx(10.0, abs=1e-9)
    api = fmpy.simulate_fmu(archive.path, output=["v"])
    assert rows["v"][-1] == pytest.approx(api["v"][-1], rel=1e-12)
