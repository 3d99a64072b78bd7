//! The FMI 2.0 Model Exchange state machine as a table, checked against the
//! packaged binary through its raw C symbols, as `state_machine.rs`
//! checks Co-Simulation.
//!
//! For every one of the 35 functions of the Model Exchange table and every
//! state a Model Exchange instance of this FMU can reach, a fresh instance is
//! brought to that state and the function is called once with valid
//! arguments. A call the table allows must succeed; a call it forbids must
//! return `fmi2Error` and log, with status `fmi2Error`, a message that names
//! the function or the state. The 9 functions of Co-Simulation only are
//! refused in every state, with a message that names the function and says
//! it belongs to Co-Simulation. Either way the instance must still be usable
//! afterwards: `fmi2Reset` (allowed in every state) and a whole Model Exchange
//! cycle succeed (initialisation, the event iteration, 100 explicit Euler
//! steps over `fmi2GetDerivatives` and `fmi2SetContinuousStates`,
//! `fmi2Terminate`), and `fmi2FreeInstance` frees it.
//!
//! Reachable here are instantiated, initializationMode, eventMode (right after
//! `fmi2ExitInitializationMode`, and again entered from continuous-time mode),
//! continuousTimeMode (after 100 Euler steps), terminated, and error. No Model
//! Exchange function of this FMU leaves an instance in error: each refuses a
//! bad call and leaves the instance as it was, and none integrates. The one
//! way there is `fmi2SetFMUstate` of a state saved in the error state, which
//! only a Co-Simulation instance can make (after an `fmi2DoStep` the
//! integrator cannot take) and which a Model Exchange instance accepts, error
//! being a state of both interfaces; the error route takes it. Not reachable
//! is fatal: nothing in the FMU returns `fmi2Fatal`.
//!
//! The instance-free functions are treated as in `state_machine.rs`:
//! `fmi2GetTypesPlatform` and `fmi2GetVersion` must answer in every state,
//! `fmi2Instantiate` makes a second instance that must run a whole cycle, and
//! `fmi2FreeInstance` must log no error and leave the process able to run a
//! new instance.

use std::sync::OnceLock;
use std::time::Instant;

use crate::raw::state_machine::{
    self, Answer, Interface, OwnState, Refusal, UNINTEGRABLE, answered, assert_no_failures,
    assert_reached_with_errors, interface_attribute, own_state, refused, release, serialized,
    since, the_cycle_logged_no_errors,
};
use crate::raw::{
    CO_SIMULATION_FUNCTIONS, FUNCTIONS, Instance, fmi2Boolean, fmi2Error, fmi2False,
    fmi2LastSuccessfulTime, fmi2OK, fmi2Status, fmi2Terminated, model, ni, nx, vr,
};

// --- The table ------------------------------------------------------------------

/// The states of a Model Exchange instance only: the columns of the table
/// between initializationMode and terminated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Event,
    ContinuousTime,
}

impl OwnState for Mode {
    fn spellings(self) -> &'static [&'static str] {
        match self {
            Mode::Event => &["eventmode", "event mode"],
            Mode::ContinuousTime => &[
                "continuoustimemode",
                "continuous-time mode",
                "continuous time mode",
            ],
        }
    }
}

/// The columns of the standard's table: the states of a Model Exchange instance.
type State = state_machine::State<Mode>;

/// The columns in the order of the table's rows below.
const COLUMNS: [State; 8] = [
    State::StartEnd,
    State::Instantiated,
    State::InitializationMode,
    State::Own(Mode::Event),
    State::Own(Mode::ContinuousTime),
    State::Terminated,
    State::Error,
    State::Fatal,
];

