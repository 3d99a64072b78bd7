"""fmi2GetDirectionalDerivative (FMI 2.0.4, 2.1.9) through fmpy: the Jacobians
it gives, column by column, equal central differences computed through the
same FMU, for both tyre models at operating points from cruising to a car
sliding tail first; it is linear in the seed; and it refuses what is no known
or no unknown.

- Model Exchange, in continuous-time mode: d(derivatives, outputs) /
  d(states, Real inputs). The differences set the states with
  fmi2SetContinuousStates and the inputs with fmi2SetReal, and read
  fmi2GetDerivatives and fmi2GetReal.
- Co-Simulation, after initialisation: d(outputs) / d(Real inputs) with the
  state held. The differences set the inputs and read the outputs, with no
  step in between.

The largest deviation of each Jacobian is reported in the terminal summary.
"""

from __future__ import annotations

import ctypes
import math
import re

import numpy as np
import pytest

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

import reference_model as ref

STATES = ref.STATE_NAMES
REAL_INPUTS = ("delta", "F_B", "phi", "v_wind")
DERIVATIVES = tuple(f"der({name})" for name in STATES)
OUTPUTS = ref.OUTPUT_NAMES

TYRES = {"AT": ref.AT, "Pacejka": ref.PACEJKA}

#: Operating points: states and inputs (the rest keep their start values).
POINTS = {
    "cruising 20 m/s": dict(v=20.0, psi=0.4, phi=0.2, v_wind=5.0, gear=4),
    "cornering 30 m/s": dict(x=3.0, y=-2.0, v=30.0, beta=0.05, psi=0.7, w_z=0.3,
                             delta=0.04, phi=0.3, gear=5),
    "braking F_B 4000": dict(v=15.0, beta=-0.01, w_z=-0.05, delta=-0.02, F_B=4000.0, gear=3),
    "full throttle, 1st gear, 5 m/s": dict(v=5.0, delta=0.1, w_z=0.2, phi=1.0, gear=1),
    "just below v_blend, 0.9 m/s": dict(v=0.9, beta=-0.05, w_z=0.1, delta=0.2, phi=0.3, gear=1),
    "just above v_blend, 1.1 m/s": dict(v=1.1, beta=-0.05, w_z=0.1, delta=0.2, phi=0.3, gear=1),
    "sliding tail first, beta 2.5": dict(v=15.0, beta=2.5, psi=1.0, w_z=-0.4, delta=0.1,
                                         F_B=2000.0, v_wind=-3.0, gear=2),
}

# --- How large things are --------------------------------------------------------
#
# Each known k has a scale N_k: the state's nominal in the model description,
# and for the inputs a typical size of their own. The difference step is
# h_k = 1e-6 * max(|known|, N_k).
#
# Each unknown i has a scale U_i: a typical size of the terms it is made of
# (not of its value, which can be a small difference of large forces).
# The deviation of an entry is |AD - FD| / max(|AD|, max(U_i, |f_i|) / N_k):
# relative to the entry, or to the entry's scale where the entry is small.
#
# Why a central difference stays far below 1e-6 of that:
# - round-off: f_i is evaluated to a few ulps of its largest terms, at most
#   about 10*U_i, so the difference quotient is off by about
#   2.2e-16 * 10*U_i / h_k = 2.2e-9 * U_i / N_k;
# - truncation: h_k^2/6 times the third derivative of f_i along k, which is
#   about (its terms, <= 10*U_i) / L^3, where L is the shortest length over
#   which f_i bends along k: of the entry scale U_i/N_k that is at most
#   10 * 1e-12 * (N_k/L)^3 / 6. The sharpest bend is the AT tyre's
#   (1/cAT2 = 0.033 rad of slip), which at 0.9 m/s the slip angles pass
#   within about L = 0.3 m/s of speed: against N_v = 10 m/s that is 6e-8
#   (measured: 1.4e-8, d der(beta) / d v).
# So a correct derivative deviates by at most a few 1e-8; 1e-6 is 15 times that.
KNOWN_SCALES = {
    "x": 1.0, "y": 1.0, "v": 10.0, "beta": 0.1, "psi": 0.1, "w_z": 0.1,  # nominals
    "delta": 0.1, "F_B": 1000.0, "phi": 0.1, "v_wind": 10.0,
}
UNKNOWN_SCALES = {
    "der(x)": 10.0, "der(y)": 10.0, "der(v)": 1.0, "der(beta)": 1.0, "der(psi)": 0.1,
    "der(w_z)": 1.0, "a_x": 1.0, "a_y": 1.0, "alpha_f": 0.1, "alpha_r": 0.1,
    "F_sf": 1000.0, "F_sr": 1000.0, "F_lf": 1000.0, "F_lr": 1000.0,
    "w_mot": 100.0, "M_mot": 100.0, "delta_w": 1.0,
}
RELATIVE_STEP = 1e-6
JACOBIAN_RTOL = 1e-6

