"""Checks of the test suite's own reference (reference_model.py), which need
no FMU: docs/model.md says integrating equations of motion I and II from the same
initial condition must give the same trajectory."""

import math
import pathlib

import pytest
from scipy.integrate import solve_ivp

import fmpy

import reference_model as ref

INTERFACE = pathlib.Path(__file__).resolve().parents[2] / "modelDescription" / "modelDescription.xml"


@pytest.fixture(scope="module")
def interface_params():
    md = fmpy.read_model_description(str(INTERFACE))
    return {v.name: (int(v.start) if v.type == "Integer" else float(v.start))
            for v in md.modelVariables if v.causality == "parameter"}


@pytest.mark.parametrize("tyre", [ref.AT, ref.PACEJKA], ids=["AT", "Pacejka"])
def test_equations_of_motion_I_and_II_give_the_same_trajectory(interface_params, tyre):
    p = interface_params
    u = {"delta": 0.05, "F_B": 200.0, "phi": 0.4, "v_wind": 3.0, "gear": 4}
    s0 = {"x": 0.0, "y": 0.0, "v": 25.0, "beta": 0.02, "psi": 0.3, "w_z": 0.1}
    one = ref.integrate(s0, [(0.0, u)], 5.0, p, tyre)

    heading = s0["psi"] - s0["beta"]
    z0 = [s0["x"], s0["y"], s0["v"] * math.cos(heading), s0["v"] * math.sin(heading),
          s0["psi"], s0["w_z"]]
    sol = solve_ivp(lambda t, z: ref.rhs_eom2(z, u, p, tyre), (0.0, 5.0), z0,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    x, y, vx, vy, psi, w_z = sol.y[:, -1]
    two = {"x": x, "y": y, "v": math.hypot(vx, vy),
           "beta": psi - math.atan2(vy, vx), "psi": psi, "w_z": w_z}
    for name in ref.STATE_NAMES:
        assert one[name][-1] == pytest.approx(two[name], rel=1e-8, abs=1e-9), name


def test_coasting_reference_reaches_about_12_m_s_after_10_s(interface_params):
    v = ref.integrate({"v": 20.0}, [], 10.0, interface_params, ref.PACEJKA)["v"][-1]
    assert 11.5 < v < 12.5
    # and, as a hand check, a crude explicit Euler loop of v' = (F_lr - F_Ax + F_lf)/m
    p, v_euler, h = interface_params, 20.0, 1e-3
    for _ in range(10_000):
        v_euler += h * ref.outputs({"v": v_euler, "beta": 0.0, "w_z": 0.0},
                                   ref.DEFAULT_INPUTS, p, ref.PACEJKA)["a_x"]
    assert v_euler == pytest.approx(v, abs=1e-3)


# --- The low-speed extension (reference_model.rhs_extended) ---------------------

def test_the_extension_is_the_note_where_the_note_holds(interface_params):
    # Forwards (cos(beta) > 0, both wheels rolling forwards) and at or above
    # v_blend, the extension's general slip angles, signed friction forces and
    # body-frame accelerations are Gerdts's formulas, to rounding.
    p = interface_params
    rng = __import__("numpy").random.default_rng(7)
    for _ in range(200):
        s = [0.0, 0.0, rng.uniform(p["v_blend"], 40.0), rng.normal(0.0, 0.1), 0.3,
             rng.normal(0.0, 0.3)]
        u = {"delta": rng.uniform(-0.5, 0.5), "F_B": rng.uniform(0, 15000),
             "phi": rng.uniform(0, 1), "v_wind": rng.normal(0, 10), "gear": int(rng.integers(1, 6))}
        for tyre in (ref.AT, ref.PACEJKA):
            note = ref.rhs_eom1(s, u, p, tyre)
            extended = ref.rhs_extended(s, u, p, tyre, backwards=False)
            assert extended == pytest.approx(note, rel=1e-12, abs=1e-12)
            note_out = ref.outputs({"v": s[2], "beta": s[3], "w_z": s[5]}, u, p, tyre)
            extended_out = ref.outputs_extended(s, u, p, tyre)
            for name, value in note_out.items():
                assert extended_out[name] == pytest.approx(value, rel=1e-10, abs=1e-10), name


def rhs_eom2_spinning(z, u, p, tyre):
    """Equations of motion II with the forces of a spinning car, the heading
    decided at each evaluation by cos(beta)."""
    x, y, vx, vy, psi, dpsi = z
    v = math.hypot(vx, vy)
    beta = psi - math.atan2(vy, vx)
    f = ref.spinning_forces({"v": v, "beta": beta, "w_z": dpsi}, u, p, tyre,
                            ref.tail_first(beta))
    delta, m = u["delta"], p["m"]
    long = f.F_lr - f.F_Ax + f.F_lf * math.cos(delta) - f.F_sf * math.sin(delta)
    lat = f.F_sr - f.F_Ay + f.F_lf * math.sin(delta) + f.F_sf * math.cos(delta)
    return [vx, vy, (long * math.cos(psi) - lat * math.sin(psi)) / m,
            (long * math.sin(psi) + lat * math.cos(psi)) / m, dpsi,
            (f.F_sf * p["l_f"] * math.cos(delta) - f.F_sr * p["l_r"]
             - f.F_Ay * p["e_SP"] + f.F_lf * p["l_f"] * math.sin(delta)) / p["I_zz"]]


@pytest.mark.parametrize("tyre", [ref.AT, ref.PACEJKA], ids=["AT", "Pacejka"])
def test_a_spin_through_tail_first_is_the_same_in_equations_of_motion_I_and_II(
        interface_params, tyre):
    # The extension's equations of motion I, restarted at each change of
    # heading, against the inertial form, which has no side slip angle to
    # integrate and whose integrator steps through the forces' jumps.
    p = interface_params
    u = {"delta": 0.5, "F_B": 0.0, "phi": 0.0, "v_wind": 2.0, "gear": 3}
    s0 = {"x": 0.0, "y": 0.0, "v": 30.0, "beta": 0.0, "psi": 0.0, "w_z": 2.5}
    one = ref.integrate_extended(s0, [(0.0, u)], 4.0, p, tyre, t_eval=[4.0])
    assert len(one["heading_changes"]) == 2, one["heading_changes"]
    z0 = [0.0, 0.0, s0["v"], 0.0, 0.0, s0["w_z"]]
    sol = solve_ivp(lambda t, z: rhs_eom2_spinning(z, u, p, tyre), (0.0, 4.0), z0,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    x, y, vx, vy, psi, w_z = sol.y[:, -1]
    two = {"x": x, "y": y, "v": math.hypot(vx, vy), "psi": psi, "w_z": w_z,
           "beta": psi - math.atan2(vy, vx)}
    # beta of form II is wrapped: compare it through its sine and cosine.
    for name in ("x", "y", "v", "psi", "w_z"):
        assert one[name][-1] == pytest.approx(two[name], rel=1e-6, abs=1e-6), name
    assert math.sin(one["beta"][-1]) == pytest.approx(math.sin(two["beta"]), abs=1e-6)
    assert math.cos(one["beta"][-1]) == pytest.approx(math.cos(two["beta"]), abs=1e-6)