/// FMI 2.0, section 3.2.3 "State Machine of Calling Sequence" (Model
/// Exchange): the table of the functions that may be called in each state,
/// unchanged in number and content up to 2.0.4. `x`: the function may be
/// called in that state; `.`: not.
///
/// Written from the standard's table as the Co-Simulation one is (see
/// `state_machine.rs` for the sources): nasa/TrickFMI's
/// `TrickFMI2ModelMasks.h`, whose Model Exchange masks cite section 3.2.3 of
/// the FMI 2.0 document of 2014-07-25, and the Modelica Association's Reference
/// FMUs, whose `MASK_fmi2*` definitions agree with it on every cell. In words,
/// the rows that differ from Co-Simulation's: `fmi2Terminate` ends event or
/// continuous-time mode; `fmi2SetReal` is allowed in continuous-time mode and
/// the other setters are not (footnote 5 below); the state derivatives are no
/// values before initialisation ends, the nominals are known from the start.
///
/// The footnotes that restrict a cell to some variables decide which value
/// references the calls below use; they are quoted where they matter.
#[rustfmt::skip]
const TABLE: [(&str, &str); 35] = [
    //                                         start inst init event cont term err fatal
    ("fmi2GetTypesPlatform",                   "x     x    x    x     x    x    x   ."),
    ("fmi2GetVersion",                         "x     x    x    x     x    x    x   ."),
    ("fmi2SetDebugLogging",                    ".     x    x    x     x    x    x   ."),
    ("fmi2Instantiate",                        "x     .    .    .     .    .    .   ."),
    ("fmi2FreeInstance",                       ".     x    x    x     x    x    x   ."),
    ("fmi2SetupExperiment",                    ".     x    .    .     .    .    .   ."),
    ("fmi2EnterInitializationMode",            ".     x    .    .     .    .    .   ."),
    ("fmi2ExitInitializationMode",             ".     .    x    .     .    .    .   ."),
    ("fmi2Terminate",                          ".     .    .    x     x    .    .   ."),
    ("fmi2Reset",                              ".     x    x    x     x    x    x   ."),
    // (2) in initializationMode: outputs and continuous-time states only;
    // in error: values for debugging only.
    ("fmi2GetReal",                            ".     .    x    x     x    x    x   ."),
    ("fmi2GetInteger",                         ".     .    x    x     x    x    x   ."),
    ("fmi2GetBoolean",                         ".     .    x    x     x    x    x   ."),
    ("fmi2GetString",                          ".     .    x    x     x    x    x   ."),
    // (1) instantiated: variables with initial = exact or approx;
    // (3) initializationMode: initial = exact, or inputs;
    // (4) eventMode: inputs and tunable parameters;
    // (5) continuousTimeMode: continuous inputs only (causality = input,
    //     variability = continuous), hence no row but fmi2SetReal's has it.
    ("fmi2SetReal",                            ".     x    x    x     x    .    .   ."),
    ("fmi2SetInteger",                         ".     x    x    x     .    .    .   ."),
    ("fmi2SetBoolean",                         ".     x    x    x     .    .    .   ."),
    ("fmi2SetString",                          ".     x    x    x     .    .    .   ."),
    ("fmi2GetFMUstate",                        ".     x    x    x     x    x    x   ."),
    ("fmi2SetFMUstate",                        ".     x    x    x     x    x    x   ."),
    ("fmi2FreeFMUstate",                       ".     x    x    x     x    x    x   ."),
    ("fmi2SerializedFMUstateSize",             ".     x    x    x     x    x    x   ."),
    ("fmi2SerializeFMUstate",                  ".     x    x    x     x    x    x   ."),
    ("fmi2DeSerializeFMUstate",                ".     x    x    x     x    x    x   ."),
    ("fmi2GetDirectionalDerivative",           ".     .    x    x     x    x    x   ."),
    ("fmi2EnterEventMode",                     ".     .    .    x     x    .    .   ."),
    ("fmi2NewDiscreteStates",                  ".     .    .    x     .    .    .   ."),
    ("fmi2EnterContinuousTimeMode",            ".     .    .    x     .    .    .   ."),
    ("fmi2CompletedIntegratorStep",            ".     .    .    .     x    .    .   ."),
    ("fmi2SetTime",                            ".     .    .    x     x    .    .   ."),
    ("fmi2SetContinuousStates",                ".     .    .    .     x    .    .   ."),
    ("fmi2GetEventIndicators",                 ".     .    x    x     x    x    x   ."),
    ("fmi2GetContinuousStates",                ".     .    x    x     x    x    x   ."),
    ("fmi2GetDerivatives",                     ".     .    .    x     x    x    x   ."),
    ("fmi2GetNominalsOfContinuousStates",      ".     x    .    x     x    x    x   ."),
];

