//! Generates the Rust side of the interface from `modelDescription/modelDescription.xml`.
//!
//! The model description is the single source of truth: this script reads it
//! with the workspace's reader (`modelDescription/reader`), checks what the
//! code relies on, and writes to `$OUT_DIR`:
//!
//! - `model_description.rs`: the GUID, the default experiment, one
//!   value-reference constant per variable (`vr::delta`, `vr::der_v` for
//!   `der(v)`), the variable table and the position of each value reference
//!   in it, the continuous states, their nominals and their derivatives in the
//!   order of `ModelStructure/Derivatives`, the start values of the model's
//!   structs, and the accessors that map a value reference to a field;
//! - `enumerations.rs`: a Rust enum for each `Enumeration` type, with its
//!   conversions from and to the Integer code;
//! - `model_structs.rs`: the model's structs `Parameters`, `Inputs`, `State`
//!   and `Outputs`, one field per variable named like it and documented with
//!   its description and unit, and the methods that go over every field
//!   (`map`, `zip`, `State::to_vector`, `State::from_vector`).
//!
//! The field names are the variable names, so a variable the code uses that
//! the XML lacks fails to compile naming the field, an output the code does
//! not compute fails to compile naming the missing field, and a variable the
//! code needs with another type or causality fails here with a message
//! naming it.

use std::fmt::Write as _;
use std::path::Path;

use model_description::codegen::{field_doc, is_identifier, option_f64, rust_f64, variables_table};
use model_description::{ANNOTATION_TOOL, ModelDescription, ScalarVariable, SimpleType};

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

/// The continuous states in the order of the model's state vector
/// (`StateVector`): `ModelStructure/Derivatives` must list their derivatives,
/// `der(x)` and so on, in this order, as Model Exchange exchanges them.
const STATES: &[&str] = &["x", "y", "v", "beta", "psi", "w_z"];

/// One of the model's structs that hold the variables, which build.rs
/// writes into `model_structs.rs`.
struct ModelStruct {
    /// The Rust name.
    name: &'static str,
    /// The variables it holds: those whose [`home`] this is.
    home: &'static str,
    /// Whether its Real fields have the number type `T` (`f64` by default,
    /// a dual number for the directional derivatives) rather than `f64`.
    generic: bool,
    /// Whether it holds Integer variables too (as `i32`, or as the Rust enum
    /// of the Enumeration type the variable's annotation names); the others
    /// hold Real variables only.
    integers: bool,
    /// Whether it has `map`, `f` applied to every field, and `zip`, `f` of
    /// the fields of two of them: only the methods the model calls, since
    /// an unused one warns.
    map: bool,
    zip: bool,
    /// Whether it has `equals`, the comparison of every field without a
    /// branch per field (the stored evaluation's key).
    compare: bool,
    /// Its doc comment, one line per element.
    doc: &'static [&'static str],
}

const MODEL_STRUCTS: &[ModelStruct] = &[
    ModelStruct {
        name: "Parameters",
        home: "parameters",
        generic: false,
        integers: true,
        map: false,
        zip: false,
        compare: false,
        doc: &[
            "The vehicle's parameters, named like `docs/model.md`'s table, in the order of the model description.",
            "",
            "They are `f64` whatever the number type of the state: nothing is differentiated with respect to them.",
        ],
    },
    ModelStruct {
        name: "Inputs",
        home: "inputs",
        generic: true,
        integers: true,
        map: false,
        zip: true,
        compare: true,
        doc: &[
            "The driver's and the environment's inputs, held constant over a step.",
            "",
            "The Real inputs have the number type `T`; the Integer ones are discrete and stay `i32`.",
        ],
    },
    ModelStruct {
        name: "State",
        home: "state",
        generic: true,
        integers: false,
        map: true,
        zip: true,
        compare: true,
        doc: &[
            "The state of equations of motion I: the continuous states of the model description.",
            "",
            "Its time derivative, `der(x)` and so on, is a `State` too.",
        ],
    },
    ModelStruct {
        name: "Outputs",
        home: "outputs",
        generic: true,
        integers: false,
        map: true,
        zip: false,
        compare: false,
        doc: &["The model's computed outputs, consistent with one state and one set of inputs."],
    },
];

/// The largest value reference the position table of `Variable::find`
/// covers: two bytes per value reference up to it.
const LARGEST_TABLED_REFERENCE: u32 = 32_767;

