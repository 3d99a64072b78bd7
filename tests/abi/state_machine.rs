//! The FMI 2.0 Co-Simulation state machine as a table, checked against the
//! packaged binary through its raw C symbols. (`state_machine_me.rs` does
//! the same for Model Exchange.)
//!
//! For every one of the 34 functions of the Co-Simulation table and every
//! state a Co-Simulation instance of this FMU can reach, a fresh instance is
//! brought to that state and the function is called once with valid
//! arguments. A call the table allows must not fail (it returns the status
//! stated in [`expected`]); a call it forbids must return `fmi2Error` and log,
//! with status `fmi2Error`, a message that names the function or the state.
//! The FMU exports 10 more functions, those of Model Exchange only; on a
//! Co-Simulation instance each is refused in every state, with a message that
//! names it and says it belongs to Model Exchange. Either way the instance
//! must still be usable afterwards: `fmi2Reset` (allowed in every state) and
//! a whole initialise-and-step cycle succeed, and `fmi2FreeInstance` frees it.
//!
//! Reachable here are instantiated, initializationMode, stepComplete (right
//! after `fmi2ExitInitializationMode`, and again after an `fmi2DoStep`),
//! terminated and error (after an `fmi2DoStep` the integrator cannot take).
//! Not reachable are:
//! - stepInProgress and stepCanceled: they follow an `fmi2DoStep` that returned
//!   `fmi2Pending`, and this FMU computes every step before `fmi2DoStep`
//!   returns (`canRunAsynchronuously="false"`, checked below);
//! - stepFailed: it follows an `fmi2DoStep` that returned `fmi2Discard`, which
//!   this FMU never does; every `fmi2DoStep` of this file goes through
//!   [`do_step`], which fails the test if it ever returns `fmi2Discard`;
//! - fatal: nothing in the FMU returns `fmi2Fatal`.
//!
//! Four functions do not act on an instance in a state and are treated so:
//! - `fmi2GetTypesPlatform` and `fmi2GetVersion` take no instance; the table
//!   allows them everywhere. In each reachable state they are called while an
//!   instance is in that state and must answer `"default"` and `"2.0"`.
//! - `fmi2Instantiate` is allowed only in the column "start, end": it creates
//!   a new instance. In each reachable state of a first instance, a second one
//!   is instantiated; it must come back non-null and run a whole cycle, and
//!   the first instance must stay usable.
//! - `fmi2FreeInstance` is allowed in every reachable state; afterwards the
//!   freed instance cannot be called, so what is checked is that freeing logs
//!   no error and that a new instance runs a whole cycle.

use std::cell::Cell;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::raw::state_machine::{
    self, Answer, Interface, OwnState, Refusal, UNINTEGRABLE, assert_no_failures,
    assert_reached_with_errors, interface_attribute, own_state, refused, release, serialized,
    since, the_cycle_logged_no_errors,
};
use crate::raw::{
    FUNCTIONS, Instance, MODEL_EXCHANGE_FUNCTIONS, fmi2Boolean, fmi2Discard, fmi2Error, fmi2False,
    fmi2LastSuccessfulTime, fmi2OK, fmi2Status, fmi2Terminated, ni, nx, vr,
};

// --- The table ------------------------------------------------------------------

/// The states of a Co-Simulation slave only: the columns of the table
/// between initializationMode and terminated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    Complete,
    InProgress,
    Failed,
    Canceled,
}

impl OwnState for Step {
    fn spellings(self) -> &'static [&'static str] {
        match self {
            Step::Complete => &["stepcomplete", "step complete"],
            Step::InProgress => &["stepinprogress", "step in progress"],
            Step::Failed => &["stepfailed", "step failed"],
            Step::Canceled => &["stepcanceled", "step canceled"],
        }
    }
}

/// The columns of the standard's table: the states of a Co-Simulation slave.
type State = state_machine::State<Step>;

/// The columns in the order of the table's rows below.
const COLUMNS: [State; 10] = [
    State::StartEnd,
    State::Instantiated,
    State::InitializationMode,
    State::Own(Step::Complete),
    State::Own(Step::InProgress),
    State::Own(Step::Failed),
    State::Own(Step::Canceled),
    State::Terminated,
    State::Error,
    State::Fatal,
];