# The kinks of the model, where a derivative jumps: v = v_blend and v = 0 (the
# blend's ends), v*i_g*i_t/R = w_idle (the clutch), cos(beta) = 0 (tail first),
# the front wheel's velocity along it through 0, and the inputs' range bounds,
# where fmi2SetReal clamps. Every point is further than 2*h from the first
# five (clear_of_kinks); within 2*h of a range bound the difference is
# one-sided. v_wind = 0 is no kink: F_Ay = c*v_wind*|v_wind| has a continuous
# derivative, 0, there, which the central difference misses by c*h = 3e-6 N
# per m/s (c = c_y*rho*A/2 = 0.27 kg/m, h = 1e-5 m/s): about 2e-8 of the
# entry scale of a_y and 1e-8 of der(w_z)'s, which are the table's largest
# figures at the points without side wind. So no entry is skipped.

LINEARITY_RTOL = 1e-12


def nominal_step(name, value):
    return RELATIVE_STEP * max(abs(value), KNOWN_SCALES[name])


def clear_of_kinks(point, params):
    """Whether the operating point is further than 2*h from every kink."""
    v, beta, w_z, delta = (point.get(n, 0.0) for n in ("v", "beta", "w_z", "delta"))
    h_v = nominal_step("v", v)
    engine_per_speed = params[f"i_g{point['gear']}"] * params["i_t"] / params["R"]
    front_along = (v * math.cos(beta) * math.cos(delta)
                   + (w_z * params["l_f"] - v * math.sin(beta)) * math.sin(delta))
    return (v > 2 * h_v and abs(v - params["v_blend"]) > 2 * h_v
            and abs(v * engine_per_speed - params["w_idle"]) > 2 * h_v * engine_per_speed
            and abs(math.cos(beta)) > 2 * nominal_step("beta", beta)
            # the front wheel's speed along it moves by less than 1e-4 m/s with the steps
            and abs(front_along) > 1e-3)


def central_difference(evaluate, value, h, low=-math.inf, high=math.inf):
    """d(evaluate)/d(value) by a second-order difference: central, or
    one-sided where a range bound is within 2*h (fmi2SetReal would clamp)."""
    if value - 2 * h < low:
        f0, f1, f2 = evaluate(value), evaluate(value + h), evaluate(value + 2 * h)
        return (-3 * f0 + 4 * f1 - f2) / (2 * h)
    if value + 2 * h > high:
        f0, f1, f2 = evaluate(value), evaluate(value - h), evaluate(value - 2 * h)
        return (3 * f0 - 4 * f1 + f2) / (2 * h)
    return (evaluate(value + h) - evaluate(value - h)) / (2 * h)


def vrs(variables, names):
    return [variables[n].valueReference for n in names]


def bounds(variable):
    low = float(variable.min) if variable.min is not None else -math.inf
    high = float(variable.max) if variable.max is not None else math.inf
    return low, high