/// Whether the table allows `function` in `state`.
fn allowed(function: &str, state: State) -> bool {
    state_machine::allowed(&TABLE, &COLUMNS, function, state)
}

/// An attribute of the `<ModelExchange>` element of the archive's model description.
fn model_exchange_attribute(name: &str) -> Option<String> {
    interface_attribute("ModelExchange", name)
}

// --- What a call should answer ----------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expected {
    /// Allowed: `fmi2OK`, and no error logged.
    Allowed,
    /// Not allowed in this state: `fmi2Error`, and a logged error that names
    /// the function or the state.
    Forbidden,
    /// A function of Co-Simulation only, in any state: `fmi2Error`, and a
    /// logged error that names the function and says it is one of Co-Simulation.
    OtherInterface,
}

/// What `function` should answer in `state` (a reachable one).
fn expected(function: &str, state: State) -> Expected {
    if CO_SIMULATION_FUNCTIONS.contains(&function) {
        return Expected::OtherInterface;
    }
    if allowed(function, state.column_for(function)) {
        Expected::Allowed
    } else {
        Expected::Forbidden
    }
}

/// Whether what `function` answered in `state` is what `expected` says.
fn judge(function: &str, state: State, expected: Expected, answer: Answer) -> Result<(), String> {
    let Answer { status, messages } = answer;
    let errors = answer.errors();
    match expected {
        Expected::Allowed if status != fmi2OK => {
            Err(format!("returned {status}, not fmi2OK; log: {messages:?}"))
        }
        Expected::Allowed if !errors.is_empty() => {
            Err(format!("returned fmi2OK but logged errors {errors:?}"))
        }
        Expected::Allowed => Ok(()),
        Expected::Forbidden => refused(function, Refusal::Forbidden(state.spellings()), answer),
        Expected::OtherInterface => {
            refused(function, Refusal::OtherInterface("Co-Simulation"), answer)
        }
    }
}

// --- Reaching a state -----------------------------------------------------------

/// The initial continuous states, from the start values of the description.
fn start_states() -> Vec<f64> {
    model()
        .continuous_states()
        .iter()
        .map(|v| v.start.expect("a state has a start value"))
        .collect()
}

/// One explicit Euler step of `h` from `t` in continuous-time mode, as an
/// importer's solver makes it; the new states.
fn euler_step(fmu: &Instance, t: f64, h: f64) -> Result<Vec<f64>, String> {
    let (status, dx) = fmu.get_derivatives(nx());
    if status != fmi2OK {
        return Err(format!("fmi2GetDerivatives returned {status}"));
    }
    let (status, mut x) = fmu.get_continuous_states(nx());
    if status != fmi2OK {
        return Err(format!("fmi2GetContinuousStates returned {status}"));
    }
    for (x, dx) in x.iter_mut().zip(&dx) {
        *x += h * dx;
    }
    let set_time = fmu.set_time(t + h);
    let set_states = fmu.set_continuous_states(&x);
    let (completed, enter_event_mode, terminate) = fmu.completed_integrator_step();
    if (set_time, set_states, completed) != (fmi2OK, fmi2OK, fmi2OK) {
        return Err(format!(
            "fmi2SetTime, fmi2SetContinuousStates, fmi2CompletedIntegratorStep returned \
             {set_time}, {set_states}, {completed}"
        ));
    }
    // completedIntegratorStepNotNeeded="true": the model has no step events.
    if (enter_event_mode, terminate) != (fmi2False, fmi2False) {
        return Err(format!(
            "fmi2CompletedIntegratorStep asked for an event ({enter_event_mode}) or the end \
             ({terminate})"
        ));
    }
    Ok(x)
}

