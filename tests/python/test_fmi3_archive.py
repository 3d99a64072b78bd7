"""The FMI 3.0 archive as an importer sees it, held against the FMI 2.0 one
built from the same core and the same single-source model description:

- what the archive holds: the five platforms' binaries (the Linux x86_64 one
  the same bytes as in the FMI 2.0 archive), the documentation, the
  terminals and the icon;
- its model description: fmiVersion 3.0, the instantiation token that is the
  FMI 2.0 GUID, the FMI 2.0 variables with their value references,
  causalities, variabilities, start values, ranges, nominals and units, in
  FMI 3.0's types (Float64 for the reals, Int32 for gear, an Enumeration of
  TyreModel for tyreModel), plus the independent variable `time`; the same
  ModelStructure (FMI 2.0 names variables by index, FMI 3.0 by value
  reference, fmpy resolves both to variables), with the two event indicators
  as variables; the capabilities docs/fmu.md gives;
- the same numbers through both faces, bit for bit: the right-hand side, the
  event indicators, every Float64, the nominals and the Jacobians at
  operating points from cruising to a car sliding tail first; the tyre model
  set as an Enumeration changes the trajectory as the FMI 2.0 Integer does,
  and the gear is an Int32 input;
- the adjoint derivatives are the transposed directional ones:
  v^T (J u) = (J^T v)^T u to rounding.

The trajectories of the reference maneuvers through both archives are
compared in test_reference_comparison.py (Co-Simulation) and
test_model_exchange.py (CVode); the tests that take `archive` elsewhere run
on both archives.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import itertools
import math
import pathlib
import zipfile

import numpy as np
import pytest
from lxml import etree

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import fmi3Error

import reference_model as ref
import fmu_helpers
from fmu_helpers import (LOG, enter_initialization_mode, get_reals, input_signals,
                         instance_opener, log_fmi3, model_opener, result_as_dict, set_values)
from test_jacobians import POINTS, REAL_INPUTS, TYRES

STATES = ref.STATE_NAMES
OUTPUTS = ref.OUTPUT_NAMES
DERIVATIVES = tuple(f"der({name})" for name in STATES)
#: The event indicators' variables (docs/fmu.md, "Event indicators as
#: variables"), in the order of fmi2GetEventIndicators: the motion's, then the
#: heading's.
EVENT_INDICATORS = ("z_motion", "z_heading")

#: docs/fmu.md, "Platforms": FMI 3.0's platform tuples for the five binaries.
BINARIES3 = ("binaries/x86_64-linux/SingleTrack.so",
             "binaries/x86_64-windows/SingleTrack.dll",
             "binaries/aarch64-linux/SingleTrack.so",
             "binaries/x86_64-darwin/SingleTrack.dylib",
             "binaries/aarch64-darwin/SingleTrack.dylib")
TERMINALS = "terminalsAndIcons/terminalsAndIcons.xml"
ICON = "terminalsAndIcons/icon.png"

#: The FMI 3.0 types of the FMI 2.0 ones (docs/fmu.md, "Variables and
#: types"); tyreModel is the exception, an Enumeration.
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32"}
#: docs/fmu.md: tyreModel's codes, its items in FMI 3.0.
TYRE_MODEL_ITEMS = [("AT", 1), ("Pacejka", 2)]


def names(variables) -> list[str]:
    return [v.name for v in variables]


# --- What the archive holds ---------------------------------------------------------

def test_fmi3_archive_holds_five_platforms_documentation_terminals_and_icon(fmi3_archive):
    with zipfile.ZipFile(fmi3_archive.path) as zipped:
        entries = set(zipped.namelist())
    for required in ("modelDescription.xml", *BINARIES3, "documentation/index.html",
                     TERMINALS, ICON):
        assert required in entries, f"{required} missing from {sorted(entries)}"
    assert {e for e in entries if e.startswith("binaries/") and not e.endswith("/")} == \
        set(BINARIES3)
    assert sorted(fmpy.supported_platforms(fmi3_archive.path)) == ["darwin64", "linux64", "win64"]


def test_one_binary_serves_both_archives(fmi2_archive, fmi3_archive):
    """The Linux x86_64 library exports the fmi2* and the fmi3* functions;
    both archives pack the same file."""
    with zipfile.ZipFile(fmi2_archive.path) as fmi2, zipfile.ZipFile(fmi3_archive.path) as fmi3:
        assert fmi3.read("binaries/x86_64-linux/SingleTrack.so") == \
            fmi2.read("binaries/linux64/SingleTrack.so")


# --- The model description -------------------------------------------------------------

def test_fmi3_identity_is_the_fmi2_guid_and_model_identifier(fmi2_archive, fmi3_archive):
    md2, md3 = fmi2_archive.model_description, fmi3_archive.model_description
    assert md3.fmiVersion == "3.0"
    assert md3.instantiationToken == md2.guid == "{c8e0db88-e41d-486f-9300-775e6caf3202}"
    assert md3.coSimulation.modelIdentifier == md3.modelExchange.modelIdentifier == "SingleTrack"
    assert md3.scheduledExecution is None
    for attribute in ("modelName", "description", "author", "version", "copyright", "license",
                      "variableNamingConvention"):
        assert getattr(md3, attribute) == getattr(md2, attribute), attribute
    assert (md3.numberOfContinuousStates, md3.numberOfEventIndicators) == \
        (md2.numberOfContinuousStates, md2.numberOfEventIndicators) == (6, 2)


def test_fmi3_has_the_fmi2_variables_in_their_order_and_the_independent_time(
        fmi2_archive, fmi3_archive):
    fmi2_names = names(fmi2_archive.model_description.modelVariables)
    fmi3_names = names(fmi3_archive.model_description.modelVariables)
    assert [n for n in fmi3_names if n != "time"] == fmi2_names
    time = fmi3_archive.variables["time"]
    assert (time.type, time.causality, time.variability, time.start) == \
        ("Float64", "independent", "continuous", None)
    # Value references are unique in FMI 3.0, time's included.
    vrs = [v.valueReference for v in fmi3_archive.model_description.modelVariables]
    assert len(set(vrs)) == len(vrs)


def effective(variable, attribute):
    """A variable's attribute, or its declared type's where it has none."""
    value = getattr(variable, attribute)
    if value is None and variable.declaredType is not None:
        value = getattr(variable.declaredType, attribute, None)
    return value


def as_number(text):
    return None if text is None else float(text)


def described(variable) -> dict:
    """What an importer reads of a variable, as numbers where they are numbers."""
    return {
        "valueReference": variable.valueReference,
        "causality": variable.causality,
        "variability": variable.variability,
        "initial": variable.initial,
        "description": variable.description,
        "start": as_number(variable.start),
        "min": as_number(effective(variable, "min")),
        "max": as_number(effective(variable, "max")),
        "nominal": as_number(effective(variable, "nominal")),
        "unit": effective(variable, "unit"),
        "displayUnit": effective(variable, "displayUnit"),
        "quantity": effective(variable, "quantity"),
        "declaredType": variable.declaredType.name if variable.declaredType else None,
    }


def test_each_variable_keeps_its_reference_causality_variability_start_range_nominal_and_unit(
        fmi2_archive, fmi3_archive):
    differing = {}
    for name, fmi2 in fmi2_archive.variables.items():
        was, now = described(fmi2), described(fmi3_archive.variables[name])
        if name == "tyreModel":  # declared as TyreModel in FMI 3.0 only
            assert (was.pop("declaredType"), now.pop("declaredType")) == (None, "TyreModel")
        elif now["declaredType"] == f"{was['declaredType']}_{name}":
            # A Float64Type of its own, which holds the unit and nominal the
            # variable sets (docs/fmu.md, "Variables and types").
            was.pop("declaredType"), now.pop("declaredType")
        changed = {k: (was[k], now[k]) for k in was if was[k] != now[k]}
        if changed:
            differing[name] = changed
    assert not differing, f"FMI 2.0 -> FMI 3.0: {differing}"


def test_reals_are_float64_gear_is_int32_and_tyre_model_an_enumeration(fmi2_archive, fmi3_archive):
    wrong = {}
    for name, fmi2 in fmi2_archive.variables.items():
        expected = "Enumeration" if name == "tyreModel" else FMI3_TYPES[fmi2.type]
        if fmi3_archive.variables[name].type != expected:
            wrong[name] = (fmi2.type, fmi3_archive.variables[name].type, expected)
    assert not wrong, "FMI 2.0 type, FMI 3.0 type, expected: " + repr(wrong)
    gear = fmi3_archive.variables["gear"]
    assert (gear.type, gear.causality, gear.variability) == ("Int32", "input", "discrete")


def test_tyre_model_is_declared_as_the_enumeration_type_tyre_model_with_at_and_pacejka(
        fmi3_archive):
    tyre = fmi3_archive.variables["tyreModel"]
    declared = tyre.declaredType
    assert (declared.name, declared.type) == ("TyreModel", "Enumeration")
    assert [(item.name, int(item.value)) for item in declared.items] == TYRE_MODEL_ITEMS
    assert (ref.AT, ref.PACEJKA) == (1, 2)
    assert int(tyre.start) == ref.PACEJKA


def unit_table(md) -> dict:
    """unit -> (base unit exponents and factor/offset, display units)."""
    def base(unit):
        b = unit.baseUnit
        return None if b is None else (b.kg, b.m, b.s, b.A, b.K, b.mol, b.cd, b.rad,
                                       b.factor, b.offset)
    return {u.name: (base(u), [(d.name, d.factor, d.offset) for d in u.displayUnits])
            for u in md.unitDefinitions}


def test_units_and_real_types_are_the_fmi2_ones(fmi2_archive, fmi3_archive):
    md2, md3 = fmi2_archive.model_description, fmi3_archive.model_description
    assert unit_table(md3) == unit_table(md2)

    def real_types(md, kind):
        return {t.name: (t.quantity, t.unit, t.displayUnit, t.min, t.max, t.nominal)
                for t in md.typeDefinitions if t.type == kind}

    fmi2_types, fmi3_types = real_types(md2, "Real"), real_types(md3, "Float64")
    assert {k: v for k, v in fmi3_types.items() if k in fmi2_types} == fmi2_types
    # The others are the types of their own of variables that set a unit or nominal.
    variables = {v.name for v in md2.modelVariables}
    own = [k for k in fmi3_types if k not in fmi2_types]
    assert own and all(k.split("_", 1)[1] in variables for k in own), own
    assert [t.name for t in md3.typeDefinitions if t.type == "Enumeration"] == ["TyreModel"]


def structure(unknowns) -> list[tuple[str, list[str] | None]]:
    """A ModelStructure list as (unknown, [dependencies]) by name, in order."""
    return [(u.variable.name, None if u.dependencies is None else names(u.dependencies))
            for u in unknowns]


@pytest.mark.parametrize("element", ["outputs", "derivatives", "initialUnknowns"])
def test_model_structure_lists_the_fmi2_unknowns_and_dependencies(
        fmi2_archive, fmi3_archive, element):
    # FMI 2.0 gives indices into ModelVariables, FMI 3.0 value references;
    # fmpy resolves both, so equal names mean each index became the right
    # value reference (time, first in FMI 3.0, shifts every index by one).
    fmi2 = structure(getattr(fmi2_archive.model_description, element))
    fmi3 = structure(getattr(fmi3_archive.model_description, element))
    assert fmi3 == fmi2


def test_each_derivative_names_its_state(fmi2_archive, fmi3_archive):
    for archive in (fmi2_archive, fmi3_archive):
        pairs = [(u.variable.name, u.variable.derivative.name)
                 for u in archive.model_description.derivatives]
        assert pairs == [(f"der({s})", s) for s in STATES], archive.version


def fmi2_event_indicator_annotations(fmi2_archive) -> dict[int, str]:
    """index -> variable, from the project's annotation in the FMI 2.0 model
    description (which FMI 2.0 itself has no element for), which lists them in
    order."""
    with zipfile.ZipFile(fmi2_archive.path) as zipped:
        root = etree.parse(io.BytesIO(zipped.read("modelDescription.xml"))).getroot()
    markers = root.iterfind(
        "VendorAnnotations/Tool[@name='SingleTrack']/Variables/EventIndicator")
    return {index: marker.get("variable") for index, marker in enumerate(markers)}


def test_event_indicators_are_the_two_local_variables_in_fmi2_order(fmi2_archive, fmi3_archive):
    md3 = fmi3_archive.model_description
    assert names(u.variable for u in md3.eventIndicators) == list(EVENT_INDICATORS)
    marked = fmi2_event_indicator_annotations(fmi2_archive)
    assert [marked[i] for i in sorted(marked)] == list(EVENT_INDICATORS)
    for archive in (fmi2_archive, fmi3_archive):
        for name in EVENT_INDICATORS:
            z = archive.variables[name]
            assert (z.causality, z.variability, z.initial) == \
                ("local", "continuous", "calculated"), (archive.version, name)


def interface_attributes(fmi3_archive, element: str) -> dict:
    with zipfile.ZipFile(fmi3_archive.path) as zipped:
        root = etree.parse(io.BytesIO(zipped.read("modelDescription.xml"))).getroot()
    (interface,) = root.findall(element)
    return dict(interface.attrib)


#: docs/fmu.md's FMI 3.0 capabilities, common to both interfaces; an
#: attribute left out has the standard's default, which is given here.
COMMON_CAPABILITIES = {
    "modelIdentifier": "SingleTrack",
    "needsExecutionTool": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true",
    "canSerializeFMUState": "true",
    "providesDirectionalDerivatives": "true",
    "providesAdjointDerivatives": "true",
    "providesPerElementDependencies": "false",
}
CAPABILITIES = {
    "CoSimulation": {
        **COMMON_CAPABILITIES,
        # The model's only events are its own mode switches, which its
        # integrator handles inside a step: no event mode, no early return.
        "hasEventMode": "false",
        "mightReturnEarlyFromDoStep": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false",
        "providesIntermediateUpdate": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "maxOutputDerivativeOrder": "0",
        "providesEvaluateDiscreteStates": "false",
    },
    "ModelExchange": {
        **COMMON_CAPABILITIES,
        "needsCompletedIntegratorStep": "false",
        "providesEvaluateDiscreteStates": "false",
    },
}
#: The FMI 3.0 schema's defaults of the attributes above.
DEFAULTS = {name: "false" for name in itertools.chain(*CAPABILITIES.values())} | {
    "maxOutputDerivativeOrder": "0"}


@pytest.mark.parametrize("interface", CAPABILITIES)
def test_capabilities_are_those_docs_fmu_md_gives(fmi3_archive, interface):
    attributes = interface_attributes(fmi3_archive, interface)
    got = {name: attributes.get(name, DEFAULTS.get(name)) for name in CAPABILITIES[interface]}
    assert got == CAPABILITIES[interface]
    assert interface_attributes(fmi3_archive, "CoSimulation").get("fixedInternalStepSize") is None


# --- Terminals and the icon ----------------------------------------------------------------

def terminals_xml(fmi3_archive):
    with zipfile.ZipFile(fmi3_archive.path) as zipped:
        return etree.parse(io.BytesIO(zipped.read(TERMINALS)))


def test_terminals_file_is_valid_against_the_fmi3_schema(fmi3_archive):
    # fmpy 0.3.32 reads no terminals; it ships FMI 3.0's schema of the file.
    schema_file = (pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3"
                   / "fmi3TerminalsAndIcons.xsd")
    schema = etree.XMLSchema(file=str(schema_file))
    tree = terminals_xml(fmi3_archive)
    assert schema.validate(tree), [f"line {e.line}: {e.message}" for e in schema.error_log]
    assert tree.getroot().get("fmiVersion").startswith("3.")


def terminal_members(fmi3_archive) -> dict[str, list[tuple[str, str]]]:
    """terminal name -> [(variable, variableKind)] of its member variables."""
    return {t.get("name"): [(m.get("variableName"), m.get("variableKind"))
                            for m in t.iterfind("TerminalMemberVariable")]
            for t in terminals_xml(fmi3_archive).getroot().iter("Terminal")}


def test_terminals_group_the_drivers_commands_and_the_vehicles_motion(fmi3_archive):
    terminals = terminal_members(fmi3_archive)
    members = {name: {variable for variable, _ in m} for name, m in terminals.items()}
    # docs/fmu.md's groups: what a system builder connects.
    commands = {"delta", "F_B", "phi", "gear"}
    motion = {"x", "y", "psi", "v", "a_x", "a_y", "w_z"}
    assert commands in members.values(), members
    assert any(motion <= m and m <= set(STATES) | set(OUTPUTS) for m in members.values()), members
    # Every input is in a terminal: a system builder connects them all.
    inputs = {n for n, v in fmi3_archive.variables.items() if v.causality == "input"}
    assert inputs <= set().union(*members.values()), inputs - set().union(*members.values())
    for name, member_list in terminals.items():
        for variable, kind in member_list:
            assert variable in fmi3_archive.variables, f"terminal {name}: no variable {variable}"
            # FMI 3.0: a "signal" member is an input, output or (calculated) parameter.
            assert kind == "signal", (name, variable, kind)
            assert fmi3_archive.variables[variable].causality in \
                ("input", "output", "parameter", "calculatedParameter"), (name, variable)


def test_icon_is_a_png_of_at_least_100_pixels_square(fmi3_archive):
    from PIL import Image

    with zipfile.ZipFile(fmi3_archive.path) as zipped:
        image = Image.open(io.BytesIO(zipped.read(ICON)))
        image.load()
    assert image.format == "PNG"
    # FMI 3.0 recommends at least 100 x 100 pixels.
    assert min(image.size) >= 100, image.size


# --- The same numbers through both faces ------------------------------------------------------

def c_array(values, c_type=ctypes.c_double):
    return (c_type * len(values))(*values)


def right_hand_side(fmu, archive) -> dict:
    """Everything an importer's solver reads in continuous-time mode."""
    n = len(STATES)
    x, dx, nominals, z = (c_array([0.0] * n), c_array([0.0] * n), c_array([0.0] * n),
                          c_array([0.0] * len(EVENT_INDICATORS)))
    fmu.getContinuousStates(x, n)
    if archive.is_fmi3:
        fmu.getContinuousStateDerivatives(dx, n)
    else:
        fmu.getDerivatives(dx, n)
    fmu.getNominalsOfContinuousStates(nominals, n)
    fmu.getEventIndicators(z, len(EVENT_INDICATORS))
    reals = [name for name, v in archive.variables.items() if v.type in ("Real", "Float64")
             and v.causality != "independent"]
    return {"states": list(x), "derivatives": list(dx), "nominals": list(nominals),
            "event indicators": list(z), **get_reals(fmu, archive.variables, reals)}


