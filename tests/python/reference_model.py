"""An independent NumPy implementation of the single track model, written
from `docs/model.md` (sections "Slip angles" to "Equations of motion II") and not
from the FMU's Rust source, so that the tests can compute every expected
value by hand and compare it with what the FMU reports.

Gerdts's equations (`forces`, `rhs_eom1`, `integrate`) cover the regime
in which they hold exactly: `v >= v_blend`, moving forwards. The extension
at the end (`rhs_extended`, `integrate_extended`) adds docs/model.md's
"Beyond the note" for a rolling car, `v > 0`: the blend into the kinematic
model below `v_blend` and a spinning car sliding tail first; the stop itself
is not modelled. The engine torque is evaluated at `max(w_mot, w_idle)` as
docs/model.md's "Beyond the note", rule 3, demands.

Parameters are a plain dict named like docs/model.md (`m`, `l_f`, `c_w`, ...);
`conftest.py` builds it from the model description's start values so that the
hand computations use exactly the FMU's defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

#: The codes of the model description's Integer parameter tyreModel.
AT = 1
PACEJKA = 2

#: Order of the state vector of "equations of motion I".
STATE_NAMES = ("x", "y", "v", "beta", "psi", "w_z")
#: Inputs, all held constant over an interval.
INPUT_NAMES = ("delta", "F_B", "phi", "v_wind", "gear")
#: Outputs besides the states.
OUTPUT_NAMES = (
    "a_x", "a_y", "alpha_f", "alpha_r", "F_sf", "F_sr",
    "F_lf", "F_lr", "w_mot", "M_mot", "delta_w",
)
#: The DefaultExperiment's inputs.
DEFAULT_INPUTS = {"delta": 0.0, "F_B": 0.0, "phi": 0.0, "v_wind": 0.0, "gear": 3}


def gear_ratio(gear: int, p: dict) -> float:
    """i_g(mu): the gear ratio of gear `mu` in {1..5}."""
    return p[f"i_g{int(gear)}"]


# --- Longitudinal tyre forces ------------------------------------------------

def engine_speed(v: float, gear: int, p: dict) -> float:
    """w_mot = max(v * i_g(mu) * i_t / R, w_idle): the speed at which the
    torque is evaluated (docs/model.md, low-speed extension point 3)."""
    return max(v * gear_ratio(gear, p) * p["i_t"] / p["R"], p["w_idle"])


def engine_torque(phi: float, w_mot: float) -> float:
    """M_mot = f1(phi) f2(w) + (1 - f1(phi)) f3(w)."""
    f1 = 1.0 - math.exp(-3.0 * phi)
    f2 = -37.8 + 1.54 * w_mot - 0.0019 * w_mot**2
    f3 = -34.9 - 0.04775 * w_mot
    return f1 * f2 + (1.0 - f1) * f3


def rolling_resistance_coefficient(v: float, p: dict) -> float:
    """f_R(v) = f_R0 + f_R1 (V/100) + f_R4 (V/100)^4 with V = 3.6 v in km/h."""
    q = 3.6 * v / 100.0
    return p["f_R0"] + p["f_R1"] * q + p["f_R4"] * q**4


def axle_loads(p: dict) -> tuple[float, float]:
    """Static axle loads (F_zf, F_zr)."""
    L = p["l_f"] + p["l_r"]
    return p["m"] * p["l_r"] * p["g"] / L, p["m"] * p["l_f"] * p["g"] / L


def straight_line_rate(v: float, phi: float, F_B: float, gear: int, p: dict) -> float:
    """v' on a straight line from the torque curve: (F_lr + F_lf - F_Ax)/m
    (the longitudinal forces; the kinematic blend below v_blend moves a car
    on a straight line by the same forces)."""
    M_wheel = p[f"i_g{gear}"] * p["i_t"] * engine_torque(phi, engine_speed(v, gear, p))
    F_zf, F_zr = axle_loads(p)
    f_R = rolling_resistance_coefficient(v, p)
    F_lr = M_wheel / p["R"] - F_B / 3 - f_R * F_zr
    F_lf = -2 * F_B / 3 - f_R * F_zf
    return (F_lr + F_lf - 0.5 * p["c_w"] * p["rho"] * p["A"] * v * v) / p["m"]


# --- Lateral tyre forces -----------------------------------------------------

def lateral_force_at(alpha: float, B: float, C: float, D: float, E: float) -> float:
    """Magic formula of Pacejka."""
    Ba = B * alpha
    return D * math.sin(C * math.atan(Ba - E * (Ba - math.atan(Ba))))


def lateral_force_pacejka(alpha: float, axle: str, p: dict) -> float:
    return lateral_force_at(alpha, p[f"B_{axle}"], p[f"C_{axle}"], p[f"D_{axle}"], p[f"E_{axle}"])


def lateral_force_at_model(alpha: float, axle: str, p: dict) -> float:
    """AT model: cAT1 * arctan(cAT2 * alpha)."""
    return p[f"cAT1_{axle}"] * math.atan(p[f"cAT2_{axle}"] * alpha)


def lateral_force(alpha: float, axle: str, p: dict, tyre: int) -> float:
    if tyre == AT:
        return lateral_force_at_model(alpha, axle, p)
    if tyre == PACEJKA:
        return lateral_force_pacejka(alpha, axle, p)
    raise ValueError(f"unknown tyre model {tyre}")


def cornering_stiffness(axle: str, p: dict, tyre: int) -> float:
    """Slope of F_s(alpha) at alpha = 0: B*C*D (Pacejka) or cAT1*cAT2 (AT)."""
    if tyre == AT:
        return p[f"cAT1_{axle}"] * p[f"cAT2_{axle}"]
    return p[f"B_{axle}"] * p[f"C_{axle}"] * p[f"D_{axle}"]


# --- Everything an output needs ----------------------------------------------

@dataclass
class Forces:
    alpha_f: float
    alpha_r: float
    F_sf: float
    F_sr: float
    F_lf: float
    F_lr: float
    F_Ax: float
    F_Ay: float
    w_mot: float
    M_mot: float


def forces(state: dict, u: dict, p: dict, tyre: int) -> Forces:
    """All forces of docs/model.md for a state (v, beta, w_z) and inputs u."""
    v, beta, w_z = state["v"], state["beta"], state["w_z"]
    delta, F_B, phi, v_R, gear = u["delta"], u["F_B"], u["phi"], u["v_wind"], u["gear"]

    # Slip angles
    vx = v * math.cos(beta)
    alpha_f = delta - math.atan((p["l_f"] * w_z - v * math.sin(beta)) / vx)
    alpha_r = math.atan((p["l_r"] * w_z + v * math.sin(beta)) / vx)

    # Longitudinal tyre forces
    w_mot = engine_speed(v, gear, p)
    M_mot = engine_torque(phi, w_mot)
    M_wheel = gear_ratio(gear, p) * p["i_t"] * M_mot
    F_zf, F_zr = axle_loads(p)
    f_R = rolling_resistance_coefficient(v, p)
    F_lf = -2.0 / 3.0 * F_B - f_R * F_zf
    F_lr = M_wheel / p["R"] - 1.0 / 3.0 * F_B - f_R * F_zr

    # Lateral tyre forces
    F_sf = lateral_force(alpha_f, "f", p, tyre)
    F_sr = lateral_force(alpha_r, "r", p, tyre)

    # Air resistance
    F_Ax = 0.5 * p["c_w"] * p["rho"] * p["A"] * v**2
    F_Ay = 0.5 * p["c_y"] * p["rho"] * p["A"] * v_R * abs(v_R)

    return Forces(alpha_f, alpha_r, F_sf, F_sr, F_lf, F_lr, F_Ax, F_Ay, w_mot, M_mot)


def outputs(state: dict, u: dict, p: dict, tyre: int) -> dict:
    """The FMU's computed outputs (everything but the states)."""
    f = forces(state, u, p, tyre)
    delta, m = u["delta"], p["m"]
    a_x = (f.F_lr - f.F_Ax + f.F_lf * math.cos(delta) - f.F_sf * math.sin(delta)) / m
    a_y = (f.F_sr - f.F_Ay + f.F_lf * math.sin(delta) + f.F_sf * math.cos(delta)) / m
    return {
        "a_x": a_x, "a_y": a_y,
        "alpha_f": f.alpha_f, "alpha_r": f.alpha_r,
        "F_sf": f.F_sf, "F_sr": f.F_sr, "F_lf": f.F_lf, "F_lr": f.F_lr,
        "w_mot": f.w_mot, "M_mot": f.M_mot,
        "delta_w": p["i_L"] * delta,
    }


