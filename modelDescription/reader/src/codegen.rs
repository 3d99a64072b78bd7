//! What the FMUs' build scripts share when they write the Rust side of a
//! model description: the checks every FMU's code relies on, and the text of
//! Rust literals, names and tables. Each build script keeps only what its
//! own code needs.

use std::fmt::Write as _;

use crate::{ModelDescription, ScalarVariable, number};

impl ModelDescription {
    /// A `DefaultExperiment` attribute as a number, if it is given.
    pub fn experiment_number(&self, key: &str) -> Result<Option<f64>, String> {
        let attributes = self.default_experiment.as_deref().unwrap_or_default();
        attributes
            .iter()
            .find(|(name, _)| name == key)
            .map(|(_, text)| {
                number(text).map_err(|error| format!("DefaultExperiment {key}{error}"))
            })
            .transpose()
    }

    /// Every output, and no other variable, is an unknown of
    /// `ModelStructure/Outputs`: a variable added to `ModelVariables` shifts
    /// no index, but an entry written with the wrong one names another
    /// variable.
    pub fn check_outputs_are_listed(&self) -> Result<(), String> {
        let listed: Vec<&str> = self
            .variables_of(&self.outputs)
            .map(|v| v.name.as_str())
            .collect();
        if let Some(v) = self
            .variables
            .iter()
            .find(|v| v.causality == "output" && !listed.contains(&v.name.as_str()))
        {
            return Err(format!(
                "the output {} is not in ModelStructure/Outputs: add <Unknown index=\"{}\"/> with its dependencies",
                v.name,
                self.variables
                    .iter()
                    .position(|w| w.name == v.name)
                    .map_or(0, |i| i + 1)
            ));
        }
        if let Some(v) = self
            .variables_of(&self.outputs)
            .find(|v| v.causality != "output")
        {
            return Err(format!(
                "ModelStructure/Outputs lists {}, which is a {}, not an output: check the index",
                v.name, v.causality
            ));
        }
        Ok(())
    }

    /// The attributes a source model description shares with the crate it
    /// is built into: `version` and `license` as the crate's `manifest`
    /// (`Cargo.toml`) gives them, and no `generationDateAndTime`, which
    /// packaging sets from the commit.
    pub fn check_source_attributes(
        &self,
        manifest: &str,
        version: &str,
        license: &str,
    ) -> Result<(), String> {
        for (attribute, declared, cargo) in [
            ("version", &self.version, version),
            ("license", &self.license, license),
        ] {
            if declared.as_deref() != Some(cargo) {
                return Err(format!(
                    "fmiModelDescription {attribute}={declared:?} differs from {manifest}'s \
                     \"{cargo}\"; write the same in both"
                ));
            }
        }
        if let Some(date) = &self.generation_date_and_time {
            return Err(format!(
                "fmiModelDescription has generationDateAndTime=\"{date}\": `cargo xtask fmu` sets \
                 it from the commit when it packs the FMU, so the source must not"
            ));
        }
        Ok(())
    }

