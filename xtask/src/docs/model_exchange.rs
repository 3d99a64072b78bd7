//! The blocks of the Model Exchange section of docs/fmu.md that come from the
//! model description: the continuous states in the order of the C arrays, the
//! number of event indicators, and the initial unknowns. Each is `None`, which
//! leaves the section out, when the model description has no
//! `<ModelExchange>`.

use super::html::{Row, Table, escape};
use super::interface::variable_link;
use crate::model_description::{ModelDescription, ScalarVariable};

/// The states with their derivatives, in the order of the C arrays.
pub fn continuous_states(description: &ModelDescription) -> Option<String> {
    description.model_exchange.as_ref()?;
    let states = description.continuous_states();
    let mut table = Table::new(
        "continuous-states",
        &["Index", "State", "Derivative", "Nominal", "Start"],
    );
    for (index, pair) in states.iter().enumerate() {
        let nominal = description.effective_attributes(pair.state).nominal;
        table.push(Row {
            id: None,
            cells: vec![
                escape(&index.to_string()),
                with_reference(pair.state),
                with_reference(pair.derivative),
                nominal.as_deref().map(escape).unwrap_or_default(),
                pair.state.start.as_deref().map(escape).unwrap_or_default(),
            ],
        });
    }
    Some(format!(
        "<p>{} continuous states, in this order:</p>\n{}",
        states.len(),
        table.render()
    ))
}

/// Their number, and the variables that hold them in the order of the
/// array of `fmi2GetEventIndicators`.
pub fn event_indicators(description: &ModelDescription) -> Option<String> {
    description.model_exchange.as_ref()?;
    let number = format!(
        "<p><code>numberOfEventIndicators=\"{}\"</code></p>\n",
        description.number_of_event_indicators
    );
    let indicators = description.event_indicators();
    if indicators.is_empty() {
        return Some(number);
    }
    let table = super::interface::event_indicator_variables(description).unwrap_or_default();
    Some(format!(
        "{number}<p>In the order of the array, the variables that hold them: {}.</p>\n{table}",
        links(&indicators)
    ))
}

/// What `fmi2GetReal` computes in initialization mode, from
/// `ModelStructure/InitialUnknowns`.
pub fn initial_unknowns(description: &ModelDescription) -> Option<String> {
    description.model_exchange.as_ref()?;
    let unknowns: Vec<&ScalarVariable> = description
        .variables_of(&description.initial_unknowns)
        .collect();
    if unknowns.is_empty() {
        return Some("<p>The model description declares no initial unknowns.</p>\n".to_string());
    }
    let dependencies = if description
        .initial_unknowns
        .iter()
        .all(|unknown| unknown.dependencies.is_none())
    {
        "Their dependencies are not declared: each may depend on every initial known (the \
         start values of the states and inputs, and the parameters)."
    } else {
        "Each depends on the initial knowns <code>ModelStructure</code> declares for it."
    };
    Some(format!(
        "<p>The initial unknowns: {}. {dependencies}</p>\n",
        links(&unknowns)
    ))
}

/// "x (10)": the name linked to its row, with its value reference.
fn with_reference(variable: &ScalarVariable) -> String {
    format!(
        "{} <small>({})</small>",
        variable_link(variable),
        variable.value_reference
    )
}

/// The variables' names, linked to their rows: "a, b and c".
pub fn links(variables: &[&ScalarVariable]) -> String {
    let names: Vec<String> = variables.iter().map(|v| variable_link(v)).collect();
    match names.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}
