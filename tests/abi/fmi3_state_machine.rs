//! The FMI 3.0 state machines of Model Exchange and Co-Simulation as a
//! table, checked against the packaged binary through its raw C symbols.
//!
//! For every function of the FMI 3.0 headers that acts on an instance and
//! every state an instance of this FMU can reach, a fresh instance is brought
//! to that state and the function called once with valid arguments. A call
//! the table allows must answer `fmi3OK` and log no error, unless the
//! capability it needs is declared absent (then `fmi3Error` and a logged error
//! that names the function); a call it forbids, or a function of the other
//! interface, must answer `fmi3Error` and log an error that names the
//! function. Either way the instance must be usable afterwards: `fmi3Reset`
//! (allowed in every state) and a whole cycle succeed.
//!
//! Reachable are, in Model Exchange, Instantiated, Initialization Mode, Event
//! Mode, Continuous-Time Mode and Terminated; in Co-Simulation, Instantiated,
//! Initialization Mode, Step Mode (after `fmi3ExitInitializationMode` and
//! after an `fmi3DoStep`) and Terminated. Not reachable are Configuration
//! and Reconfiguration Mode (no structural parameters: `fmi3EnterConfigurationMode`
//! is refused), Co-Simulation's Event Mode and Intermediate Update Mode (the
//! FMU refuses `eventModeUsed` and has no intermediate update), and Scheduled
//! Execution's states (not provided).

use fmu_test_kit::fmi3::*;
use fmu_test_kit::{Instance3, packaged3};

/// The columns of [`TABLE`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated,
}

const COLUMNS: [State; 6] = [
    State::Instantiated,
    State::InitializationMode,
    State::EventMode,
    State::ContinuousTimeMode,
    State::StepMode,
    State::Terminated,
];

/// FMI 3.0.2, sections 2.3 "State Machine and Semantics" (the common states
/// and the super states FMU State Settable and Initialized), 3.2 "State
/// Machine for Model Exchange" (Continuous-Time Mode) and 4.2 "State Machine
/// for Co-Simulation" (Step Mode): the "Allowed Function Calls" of each
/// state, with those of its super states. `x`: allowed; `.`: not; `?`: the
/// standard's development text (after 3.0.2) allows it where 3.0.2 does not
/// list it, so either answer is accepted (an OK, or a refusal with a message).
///
/// `fmi3Set{VariableType}` is restricted by the text of each state: in
/// Continuous-Time Mode only continuous inputs and states, in Event Mode and
/// Step Mode inputs and tunable parameters. So the row of each setter is for
/// the variable it is called with: `delta` (Float64, continuous input), `gear`
/// (Int32, discrete input) and `tyreModel` (Enumeration through Int64, fixed
/// parameter).
#[rustfmt::skip]
const TABLE: [(&str, &str); 38] = [
    //                                        inst init evnt cont step term
    ("fmi3SetDebugLogging",                   "x    x    x    x    x    x"),
    ("fmi3Reset",                             "x    x    x    x    x    x"),
    ("fmi3GetFMUState",                       "x    x    x    x    x    x"),
    ("fmi3SetFMUState",                       "x    x    x    x    x    x"),
    ("fmi3FreeFMUState",                      "x    x    x    x    x    x"),
    ("fmi3SerializedFMUStateSize",            "x    x    x    x    x    x"),
    ("fmi3SerializeFMUState",                 "x    x    x    x    x    x"),
    ("fmi3DeserializeFMUState",               "x    x    x    x    x    x"),
    ("fmi3EnterInitializationMode",           "x    .    .    .    .    ."),
    ("fmi3ExitInitializationMode",            ".    x    .    .    .    ."),
    ("fmi3EnterEventMode",                    ".    .    .    x    .    ."),
    ("fmi3Terminate",                         ".    .    x    x    x    ."),
    ("fmi3GetFloat64",                        "?    x    x    x    x    x"),
    ("fmi3GetInt32",                          "?    x    x    x    x    x"),
    ("fmi3GetInt64",                          "?    x    x    x    x    x"),
    ("fmi3SetFloat64",                        "x    x    x    x    x    ."),
    ("fmi3SetInt32",                          "x    x    x    .    x    ."),
    ("fmi3SetInt64",                          "x    x    .    .    .    ."),
    ("fmi3GetNumberOfContinuousStates",       "x    ?    x    ?    ?    ?"),
    ("fmi3GetNumberOfEventIndicators",        "x    ?    x    ?    ?    ?"),
    ("fmi3GetContinuousStateDerivatives",     ".    x    x    x    .    x"),
    ("fmi3GetContinuousStates",               ".    x    x    x    .    x"),
    ("fmi3GetNominalsOfContinuousStates",     ".    x    x    x    .    x"),
    ("fmi3GetEventIndicators",                ".    x    x    x    .    x"),
    ("fmi3GetDirectionalDerivative",          ".    x    x    x    x    x"),
    ("fmi3GetAdjointDerivative",              ".    x    x    x    x    x"),
    ("fmi3EnterContinuousTimeMode",           ".    .    x    .    .    ."),
    ("fmi3UpdateDiscreteStates",              ".    .    x    .    .    ."),
    ("fmi3EvaluateDiscreteStates",            ".    .    x    .    .    ."),
    ("fmi3SetTime",                           ".    .    .    x    .    ."),
    ("fmi3SetContinuousStates",               ".    .    .    x    .    ."),
    ("fmi3CompletedIntegratorStep",           ".    .    .    x    .    ."),
    ("fmi3EnterStepMode",                     ".    .    .    .    .    ."),
    ("fmi3DoStep",                            ".    .    .    .    x    ."),
    ("fmi3GetOutputDerivatives",              ".    .    .    .    x    x"),
    ("fmi3EnterConfigurationMode",            "x    .    x    .    x    ."),
    ("fmi3ExitConfigurationMode",             ".    .    .    .    .    ."),
    ("fmi3ActivateModelPartition",            ".    .    .    .    .    ."),
];

