//! Generates the Rust side of the driver's interface from
//! `modelDescription/SingleTrackDriver.xml`.
//!
//! The model description is the single source of the interface: this script
//! reads it with the workspace's reader (`modelDescription/reader`), checks
//! what the code relies on, and writes `$OUT_DIR/model_description.rs`: the
//! GUID, the model identifier, the default experiment, one value-reference
//! constant per variable (`vr::delta`), the variable table with causality,
//! variability, start, min and max, the position of each value reference in
//! it, and the structs `Parameters`, `Inputs` and `Outputs` with one field
//! per variable named like it, their start values and the accessors that map
//! a value reference to a field.
//!
//! A variable the code uses that the XML lacks fails to compile naming the
//! field; one the code needs with another type or causality, or an interface
//! the driver does not implement, fails here with a message naming it.

use std::fmt::Write as _;
use std::path::Path;

use model_description::codegen::{
    capitalised, is_identifier, markdown_text, option_f64, positions_table, rust_f64,
};
use model_description::{ModelDescription, ScalarVariable};

const DESCRIPTION: &str = "../modelDescription/SingleTrackDriver.xml";

/// The largest value reference the position table covers: two bytes per
/// value reference up to it.
const LARGEST_TABLED_REFERENCE: u32 = 1023;

/// The variables the code reads or writes by name, with their FMI type and
/// causality: the interface of docs/driver.md.
const REQUIRED: &[(&str, &str, &str)] = &[
    ("x", "Real", "input"),
    ("y", "Real", "input"),
    ("psi", "Real", "input"),
    ("v", "Real", "input"),
    ("w_mot", "Real", "input"),
    ("delta", "Real", "output"),
    ("phi", "Real", "output"),
    ("F_B", "Real", "output"),
    ("gear", "Integer", "output"),
    ("s", "Real", "output"),
    ("e_lat", "Real", "output"),
    ("e_psi", "Real", "output"),
    ("v_target", "Real", "output"),
    ("course", "Integer", "parameter"),
    ("gear_start", "Integer", "parameter"),
];

/// One of the structs that hold the variables: its name, the causality of
/// the variables it holds, and its doc comment.
const STRUCTS: [(&str, &str, &str); 3] = [
    (
        "Parameters",
        "parameter",
        "The driver's parameters, named like docs/driver.md's table, in the order of the model description.",
    ),
    (
        "Inputs",
        "input",
        "The car as the driver reads it before a step.",
    ),
    (
        "Outputs",
        "output",
        "The driver's commands and what it sees of the course, after a step.",
    ),
];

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
                .map(|_| generate(&md))
        });
    match result {
        Ok(interface) => {
            let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
            std::fs::write(Path::new(&out).join("model_description.rs"), interface)
                .expect("OUT_DIR is writable");
        }
        Err(message) => {
            eprintln!("error in {DESCRIPTION}: {message}");
            std::process::exit(1);
        }
    }
}