def moved(point: dict) -> list[float]:
    """A second state vector near the point's, every state moved."""
    return [point.get(s, 0.0) + 0.01 * (k + 1) for k, s in enumerate(STATES)]


#: test_jacobians' operating points, with each tyre model.
EACH_POINT = pytest.mark.parametrize("tyre_name, point_name", list(itertools.product(TYRES, POINTS)))


@contextlib.contextmanager
def both_models(fmi2_archive, fmi3_archive, tyre_name, point_name):
    """An FMU2Model and an FMU3Model at the same operating point, in
    continuous-time mode at t = 0."""
    start = {**POINTS[point_name], "tyreModel": TYRES[tyre_name]}
    with model_opener(fmi2_archive)(start) as fmi2, model_opener(fmi3_archive)(start) as fmi3:
        yield fmi2, fmi3


def vrs(archive, variable_names) -> list[int]:
    return [archive.variables[n].valueReference for n in variable_names]


@EACH_POINT
def test_fmi3_model_exchange_gives_the_fmi2_right_hand_side_bit_for_bit(
        fmi2_archive, fmi3_archive, tyre_name, point_name):
    with both_models(fmi2_archive, fmi3_archive, tyre_name, point_name) as (fmi2, fmi3):
        seen = {}
        for when in ("at the start values", "at other states and t = 0.5 s"):
            if when != "at the start values":
                for fmu in (fmi2, fmi3):
                    fmu.setTime(0.5)
                    fmu.setContinuousStates(c_array(moved(POINTS[point_name])), len(STATES))
            seen[when] = (right_hand_side(fmi2, fmi2_archive), right_hand_side(fmi3, fmi3_archive))
    for when, (got2, got3) in seen.items():
        differing = {k: (got3[k], got2[k]) for k in got2 if got3[k] != got2[k]}
        assert not differing, f"{when}: FMI 3.0, FMI 2.0: {differing}"
    # The event indicators are variables too: read by value reference, the
    # same numbers as fmi3GetEventIndicators.
    for got in seen.values():
        assert [got[1][z] for z in EVENT_INDICATORS] == got[1]["event indicators"]