/// The cell of `function` in `state`.
fn cell(function: &str, state: State) -> char {
    let (_, row) = TABLE
        .iter()
        .find(|(name, _)| *name == function)
        .unwrap_or_else(|| panic!("{function} has no row"));
    let cells: Vec<char> = row.chars().filter(|c| !c.is_whitespace()).collect();
    let column = COLUMNS.iter().position(|&s| s == state).expect("a column");
    cells[column]
}

/// Functions the table allows whose capability the model description
/// declares absent, with the flag or the reason: they are refused with a
/// message that names them wherever they are called.
const UNSUPPORTED: [(&str, &str); 5] = [
    (
        "fmi3EvaluateDiscreteStates",
        "providesEvaluateDiscreteStates",
    ),
    ("fmi3GetOutputDerivatives", "maxOutputDerivativeOrder"),
    ("fmi3EnterConfigurationMode", "structural parameters"),
    ("fmi3ExitConfigurationMode", "structural parameters"),
    ("fmi3ActivateModelPartition", "Scheduled Execution"),
];

/// What a call should answer.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expected {
    Ok,
    Either,
    Refused,
}

fn expected(function: &str, state: State, interface: Interface) -> Expected {
    // The numbers of states and event indicators are declared with the Model
    // Exchange functions, but the common state Instantiated lists them.
    if interface == Interface::CoSimulation && function.starts_with("fmi3GetNumberOf") {
        return Expected::Either;
    }
    if interface.foreign(function) || UNSUPPORTED.iter().any(|(f, _)| *f == function) {
        return Expected::Refused;
    }
    match cell(function, state) {
        'x' => Expected::Ok,
        '?' => Expected::Either,
        _ => Expected::Refused,
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    /// Whether `function` belongs to the other interface only.
    fn foreign(self, function: &str) -> bool {
        match self {
            Interface::ModelExchange => CO_SIMULATION_FUNCTIONS.contains(&function),
            Interface::CoSimulation => MODEL_EXCHANGE_FUNCTIONS.contains(&function),
        }
    }

    fn instance(self, name: &str) -> Instance3 {
        match self {
            Interface::ModelExchange => Instance3::model_exchange(name),
            Interface::CoSimulation => Instance3::co_simulation(name),
        }
    }

    /// The states reachable in this interface, each with the route to it.
    fn routes(self) -> &'static [(State, &'static str)] {
        match self {
            Interface::ModelExchange => &[
                (State::Instantiated, "instantiated"),
                (State::InitializationMode, "initialization mode"),
                (State::EventMode, "event mode"),
                (State::ContinuousTimeMode, "continuous-time mode"),
                (State::Terminated, "terminated"),
            ],
            Interface::CoSimulation => &[
                (State::Instantiated, "instantiated"),
                (State::InitializationMode, "initialization mode"),
                (State::StepMode, "step mode"),
                (State::StepMode, "step mode after a step"),
                (State::Terminated, "terminated"),
            ],
        }
    }

    /// A fresh instance in `state` by `route`.
    fn reach(self, state: State, route: &str) -> Instance3 {
        let fmu = self.instance(route);
        if state == State::Instantiated {
            return fmu;
        }
        assert_eq!(fmu.enter_initialization_mode(None, 0.0, None), fmi3OK);
        if state == State::InitializationMode {
            return fmu;
        }
        assert_eq!(fmu.exit_initialization_mode(), fmi3OK);
        if self == Interface::ModelExchange {
            settle(&fmu);
            if state == State::ContinuousTimeMode {
                assert_eq!(fmu.enter_continuous_time_mode(), fmi3OK);
            }
        } else if route.ends_with("after a step") {
            assert_eq!(fmu.do_step(0.0, 0.01).0, fmi3OK);
        }
        if state == State::Terminated {
            assert_eq!(fmu.terminate(), fmi3OK);
        }
        assert!(
            !fmu.log.has_error(),
            "{route}: errors on the way {:?}",
            fmu.log.errors()
        );
        fmu
    }

    /// A whole cycle after `fmi3Reset`: initialise, a step, terminate.
    fn cycle(self, fmu: &Instance3) -> Result<(), String> {
        let mut statuses = vec![
            fmu.enter_initialization_mode(None, 0.0, None),
            fmu.exit_initialization_mode(),
        ];
        if self == Interface::ModelExchange {
            settle(fmu);
            statuses.push(fmu.enter_continuous_time_mode());
            statuses.push(fmu.set_time(0.01));
            statuses.push(fmu.completed_integrator_step().0);
        } else {
            statuses.push(fmu.do_step(0.0, 0.01).0);
        }
        statuses.push(fmu.terminate());
        if statuses.iter().all(|&s| s == fmi3OK) {
            Ok(())
        } else {
            Err(format!("the cycle after fmi3Reset answered {statuses:?}"))
        }
    }
}

