//! The FMI 3.0 model description, written from the FMI 2.0 one: the single
//! source `modelDescription.xml` describes the interface once, and this
//! translation gives FMI 3.0 importers the same variables, value references,
//! units, types, ranges and dependencies in FMI 3.0's words.
//!
//! What differs between the versions, and how it is translated:
//!
//! - `guid` becomes `instantiationToken`; the capability flags are renamed
//!   (`canGetAndSetFMUstate` is `canGetAndSetFMUState`) and FMI 3.0's own are
//!   set from what the FMU does ([`fmi3_interfaces`]).
//! - `<SimpleType><Real>` becomes `<Float64Type>`, `<SimpleType><Enumeration>`
//!   `<EnumerationType>`; a `<ScalarVariable><Real>` becomes `<Float64>`, an
//!   `<Integer>` `<Int32>`, and an Integer the project's annotation marks as
//!   holding an Enumeration's codes an `<Enumeration>` of that type.
//! - A Real that sets its own quantity, unit, display unit or nominal gets a
//!   `Float64Type` of its own that holds them (`Velocity_v`), since the `fmi`
//!   crate's reader refuses them on a `<Float64>`; FMI 3.0 reads them as the
//!   variable's all the same.
//! - `derivative`, and the `index` and `dependencies` of `ModelStructure`,
//!   are 1-based indices into `ModelVariables` in FMI 2.0 and value
//!   references in FMI 3.0.
//! - FMI 3.0 declares the event indicators as variables: the ones the
//!   project's annotation marks become `<EventIndicator>` elements of
//!   `ModelStructure`, in the order of their indices.
//! - FMI 3.0 requires exactly one independent variable; FMI 2.0's source has
//!   none, so [`TIME`] is added.
//!
//! Whatever has no translation (a Boolean or String variable, an attribute
//! or a capability flag this module does not know) is an error naming it,
//! so that a change to the source cannot silently drop out of FMI 3.0.

use std::fmt::Write as _;

use crate::{Interface, ModelDescription, ScalarVariable, SimpleType, TypeAttributes, Unknown};

/// The independent variable FMI 3.0 requires (FMI 3.0, 2.4.7.4): the
/// simulation time, which `fmi3GetFloat64` reads at this value reference.
pub const TIME: IndependentVariable = IndependentVariable {
    name: "time",
    value_reference: 0,
    description: "Simulation time",
};

/// The independent variable the translation adds.
#[derive(Debug)]
pub struct IndependentVariable {
    pub name: &'static str,
    pub value_reference: u32,
    pub description: &'static str,
}

/// FMI 2.0 capability flags FMI 3.0 keeps under a new name, and FMI 2.0 ones
/// it has no counterpart for (`None`): FMI 3.0 has no memory-management
/// callbacks, and no asynchronous or input-interpolating `fmi3DoStep` flags.
const RENAMED_CAPABILITIES: [(&str, Option<&str>); 11] = [
    ("needsExecutionTool", Some("needsExecutionTool")),
    (
        "canBeInstantiatedOnlyOncePerProcess",
        Some("canBeInstantiatedOnlyOncePerProcess"),
    ),
    ("canGetAndSetFMUstate", Some("canGetAndSetFMUState")),
    ("canSerializeFMUstate", Some("canSerializeFMUState")),
    (
        "providesDirectionalDerivative",
        Some("providesDirectionalDerivatives"),
    ),
    (
        "canHandleVariableCommunicationStepSize",
        Some("canHandleVariableCommunicationStepSize"),
    ),
    ("maxOutputDerivativeOrder", Some("maxOutputDerivativeOrder")),
    ("canNotUseMemoryManagementFunctions", None),
    ("canInterpolateInputs", None),
    ("canRunAsynchronuously", None),
    ("completedIntegratorStepNotNeeded", None),
];

/// FMI 3.0's capability flags of Model Exchange that FMI 2.0 does not have,
/// as this FMU sets them. Adjoint derivatives come from the same forward-mode
/// automatic differentiation as the directional ones; there is no
/// `fmi3EvaluateDiscreteStates`, and per-element dependencies concern arrays,
/// which the FMU has none of.
fn model_exchange(fmi2: &Interface) -> Result<Interface, String> {
    let needs_completed_step = match flag(fmi2, "completedIntegratorStepNotNeeded") {
        Some("true") => "false",
        _ => "true",
    };
    let own = [
        ("needsCompletedIntegratorStep", needs_completed_step),
        ("providesEvaluateDiscreteStates", "false"),
    ];
    interface_attributes(fmi2, "ModelExchange", &own)
}