fn check(md: &ModelDescription) -> Result<(), String> {
    for (attribute, declared, cargo) in [
        ("version", &md.version, env!("CARGO_PKG_VERSION")),
        ("license", &md.license, env!("CARGO_PKG_LICENSE")),
    ] {
        if declared.as_deref() != Some(cargo) {
            return Err(format!(
                "fmiModelDescription {attribute}={declared:?} differs from driver/Cargo.toml's \
                 \"{cargo}\"; write the same in both"
            ));
        }
    }
    if let Some(date) = &md.generation_date_and_time {
        return Err(format!(
            "fmiModelDescription has generationDateAndTime=\"{date}\": `cargo xtask fmu` sets it \
             from the commit when it packs the FMU, so the source must not"
        ));
    }
    if md.model_exchange.is_some() {
        return Err(
            "the driver implements Co-Simulation only: remove <ModelExchange>, which it has no \
             derivatives for"
                .into(),
        );
    }
    let Some(co_simulation) = &md.co_simulation else {
        return Err(
            "the driver is a Co-Simulation FMU: the model description needs \
             <CoSimulation modelIdentifier=...>"
                .into(),
        );
    };
    if co_simulation.model_identifier != md.model_name {
        return Err(format!(
            "<CoSimulation modelIdentifier=\"{}\"> differs from modelName=\"{}\"; the driver's \
             binary and archive are named after both",
            co_simulation.model_identifier, md.model_name
        ));
    }
    if md.experiment_number("stepSize")?.is_none() {
        return Err("DefaultExperiment needs a stepSize, the driver's sample time".into());
    }
    md.experiment_number("startTime")?;
    md.experiment_number("stopTime")?;
    md.check_outputs_are_listed()?;
    md.check_value_references_fit(LARGEST_TABLED_REFERENCE)?;
    check_no_feedthrough(md)?;
    for variable in &md.variables {
        check_variable(variable)?;
    }
    for (name, kind, causality) in REQUIRED {
        match md.variables.iter().find(|v| v.name == *name) {
            None => {
                return Err(format!(
                    "the code needs a {kind} {causality} named {name}, but the model description \
                     has no variable of that name"
                ));
            }
            Some(v) if v.kind != *kind || v.causality != *causality => {
                return Err(format!(
                    "the code needs {name} as a {kind} {causality}, but the model description \
                     declares a {} {}",
                    v.kind, v.causality
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// docs/driver.md, "Timing": the driver is a sampled controller, so no
/// output depends directly on an input, which keeps the car and the driver
/// free of an algebraic loop.
fn check_no_feedthrough(md: &ModelDescription) -> Result<(), String> {
    for unknown in &md.outputs {
        if unknown.dependencies.as_ref().is_none_or(|d| !d.is_empty()) {
            let name = md
                .variable_at(unknown.index)
                .map_or("?", |v| v.name.as_str());
            return Err(format!(
                "the output {name} has dependencies in ModelStructure/Outputs; the driver's \
                 outputs change only in DoStep, so each needs dependencies=\"\""
            ));
        }
    }
    Ok(())
}

/// A variable becomes a field of the struct of its causality: it must be an
/// input, an output or a fixed parameter, a Real or an Integer, and named
/// like a Rust field.
fn check_variable(variable: &ScalarVariable) -> Result<(), String> {
    let name = &variable.name;
    if !STRUCTS
        .iter()
        .any(|(_, causality, _)| *causality == variable.causality)
    {
        return Err(format!(
            "variable {name} has causality=\"{}\"; the driver has inputs, outputs and parameters \
             only",
            variable.causality
        ));
    }
    if variable.causality == "parameter" && variable.variability != "fixed" {
        return Err(format!(
            "the parameter {name} has variability=\"{}\"; the driver's parameters are fixed \
             (the course is sampled from them at ExitInitializationMode)",
            variable.variability
        ));
    }
    if !matches!(variable.kind.as_str(), "Real" | "Integer") {
        return Err(format!(
            "variable {name} is a {}; the driver's variables are Real or Integer (FMI 3.0: \
             Float64 or Int32, which every master can set)",
            variable.kind
        ));
    }
    if variable.enumeration.is_some() {
        return Err(format!(
            "variable {name} is annotated as an Enumeration, which libcosim ignores; the driver's \
             Integers stay Int32 in FMI 3.0"
        ));
    }
    if !is_identifier(name) {
        return Err(format!(
            "variable \"{name}\" becomes the field of that name: its name must be a letter, then \
             letters, digits and _"
        ));
    }
    Ok(())
}

fn generate(md: &ModelDescription) -> String {
    let mut variables: Vec<&ScalarVariable> = md.variables.iter().collect();
    variables.sort_by_key(|v| v.value_reference);
    let experiment = |key| md.experiment_number(key).expect("checked");
    let mut out = format!(
        "// Generated by driver/build.rs from {DESCRIPTION}. Do not edit.

/// The GUID of the model description (FMI 3.0: the instantiation token), checked at instantiation.
pub const GUID: &str = {guid:?};
/// The model identifier: the name of the binary and the archive.
pub const MODEL_IDENTIFIER: &str = {identifier:?};
/// The value reference of FMI 3.0's independent variable `{time}`, which the FMI 3.0 model description adds: the time of the last communication point.
pub const FMI3_TIME: ValueReference = {time_reference};
/// The `<DefaultExperiment>` of the model description.
pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {{ start_time: {start}, stop_time: {stop}, step_size: {step} }};

",
        guid = md.guid,
        identifier = md.co_simulation.as_ref().expect("checked").model_identifier,
        time = model_description::fmi3::TIME.name,
        time_reference = model_description::fmi3::TIME.value_reference,
        start = rust_f64(experiment("startTime").unwrap_or(0.0)),
        stop = option_f64(experiment("stopTime")),
        step = rust_f64(experiment("stepSize").expect("checked")),
    );
    let w = &mut out;
    writeln!(w, "/// Value references, named like the variables.").unwrap();
    writeln!(
        w,
        "#[allow(non_upper_case_globals, dead_code)]\npub mod vr {{"
    )
    .unwrap();
    for v in &variables {
        writeln!(w, "    /// `{}`", v.name).unwrap();
        writeln!(w, "    pub const {}: u32 = {};", v.name, v.value_reference).unwrap();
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
        let attributes = md.effective_attributes(v);
        writeln!(
            w,
            "    Variable {{ name: {:?}, value_reference: {}, kind: Kind::{}, causality: Causality::{}, variability: Variability::{}, start: {}, min: {}, max: {} }},",
            v.name,
            v.value_reference,
            v.kind,
            capitalised(&v.causality),
            capitalised(&v.variability),
            option_f64(v.start_number()),
            option_f64(attributes.min_number()),
            option_f64(attributes.max_number()),
        )
        .unwrap();
    }
    writeln!(w, "];\n").unwrap();
    w.push_str(&positions_table(&variables));

    for (name, causality, doc) in STRUCTS {
        let fields: Vec<&ScalarVariable> = md
            .variables
            .iter()
            .filter(|v| v.causality == causality)
            .collect();
        generate_struct(w, md, name, doc, &fields);
        if causality != "output" {
            generate_default(w, name, &fields);
        }
        generate_accessors(w, name, &fields);
    }
    out
}

/// The struct with its doc comment and one documented field per variable.
fn generate_struct(
    w: &mut String,
    md: &ModelDescription,
    name: &str,
    doc: &str,
    fields: &[&ScalarVariable],
) {
    writeln!(w, "/// {doc}").unwrap();
    if fields
        .iter()
        .any(|v| v.name.chars().any(|c| c.is_ascii_uppercase()))
    {
        writeln!(w, "#[allow(non_snake_case)]").unwrap();
    }
    writeln!(w, "#[derive(Clone, Copy, Debug, PartialEq)]").unwrap();
    writeln!(w, "pub struct {name} {{").unwrap();
    for v in fields {
        let attributes = md.effective_attributes(v);
        let description = v.description.as_deref().unwrap_or(&v.name);
        let mut summary = markdown_text(description.trim().trim_end_matches('.'));
        if let Some(unit) = &attributes.unit {
            write!(summary, " \\[{}\\]", markdown_text(unit)).unwrap();
        }
        let mut declared = format!(
            "The {} {} `{}`, value reference {}",
            v.kind, v.causality, v.name, v.value_reference
        );
        for (key, value) in [
            ("start", &v.start),
            ("min", &attributes.min),
            ("max", &attributes.max),
        ] {
            if let Some(value) = value {
                write!(declared, ", {key} {}", value.trim()).unwrap();
            }
        }
        writeln!(w, "    /// {summary}.\n    ///\n    /// {declared}.").unwrap();
        let rust_type = if v.kind == "Real" { "f64" } else { "i32" };
        writeln!(w, "    pub {}: {rust_type},", v.name).unwrap();
    }
    writeln!(w, "}}\n").unwrap();
}

/// `Default`: the start values of the model description.
fn generate_default(w: &mut String, name: &str, fields: &[&ScalarVariable]) {
    writeln!(w, "impl Default for {name} {{").unwrap();
    writeln!(w, "    /// The start values of the model description.").unwrap();
    writeln!(w, "    fn default() -> Self {{\n        Self {{").unwrap();
    for v in fields {
        let start = v
            .start
            .as_deref()
            .expect("the reader checks inputs and parameters have one");
        let value = match v.kind.as_str() {
            "Real" => rust_f64(v.start_number().expect("the reader checks it is a number")),
            _ => format!("{}_i32", start.trim()),
        };
        writeln!(w, "            {}: {value},", v.name).unwrap();
    }
    writeln!(w, "        }}\n    }}\n}}\n").unwrap();
}

/// `real` and `integer`, the field of a value reference read, and
/// `real_mut` and `integer_mut`, to set it (or restore it from an FMU state).
fn generate_accessors(w: &mut String, name: &str, fields: &[&ScalarVariable]) {
    writeln!(w, "impl {name} {{").unwrap();
    for (kind, rust_type, suffix) in [("Real", "f64", "real"), ("Integer", "i32", "integer")] {
        let of_kind: Vec<&&ScalarVariable> = fields.iter().filter(|v| v.kind == kind).collect();
        let arms = |w: &mut String, reference: &str| {
            for v in &of_kind {
                writeln!(
                    w,
                    "            {} => Some({reference}self.{}),",
                    v.value_reference, v.name
                )
                .unwrap();
            }
            writeln!(w, "            _ => None,\n        }}\n    }}\n").unwrap();
        };
        writeln!(w, "    /// The {kind} field with this value reference.").unwrap();
        writeln!(
            w,
            "    #[allow(clippy::match_single_binding)]\n    pub fn {suffix}(&self, vr: u32) -> Option<{rust_type}> {{\n        match vr {{"
        )
        .unwrap();
        arms(w, "");
        writeln!(
            w,
            "    /// The {kind} field with this value reference, to set it."
        )
        .unwrap();
        writeln!(
            w,
            "    #[allow(clippy::match_single_binding)]\n    pub fn {suffix}_mut(&mut self, vr: u32) -> Option<&mut {rust_type}> {{\n        match vr {{"
        )
        .unwrap();
        arms(w, "&mut ");
    }
    writeln!(w, "}}\n").unwrap();
}