# --- Equations of motion I ---------------------------------------------------

def rhs_eom1(state_vec, u: dict, p: dict, tyre: int) -> np.ndarray:
    """x', y', v', beta', psi', w_z' of "equations of motion I"."""
    x, y, v, beta, psi, w_z = state_vec
    f = forces({"v": v, "beta": beta, "w_z": w_z}, u, p, tyre)
    delta, m = u["delta"], p["m"]
    long = f.F_lr - f.F_Ax
    lat = f.F_sr - f.F_Ay
    dv = (long * math.cos(beta) + f.F_lf * math.cos(delta + beta)
          - lat * math.sin(beta) - f.F_sf * math.sin(delta + beta)) / m
    dbeta = w_z - (long * math.sin(beta) + f.F_lf * math.sin(delta + beta)
                   + lat * math.cos(beta) + f.F_sf * math.cos(delta + beta)) / (m * v)
    dw_z = (f.F_sf * p["l_f"] * math.cos(delta) - f.F_sr * p["l_r"]
            - f.F_Ay * p["e_SP"] + f.F_lf * p["l_f"] * math.sin(delta)) / p["I_zz"]
    return np.array([
        v * math.cos(psi - beta),
        v * math.sin(psi - beta),
        dv, dbeta, w_z, dw_z,
    ])