/// Settles the event iteration in event mode: one `fmi2NewDiscreteStates`
/// that asks for no other, no end and no time event.
fn event_iteration(fmu: &Instance) -> Result<(), String> {
    let (status, info) = fmu.new_discrete_states();
    if status != fmi2OK {
        return Err(format!("fmi2NewDiscreteStates returned {status}"));
    }
    let flags = (
        info.newDiscreteStatesNeeded,
        info.terminateSimulation,
        info.nextEventTimeDefined,
    );
    if flags != (fmi2False, fmi2False, fmi2False) {
        return Err(format!("fmi2NewDiscreteStates said {info:?}"));
    }
    Ok(())
}

/// Initialisation, the event iteration and continuous-time mode, then 100
/// Euler steps of 1 ms; the states at t = 0.1 s.
fn run_to_a_tenth_of_a_second(fmu: &Instance) -> Result<Vec<f64>, String> {
    let steps = [
        ("fmi2SetupExperiment", fmu.setup_experiment(None, 0.0, None)),
        (
            "fmi2EnterInitializationMode",
            fmu.enter_initialization_mode(),
        ),
        ("fmi2ExitInitializationMode", fmu.exit_initialization_mode()),
    ];
    for (name, status) in steps {
        if status != fmi2OK {
            return Err(format!("{name} returned {status}"));
        }
    }
    event_iteration(fmu)?;
    let status = fmu.enter_continuous_time_mode();
    if status != fmi2OK {
        return Err(format!("fmi2EnterContinuousTimeMode returned {status}"));
    }
    let mut x = Vec::new();
    for i in 0..100 {
        x = euler_step(fmu, f64::from(i) * 1e-3, 1e-3)?;
    }
    Ok(x)
}

/// A whole Model Exchange episode on `fmu` from its current state:
/// `fmi2Reset`, [`run_to_a_tenth_of_a_second`], a plausible position, and
/// `fmi2Terminate`. From 20 m/s, coasting, 0.1 s cover less than 2 m and,
/// decelerating by less than 20 m/s2, more than 1.9 m.
fn cycle(fmu: &Instance) -> Result<(), String> {
    let seen = fmu.log.messages().len();
    let status = fmu.reset();
    if status != fmi2OK {
        return Err(format!("fmi2Reset returned {status}"));
    }
    let x = run_to_a_tenth_of_a_second(fmu)
        .map_err(|e| format!("{e}; log: {:?}", since(&fmu.log, seen)))?;
    if !(x[0] > 1.9 && x[0] < 2.0) {
        return Err(format!("after 0.1 s the states are {x:?}"));
    }
    let status = fmu.terminate();
    if status != fmi2OK {
        return Err(format!("fmi2Terminate returned {status}"));
    }
    the_cycle_logged_no_errors(&fmu.log, seen)
}

/// A serialized FMU state of a Co-Simulation instance in the error state
/// after a step of [`UNINTEGRABLE`], at t = 0 (a failed step keeps the last
/// good point).
fn error_state() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let donor = Instance::new("failed step");
        assert_eq!(donor.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(donor.enter_initialization_mode(), fmi2OK);
        for (name, value) in UNINTEGRABLE {
            assert_eq!(donor.set_by_name(name, value), fmi2OK, "{name} = {value}");
        }
        assert_eq!(donor.exit_initialization_mode(), fmi2OK);
        assert_eq!(donor.do_step(0.0, 1.0), fmi2Error, "the step fails");
        serialized(&donor)
    })
}

