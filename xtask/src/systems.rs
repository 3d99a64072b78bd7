//! The car and the driver as systems that co-simulation masters load:
//! `target/system/LaneChange.ssp` and `Track.ssp` (SSP 1.0), and
//! `LaneChange/OspSystemStructure.xml` and `Track/OspSystemStructure.xml`
//! (the Open Simulation Platform's format, libcosim), each with the two FMI
//! 2.0 FMUs beside it.
//!
//! Everything about a variable comes from the model descriptions packed in
//! the archives: a connector's type and unit, which end is an output and
//! which an input, every parameter and its start value. A connection that
//! names a variable the model description lacks, or joins two of different
//! type or unit, fails the xtask naming it.
//!
//! What the masters need, as their sources read it:
//!
//! - **SSP, every master**: the prefixes `ssd:`, `ssc:`, `ssv:` written
//!   literally (OMSimulator and libcosim match element names, not
//!   namespaces); components `car` and `driver` of type
//!   `application/x-fmu-sharedlibrary` with `source="resources/…fmu"`; only
//!   connected connectors (fmpy's runner fails on an input connector that
//!   nothing feeds, so the car's side wind `v_wind` is not one); the
//!   parameters as inline `ssd:ParameterBindings` of each component, in an
//!   `ssv:ParameterSet` with a `name` (libcosim reads the attribute
//!   unconditionally).
//! - **OMSimulator**: identifiers as the names of the SSD, the system and
//!   the components, and on the system its `org.openmodelica` annotation,
//!   `oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster` with
//!   `description="oms-ma"` and the `stepSize` (without one it makes no
//!   weakly coupled system).
//! - **libcosim**: its step size from the `com.opensimulationplatform`
//!   annotation of `ssd:DefaultExperiment`,
//!   `osp:Algorithm/osp:FixedStepAlgorithm baseStepSize`; it applies only
//!   values of parameters and inputs from a parameter set (it warns on the
//!   car's initial states `x`, `y`, `psi`, `v`, which are outputs, and keeps
//!   their start values; its OSP file sets them).
//! - **OSP**: `OspSystemStructure` version 0.1 in its namespace,
//!   `StartTime`, `EndTime`, `BaseStepSize`, `Algorithm`, `Simulators`
//!   with `InitialValues`, `Connections` of `VariableConnection`s, in the
//!   order of its schema.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use crate::model_description::{ModelDescription, ScalarVariable};
use crate::package::{self, Entry};
use crate::workspace::Workspace;

/// The variable through which the tests find `target/system/`.
pub const SYSTEMS_VARIABLE: &str = "SINGLETRACK_SYSTEMS";

/// The communication step of every system, in seconds.
pub const STEP_SIZE: &str = "0.01";

/// A start value, as its text in the system description.
#[derive(Clone, Copy)]
pub enum Value {
    Real(&'static str),
    Integer(&'static str),
}

/// One system: the scenario the car and the driver run together.
pub struct Scenario {
    /// The name of the archive, the folder, the SSD and its system: an
    /// identifier, as OMSimulator requires.
    pub name: &'static str,
    pub description: &'static str,
    pub stop_time: &'static str,
    /// Values that replace the car's start values: its initial state.
    pub car: &'static [(&'static str, Value)],
    /// Values that replace the driver's parameters' defaults.
    pub driver: &'static [(&'static str, Value)],
}

/// The car's initial state at 80 km/h, heading along x.
const SPEED: Value = Value::Real("22.2222");

/// The systems `cargo xtask fmu` writes.
pub const SCENARIOS: [Scenario; 2] = [
    Scenario {
        name: "LaneChange",
        description: "The ISO 3888-1 double lane change at 80 km/h: the driver FMU steers the \
                      car FMU through the cones",
        stop_time: "9",
        car: &[
            ("x", Value::Real("-30")),
            ("y", Value::Real("0")),
            ("psi", Value::Real("0")),
            ("v", SPEED),
        ],
        driver: &[
            ("course", Value::Integer("1")),
            ("gear_start", Value::Integer("4")),
        ],
    },
    Scenario {
        name: "Track",
        description: "A lap of the closed track: the driver FMU steers, accelerates, brakes and \
                      shifts the car FMU around curves of four radii",
        stop_time: "60",
        car: &[
            ("x", Value::Real("0")),
            ("y", Value::Real("0")),
            ("psi", Value::Real("0")),
            ("v", SPEED),
        ],
        driver: &[
            ("course", Value::Integer("2")),
            ("gear_start", Value::Integer("4")),
        ],
    },
];