fn main() {
    println!("cargo:rerun-if-changed={DESCRIPTION}");
    println!("cargo:rerun-if-changed=build.rs");
    let result = std::fs::read_to_string(DESCRIPTION)
        .map_err(|e| format!("cannot read {DESCRIPTION}: {e}"))
        .and_then(|xml| ModelDescription::parse(&xml))
        .and_then(|md| check(&md).map(|()| md))
        .and_then(|md| {
            // Packaging writes the FMI 3.0 model description from this one;
            // a source it cannot translate fails here already.
            model_description::fmi3_model_description(&md)
                .map_err(|error| {
                    format!("the FMI 3.0 model description cannot be written: {error}")
                })
                .map(|_| md)
        })
        .map(|md| {
            (
                generate(&md),
                generate_enumerations(&md),
                generate_structs(&md),
            )
        });
    match result {
        Ok((interface, enumerations, structs)) => {
            let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
            let out = Path::new(&out);
            std::fs::write(out.join("model_description.rs"), interface)
                .expect("OUT_DIR is writable");
            std::fs::write(out.join("enumerations.rs"), enumerations).expect("OUT_DIR is writable");
            std::fs::write(out.join("model_structs.rs"), structs).expect("OUT_DIR is writable");
        }
        Err(message) => {
            eprintln!("error in {DESCRIPTION}: {message}");
            std::process::exit(1);
        }
    }
}

/// The `Enumeration` type of `TypeDefinitions` named `name`, if there is one.
fn enumeration<'a>(md: &'a ModelDescription, name: &str) -> Option<&'a SimpleType> {
    md.simple_type(name).filter(|t| t.kind == "Enumeration")
}

fn check(md: &ModelDescription) -> Result<(), String> {
    md.check_source_attributes(
        "Cargo.toml",
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_LICENSE"),
    )?;
    let (Some(co_simulation), Some(model_exchange)) = (&md.co_simulation, &md.model_exchange)
    else {
        return Err(
            "the FMU implements both interfaces: the model description needs \
             <CoSimulation modelIdentifier=...> and <ModelExchange modelIdentifier=...>"
                .into(),
        );
    };
    if model_exchange.model_identifier != co_simulation.model_identifier {
        return Err(format!(
            "<ModelExchange modelIdentifier=\"{}\"> differs from <CoSimulation modelIdentifier=\"{}\">; one binary implements both",
            model_exchange.model_identifier, co_simulation.model_identifier
        ));
    }
    for key in ["tolerance", "stepSize"] {
        if md.experiment_number(key)?.is_none() {
            return Err(format!("DefaultExperiment needs a {key}"));
        }
    }
    md.experiment_number("startTime")?;
    md.experiment_number("stopTime")?;
    check_derivatives(md)?;
    md.check_outputs_are_listed()?;
    md.check_value_references_fit(LARGEST_TABLED_REFERENCE)?;
    if let Some(variable) = md.variables.iter().find(|v| v.kind == "Enumeration") {
        return Err(format!(
            "variable {} is an Enumeration, which libcosim ignores (a master could not set it); \
             declare an Integer with min and max, and its codes as an Enumeration type",
            variable.name
        ));
    }
    for simple_type in md.types.iter().filter(|t| t.kind == "Enumeration") {
        check_enumeration(simple_type)?;
    }
    for variable in &md.variables {
        if let Some(rust_type) = &variable.enumeration {
            check_coded_integer(md, variable, rust_type)?;
        }
    }
    check_event_indicators(md)?;
    for variable in &md.variables {
        check_field(variable)?;
    }
    md.check_required(REQUIRED)?;
    Ok(())
}

/// A variable that a model struct holds becomes a field of the same name:
/// the name must be a Rust identifier, and the type one the struct can hold
/// (the state and the outputs are Real numbers, which the dual numbers of
/// the directional derivatives replace).
fn check_field(variable: &ScalarVariable) -> Result<(), String> {
    let name = &variable.name;
    let Some(model_struct) = MODEL_STRUCTS.iter().find(|s| s.home == home(variable)) else {
        return Ok(());
    };
    if !is_identifier(name) {
        return Err(format!(
            "variable \"{name}\" becomes the field of that name of {}: its name must be a letter, then letters, digits and _",
            model_struct.name
        ));
    }
    let allowed: &[&str] = if model_struct.integers {
        &["Real", "Integer"]
    } else {
        &["Real"]
    };
    if !allowed.contains(&variable.kind.as_str()) {
        let article = if variable.kind.starts_with(['A', 'E', 'I', 'O', 'U']) {
            "an"
        } else {
            "a"
        };
        return Err(format!(
            "variable {name} is {article} {} {}, a field of {}, which holds {} variables only",
            variable.kind,
            variable.causality,
            model_struct.name,
            allowed.join(" and ")
        ));
    }
    Ok(())
}

