"""The physics of docs/model.md, checked against an independent implementation
(reference_model.py): outputs at every communication point including t = 0,
the coasting deceleration, the linear bicycle model's yaw rate, left/right
symmetry, whole trajectories and independence of the communication step."""

import math

import numpy as np
import pytest

import reference_model as ref
from fmu_helpers import get_reals

TYRES = pytest.mark.parametrize("tyre", [ref.AT, ref.PACEJKA], ids=["AT", "Pacejka"])

# Computed outputs are pure formulas of state, inputs and parameters: the FMU
# and the reference evaluate the same expressions, possibly in another order,
# so they agree to a few ulps times the cancellation in sums like
# F_lr - F_Ax + F_lf (terms of ~1e3 N): 1e-9 relative, plus 1e-9 SI units
# absolute for outputs that happen to be near zero.
FORMULA_RTOL = 1e-9
FORMULA_ATOL = 1e-9

#: A state and inputs with nothing zero and nothing symmetric.
NONTRIVIAL_STATE = {"x": 1.0, "y": 2.0, "v": 25.0, "beta": 0.02, "psi": 0.4, "w_z": 0.1}
NONTRIVIAL_INPUTS = {"delta": 0.05, "F_B": 500.0, "phi": 0.4, "v_wind": 3.0, "gear": 4}


def nominal(variables, name):
    return float(variables[name].nominal) if variables[name].nominal else 1.0


def assert_outputs_match(got: dict, expected: dict, label=""):
    mismatches = {
        name: (got[name], expected[name])
        for name in expected
        if not math.isclose(got[name], expected[name], rel_tol=FORMULA_RTOL, abs_tol=FORMULA_ATOL)
    }
    assert not mismatches, f"{label} (got, expected): {mismatches}"


# --- Outputs -------------------------------------------------------------------

@TYRES
def test_outputs_at_start_equal_hand_computation(open_instance, variables, params, tyre):
    start = {**NONTRIVIAL_STATE, **NONTRIVIAL_INPUTS, "tyreModel": tyre}
    with open_instance(start) as fmu:
        got = get_reals(fmu, variables, ref.OUTPUT_NAMES + ref.STATE_NAMES)
    expected = ref.outputs(NONTRIVIAL_STATE, NONTRIVIAL_INPUTS, params, tyre)
    assert got["w_mot"] > params["w_idle"]  # Gerdts's law, no clutch slip
    assert_outputs_match(got, expected, f"tyreModel {tyre} at t = 0")
    assert_outputs_match(got, NONTRIVIAL_STATE, "states at t = 0")


def test_engine_torque_is_evaluated_at_idle_speed_below_it(open_instance, variables, params):
    # docs/model.md, low speed point 3: at 2 m/s in fifth gear the wheels would turn
    # the engine at 2*0.805*3.91/0.302 = 20.8 rad/s < w_idle = 83.8 rad/s; the
    # clutch slips and the torque is that at w_idle (the w_mot output too).
    state = {"v": 2.0}
    inputs = dict(ref.DEFAULT_INPUTS, phi=0.5, gear=5)
    raw = state["v"] * params["i_g5"] * params["i_t"] / params["R"]
    assert raw < params["w_idle"]
    with open_instance({**state, **inputs}) as fmu:
        got = get_reals(fmu, variables, ["w_mot", "M_mot", "F_lr"])
    expected = ref.outputs({"v": 2.0, "beta": 0.0, "w_z": 0.0}, inputs, params, ref.PACEJKA)
    assert expected["w_mot"] == params["w_idle"]
    assert_outputs_match(got, {k: expected[k] for k in got}, "clutch slip at 2 m/s")


@TYRES
def test_outputs_at_every_communication_point_follow_from_state_and_inputs(simulate, params, tyre):
    # Constant inputs (set as start values), a state that evolves: at every
    # recorded point, including t = 0, the outputs are docs/model.md's functions of
    # the recorded state and the inputs.
    start = {**NONTRIVIAL_STATE, **NONTRIVIAL_INPUTS, "tyreModel": tyre}
    result = simulate(start, stop_time=3.0, step=0.05)
    assert result["time"][0] == 0.0 and len(result["time"]) == 61
    for k, t in enumerate(result["time"]):
        state = {n: result[n][k] for n in ref.STATE_NAMES}
        got = {n: result[n][k] for n in ref.OUTPUT_NAMES}
        expected = ref.outputs(state, NONTRIVIAL_INPUTS, params, tyre)
        assert_outputs_match(got, expected, f"tyreModel {tyre} at t = {t}")