# --- Equations of motion II (inertial form), a check of the reference itself --

def rhs_eom2(z, u: dict, p: dict, tyre: int) -> np.ndarray:
    """z = (x, y, x', y', psi, psi') of "equations of motion II"."""
    x, y, vx, vy, psi, dpsi = z
    v = math.hypot(vx, vy)
    beta = psi - math.atan2(vy, vx)
    beta = (beta + math.pi) % (2 * math.pi) - math.pi
    f = forces({"v": v, "beta": beta, "w_z": dpsi}, u, p, tyre)
    delta, m = u["delta"], p["m"]
    long = f.F_lr - f.F_Ax + f.F_lf * math.cos(delta) - f.F_sf * math.sin(delta)
    lat = f.F_sr - f.F_Ay + f.F_lf * math.sin(delta) + f.F_sf * math.cos(delta)
    ddx = (long * math.cos(psi) - lat * math.sin(psi)) / m
    ddy = (long * math.sin(psi) + lat * math.cos(psi)) / m
    ddpsi = (f.F_sf * p["l_f"] * math.cos(delta) - f.F_sr * p["l_r"]
             - f.F_Ay * p["e_SP"] + f.F_lf * p["l_f"] * math.sin(delta)) / p["I_zz"]
    return np.array([vx, vy, ddx, ddy, dpsi, ddpsi])


# --- Integration with piecewise-constant inputs --------------------------------

def schedule_inputs(schedule, t: float) -> dict:
    """Inputs in force on (t_k, t_k+1] of a schedule [(t_k, {name: value}), ...].

    Each entry changes only the inputs it names; everything else keeps its
    previous value, starting from DEFAULT_INPUTS."""
    u = dict(DEFAULT_INPUTS)
    for t_k, changes in schedule:
        if t_k <= t:
            u.update(changes)
    return u


#: scipy methods `integrate` offers: an explicit Runge-Kutta pair of order
#: 8(5,3) and an implicit Runge-Kutta (Radau IIA) method of order 5, so two
#: unrelated integrators can check each other.
METHODS = ("DOP853", "Radau")


def _near(times, t, tolerance: float = 1e-9):
    """Which of `times` are the instant t: communication points such as
    7 * 0.01 = 0.07000000000000001 and an input change at 0.07 are the same."""
    return np.abs(np.asarray(times, dtype=float) - t) <= tolerance