# --- Reading through the FMU ------------------------------------------------------

def read_me(fmu, variables, x):
    """Derivatives and outputs of a Model Exchange instance at states x."""
    fmu.setContinuousStates((ctypes.c_double * len(STATES))(*x), len(STATES))
    dx = (ctypes.c_double * len(STATES))()
    fmu.getDerivatives(dx, len(STATES))
    return np.array([*dx, *fmu.getReal(vrs(variables, OUTPUTS))])


def read_outputs(fmu, variables):
    return np.array(fmu.getReal(vrs(variables, OUTPUTS)))


def continuous_states(fmu):
    x = (ctypes.c_double * len(STATES))()
    fmu.getContinuousStates(x, len(STATES))
    return list(x)


def with_input(fmu, variables, name, value, read):
    """read() with input `name` set to `value`; the input is set back after."""
    vr = variables[name].valueReference
    (old,) = fmu.getReal([vr])
    fmu.setReal([vr], [value])
    try:
        return read()
    finally:
        fmu.setReal([vr], [old])


def me_jacobians(fmu, variables):
    """(AD, FD, values): d(derivatives, outputs)/d(states, Real inputs)."""
    unknowns = vrs(variables, DERIVATIVES + OUTPUTS)
    x0 = continuous_states(fmu)
    values = read_me(fmu, variables, x0)
    ad, fd = [], []
    for k, name in enumerate(STATES + REAL_INPUTS):
        ad.append(fmu.getDirectionalDerivative(unknowns, [variables[name].valueReference], [1.0]))
        if name in STATES:
            def evaluate(value, k=k):
                return read_me(fmu, variables, [value if i == k else s for i, s in enumerate(x0)])
            fd.append(central_difference(evaluate, x0[k], nominal_step(name, x0[k])))
            read_me(fmu, variables, x0)
        else:
            (u0,) = fmu.getReal([variables[name].valueReference])
            def evaluate(value, name=name):
                return with_input(fmu, variables, name, value, lambda: read_me(fmu, variables, x0))
            fd.append(central_difference(evaluate, u0, nominal_step(name, u0),
                                         *bounds(variables[name])))
    return np.array(ad).T, np.array(fd).T, values


def cs_jacobians(fmu, variables):
    """(AD, FD, values): d(outputs)/d(Real inputs), the state held."""
    unknowns = vrs(variables, OUTPUTS)
    values = read_outputs(fmu, variables)
    ad, fd = [], []
    for name in REAL_INPUTS:
        vr = variables[name].valueReference
        ad.append(fmu.getDirectionalDerivative(unknowns, [vr], [1.0]))
        (u0,) = fmu.getReal([vr])
        def evaluate(value, name=name):
            return with_input(fmu, variables, name, value, lambda: read_outputs(fmu, variables))
        fd.append(central_difference(evaluate, u0, nominal_step(name, u0), *bounds(variables[name])))
    return np.array(ad).T, np.array(fd).T, values


def deviations(ad, fd, values, unknown_names, known_names, known_values):
    """|AD - FD| / max(|AD|, entry scale), per entry (see "How large things are")."""
    unknown_scales = np.maximum([UNKNOWN_SCALES[n] for n in unknown_names], np.abs(values))
    known_scales = np.maximum([KNOWN_SCALES[n] for n in known_names], np.abs(known_values))
    entry_scales = unknown_scales[:, None] / known_scales[None, :]
    return np.abs(ad - fd) / np.maximum(np.abs(ad), entry_scales)


def worst_entries(dev, unknown_names, known_names, ad, fd, limit, count=5):
    """The entries whose deviation is above `limit` or not a number (a NaN in
    AD or FD makes the deviation NaN, which must fail, not pass), worst first."""
    failing = ~(dev <= limit)
    # NaN sorts last in argsort: rank it above every number.
    ranked = np.where(np.isnan(dev), np.inf, dev)
    order = [flat for flat in np.argsort(ranked, axis=None)[::-1] if failing.flat[flat]][:count]
    lines = []
    for flat in order:
        i, k = np.unravel_index(flat, dev.shape)
        lines.append(f"d {unknown_names[i]} / d {known_names[k]}: AD {ad[i, k]:.12g}, "
                     f"FD {fd[i, k]:.12g}, deviation {dev[i, k]:.2e}")
    return lines