def test_output_reflects_input_set_in_step_mode(open_instance, variables, params):
    # docs/fmu.md: direct feedthrough; after fmi2SetReal(delta) the outputs are
    # those of the new input, before any fmi2DoStep.
    with open_instance({"v": 20.0, "w_z": 0.05}) as fmu:
        fmu.doStep(0.0, 0.01)
        state = get_reals(fmu, variables, ref.STATE_NAMES)
        fmu.setReal([variables["delta"].valueReference], [0.03])
        got = get_reals(fmu, variables, ref.OUTPUT_NAMES)
    expected = ref.outputs(state, dict(ref.DEFAULT_INPUTS, delta=0.03), params, ref.PACEJKA)
    assert_outputs_match(got, expected, "after setting delta")


# --- Straight coasting --------------------------------------------------------

def coasting_deceleration_by_hand(p, v=20.0, gear=3):
    """v' at beta = delta = 0, phi = 0: (F_lr - F_Ax + F_lf)/m, written out."""
    w_mot = v * p[f"i_g{gear}"] * p["i_t"] / p["R"]
    engine_drag_torque = -34.9 - 0.04775 * w_mot  # f3, since f1(0) = 0
    F_engine = p[f"i_g{gear}"] * p["i_t"] * engine_drag_torque / p["R"]
    V = 3.6 * v
    f_R = p["f_R0"] + p["f_R1"] * V / 100 + p["f_R4"] * (V / 100) ** 4
    F_rolling = f_R * p["m"] * p["g"]  # F_zf + F_zr = m g
    F_air = 0.5 * p["c_w"] * p["rho"] * p["A"] * v**2
    return (F_engine - F_rolling - F_air) / p["m"]


def test_straight_coasting_deceleration_at_start_is_engine_rolling_and_air_drag(open_instance, variables, params):
    expected = coasting_deceleration_by_hand(params)  # -0.9038 m/s2
    h = 1e-4
    with open_instance({}, rtol=1e-10) as fmu:
        start = get_reals(fmu, variables, ["a_x", "v"])
        fmu.doStep(0.0, h)
        v_h = get_reals(fmu, variables, ["v"])["v"]
    # a_x is v' when beta = delta = 0: a formula, to rounding.
    assert start["a_x"] == pytest.approx(expected, rel=FORMULA_RTOL)
    # (v(h) - v(0))/h = v'(0) + h/2 v''(0) + O(h^2); here v'' = (dv'/dv) v'
    # ~ (-0.02 1/s)(-0.9 m/s2) ~ 0.02 m/s3, so the difference quotient is off
    # by ~1e-6 m/s2; rounding of v ~ 20 m/s adds 20*2e-16/h ~ 4e-11. The
    # integrator at rtol 1e-10 adds nothing visible. Tolerance: 1e-5 m/s2.
    assert (v_h - start["v"]) / h == pytest.approx(expected, abs=1e-5)


# --- Linear bicycle model -----------------------------------------------------

def throttle_holding_speed(p, v, gear):
    """phi at which F_lr balances air drag and rolling resistance at speed v
    on a straight line: f1(phi) f2 + (1 - f1) f3 = M_needed."""
    w = v * p[f"i_g{gear}"] * p["i_t"] / p["R"]
    f2 = -37.8 + 1.54 * w - 0.0019 * w**2
    f3 = -34.9 - 0.04775 * w
    resistance = 0.5 * p["c_w"] * p["rho"] * p["A"] * v**2 + ref.rolling_resistance_coefficient(v, p) * p["m"] * p["g"]
    M_needed = resistance * p["R"] / (p[f"i_g{gear}"] * p["i_t"])
    f1 = (M_needed - f3) / (f2 - f3)
    return -math.log(1.0 - f1) / 3.0


@TYRES
def test_small_steady_steer_yaw_rate_approaches_linear_bicycle_model(simulate, params, tyre):
    v0, delta, gear = 20.0, 0.005, 3
    phi = throttle_holding_speed(params, v0, gear)  # ~0.076
    result = simulate({"v": v0, "tyreModel": tyre},
                      [(0.0, {"delta": delta, "phi": phi, "gear": gear})],
                      stop_time=4.0, step=0.05)
    L = params["l_f"] + params["l_r"]
    C_f = ref.cornering_stiffness("f", params, tyre)
    C_r = ref.cornering_stiffness("r", params, tyre)
    K = params["m"] / L * (params["l_r"] / C_f - params["l_f"] / C_r)  # understeer, s2/m
    v = result["v"][-1]  # the instantaneous speed: the car holds it only roughly
    expected = v * delta / (L + K * v**2)
    # The yaw transient has decayed after 4 s (time constant well below 1 s).
    # The linear model neglects the tyres' curvature: at these slip angles
    # (~3e-3 rad) it overestimates w_z by 0.15 % (Pacejka) and 0.7 % (AT,
    # whose arctangent bends earlier), figures from docs/model.md's full equations
    # in reference_model (measured on the FMU: 0.148 % and 0.706 %). Bound:
    # below the linear model, by at most twice those figures.
    overestimate = {ref.PACEJKA: 0.0015, ref.AT: 0.007}[tyre]
    assert expected * (1.0 - 2.0 * overestimate) <= result["w_z"][-1] < expected
    assert abs(v - v0) < 0.1  # the throttle did hold the speed