def integrate(state0: dict, schedule, t_end: float, p: dict, tyre: int,
              t_eval=None, rtol: float = 1e-12, atol: float = 1e-12,
              method: str = "DOP853", restart_at_outputs: bool = False) -> dict:
    """Integrate "equations of motion I" from state0 with the inputs of a
    piecewise-constant schedule, one scipy call per constant piece, at a
    tolerance far below the FMU's. Returns {name: array} at t_eval (default:
    t_end only), including 'time'.

    `method` is "DOP853" (explicit) or "Radau" (implicit; scipy forms its
    Jacobian by finite differences: it only steers the Newton iteration and
    does not enter the solution, and a central-difference one was no faster).

    With `restart_at_outputs` every time of t_eval also ends a piece, so each
    returned value is the end of an integration step, never an interpolation.
    That matters at rtol 1e-12: DOP853 then takes steps of up to ~0.1 s, and
    its 7th-order dense output between them is off by up to ~3e-11 absolute
    (yaw rate of a step steer), a thousand times its error at the step ends."""
    if method not in METHODS:
        raise ValueError(f"method {method!r} is not one of {METHODS}")
    t_eval = np.atleast_1d(np.asarray([t_end] if t_eval is None else t_eval, dtype=float))
    breaks = sorted({0.0, t_end, *[t for t, _ in schedule if 0.0 < t < t_end]})
    if restart_at_outputs:
        # A communication point at an input change is that change (the
        # inputs switch at the change's own time, not 1e-17 s off it).
        breaks = sorted({*breaks, *[t for t in t_eval if 0.0 < t < t_end
                                    and not _near(breaks, t).any()]})
    y = np.array([state0.get(n, 0.0) for n in STATE_NAMES], dtype=float)
    out = np.empty((len(t_eval), len(STATE_NAMES)))
    filled = np.zeros(len(t_eval), dtype=bool)
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        u = schedule_inputs(schedule, t0)
        inside = (t_eval > t0) & (t_eval < t1) & ~_near(t_eval, t0) & ~_near(t_eval, t1) & ~filled
        sol = solve_ivp(lambda t, z: rhs_eom1(z, u, p, tyre), (t0, t1), y,
                        method=method, rtol=rtol, atol=atol,
                        dense_output=bool(inside.any()))
        assert sol.success, sol.message
        at_start, at_end = _near(t_eval, t0) & ~filled, _near(t_eval, t1) & ~filled
        out[at_start] = y
        filled |= at_start
        if inside.any():
            out[inside] = sol.sol(t_eval[inside]).T
            filled |= inside
        y = sol.y[:, -1]
        out[at_end] = y
        filled |= at_end
    assert filled.all(), "t_eval outside [0, t_end]"
    result = {n: out[:, i] for i, n in enumerate(STATE_NAMES)}
    result["time"] = t_eval
    return result


# --- Beyond the note: a spinning car and the low-speed blend ------------------------
#
# docs/model.md, "Beyond the note": below v_blend the derivatives blend into
# the kinematic single track model ("Standstill and low speed"), and a car
# sliding tail first (cos(beta) <= 0, docs/fmu.md "Event indicators") keeps
# its friction forces friction ("A spinning car"). Written from those
# sections alone; valid for a rolling car, v > 0 (the stop is not modelled).

def tail_first(beta: float) -> bool:
    """The heading docs/fmu.md's event iteration sets: tail first when cos(beta) <= 0."""
    return math.cos(beta) <= 0.0


def wheel_slip_angle(across: float, along: float) -> float:
    """A wheel's slip angle from its contact point's velocity across and along
    it: -arctan(across / |along|) (docs/model.md, "A spinning car")."""
    return -math.atan(across / abs(along))


