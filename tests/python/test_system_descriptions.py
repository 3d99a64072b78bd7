"""The system descriptions of the car and the driver, as the masters read
them: the SSP archives `LaneChange.ssp` and `Track.ssp` (SSP 1.0) and the
OSP files `LaneChange/OspSystemStructure.xml` and `Track/OspSystemStructure.xml`
that `cargo xtask fmu` writes into `target/system/` (`SINGLETRACK_SYSTEMS`
points the tests at another folder).

Checked here, without simulating: each file against its schema (the SSP
1.0 schemas that fmpy ships; OSP's OspSystemStructure.xsd as libcosim
validates with it, from the library libcosimpy ships); every connector's
type, kind and unit against the variable of the FMU it belongs to, in that
FMU's own model description; the connections are those of the system (the
car's motion to the driver, the driver's commands to the car), each input
of an FMU that the other drives fed exactly once and no connector left
unfed; every parameter of both FMUs bound, with the maneuver's values; and
what OMSimulator requires of an SSP: identifiers as the names of the SSD,
its system and components, its `org.openmodelica` annotation with a
fixed-step master on the system, and the prefixes `ssd:`, `ssc:`, `ssv:`,
`oms:` written literally (it matches element names, not namespaces).
"""

from __future__ import annotations

import io
import os
import pathlib
import re
import zipfile

import pytest
from lxml import etree

import fmpy

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_SYSTEMS = REPO / "target" / "system"

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
SSB = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary"
OSP = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
#: The prefix each namespace must be written with (OMSimulator and libcosim
#: match the literal element names).
PREFIXES = {SSD: "ssd", SSC: "ssc", SSV: "ssv", SSM: "ssm", SSB: "ssb"}
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}

#: The two FMUs of every system: component name -> archive file name.
FMUS = {"car": "SingleTrack.fmu", "driver": "SingleTrackDriver.fmu"}

#: The connections of the system, output -> input (docs/driver.md, "Variables").
CONNECTIONS = {
    ("car", "x", "driver", "x"), ("car", "y", "driver", "y"),
    ("car", "psi", "driver", "psi"), ("car", "v", "driver", "v"),
    ("car", "w_mot", "driver", "w_mot"),
    ("driver", "delta", "car", "delta"), ("driver", "phi", "car", "phi"),
    ("driver", "F_B", "car", "F_B"), ("driver", "gear", "car", "gear"),
}

#: The maneuvers: the values that replace the FMUs' start values, and the
#: stop time. The car starts at 80 km/h.
MANEUVERS = {
    "LaneChange": {
        "car": {"x": -30.0, "y": 0.0, "psi": 0.0, "v": 22.2222},
        "driver": {"course": 1, "gear_start": 4},
        "stop_time": 9.0,
    },
    "Track": {
        "car": {"x": 0.0, "y": 0.0, "psi": 0.0, "v": 22.2222},
        "driver": {"course": 2, "gear_start": 4},
        "stop_time": 60.0,
    },
}
#: The communication step of the systems.
STEP = 0.01

#: OMSimulator's identifiers (ComRef::isValidIdent).
IDENTIFIER = re.compile(r"^[a-zA-Z][a-zA-Z0-9_-]*$")


def systems_folder() -> pathlib.Path:
    return pathlib.Path(os.environ.get("SINGLETRACK_SYSTEMS", DEFAULT_SYSTEMS))


def require(path: pathlib.Path) -> pathlib.Path:
    if not path.is_file():
        pytest.fail(f"{path} not found: `cargo xtask fmu` writes it (or point "
                    f"SINGLETRACK_SYSTEMS at the folder that holds it)", pytrace=False)
    return path


def unit_of(variable):
    if variable.unit is not None:
        return variable.unit
    return getattr(variable.declaredType, "unit", None) if variable.declaredType else None


def value_of(variable, text):
    """The value `text` as the type of `variable` reads it."""
    return int(text) if variable.type in ("Integer", "Int32") else float(text)


class FmuFacts:
    """What a system's check needs of one FMU: its variables by name and
    its unit definitions, from its own model description."""

    def __init__(self, source):
        md = fmpy.read_model_description(source)
        self.variables = {v.name: v for v in md.modelVariables}
        self.units = {u.name: u for u in md.unitDefinitions}

    def parameters(self) -> dict:
        return {n: v for n, v in self.variables.items() if v.causality == "parameter"}

    def inputs(self) -> set:
        return {n for n, v in self.variables.items() if v.causality == "input"}