/// FMI 2.0, section 4.2.4 "State Machine of Calling Sequence from Master to
/// Slave": the table of the functions that may be called in each state. The
/// section keeps its number and title in the 2.0.x maintenance releases up to
/// 2.0.4 (and 2.0.5). `x`: the function may be called in that state; `.`: not.
///
/// Where it came from: the specification's own text was not among what the
/// `search` tool could open, so the table is transcribed from implementations
/// that copy it state mask by state mask:
/// - nasa/TrickFMI, `TrickFMI2/TrickFMI2ModelMasks.h`, whose masks say "These
///   can be found in the state table in section 4.2.4" of the FMI 2.0 document
///   of 2014-07-25;
/// - an early revision of the Modelica Association's Reference FMUs (its
///   `MASK_fmi2*` definitions, from when they still had the error state),
///   which agrees with TrickFMI on every cell;
/// - OpenModelica's `fmu2_model_interface.c`, whose comments quote the rows and
///   footnotes of `fmi2GetReal` and `fmi2SetReal` (its FMU-state functions are
///   stricter than the table, a choice of that implementation).
///
/// The footnotes that restrict a cell to some variables decide which value
/// references the calls below use; they are quoted where they matter. Neither
/// source allows anything in the column "fatal"; this FMU never returns
/// `fmi2Fatal`, so the column is not exercised.
#[rustfmt::skip]
const TABLE: [(&str, &str); 34] = [
    //                                  start inst init cmpl prog fail canc term err fatal
    ("fmi2GetTypesPlatform",            "x     x    x    x    x    x    x    x    x   ."),
    ("fmi2GetVersion",                  "x     x    x    x    x    x    x    x    x   ."),
    ("fmi2SetDebugLogging",             ".     x    x    x    x    x    x    x    x   ."),
    ("fmi2Instantiate",                 "x     .    .    .    .    .    .    .    .   ."),
    ("fmi2FreeInstance",                ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2SetupExperiment",             ".     x    .    .    .    .    .    .    .   ."),
    ("fmi2EnterInitializationMode",     ".     x    .    .    .    .    .    .    .   ."),
    ("fmi2ExitInitializationMode",      ".     .    x    .    .    .    .    .    .   ."),
    ("fmi2Terminate",                   ".     .    .    x    .    x    .    .    .   ."),
    ("fmi2Reset",                       ".     x    x    x    .    x    x    x    x   ."),
    // (2) in initializationMode: only outputs and continuous-time states;
    // (7), (8) in stepFailed, stepCanceled and error: values for debugging only.
    ("fmi2GetReal",                     ".     .    x    x    .    x    x    x    x   ."),
    ("fmi2GetInteger",                  ".     .    x    x    .    x    x    x    x   ."),
    ("fmi2GetBoolean",                  ".     .    x    x    .    x    x    x    x   ."),
    ("fmi2GetString",                   ".     .    x    x    .    x    x    x    x   ."),
    // (1) instantiated: variables with initial = exact or approx;
    // (3) initializationMode: initial = exact, or inputs;
    // (6) stepComplete: inputs and tunable parameters.
    ("fmi2SetReal",                     ".     x    x    x    .    .    .    .    .   ."),
    ("fmi2SetInteger",                  ".     x    x    x    .    .    .    .    .   ."),
    ("fmi2SetBoolean",                  ".     x    x    x    .    .    .    .    .   ."),
    ("fmi2SetString",                   ".     x    x    x    .    .    .    .    .   ."),
    ("fmi2GetFMUstate",                 ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2SetFMUstate",                 ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2FreeFMUstate",                ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2SerializedFMUstateSize",      ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2SerializeFMUstate",           ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2DeSerializeFMUstate",         ".     x    x    x    .    x    x    x    x   ."),
    ("fmi2GetDirectionalDerivative",    ".     .    x    x    .    x    x    x    x   ."),
    ("fmi2SetRealInputDerivatives",     ".     x    x    x    .    .    .    .    .   ."),
    ("fmi2GetRealOutputDerivatives",    ".     .    .    x    .    x    x    x    x   ."),
    ("fmi2DoStep",                      ".     .    .    x    .    .    .    .    .   ."),
    ("fmi2CancelStep",                  ".     .    .    .    x    .    .    .    .   ."),
    ("fmi2GetStatus",                   ".     .    .    x    x    x    .    x    .   ."),
    ("fmi2GetRealStatus",               ".     .    .    x    x    x    .    x    .   ."),
    ("fmi2GetIntegerStatus",            ".     .    .    x    x    x    .    x    .   ."),
    ("fmi2GetBooleanStatus",            ".     .    .    x    x    x    .    x    .   ."),
    ("fmi2GetStringStatus",             ".     .    .    x    x    x    .    x    .   ."),
];

/// Whether the table allows `function` in `state`.
fn allowed(function: &str, state: State) -> bool {
    state_machine::allowed(&TABLE, &COLUMNS, function, state)
}

// --- What the FMU declares about itself ---------------------------------------------

/// An attribute of the `<CoSimulation>` element of the archive's model description.
fn co_simulation_attribute(name: &str) -> Option<String> {
    interface_attribute("CoSimulation", name)
}

/// Whether a Boolean capability flag is declared true (its default is false).
fn declares(flag: &str) -> bool {
    co_simulation_attribute(flag).as_deref() == Some("true")
}

// --- What a call should answer ----------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expected {
    /// Allowed and provided: this status, and no error logged.
    Status(fmi2Status),
    /// Allowed by the table, but the capability it needs is declared absent by
    /// the named flag of `<CoSimulation>`: `fmi2Error`, and a logged error
    /// that names the function and the flag (the reason).
    Unsupported(&'static str),
    /// Not allowed in this state: `fmi2Error`, and a logged error that names
    /// the function or the state.
    Forbidden,
    /// A function of Model Exchange only, in any state: `fmi2Error`, and a
    /// logged error that names the function and says it is one of Model Exchange.
    OtherInterface,
}

/// What `function` should answer in `state` (a reachable one).
fn expected(function: &str, state: State) -> Expected {
    if MODEL_EXCHANGE_FUNCTIONS.contains(&function) {
        return Expected::OtherInterface;
    }
    if !allowed(function, state.column_for(function)) {
        return Expected::Forbidden;
    }
    match function {
        "fmi2GetDirectionalDerivative" if !declares("providesDirectionalDerivative") => {
            Expected::Unsupported("providesDirectionalDerivative")
        }
        "fmi2SetRealInputDerivatives" if !declares("canInterpolateInputs") => {
            Expected::Unsupported("canInterpolateInputs")
        }
        "fmi2GetRealOutputDerivatives"
            if co_simulation_attribute("maxOutputDerivativeOrder")
                .is_none_or(|order| order == "0") =>
        {
            Expected::Unsupported("maxOutputDerivativeOrder")
        }
        // FMI 2.0, 2.1.3: "For co-simulation: fmi2Discard is returned also if
        // the slave is not able to return the required status information".
        // The step status (fmi2DoStepStatus) and its description
        // (fmi2PendingStatus) exist only for a step that returned
        // fmi2Pending, which never happens here; no status kind is an
        // Integer. fmi2LastSuccessfulTime (the FMU's time) and
        // fmi2Terminated (false: the model never asks to stop) can be answered.
        "fmi2GetStatus" | "fmi2GetIntegerStatus" | "fmi2GetStringStatus" => {
            Expected::Status(fmi2Discard)
        }
        _ => Expected::Status(fmi2OK),
    }
}

/// Whether what `function` answered in `state` is what `expected` says.
fn judge(function: &str, state: State, expected: Expected, answer: Answer) -> Result<(), String> {
    let Answer { status, messages } = answer;
    let errors = answer.errors();
    match expected {
        Expected::Status(want) => {
            if status != want {
                return Err(format!("returned {status}, not {want}; log: {messages:?}"));
            }
            if !errors.is_empty() {
                return Err(format!("returned {status} but logged errors {errors:?}"));
            }
            // FMI 2.0, 2.1.3: with fmi2Discard "function logger was called".
            if want == fmi2Discard && !messages.iter().any(|m| m.status == fmi2Discard) {
                return Err(format!(
                    "returned fmi2Discard without logging why: {messages:?}"
                ));
            }
        }
        Expected::Unsupported(flag) => {
            if status != fmi2Error {
                return Err(format!(
                    "returned {status}, but {flag} says it is not provided"
                ));
            }
            if !errors
                .iter()
                .any(|e| e.contains(function) && e.contains(flag))
            {
                return Err(format!(
                    "logged no error naming {function} and {flag}: {messages:?}"
                ));
            }
        }
        Expected::Forbidden => refused(function, Refusal::Forbidden(state.spellings()), answer)?,
        Expected::OtherInterface => {
            refused(function, Refusal::OtherInterface("Model Exchange"), answer)?
        }
    }
    Ok(())
}

// --- Reaching a state -----------------------------------------------------------

thread_local! {
    /// How many `fmi2DoStep` calls this test's thread made.
    static DO_STEPS: Cell<usize> = const { Cell::new(0) };
}

/// `fmi2DoStep`, which must never return `fmi2Discard`: that would put the
/// instance in stepFailed, a state this FMU claims never to enter.
fn do_step(fmu: &Instance, t: f64, h: f64) -> fmi2Status {
    DO_STEPS.set(DO_STEPS.get() + 1);
    let status = fmu.do_step(t, h);
    assert_ne!(
        status,
        fmi2Discard,
        "fmi2DoStep({t}, {h}) returned fmi2Discard; log: {:?}",
        fmu.log.messages()
    );
    status
}

/// How a fresh instance is brought into a reachable state.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Route {
    Instantiated,
    InitializationMode,
    /// Step complete, right after `fmi2ExitInitializationMode`.
    Initialized,
    /// Step complete, after one `fmi2DoStep`.
    Stepped,
    Terminated,
    /// Error, after an `fmi2DoStep` of [`UNINTEGRABLE`] that failed.
    FailedStep,
}

const ROUTES: [Route; 6] = [
    Route::Instantiated,
    Route::InitializationMode,
    Route::Initialized,
    Route::Stepped,
    Route::Terminated,
    Route::FailedStep,
];

/// A fresh instance in the state of its route, and its time.
type Reached = state_machine::Reached<State>;

impl Route {
    fn state(self) -> State {
        match self {
            Route::Instantiated => State::Instantiated,
            Route::InitializationMode => State::InitializationMode,
            Route::Initialized | Route::Stepped => State::Own(Step::Complete),
            Route::Terminated => State::Terminated,
            Route::FailedStep => State::Error,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Route::Instantiated => "instantiated",
            Route::InitializationMode => "initializationMode",
            Route::Initialized => "stepComplete after fmi2ExitInitializationMode",
            Route::Stepped => "stepComplete after fmi2DoStep",
            Route::Terminated => "terminated",
            Route::FailedStep => "error after a failed fmi2DoStep",
        }
    }

    fn reach(self) -> Reached {
        let fmu = Instance::new(self.describe());
        let mut time = 0.0;
        if self != Route::Instantiated {
            assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
            assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        }
        if self == Route::FailedStep {
            for (name, value) in UNINTEGRABLE {
                assert_eq!(fmu.set_by_name(name, value), fmi2OK, "{name} = {value}");
            }
        }
        if !matches!(self, Route::Instantiated | Route::InitializationMode) {
            assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
        }
        match self {
            Route::Stepped | Route::Terminated => {
                assert_eq!(do_step(&fmu, 0.0, 0.1), fmi2OK);
                time = 0.1;
            }
            Route::FailedStep => assert_eq!(do_step(&fmu, 0.0, 1.0), fmi2Error),
            _ => {}
        }
        if self == Route::Terminated {
            assert_eq!(fmu.terminate(), fmi2OK);
        }
        let errors = usize::from(self == Route::FailedStep);
        assert_reached_with_errors(&fmu, errors, self.describe());
        Reached {
            fmu,
            time,
            states: (),
            state: self.state(),
        }
    }
}

// --- Calling a function with valid arguments ------------------------------------------

/// A serialized FMU state of another instance, at t = 0.1 s.
fn serialized_state() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| serialized(&Route::Stepped.reach().fmu))
}