/// The component names, as the systems and the tests call them.
pub const CAR: &str = "car";
pub const DRIVER: &str = "driver";

/// Every connection, from an output to an input: the car's motion to the
/// driver, the driver's commands to the car.
pub const CONNECTIONS: [(&str, &str, &str, &str); 9] = [
    (CAR, "x", DRIVER, "x"),
    (CAR, "y", DRIVER, "y"),
    (CAR, "psi", DRIVER, "psi"),
    (CAR, "v", DRIVER, "v"),
    (CAR, "w_mot", DRIVER, "w_mot"),
    (DRIVER, "delta", CAR, "delta"),
    (DRIVER, "phi", CAR, "phi"),
    (DRIVER, "F_B", CAR, "F_B"),
    (DRIVER, "gear", CAR, "gear"),
];

const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
const OSP_SSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
const OSP: &str = "http://opensimulationplatform.com/MSMI/OSPSystemStructure";

/// One FMU in a system.
pub struct Component<'a> {
    pub name: &'static str,
    /// The FMU's file name: `SingleTrack.fmu`.
    pub file: String,
    pub description: &'a ModelDescription,
}

/// A value a system sets: the variable's name, its type (`Real`,
/// `Integer`) and the value's text.
struct Binding {
    name: String,
    kind: &'static str,
    value: String,
}

impl Value {
    fn kind_and_text(self) -> (&'static str, &'static str) {
        match self {
            Value::Real(text) => ("Real", text),
            Value::Integer(text) => ("Integer", text),
        }
    }
}

/// A connector: a connected variable of a component.
struct Connector {
    name: String,
    kind: &'static str,
    /// `Real` or `Integer`, and a Real's unit.
    type_name: String,
    unit: Option<String>,
}

/// A scenario with both components, checked against their model
/// descriptions.
pub struct System<'a> {
    scenario: &'a Scenario,
    components: [Component<'a>; 2],
    connectors: [Vec<Connector>; 2],
    parameters: [Vec<Binding>; 2],
    /// Every unit a connector uses, with its base unit's attributes.
    units: BTreeMap<String, Vec<(String, String)>>,
}

/// Reads the model descriptions of the packed archives and writes every
/// system of [`SCENARIOS`] into `target/system/`; returns what it wrote.
pub fn write_systems(
    workspace: &Workspace,
    car_fmu: &Path,
    driver_fmu: &Path,
) -> Result<Vec<PathBuf>, String> {
    let read_description = |archive: &Path| -> Result<ModelDescription, String> {
        let xml = package::read_entry(archive, "modelDescription.xml")?;
        ModelDescription::parse(&String::from_utf8_lossy(&xml))
            .map_err(|error| format!("{}: {error}", archive.display()))
    };
    let car_description = read_description(car_fmu)?;
    let driver_description = read_description(driver_fmu)?;
    let file_name = |archive: &Path| -> Result<String, String> {
        archive
            .file_name()
            .map(|name| name.to_string_lossy().into_owned())
            .ok_or(format!("{} names no file", archive.display()))
    };
    let car_bytes = package::read(car_fmu)?;
    let driver_bytes = package::read(driver_fmu)?;
    let folder = workspace.systems_dir();
    let mut written = Vec::new();
    for scenario in &SCENARIOS {
        let components = [
            Component {
                name: CAR,
                file: file_name(car_fmu)?,
                description: &car_description,
            },
            Component {
                name: DRIVER,
                file: file_name(driver_fmu)?,
                description: &driver_description,
            },
        ];
        let system = System::new(scenario, components)?;
        let ssp = folder.join(format!("{}.ssp", scenario.name));
        package::write_archive(
            &ssp,
            &[
                Entry::file("SystemStructure.ssd", system.ssd().into_bytes()),
                Entry::file(
                    &format!("resources/{}", system.components[0].file),
                    car_bytes.clone(),
                ),
                Entry::file(
                    &format!("resources/{}", system.components[1].file),
                    driver_bytes.clone(),
                ),
            ],
        )?;
        written.push(ssp);
        let osp_folder = folder.join(scenario.name);
        let osp = osp_folder.join("OspSystemStructure.xml");
        package::write_file(&osp, system.osp().as_bytes())?;
        for (component, bytes) in system.components.iter().zip([&car_bytes, &driver_bytes]) {
            package::write_file(&osp_folder.join(&component.file), bytes)?;
        }
        written.push(osp);
    }
    // A folder left from an earlier run holds nothing else.
    let _ = fs::remove_dir_all(folder.join("unpacked"));
    Ok(written)
}