#: Model Exchange's unknowns and knowns of the Jacobian (test_jacobians').
ME_UNKNOWNS, ME_KNOWNS = DERIVATIVES + OUTPUTS, STATES + REAL_INPUTS


def jacobian(fmu, archive) -> np.ndarray:
    """d ME_UNKNOWNS / d ME_KNOWNS, one directional derivative per known."""
    return np.array([fmu.getDirectionalDerivative(vrs(archive, ME_UNKNOWNS), [vr], [1.0])
                     for vr in vrs(archive, ME_KNOWNS)]).T


def adjoint(fmu, archive, seed) -> np.ndarray:
    """J^T seed through fmi3GetAdjointDerivative (one seed per unknown, one
    sensitivity per known)."""
    return np.array(fmu.getAdjointDerivative(vrs(archive, ME_UNKNOWNS), vrs(archive, ME_KNOWNS),
                                             list(seed), nSensitivity=len(ME_KNOWNS)))


@EACH_POINT
def test_fmi3_directional_derivatives_are_the_fmi2_ones_and_the_adjoint_their_transpose(
        fmi2_archive, fmi3_archive, tyre_name, point_name):
    with both_models(fmi2_archive, fmi3_archive, tyre_name, point_name) as (fmi2, fmi3):
        j2 = jacobian(fmi2, fmi2_archive)
        j3 = jacobian(fmi3, fmi3_archive)
        np.testing.assert_array_equal(j3, j2)
        # Unit seeds: each adjoint is a row of J, exactly (the other terms
        # are products with 0).
        rows = np.array([adjoint(fmi3, fmi3_archive, seed) for seed in np.eye(len(ME_UNKNOWNS))])
        np.testing.assert_array_equal(rows, j3)
        # Random seeds: J u comes from one forward-mode pass seeded with u,
        # J^T v from the columns; v^T (J u) and (J^T v)^T u are the same
        # bilinear form rounded in two orders. Summing the 10 + 17 products
        # in turn costs each at most 27 eps of sum |v_i J_ij u_j|, so they
        # differ by at most twice that (measured: 3.2 eps of it at most, 20
        # seed pairs at each of the 14 points).
        generator = np.random.default_rng(sum(map(ord, tyre_name + point_name)))
        for _ in range(5):
            u = generator.standard_normal(len(ME_KNOWNS))
            v = generator.standard_normal(len(ME_UNKNOWNS))
            ju = np.array(fmi3.getDirectionalDerivative(
                vrs(fmi3_archive, ME_UNKNOWNS), vrs(fmi3_archive, ME_KNOWNS), list(u)))
            jtv = adjoint(fmi3, fmi3_archive, v)
            magnitude = np.abs(v) @ np.abs(j3) @ np.abs(u)
            bound = 2 * (len(ME_UNKNOWNS) + len(ME_KNOWNS)) * np.finfo(float).eps * magnitude
            assert abs(v @ ju - jtv @ u) <= bound, (v @ ju, jtv @ u, bound)