def spinning_forces(state: dict, u: dict, p: dict, tyre: int, backwards: bool) -> Forces:
    """The forces of docs/model.md with the rules of "A spinning car": with
    `backwards` (tail first) brakes, rolling resistance and air drag act
    forwards, against the motion along the car's axis, and no engine torque
    reaches the rear wheels. The slip angles are the wheels' general ones."""
    v, beta, w_z = state["v"], state["beta"], state["w_z"]
    delta, F_B, phi, v_R, gear = u["delta"], u["F_B"], u["phi"], u["v_wind"], u["gear"]

    # Contact points' velocities in the body frame (x forwards, y to the left):
    # the CoG moves at v*cos(beta) forwards and v*sin(beta) to the right.
    along_body = v * math.cos(beta)
    front_left = p["l_f"] * w_z - v * math.sin(beta)
    rear_left = -p["l_r"] * w_z - v * math.sin(beta)
    # The front wheel is turned by delta.
    front_along = along_body * math.cos(delta) + front_left * math.sin(delta)
    front_across = -along_body * math.sin(delta) + front_left * math.cos(delta)
    alpha_f = wheel_slip_angle(front_across, front_along)
    alpha_r = wheel_slip_angle(rear_left, along_body)

    sign = 1.0 if backwards else -1.0  # direction of a friction force along the car
    w_mot = engine_speed(v, gear, p)
    M_mot = engine_torque(phi, w_mot)
    M_wheel = 0.0 if backwards else gear_ratio(gear, p) * p["i_t"] * M_mot
    F_zf, F_zr = axle_loads(p)
    f_R = rolling_resistance_coefficient(v, p)
    F_lf = sign * (2.0 / 3.0 * F_B + f_R * F_zf)
    F_lr = M_wheel / p["R"] + sign * (1.0 / 3.0 * F_B + f_R * F_zr)
    F_sf = lateral_force(alpha_f, "f", p, tyre)
    F_sr = lateral_force(alpha_r, "r", p, tyre)
    # F_Ax enters equations of motion I as -F_Ax: positive is backwards.
    F_Ax = -sign * 0.5 * p["c_w"] * p["rho"] * p["A"] * v**2
    F_Ay = 0.5 * p["c_y"] * p["rho"] * p["A"] * v_R * abs(v_R)
    return Forces(alpha_f, alpha_r, F_sf, F_sr, F_lf, F_lr, F_Ax, F_Ay, w_mot, M_mot)


def _eom1_from(f: Forces, v: float, beta: float, w_z: float, u: dict, p: dict):
    """(v', beta', w_z') of equations of motion I for the forces f."""
    delta, m = u["delta"], p["m"]
    long = f.F_lr - f.F_Ax
    lat = f.F_sr - f.F_Ay
    dv = (long * math.cos(beta) + f.F_lf * math.cos(delta + beta)
          - lat * math.sin(beta) - f.F_sf * math.sin(delta + beta)) / m
    dbeta = w_z - (long * math.sin(beta) + f.F_lf * math.sin(delta + beta)
                   + lat * math.cos(beta) + f.F_sf * math.cos(delta + beta)) / (m * v)
    dw_z = (f.F_sf * p["l_f"] * math.cos(delta) - f.F_sr * p["l_r"]
            - f.F_Ay * p["e_SP"] + f.F_lf * p["l_f"] * math.sin(delta)) / p["I_zz"]
    return dv, dbeta, dw_z


def blend_weight(v: float, p: dict) -> float:
    """lambda = s^2 (3 - 2 s), s = min(v / v_blend, 1)."""
    s = min(v / p["v_blend"], 1.0)
    return s * s * (3.0 - 2.0 * s)