impl<'a> System<'a> {
    /// The system of `scenario` with `components` (the car, then the
    /// driver): checks every connection and every value against the model
    /// descriptions.
    pub fn new(scenario: &'a Scenario, components: [Component<'a>; 2]) -> Result<Self, String> {
        let index = |name: &str| {
            components
                .iter()
                .position(|component| component.name == name)
                .ok_or(format!(
                    "no component {name} in the system {}",
                    scenario.name
                ))
        };
        let mut connectors: [Vec<Connector>; 2] = [Vec::new(), Vec::new()];
        let mut units = BTreeMap::new();
        for (start_element, start, end_element, end) in CONNECTIONS {
            let (from, to) = (index(start_element)?, index(end_element)?);
            let output = variable(&components[from], start)?;
            let input = variable(&components[to], end)?;
            let what = format!("the connection {start_element}.{start} -> {end_element}.{end}");
            for (variable, component, causality) in [
                (output, &components[from], "output"),
                (input, &components[to], "input"),
            ] {
                if variable.causality != causality {
                    return Err(format!(
                        "{what}: {}.{} has causality \"{}\" in {}'s model description; it \
                         must be an {causality}",
                        component.name, variable.name, variable.causality, component.file
                    ));
                }
            }
            let from_connector = connector(&components[from], output)?;
            let to_connector = connector(&components[to], input)?;
            if (&from_connector.type_name, &from_connector.unit)
                != (&to_connector.type_name, &to_connector.unit)
            {
                return Err(format!(
                    "{what} joins a {} {:?} to a {} {:?}: both ends need the same type and \
                     unit",
                    from_connector.type_name,
                    from_connector.unit,
                    to_connector.type_name,
                    to_connector.unit
                ));
            }
            for (at, connector) in [(from, from_connector), (to, to_connector)] {
                if let Some(unit) = &connector.unit {
                    let base = base_unit(&components[at], unit)?;
                    match units.get(unit) {
                        Some(known) if *known != base => {
                            return Err(format!(
                                "the unit \"{unit}\" has different base units in the two model \
                                 descriptions: {known:?} and {base:?}"
                            ));
                        }
                        _ => {
                            units.insert(unit.clone(), base);
                        }
                    }
                }
                connectors[at].push(connector);
            }
        }
        let overrides = [scenario.car, scenario.driver];
        let mut parameters: [Vec<Binding>; 2] = [Vec::new(), Vec::new()];
        for (at, component) in components.iter().enumerate() {
            parameters[at] = parameter_values(component, overrides[at])?;
        }
        Ok(System {
            scenario,
            components,
            connectors,
            parameters,
            units,
        })
    }

    /// The scenario the system runs.
    pub fn scenario(&self) -> &Scenario {
        self.scenario
    }

    /// The values the system sets on the component at `index` (0 the car,
    /// 1 the driver) before its initialisation: name, type (`Real`,
    /// `Integer`) and the value's text.
    pub fn values(&self, index: usize) -> impl Iterator<Item = (&str, &str, &str)> {
        self.parameters[index]
            .iter()
            .map(|binding| (binding.name.as_str(), binding.kind, binding.value.as_str()))
    }

    /// `SystemStructure.ssd`.
    pub fn ssd(&self) -> String {
        let scenario = self.scenario;
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            out,
            "<ssd:SystemStructureDescription xmlns:ssc=\"{SSC}\" xmlns:ssd=\"{SSD}\" \
             xmlns:ssv=\"{SSV}\" xmlns:oms=\"{OMS}\" xmlns:osp=\"{OSP_SSP}\" name=\"{}\" \
             version=\"1.0\" generationTool=\"cargo xtask fmu\">",
            scenario.name
        );
        let _ = writeln!(
            out,
            "  <ssd:System name=\"{}\" description=\"{}\">",
            scenario.name,
            escape(scenario.description)
        );
        out.push_str("    <ssd:Elements>\n");
        for (at, component) in self.components.iter().enumerate() {
            let _ = writeln!(
                out,
                "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
                 source=\"resources/{}\">",
                component.name,
                escape(&component.file)
            );
            out.push_str("        <ssd:Connectors>\n");
            for connector in &self.connectors[at] {
                let unit = connector
                    .unit
                    .as_ref()
                    .map(|unit| format!(" unit=\"{}\"", escape(unit)))
                    .unwrap_or_default();
                let _ = writeln!(
                    out,
                    "          <ssd:Connector name=\"{}\" kind=\"{}\"><ssc:{}{unit}/></ssd:Connector>",
                    escape(&connector.name),
                    connector.kind,
                    connector.type_name
                );
            }
            out.push_str("        </ssd:Connectors>\n");
            out.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n");
            out.push_str("            <ssd:ParameterValues>\n");
            let _ = writeln!(
                out,
                "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">",
                component.name
            );
            out.push_str("                <ssv:Parameters>\n");
            for Binding { name, kind, value } in &self.parameters[at] {
                let _ = writeln!(
                    out,
                    "                  <ssv:Parameter name=\"{}\"><ssv:{kind} value=\"{}\"/></ssv:Parameter>",
                    escape(name),
                    escape(value)
                );
            }
            out.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
            out.push_str("            </ssd:ParameterValues>\n");
            out.push_str("          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
            out.push_str("      </ssd:Component>\n");
        }
        out.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
        for (start_element, start, end_element, end) in CONNECTIONS {
            let _ = writeln!(
                out,
                "      <ssd:Connection startElement=\"{start_element}\" startConnector=\"{start}\" \
                 endElement=\"{end_element}\" endConnector=\"{end}\"/>"
            );
        }
        out.push_str("    </ssd:Connections>\n");
        // OMSimulator's system: a weakly coupled one with its fixed-step
        // master ("oms-ma"), read from this annotation of the system.
        out.push_str(
            "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        \
             <oms:Annotations>\n          <oms:SimulationInformation>\n",
        );
        let _ = writeln!(
            out,
            "            <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{STEP_SIZE}\" \
             relativeTolerance=\"1e-4\"/>"
        );
        out.push_str(
            "          </oms:SimulationInformation>\n        </oms:Annotations>\n      \
             </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:System>\n",
        );
        out.push_str("  <ssd:Units>\n");
        for (unit, base) in &self.units {
            let attributes: String = base
                .iter()
                .map(|(name, value)| format!(" {name}=\"{}\"", escape(value)))
                .collect();
            let _ = writeln!(
                out,
                "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attributes}/></ssc:Unit>",
                escape(unit)
            );
        }
        out.push_str("  </ssd:Units>\n");
        // libcosim's step: the fixed-step algorithm of its annotation.
        let _ = writeln!(
            out,
            "  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\">\n    <ssd:Annotations>\n      \
             <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\n          \
             <osp:FixedStepAlgorithm baseStepSize=\"{STEP_SIZE}\"/>\n        </osp:Algorithm>\n      \
             </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>",
            scenario.stop_time
        );
        out.push_str("</ssd:SystemStructureDescription>\n");
        out
    }

    /// `OspSystemStructure.xml`, with the FMUs beside it.
    pub fn osp(&self) -> String {
        let scenario = self.scenario;
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(out, "<OspSystemStructure xmlns=\"{OSP}\" version=\"0.1\">");
        let _ = writeln!(out, "  <StartTime>0</StartTime>");
        let _ = writeln!(out, "  <EndTime>{}</EndTime>", scenario.stop_time);
        let _ = writeln!(out, "  <BaseStepSize>{STEP_SIZE}</BaseStepSize>");
        out.push_str("  <Algorithm>fixedStep</Algorithm>\n  <Simulators>\n");
        for (at, component) in self.components.iter().enumerate() {
            let _ = writeln!(
                out,
                "    <Simulator name=\"{}\" source=\"{}\">\n      <InitialValues>",
                component.name,
                escape(&component.file)
            );
            for Binding { name, kind, value } in &self.parameters[at] {
                let _ = writeln!(
                    out,
                    "        <InitialValue variable=\"{}\"><{kind} value=\"{}\"/></InitialValue>",
                    escape(name),
                    escape(value)
                );
            }
            out.push_str("      </InitialValues>\n    </Simulator>\n");
        }
        out.push_str("  </Simulators>\n  <Connections>\n");
        for (start_element, start, end_element, end) in CONNECTIONS {
            let _ = writeln!(
                out,
                "    <VariableConnection>\n      <Variable simulator=\"{start_element}\" \
                 name=\"{start}\"/>\n      <Variable simulator=\"{end_element}\" \
                 name=\"{end}\"/>\n    </VariableConnection>"
            );
        }
        out.push_str("  </Connections>\n</OspSystemStructure>\n");
        out
    }
}