# --- The tyre model as an Enumeration, the gear as an Int32 -------------------------------------

#: A steering step large enough at 20 m/s for the two tyre laws to part.
CORNERING = [(0.0, {"delta": 0.04, "phi": 0.2})]


def test_tyre_model_set_as_enumeration_changes_the_trajectory_as_the_fmi2_integer_does(
        fmi2_archive, fmi3_archive):
    runs = {}
    for archive, tyre in itertools.product((fmi2_archive, fmi3_archive), (ref.AT, ref.PACEJKA)):
        runs[archive.version, tyre] = fmu_helpers.simulation(archive)(
            {"tyreModel": tyre}, CORNERING, stop_time=3.0, step=0.01, rtol=1e-8,
            output=["w_z", "a_y", "tyreModel"])
    for tyre in (ref.AT, ref.PACEJKA):
        fmi2, fmi3 = runs["2.0", tyre], runs["3.0", tyre]
        assert fmi3["tyreModel"].dtype == np.int64  # read through fmi3GetInt64
        assert set(fmi3["tyreModel"]) == {tyre}
        for name in ("time", "w_z", "a_y"):
            np.testing.assert_array_equal(fmi3[name], fmi2[name], err_msg=f"tyreModel {tyre}: {name}")
    # and the switch matters: the yaw rates part by tens of per cent (test_simulation)
    assert abs(runs["3.0", ref.AT]["w_z"][-1] - runs["3.0", ref.PACEJKA]["w_z"][-1]) > 0.02