/// FMI 3.0's capability flags of Co-Simulation that FMI 2.0 does not have.
/// No event mode: the model's only events are its own mode switches, which
/// its integrator handles inside a step, and a gear change takes effect at a
/// communication point; so `fmi3DoStep` never returns early and gives no
/// intermediate updates.
fn co_simulation(fmi2: &Interface) -> Result<Interface, String> {
    let own = [
        ("hasEventMode", "false"),
        ("mightReturnEarlyFromDoStep", "false"),
        ("providesIntermediateUpdate", "false"),
        ("canReturnEarlyAfterIntermediateUpdate", "false"),
    ];
    interface_attributes(fmi2, "CoSimulation", &own)
}

fn flag<'a>(interface: &'a Interface, name: &str) -> Option<&'a str> {
    interface
        .capabilities
        .iter()
        .find(|(key, _)| key == name)
        .map(|(_, value)| value.as_str())
}

/// The FMI 3.0 `<ModelExchange>` and `<CoSimulation>` of the FMI 2.0 ones,
/// with FMI 3.0's capability flags, as [`fmi3_model_description`] writes
/// them.
pub fn fmi3_interfaces(
    fmi2: &ModelDescription,
) -> Result<(Option<Interface>, Option<Interface>), String> {
    Ok((
        fmi2.model_exchange
            .as_ref()
            .map(model_exchange)
            .transpose()?,
        fmi2.co_simulation.as_ref().map(co_simulation).transpose()?,
    ))
}

/// The capability flags of `<ModelExchange>` or `<CoSimulation>`: FMI
/// 2.0's renamed, adjoint derivatives where the directional ones are,
/// per-element dependencies never, and `own`.
fn interface_attributes(
    fmi2: &Interface,
    element: &str,
    own: &[(&str, &str)],
) -> Result<Interface, String> {
    let mut attributes = Vec::new();
    for (key, value) in &fmi2.capabilities {
        let Some((_, renamed)) = RENAMED_CAPABILITIES.iter().find(|(name, _)| name == key) else {
            return Err(format!(
                "<{element}> of the FMI 2.0 model description has {key}=\"{value}\", which the \
                 FMI 3.0 translation does not know; give its FMI 3.0 name (or None, if FMI 3.0 \
                 has none) in RENAMED_CAPABILITIES of modelDescription/reader/src/fmi3.rs"
            ));
        };
        if let Some(renamed) = renamed {
            attributes.push((renamed.to_string(), value.clone()));
        }
    }
    let adjoint = flag(fmi2, "providesDirectionalDerivative").unwrap_or("false");
    attributes.push(("providesAdjointDerivatives".into(), adjoint.into()));
    attributes.push(("providesPerElementDependencies".into(), "false".into()));
    for (key, value) in own {
        attributes.push((key.to_string(), value.to_string()));
    }
    Ok(Interface {
        model_identifier: fmi2.model_identifier.clone(),
        capabilities: attributes,
    })
}

/// `<ModelExchange>` or `<CoSimulation>` with its attributes, one a line.
fn interface_element(element: &str, interface: &Interface) -> String {
    let mut out = format!(
        "  <{element}\n    modelIdentifier=\"{}\"",
        escape(&interface.model_identifier)
    );
    for (key, value) in &interface.capabilities {
        write!(out, "\n    {key}=\"{}\"", escape(value)).unwrap();
    }
    out.push_str("/>\n\n");
    out
}

/// The FMI 3.0 model description of the FMI 2.0 one `fmi2`.
pub fn fmi3_model_description(fmi2: &ModelDescription) -> Result<String, String> {
    if fmi2.fmi_version != "2.0" {
        return Err(format!(
            "the source has fmiVersion=\"{}\"; the FMI 3.0 translation reads FMI 2.0",
            fmi2.fmi_version
        ));
    }
    check_time_is_free(fmi2)?;
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str(&header(fmi2));
    let (model_exchange, co_simulation) = fmi3_interfaces(fmi2)?;
    if let Some(interface) = &model_exchange {
        out.push_str(&interface_element("ModelExchange", interface));
    }
    if let Some(interface) = &co_simulation {
        out.push_str(&interface_element("CoSimulation", interface));
    }
    out.push_str(&unit_definitions(fmi2));
    out.push_str(&type_definitions(fmi2)?);
    out.push_str(&log_categories(fmi2));
    if let Some(experiment) = &fmi2.default_experiment {
        out.push_str("  <DefaultExperiment");
        for (key, value) in experiment {
            write!(out, " {key}=\"{}\"", escape(value)).unwrap();
        }
        out.push_str("/>\n\n");
    }
    out.push_str(&model_variables(fmi2)?);
    out.push_str(&model_structure(fmi2)?);
    out.push_str("</fmiModelDescription>\n");
    Ok(out)
}

