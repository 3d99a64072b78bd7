//! The directional derivatives section of the documentation page: for each
//! interface that declares `providesDirectionalDerivative="true"`, the knowns
//! and unknowns of `fmi2GetDirectionalDerivative` (read from the model
//! description), and how the FMU computes them (after
//! `src/fmi2/directional_derivative.rs`).

use super::html::{Row, Table, section};
use super::model_exchange::links;
use crate::model_description::{Interface, ModelDescription, ScalarVariable};

pub const ID: &str = "directional-derivatives";
pub const TITLE: &str = "Directional derivatives";

const LEAD: &str = r#"
<p><code>fmi2GetDirectionalDerivative</code> returns <code>dvUnknown = J * dvKnown</code>,
where <code>J</code> holds the partial derivatives of the unknowns with respect to the
knowns at the instance's current time, state, inputs and mode. They are exact to rounding:
the FMU evaluates the model once more on dual numbers (forward-mode automatic
differentiation) along the direction <code>dvKnown</code>, so a call costs about one
evaluation of the model however many knowns and unknowns it names, and a whole Jacobian
takes one call per column.</p>
"#;

const NOTES: &str = r#"
<ul>
<li>Model Exchange: the Jacobian of the right-hand side, for an implicit solver or a
linearisation <code>(A, B, C, D)</code> of the model about its current point. A state among
the unknowns is a known as well, whose derivative with respect to itself is 1.</li>
<li>Co-Simulation: the direct feedthrough of the inputs to the outputs at the current
communication point, with the state held: the states among the outputs do not move with an
input at the same instant, and give 0. It is not the sensitivity of the next
<code>fmi2DoStep</code>'s result.</li>
<li>The mode is held: a change of mode is an event, not a derivative. At a kink of the
model (where <code>w_mot = max(v*i_g*i_t/R, w_idle)</code> changes branch, or at
<code>v = v_blend</code>) the derivative is that of the branch the current values
select.</li>
<li>Parameters and the discrete input <code>gear</code> are no knowns: a gear has no
derivative, and the parameters enter the model as constants. A value reference that is no
known (or no unknown) of the interface, or a seed that is NaN or Inf, is refused with
<code>fmi2Error</code> and a message, and nothing is written.</li>
</ul>
"#;

/// The section, or nothing when no interface provides directional derivatives.
pub fn render(description: &ModelDescription) -> String {
    if !provided(description) {
        return String::new();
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
    let body = format!("{LEAD}{}{NOTES}", table.render());
    section(ID, TITLE, &body)
}

/// Whether either interface declares `providesDirectionalDerivative="true"`.
pub fn provided(description: &ModelDescription) -> bool {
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