/// The variable `name` of `component`, or an error naming both.
fn variable<'a>(component: &Component<'a>, name: &str) -> Result<&'a ScalarVariable, String> {
    component
        .description
        .variables
        .iter()
        .find(|variable| variable.name == name)
        .ok_or(format!(
            "the systems connect {}.{name}, which the model description of {} lacks",
            component.name, component.file
        ))
}

/// The connector of `variable`: its kind, its type and a Real's unit.
fn connector(component: &Component, variable: &ScalarVariable) -> Result<Connector, String> {
    let unit = match variable.kind.as_str() {
        "Real" => Some(
            component
                .description
                .effective_attributes(variable)
                .unit
                .ok_or(format!(
                    "{}.{} has no unit in {}: a connector's unit lets a master check the \
                     connection",
                    component.name, variable.name, component.file
                ))?,
        ),
        "Integer" => None,
        other => {
            return Err(format!(
                "{}.{} is of type {other}; the systems connect Reals and Integers only \
                 (libcosim cannot set an Enumeration)",
                component.name, variable.name
            ));
        }
    };
    Ok(Connector {
        name: variable.name.clone(),
        kind: if variable.causality == "output" {
            "output"
        } else {
            "input"
        },
        type_name: variable.kind.clone(),
        unit,
    })
}