# --- Symmetry -----------------------------------------------------------------

def test_left_and_right_steering_give_mirrored_trajectories(simulate, variables):
    left = [(0.0, {"phi": 0.3}), (0.5, {"delta": 0.05}), (2.0, {"delta": -0.03}),
            (3.0, {"delta": 0.0, "F_B": 1000.0}), (3.5, {"delta": 0.02, "F_B": 0.0})]
    right = [(t, {k: (-u if k == "delta" else u) for k, u in changes.items()})
             for t, changes in left]
    a = simulate({"v": 20.0}, left, stop_time=5.0, step=0.01)
    b = simulate({"v": 20.0}, right, stop_time=5.0, step=0.01)
    assert np.max(np.abs(a["y"])) > 1.0  # the car did turn
    # The equations are odd in (delta, y, psi, beta, w_z, alpha, F_s, a_y)
    # and even in the rest; with odd sin/atan the two runs are mirror images
    # to rounding. 1e-9 of each variable's scale.
    for name, sign in [("x", 1), ("v", 1), ("a_x", 1), ("y", -1), ("psi", -1),
                       ("beta", -1), ("w_z", -1), ("a_y", -1), ("F_sf", -1),
                       ("alpha_f", -1), ("delta_w", -1)]:
        scale = max(np.max(np.abs(a[name])), 1e-3)
        np.testing.assert_allclose(b[name], sign * a[name], rtol=0, atol=1e-9 * scale,
                                   err_msg=name)


# --- Whole trajectories -------------------------------------------------------

#: Steering, throttle, brake, a gear change and side wind, all on a 0.1 s grid.
MANEUVER = [
    (0.0, {"phi": 0.5, "gear": 3}),
    (1.0, {"delta": 0.03}),
    (2.5, {"delta": -0.02, "F_B": 800.0, "phi": 0.0}),
    (3.5, {"delta": 0.0, "F_B": 0.0, "phi": 0.3, "gear": 4, "v_wind": 5.0}),
    (4.2, {"delta": 0.01}),
]
MANEUVER_START = {"v": 22.0}


@TYRES
def test_trajectory_matches_independent_integration_of_equations_of_motion_I(
        simulate, params, variables, tyre):
    result = simulate({**MANEUVER_START, "tyreModel": tyre}, MANEUVER,
                      stop_time=5.0, step=0.01, rtol=1e-8)
    expected = ref.integrate(MANEUVER_START, MANEUVER, 5.0, params, tyre,
                             t_eval=result["time"])
    # The FMU's error per step is at most 1e-8 * max(|y|, nominal); over 500
    # communication steps and a few internal steps each the global error
    # stays well below 1e-5 of that scale (the reference's, at 1e-12, is nil).
    for name in ref.STATE_NAMES:
        scale = np.maximum(np.abs(expected[name]), nominal(variables, name))
        error = np.max(np.abs(result[name] - expected[name]) / scale)
        assert error < 1e-5, f"{name}: max relative error {error:.2e}"


def test_1ms_and_100ms_communication_steps_give_the_same_state_at_5s(simulate, variables):
    rtol = 1e-8
    fine = simulate(MANEUVER_START, MANEUVER, stop_time=5.0, step=0.001, rtol=rtol)
    coarse = simulate(MANEUVER_START, MANEUVER, stop_time=5.0, step=0.1, rtol=rtol)
    assert fine["time"][-1] == pytest.approx(5.0) and coarse["time"][-1] == pytest.approx(5.0)
    assert len(fine["time"]) == 5001 and len(coarse["time"]) == 51
    # Each run's error per internal step is bounded by rtol * max(|y|, nominal);
    # their difference at 5 s, after some hundred steps, by two orders of
    # magnitude more: 1e-6 of the scale.
    for name in ref.STATE_NAMES:
        scale = max(abs(fine[name][-1]), nominal(variables, name))
        difference = abs(fine[name][-1] - coarse[name][-1])
        assert difference <= 100 * rtol * scale, \
            f"{name}: 1 ms {fine[name][-1]!r} vs 100 ms {coarse[name][-1]!r}"
