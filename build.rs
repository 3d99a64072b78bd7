//! Generates the Rust side of the interface from `modelDescription/modelDescription.xml`.
//!
//! The model description is the single source of truth: this script reads it
//! with quick-xml, checks it, and writes `$OUT_DIR/model_description.rs` with
//! the GUID, the default experiment, one value-reference constant per variable
//! (`vr::delta`, `vr::der_v` for `der(v)`), the variable table, the continuous
//! states and their derivatives in the order of `ModelStructure/Derivatives`,
//! the start values of the model's structs, and the accessors that map a value
//! reference to a field. The field names are
//! the variable names, so a variable without a field (or the reverse) fails to
//! compile, and a variable the code needs that the XML lacks fails here with a
//! message naming it.

use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

const DESCRIPTION: &str = "modelDescription/modelDescription.xml";

/// The variables the code reads or writes by name, with their FMI type and causality.
const REQUIRED: &[(&str, &str, &str)] = &[
    ("delta", "Real", "input"),
    ("F_B", "Real", "input"),
    ("phi", "Real", "input"),
    ("v_wind", "Real", "input"),
    ("gear", "Integer", "input"),
    ("x", "Real", "output"),
    ("y", "Real", "output"),
    ("v", "Real", "output"),
    ("beta", "Real", "output"),
    ("psi", "Real", "output"),
    ("w_z", "Real", "output"),
    ("tyreModel", "Integer", "parameter"),
    ("w_idle", "Real", "parameter"),
    ("v_blend", "Real", "parameter"),
];

/// The Integer variables the model keeps as a Rust enum rather than an `i32`,
/// with that type: it converts with `TryFrom<i32>` and `From<T> for i32`. Such
/// a variable needs min and max, so that the range check refuses every code
/// the type lacks.
const CODED_INTEGERS: &[(&str, &str)] = &[("tyreModel", "TyreModel")];

/// The continuous states in the order of the model's state vector
/// (`StateVector`): `ModelStructure/Derivatives` must list their derivatives,
/// `der(x)` and so on, in this order, as Model Exchange exchanges them.
const STATES: &[&str] = &["x", "y", "v", "beta", "psi", "w_z"];

fn main() {
    println!("cargo:rerun-if-changed={DESCRIPTION}");
    println!("cargo:rerun-if-changed=build.rs");
    let result = std::fs::read_to_string(DESCRIPTION)
        .map_err(|e| format!("cannot read {DESCRIPTION}: {e}"))
        .and_then(|xml| parse(&xml))
        .and_then(|md| check(&md).map(|()| md))
        .map(|md| generate(&md));
    match result {
        Ok(code) => {
            let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"))
                .join("model_description.rs");
            std::fs::write(&out, code).expect("OUT_DIR is writable");
        }
        Err(message) => {
            eprintln!("error in {DESCRIPTION}: {message}");
            std::process::exit(1);
        }
    }
}

#[derive(Default)]
struct ModelDescription {
    guid: String,
    /// The `version` and `license` attributes, which must be Cargo.toml's.
    version: Option<String>,
    license: Option<String>,
    /// Set at packaging, from the commit: never in the source.
    generation_date: Option<String>,
    number_of_event_indicators: usize,
    model_identifier: String,
    model_exchange_identifier: Option<String>,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: f64,
    step_size: f64,
    variables: Vec<Variable>,
    /// The 1-based `ModelVariables` indices of `ModelStructure/Derivatives`.
    derivatives: Vec<usize>,
}

struct Variable {
    name: String,
    value_reference: u32,
    kind: String,
    causality: String,
    variability: String,
    initial: Option<String>,
    start: Option<String>,
    min: Option<String>,
    max: Option<String>,
    nominal: Option<String>,
    /// The 1-based index of the state this variable is the derivative of.
    derivative: Option<usize>,
}

fn attributes(element: &BytesStart) -> Result<BTreeMap<String, String>, String> {
    let mut map = BTreeMap::new();
    for attribute in element.attributes() {
        let attribute = attribute.map_err(|e| format!("malformed attribute: {e}"))?;
        let key = String::from_utf8_lossy(attribute.key.as_ref()).into_owned();
        let value = attribute
            .unescape_value()
            .map_err(|e| format!("malformed value of attribute {key}: {e}"))?;
        map.insert(key, value.into_owned());
    }
    Ok(map)
}