/// The base unit of `unit` in the model description of `component`.
fn base_unit(component: &Component, unit: &str) -> Result<Vec<(String, String)>, String> {
    component
        .description
        .units
        .iter()
        .find(|defined| defined.name == unit)
        .map(|defined| defined.base_unit.clone())
        .ok_or(format!(
            "the unit \"{unit}\" of {}'s connectors is not among the UnitDefinitions of {}",
            component.name, component.file
        ))
}

/// Every parameter of `component` with its start value, those of
/// `overrides` replaced, and the other variables `overrides` names (the
/// car's initial state) after them.
fn parameter_values(
    component: &Component,
    overrides: &[(&str, Value)],
) -> Result<Vec<Binding>, String> {
    for (name, value) in overrides {
        let variable = variable(component, name)?;
        let fits = matches!(
            (value, variable.kind.as_str()),
            (Value::Real(_), "Real") | (Value::Integer(_), "Integer")
        );
        let settable =
            variable.causality == "parameter" || variable.initial.as_deref() == Some("exact");
        if !fits || !settable {
            return Err(format!(
                "the systems set {}.{name}, a {} {} with initial {:?}: they set parameters and \
                 states of initial \"exact\", of their own type",
                component.name, variable.causality, variable.kind, variable.initial
            ));
        }
    }
    let mut values = Vec::new();
    let overridden = |name: &str| overrides.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
    for variable in &component.description.variables {
        if variable.causality != "parameter" {
            continue;
        }
        let kind = match variable.kind.as_str() {
            "Real" => "Real",
            "Integer" => "Integer",
            other => {
                return Err(format!(
                    "the parameter {}.{} is a {other}: the systems set Reals and Integers, as \
                     libcosim ignores Enumerations",
                    component.name, variable.name
                ));
            }
        };
        let value = match overridden(&variable.name) {
            Some(value) => value.kind_and_text().1.to_string(),
            None => variable.start.clone().ok_or(format!(
                "the parameter {}.{} has no start value in {}",
                component.name, variable.name, component.file
            ))?,
        };
        values.push(Binding {
            name: variable.name.clone(),
            kind,
            value,
        });
    }
    for (name, value) in overrides {
        if !values.iter().any(|known| known.name == *name) {
            let (kind, text) = value.kind_and_text();
            values.push(Binding {
                name: name.to_string(),
                kind,
                value: text.to_string(),
            });
        }
    }
    Ok(values)
}

/// `text` fit for an XML attribute value.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests;