def expected_bindings(maneuver: str, component: str, fmu: FmuFacts) -> dict:
    """Every parameter with its start value, the maneuver's values replacing
    them, and the car's initial state."""
    values = {n: value_of(v, v.start) for n, v in fmu.parameters().items()}
    values.update(MANEUVERS[maneuver][component])
    return values


# --- The SSP archives ------------------------------------------------------------------

class Ssp:
    def __init__(self, path: pathlib.Path, tmp: pathlib.Path):
        self.path = path
        with zipfile.ZipFile(path) as archive:
            self.names = set(archive.namelist())
            self.text = archive.read("SystemStructure.ssd")
            self.fmus = {}
            for component, file in FMUS.items():
                target = tmp / file
                target.write_bytes(archive.read(f"resources/{file}"))
                self.fmus[component] = FmuFacts(str(target))
        self.root = etree.fromstring(self.text)
        self.system = self.root.find("ssd:System", NS)
        self.components = {c.get("name"): c for c in self.system.find("ssd:Elements", NS)}


@pytest.fixture(scope="module", params=sorted(MANEUVERS))
def ssp(request, tmp_path_factory) -> tuple[str, Ssp]:
    name = request.param
    path = require(systems_folder() / f"{name}.ssp")
    return name, Ssp(path, tmp_path_factory.mktemp(f"ssp_{name}"))


def ssp_schema() -> etree.XMLSchema:
    """The SSP 1.0 schemas of fmpy, joined so that an inline ssv:ParameterSet
    (which the SSD's schema admits as lax xs:any content) is checked too."""
    folder = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema"
    imports = "".join(
        f'<xs:import namespace="{ns}" schemaLocation="{(folder / file).as_uri()}"/>'
        for ns, file in ((SSD, "SystemStructureDescription.xsd"),
                         (SSV, "SystemStructureParameterValues.xsd"),
                         (SSM, "SystemStructureParameterMapping.xsd"),
                         (SSB, "SystemStructureSignalDictionary.xsd")))
    wrapper = f'<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema">{imports}</xs:schema>'
    return etree.XMLSchema(etree.fromstring(wrapper.encode()))


def test_ssd_validates_against_the_ssp_1_0_schemas(ssp):
    _, system = ssp
    schema = ssp_schema()
    document = etree.parse(io.BytesIO(system.text))
    assert schema.validate(document), schema.error_log
    assert system.root.get("version") == "1.0"
    # The inline parameter sets were checked against their schema, not skipped.
    assert system.root.findall(".//ssv:ParameterSet", NS)


def test_ssp_archive_holds_the_ssd_and_both_fmus(ssp):
    _, system = ssp
    assert {"SystemStructure.ssd", *(f"resources/{f}" for f in FMUS.values())} <= system.names
    assert set(system.components) == set(FMUS)
    for name, component in system.components.items():
        assert component.tag == f"{{{SSD}}}Component"
        assert component.get("type") == "application/x-fmu-sharedlibrary"
        assert component.get("source") == f"resources/{FMUS[name]}"


def test_every_connector_has_the_type_kind_and_unit_of_its_fmu_variable(ssp):
    _, system = ssp
    declared_units = {u.get("name"): u for u in system.root.findall("ssd:Units/ssc:Unit", NS)}
    for name, component in system.components.items():
        fmu = system.fmus[name]
        connectors = component.findall("ssd:Connectors/ssd:Connector", NS)
        assert connectors, name
        for connector in connectors:
            what = f"{name}.{connector.get('name')}"
            variable = fmu.variables.get(connector.get("name"))
            assert variable is not None, f"{what}: not a variable of {FMUS[name]}"
            assert connector.get("kind") == variable.causality, what
            (type_element,) = list(connector)
            assert etree.QName(type_element).localname == variable.type, what
            unit = unit_of(variable)
            assert type_element.get("unit") == unit, what
            if unit is None:
                continue
            # The SSD declares the unit with the FMU's base unit.
            assert unit in declared_units, f"{what}: unit {unit} not in ssd:Units"
            (base,) = declared_units[unit].findall("ssc:BaseUnit", NS)
            fmu_base = fmu.units[unit].baseUnit
            for exponent in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                assert int(base.get(exponent, "0")) == int(getattr(fmu_base, exponent, 0) or 0), (
                    f"{what}: unit {unit}, exponent of {exponent}")
            assert float(base.get("factor", "1")) == float(getattr(fmu_base, "factor", 1.0) or 1.0)
            assert float(base.get("offset", "0")) == float(getattr(fmu_base, "offset", 0.0) or 0.0)