fn required(map: &BTreeMap<String, String>, key: &str, element: &str) -> Result<String, String> {
    map.get(key)
        .cloned()
        .ok_or_else(|| format!("<{element}> has no attribute {key}"))
}

fn number(text: &str, what: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .map_err(|_| format!("{what} = \"{text}\" is not a number"))
}

/// A 1-based `ModelVariables` index.
fn index(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(index) if index > 0 => Ok(index),
        _ => Err(format!(
            "index \"{text}\" is not a positive integer (indices count ModelVariables from 1)"
        )),
    }
}

fn parse(xml: &str) -> Result<ModelDescription, String> {
    let mut reader = Reader::from_str(xml);
    let mut md = ModelDescription::default();
    let mut current_simple_type: Option<String> = None;
    let mut in_derivatives = false;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("malformed XML at byte {}: {e}", reader.buffer_position()))?;
        match event {
            Event::Eof => break,
            Event::Start(element) | Event::Empty(element) => {
                let tag = String::from_utf8_lossy(element.name().as_ref()).into_owned();
                let attrs = attributes(&element)?;
                match tag.as_str() {
                    "fmiModelDescription" => {
                        md.guid = required(&attrs, "guid", &tag)?;
                        md.version = attrs.get("version").cloned();
                        md.license = attrs.get("license").cloned();
                        md.generation_date = attrs.get("generationDateAndTime").cloned();
                        let count = attrs.get("numberOfEventIndicators").map_or("0", |n| n);
                        md.number_of_event_indicators = count.parse().map_err(|_| {
                            format!(
                                "numberOfEventIndicators \"{count}\" is not an unsigned integer"
                            )
                        })?;
                    }
                    "CoSimulation" => {
                        md.model_identifier = required(&attrs, "modelIdentifier", &tag)?
                    }
                    "ModelExchange" => {
                        md.model_exchange_identifier =
                            Some(required(&attrs, "modelIdentifier", &tag)?)
                    }
                    "Derivatives" => in_derivatives = true,
                    "Unknown" if in_derivatives => md
                        .derivatives
                        .push(index(&required(&attrs, "index", &tag)?)?),
                    "DefaultExperiment" => {
                        let get = |key: &str| -> Result<Option<f64>, String> {
                            attrs.get(key).map(|t| number(t, key)).transpose()
                        };
                        md.start_time = get("startTime")?.unwrap_or(0.0);
                        md.stop_time = get("stopTime")?;
                        md.tolerance =
                            get("tolerance")?.ok_or("DefaultExperiment needs a tolerance")?;
                        md.step_size =
                            get("stepSize")?.ok_or("DefaultExperiment needs a stepSize")?;
                    }
                    "SimpleType" => current_simple_type = Some(required(&attrs, "name", &tag)?),
                    "ScalarVariable" => md.variables.push(Variable {
                        name: required(&attrs, "name", &tag)?,
                        value_reference: {
                            let text = required(&attrs, "valueReference", &tag)?;
                            text.parse().map_err(|_| {
                                format!("valueReference \"{text}\" is not an unsigned integer")
                            })?
                        },
                        kind: String::new(),
                        causality: attrs.get("causality").cloned().unwrap_or("local".into()),
                        variability: attrs
                            .get("variability")
                            .cloned()
                            .unwrap_or("continuous".into()),
                        initial: attrs.get("initial").cloned(),
                        start: None,
                        min: None,
                        max: None,
                        nominal: None,
                        derivative: None,
                    }),
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
                        if current_simple_type.is_none() =>
                    {
                        if let Some(variable) = md.variables.last_mut()
                            && variable.kind.is_empty()
                        {
                            variable.kind = tag.clone();
                            variable.start = attrs.get("start").cloned();
                            variable.min = attrs.get("min").cloned();
                            variable.max = attrs.get("max").cloned();
                            variable.nominal = attrs.get("nominal").cloned();
                            variable.derivative =
                                attrs.get("derivative").map(|i| index(i)).transpose()?;
                        }
                    }
                    _ => {}
                }
            }
            Event::End(element) => match element.name().as_ref() {
                b"SimpleType" => current_simple_type = None,
                b"Derivatives" => in_derivatives = false,
                _ => {}
            },
            _ => {}
        }
    }
    Ok(md)
}

