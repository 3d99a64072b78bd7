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