def ssp_connections(system: Ssp) -> list[tuple[str, str, str, str]]:
    return [(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
             c.get("endConnector"))
            for c in system.system.findall("ssd:Connections/ssd:Connection", NS)]


def check_connections(connections, fmus: dict):
    """The connections are the system's, each once; each input of an FMU
    that the other drives is fed exactly once, output to input, with equal
    types and units on both ends."""
    assert len(connections) == len(set(connections)), connections
    assert set(connections) == CONNECTIONS
    fed = {}
    for start, output, end, input_ in connections:
        out_variable = fmus[start].variables[output]
        in_variable = fmus[end].variables[input_]
        assert out_variable.causality == "output", (start, output)
        assert in_variable.causality == "input", (end, input_)
        assert (out_variable.type, unit_of(out_variable)) == (in_variable.type, unit_of(in_variable))
        fed[(end, input_)] = fed.get((end, input_), 0) + 1
    assert all(count == 1 for count in fed.values()), fed
    # Every input of the driver is the car's; of the car's inputs, all but
    # the side wind come from the driver.
    assert {i for c, i in fed if c == "driver"} == fmus["driver"].inputs()
    assert {i for c, i in fed if c == "car"} == fmus["car"].inputs() - {"v_wind"}


def test_connections_feed_every_driven_input_exactly_once(ssp):
    _, system = ssp
    check_connections(ssp_connections(system), system.fmus)
    # fmpy's SSP runner fails on a connector nothing feeds: every declared
    # connector is an end of a connection, and every end a declared connector.
    ends = {(s, o) for s, o, _, _ in ssp_connections(system)} | {
        (e, i) for _, _, e, i in ssp_connections(system)}
    declared = {(name, c.get("name")) for name, component in system.components.items()
                for c in component.findall("ssd:Connectors/ssd:Connector", NS)}
    assert declared == ends