fn check(md: &ModelDescription) -> Result<(), String> {
    if md.guid.is_empty() {
        return Err("fmiModelDescription has no guid".into());
    }
    for (attribute, declared, cargo) in [
        ("version", &md.version, env!("CARGO_PKG_VERSION")),
        ("license", &md.license, env!("CARGO_PKG_LICENSE")),
    ] {
        if declared.as_deref() != Some(cargo) {
            return Err(format!(
                "fmiModelDescription {attribute}={declared:?} differs from Cargo.toml's \"{cargo}\"; \
                 write the same in both"
            ));
        }
    }
    if let Some(date) = &md.generation_date {
        return Err(format!(
            "fmiModelDescription has generationDateAndTime=\"{date}\": `cargo xtask fmu` sets it \
             from the commit when it packs the FMU, so the source must not"
        ));
    }
    if md.model_identifier.is_empty() {
        return Err("there is no <CoSimulation modelIdentifier=...>".into());
    }
    match &md.model_exchange_identifier {
        None => return Err("there is no <ModelExchange modelIdentifier=...>".into()),
        Some(id) if *id != md.model_identifier => {
            return Err(format!(
                "<ModelExchange modelIdentifier=\"{id}\"> differs from <CoSimulation modelIdentifier=\"{}\">; one binary implements both",
                md.model_identifier
            ));
        }
        Some(_) => {}
    }
    check_derivatives(md)?;
    let mut references = HashSet::new();
    let mut names = HashSet::new();
    for variable in &md.variables {
        if !references.insert(variable.value_reference) {
            return Err(format!(
                "value reference {} of variable {} is used twice; every variable needs its own",
                variable.value_reference, variable.name
            ));
        }
        if !names.insert(variable.name.as_str()) {
            return Err(format!("variable {} is declared twice", variable.name));
        }
        if variable.kind.is_empty() {
            return Err(format!(
                "variable {} has no type element (Real, Integer, ...)",
                variable.name
            ));
        }
        if variable.kind == "Enumeration" {
            return Err(format!(
                "variable {} is an Enumeration, which libcosim ignores (a master could not set it); declare an Integer with min and max and name its codes in the description",
                variable.name
            ));
        }
        let needs_start = variable.causality == "input"
            || variable.causality == "parameter"
            || variable.initial.as_deref() == Some("exact");
        if needs_start && variable.start.is_none() {
            return Err(format!("variable {} needs a start value", variable.name));
        }
        for (what, value) in [
            ("start", &variable.start),
            ("min", &variable.min),
            ("max", &variable.max),
            ("nominal", &variable.nominal),
        ] {
            if let Some(text) = value {
                number(text, &format!("{what} of {}", variable.name))?;
            }
        }
    }
    for (name, rust_type) in CODED_INTEGERS {
        let coded = md.variables.iter().find(|v| v.name == *name);
        if coded.is_some_and(|v| v.kind != "Integer" || v.min.is_none() || v.max.is_none()) {
            return Err(format!(
                "{name} holds a code of {rust_type}: it must be an Integer with min and max"
            ));
        }
    }
    for (name, kind, causality) in REQUIRED {
        match md.variables.iter().find(|v| v.name == *name) {
            None => {
                return Err(format!(
                    "the code needs a {kind} {causality} named {name}, but the model description has no variable of that name"
                ));
            }
            Some(v) if v.kind != *kind || v.causality != *causality => {
                return Err(format!(
                    "the code needs {name} as a {kind} {causality}, but the model description declares a {} {}",
                    v.kind, v.causality
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Checks that the state derivatives are `der(x)`, ... of [`STATES`], in
/// that order in `ModelStructure/Derivatives`, each pointing to its state.
fn check_derivatives(md: &ModelDescription) -> Result<(), String> {
    let at = |index: usize| md.variables.get(index - 1);
    let listed: Vec<&str> = md
        .derivatives
        .iter()
        .map(|&i| at(i).map_or("(no such variable)", |v| v.name.as_str()))
        .collect();
    let expected: Vec<String> = STATES.iter().map(|s| format!("der({s})")).collect();
    if listed != expected {
        return Err(format!(
            "ModelStructure/Derivatives lists {listed:?}; the code's state vector needs {expected:?}, in this order"
        ));
    }
    for (variable, state) in md.derivatives.iter().filter_map(|&i| at(i)).zip(STATES) {
        let Some(state_variable) = variable.derivative.and_then(at) else {
            return Err(format!(
                "{} must have derivative=\"index of {state}\"",
                variable.name
            ));
        };
        if state_variable.name != *state || home(variable) != "derivatives" {
            return Err(format!(
                "{} must be a local Real with derivative=\"index of {state}\", not of {}",
                variable.name, state_variable.name
            ));
        }
        if home(state_variable) != "state" {
            return Err(format!(
                "the state {state} must be an output with initial=\"exact\""
            ));
        }
    }
    let stray = md
        .variables
        .iter()
        .find(|v| v.derivative.is_some() && !expected.contains(&v.name));
    if let Some(v) = stray {
        return Err(format!(
            "{} has a derivative attribute but is not in ModelStructure/Derivatives",
            v.name
        ));
    }
    Ok(())
}

/// Where the instance keeps a variable's value: the model struct it is a field of.
fn home(variable: &Variable) -> &'static str {
    match (variable.causality.as_str(), variable.initial.as_deref()) {
        ("input", _) => "inputs",
        ("parameter", _) => "parameters",
        ("output", Some("exact")) => "state",
        _ if variable.derivative.is_some() => "derivatives",
        _ => "outputs",
    }
}

/// The `Role` of a variable: what it is to the model.
fn role(variable: &Variable) -> &'static str {
    match home(variable) {
        "inputs" => "Input",
        "parameters" => "Parameter",
        "state" => "State",
        "derivatives" => "Derivative",
        _ => "Output",
    }
}

/// The Rust name of a variable: its own, or `der_x` for `der(x)`.
fn identifier(name: &str) -> String {
    match name.strip_prefix("der(").and_then(|n| n.strip_suffix(')')) {
        Some(state) => format!("der_{state}"),
        None => name.to_owned(),
    }
}

/// The field of the time derivative of the state that holds the variable `der(x)`.
fn state_of_derivative(name: &str) -> &str {
    name.strip_prefix("der(")
        .and_then(|n| n.strip_suffix(')'))
        .unwrap_or(name)
}

fn rust_f64(text: &str) -> String {
    let value: f64 = text.trim().parse().expect("checked in check()");
    format!("{value:?}_f64")
}

fn option_f64(text: &Option<String>) -> String {
    match text {
        Some(t) => format!("Some({})", rust_f64(t)),
        None => "None".into(),
    }
}

fn generate(md: &ModelDescription) -> String {
    let mut variables: Vec<&Variable> = md.variables.iter().collect();
    variables.sort_by_key(|v| v.value_reference);
    let mut out = String::new();
    let w = &mut out;
    writeln!(
        w,
        "// Generated by build.rs from {DESCRIPTION}. Do not edit.\n"
    )
    .unwrap();
    writeln!(
        w,
        "/// The GUID of the model description, checked by `fmi2Instantiate`."
    )
    .unwrap();
    writeln!(w, "pub const GUID: &str = {:?};", md.guid).unwrap();
    writeln!(
        w,
        "/// The model identifier: the name of the binary and the archive."
    )
    .unwrap();
    writeln!(
        w,
        "pub const MODEL_IDENTIFIER: &str = {:?};",
        md.model_identifier
    )
    .unwrap();
    writeln!(
        w,
        "/// `numberOfEventIndicators`: the event indicators of Model Exchange."
    )
    .unwrap();
    writeln!(
        w,
        "pub const NUMBER_OF_EVENT_INDICATORS: usize = {};",
        md.number_of_event_indicators
    )
    .unwrap();
    let vr_at = |i: usize| md.variables[i - 1].value_reference;
    let states: Vec<String> = md
        .derivatives
        .iter()
        .map(|&i| vr_at(md.variables[i - 1].derivative.expect("checked")).to_string())
        .collect();
    let derivatives: Vec<String> = md
        .derivatives
        .iter()
        .map(|&i| vr_at(i).to_string())
        .collect();
    writeln!(
        w,
        "/// The value references of the continuous states, in the order of `ModelStructure/Derivatives` and of `StateVector`."
    )
    .unwrap();
    writeln!(
        w,
        "pub const CONTINUOUS_STATES: [u32; {}] = [{}];",
        states.len(),
        states.join(", ")
    )
    .unwrap();
    writeln!(
        w,
        "/// The value references of the state derivatives, `der(x)` and so on, in the same order."
    )
    .unwrap();
    writeln!(
        w,
        "pub const STATE_DERIVATIVES: [u32; {}] = [{}];",
        derivatives.len(),
        derivatives.join(", ")
    )
    .unwrap();
    writeln!(w, "/// The `<DefaultExperiment>` of the model description.").unwrap();
    writeln!(
        w,
        "pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {{ start_time: {}, stop_time: {}, tolerance: {}, step_size: {} }};\n",
        rust_f64(&md.start_time.to_string()),
        option_f64(&md.stop_time.map(|t| t.to_string())),
        rust_f64(&md.tolerance.to_string()),
        rust_f64(&md.step_size.to_string()),
    )
    .unwrap();

    writeln!(w, "/// Value references, named like the variables.").unwrap();
    writeln!(
        w,
        "#[allow(non_upper_case_globals, dead_code)]\npub mod vr {{"
    )
    .unwrap();
    for v in &variables {
        writeln!(w, "    /// `{}`", v.name).unwrap();
        writeln!(
            w,
            "    pub const {}: u32 = {};",
            identifier(&v.name),
            v.value_reference
        )
        .unwrap();
    }
    writeln!(w, "}}\n").unwrap();

    writeln!(
        w,
        "/// Every variable of the model description, sorted by value reference."
    )
    .unwrap();
    writeln!(
        w,
        "pub static VARIABLES: [Variable; {}] = [",
        variables.len()
    )
    .unwrap();
    for v in &variables {
        writeln!(
            w,
            "    Variable {{ name: {:?}, value_reference: {}, kind: Kind::{}, causality: Causality::{}, variability: Variability::{}, role: Role::{}, start: {}, min: {}, max: {}, nominal: {} }},",
            v.name,
            v.value_reference,
            v.kind,
            capitalised(&v.causality),
            capitalised(&v.variability),
            role(v),
            option_f64(&v.start),
            option_f64(&v.min),
            option_f64(&v.max),
            rust_f64(v.nominal.as_deref().unwrap_or("1")),
        )
        .unwrap();
    }
    writeln!(w, "];\n").unwrap();

    generate_start_values(w, &variables);
    generate_accessors(w, &variables);
    out
}

fn capitalised(word: &str) -> String {
    let mut chars = word.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}

/// The Rust enum that holds the Integer variable `name`, if it is one of [`CODED_INTEGERS`].
fn coded_type(name: &str) -> Option<&'static str> {
    CODED_INTEGERS
        .iter()
        .find(|(coded, _)| *coded == name)
        .map(|&(_, rust_type)| rust_type)
}

/// The Rust expression of a variable's start value, typed for its field.
fn start_expression(v: &Variable) -> String {
    let start = v.start.as_deref().expect("checked in check()");
    match (v.kind.as_str(), coded_type(&v.name)) {
        ("Integer", Some(rust_type)) => format!(
            "{rust_type}::try_from({}_i32).expect(\"the start value of {} is a code of {rust_type}\")",
            start.trim(),
            v.name
        ),
        ("Real", _) => rust_f64(start),
        ("Integer", _) => format!("{}_i32", start.trim()),
        ("Boolean", _) => (start.trim() == "true" || start.trim() == "1").to_string(),
        _ => format!("{start:?}"),
    }
}

fn generate_start_values(w: &mut String, variables: &[&Variable]) {
    for (home_name, type_name) in [
        ("parameters", "Parameters"),
        ("inputs", "Inputs"),
        ("state", "State"),
    ] {
        writeln!(w, "impl Default for {type_name} {{").unwrap();
        writeln!(w, "    /// The start values of the model description.").unwrap();
        writeln!(w, "    fn default() -> Self {{\n        Self {{").unwrap();
        for v in variables.iter().filter(|v| home(v) == home_name) {
            writeln!(w, "            {}: {},", v.name, start_expression(v)).unwrap();
        }
        writeln!(w, "        }}\n    }}\n}}\n").unwrap();
    }
}

fn generate_accessors(w: &mut String, variables: &[&Variable]) {
    let settable_reals = variables
        .iter()
        .filter(|v| v.kind == "Real" && !matches!(home(v), "outputs" | "derivatives"));
    writeln!(w, "impl Variables {{").unwrap();
    writeln!(
        w,
        "    /// The stored Real variable (input, state or parameter) with this value reference."
    )
    .unwrap();
    writeln!(
        w,
        "    pub fn real_mut(&mut self, vr: u32) -> Option<&mut f64> {{\n        match vr {{"
    )
    .unwrap();
    for v in settable_reals.clone() {
        writeln!(
            w,
            "            {} => Some(&mut self.{}.{}),",
            v.value_reference,
            home(v),
            v.name
        )
        .unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n").unwrap();

    writeln!(
        w,
        "    /// The value of a stored Real variable (input, state or parameter)."
    )
    .unwrap();
    writeln!(
        w,
        "    pub fn real(&self, vr: u32) -> Option<f64> {{\n        match vr {{"
    )
    .unwrap();
    for v in settable_reals {
        writeln!(
            w,
            "            {} => Some(self.{}.{}),",
            v.value_reference,
            home(v),
            v.name
        )
        .unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n").unwrap();

    let integers: Vec<&&Variable> = variables.iter().filter(|v| v.kind == "Integer").collect();
    writeln!(w, "    /// The value of a stored Integer variable.").unwrap();
    writeln!(
        w,
        "    pub fn integer(&self, vr: u32) -> Option<i32> {{\n        match vr {{"
    )
    .unwrap();
    for v in &integers {
        let read = match coded_type(&v.name) {
            Some(_) => format!("i32::from(self.{}.{})", home(v), v.name),
            None => format!("self.{}.{}", home(v), v.name),
        };
        writeln!(w, "            {} => Some({read}),", v.value_reference).unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n").unwrap();

    writeln!(w, "    /// Stores an Integer value; `None` for an unknown value reference or a code its Rust enum lacks.").unwrap();
    writeln!(w, "    pub fn set_integer(&mut self, vr: u32, value: i32) -> Option<()> {{\n        match vr {{").unwrap();
    for v in &integers {
        let write = match coded_type(&v.name) {
            Some(rust_type) => format!(
                "self.{}.{} = {rust_type}::try_from(value).ok()?",
                home(v),
                v.name
            ),
            None => format!("self.{}.{} = value", home(v), v.name),
        };
        writeln!(w, "            {} => {write},", v.value_reference).unwrap();
    }
    writeln!(
        w,
        "            _ => return None,\n        }}\n        Some(())\n    }}\n}}\n"
    )
    .unwrap();

    writeln!(w, "impl Outputs {{").unwrap();
    writeln!(w, "    /// The computed output with this value reference.").unwrap();
    writeln!(
        w,
        "    pub fn real(&self, vr: u32) -> Option<f64> {{\n        match vr {{"
    )
    .unwrap();
    for v in variables.iter().filter(|v| home(v) == "outputs") {
        writeln!(
            w,
            "            {} => Some(self.{}),",
            v.value_reference, v.name
        )
        .unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n}}\n").unwrap();

    writeln!(w, "impl State {{").unwrap();
    writeln!(
        w,
        "    /// The state derivative with this value reference, `self` being the time derivative of the state."
    )
    .unwrap();
    writeln!(
        w,
        "    pub fn derivative(&self, vr: u32) -> Option<f64> {{\n        match vr {{"
    )
    .unwrap();
    for v in variables.iter().filter(|v| home(v) == "derivatives") {
        writeln!(
            w,
            "            {} => Some(self.{}),",
            v.value_reference,
            state_of_derivative(&v.name)
        )
        .unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n}}").unwrap();
}