@pytest.fixture(scope="module")
def jacobian_table(error_table):
    return error_table(
        "fmi2GetDirectionalDerivative against central differences through the FMU",
        columns=["ME", "CS"],
        legend=[
            "worst |AD - FD| / max(|AD|, scale of the entry) of each Jacobian, with its entry "
            f"d unknown / d known; bound {JACOBIAN_RTOL:g}, '!' = above",
            "ME: d(derivatives, outputs) / d(states, Real inputs); "
            "CS: d(outputs) / d(Real inputs), state held",
        ])


def start_values(point, tyre):
    return {**point, "tyreModel": tyre}


def table_row(tyre_name, point_name):
    return f"{tyre_name:<8} {point_name}"


# --- The Jacobians equal central differences ---------------------------------------

@pytest.mark.parametrize("point_name", POINTS)
@pytest.mark.parametrize("tyre_name", TYRES)
def test_model_exchange_jacobian_equals_central_differences(
        open_model, variables, params, jacobian_table, tyre_name, point_name):
    point = POINTS[point_name]
    assert clear_of_kinks(point, params), f"{point_name} lies within 2 h of a kink"
    with open_model(start_values(point, TYRES[tyre_name])) as fmu:
        known_values = continuous_states(fmu) + fmu.getReal(vrs(variables, REAL_INPUTS))
        ad, fd, values = me_jacobians(fmu, variables)
    unknowns, knowns = DERIVATIVES + OUTPUTS, STATES + REAL_INPUTS
    dev = deviations(ad, fd, values, unknowns, knowns, known_values)
    i, k = np.unravel_index(np.argmax(dev), dev.shape)
    jacobian_table.add(table_row(tyre_name, point_name), "ME", dev[i, k],
                       f"{unknowns[i]}/{knowns[k]}", JACOBIAN_RTOL)
    assert np.all(np.isfinite(ad)) and np.all(np.isfinite(fd)), (ad, fd)
    bad = worst_entries(dev, unknowns, knowns, ad, fd, JACOBIAN_RTOL)
    assert not bad, f"{tyre_name}, {point_name}:\n" + "\n".join(bad)


@pytest.mark.parametrize("point_name", POINTS)
@pytest.mark.parametrize("tyre_name", TYRES)
def test_co_simulation_jacobian_equals_central_differences(
        open_instance, variables, params, jacobian_table, tyre_name, point_name):
    point = POINTS[point_name]
    assert clear_of_kinks(point, params), f"{point_name} lies within 2 h of a kink"
    with open_instance(start_values(point, TYRES[tyre_name])) as fmu:
        known_values = fmu.getReal(vrs(variables, REAL_INPUTS))
        ad, fd, values = cs_jacobians(fmu, variables)
    dev = deviations(ad, fd, values, OUTPUTS, REAL_INPUTS, known_values)
    i, k = np.unravel_index(np.argmax(dev), dev.shape)
    jacobian_table.add(table_row(tyre_name, point_name), "CS", dev[i, k],
                       f"{OUTPUTS[i]}/{REAL_INPUTS[k]}", JACOBIAN_RTOL)
    assert np.all(np.isfinite(ad)) and np.all(np.isfinite(fd)), (ad, fd)
    bad = worst_entries(dev, OUTPUTS, REAL_INPUTS, ad, fd, JACOBIAN_RTOL)
    assert not bad, f"{tyre_name}, {point_name}:\n" + "\n".join(bad)