def _extended(state_vec, u: dict, p: dict, tyre: int, backwards: bool):
    """(derivatives, outputs) of a rolling car (v > 0) anywhere: docs/model.md's
    equations with the spinning car's rules, blended below v_blend."""
    x, y, v, beta, psi, w_z = state_vec
    if not v > 0.0:
        raise ValueError(f"v = {v}: the reference covers a rolling car, v > 0")
    f = spinning_forces({"v": v, "beta": beta, "w_z": w_z}, u, p, tyre, backwards)
    dv, dbeta, dw_z = _eom1_from(f, v, beta, w_z, u, p)
    lam = blend_weight(v, p)
    F_sf, F_sr = f.F_sf, f.F_sr
    delta = u["delta"]
    if lam < 1.0:
        L = p["l_f"] + p["l_r"]
        beta_k = -math.atan(p["l_r"] * math.tan(delta) / L)
        w_z_k = v * math.cos(beta_k) * math.tan(delta) / L
        k = (cornering_stiffness("f", p, tyre) + cornering_stiffness("r", p, tyre)) / (
            p["m"] * p["v_blend"])
        a_kin = ((f.F_lr - f.F_Ax) * math.cos(beta) + f.F_lf * math.cos(delta + beta)
                 + f.F_Ay * math.sin(beta)) / p["m"]
        dv = lam * dv + (1.0 - lam) * a_kin
        dbeta = lam * dbeta + (1.0 - lam) * k * (beta_k - beta)
        dw_z = lam * dw_z + (1.0 - lam) * (a_kin * math.cos(beta_k) * math.tan(delta) / L
                                           + k * (w_z_k - w_z))
        F_sf, F_sr = lam * F_sf, lam * F_sr
    # The body-frame acceleration of the CoG, whose velocity points at -beta
    # from the car's axis: v' along it and v*(w_z - beta') across it.
    turn = v * (w_z - dbeta)
    a_x = dv * math.cos(beta) + turn * math.sin(beta)
    a_y = -dv * math.sin(beta) + turn * math.cos(beta)
    derivatives = np.array([v * math.cos(psi - beta), v * math.sin(psi - beta),
                            dv, dbeta, w_z, dw_z])
    outputs_ = {
        "a_x": a_x, "a_y": a_y, "alpha_f": f.alpha_f, "alpha_r": f.alpha_r,
        "F_sf": F_sf, "F_sr": F_sr, "F_lf": f.F_lf, "F_lr": f.F_lr,
        "w_mot": f.w_mot, "M_mot": f.M_mot, "delta_w": p["i_L"] * delta,
    }
    return derivatives, outputs_


def rhs_extended(state_vec, u: dict, p: dict, tyre: int, backwards: bool) -> np.ndarray:
    """x', y', v', beta', psi', w_z' of a rolling car, the heading held."""
    return _extended(state_vec, u, p, tyre, backwards)[0]


def outputs_extended(state_vec, u: dict, p: dict, tyre: int) -> dict:
    """The outputs of a rolling car, its heading that of its side slip angle."""
    return _extended(state_vec, u, p, tyre, tail_first(state_vec[3]))[1]


def integrate_extended(state0: dict, schedule, t_end: float, p: dict, tyre: int,
                       t_eval, rtol: float = 1e-12, atol: float = 1e-12) -> dict:
    """Like `integrate` (restarted at every time of t_eval, DOP853), with
    rhs_extended: below v_blend too, and through the instants where
    cos(beta) crosses 0, located as events of solve_ivp, where the heading
    changes and the integration restarts. Returns also 'tail_first' (the
    heading at each time) and 'heading_changes' (their times)."""
    t_eval = np.asarray(t_eval, dtype=float)
    breaks = sorted({0.0, t_end, *[t for t, _ in schedule if 0.0 < t < t_end]})
    breaks = sorted({*breaks, *[t for t in t_eval if 0.0 < t < t_end
                                and not _near(breaks, t).any()]})
    y = np.array([state0.get(n, 0.0) for n in STATE_NAMES], dtype=float)
    backwards = tail_first(y[3])
    out = {0.0: (y, backwards)}
    changes = []
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        u = schedule_inputs(schedule, t0)
        t = t0
        while t < t1:
            def heading_changes(_t, z):
                return math.cos(z[3])
            heading_changes.terminal = True
            heading_changes.direction = 1.0 if backwards else -1.0
            sol = solve_ivp(lambda _t, z, b=backwards: rhs_extended(z, u, p, tyre, b),
                            (t, t1), y, method="DOP853", rtol=rtol, atol=atol,
                            events=heading_changes)
            assert sol.success, sol.message
            y, t = sol.y[:, -1], sol.t[-1]
            if sol.status == 1:  # the heading's event
                changes.append(t)
                backwards = not backwards
        out[t1] = (y, backwards)
    times = np.array(sorted(out))
    at = [sorted(out)[int(np.argmin(np.abs(times - te)))] for te in t_eval]
    assert all(_near([s], te)[0] for s, te in zip(at, t_eval)), "t_eval outside [0, t_end]"
    result = {n: np.array([out[s][0][i] for s in at]) for i, n in enumerate(STATE_NAMES)}
    result["tail_first"] = np.array([out[s][1] for s in at])
    result["time"] = t_eval
    result["heading_changes"] = changes
    return result