/// The event iteration after `fmi3ExitInitializationMode`.
fn settle(fmu: &Instance3) {
    for _ in 0..10 {
        let (status, update) = fmu.update_discrete_states();
        assert_eq!(status, fmi3OK, "{:?}", fmu.log.messages());
        if !update.discrete_states_need_update {
            return;
        }
    }
    panic!("the event iteration did not settle in 10 rounds");
}

/// Calls `function` once on `fmu`, whose time is `time`, with valid
/// arguments and returns its status.
fn call(function: &str, fmu: &Instance3, time: f64, interface: Interface) -> fmi3Status {
    let model = &fmu.fmu.model;
    let nx = model.derivatives.len();
    let ni = model.event_indicators().len();
    let (delta, gear, tyre) = (
        model.variable("delta").value_reference,
        model.variable("gear").value_reference,
        model.variable("tyreModel").value_reference,
    );
    let outputs = [model.variable("v").value_reference];
    let (api, c) = (fmu.api, fmu.c);
    match function {
        "fmi3SetDebugLogging" => fmu.set_debug_logging(true, &["logAll"]),
        "fmi3Reset" => fmu.reset(),
        "fmi3GetFMUState" => {
            let (status, mut state) = fmu.get_state();
            if status == fmi3OK {
                assert_eq!(fmu.free_state(&mut state), fmi3OK);
            }
            status
        }
        "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => {
            let (status, mut state) = fmu.get_state();
            assert_eq!(status, fmi3OK, "fmi3GetFMUState, for {function}");
            let answer = match function {
                "fmi3SetFMUState" => fmu.set_state(state),
                "fmi3FreeFMUState" => return fmu.free_state(&mut state),
                "fmi3SerializedFMUStateSize" => fmu.serialized_size(state).0,
                "fmi3SerializeFMUState" => fmu.serialize(state).0,
                _ => {
                    let (status, bytes) = fmu.serialize(state);
                    assert_eq!(status, fmi3OK, "fmi3SerializeFMUState, for {function}");
                    let (status, mut copy) = fmu.deserialize(&bytes);
                    if status == fmi3OK {
                        assert_eq!(fmu.free_state(&mut copy), fmi3OK);
                    }
                    status
                }
            };
            assert_eq!(fmu.free_state(&mut state), fmi3OK);
            answer
        }
        "fmi3EnterInitializationMode" => fmu.enter_initialization_mode(None, 0.0, None),
        "fmi3ExitInitializationMode" => fmu.exit_initialization_mode(),
        "fmi3EnterEventMode" => fmu.enter_event_mode(),
        "fmi3Terminate" => fmu.terminate(),
        "fmi3GetFloat64" => fmu.get_float64(&outputs).0,
        "fmi3GetInt32" => fmu.get_int32(&[gear]).0,
        "fmi3GetInt64" => fmu.get_int64(&[tyre]).0,
        "fmi3SetFloat64" => fmu.set_float64(&[delta], &[0.01]),
        "fmi3SetInt32" => fmu.set_int32(&[gear], &[2]),
        "fmi3SetInt64" => fmu.set_int64(&[tyre], &[1]),
        "fmi3GetNumberOfContinuousStates" | "fmi3GetNumberOfEventIndicators" => {
            let mut n = usize::MAX;
            let (status, want) = if function == "fmi3GetNumberOfContinuousStates" {
                // SAFETY: a live instance and a place for the number.
                (
                    unsafe { (api.fmi3GetNumberOfContinuousStates)(c, &mut n) },
                    nx,
                )
            } else {
                // SAFETY: a live instance and a place for the number.
                (
                    unsafe { (api.fmi3GetNumberOfEventIndicators)(c, &mut n) },
                    ni,
                )
            };
            if status == fmi3OK {
                assert_eq!(n, want, "{function}");
            }
            status
        }
        "fmi3GetContinuousStateDerivatives" => fmu.get_derivatives(nx).0,
        "fmi3GetContinuousStates" => fmu.get_continuous_states(nx).0,
        "fmi3GetNominalsOfContinuousStates" => fmu.get_nominals_of_continuous_states(nx).0,
        "fmi3GetEventIndicators" => fmu.get_event_indicators(ni).0,
        "fmi3GetDirectionalDerivative" => fmu.directional_derivative(&outputs, &[delta], &[1.0]).0,
        "fmi3GetAdjointDerivative" => fmu.adjoint_derivative(&outputs, &[delta], &[1.0]).0,
        "fmi3EnterContinuousTimeMode" => fmu.enter_continuous_time_mode(),
        "fmi3UpdateDiscreteStates" => fmu.update_discrete_states().0,
        "fmi3EvaluateDiscreteStates" => {
            // SAFETY: a live instance.
            unsafe { (api.fmi3EvaluateDiscreteStates)(c) }
        }
        "fmi3SetTime" => fmu.set_time(0.0),
        "fmi3SetContinuousStates" => {
            // The start values, which are valid states.
            let x: Vec<f64> = model
                .continuous_states()
                .iter()
                .map(|s| s.start.unwrap_or(0.0))
                .collect();
            fmu.set_continuous_states(&x)
        }
        "fmi3CompletedIntegratorStep" => fmu.completed_integrator_step().0,
        "fmi3EnterStepMode" => fmu.enter_step_mode(),
        "fmi3DoStep" => fmu.do_step(time, 0.01).0,
        "fmi3GetOutputDerivatives" => fmu.output_derivatives(&outputs, &[1]).0,
        "fmi3EnterConfigurationMode" => fmu.enter_configuration_mode(),
        "fmi3ExitConfigurationMode" => fmu.exit_configuration_mode(),
        "fmi3ActivateModelPartition" => {
            // SAFETY: a live instance.
            unsafe { (api.fmi3ActivateModelPartition)(c, 0, 0.0) }
        }
        other => panic!("no call for {other} ({interface:?})"),
    }
}