/// Calls `function` once on the instance of `at` with valid arguments for its
/// state, and returns the status, or what was wrong with the answer besides
/// the status. The functions called alike in both interfaces' checks are
/// called by [`Interface::call`].
fn call(function: &str, at: &Reached) -> Result<fmi2Status, String> {
    let fmu = &at.fmu;
    let (api, c) = (fmu.api, fmu.c);
    let status = match function {
        "fmi2SerializeFMUstate" => {
            let state = own_state(fmu)?;
            let mut size = 0usize;
            // SAFETY: a live instance, one of its states and a place for the size.
            let sized = unsafe { (api.fmi2SerializedFMUstateSize)(c, state, &mut size) };
            if sized != fmi2OK {
                return Err(format!("fmi2SerializedFMUstateSize returned {sized}"));
            }
            let mut bytes = vec![0u8; size];
            // SAFETY: a live instance, one of its states and a buffer of `size` bytes.
            let status =
                unsafe { (api.fmi2SerializeFMUstate)(c, state, bytes.as_mut_ptr().cast(), size) };
            release(fmu, state)?;
            status
        }
        "fmi2GetDirectionalDerivative" => {
            // The derivative of an output by an input it depends on.
            let (unknown, known, seed) = ([vr("a_y")], [vr("delta")], [1.0]);
            let mut derivative = [f64::NAN];
            // SAFETY: a live instance; every array holds the elements announced.
            let status = unsafe {
                (api.fmi2GetDirectionalDerivative)(
                    c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    seed.as_ptr(),
                    derivative.as_mut_ptr(),
                )
            };
            if status == fmi2OK && !derivative[0].is_finite() {
                return Err(format!("d a_y / d delta = {}", derivative[0]));
            }
            status
        }
        "fmi2DoStep" => do_step(fmu, at.time, 0.1),
        "fmi2GetRealStatus" => {
            let mut value = f64::NAN;
            // SAFETY: a live instance and a place for the time.
            let status = unsafe { (api.fmi2GetRealStatus)(c, fmi2LastSuccessfulTime, &mut value) };
            if status == fmi2OK && (value - at.time).abs() > 1e-12 {
                return Err(format!(
                    "fmi2LastSuccessfulTime is {value}, not the FMU's time {}",
                    at.time
                ));
            }
            status
        }
        "fmi2GetBooleanStatus" => {
            let mut value: fmi2Boolean = -1;
            // SAFETY: a live instance and a place for the value.
            let status = unsafe { (api.fmi2GetBooleanStatus)(c, fmi2Terminated, &mut value) };
            if status == fmi2OK && value != fmi2False {
                return Err(format!(
                    "fmi2Terminated is {value}, but the model never asks to stop"
                ));
            }
            status
        }
        // The Model Exchange functions, with arguments valid for a Model
        // Exchange instance of this FMU.
        "fmi2EnterEventMode" => fmu.enter_event_mode(),
        "fmi2NewDiscreteStates" => fmu.new_discrete_states().0,
        "fmi2EnterContinuousTimeMode" => fmu.enter_continuous_time_mode(),
        "fmi2CompletedIntegratorStep" => fmu.completed_integrator_step().0,
        "fmi2SetTime" => fmu.set_time(at.time),
        "fmi2SetContinuousStates" => fmu.set_continuous_states(&[0.0, 0.0, 20.0, 0.0, 0.0, 0.0]),
        "fmi2GetDerivatives" => fmu.get_derivatives(nx()).0,
        "fmi2GetEventIndicators" => fmu.get_event_indicators(ni()).0,
        "fmi2GetContinuousStates" => fmu.get_continuous_states(nx()).0,
        "fmi2GetNominalsOfContinuousStates" => fmu.get_nominals_of_continuous_states(nx()).0,
        _ => INTERFACE.call(function, fmu, at.state)?,
    };
    Ok(status)
}