def test_an_undefined_tyre_model_code_is_refused_as_in_fmi2(fmi2_archive, fmi3_archive, fmu_log):
    outcomes = {}
    for archive in (fmi2_archive, fmi3_archive):
        with instance_opener(archive)(initialise=False) as fmu:
            # In initialization mode, where a fixed parameter may be set and read.
            enter_initialization_mode(fmu, archive)
            LOG.clear()
            try:
                status = set_values(fmu, archive.variables, {"tyreModel": 3})["tyreModel"]
            except FMICallException as error:
                status = error.status
            tyre = archive.variables["tyreModel"].valueReference
            read = fmu.getInt64([tyre]) if archive.is_fmi3 else fmu.getInteger([tyre])
            outcomes[archive.version] = (status, read[0], [m for s, _, m in LOG if s > 0])
    # fmi2Status and fmi3Status number OK, Warning, Discard, Error alike.
    assert outcomes["3.0"][:2] == outcomes["2.0"][:2]
    assert outcomes["3.0"][0] > 0 and outcomes["3.0"][2], outcomes


def engine_speed(v, gear, params):
    """docs/model.md: w_mot = max(v * i_g(gear) * i_t / R, w_idle)."""
    return max(v * params[f"i_g{gear}"] * params["i_t"] / params["R"], params["w_idle"])


