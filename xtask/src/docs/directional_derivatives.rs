//! The block of the directional derivatives section of docs/fmu.md: for each
//! interface that declares `providesDirectionalDerivative="true"`, the knowns
//! and unknowns of `fmi2GetDirectionalDerivative`, read from the model
//! description (how the FMU computes them is src/core/derivatives.rs).

use super::html::{Row, Table};
use super::model_exchange::links;
use crate::model_description::{Interface, ModelDescription, ScalarVariable};

/// The knowns and unknowns per interface; `None`, which leaves the section
/// out, when no interface provides directional derivatives.
pub fn knowns_and_unknowns(description: &ModelDescription) -> Option<String> {
    if !provided(description) {
        return None;
    }
    let states: Vec<&ScalarVariable> = description
        .continuous_states()
        .iter()
        .map(|pair| pair.state)
        .collect();
    let derivatives: Vec<&ScalarVariable> = description
        .continuous_states()
        .iter()
        .map(|pair| pair.derivative)
        .collect();
    let real_inputs: Vec<&ScalarVariable> = description
        .variables
        .iter()
        .filter(|variable| variable.causality == "input" && variable.kind == "Real")
        .collect();
    let outputs: Vec<&ScalarVariable> = description.variables_of(&description.outputs).collect();

    let mut table = Table::new(
        "directional-derivatives",
        &["Interface", "Knowns", "Unknowns"],
    );
    if provides(&description.model_exchange) {
        table.push(Row {
            id: None,
            cells: vec![
                "Model Exchange".to_string(),
                format!(
                    "the continuous states {}; the Real inputs {}",
                    links(&states),
                    links(&real_inputs)
                ),
                format!(
                    "the state derivatives {}; the outputs {}",
                    links(&derivatives),
                    links(&outputs)
                ),
            ],
        });
    }
    if provides(&description.co_simulation) {
        table.push(Row {
            id: None,
            cells: vec![
                "Co-Simulation".to_string(),
                format!("the Real inputs {}", links(&real_inputs)),
                format!("the outputs {}, with the state held", links(&outputs)),
            ],
        });
    }
    Some(table.render())
}

/// Whether either interface declares `providesDirectionalDerivative="true"`.
fn provided(description: &ModelDescription) -> bool {
    provides(&description.model_exchange) || provides(&description.co_simulation)
}

fn provides(interface: &Option<Interface>) -> bool {
    interface.as_ref().is_some_and(|interface| {
        interface
            .capabilities
            .iter()
            .any(|(name, value)| name == "providesDirectionalDerivative" && value == "true")
    })
}