// --- Checking the answer ----------------------------------------------------------

/// A whole episode on `fmu` from its current state: `fmi2Reset` (allowed in
/// every state), initialisation with the default experiment, one step of
/// 0.1 s, and a plausible position: from 20 m/s, coasting, 0.1 s cover less
/// than 2 m and, decelerating by less than 20 m/s2, more than 1.9 m.
fn cycle(fmu: &Instance) -> Result<(), String> {
    let seen = fmu.log.messages().len();
    let steps = [
        ("fmi2Reset", fmu.reset()),
        ("fmi2SetupExperiment", fmu.setup_experiment(None, 0.0, None)),
        (
            "fmi2EnterInitializationMode",
            fmu.enter_initialization_mode(),
        ),
        ("fmi2ExitInitializationMode", fmu.exit_initialization_mode()),
        ("fmi2DoStep", do_step(fmu, 0.0, 0.1)),
    ];
    for (name, status) in steps {
        if status != fmi2OK {
            return Err(format!(
                "{name} returned {status}; log: {:?}",
                since(&fmu.log, seen)
            ));
        }
    }
    let (status, x) = fmu.get_reals(&[vr("x")]);
    if status != fmi2OK || !(x[0] > 1.9 && x[0] < 2.0) {
        return Err(format!(
            "after a step of 0.1 s, fmi2GetReal(x) gave {status}, {x:?}"
        ));
    }
    the_cycle_logged_no_errors(&fmu.log, seen)
}