def test_gear_is_an_int32_input_that_shifts_at_a_communication_point(fmi3_archive, params):
    variables = fmi3_archive.variables
    with instance_opener(fmi3_archive)({"v": 20.0, "gear": 3}) as fmu:
        gear = variables["gear"].valueReference
        assert fmu.getInt32([gear]) == [3]
        fmu.doStep(0.0, 0.01)
        v = get_reals(fmu, variables, ["v"])["v"]
        fmu.setInt32([gear], [2])
        assert fmu.getInt32([gear]) == [2]
        # An output of the new gear at once (direct feedthrough).
        w_mot = get_reals(fmu, variables, ["w_mot"])["w_mot"]
        assert w_mot == pytest.approx(engine_speed(v, 2, params), rel=1e-14)
        assert w_mot > 1.4 * engine_speed(v, 3, params)  # i_g2 / i_g3 = 1.5


#: Setters of other types than gear's, and what the refusal must say: gear
#: is an Int32; the Int64 functions serve the Enumeration tyreModel only.
OTHER_SETTERS = {"fmi3SetInt64": (ctypes.c_int64, "Enumeration"),
                 "fmi3SetFloat64": (ctypes.c_double, "Int32"),
                 "fmi3SetUInt32": (ctypes.c_uint32, "Int32")}