/// The added independent variable must not take a name or value reference
/// of the source's.
fn check_time_is_free(fmi2: &ModelDescription) -> Result<(), String> {
    if let Some(variable) = fmi2
        .variables
        .iter()
        .find(|v| v.name == TIME.name || v.value_reference == TIME.value_reference)
    {
        return Err(format!(
            "variable `{}` (value reference {}) takes the name or the value reference of FMI \
             3.0's independent variable `{}` (value reference {}), which the translation adds",
            variable.name, variable.value_reference, TIME.name, TIME.value_reference
        ));
    }
    if let Some(variable) = fmi2.variables.iter().find(|v| v.causality == "independent") {
        return Err(format!(
            "variable `{}` has causality=\"independent\"; the FMI 3.0 translation adds `{}` as \
             the one independent variable, so the source must declare none",
            variable.name, TIME.name
        ));
    }
    Ok(())
}

fn header(fmi2: &ModelDescription) -> String {
    let mut out = String::from("<fmiModelDescription");
    let mut attribute = |key: &str, value: Option<&str>| {
        if let Some(value) = value {
            write!(out, "\n  {key}=\"{}\"", escape(value)).unwrap();
        }
    };
    attribute("fmiVersion", Some("3.0"));
    attribute("modelName", Some(&fmi2.model_name));
    attribute("instantiationToken", Some(&fmi2.guid));
    attribute("description", fmi2.description.as_deref());
    attribute("author", fmi2.author.as_deref());
    attribute("version", fmi2.version.as_deref());
    attribute("copyright", fmi2.copyright.as_deref());
    attribute("license", fmi2.license.as_deref());
    attribute("generationTool", fmi2.generation_tool.as_deref());
    attribute(
        "generationDateAndTime",
        fmi2.generation_date_and_time.as_deref(),
    );
    attribute(
        "variableNamingConvention",
        fmi2.variable_naming_convention.as_deref(),
    );
    out.push_str(">\n\n");
    out
}