/// How a fresh instance is brought into a reachable state.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Route {
    Instantiated,
    InitializationMode,
    /// Event mode, right after `fmi2ExitInitializationMode`.
    Initialized,
    /// Continuous-time mode, after the event iteration and 100 Euler steps.
    Integrated,
    /// Event mode, entered with `fmi2EnterEventMode` at t = 0.1 s.
    EventAfterIntegration,
    /// Terminated from continuous-time mode at t = 0.1 s.
    Terminated,
    /// Error, after `fmi2SetFMUstate` of [`error_state`].
    RestoredError,
}

const ROUTES: [Route; 7] = [
    Route::Instantiated,
    Route::InitializationMode,
    Route::Initialized,
    Route::Integrated,
    Route::EventAfterIntegration,
    Route::Terminated,
    Route::RestoredError,
];

/// A fresh instance in the state of its route, its time and its continuous states.
type Reached = state_machine::Reached<State, Vec<f64>>;

impl Route {
    fn state(self) -> State {
        match self {
            Route::Instantiated => State::Instantiated,
            Route::InitializationMode => State::InitializationMode,
            Route::Initialized | Route::EventAfterIntegration => State::Own(Mode::Event),
            Route::Integrated => State::Own(Mode::ContinuousTime),
            Route::Terminated => State::Terminated,
            Route::RestoredError => State::Error,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Route::Instantiated => "instantiated",
            Route::InitializationMode => "initializationMode",
            Route::Initialized => "eventMode after fmi2ExitInitializationMode",
            Route::Integrated => "continuousTimeMode after 100 Euler steps",
            Route::EventAfterIntegration => "eventMode entered from continuousTimeMode",
            Route::Terminated => "terminated from continuousTimeMode",
            Route::RestoredError => "error, restored from a Co-Simulation state",
        }
    }

    fn reach(self) -> Reached {
        let fmu = Instance::new_model_exchange(self.describe());
        let (mut time, mut states) = (0.0, start_states());
        match self {
            Route::Instantiated => {}
            Route::InitializationMode => {
                assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
                assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
            }
            Route::Initialized => {
                assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
                assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
                assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
            }
            Route::Integrated | Route::EventAfterIntegration | Route::Terminated => {
                states = run_to_a_tenth_of_a_second(&fmu)
                    .unwrap_or_else(|e| panic!("reaching {}: {e}", self.describe()));
                time = 0.1;
            }
            Route::RestoredError => {
                let (status, mut state) = fmu.deserialize(error_state());
                assert_eq!(status, fmi2OK, "{:?}", fmu.log.errors());
                assert_eq!(fmu.set_state(state), fmi2OK);
                assert_eq!(fmu.free_state(&mut state), fmi2OK);
            }
        }
        match self {
            Route::EventAfterIntegration => assert_eq!(fmu.enter_event_mode(), fmi2OK),
            Route::Terminated => assert_eq!(fmu.terminate(), fmi2OK),
            _ => {}
        }
        assert_reached_with_errors(&fmu, 0, self.describe());
        Reached {
            fmu,
            time,
            states,
            state: self.state(),
        }
    }
}

// --- Calling a function with valid arguments ------------------------------------------

/// A serialized FMU state of another Model Exchange instance, in
/// continuous-time mode at t = 0.1 s.
fn serialized_state() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| serialized(&Route::Integrated.reach().fmu))
}