def ssp_bindings(component) -> dict:
    """The inline parameter values of a component's bindings: name -> (type, text)."""
    values = {}
    bindings = component.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
    assert bindings, component.get("name")
    for binding in bindings:
        assert binding.get("source") in (None, ""), "the values are inline"
        for parameter in binding.findall(
                "ssd:ParameterValues/ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
            (value,) = list(parameter)
            name = parameter.get("name")
            assert name not in values, f"{name} bound twice"
            values[name] = (etree.QName(value).localname, value.get("value"))
    return values


def check_bindings(maneuver: str, component: str, fmu: FmuFacts, bound: dict):
    expected = expected_bindings(maneuver, component, fmu)
    assert set(bound) == set(expected), (
        f"{component}: unbound {sorted(set(expected) - set(bound))}, "
        f"not parameters {sorted(set(bound) - set(expected))}")
    for name, (kind, text) in bound.items():
        variable = fmu.variables[name]
        assert kind == ("Integer" if variable.type in ("Integer", "Int32") else "Real"), name
        assert value_of(variable, text) == expected[name], f"{component}.{name} = {text}"


def test_every_parameter_of_both_fmus_has_a_binding_with_the_maneuver_s_value(ssp):
    maneuver, system = ssp
    for name, component in system.components.items():
        check_bindings(maneuver, name, system.fmus[name], ssp_bindings(component))


def test_default_experiment_is_the_maneuver_s(ssp):
    maneuver, system = ssp
    (experiment,) = system.root.findall("ssd:DefaultExperiment", NS)
    assert float(experiment.get("startTime", "0")) == 0.0
    assert float(experiment.get("stopTime")) == MANEUVERS[maneuver]["stop_time"]


def test_omsimulator_s_requirements_hold(ssp):
    """Identifiers as names, the org.openmodelica annotation of the system
    with a fixed-step master (oms-ma) at the system's step, and the
    prefixes written literally."""
    maneuver, system = ssp
    text = system.text.decode("utf-8")
    for element in (system.root, system.system, *system.components.values()):
        assert IDENTIFIER.match(element.get("name")), element.get("name")
    assert system.root.get("name") == system.system.get("name") == maneuver
    annotations = [a for a in system.system.findall("ssd:Annotations/ssc:Annotation", NS)
                   if a.get("type") == "org.openmodelica"]
    assert len(annotations) == 1
    masters = [m for m in annotations[0].iter()
               if isinstance(m.tag, str) and m.prefix == "oms" and
               etree.QName(m).localname == "FixedStepMaster"]
    assert len(masters) == 1
    master = masters[0]
    path = [master.getparent().getparent(), master.getparent(), master]
    assert [f"{e.prefix}:{etree.QName(e).localname}" for e in path] == [
        "oms:Annotations", "oms:SimulationInformation", "oms:FixedStepMaster"]
    assert path[0].getparent() is annotations[0]
    assert master.get("description") == "oms-ma"
    assert float(master.get("stepSize")) == STEP
    # Every element of an SSP namespace carries its standard prefix, as the
    # text shows it.
    for element in system.root.iter():
        if not isinstance(element.tag, str):
            continue
        namespace = etree.QName(element).namespace
        if namespace in PREFIXES:
            assert element.prefix == PREFIXES[namespace], element.tag
    assert text.lstrip().split("?>", 1)[-1].lstrip().startswith("<ssd:SystemStructureDescription")
    assert "<ssd:System " in text and "<ssc:Annotation " in text and "<oms:FixedStepMaster " in text


# --- The OSP files -------------------------------------------------------------------

def osp_schema() -> etree.XMLSchema:
    """OspSystemStructure.xsd as libcosim validates with it: libcosim embeds
    the schema in its library, which libcosimpy ships; read from there, it is
    the very schema of the master that loads these files."""
    import libcosimpy
    library = pathlib.Path(libcosimpy.__file__).parent / "libcosimc"
    candidates = sorted(library.glob("*cosimc*.so*")) + sorted(library.glob("*cosimc*.dll")) + \
        sorted(library.glob("*cosimc*.dylib"))
    assert candidates, f"no libcosimc library in {library}"
    data = candidates[0].read_bytes()
    marker = f'targetNamespace="{OSP}"'.encode()
    at = data.find(marker)
    assert at >= 0, f"{candidates[0]} embeds no OspSystemStructure schema"
    start = data.rfind(b"<?xml", 0, at)
    end = data.find(b"</xs:schema>", at) + len(b"</xs:schema>")
    text = data[start:end]
    assert b"\0" not in text
    return etree.XMLSchema(etree.fromstring(text))


class OspFile:
    def __init__(self, path: pathlib.Path):
        self.path = path
        self.document = etree.parse(str(path))
        self.root = self.document.getroot()
        self.ns = {"osp": OSP}
        self.simulators = {s.get("name"): s for s in
                           self.root.findall("osp:Simulators/osp:Simulator", self.ns)}
        self.fmus = {name: FmuFacts(str(require(path.parent / FMUS[name])))
                     for name in FMUS}


@pytest.fixture(scope="module", params=sorted(MANEUVERS))
def osp(request) -> tuple[str, OspFile]:
    name = request.param
    return name, OspFile(require(systems_folder() / name / "OspSystemStructure.xml"))


def test_osp_file_validates_against_libcosim_s_schema(osp):
    _, system = osp
    schema = osp_schema()
    assert schema.validate(system.document), schema.error_log


def test_osp_simulators_are_the_two_fmus_beside_the_file(osp):
    maneuver, system = osp
    assert {name: s.get("source") for name, s in system.simulators.items()} == FMUS
    assert float(system.root.findtext("osp:BaseStepSize", namespaces=system.ns)) == STEP
    end = system.root.findtext("osp:EndTime", namespaces=system.ns)
    if end is not None:
        assert float(end) == MANEUVERS[maneuver]["stop_time"]


def test_osp_connections_feed_every_driven_input_exactly_once(osp):
    _, system = osp
    connections = []
    for connection in system.root.findall("osp:Connections/*", system.ns):
        assert etree.QName(connection).localname == "VariableConnection"
        first, second = connection.findall("osp:Variable", system.ns)
        connections.append((first.get("simulator"), first.get("name"),
                            second.get("simulator"), second.get("name")))
    check_connections(connections, system.fmus)


def test_every_parameter_of_both_fmus_has_an_initial_value_with_the_maneuver_s_value(osp):
    maneuver, system = osp
    for name, simulator in system.simulators.items():
        bound = {}
        for initial in simulator.findall("osp:InitialValues/osp:InitialValue", system.ns):
            (value,) = list(initial)
            assert initial.get("variable") not in bound
            bound[initial.get("variable")] = (etree.QName(value).localname, value.get("value"))
        check_bindings(maneuver, name, system.fmus[name], bound)