def test_co_simulation_and_model_exchange_give_the_same_output_jacobian(
        open_model, open_instance, variables):
    # With the state held, an output's feed-through from an input is the same
    # partial derivative in both interfaces: the same evaluation, so bit for bit.
    start = start_values(POINTS["cornering 30 m/s"], ref.PACEJKA)
    unknowns, knowns = vrs(variables, OUTPUTS), vrs(variables, REAL_INPUTS)
    columns = {}
    for interface, opener in (("ME", open_model), ("CS", open_instance)):
        with opener(start) as fmu:
            columns[interface] = [fmu.getDirectionalDerivative(unknowns, [vr], [1.0])
                                  for vr in knowns]
    assert columns["ME"] == columns["CS"]


# --- Seeds: linear, and what the states do -------------------------------------------

# A directional derivative is one forward pass of dual numbers, linear in the
# seed: a mixed seed's result equals the sum of the scaled single columns to
# the rounding of that sum, a few ulps of the sum of the terms' sizes.
MIXED_SEED = {"x": 0.3, "y": -1.7, "v": 0.25, "beta": -2.0, "psi": 0.6, "w_z": 1.5,
              "delta": -0.8, "F_B": 2e-4, "phi": 3.0, "v_wind": 0.125}


@pytest.mark.parametrize("point_name", ["cornering 30 m/s", "just below v_blend, 0.9 m/s",
                                        "sliding tail first, beta 2.5"])
def test_a_mixed_seed_gives_the_sum_of_the_single_columns(open_model, open_instance, variables,
                                                          point_name):
    start = start_values(POINTS[point_name], ref.PACEJKA)
    for interface, opener, knowns, unknowns in (
            ("ME", open_model, STATES + REAL_INPUTS, DERIVATIVES + OUTPUTS + STATES),
            ("CS", open_instance, REAL_INPUTS, OUTPUTS + STATES)):
        with opener(start) as fmu:
            unknown_vrs = vrs(variables, unknowns)
            seed = [MIXED_SEED[n] for n in knowns]
            mixed = np.array(fmu.getDirectionalDerivative(unknown_vrs, vrs(variables, knowns), seed))
            terms = np.array([
                np.array(fmu.getDirectionalDerivative(
                    unknown_vrs, [variables[n].valueReference], [1.0])) * MIXED_SEED[n]
                for n in knowns])
        summed, size = terms.sum(axis=0), np.abs(terms).sum(axis=0)
        assert np.all(np.isfinite(mixed)) and np.all(np.isfinite(terms)), \
            f"{interface}, {point_name}: mixed {mixed}, columns {terms}"
        off = {n: (m, s) for n, m, s, z in zip(unknowns, mixed, summed, size)
               if not abs(m - s) <= LINEARITY_RTOL * z}
        assert not off, f"{interface}, {point_name}: (mixed seed, sum of the columns) {off}"


def test_a_zero_seed_gives_zero(open_model, open_instance, variables):
    start = start_values(POINTS["cornering 30 m/s"], ref.AT)
    for opener, knowns, unknowns in (
            (open_model, STATES + REAL_INPUTS, DERIVATIVES + OUTPUTS + STATES),
            (open_instance, REAL_INPUTS, OUTPUTS + STATES)):
        with opener(start) as fmu:
            got = fmu.getDirectionalDerivative(vrs(variables, unknowns), vrs(variables, knowns),
                                               [0.0] * len(knowns))
        assert got == [0.0] * len(unknowns), dict(zip(unknowns, got))


def test_in_co_simulation_no_state_moves_with_an_input(open_instance, variables):
    # The state is held at a communication point: its outputs x..w_z have no
    # feed-through from any input.
    with open_instance(start_values(POINTS["cornering 30 m/s"], ref.PACEJKA)) as fmu:
        for name in REAL_INPUTS:
            got = fmu.getDirectionalDerivative(vrs(variables, STATES),
                                               [variables[name].valueReference], [1.0])
            assert got == [0.0] * len(STATES), f"d states / d {name}: {got}"