@pytest.mark.parametrize("setter", OTHER_SETTERS)
def test_gear_through_another_types_setter_is_an_error_that_says_what_gear_is(
        fmi3_archive, fmu_log, setter):
    c_type, said = OTHER_SETTERS[setter]
    with instance_opener(fmi3_archive)() as fmu:
        LOG.clear()
        vr = c_array([fmi3_archive.variables["gear"].valueReference], ctypes.c_uint32)
        with pytest.raises(FMICallException) as raised:
            getattr(fmu, setter)(fmu.component, vr, 1, c_array([2], c_type), 1)
        assert raised.value.status == fmi3Error
        assert fmu.getInt32([fmi3_archive.variables["gear"].valueReference]) == [3]
    errors = [m for s, _, m in fmu_log if s == fmi3Error]
    assert any("gear" in m and said in m for m in errors), fmu_log


#: What fmi3InstantiateCoSimulation refuses: event mode and intermediate
#: updates, which the capabilities say this FMU does not provide.
REFUSED_REQUESTS = {
    "event mode": {"eventModeUsed": True},
    "intermediate variables": {"requiredIntermediateVariables": [12]},  # v
}


@pytest.mark.parametrize("request_name", [*REFUSED_REQUESTS, "scheduled execution"])
def test_what_the_capabilities_deny_is_refused_at_instantiation_with_a_logged_reason(
        fmi3_archive, fmu_log, request_name):
    from fmpy.fmi3 import FMU3ScheduledExecution, FMU3Slave

    kind = FMU3ScheduledExecution if request_name == "scheduled execution" else FMU3Slave
    fmu = kind(guid=fmi3_archive.model_description.guid, unzipDirectory=fmi3_archive.unzipdir,
               modelIdentifier="SingleTrack", instanceName="pytest")
    LOG.clear()
    try:
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate(loggingOn=True, logMessage=log_fmi3,
                            **REFUSED_REQUESTS.get(request_name, {}))
    finally:
        fmu.freeLibrary()
    assert [m for s, _, m in fmu_log if s >= fmi3Error], f"{request_name}: nothing logged"


def test_early_return_allowed_changes_nothing_since_the_fmu_never_returns_early(fmi3_archive):
    """earlyReturnAllowed only permits an early return; with
    mightReturnEarlyFromDoStep="false" every step runs to its end (fmpy
    raises if a step returns early when it is not allowed, and records the
    early time when it is)."""
    runs = {}
    for allowed in (False, True):
        runs[allowed] = result_as_dict(fmpy.simulate_fmu(
            fmi3_archive.unzipdir, model_description=fmi3_archive.model_description,
            stop_time=3.0, output_interval=0.01, input=input_signals(CORNERING, 3.0),
            early_return_allowed=allowed, output=list(STATES), **fmi3_archive.logger))
    assert len(runs[True]["time"]) == 301
    for name in ("time", *STATES):
        np.testing.assert_array_equal(runs[True][name], runs[False][name], err_msg=name)