/// What the shared checks use of this file: its interface's cycle and
/// serialized state.
const INTERFACE: Interface = Interface {
    fmu_type: crate::raw::fmi2CoSimulation,
    cycle,
    serialized_state,
};

/// One function in one reachable state: `Err` says what was wrong.
fn check(function: &str, route: Route) -> Result<Expected, String> {
    INTERFACE.check(function, route.reach(), expected, call, judge)
}

// --- The tests -------------------------------------------------------------------

#[test]
fn the_table_has_one_row_for_each_exported_function_but_those_of_model_exchange_only() {
    assert_eq!(FUNCTIONS.len(), 44);
    let mut in_table: Vec<&str> = TABLE.iter().map(|(name, _)| *name).collect();
    in_table.extend(MODEL_EXCHANGE_FUNCTIONS);
    let mut exported: Vec<&str> = FUNCTIONS.to_vec();
    in_table.sort_unstable();
    exported.sort_unstable();
    assert_eq!(in_table, exported);
    for (name, _) in TABLE {
        // Each row parses, with one mark per column.
        for state in COLUMNS {
            allowed(name, state);
        }
    }
}

#[test]
fn every_function_in_every_reachable_state_answers_as_the_fmi_2_table_says() {
    let started = Instant::now();
    let steps_before = DO_STEPS.get();
    let mut failures = Vec::new();
    let (mut allowed, mut unsupported, mut discard, mut forbidden) = (0, 0, 0, 0);
    for route in ROUTES {
        for (function, _) in TABLE {
            match check(function, route) {
                Ok(Expected::Status(status)) => {
                    allowed += 1;
                    discard += usize::from(status == fmi2Discard);
                }
                Ok(Expected::Unsupported(_)) => {
                    allowed += 1;
                    unsupported += 1;
                }
                Ok(Expected::Forbidden) => forbidden += 1,
                Ok(Expected::OtherInterface) => unreachable!("{function} is in the table"),
                Err(e) => failures.push(format!("{function} in {}: {e}", route.describe())),
            }
        }
    }
    let checked = allowed + forbidden;
    println!(
        "state machine: {checked} function/state combinations checked ({} functions x {} \
         reachable states), {allowed} allowed ({unsupported} of them unsupported and refused \
         with a reason, {discard} answered fmi2Discard), {forbidden} forbidden; {} fmi2DoStep \
         calls, none returned fmi2Discard; {:?}",
        TABLE.len(),
        ROUTES.len(),
        DO_STEPS.get() - steps_before,
        started.elapsed()
    );
    assert_no_failures(&failures);
    // Counted from the table by hand, per reachable state: allowed in
    // instantiated 19, initializationMode 23, stepComplete 30 (twice),
    // terminated 23, error 18; of 34 functions each.
    assert_eq!(checked, 6 * 34);
    assert_eq!(allowed, 19 + 23 + 30 + 30 + 23 + 18);
    assert_eq!(forbidden, 15 + 11 + 4 + 4 + 11 + 16);
    // fmi2SetRealInputDerivatives in 4, fmi2GetRealOutputDerivatives in 4 of
    // the 6 routes (fmi2GetDirectionalDerivative is provided:
    // providesDirectionalDerivative="true").
    assert_eq!(unsupported, 4 + 4);
    // Three status inquiries in stepComplete (twice) and terminated.
    assert_eq!(discard, 3 * 3);
}