def test_in_model_exchange_the_states_derivative_by_the_states_is_the_identity(
        open_model, variables):
    with open_model(start_values(POINTS["cornering 30 m/s"], ref.PACEJKA)) as fmu:
        jacobian = [fmu.getDirectionalDerivative(vrs(variables, STATES),
                                                 [variables[name].valueReference], [1.0])
                    for name in STATES]
        inputs = [fmu.getDirectionalDerivative(vrs(variables, STATES),
                                               [variables[name].valueReference], [1.0])
                  for name in REAL_INPUTS]
    assert np.array_equal(np.array(jacobian), np.eye(len(STATES)))
    assert np.array_equal(np.array(inputs), np.zeros((len(REAL_INPUTS), len(STATES))))


# --- What is no known and no unknown ----------------------------------------------------

def errors_logged(log):
    return [message for status, _, message in log if status == fmi2Error]


def says(pattern, messages):
    """Whether one of the messages matches the regular expression."""
    return any(re.search(pattern, m) for m in messages)


def word(name):
    """A variable's name as a word of a message (not part of der(v) or m/s)."""
    return rf"(?<![\w(]){re.escape(name)}(?![\w)/])"


def refusal(variable, variables, what):
    """docs/fmu.md, "Directional derivatives": a value reference that is no
    known (or no unknown) is refused; the message names the variable, its
    value reference, and what it is not."""
    vr = variables[variable].valueReference
    return rf"{word(variable)} \(value reference {vr}\) is {what}\b"


def seed_refusal(variable, variables):
    """A seed that is NaN or Inf is refused; the message names the known and the value."""
    return rf"{word(variable)} is (NaN|-?inf)\b.*finite"


BAD_CALLS = {
    # name: (unknowns, knowns, seed, what the logged message must say)
    "a parameter as known": (["a_y"], ["m"], [1.0],
                             lambda v: refusal("m", v, "no known")),
    "the Integer input gear as known": (["a_y"], ["gear"], [1.0],
                                        lambda v: refusal("gear", v, "no known")),
    "an input as unknown": (["delta"], ["delta"], [1.0],
                            lambda v: refusal("delta", v, "no unknown")),
    "a parameter as unknown": (["m"], ["delta"], [1.0],
                               lambda v: refusal("m", v, "no unknown")),
    "a NaN seed": (["a_y"], ["delta"], [math.nan], lambda v: seed_refusal("delta", v)),
    "an infinite seed": (["a_y"], ["delta"], [math.inf], lambda v: seed_refusal("delta", v)),
}


@pytest.mark.parametrize("interface", ["ME", "CS"])
@pytest.mark.parametrize("call", BAD_CALLS)
def test_what_is_no_known_or_no_unknown_is_an_error(open_model, open_instance, variables,
                                                    fmu_log, interface, call):
    unknowns, knowns, seed, message = BAD_CALLS[call]
    opener = open_model if interface == "ME" else open_instance
    with opener(start_values(POINTS["cornering 30 m/s"], ref.PACEJKA)) as fmu:
        fmu_log.clear()
        with pytest.raises(FMICallException) as refused:
            fmu.getDirectionalDerivative(vrs(variables, unknowns), vrs(variables, knowns), seed)
    assert refused.value.status == fmi2Error
    assert says(message(variables), errors_logged(fmu_log)), \
        (message(variables), errors_logged(fmu_log))


def test_in_co_simulation_a_state_is_no_known(open_instance, variables, fmu_log):
    with open_instance(start_values(POINTS["cornering 30 m/s"], ref.PACEJKA)) as fmu:
        fmu_log.clear()
        with pytest.raises(FMICallException) as refused:
            fmu.getDirectionalDerivative(vrs(variables, ["a_y"]), vrs(variables, ["beta"]), [1.0])
    assert refused.value.status == fmi2Error
    expected = refusal("beta", variables, "no known")
    assert says(expected, errors_logged(fmu_log)), (expected, errors_logged(fmu_log))