/// An Enumeration type becomes a Rust enum: its name and its items' names
/// must be Rust identifiers, its values distinct `i32` codes.
fn check_enumeration(simple_type: &SimpleType) -> Result<(), String> {
    let name = &simple_type.name;
    if !is_identifier(name) {
        return Err(format!(
            "the Enumeration type \"{name}\" becomes a Rust enum: its name must be letters, digits and _"
        ));
    }
    if simple_type.items.is_empty() {
        return Err(format!("the Enumeration type {name} has no Item"));
    }
    let mut codes = Vec::new();
    for item in &simple_type.items {
        if !is_identifier(&item.name) {
            return Err(format!(
                "item \"{}\" of the Enumeration type {name} becomes a Rust variant: its name must be letters, digits and _",
                item.name
            ));
        }
        let code: i32 = item.value.trim().parse().map_err(|_| {
            format!(
                "item {} of the Enumeration type {name} has value=\"{}\"; it must be a 32-bit integer",
                item.name, item.value
            )
        })?;
        if codes.contains(&code) {
            return Err(format!(
                "the Enumeration type {name} gives the value {code} to two items; each needs its own"
            ));
        }
        codes.push(code);
    }
    Ok(())
}

/// An Integer held as a Rust enum: its range must be exactly the codes of
/// its Enumeration type, so that the range check refuses every code the enum
/// lacks, and its description must name each code as `value = name`, which
/// is what a master that reads no Enumeration shows its user.
fn check_coded_integer(
    md: &ModelDescription,
    variable: &ScalarVariable,
    rust_type: &str,
) -> Result<(), String> {
    let name = &variable.name;
    let Some(codes) = enumeration(md, rust_type) else {
        return Err(format!(
            "{name} holds a code of {rust_type}: TypeDefinitions needs an Enumeration type \
             {rust_type} with an Item for each code"
        ));
    };
    let attributes = md.effective_attributes(variable);
    let (min, max) = (attributes.min_number(), attributes.max_number());
    let mut values: Vec<i32> = codes
        .items
        .iter()
        .map(|item| {
            item.value
                .trim()
                .parse()
                .expect("checked in check_enumeration")
        })
        .collect();
    values.sort_unstable();
    let (first, last) = (values[0], values[values.len() - 1]);
    let contiguous = values.windows(2).all(|pair| pair[1] == pair[0] + 1);
    if variable.kind != "Integer"
        || !contiguous
        || min != Some(f64::from(first))
        || max != Some(f64::from(last))
    {
        return Err(format!(
            "{name} holds a code of {rust_type}, whose items have the values {values:?}: it must \
             be an Integer with min=\"{first}\" and max=\"{last}\", and the values must follow \
             each other without a gap"
        ));
    }
    let description = variable.description.as_deref().unwrap_or("");
    for item in &codes.items {
        let named = format!("{} = {}", item.value.trim(), item.name);
        if !description.contains(&named) {
            return Err(format!(
                "the description of {name} must name the code {} of {rust_type} as \"{named}\"",
                item.value.trim()
            ));
        }
    }
    Ok(())
}