#[test]
fn every_model_exchange_function_is_refused_in_every_reachable_state_as_the_other_interfaces() {
    let mut failures = Vec::new();
    let mut refused = 0;
    for route in ROUTES {
        for function in MODEL_EXCHANGE_FUNCTIONS {
            match check(function, route) {
                Ok(Expected::OtherInterface) => refused += 1,
                Ok(other) => panic!("{function} is expected to answer {other:?}"),
                Err(e) => failures.push(format!("{function} in {}: {e}", route.describe())),
            }
        }
    }
    assert_no_failures(&failures);
    assert_eq!(refused, 10 * ROUTES.len());
}

#[test]
fn a_step_the_integrator_cannot_take_is_an_error_that_says_why_and_keeps_the_last_good_point() {
    let fmu = Instance::new("unintegrable");
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    for (name, value) in UNINTEGRABLE {
        assert_eq!(fmu.set_by_name(name, value), fmi2OK, "{name} = {value}");
    }
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    let states: Vec<u32> = ["x", "y", "v", "beta", "psi", "w_z"].map(vr).to_vec();
    let (status, before) = fmu.get_reals(&states);
    assert_eq!(status, fmi2OK);

    let started = Instant::now();
    let status = do_step(&fmu, 0.0, 1.0);
    let took = started.elapsed();
    println!("the unintegrable step failed with status {status} after {took:?}");
    assert_eq!(status, fmi2Error);
    assert!(
        took < Duration::from_millis(200),
        "the failure took {took:?}"
    );
    let errors = fmu.log.errors();
    assert!(
        errors
            .iter()
            .any(|e| e.contains("fmi2DoStep") && (e.contains("stiff") || e.contains("step size"))),
        "the log does not say why the step failed: {errors:?}"
    );

    // The error state: values stay readable (for debugging) and are those of
    // the last good communication point (docs/fmu.md); stepping on is refused.
    let (status, after) = fmu.get_reals(&states);
    assert_eq!(status, fmi2OK);
    assert_eq!(after, before, "the failed step changed the state");
    assert_eq!(do_step(&fmu, 0.0, 1.0), fmi2Error);
    cycle(&fmu).expect("fmi2Reset and a new episode after the error");
}

#[test]
fn the_states_after_pending_and_discard_cannot_be_reached() {
    // stepInProgress and stepCanceled follow fmi2Pending, which only an FMU
    // that runs asynchronously returns.
    assert_eq!(
        co_simulation_attribute("canRunAsynchronuously").as_deref(),
        Some("false")
    );
    // stepFailed follows fmi2Discard from fmi2DoStep: this file's do_step
    // fails on it; here a long and a short step in a hard manoeuvre.
    let at = Route::Initialized.reach();
    assert_eq!(at.fmu.set_by_name("delta", 0.5), fmi2OK);
    assert_eq!(at.fmu.set_by_name("F_B", 15000.0), fmi2OK);
    assert_eq!(do_step(&at.fmu, 0.0, 1e-9), fmi2OK);
    assert_eq!(do_step(&at.fmu, 1e-9, 100.0), fmi2OK);
}