/// Whether the answer of `function` is what `expected` says; `seen` is the
/// length of the log before the call.
fn judge(
    function: &str,
    expected: Expected,
    status: fmi3Status,
    fmu: &Instance3,
    seen: usize,
) -> Result<(), String> {
    let messages = fmu.log.messages()[seen..].to_vec();
    let errors: Vec<&str> = messages
        .iter()
        .filter(|m| m.status == fmi3Error)
        .map(|m| m.text.as_str())
        .collect();
    let refused_with_reason = status == fmi3Error && errors.iter().any(|e| e.contains(function));
    let ok = status == fmi3OK && errors.is_empty();
    let right = match expected {
        Expected::Ok => ok,
        Expected::Refused => refused_with_reason,
        Expected::Either => ok || refused_with_reason,
    };
    if right {
        Ok(())
    } else {
        Err(format!(
            "expected {expected:?}, answered {status}; log {messages:?}"
        ))
    }
}

fn check(interface: Interface) {
    let mut failures = Vec::new();
    let mut calls = 0;
    for &(state, route) in interface.routes() {
        for (function, _) in TABLE {
            let fmu = interface.reach(state, route);
            let seen = fmu.log.len();
            let time = if route.ends_with("after a step") {
                0.01
            } else {
                0.0
            };
            let status = call(function, &fmu, time, interface);
            calls += 1;
            let expected = expected(function, state, interface);
            if let Err(failure) = judge(function, expected, status, &fmu, seen) {
                failures.push(format!("{interface:?}, {route}: {function}: {failure}"));
                continue;
            }
            let after = [fmu.reset()];
            if after != [fmi3OK] {
                failures.push(format!(
                    "{interface:?}, {route}: fmi3Reset after {function} answered {after:?}"
                ));
                continue;
            }
            if let Err(failure) = interface.cycle(&fmu) {
                failures.push(format!(
                    "{interface:?}, {route}: after {function}: {failure}"
                ));
            }
        }
    }
    assert!(calls >= 5 * TABLE.len());
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn model_exchange_follows_the_fmi3_state_machine() {
    check(Interface::ModelExchange);
}

#[test]
fn co_simulation_follows_the_fmi3_state_machine() {
    check(Interface::CoSimulation);
}

#[test]
fn the_table_has_a_row_for_every_function_on_an_instance() {
    // fmi3GetVersion and the instantiations take no instance, fmi3FreeInstance
    // ends it; the typed getters and setters of types this FMU has no
    // variables of, the clock functions and the variable dependencies are
    // checked by fmi3_bad_arguments.rs.
    let elsewhere = |f: &str| {
        f.starts_with("fmi3Instantiate")
            || matches!(f, "fmi3GetVersion" | "fmi3FreeInstance")
            || f.contains("VariableDependencies")
            || (CLOCK_FUNCTIONS.contains(&f)
                && f != "fmi3EvaluateDiscreteStates"
                && f != "fmi3ActivateModelPartition")
            || ((f.starts_with("fmi3Get") || f.starts_with("fmi3Set"))
                && [
                    "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "UInt64", "Boolean",
                    "String", "Binary",
                ]
                .iter()
                .any(|t| f.ends_with(t)))
    };
    for function in FUNCTIONS {
        assert!(
            elsewhere(function) || TABLE.iter().any(|(f, _)| f == function),
            "{function} has no row in the table"
        );
    }
    assert_eq!(FUNCTIONS.len(), 75, "fmi3Functions.h declares 75 functions");
}

#[test]
fn fmi3_get_version_answers_3_0() {
    // SAFETY: fmi3GetVersion takes nothing and returns a static string.
    let version = fmu_test_kit::text(unsafe { (packaged3().api.fmi3GetVersion)() });
    assert_eq!(version.as_deref(), Some("3.0"));
}