/// Calls `function` once on the instance of `at` with valid arguments for its
/// state, and returns the status, or what was wrong with the answer besides
/// the status. The functions called alike in both interfaces' checks are
/// called by [`Interface::call`].
fn call(function: &str, at: &Reached) -> Result<fmi2Status, String> {
    let fmu = &at.fmu;
    let (api, c) = (fmu.api, fmu.c);
    let status = match function {
        // The functions of Model Exchange only.
        "fmi2EnterEventMode" => fmu.enter_event_mode(),
        "fmi2NewDiscreteStates" => {
            let (status, info) = fmu.new_discrete_states();
            // One event iteration settles the mode of this model.
            answered(status, info.newDiscreteStatesNeeded == fmi2False, || {
                format!("fmi2NewDiscreteStates asked for another iteration: {info:?}")
            })?;
            status
        }
        "fmi2EnterContinuousTimeMode" => fmu.enter_continuous_time_mode(),
        "fmi2CompletedIntegratorStep" => {
            let (status, enter_event_mode, terminate) = fmu.completed_integrator_step();
            answered(
                status,
                (enter_event_mode, terminate) == (fmi2False, fmi2False),
                || format!("it asked for an event ({enter_event_mode}) or the end ({terminate})"),
            )?;
            status
        }
        "fmi2SetTime" => fmu.set_time(at.time),
        "fmi2SetContinuousStates" => fmu.set_continuous_states(&at.states),
        "fmi2GetEventIndicators" => {
            // Rolling at about 20 m/s, far from rest: the indicator is positive.
            let (status, z) = fmu.get_event_indicators(ni());
            answered(status, z.iter().all(|z| *z > 0.0), || {
                format!("the event indicators are {z:?}")
            })?;
            status
        }
        "fmi2GetContinuousStates" => {
            let (status, x) = fmu.get_continuous_states(nx());
            answered(status, x == at.states, || {
                format!("the states are {x:?}, not {:?}", at.states)
            })?;
            status
        }
        "fmi2GetDerivatives" => {
            let (status, dx) = fmu.get_derivatives(nx());
            answered(status, dx.iter().all(|d| d.is_finite()), || {
                format!("the derivatives are {dx:?}")
            })?;
            status
        }
        "fmi2GetNominalsOfContinuousStates" => {
            let (status, nominals) = fmu.get_nominals_of_continuous_states(nx());
            let declared: Vec<f64> = model()
                .continuous_states()
                .iter()
                .map(|v| v.nominal.unwrap_or(1.0))
                .collect();
            answered(status, nominals == declared, || {
                format!("the nominals are {nominals:?}, the description says {declared:?}")
            })?;
            status
        }
        // Functions of both interfaces, called otherwise than in
        // `state_machine.rs`.
        "fmi2SerializeFMUstate" => {
            let state = own_state(fmu)?;
            let (status, _) = fmu.serialize(state);
            release(fmu, state)?;
            status
        }
        "fmi2GetDirectionalDerivative" => {
            // A state derivative and an output by an input both depend on.
            let unknowns = [vr("der(w_z)"), vr("a_y")];
            let (known, seed) = ([vr("delta")], [1.0]);
            let mut derivatives = [f64::NAN; 2];
            // SAFETY: a live instance; every array holds the elements announced.
            let status = unsafe {
                (api.fmi2GetDirectionalDerivative)(
                    c,
                    unknowns.as_ptr(),
                    2,
                    known.as_ptr(),
                    1,
                    seed.as_ptr(),
                    derivatives.as_mut_ptr(),
                )
            };
            answered(status, derivatives.iter().all(|d| d.is_finite()), || {
                format!("the directional derivatives are {derivatives:?}")
            })?;
            status
        }
        // Co-Simulation functions whose answers `state_machine.rs` checks
        // further, with arguments valid for a Co-Simulation instance of this FMU.
        "fmi2DoStep" => fmu.do_step(at.time, 0.1),
        "fmi2GetRealStatus" => {
            let mut value = f64::NAN;
            // SAFETY: a live instance and a place for the time.
            unsafe { (api.fmi2GetRealStatus)(c, fmi2LastSuccessfulTime, &mut value) }
        }
        "fmi2GetBooleanStatus" => {
            let mut value: fmi2Boolean = -1;
            // SAFETY: a live instance and a place for the value.
            unsafe { (api.fmi2GetBooleanStatus)(c, fmi2Terminated, &mut value) }
        }
        _ => INTERFACE.call(function, fmu, at.state)?,
    };
    Ok(status)
}