/// Checks that the state derivatives are `der(x)`, ... of [`STATES`], in
/// that order in `ModelStructure/Derivatives`, each pointing to its state.
fn check_derivatives(md: &ModelDescription) -> Result<(), String> {
    let listed: Vec<&str> = md
        .derivatives
        .iter()
        .map(|u| {
            md.variable_at(u.index)
                .map_or("(no such variable)", |v| v.name.as_str())
        })
        .collect();
    let expected: Vec<String> = STATES.iter().map(|s| format!("der({s})")).collect();
    if listed != expected {
        return Err(format!(
            "ModelStructure/Derivatives lists {listed:?}; the code's state vector needs {expected:?}, in this order"
        ));
    }
    let derivatives = md
        .derivatives
        .iter()
        .filter_map(|u| md.variable_at(u.index));
    for (variable, state) in derivatives.zip(STATES) {
        let Some(state_variable) = variable.derivative.and_then(|i| md.variable_at(i)) else {
            return Err(format!(
                "{} must have derivative=\"index of {state}\"",
                variable.name
            ));
        };
        if state_variable.name != *state || role(variable) != "Derivative" {
            return Err(format!(
                "{} must be a local Real with derivative=\"index of {state}\", not of {}",
                variable.name, state_variable.name
            ));
        }
        if role(state_variable) != "State" {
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

/// Where the instance keeps a variable's value: the model struct it is a
/// field of, or `event_indicators`, which the simulation computes apart from
/// the model's structs.
fn home(variable: &ScalarVariable) -> &'static str {
    match (variable.causality.as_str(), variable.initial.as_deref()) {
        ("input", _) => "inputs",
        ("parameter", _) => "parameters",
        ("output", Some("exact")) => "state",
        _ if variable.derivative.is_some() => "derivatives",
        _ if variable.event_indicator.is_some() => "event_indicators",
        _ => "outputs",
    }
}

/// The event indicator variables are as many as `numberOfEventIndicators`,
/// the length of the array `fmi2GetEventIndicators` fills: FMI 3.0 counts
/// its event indicators by these variables, FMI 2.0 by the attribute, and
/// both must agree.
fn check_event_indicators(md: &ModelDescription) -> Result<(), String> {
    let indicators = md.event_indicators();
    if indicators.len() != md.number_of_event_indicators {
        let names: Vec<&str> = indicators.iter().map(|v| v.name.as_str()).collect();
        return Err(format!(
            "numberOfEventIndicators=\"{}\", but {} variables are annotated as event indicators \
             ({names:?}); list each event indicator as <EventIndicator variable=\"...\"/> in \
             <VendorAnnotations><Tool name=\"{ANNOTATION_TOOL}\"><Variables>, or correct \
             numberOfEventIndicators",
            md.number_of_event_indicators,
            indicators.len()
        ));
    }
    Ok(())
}

/// The `Role` of a variable: what it is to the model.
fn role(variable: &ScalarVariable) -> &'static str {
    match home(variable) {
        "inputs" => "Input",
        "parameters" => "Parameter",
        "state" => "State",
        "derivatives" => "Derivative",
        "event_indicators" => "EventIndicator",
        _ => "Output",
    }
}

/// The field of the time derivative of the state that holds the variable `der(x)`.
fn state_of_derivative(name: &str) -> &str {
    name.strip_prefix("der(")
        .and_then(|n| n.strip_suffix(')'))
        .unwrap_or(name)
}

/// A variable's `nominal` (its own or its declared type's), 1 where neither gives one.
fn nominal(md: &ModelDescription, variable: &ScalarVariable) -> String {
    let attributes = md.effective_attributes(variable);
    rust_f64(attributes.nominal_number().unwrap_or(1.0))
}

fn generate(md: &ModelDescription) -> String {
    let mut variables: Vec<&ScalarVariable> = md.variables.iter().collect();
    variables.sort_by_key(|v| v.value_reference);
    let states = md.continuous_states();
    // The type and value of a constant array: `[u32; 2] = [1, 2]`.
    let array = |element: &str, values: Vec<String>| {
        format!("[{element}; {}] = [{}]", values.len(), values.join(", "))
    };
    let states_of = |value: &dyn Fn(&ScalarVariable, &ScalarVariable) -> String| {
        states
            .iter()
            .map(|pair| value(pair.state, pair.derivative))
            .collect::<Vec<_>>()
    };
    let state_references = array(
        "u32",
        states_of(&|state, _| state.value_reference.to_string()),
    );
    let derivatives = array(
        "u32",
        states_of(&|_, derivative| derivative.value_reference.to_string()),
    );
    let nominals = array("f64", states_of(&|state, _| nominal(md, state)));
    // Checked to be as many as NUMBER_OF_EVENT_INDICATORS, which the type says.
    let event_indicators = format!(
        "[ValueReference; NUMBER_OF_EVENT_INDICATORS] = [{}]",
        md.event_indicators()
            .iter()
            .map(|v| v.value_reference.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let enumerations = array(
        "ValueReference",
        variables
            .iter()
            .filter(|v| v.enumeration.is_some())
            .map(|v| v.value_reference.to_string())
            .collect(),
    );
    let checked = |key| md.experiment_number(key).expect("checked");
    let mut out = format!(
        "// Generated by build.rs from {DESCRIPTION}. Do not edit.

/// The GUID of the model description, checked by `fmi2Instantiate`.
pub const GUID: &str = {guid:?};
/// The model identifier: the name of the binary and the archive.
pub const MODEL_IDENTIFIER: &str = {identifier:?};
/// `numberOfEventIndicators`: the event indicators of Model Exchange.
pub const NUMBER_OF_EVENT_INDICATORS: usize = {indicators};
/// The value references of the continuous states, in the order of `ModelStructure/Derivatives` and of `StateVector`.
pub const CONTINUOUS_STATES: {states};
/// The `nominal` of each continuous state, in the same order: the scale of its absolute tolerance.
pub const CONTINUOUS_STATE_NOMINALS: {nominals};
/// The value references of the state derivatives, `der(x)` and so on, in the same order.
pub const STATE_DERIVATIVES: {derivatives};
/// The value references of the event indicator variables, in the order of the event indicators' array.
pub const EVENT_INDICATOR_VARIABLES: {event_indicators};
/// The value references of the Integer variables that hold the codes of an Enumeration type, sorted: FMI 3.0's Enumeration variables.
pub const ENUMERATION_VARIABLES: {enumerations};
/// The value reference of FMI 3.0's independent variable `{time}`, which the FMI 3.0 model description adds: the simulation time.
pub const FMI3_TIME: ValueReference = {time_reference};
/// The `<DefaultExperiment>` of the model description.
pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {{ start_time: {start}, stop_time: {stop}, tolerance: {tolerance}, step_size: {step} }};

",
        guid = md.guid,
        identifier = md.co_simulation.as_ref().expect("checked").model_identifier,
        indicators = md.number_of_event_indicators,
        time = model_description::fmi3::TIME.name,
        time_reference = model_description::fmi3::TIME.value_reference,
        states = state_references,
        start = rust_f64(checked("startTime").unwrap_or(0.0)),
        stop = option_f64(checked("stopTime")),
        tolerance = rust_f64(checked("tolerance").expect("checked")),
        step = rust_f64(checked("stepSize").expect("checked")),
    );
    let w = &mut out;

    w.push_str(&variables_table(md, &variables, |v| {
        (
            format!(", role: Role::{}", role(v)),
            format!(", nominal: {}", nominal(md, v)),
        )
    }));

    generate_start_values(w, &variables);
    generate_accessors(w, &variables);
    generate_step_value_positions(w, &variables);
    out
}

/// `STEP_VALUES` and `STEP_VALUE_POSITIONS`: how many values
/// `Variables::step_values` gives, and the position of each value
/// reference's among them (`u8::MAX` for the others), a table up to the
/// largest value reference among them.
fn generate_step_value_positions(w: &mut String, variables: &[&ScalarVariable]) {
    let step_values: Vec<&&ScalarVariable> = variables
        .iter()
        .filter(|v| {
            v.kind == "Real" && matches!(home(v), "inputs" | "state" | "outputs" | "derivatives")
        })
        .collect();
    assert!(
        step_values.len() < usize::from(u8::MAX),
        "more step values than a u8 counts"
    );
    let largest = step_values
        .iter()
        .map(|v| v.value_reference)
        .max()
        .unwrap_or(0);
    let mut positions = vec![u8::MAX; largest as usize + 1];
    for (position, v) in step_values.iter().enumerate() {
        positions[v.value_reference as usize] = position as u8;
    }
    let positions: Vec<String> = positions.iter().map(u8::to_string).collect();
    writeln!(
        w,
        "/// How many values `Variables::step_values` gives: the Real inputs, states, outputs and state derivatives."
    )
    .unwrap();
    writeln!(w, "pub const STEP_VALUES: usize = {};\n", step_values.len()).unwrap();
    writeln!(
        w,
        "/// By value reference, the position of the variable's value in `Variables::step_values`, `u8::MAX` if it has none there."
    )
    .unwrap();
    writeln!(
        w,
        "pub const STEP_VALUE_POSITIONS: [u8; {}] = [{}];\n",
        positions.len(),
        positions.join(", ")
    )
    .unwrap();
}

/// `enumerations.rs`: for each Enumeration type, a Rust enum of the same
/// name whose discriminants are the items' values, and its conversions from
/// and to the Integer code.
fn generate_enumerations(md: &ModelDescription) -> String {
    let mut out = format!("// Generated by build.rs from {DESCRIPTION}. Do not edit.\n\n");
    let w = &mut out;
    for simple_type in md.types.iter().filter(|t| t.kind == "Enumeration") {
        let name = &simple_type.name;
        let description = simple_type.description.as_deref().unwrap_or(name);
        writeln!(w, "/// {description}").unwrap();
        writeln!(
            w,
            "///\n/// The model description's Enumeration type `{name}`."
        )
        .unwrap();
        writeln!(w, "#[derive(Clone, Copy, Debug, PartialEq, Eq)]").unwrap();
        writeln!(w, "pub enum {name} {{").unwrap();
        for item in &simple_type.items {
            if let Some(description) = &item.description {
                writeln!(w, "    /// {description}").unwrap();
            }
            writeln!(w, "    {} = {},", item.name, item.value.trim()).unwrap();
        }
        writeln!(w, "}}\n").unwrap();
        writeln!(w, "impl TryFrom<i32> for {name} {{").unwrap();
        writeln!(w, "    /// The code that names no item.").unwrap();
        writeln!(w, "    type Error = i32;\n").unwrap();
        writeln!(w, "    fn try_from(code: i32) -> Result<Self, i32> {{").unwrap();
        writeln!(w, "        match code {{").unwrap();
        for item in &simple_type.items {
            writeln!(
                w,
                "            {} => Ok({name}::{}),",
                item.value.trim(),
                item.name
            )
            .unwrap();
        }
        writeln!(w, "            _ => Err(code),\n        }}\n    }}\n}}\n").unwrap();
        writeln!(w, "impl From<{name}> for i32 {{").unwrap();
        writeln!(
            w,
            "    fn from(value: {name}) -> i32 {{\n        value as i32\n    }}\n}}\n"
        )
        .unwrap();
    }
    out
}

/// `model_structs.rs`: the number of states and the state vector, the
/// model's structs of [`MODEL_STRUCTS`] with a field for each variable they
/// hold, in the order of the model description, and their methods.
fn generate_structs(md: &ModelDescription) -> String {
    let mut out = format!("// Generated by build.rs from {DESCRIPTION}. Do not edit.\n\n");
    let w = &mut out;
    let states: Vec<&str> = md
        .continuous_states()
        .iter()
        .map(|pair| pair.state.name.as_str())
        .collect();
    writeln!(
        w,
        "/// The number of continuous states, the entries of `ModelStructure/Derivatives`."
    )
    .unwrap();
    writeln!(w, "pub const STATES: usize = {};\n", states.len()).unwrap();
    writeln!(
        w,
        "/// A state vector as the integrator sees it: `[{}]`, the order of `ModelStructure/Derivatives`.",
        states.join(", ")
    )
    .unwrap();
    writeln!(
        w,
        "pub type StateVector = nalgebra::SVector<f64, STATES>;\n"
    )
    .unwrap();
    for model_struct in MODEL_STRUCTS {
        let fields: Vec<&ScalarVariable> = md
            .variables
            .iter()
            .filter(|v| home(v) == model_struct.home)
            .collect();
        generate_struct(w, md, model_struct, &fields);
        if model_struct.map || model_struct.zip {
            generate_field_methods(w, model_struct, &fields);
        }
        if model_struct.compare {
            generate_comparisons(w, model_struct, &fields);
        }
    }
    generate_state_vector(w, &states);
    out
}

/// The struct with its doc comment, derives and one documented field per variable.
fn generate_struct(
    w: &mut String,
    md: &ModelDescription,
    model_struct: &ModelStruct,
    fields: &[&ScalarVariable],
) {
    for line in model_struct.doc {
        writeln!(w, "///{}{line}", if line.is_empty() { "" } else { " " }).unwrap();
    }
    if fields
        .iter()
        .any(|v| v.name.chars().any(|c| c.is_ascii_uppercase()))
    {
        writeln!(w, "#[allow(non_snake_case)]").unwrap();
    }
    writeln!(w, "#[derive(Clone, Copy, Debug, PartialEq)]").unwrap();
    let parameter = if model_struct.generic {
        "<T = f64>"
    } else {
        ""
    };
    writeln!(w, "pub struct {}{parameter} {{", model_struct.name).unwrap();
    for v in fields {
        w.push_str(&field_doc(md, v));
        writeln!(w, "    pub {}: {},", v.name, field_type(model_struct, v)).unwrap();
    }
    writeln!(w, "}}\n").unwrap();
}

/// The Rust type of the field that holds the variable `v`.
fn field_type<'a>(model_struct: &ModelStruct, v: &'a ScalarVariable) -> &'a str {
    match (v.kind.as_str(), v.enumeration.as_deref()) {
        ("Real", _) if model_struct.generic => "T",
        ("Real", _) => "f64",
        ("Integer", Some(rust_type)) => rust_type,
        _ => "i32",
    }
}

/// `map` and `zip`, as [`MODEL_STRUCTS`] asks: each Real field `f` of the
/// field (of the fields of both), each Integer field that of `self`.
fn generate_field_methods(w: &mut String, model_struct: &ModelStruct, fields: &[&ScalarVariable]) {
    let name = model_struct.name;
    let each_field = |w: &mut String, real: &dyn Fn(&str) -> String| {
        for v in fields {
            let value = if v.kind == "Real" {
                real(&v.name)
            } else {
                format!("self.{}", v.name)
            };
            writeln!(w, "            {}: {value},", v.name).unwrap();
        }
    };
    writeln!(w, "impl<T: Copy> {name}<T> {{").unwrap();
    if model_struct.map {
        writeln!(w, "    /// The `{name}` with `f` applied to each field.").unwrap();
        writeln!(
            w,
            "    fn map<U>(&self, f: impl Fn(T) -> U) -> {name}<U> {{\n        {name} {{"
        )
        .unwrap();
        each_field(w, &|field| format!("f(self.{field})"));
        writeln!(w, "        }}\n    }}").unwrap();
        if model_struct.zip {
            writeln!(w).unwrap();
        }
    }
    if model_struct.zip {
        let integers = if model_struct.integers {
            ", the Integer fields those of `self`"
        } else {
            ""
        };
        writeln!(
            w,
            "    /// The `{name}` whose each Real field is `f` of that field of `self` and of `other`{integers}."
        )
        .unwrap();
        writeln!(
            w,
            "    fn zip<U: Copy, V>(&self, other: &{name}<U>, f: impl Fn(T, U) -> V) -> {name}<V> {{\n        {name} {{"
        )
        .unwrap();
        each_field(w, &|field| format!("f(self.{field}, other.{field})"));
        writeln!(w, "        }}\n    }}").unwrap();
    }
    writeln!(w, "}}\n").unwrap();
}

/// `equals`, `==` of every field, for the `f64` form of the struct: one
/// comparison per field joined by `&`, with no branch per field, for the
/// stored evaluation of the simulation, which compares the state and the
/// inputs twice per step.
fn generate_comparisons(w: &mut String, model_struct: &ModelStruct, fields: &[&ScalarVariable]) {
    let equals = fields
        .iter()
        .map(|v| format!("(self.{0} == other.{0})", v.name))
        .collect::<Vec<_>>()
        .join("\n            & ");
    let name = model_struct.name;
    writeln!(w, "impl {name} {{").unwrap();
    writeln!(
        w,
        "    /// Whether every field is `==` that of `other`: `self == other`, without a branch per field."
    )
    .unwrap();
    writeln!(
        w,
        "    #[inline]\n    pub fn equals(&self, other: &Self) -> bool {{\n        {equals}\n    }}\n}}\n"
    )
    .unwrap();
}

/// `State::to_vector` and `State::from_vector`, in the order of the states'
/// derivatives in `ModelStructure/Derivatives` (which [`check_derivatives`]
/// checks is that of [`STATES`]).
fn generate_state_vector(w: &mut String, states: &[&str]) {
    let components: Vec<String> = states.iter().map(|s| format!("self.{s}")).collect();
    writeln!(w, "impl State {{").unwrap();
    writeln!(w, "    /// The state as the integrator's vector.").unwrap();
    writeln!(
        w,
        "    pub fn to_vector(&self) -> StateVector {{\n        StateVector::from([{}])\n    }}\n",
        components.join(", ")
    )
    .unwrap();
    writeln!(w, "    /// The state from the integrator's vector.").unwrap();
    writeln!(
        w,
        "    pub fn from_vector(y: &StateVector) -> Self {{\n        Self {{"
    )
    .unwrap();
    for (position, state) in states.iter().enumerate() {
        writeln!(w, "            {state}: y[{position}],").unwrap();
    }
    writeln!(w, "        }}\n    }}\n}}").unwrap();
}

/// The Rust expression of a variable's start value, typed for its field.
fn start_expression(v: &ScalarVariable) -> String {
    let start = v.start.as_deref().expect("checked in check()");
    match (v.kind.as_str(), v.enumeration.as_deref()) {
        ("Integer", Some(rust_type)) => format!(
            "{rust_type}::try_from({}_i32).expect(\"the start value of {} is a code of {rust_type}\")",
            start.trim(),
            v.name
        ),
        ("Real", _) => rust_f64(v.start_number().expect("checked by the reader")),
        ("Integer", _) => format!("{}_i32", start.trim()),
        ("Boolean", _) => (start.trim() == "true" || start.trim() == "1").to_string(),
        _ => format!("{start:?}"),
    }
}

fn generate_start_values(w: &mut String, variables: &[&ScalarVariable]) {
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

fn generate_accessors(w: &mut String, variables: &[&ScalarVariable]) {
    let settable_reals = variables.iter().filter(|v| {
        v.kind == "Real" && !matches!(home(v), "outputs" | "derivatives" | "event_indicators")
    });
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

    writeln!(
        w,
        "    /// The value of a Real variable that is stored or computed in `evaluation`, the model evaluated at these variables: what `fmi2GetReal` reads, one `match` for every kind of variable. `None` for an event indicator, which the simulation computes apart, and for a value reference of no Real variable."
    )
    .unwrap();
    writeln!(
        w,
        "    #[inline]\n    pub fn real_or_computed(&self, evaluation: &crate::model::Evaluation, vr: u32) -> Option<f64> {{\n        match vr {{"
    )
    .unwrap();
    for v in variables.iter().filter(|v| v.kind == "Real") {
        let place = match home(v) {
            "outputs" => format!("evaluation.outputs.{}", v.name),
            "derivatives" => format!("evaluation.derivatives.{}", state_of_derivative(&v.name)),
            "event_indicators" => continue,
            home => format!("self.{home}.{}", v.name),
        };
        writeln!(w, "            {} => Some({place}),", v.value_reference).unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n").unwrap();

    // The values a master reads after every step, in one array, and the
    // position of each in it by value reference.
    let step_values: Vec<&&ScalarVariable> = variables
        .iter()
        .filter(|v| {
            v.kind == "Real" && matches!(home(v), "inputs" | "state" | "outputs" | "derivatives")
        })
        .collect();
    let places: Vec<String> = step_values
        .iter()
        .map(|v| match home(v) {
            "outputs" => format!("evaluation.outputs.{}", v.name),
            "derivatives" => format!("evaluation.derivatives.{}", state_of_derivative(&v.name)),
            home => format!("self.{home}.{}", v.name),
        })
        .collect();
    writeln!(
        w,
        "    /// The Real inputs, states, outputs and state derivatives, which change from step to step, stored or computed in `evaluation`, the model evaluated at these variables: the values `fmi2GetReal` reads after a step, in the order of value references; `STEP_VALUE_POSITIONS` gives the position of each."
    )
    .unwrap();
    writeln!(
        w,
        "    #[inline]\n    pub fn step_values(&self, evaluation: &crate::model::Evaluation) -> [f64; STEP_VALUES] {{\n        [\n            {},\n        ]\n    }}\n",
        places.join(",\n            ")
    )
    .unwrap();

    let integers: Vec<&&ScalarVariable> =
        variables.iter().filter(|v| v.kind == "Integer").collect();
    writeln!(w, "    /// The value of a stored Integer variable.").unwrap();
    writeln!(
        w,
        "    pub fn integer(&self, vr: u32) -> Option<i32> {{\n        match vr {{"
    )
    .unwrap();
    for v in &integers {
        let read = match &v.enumeration {
            Some(_) => format!("i32::from(self.{}.{})", home(v), v.name),
            None => format!("self.{}.{}", home(v), v.name),
        };
        writeln!(w, "            {} => Some({read}),", v.value_reference).unwrap();
    }
    writeln!(w, "            _ => None,\n        }}\n    }}\n").unwrap();

    writeln!(w, "    /// Stores an Integer value; `None` for an unknown value reference or a code its Rust enum lacks.").unwrap();
    writeln!(w, "    pub fn set_integer(&mut self, vr: u32, value: i32) -> Option<()> {{\n        match vr {{").unwrap();
    for v in &integers {
        let write = match &v.enumeration {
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
