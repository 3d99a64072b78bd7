//! The Model Exchange section of the documentation page: the continuous
//! states and their order, the event indicators, what the event iteration
//! does, which inputs may change between events, and the order of the calls.
//!
//! What the model description declares (the states, the number of event
//! indicators, the inputs by variability) is read from it; what the FMU does
//! with them is authored here, after `src/fmi2/model_exchange.rs` and
//! `Simulation::event_indicator`.

use super::html::{Row, Table, escape, section};
use super::interface::variable_link;
use crate::model_description::{ModelDescription, ScalarVariable};
use singletrack::simulation::PULL_AWAY_TIME;

pub const ID: &str = "model-exchange";
pub const TITLE: &str = "Model Exchange";

const LEAD: &str = r#"
<p>In Model Exchange the importer's solver integrates the equations of motion: it sets the
time and the continuous states, reads their derivatives, and watches the event indicators for
the instants at which the car comes to rest or pulls away, and at which a spinning car turns
tail first or forwards again. The mode, rolling or stopped, and the heading are discrete
states that change only in event mode, so that between events the solver integrates
one smooth right-hand side, with any method, fixed-step or adaptive. The FMU integrates
nothing itself in this interface: the accuracy is the solver's, and the tolerance of
<code>fmi2SetupExperiment</code> is not used.</p>
"#;

/// Where the event indicator comes from and why it is continuous across its
/// own events.
const EVENT_INDICATOR: &str = r##"
<p><code>a_rest</code> is the acceleration the drive gives the car at rest (see
<a href="#low-speed">Low speed and standstill</a>): negative while the brakes, rolling
resistance and engine drag hold it, positive when the drive overcomes them. So
<code>z &gt; 0</code> exactly while the car rolls: it falls through 0 where the speed does
(the car comes to rest) and, while the car is stopped, rises through 0 where
<code>a_rest</code> turns positive (the car pulls away, brake released or throttle pressed).
Across each of these events the indicator keeps its side of 0 (coming to rest: from 0 to the
negative <code>a_rest</code>; pulling away: from 0 to just above it), so a solver that
restarts after the event finds no second crossing there. The time that turns the
acceleration into a speed only sets the scale; any positive time would do.</p>
<p>The second indicator, <code>cos(beta)</code>, is positive while the car moves
forwards along its axis and crosses 0 where a spinning car turns tail first (or forwards
again). There its brakes, rolling resistance and air drag change direction and the drive
is cut (see <a href="#spinning">Spinning</a>): the FMU holds this heading as a discrete
state, so that the right-hand side the solver integrates stays smooth, and changes it at
that event.</p>
"##;

const EVENT_ITERATION: &str = r#"
<p>Events are the indicator's zero crossings, found by the importer, and the changes of a
discrete input, made by the importer. There are no time events
(<code>nextEventTimeDefined</code> is always <code>fmi2False</code>) and no step events
(<code>completedIntegratorStepNotNeeded="true"</code>:
<code>fmi2CompletedIntegratorStep</code> may be skipped, and never asks for event mode). In
event mode, <code>fmi2NewDiscreteStates</code>:</p>
<ul>
<li>sets a speed below 0, where the solver stepped past the stop, to 0, and reports
<code>valuesOfContinuousStatesChanged = fmi2True</code>, so that the importer reads the
states again with <code>fmi2GetContinuousStates</code>; no other state ever changes at an
event;</li>
<li>sets the mode by the state and the inputs: stopped when <code>v = 0</code> and
<code>a_rest &lt;= 0</code>, else rolling;</li>
<li>sets the heading by the side slip angle: tail first when <code>cos(beta) &lt;= 0</code>,
else forwards;</li>
<li>settles both in one iteration: <code>newDiscreteStatesNeeded</code>,
<code>terminateSimulation</code> and <code>nominalsOfContinuousStatesChanged</code> are
always <code>fmi2False</code>.</li>
</ul>
<p>The FMU state of <code>fmi2GetFMUstate</code> holds the mode, the heading and the phase
too, so a restored state continues in the mode it was taken in.</p>
"#;

/// The calls of a simulation, in the order the importer makes them.
const CALL_SEQUENCE: &str = "\
fmi2Instantiate(name, fmi2ModelExchange, guid, ...)
fmi2SetupExperiment, fmi2EnterInitializationMode
fmi2SetReal / fmi2SetInteger                 parameters, start values of states and inputs
fmi2ExitInitializationMode                   -> event mode, mode of the initial state set
fmi2NewDiscreteStates                        once: newDiscreteStatesNeeded = fmi2False
fmi2EnterContinuousTimeMode
fmi2GetContinuousStates(x), fmi2GetNominalsOfContinuousStates