// --- Checking the answer ----------------------------------------------------------

/// What the shared checks use of this file: its interface's cycle and
/// serialized state.
const INTERFACE: Interface = Interface {
    fmu_type: crate::raw::fmi2ModelExchange,
    cycle,
    serialized_state,
};

/// One function in one reachable state: `Err` says what was wrong.
fn check(function: &str, route: Route) -> Result<Expected, String> {
    INTERFACE.check(function, route.reach(), expected, call, judge)
}

// --- The tests -------------------------------------------------------------------

#[test]
fn the_table_and_the_co_simulation_functions_are_the_44_exported_functions() {
    assert_eq!(FUNCTIONS.len(), 44);
    let mut covered: Vec<&str> = TABLE.iter().map(|(name, _)| *name).collect();
    covered.extend(CO_SIMULATION_FUNCTIONS);
    let mut exported: Vec<&str> = FUNCTIONS.to_vec();
    covered.sort_unstable();
    exported.sort_unstable();
    assert_eq!(covered, exported);
    for (name, _) in TABLE {
        for state in COLUMNS {
            allowed(name, state);
        }
    }
    // What the calls below rely on: six states, two event indicators (the
    // mode's and the heading's), directional derivatives provided.
    assert_eq!((nx(), ni()), (6, 2));
    assert_eq!(
        model_exchange_attribute("providesDirectionalDerivative").as_deref(),
        Some("true")
    );
}

#[test]
fn every_function_in_every_reachable_state_answers_as_the_fmi_2_model_exchange_table_says() {
    let started = Instant::now();
    let mut failures = Vec::new();
    let mut allowed_in = Vec::new();
    let (mut forbidden, mut other_interface) = (0, 0);
    for route in ROUTES {
        let mut allowed = 0;
        for function in FUNCTIONS {
            match check(function, route) {
                Ok(Expected::Allowed) => allowed += 1,
                Ok(Expected::Forbidden) => forbidden += 1,
                Ok(Expected::OtherInterface) => other_interface += 1,
                Err(e) => failures.push(format!("{function} in {}: {e}", route.describe())),
            }
        }
        allowed_in.push(allowed);
    }
    println!(
        "Model Exchange state machine: {} function/state combinations checked ({} functions x {} \
         reachable states): allowed per route {allowed_in:?}, {forbidden} forbidden, \
         {other_interface} refused as Co-Simulation functions; {:?}",
        FUNCTIONS.len() * ROUTES.len(),
        FUNCTIONS.len(),
        ROUTES.len(),
        started.elapsed()
    );
    assert_no_failures(&failures);
    // Counted from the table by hand, per route (fmi2Instantiate allowed in
    // each): instantiated 19, initializationMode 24, eventMode 30,
    // continuousTimeMode 27, eventMode 30, terminated 21, error 21.
    assert_eq!(allowed_in, [19, 24, 30, 27, 30, 21, 21]);
    assert_eq!(forbidden, 7 * 35 - (19 + 24 + 30 + 27 + 30 + 21 + 21));
    assert_eq!(other_interface, 7 * 9);
}