def test_every_fmi3_float64_variable_reads_as_the_fmi2_real_after_a_step(
        fmi2_archive, fmi3_archive):
    start = {"v": 18.0, "delta": 0.03, "phi": 0.4, "gear": 3, "tyreModel": ref.AT}
    values = {}
    for archive in (fmi2_archive, fmi3_archive):
        with instance_opener(archive)(start) as fmu:
            fmu.doStep(0.0, 0.25)
            reals = [n for n, v in fmi2_archive.variables.items() if v.type == "Real"]
            values[archive.version] = get_reals(fmu, archive.variables, reals)
    differing = {n: (values["3.0"][n], values["2.0"][n]) for n in values["2.0"]
                 if values["3.0"][n] != values["2.0"][n] or math.isnan(values["2.0"][n])}
    assert not differing, f"FMI 3.0, FMI 2.0: {differing}"


# --- What FMI 3.0 has and this FMU has no use for ---------------------------------------------

def test_configuration_mode_is_an_error_since_there_are_no_structural_parameters(
        fmi3_archive, fmu_log):
    with instance_opener(fmi3_archive)(initialise=False) as fmu:
        with pytest.raises(FMICallException) as raised:
            fmu.enterConfigurationMode()
        assert raised.value.status == fmi3Error
    assert [m for s, _, m in fmu_log if s == fmi3Error], fmu_log


#: Types without variables in this FMU, with the C type of their values.
TYPES_WITHOUT_VARIABLES = {"Float32": ctypes.c_float, "Int8": ctypes.c_int8,
                           "UInt16": ctypes.c_uint16, "UInt64": ctypes.c_uint64,
                           "Boolean": ctypes.c_bool}


@pytest.mark.parametrize("kind", TYPES_WITHOUT_VARIABLES)
def test_a_type_without_variables_gets_an_empty_request_and_refuses_naming_the_variables_type(
        fmi3_archive, fmu_log, kind):
    c_type = TYPES_WITHOUT_VARIABLES[kind]
    v = fmi3_archive.variables["v"]
    with instance_opener(fmi3_archive)() as fmu:
        get, set_ = getattr(fmu, f"fmi3Get{kind}"), getattr(fmu, f"fmi3Set{kind}")
        nothing, no_values = (ctypes.c_uint32 * 0)(), (c_type * 0)()
        assert get(fmu.component, nothing, 0, no_values, 0) == 0  # fmi3OK
        assert set_(fmu.component, nothing, 0, no_values, 0) == 0
        vr, values = c_array([v.valueReference], ctypes.c_uint32), (c_type * 1)()
        for call in (get, set_):
            LOG.clear()
            with pytest.raises(FMICallException) as raised:
                call(fmu.component, vr, 1, values, 1)
            assert raised.value.status == fmi3Error
            errors = [m for s, _, m in LOG if s == fmi3Error]
            # v is a Float64: the message says so.
            assert any("Float64" in m for m in errors), LOG
        assert get_reals(fmu, fmi3_archive.variables, ["v"])["v"] == 20.0


@pytest.mark.parametrize("source, target", [("2.0", "3.0"), ("3.0", "2.0")])
def test_a_serialized_fmu_state_resumes_in_the_other_version_bit_for_bit(
        fmi2_archive, fmi3_archive, source, target):
    """The core serializes; both faces hand it the same bytes. A state taken
    in one version and resumed in the other continues as it would have."""
    archives = {"2.0": fmi2_archive, "3.0": fmi3_archive}
    start = {"v": 22.0, "delta": 0.03, "phi": 0.3, "gear": 4}
    with instance_opener(archives[source])(start) as first, \
            instance_opener(archives[target])() as second:
        first.doStep(0.0, 0.5)
        if source == "3.0":
            state = first.getFMUState()
            serialized = first.serializeFMUState(state)
            first.freeFMUState(state)
        else:
            state = first.getFMUstate()
            serialized = first.serializeFMUstate(state)
            first.freeFMUstate(state)
        if target == "3.0":
            restored = second.deserializeFMUState(serialized)
            second.setFMUState(restored)
            second.freeFMUState(restored)
        else:
            restored = second.deSerializeFMUstate(serialized)
            second.setFMUstate(restored)
            second.freeFMUstate(restored)
        for fmu in (first, second):
            fmu.doStep(0.5, 0.5)
        reals = [n for n, v in fmi2_archive.variables.items() if v.type == "Real"]
        assert get_reals(second, archives[target].variables, reals) == \
            get_reals(first, archives[source].variables, reals)