each solver step, and each trial point of it:
    fmi2SetTime(t), fmi2SetContinuousStates(x), fmi2SetReal(continuous inputs)
    fmi2GetDerivatives(dx), fmi2GetEventIndicators(z)
    [fmi2GetDirectionalDerivative for an implicit solver's Jacobian]
at a sign change of z (located), or to change gear:
    fmi2EnterEventMode
    fmi2SetInteger(gear), fmi2SetReal(inputs)  if they change
    fmi2NewDiscreteStates                      valuesOfContinuousStatesChanged -> read x again
    fmi2EnterContinuousTimeMode
after each accepted step: fmi2GetReal(outputs)

fmi2Terminate, fmi2FreeInstance";

/// The section, or nothing when the model description has no
/// `<ModelExchange>`.
pub fn render(description: &ModelDescription) -> String {
    if description.model_exchange.is_none() {
        return String::new();
    }
    let mut body = String::from(LEAD);
    body.push_str(&continuous_states(description));
    body.push_str(&event_indicator(description));
    body.push_str(&initialization(description));
    body.push_str("<h3 id=\"event-iteration\">Event iteration</h3>\n");
    body.push_str(EVENT_ITERATION);
    body.push_str(&inputs_between_events(description));
    body.push_str("<h3 id=\"call-sequence\">The calls of a simulation</h3>\n");
    body.push_str(&format!(
        "<pre class=\"code\">{}</pre>\n",
        escape(CALL_SEQUENCE)
    ));
    section(ID, TITLE, &body)
}

/// The states with their derivatives, in the order of the C arrays.
fn continuous_states(description: &ModelDescription) -> String {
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
    format!(
        "<h3 id=\"continuous-states\">Continuous states</h3>\n\
         <p>{} continuous states, in the order of <code>ModelStructure/Derivatives</code>: the \
         order of the arrays of <code>fmi2GetContinuousStates</code>, \
         <code>fmi2SetContinuousStates</code>, <code>fmi2GetDerivatives</code> and \
         <code>fmi2GetNominalsOfContinuousStates</code>, whose <code>nx</code> must be this \
         number. <code>fmi2SetContinuousStates</code> takes all of them or none: with a NaN or \
         Inf among them, every state stays as it was.</p>\n{}",
        states.len(),
        table.render()
    )
}

fn event_indicator(description: &ModelDescription) -> String {
    let formulas = format!(
        "rolling:  z = v + {PULL_AWAY_TIME} s * max(a_rest, 0)    [m/s]\n\
         stopped:  z = a_rest                          [m/s2]"
    );
    format!(
        "<h3 id=\"event-indicator\">Event indicators</h3>\n\
         <p><code>numberOfEventIndicators=\"{}\"</code>. The first, <code>z</code>, is the \
         mode's, which <code>fmi2GetEventIndicators</code> returns in the current mode:</p>\n\
         <pre class=\"formula\">{}</pre>\n{EVENT_INDICATOR}",
        description.number_of_event_indicators,
        escape(&formulas)
    )
}

/// What initialization mode computes, from `ModelStructure/InitialUnknowns`.
fn initialization(description: &ModelDescription) -> String {
    let unknowns: Vec<&ScalarVariable> = description
        .variables_of(&description.initial_unknowns)
        .collect();
    let computed = if unknowns.is_empty() {
        String::new()
    } else {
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
        format!(
            "In initialization mode, once the start values are set, <code>fmi2GetReal</code> \
             computes the initial unknowns of <code>ModelStructure/InitialUnknowns</code>: {}. \
             {dependencies} ",
            links(&unknowns)
        )
    };
    format!(
        "<h3 id=\"initialization\">Initialization</h3>\n<p>{computed}\
         <code>fmi2ExitInitializationMode</code> sets the mode of the initial state and enters \
         event mode, so the event iteration that FMI 2.0 prescribes after it changes nothing \
         unless inputs were set in between.</p>\n"
    )
}

/// Which inputs the importer may set in continuous-time mode, from their
/// variability.
fn inputs_between_events(description: &ModelDescription) -> String {
    let inputs = || {
        description
            .variables
            .iter()
            .filter(|variable| variable.causality == "input")
    };
    let continuous: Vec<&ScalarVariable> = inputs()
        .filter(|variable| variable.variability == "continuous")
        .collect();
    let discrete: Vec<&ScalarVariable> = inputs()
        .filter(|variable| variable.variability != "continuous")
        .collect();
    let mut text = String::from("<h3 id=\"inputs-between-events\">Inputs between events</h3>\n");
    if !continuous.is_empty() {
        text.push_str(&format!(
            "<p>{} may be set in continuous-time mode, at every point the solver evaluates, \
             and in event mode. A change that frees a stopped car (brake released, throttle \
             pressed) shows as a sign change of the event indicator.</p>\n",
            the_inputs("continuous", &continuous)
        ));
    }
    if !discrete.is_empty() {
        let (verb, it) = if discrete.len() == 1 {
            ("changes", "it")
        } else {
            ("change", "one")
        };
        text.push_str(&format!(
            "<p>{} {verb} only in event mode: in continuous-time mode, setting {it} to a \
             new value returns <code>fmi2Error</code> (setting {it} to the value it holds \
             changes nothing and is accepted, for importers that set every input at every \
             solver call). To change {it}, enter event mode, set it, and let \
             <code>fmi2NewDiscreteStates</code> settle the mode.</p>\n",
            the_inputs("discrete", &discrete)
        ));
    }
    text
}

/// "The continuous inputs a and b", "The discrete input c".
fn the_inputs(variability: &str, inputs: &[&ScalarVariable]) -> String {
    let noun = if inputs.len() == 1 { "input" } else { "inputs" };
    format!("The {variability} {noun} {}", links(inputs))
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