fn unit_definitions(fmi2: &ModelDescription) -> String {
    if fmi2.units.is_empty() {
        return String::new();
    }
    let mut out = String::from("  <UnitDefinitions>\n");
    for unit in &fmi2.units {
        write!(out, "    <Unit name=\"{}\"><BaseUnit", escape(&unit.name)).unwrap();
        for (key, value) in &unit.base_unit {
            write!(out, " {key}=\"{}\"", escape(value)).unwrap();
        }
        out.push_str("/>");
        for display in &unit.display_units {
            write!(out, "<DisplayUnit name=\"{}\"", escape(&display.name)).unwrap();
            for (key, value) in [("factor", &display.factor), ("offset", &display.offset)] {
                if let Some(value) = value {
                    write!(out, " {key}=\"{}\"", escape(value)).unwrap();
                }
            }
            out.push_str("/>");
        }
        out.push_str("</Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n\n");
    out
}

fn type_definitions(fmi2: &ModelDescription) -> Result<String, String> {
    let own_types: Vec<&ScalarVariable> = fmi2
        .variables
        .iter()
        .filter(|variable| has_own_type(variable))
        .collect();
    if fmi2.types.is_empty() && own_types.is_empty() {
        return Ok(String::new());
    }
    let mut out = String::from("  <TypeDefinitions>\n");
    for simple_type in &fmi2.types {
        out.push_str(&type_definition(simple_type)?);
    }
    for variable in own_types {
        let name = own_type_name(variable);
        if fmi2.simple_type(&name).is_some() {
            return Err(format!(
                "variable `{}` needs a Float64Type of its own, named {name}, but the source has a \
                 SimpleType of that name; rename it",
                variable.name
            ));
        }
        writeln!(
            out,
            "    <Float64Type name=\"{}\"{}/>",
            escape(&name),
            type_attributes(&fmi2.effective_attributes(variable))
        )
        .unwrap();
    }
    out.push_str("  </TypeDefinitions>\n\n");
    Ok(out)
}

/// Whether a Real variable sets its own quantity, unit, display unit or
/// nominal. FMI 3.0 allows them on a `<Float64>`, but the `fmi` crate's
/// reader of FMI 3.0 (0.8) refuses them there, so such a variable gets a
/// `Float64Type` of its own ([`own_type_name`]) that holds them, with
/// everything else it inherits: the same values, as FMI 3.0 reads a declared
/// type's attributes as the variable's.
fn has_own_type(variable: &ScalarVariable) -> bool {
    let own = &variable.attributes;
    variable.kind == "Real"
        && (own.quantity.is_some()
            || own.unit.is_some()
            || own.display_unit.is_some()
            || own.nominal.is_some())
}

/// The name of a variable's own `Float64Type`: its declared type's and its
/// own, `Velocity_v`.
fn own_type_name(variable: &ScalarVariable) -> String {
    match &variable.declared_type {
        Some(declared) => format!("{declared}_{}", variable.name),
        None => format!("Float64_{}", variable.name),
    }
}

/// One `<SimpleType>` as FMI 3.0's element of its kind.
fn type_definition(simple_type: &SimpleType) -> Result<String, String> {
    let element = match simple_type.kind.as_str() {
        "Real" => "Float64Type",
        "Integer" => "Int32Type",
        "Enumeration" => "EnumerationType",
        kind => {
            return Err(format!(
                "the SimpleType {} is a {kind}, which the FMI 3.0 translation does not know; \
                 it translates Real, Integer and Enumeration types",
                simple_type.name
            ));
        }
    };
    let mut out = format!("    <{element} name=\"{}\"", escape(&simple_type.name));
    if let Some(description) = &simple_type.description {
        write!(out, " description=\"{}\"", escape(description)).unwrap();
    }
    out.push_str(&type_attributes(&simple_type.attributes));
    if simple_type.items.is_empty() {
        out.push_str("/>\n");
        return Ok(out);
    }
    out.push_str(">\n");
    for item in &simple_type.items {
        write!(
            out,
            "      <Item name=\"{}\" value=\"{}\"",
            escape(&item.name),
            escape(&item.value)
        )
        .unwrap();
        if let Some(description) = &item.description {
            write!(out, " description=\"{}\"", escape(description)).unwrap();
        }
        out.push_str("/>\n");
    }
    writeln!(out, "    </{element}>").unwrap();
    Ok(out)
}

/// ` quantity="..." unit="..."`: the attributes that are set, in the order
/// of FMI 3.0's schema.
fn type_attributes(attributes: &TypeAttributes) -> String {
    let mut out = String::new();
    for (key, value) in [
        ("quantity", &attributes.quantity),
        ("unit", &attributes.unit),
        ("displayUnit", &attributes.display_unit),
        ("min", &attributes.min),
        ("max", &attributes.max),
        ("nominal", &attributes.nominal),
    ] {
        if let Some(value) = value {
            write!(out, " {key}=\"{}\"", escape(value)).unwrap();
        }
    }
    out
}

fn log_categories(fmi2: &ModelDescription) -> String {
    if fmi2.log_categories.is_empty() {
        return String::new();
    }
    let mut out = String::from("  <LogCategories>\n");
    for category in &fmi2.log_categories {
        write!(out, "    <Category name=\"{}\"", escape(&category.name)).unwrap();
        if let Some(description) = &category.description {
            write!(out, " description=\"{}\"", escape(description)).unwrap();
        }
        out.push_str("/>\n");
    }
    out.push_str("  </LogCategories>\n\n");
    out
}

/// FMI 2.0 attributes of `<ScalarVariable>` and its type element that FMI
/// 3.0 has with the same name and meaning.
const CARRIED_ATTRIBUTES: [&str; 4] = [
    "canHandleMultipleSetPerTimeInstant",
    "relativeQuantity",
    "unbounded",
    "reinit",
];

fn model_variables(fmi2: &ModelDescription) -> Result<String, String> {
    let mut out = String::from("  <ModelVariables>\n");
    writeln!(
        out,
        "    <Float64 name=\"{}\" valueReference=\"{}\" causality=\"independent\" \
         variability=\"continuous\" description=\"{}\"/>",
        TIME.name, TIME.value_reference, TIME.description
    )
    .unwrap();
    for variable in &fmi2.variables {
        out.push_str(&model_variable(fmi2, variable)?);
    }
    out.push_str("  </ModelVariables>\n\n");
    Ok(out)
}

/// The FMI 3.0 element of one variable, with every attribute it has in FMI 2.0.
fn model_variable(fmi2: &ModelDescription, variable: &ScalarVariable) -> Result<String, String> {
    let name = &variable.name;
    let element = match (variable.kind.as_str(), &variable.enumeration) {
        ("Real", _) => "Float64",
        ("Integer", None) => "Int32",
        ("Integer", Some(_)) => "Enumeration",
        (kind, _) => {
            return Err(format!(
                "variable `{name}` is a {kind}, which the FMI 3.0 translation does not know; it \
                 translates Real variables (as Float64), Integer ones (as Int32, or as an \
                 Enumeration where the project's annotation names its type)"
            ));
        }
    };
    let mut out = format!(
        "    <{element} name=\"{}\" valueReference=\"{}\"",
        escape(name),
        variable.value_reference
    );
    if let Some(description) = &variable.description {
        write!(out, " description=\"{}\"", escape(description)).unwrap();
    }
    write!(
        out,
        " causality=\"{}\" variability=\"{}\"",
        variable.causality, variable.variability
    )
    .unwrap();
    if let Some(initial) = &variable.initial {
        write!(out, " initial=\"{initial}\"").unwrap();
    }
    let declared_type = if has_own_type(variable) {
        Some(own_type_name(variable))
    } else {
        variable
            .enumeration
            .clone()
            .or_else(|| variable.declared_type.clone())
    };
    if let Some(declared_type) = &declared_type {
        write!(out, " declaredType=\"{}\"", escape(declared_type)).unwrap();
    }
    // The bounds stay on the variable; what else it sets is its own type's.
    let own = &variable.attributes;
    let attributes = if has_own_type(variable) {
        TypeAttributes {
            min: own.min.clone(),
            max: own.max.clone(),
            ..TypeAttributes::default()
        }
    } else {
        own.clone()
    };
    out.push_str(&type_attributes(&attributes));
    if let Some(start) = &variable.start {
        write!(out, " start=\"{}\"", escape(start)).unwrap();
    }
    if let Some(index) = variable.derivative {
        let state = fmi2.variable_at(index).ok_or_else(|| {
            format!("variable `{name}` has derivative=\"{index}\", which names no variable")
        })?;
        write!(out, " derivative=\"{}\"", state.value_reference).unwrap();
    }
    for (key, value) in &variable.other_attributes {
        if !CARRIED_ATTRIBUTES.contains(&key.as_str()) {
            return Err(format!(
                "variable `{name}` has {key}=\"{value}\", which the FMI 3.0 translation does not \
                 know; it carries {CARRIED_ATTRIBUTES:?}"
            ));
        }
        write!(out, " {key}=\"{}\"", escape(value)).unwrap();
    }
    out.push_str("/>\n");
    Ok(out)
}

fn model_structure(fmi2: &ModelDescription) -> Result<String, String> {
    let mut out = String::from("  <ModelStructure>\n");
    for (element, unknowns) in [
        ("Output", &fmi2.outputs),
        ("ContinuousStateDerivative", &fmi2.derivatives),
        ("InitialUnknown", &fmi2.initial_unknowns),
    ] {
        for unknown in unknowns {
            out.push_str(&structure_unknown(fmi2, element, unknown)?);
        }
    }
    for indicator in fmi2.event_indicators() {
        writeln!(
            out,
            "    <EventIndicator valueReference=\"{}\"/>",
            indicator.value_reference
        )
        .unwrap();
    }
    out.push_str("  </ModelStructure>\n\n");
    Ok(out)
}

/// One unknown, its index and dependencies turned into value references.
fn structure_unknown(
    fmi2: &ModelDescription,
    element: &str,
    unknown: &Unknown,
) -> Result<String, String> {
    let reference = |index: usize| {
        fmi2.variable_at(index)
            .map(|variable| variable.value_reference)
            .ok_or_else(|| {
                format!(
                    "an <Unknown> of ModelStructure (for FMI 3.0's <{element}>) names index \
                     {index}, but ModelVariables has {} variables",
                    fmi2.variables.len()
                )
            })
    };
    let mut out = format!(
        "    <{element} valueReference=\"{}\"",
        reference(unknown.index)?
    );
    if let Some(dependencies) = &unknown.dependencies {
        let references = dependencies
            .iter()
            .map(|&index| reference(index).map(|vr| vr.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        write!(out, " dependencies=\"{}\"", references.join(" ")).unwrap();
    }
    if let Some(kind) = &unknown.dependencies_kind {
        write!(out, " dependenciesKind=\"{}\"", escape(kind)).unwrap();
    }
    out.push_str("/>\n");
    Ok(out)
}

/// Text as an XML attribute value.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use quick_xml::Reader;
    use quick_xml::events::Event;

    use super::*;

    /// One element of the written XML: its parent's name, its own, and its attributes.
    struct Element {
        parent: String,
        name: String,
        attributes: HashMap<String, String>,
    }

    impl Element {
        fn get(&self, key: &str) -> Option<&str> {
            self.attributes.get(key).map(String::as_str)
        }
    }

    /// Every element of `xml`, in document order, read by quick-xml rather
    /// than by the code under test.
    fn elements(xml: &str) -> Vec<Element> {
        let mut reader = Reader::from_str(xml);
        let mut parents: Vec<String> = Vec::new();
        let mut found = Vec::new();
        loop {
            let event = reader.read_event().expect("well-formed XML");
            let (element, is_start) = match &event {
                Event::Start(element) => (element, true),
                Event::Empty(element) => (element, false),
                Event::End(_) => {
                    parents.pop();
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let name = String::from_utf8_lossy(element.name().as_ref()).into_owned();
            let attributes = element
                .attributes()
                .map(|attribute| {
                    let attribute = attribute.expect("a well-formed attribute");
                    let key = String::from_utf8_lossy(attribute.key.as_ref()).into_owned();
                    let value = attribute
                        .decode_and_unescape_value(reader.decoder())
                        .expect("an unescapable value")
                        .into_owned();
                    (key, value)
                })
                .collect();
            found.push(Element {
                parent: parents.last().cloned().unwrap_or_default(),
                name: name.clone(),
                attributes,
            });
            if is_start {
                parents.push(name);
            }
        }
        found
    }

    fn project() -> ModelDescription {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../modelDescription.xml");
        let xml = std::fs::read_to_string(path).expect("the model description is readable");
        ModelDescription::parse(&xml).expect("it parses")
    }

    fn translated(fmi2: &ModelDescription) -> Vec<Element> {
        elements(&fmi3_model_description(fmi2).expect("it translates"))
    }

    #[test]
    fn every_variable_keeps_its_reference_causality_values_and_type() {
        let fmi2 = project();
        let fmi3 = translated(&fmi2);
        let variables: Vec<&Element> = fmi3
            .iter()
            .filter(|e| e.parent == "ModelVariables")
            .collect();
        assert_eq!(variables.len(), fmi2.variables.len() + 1, "and time");
        for source in &fmi2.variables {
            let name = source.name.as_str();
            let found: Vec<&&Element> = variables
                .iter()
                .filter(|e| e.get("name") == Some(name))
                .collect();
            assert_eq!(found.len(), 1, "{name} appears once");
            let element = found[0];
            let expected_element = match (source.kind.as_str(), name) {
                ("Real", _) => "Float64",
                ("Integer", "tyreModel") => "Enumeration",
                ("Integer", _) => "Int32",
                (kind, _) => panic!("the project has no {kind} variable"),
            };
            assert_eq!(element.name, expected_element, "{name}");
            let reference = source.value_reference.to_string();
            assert_eq!(
                element.get("valueReference"),
                Some(reference.as_str()),
                "{name}"
            );
            assert_eq!(
                element.get("causality"),
                Some(source.causality.as_str()),
                "{name}"
            );
            assert_eq!(
                element.get("variability"),
                Some(source.variability.as_str()),
                "{name}"
            );
            for (key, value) in [
                ("initial", &source.initial),
                ("description", &source.description),
                ("start", &source.start),
                ("min", &source.attributes.min),
                ("max", &source.attributes.max),
            ] {
                assert_eq!(element.get(key), value.as_deref(), "{name} {key}");
            }
            // FMI 2.0 and FMI 3.0 alike read what a variable does not set
            // from its declared type.
            let declared_type = element.get("declaredType").map(|type_name| {
                fmi3.iter()
                    .find(|e| e.parent == "TypeDefinitions" && e.get("name") == Some(type_name))
                    .unwrap_or_else(|| panic!("{name}'s declared type {type_name} exists"))
            });
            let effective = |key: &str| {
                element
                    .get(key)
                    .or_else(|| declared_type.and_then(|t| t.get(key)))
            };
            let expected = fmi2.effective_attributes(source);
            for (key, value) in [
                ("quantity", &expected.quantity),
                ("unit", &expected.unit),
                ("displayUnit", &expected.display_unit),
                ("nominal", &expected.nominal),
                ("min", &expected.min),
                ("max", &expected.max),
            ] {
                assert_eq!(effective(key), value.as_deref(), "{name} {key}");
            }
            if name == "tyreModel" {
                assert_eq!(element.get("declaredType"), Some("TyreModel"));
            }
        }
    }

    #[test]
    fn no_float64_variable_sets_its_unit_or_nominal_itself() {
        // The fmi crate's reader of FMI 3.0 refuses these attributes on a
        // variable: a variable that sets them has a type of its own.
        let fmi2 = project();
        let fmi3 = translated(&fmi2);
        for element in fmi3.iter().filter(|e| e.name == "Float64") {
            for key in ["quantity", "unit", "displayUnit", "nominal"] {
                assert_eq!(element.get(key), None, "{:?} {key}", element.get("name"));
            }
        }
        let v = fmi3
            .iter()
            .find(|e| e.name == "Float64" && e.get("name") == Some("v"))
            .expect("v");
        assert_eq!(v.get("declaredType"), Some("Velocity_v"));
        let own_type = fmi3
            .iter()
            .find(|e| e.name == "Float64Type" && e.get("name") == Some("Velocity_v"))
            .expect("v's own type");
        assert_eq!(own_type.get("nominal"), Some("10"));
        assert_eq!(own_type.get("unit"), Some("m/s"));
        assert_eq!(own_type.get("quantity"), Some("Velocity"));
    }

    #[test]
    fn time_is_the_one_independent_variable_at_value_reference_0() {
        let fmi3 = translated(&project());
        let independent: Vec<&Element> = fmi3
            .iter()
            .filter(|e| e.get("causality") == Some("independent"))
            .collect();
        assert_eq!(independent.len(), 1);
        assert_eq!(independent[0].name, "Float64");
        assert_eq!(independent[0].get("name"), Some("time"));
        assert_eq!(independent[0].get("valueReference"), Some("0"));
        assert_eq!(independent[0].get("start"), None, "FMI 3.0 forbids one");
    }

    #[test]
    fn a_derivative_names_the_value_reference_of_its_state() {
        let fmi3 = translated(&project());
        let reference_of = |name: &str| {
            fmi3.iter()
                .find(|e| e.parent == "ModelVariables" && e.get("name") == Some(name))
                .and_then(|e| e.get("valueReference"))
                .expect("the variable exists")
                .to_string()
        };
        for state in ["x", "y", "v", "beta", "psi", "w_z"] {
            let derivative = fmi3
                .iter()
                .find(|e| e.get("name") == Some(&format!("der({state})")))
                .expect("the derivative exists");
            assert_eq!(
                derivative.get("derivative"),
                Some(reference_of(state).as_str()),
                "der({state})"
            );
        }
    }

    #[test]
    fn model_structure_lists_the_same_unknowns_by_value_reference() {
        let fmi2 = project();
        let fmi3 = translated(&fmi2);
        let reference = |index: &usize| fmi2.variables[index - 1].value_reference.to_string();
        for (element, unknowns) in [
            ("Output", &fmi2.outputs),
            ("ContinuousStateDerivative", &fmi2.derivatives),
            ("InitialUnknown", &fmi2.initial_unknowns),
        ] {
            let written: Vec<&Element> = fmi3.iter().filter(|e| e.name == element).collect();
            assert_eq!(written.len(), unknowns.len(), "{element}");
            for (unknown, written) in unknowns.iter().zip(written) {
                assert_eq!(written.parent, "ModelStructure");
                assert_eq!(
                    written.get("valueReference"),
                    Some(reference(&unknown.index).as_str()),
                    "{element}"
                );
                let dependencies = unknown
                    .dependencies
                    .as_ref()
                    .map(|list| list.iter().map(reference).collect::<Vec<_>>().join(" "));
                assert_eq!(
                    written.get("dependencies"),
                    dependencies.as_deref(),
                    "{element} of {}",
                    unknown.index
                );
            }
        }
    }

    #[test]
    fn the_event_indicators_are_declared_in_their_order() {
        let fmi3 = translated(&project());
        let indicators: Vec<Option<&str>> = fmi3
            .iter()
            .filter(|e| e.name == "EventIndicator")
            .map(|e| e.get("valueReference"))
            .collect();
        assert_eq!(indicators, [Some("50"), Some("51")]);
    }

    #[test]
    fn the_header_and_the_capabilities_are_fmi_3s() {
        let fmi2 = project();
        let fmi3 = translated(&fmi2);
        let root = &fmi3[0];
        assert_eq!(root.name, "fmiModelDescription");
        assert_eq!(root.get("fmiVersion"), Some("3.0"));
        assert_eq!(root.get("instantiationToken"), Some(fmi2.guid.as_str()));
        assert_eq!(root.get("guid"), None);
        let interface = |name: &str| fmi3.iter().find(|e| e.name == name).expect(name);
        let co_simulation = interface("CoSimulation");
        let model_exchange = interface("ModelExchange");
        for (element, key, value) in [
            (co_simulation, "hasEventMode", "false"),
            (co_simulation, "mightReturnEarlyFromDoStep", "false"),
            (co_simulation, "providesIntermediateUpdate", "false"),
            (
                co_simulation,
                "canHandleVariableCommunicationStepSize",
                "true",
            ),
            (co_simulation, "maxOutputDerivativeOrder", "0"),
            (model_exchange, "needsCompletedIntegratorStep", "false"),
            (model_exchange, "providesEvaluateDiscreteStates", "false"),
        ] {
            assert_eq!(element.get(key), Some(value), "{} {key}", element.name);
        }
        for element in [co_simulation, model_exchange] {
            for (key, value) in [
                ("modelIdentifier", "SingleTrack"),
                ("canGetAndSetFMUState", "true"),
                ("canSerializeFMUState", "true"),
                ("providesDirectionalDerivatives", "true"),
                ("providesAdjointDerivatives", "true"),
                ("canBeInstantiatedOnlyOncePerProcess", "false"),
                ("providesPerElementDependencies", "false"),
            ] {
                assert_eq!(element.get(key), Some(value), "{} {key}", element.name);
            }
            assert_eq!(element.get("canNotUseMemoryManagementFunctions"), None);
        }
    }

    #[test]
    fn the_types_are_float64_and_enumeration_types() {
        let fmi2 = project();
        let fmi3 = translated(&fmi2);
        let types: Vec<&Element> = fmi3
            .iter()
            .filter(|e| e.parent == "TypeDefinitions")
            .collect();
        assert!(
            types.len() >= fmi2.types.len(),
            "and the variables' own types"
        );
        for (source, written) in fmi2.types.iter().zip(types) {
            let expected = if source.kind == "Enumeration" {
                "EnumerationType"
            } else {
                "Float64Type"
            };
            assert_eq!(written.name, expected, "{}", source.name);
            assert_eq!(written.get("unit"), source.attributes.unit.as_deref());
        }
        let items: Vec<(Option<&str>, Option<&str>)> = fmi3
            .iter()
            .filter(|e| e.parent == "EnumerationType")
            .map(|e| (e.get("name"), e.get("value")))
            .collect();
        assert_eq!(
            items,
            [(Some("AT"), Some("1")), (Some("Pacejka"), Some("2"))]
        );
    }

    /// The driver's model description: Co-Simulation only, its Integers
    /// `Int32` (libcosim sets no Enumeration), its outputs free of
    /// dependencies.
    #[test]
    fn the_drivers_description_translates_to_co_simulation_with_int32_integers() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../SingleTrackDriver.xml");
        let xml = std::fs::read_to_string(path).expect("the driver's description is readable");
        let fmi2 = ModelDescription::parse(&xml).expect("it parses");
        assert!(fmi2.model_exchange.is_none());
        let fmi3 = translated(&fmi2);
        assert!(fmi3.iter().all(|e| e.name != "ModelExchange"));
        let root = &fmi3[0];
        assert_eq!(
            root.get("instantiationToken"),
            Some("{70c49fe2-ed34-408d-b6b6-f508a488608c}")
        );
        let co_simulation = fmi3
            .iter()
            .find(|e| e.name == "CoSimulation")
            .expect("CoSimulation");
        for (key, value) in [
            ("modelIdentifier", "SingleTrackDriver"),
            ("hasEventMode", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canGetAndSetFMUState", "true"),
            ("canSerializeFMUState", "true"),
            ("providesDirectionalDerivatives", "false"),
            ("providesAdjointDerivatives", "false"),
        ] {
            assert_eq!(co_simulation.get(key), Some(value), "{key}");
        }
        let int32: Vec<Option<&str>> = fmi3
            .iter()
            .filter(|e| e.name == "Int32")
            .map(|e| e.get("name"))
            .collect();
        assert_eq!(int32, [Some("gear"), Some("course"), Some("gear_start")]);
        assert!(fmi3.iter().all(|e| e.name != "Enumeration"));
        let outputs: Vec<&Element> = fmi3.iter().filter(|e| e.name == "Output").collect();
        assert_eq!(outputs.len(), 8);
        assert!(outputs.iter().all(|e| e.get("dependencies") == Some("")));
    }

    /// A small FMI 2.0 model description to change in the tests below.
    const SOURCE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}">
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="7" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1" dependenciesKind="dependent"/></Outputs>
  </ModelStructure>
</fmiModelDescription>"#;

    fn translate(xml: &str) -> Result<String, String> {
        fmi3_model_description(&ModelDescription::parse(xml).expect("valid FMI 2.0"))
    }

    #[test]
    fn a_variable_added_to_the_source_appears_with_its_value_reference() {
        let xml = SOURCE.replace(
            "</ModelVariables>",
            r#"<ScalarVariable name="k" valueReference="12" causality="parameter" variability="fixed"><Integer start="4" max="9"/></ScalarVariable>
  </ModelVariables>"#,
        );
        let fmi3 = elements(&translate(&xml).expect("it translates"));
        let added = fmi3
            .iter()
            .find(|e| e.get("name") == Some("k"))
            .expect("k is declared");
        assert_eq!(added.name, "Int32");
        assert_eq!(added.get("valueReference"), Some("12"));
        assert_eq!(added.get("start"), Some("4"));
        assert_eq!(added.get("max"), Some("9"));
        let output = fmi3.iter().find(|e| e.name == "Output").expect("y");
        assert_eq!(output.get("valueReference"), Some("3"));
        assert_eq!(output.get("dependencies"), Some("7"));
        assert_eq!(output.get("dependenciesKind"), Some("dependent"));
    }

    #[test]
    fn a_variable_of_a_type_without_translation_is_an_error_naming_it() {
        let xml = SOURCE.replace(
            r#"<ScalarVariable name="u" valueReference="7" causality="input"><Real start="0"/>"#,
            r#"<ScalarVariable name="u" valueReference="7" causality="input"><Boolean start="false"/>"#,
        );
        let error = translate(&xml).expect_err("an error");
        assert!(error.contains("variable `u` is a Boolean"), "{error}");
    }

    #[test]
    fn an_attribute_or_flag_without_translation_is_an_error_naming_it() {
        let xml = SOURCE.replace(r#"<Real/>"#, r#"<Real futureAttribute="1"/>"#);
        let error = translate(&xml).expect_err("an error");
        assert!(error.contains("`y` has futureAttribute=\"1\""), "{error}");
        let xml = SOURCE.replace(r#"<Real/>"#, r#"<Real unbounded="true"/>"#);
        let fmi3 = elements(&translate(&xml).expect("unbounded is FMI 3.0's too"));
        let y = fmi3.iter().find(|e| e.get("name") == Some("y")).expect("y");
        assert_eq!(y.get("unbounded"), Some("true"));
        let xml = SOURCE.replace(
            r#"canHandleVariableCommunicationStepSize="true""#,
            r#"canDoEverything="true""#,
        );
        let error = translate(&xml).expect_err("an error");
        assert!(error.contains("canDoEverything=\"true\""), "{error}");
    }

    #[test]
    fn a_source_variable_in_the_place_of_time_is_an_error() {
        let xml = SOURCE.replace(r#"valueReference="7""#, r#"valueReference="0""#);
        let error = translate(&xml).expect_err("an error");
        assert!(error.contains("`u` (value reference 0)"), "{error}");
    }
}