#[test]
fn in_continuous_time_mode_only_continuous_inputs_are_set_and_the_gear_waits_for_an_event() {
    let at = Route::Integrated.reach();
    let fmu = &at.fmu;
    // FMI 2.0.4, 3.2.3, footnote (5): fmi2SetReal in continuousTimeMode for
    // continuous inputs only. The states are set with fmi2SetContinuousStates.
    assert_eq!(fmu.set_by_name("F_B", 3000.0), fmi2OK);
    for (name, hint) in [("v", "fmi2SetContinuousStates"), ("m", "fixed parameter")] {
        fmu.log.clear();
        assert_eq!(fmu.set_by_name(name, 10.0), fmi2Error, "{name}");
        let errors = fmu.log.errors();
        assert!(
            errors.len() == 1 && errors[0].contains(name) && errors[0].contains(hint),
            "{name}: {errors:?}"
        );
    }
    // gear is a discrete input: the value it holds is accepted and changes
    // nothing, without a warning (importers set every input at every solver
    // call); a new value there is refused as the standard's table has it, the
    // same call in event mode is taken.
    fmu.log.clear();
    assert_eq!(fmu.get_integers(&[vr("gear")]), (fmi2OK, vec![3]));
    assert_eq!(fmu.set_by_name("gear", 3.0), fmi2OK);
    assert!(
        fmu.log.errors().is_empty() && fmu.log.warnings().is_empty(),
        "{:?}",
        fmu.log
    );
    assert_eq!(fmu.get_integers(&[vr("gear")]), (fmi2OK, vec![3]));
    assert_eq!(fmu.set_by_name("gear", 2.0), fmi2Error);
    let errors = fmu.log.errors();
    assert_eq!(
        errors,
        [
            "fmi2SetInteger must not be called in the state continuous-time mode; it is allowed \
          in: instantiated, initialization mode, event mode"
        ],
    );
    assert_eq!(
        fmu.get_integers(&[vr("gear")]),
        (fmi2OK, vec![3]),
        "refused: unchanged"
    );
    assert_eq!(fmu.enter_event_mode(), fmi2OK);
    assert_eq!(fmu.set_by_name("gear", 2.0), fmi2OK);
    event_iteration(fmu).expect("the event iteration");
    // A state is no input: event mode refuses it too (footnote (4)).
    fmu.log.clear();
    assert_eq!(fmu.set_by_name("v", 10.0), fmi2Error);
    assert!(
        fmu.log.errors().iter().any(|e| e.contains('v')),
        "{:?}",
        fmu.log.errors()
    );
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    let (status, gear) = fmu.get_integers(&[vr("gear")]);
    assert_eq!((status, gear), (fmi2OK, vec![2]));
    euler_step(fmu, at.time, 1e-3).expect("integrates on in second gear");
}

#[test]
fn a_state_saved_in_a_state_of_the_other_interface_is_refused_with_a_message() {
    // Co-Simulation's step complete is no state of Model Exchange.
    let slave = Instance::initialized("step complete", None, &[]);
    assert_eq!(slave.do_step(0.0, 0.1), fmi2OK);
    let step_complete = serialized(&slave);

    let me = Route::Integrated.reach();
    let (status, refused) = me.fmu.deserialize(&step_complete);
    assert_eq!(status, fmi2Error);
    assert!(refused.is_null(), "no state was handed out");
    let errors = me.fmu.log.errors();
    assert!(
        errors.len() == 1
            && errors[0].contains("fmi2DeSerializeFMUstate")
            && errors[0].contains("step complete")
            && errors[0].contains("other interface"),
        "{errors:?}"
    );

    // And Model Exchange's continuous-time mode is no state of Co-Simulation.
    let (status, mut own) = me.fmu.deserialize(serialized_state());
    assert_eq!(status, fmi2OK, "its own interface's state is taken");
    assert_eq!(me.fmu.free_state(&mut own), fmi2OK);
    slave.log.clear();
    let (status, refused) = slave.deserialize(serialized_state());
    assert_eq!(status, fmi2Error);
    assert!(refused.is_null(), "no state was handed out");
    let errors = slave.log.errors();
    assert!(
        errors.len() == 1
            && errors[0].contains("continuous-time mode")
            && errors[0].contains("other interface"),
        "{errors:?}"
    );
    cycle(&me.fmu).expect("the Model Exchange instance runs on");
    assert_eq!(slave.do_step(0.1, 0.1), fmi2OK, "{:?}", slave.log.errors());
}