    /// Every variable the code reads or writes by name is there, as the
    /// `(name, kind, causality)` the code needs.
    pub fn check_required(&self, required: &[(&str, &str, &str)]) -> Result<(), String> {
        for (name, kind, causality) in required {
            match self.variables.iter().find(|v| v.name == *name) {
                None => {
                    return Err(format!(
                        "the code needs a {kind} {causality} named {name}, but the model \
                         description has no variable of that name"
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

    /// A build script looks value references up in a table as long as the
    /// largest ([`positions_table`]); it stays small if they do.
    pub fn check_value_references_fit(&self, largest: u32) -> Result<(), String> {
        match self.variables.iter().find(|v| v.value_reference > largest) {
            Some(v) => Err(format!(
                "variable {} has value reference {}; the lookup table of value references ends at \
                 {largest}: give it a smaller one",
                v.name, v.value_reference
            )),
            None => Ok(()),
        }
    }
}

/// Whether `text` can be a Rust name as it stands: a letter, then letters, digits and `_`.
pub fn is_identifier(text: &str) -> bool {
    text.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && text.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// An `f64` literal that reads back as the same number: `1.5_f64`.
pub fn rust_f64(value: f64) -> String {
    format!("{value:?}_f64")
}

/// `Some(1.5_f64)` or `None`.
pub fn option_f64(value: Option<f64>) -> String {
    value.map_or("None".into(), |v| format!("Some({})", rust_f64(v)))
}

/// The word with its first letter upper case: `parameter` is `Parameter`,
/// as the variants of the generated enums are named.
pub fn capitalised(word: &str) -> String {
    let mut chars = word.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}

/// Text that rustdoc shows as it is written: a description such as
/// `v*i_g*i_t/R` is no emphasis, `[m]` no link.
pub fn markdown_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\\' | '`' | '*' | '[' | ']' | '<' | '>' => {
                out.push('\\');
                out.push(c);
            }
            '\n' | '\r' | '\t' => out.push(' '),
            _ => out.push(c),
        }
    }
    out
}

/// The doc comment of the struct field that holds `v`, indented for a
/// field: the variable's description and unit, then what the model
/// description declares for it.
pub fn field_doc(md: &ModelDescription, v: &ScalarVariable) -> String {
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
    format!("    /// {summary}.\n    ///\n    /// {declared}.\n")
}

/// The value-reference constants and the table of variables every FMU's
/// interface is generated with: the module `vr`, a constant named like each
/// variable (`der_x` for `der(x)`), and `VARIABLES`, one `Variable` per
/// variable sorted by value reference, with its name, value reference,
/// kind, causality and variability, then the fields `own(v).0` (the FMU's
/// own, each written `, name: value`), its start, min and max, then the
/// fields `own(v).1`; last the [`positions_table`].
pub fn variables_table(
    md: &ModelDescription,
    variables: &[&ScalarVariable],
    own: impl Fn(&ScalarVariable) -> (String, String),
) -> String {
    let mut out = String::new();
    let w = &mut out;
    writeln!(w, "/// Value references, named like the variables.").unwrap();
    writeln!(
        w,
        "#[allow(non_upper_case_globals, dead_code)]\npub mod vr {{"
    )
    .unwrap();
    for v in variables {
        let name = match v
            .name
            .strip_prefix("der(")
            .and_then(|n| n.strip_suffix(')'))
        {
            Some(state) => format!("der_{state}"),
            None => v.name.clone(),
        };
        writeln!(w, "    /// `{}`", v.name).unwrap();
        writeln!(w, "    pub const {name}: u32 = {};", v.value_reference).unwrap();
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
    for v in variables {
        let attributes = md.effective_attributes(v);
        let (before_start, after_max) = own(v);
        writeln!(
            w,
            "    Variable {{ name: {:?}, value_reference: {}, kind: Kind::{}, causality: Causality::{}, variability: Variability::{}{before_start}, start: {}, min: {}, max: {}{after_max} }},",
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
    w.push_str(&positions_table(variables));
    out
}

/// `POSITIONS`, the position in `VARIABLES` (the `variables` in this order,
/// sorted by value reference) of each value reference up to the largest,
/// `NO_VARIABLE` where none is.
pub fn positions_table(variables: &[&ScalarVariable]) -> String {
    let largest = variables
        .iter()
        .map(|v| v.value_reference)
        .max()
        .unwrap_or(0);
    let mut positions = vec!["NO_VARIABLE".to_string(); largest as usize + 1];
    for (position, v) in variables.iter().enumerate() {
        positions[v.value_reference as usize] = position.to_string();
    }
    let mut w = String::new();
    writeln!(
        w,
        "/// The position in [`VARIABLES`] of each value reference up to the largest, [`NO_VARIABLE`] where there is none."
    )
    .unwrap();
    writeln!(
        w,
        "const POSITIONS: [u16; {}] = [{}];\n",
        positions.len(),
        positions.join(", ")
    )
    .unwrap();
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    const SOURCE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}">
  <CoSimulation modelIdentifier="M"/>
  <DefaultExperiment stopTime="9" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="7" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn the_default_experiment_reads_as_numbers() {
        let md = ModelDescription::parse(SOURCE).expect("valid");
        assert_eq!(md.experiment_number("stopTime"), Ok(Some(9.0)));
        assert_eq!(md.experiment_number("stepSize"), Ok(Some(0.01)));
        assert_eq!(md.experiment_number("tolerance"), Ok(None));
        let md = ModelDescription::parse(&SOURCE.replace("\"9\"", "\"nine\"")).expect("valid");
        let error = md.experiment_number("stopTime").expect_err("no number");
        assert!(error.contains("stopTime=\"nine\""), "{error}");
    }

    #[test]
    fn an_output_missing_from_model_structure_or_an_input_listed_is_an_error() {
        let md = ModelDescription::parse(SOURCE).expect("valid");
        assert_eq!(md.check_outputs_are_listed(), Ok(()));
        let md = ModelDescription::parse(&SOURCE.replace("index=\"2\"", "index=\"1\"")).unwrap();
        let error = md.check_outputs_are_listed().expect_err("y is missing");
        assert!(error.contains("the output y is not in"), "{error}");
        assert!(error.contains("<Unknown index=\"2\"/>"), "{error}");
    }

    #[test]
    fn a_value_reference_beyond_the_table_is_an_error() {
        let md = ModelDescription::parse(SOURCE).expect("valid");
        assert_eq!(md.check_value_references_fit(7), Ok(()));
        let error = md.check_value_references_fit(6).expect_err("u is 7");
        assert!(
            error.contains("variable u has value reference 7"),
            "{error}"
        );
    }

    #[test]
    fn a_variable_the_code_needs_missing_or_of_another_kind_is_an_error() {
        let md = ModelDescription::parse(SOURCE).expect("valid");
        assert_eq!(md.check_required(&[("u", "Real", "input")]), Ok(()));
        let error = md.check_required(&[("w", "Real", "input")]).unwrap_err();
        assert!(
            error.contains("needs a Real input named w, but the model description has no"),
            "{error}"
        );
        let error = md
            .check_required(&[("y", "Integer", "output")])
            .unwrap_err();
        assert!(
            error.contains(
                "needs y as a Integer output, but the model description declares a Real output"
            ),
            "{error}"
        );
    }

    #[test]
    fn a_version_or_license_other_than_the_manifest_s_or_a_generation_date_is_an_error() {
        let source = SOURCE.replace(
            "guid=\"{1}\"",
            "guid=\"{1}\" version=\"1.0\" license=\"MIT\"",
        );
        let md = ModelDescription::parse(&source).expect("valid");
        assert_eq!(
            md.check_source_attributes("Cargo.toml", "1.0", "MIT"),
            Ok(())
        );
        let error = md
            .check_source_attributes("m/Cargo.toml", "1.1", "MIT")
            .unwrap_err();
        assert!(
            error.contains("version=Some(\"1.0\") differs from m/Cargo.toml's \"1.1\""),
            "{error}"
        );
        let dated = source.replace(
            "version=",
            "generationDateAndTime=\"2024-01-01T00:00:00Z\" version=",
        );
        let md = ModelDescription::parse(&dated).expect("valid");
        let error = md
            .check_source_attributes("Cargo.toml", "1.0", "MIT")
            .unwrap_err();
        assert!(
            error.contains("generationDateAndTime=\"2024-01-01T00:00:00Z\""),
            "{error}"
        );
    }

    #[test]
    fn a_field_s_doc_gives_the_description_unit_and_declaration() {
        let source = SOURCE.replace(
            "<ScalarVariable name=\"u\" valueReference=\"7\" causality=\"input\"><Real start=\"0\"/>",
            "<ScalarVariable name=\"u\" valueReference=\"7\" causality=\"input\" description=\"The input.\"><Real start=\"0\" unit=\"m/s\" min=\"-1\"/>",
        );
        let md = ModelDescription::parse(&source).expect("valid");
        assert_eq!(
            field_doc(&md, &md.variables[0]),
            "    /// The input \\[m/s\\].\n    ///\n    /// The Real input `u`, value reference 7, start 0, min -1.\n"
        );
    }

    #[test]
    fn the_positions_table_points_each_reference_to_its_variable() {
        let md = ModelDescription::parse(SOURCE).expect("valid");
        let mut variables: Vec<&ScalarVariable> = md.variables.iter().collect();
        variables.sort_by_key(|v| v.value_reference);
        let table = positions_table(&variables);
        assert!(table.contains(
            "const POSITIONS: [u16; 8] = [NO_VARIABLE, NO_VARIABLE, NO_VARIABLE, 0, \
             NO_VARIABLE, NO_VARIABLE, NO_VARIABLE, 1];"
        ));
    }

    #[test]
    fn literals_and_names_are_rusts() {
        assert_eq!(rust_f64(1.0), "1.0_f64");
        assert_eq!(rust_f64(1.38765e-3), "0.00138765_f64");
        assert_eq!(option_f64(None), "None");
        assert_eq!(option_f64(Some(-0.5)), "Some(-0.5_f64)");
        assert_eq!(capitalised("parameter"), "Parameter");
        assert!(is_identifier("F_B") && !is_identifier("der(x)") && !is_identifier("1x"));
        assert_eq!(markdown_text("v*i_g [m]"), "v\\*i_g \\[m\\]");
    }
}
