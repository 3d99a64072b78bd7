//! What the checks of the two state machines share. `state_machine.rs`
//! (Co-Simulation) and `state_machine_me.rs` (Model Exchange) each
//! transcribe their table of the standard, bring fresh instances into its
//! reachable states and call every function once. What does not depend on
//! the interface is here: the states both tables have, reading a table, the
//! calls whose arguments and checks are the same for both, and the check of
//! one call: its answer judged, the instance freed or run on afterwards.

use std::ffi::c_int;
use std::mem::ManuallyDrop;
use std::ptr::read;

use super::{
    Instance, Log, Message, fmi2Boolean, fmi2DoStepStatus, fmi2Error, fmi2FMUstate, fmi2Integer,
    fmi2OK, fmi2PendingStatus, fmi2Real, fmi2Status, fmi2String, fmi2ValueReference, model, text,
    vr,
};

// --- The table ------------------------------------------------------------------

/// A column of either interface's table: a state both interfaces have, or
/// one of the interface's own states (`O`), which both tables put between
/// initializationMode and terminated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State<O> {
    StartEnd,
    Instantiated,
    InitializationMode,
    Own(O),
    Terminated,
    Error,
    Fatal,
}

/// A state of one interface only.
pub trait OwnState: Copy {
    /// How a log message may name the state: the standard's name, or in words.
    fn spellings(self) -> &'static [&'static str];
}

impl<O: OwnState> State<O> {
    /// How a log message may name the state: the standard's name, or in words.
    pub fn spellings(self) -> &'static [&'static str] {
        match self {
            State::StartEnd => &["start", "end"],
            State::Instantiated => &["instantiated"],
            State::InitializationMode => &["initializationmode", "initialization mode"],
            State::Own(own) => own.spellings(),
            State::Terminated => &["terminated"],
            // "error" alone appears in every error message; the state is named
            // only in a phrase that says it is one.
            State::Error => &["error state", "state error"],
            State::Fatal => &["fatal"],
        }
    }

    /// The column of the table that says whether `function` may be called
    /// while an instance is in this state. fmi2Instantiate is checked for the
    /// instance it creates, which starts out in "start, end" whatever state
    /// another instance is in.
    pub fn column_for(self, function: &str) -> State<O> {
        if function == "fmi2Instantiate" {
            State::StartEnd
        } else {
            self
        }
    }
}

/// Whether `table` allows `function` in `state`: each row a function and one
/// mark per column, in the order of `columns`; `x` allowed, `.` not.
pub fn allowed<S: PartialEq>(
    table: &[(&str, &str)],
    columns: &[S],
    function: &str,
    state: S,
) -> bool {
    let (_, row) = table
        .iter()
        .find(|(name, _)| *name == function)
        .unwrap_or_else(|| panic!("{function} is not in the table"));
    let marks: Vec<char> = row.chars().filter(|c| !c.is_whitespace()).collect();
    assert_eq!(marks.len(), columns.len(), "the row of {function}");
    let column = columns.iter().position(|s| *s == state).expect("a column");
    match marks[column] {
        'x' => true,
        '.' => false,
        other => panic!("the row of {function} has the mark {other:?}"),
    }
}

/// An attribute of the `<CoSimulation>` or `<ModelExchange>` element (the
/// `interface`) of the archive's model description.
pub fn interface_attribute(interface: &str, name: &str) -> Option<String> {
    model()
        .interface_attribute(interface, name)
        .map(str::to_owned)
}

// --- Reaching a state -----------------------------------------------------------

/// A car the integrator cannot follow: 1 kg and 1 kg m² (the declared
/// minima of `m` and `I_zz`) on Pacejka tyres with stiffness factor 1e8 and
/// peak force 1e9 N (both only bounded below), steered by 0.1 rad. Its
/// cornering stiffness B*C*D is about 1.3e17 N/rad, so the lateral motion
/// relaxes at a rate of order 1e16 1/s at 20 m/s: an explicit integrator would
/// need steps of order 1e-16 s, the round-off of a time of order 1 s, so it
/// gives up within its first steps instead of grinding through a step limit.
/// All values are admissible: every one lies within its declared range. docs/fmu.md:
/// "A numerical failure inside fmi2DoStep returns fmi2Error with a message and
/// leaves the instance at the last good communication point." The error state
/// of Model Exchange is reached through an FMU state saved after such a step.
pub const UNINTEGRABLE: [(&str, f64); 7] = [
    ("m", 1.0),
    ("I_zz", 1.0),
    ("B_f", 1e8),
    ("B_r", 1e8),
    ("D_f", 1e9),
    ("D_r", 1e9),
    ("delta", 0.1),
];

/// A fresh instance in the state of a route, its time and the column `S` of
/// the table it is in. `X` is what else the route knows: the continuous
/// states for Model Exchange, nothing for Co-Simulation.
pub struct Reached<S, X = ()> {
    pub fmu: Instance,
    pub time: f64,
    pub states: X,
    pub state: S,
}

/// Fails the test unless reaching the state of a route (`describe`d) logged
/// exactly `errors` errors: those of a failure the route goes through.
#[track_caller]
pub fn assert_reached_with_errors(fmu: &Instance, errors: usize, describe: &str) {
    assert!(
        fmu.log.errors().len() == errors,
        "reaching {}: {:?}",
        describe,
        fmu.log.messages()
    );
}

/// The FMU state of `donor` as it is now, serialized.
pub fn serialized(donor: &Instance) -> Vec<u8> {
    let (status, mut state) = donor.get_state();
    assert_eq!(status, fmi2OK);
    let (status, bytes) = donor.serialize(state);
    assert_eq!(status, fmi2OK);
    assert_eq!(donor.free_state(&mut state), fmi2OK);
    bytes
}

// --- One function in one state --------------------------------------------------------

/// What the shared checks need to know of one interface.
pub struct Interface {
    /// `fmi2CoSimulation` or `fmi2ModelExchange`.
    pub fmu_type: c_int,
    /// A whole episode on an instance from its current state, beginning with
    /// `fmi2Reset`; `Err` says what went wrong.
    pub cycle: fn(&Instance) -> Result<(), String>,
    /// A serialized FMU state of another instance of this interface.
    pub serialized_state: fn() -> &'static [u8],
}

/// An FMU state of `fmu` as it is now, for the functions that take one.
pub fn own_state(fmu: &Instance) -> Result<fmi2FMUstate, String> {
    let (status, state) = fmu.get_state();
    if status == fmi2OK && !state.is_null() {
        Ok(state)
    } else {
        Err(format!(
            "fmi2GetFMUstate, needed for the argument, returned {status}"
        ))
    }
}

/// Frees a state handed out for an argument.
pub fn release(fmu: &Instance, mut state: fmi2FMUstate) -> Result<(), String> {
    let status = fmu.free_state(&mut state);
    if status == fmi2OK {
        Ok(())
    } else {
        Err(format!(
            "freeing the argument's FMU state returned {status}"
        ))
    }
}

/// `Err` naming `what` if `status` is `fmi2OK` but `right` is not.
pub fn answered(
    status: fmi2Status,
    right: bool,
    what: impl FnOnce() -> String,
) -> Result<(), String> {
    if status == fmi2OK && !right {
        Err(what())
    } else {
        Ok(())
    }
}

/// The status of `function`, which handed out a new FMU state, once the
/// state is freed; `Err` if it succeeded but the state is null.
fn handed_out(
    fmu: &Instance,
    function: &str,
    (status, state): (fmi2Status, fmi2FMUstate),
) -> Result<fmi2Status, String> {
    if status == fmi2OK {
        if state.is_null() {
            return Err(format!("{function} gave a null state"));
        }
        release(fmu, state)?;
    }
    Ok(status)
}

impl Interface {
    /// A new instance of this interface with the archive's GUID and logging on.
    pub fn instance(&self, name: &str) -> Instance {
        Instance::with(name, self.fmu_type, &model().guid, true).expect("fmi2Instantiate")
    }

    /// Calls `function` once on `fmu`, in `state`, with valid arguments, for
    /// the functions both test files call alike (the others each file calls
    /// itself); the status, or what was wrong with the answer besides the
    /// status. The instance-free functions answer `fmi2OK` when right.
    pub fn call<O: PartialEq>(
        &self,
        function: &str,
        fmu: &Instance,
        state: State<O>,
    ) -> Result<fmi2Status, String> {
        let (api, c) = (fmu.api, fmu.c);
        let before_initialization =
            matches!(state, State::Instantiated | State::InitializationMode);
        // Empty arrays for the variable types this FMU has none of.
        let no_vrs: [fmi2ValueReference; 0] = [];
        let status = match function {
            "fmi2GetTypesPlatform" | "fmi2GetVersion" => {
                // SAFETY: both take nothing and return a static string.
                let (answer, right) = unsafe {
                    if function == "fmi2GetTypesPlatform" {
                        ((api.fmi2GetTypesPlatform)(), "default")
                    } else {
                        ((api.fmi2GetVersion)(), "2.0")
                    }
                };
                let answer = text(answer);
                if answer.as_deref() != Some(right) {
                    return Err(format!("answered {answer:?}, not {right:?}"));
                }
                fmi2OK
            }
            "fmi2SetDebugLogging" => fmu.set_debug_logging(true, &[]),
            "fmi2Instantiate" => match Instance::with("second", self.fmu_type, &model().guid, true)
            {
                Ok(second) => {
                    (self.cycle)(&second).map_err(|e| format!("the second instance: {e}"))?;
                    fmi2OK
                }
                Err(log) => return Err(format!("fmi2Instantiate returned null: {log:?}")),
            },
            "fmi2SetupExperiment" => fmu.setup_experiment(None, 0.0, None),
            "fmi2EnterInitializationMode" => fmu.enter_initialization_mode(),
            "fmi2ExitInitializationMode" => fmu.exit_initialization_mode(),
            "fmi2Terminate" => fmu.terminate(),
            "fmi2Reset" => fmu.reset(),
            "fmi2GetReal" => {
                // Footnote (2): in initializationMode, outputs and states only;
                // `v` is both, `a_y` an output.
                let (status, values) = fmu.get_reals(&[vr("v"), vr("a_y")]);
                answered(status, values.iter().all(|v| v.is_finite()), || {
                    format!("fmi2GetReal gave {values:?}")
                })?;
                status
            }
            "fmi2GetInteger" => {
                // Footnote (2) admits no Integer variable of this FMU (an input
                // and a parameter) in initializationMode: there the call reads none.
                let vrs = if state == State::InitializationMode {
                    vec![]
                } else {
                    vec![vr("gear")]
                };
                let (status, values) = fmu.get_integers(&vrs);
                answered(status, values.iter().all(|&gear| gear == 3), || {
                    format!("the gear is {values:?}, not its start value 3")
                })?;
                status
            }
            "fmi2GetBoolean" => {
                let mut values: [fmi2Boolean; 0] = [];
                // SAFETY: a live instance; both arrays hold the 0 elements announced.
                unsafe { (api.fmi2GetBoolean)(c, no_vrs.as_ptr(), 0, values.as_mut_ptr()) }
            }
            "fmi2GetString" => {
                let mut values: [fmi2String; 0] = [];
                // SAFETY: a live instance; both arrays hold the 0 elements announced.
                unsafe { (api.fmi2GetString)(c, no_vrs.as_ptr(), 0, values.as_mut_ptr()) }
            }
            // Footnotes (1) and (3): before initialisation ends, a fixed
            // parameter (initial = exact). Afterwards an input: Co-Simulation's
            // (6) admits any; Model Exchange's (4) and (5) admit the continuous
            // one in both modes, the discrete one in eventMode only.
            "fmi2SetReal" if before_initialization => fmu.set_reals(&[vr("m")], &[1500.0]),
            "fmi2SetReal" => fmu.set_reals(&[vr("delta")], &[0.05]),
            "fmi2SetInteger" if before_initialization => fmu.set_integers(&[vr("tyreModel")], &[1]),
            "fmi2SetInteger" => fmu.set_integers(&[vr("gear")], &[2]),
            "fmi2SetBoolean" => {
                let values: [fmi2Boolean; 0] = [];
                // SAFETY: a live instance; both arrays hold the 0 elements announced.
                unsafe { (api.fmi2SetBoolean)(c, no_vrs.as_ptr(), 0, values.as_ptr()) }
            }
            "fmi2SetString" => {
                let values: [fmi2String; 0] = [];
                // SAFETY: a live instance; both arrays hold the 0 elements announced.
                unsafe { (api.fmi2SetString)(c, no_vrs.as_ptr(), 0, values.as_ptr()) }
            }
            "fmi2GetFMUstate" => handed_out(fmu, function, fmu.get_state())?,
            "fmi2SetFMUstate" => {
                let state = own_state(fmu)?;
                let status = fmu.set_state(state);
                release(fmu, state)?;
                status
            }
            "fmi2FreeFMUstate" => {
                let mut state = own_state(fmu)?;
                let status = fmu.free_state(&mut state);
                answered(status, state.is_null(), || {
                    "fmi2FreeFMUstate left the handle non-null".into()
                })?;
                status
            }
            "fmi2SerializedFMUstateSize" => {
                let state = own_state(fmu)?;
                let mut size = 0usize;
                // SAFETY: a live instance, one of its states and a place for the size.
                let status = unsafe { (api.fmi2SerializedFMUstateSize)(c, state, &mut size) };
                release(fmu, state)?;
                answered(status, size > 0, || "the serialized size is 0".into())?;
                status
            }
            "fmi2DeSerializeFMUstate" => {
                handed_out(fmu, function, fmu.deserialize((self.serialized_state)()))?
            }
            // The Co-Simulation functions whose answer only the status says,
            // with arguments valid for a Co-Simulation instance of this FMU.
            "fmi2SetRealInputDerivatives" => {
                let (vrs, order, value) = ([vr("delta")], [1 as fmi2Integer], [0.1 as fmi2Real]);
                // SAFETY: a live instance; every array holds the 1 element announced.
                unsafe {
                    (api.fmi2SetRealInputDerivatives)(
                        c,
                        vrs.as_ptr(),
                        1,
                        order.as_ptr(),
                        value.as_ptr(),
                    )
                }
            }
            "fmi2GetRealOutputDerivatives" => {
                let (vrs, order) = ([vr("a_y")], [1 as fmi2Integer]);
                let mut value = [f64::NAN];
                // SAFETY: a live instance; every array holds the 1 element announced.
                unsafe {
                    (api.fmi2GetRealOutputDerivatives)(
                        c,
                        vrs.as_ptr(),
                        1,
                        order.as_ptr(),
                        value.as_mut_ptr(),
                    )
                }
            }
            // SAFETY: a live instance.
            "fmi2CancelStep" => unsafe { (api.fmi2CancelStep)(c) },
            "fmi2GetStatus" => {
                let mut value = fmi2OK;
                // SAFETY: a live instance and a place for the status.
                unsafe { (api.fmi2GetStatus)(c, fmi2DoStepStatus, &mut value) }
            }
            "fmi2GetIntegerStatus" => {
                let mut value: fmi2Integer = -1;
                // SAFETY: a live instance and a place for the value.
                unsafe { (api.fmi2GetIntegerStatus)(c, fmi2DoStepStatus, &mut value) }
            }
            "fmi2GetStringStatus" => {
                let mut value: fmi2String = std::ptr::null();
                // SAFETY: a live instance and a place for the string.
                unsafe { (api.fmi2GetStringStatus)(c, fmi2PendingStatus, &mut value) }
            }
            other => panic!("no call is written for {other}"),
        };
        Ok(status)
    }

    /// One function on the fresh instance of `at`, which `call` calls once:
    /// `judge` says whether the status and the messages logged meanwhile are
    /// what `expected` says of `function` in the state of `at`, and afterwards
    /// the instance must still run a whole cycle. `fmi2FreeInstance` is not
    /// called through `call`: the instance is freed, must log no error, and a
    /// new instance must run a whole cycle. `Err` says what was wrong.
    pub fn check<S: Copy, X, E: Copy>(
        &self,
        function: &str,
        at: Reached<S, X>,
        expected: fn(&str, S) -> E,
        call: fn(&str, &Reached<S, X>) -> Result<fmi2Status, String>,
        judge: fn(&str, S, E, Answer) -> Result<(), String>,
    ) -> Result<E, String> {
        let (state, expected) = (at.state, expected(function, at.state));
        if function == "fmi2FreeInstance" {
            let messages = free(at.fmu);
            let answer = Answer {
                status: fmi2OK,
                messages: &messages,
            };
            judge(function, state, expected, answer)?;
            (self.cycle)(&self.instance("after fmi2FreeInstance"))
                .map_err(|e| format!("a new instance after fmi2FreeInstance: {e}"))?;
            return Ok(expected);
        }
        let seen = at.fmu.log.messages().len();
        let status = call(function, &at)?;
        let messages = since(&at.fmu.log, seen);
        let answer = Answer {
            status,
            messages: &messages,
        };
        judge(function, state, expected, answer)?;
        (self.cycle)(&at.fmu).map_err(|e| format!("afterwards the instance is not usable: {e}"))?;
        Ok(expected)
    }
}

// --- Checking the answer ----------------------------------------------------------

/// The messages `log` received after its first `seen`.
pub fn since(log: &Log, seen: usize) -> Vec<Message> {
    log.messages().into_iter().skip(seen).collect()
}

/// `Err` listing the errors `log` received after its first `seen`, if any:
/// the end of a cycle.
pub fn the_cycle_logged_no_errors(log: &Log, seen: usize) -> Result<(), String> {
    let errors: Vec<Message> = since(log, seen)
        .into_iter()
        .filter(|m| m.status == fmi2Error)
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(format!("the cycle logged errors: {errors:?}"))
    }
}

/// What a call answered: the status it returned and the messages it logged.
#[derive(Clone, Copy, Debug)]
pub struct Answer<'a> {
    pub status: fmi2Status,
    pub messages: &'a [Message],
}

impl<'a> Answer<'a> {
    /// The texts of the messages logged with status `fmi2Error`.
    pub fn errors(self) -> Vec<&'a str> {
        self.messages
            .iter()
            .filter(|m| m.status == fmi2Error)
            .map(|m| m.text.as_str())
            .collect()
    }
}

/// Whether `text` names `function` or the state spelled by one of `spellings`.
fn names_function_or_state(text: &str, function: &str, spellings: &[&str]) -> bool {
    let text = text.to_lowercase();
    text.contains(&function.to_lowercase()) || spellings.iter().any(|s| text.contains(s))
}

/// Why a call must be refused, which decides what its logged error must name.
#[derive(Clone, Copy, Debug)]
pub enum Refusal<'a> {
    /// Not allowed in the state a log message may spell as one of these: the
    /// error names the function or the state.
    Forbidden(&'a [&'a str]),
    /// A function of only the other interface, named here: the error names
    /// the function and says it is one of that interface.
    OtherInterface(&'a str),
}

/// Whether `function` was refused as `refusal` says: `fmi2Error`, and a
/// logged error that names what it must.
pub fn refused(function: &str, refusal: Refusal, answer: Answer) -> Result<(), String> {
    let Answer { status, messages } = answer;
    if status != fmi2Error {
        return Err(format!(
            "returned {status}, not fmi2Error; log: {messages:?}"
        ));
    }
    let errors = answer.errors();
    let (named, what) = match refusal {
        Refusal::Forbidden(spellings) => (
            errors
                .iter()
                .any(|e| names_function_or_state(e, function, spellings)),
            format!("{function} or the state"),
        ),
        Refusal::OtherInterface(other) => (
            errors
                .iter()
                .any(|e| e.contains(function) && e.contains(other)),
            format!("{function} as a {other} function"),
        ),
    };
    if named {
        Ok(())
    } else {
        Err(format!("logged no error naming {what}: {messages:?}"))
    }
}

/// Fails the test with every failure listed, if there is any.
#[track_caller]
pub fn assert_no_failures(failures: &[String]) {
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// `fmi2FreeInstance` on `fmu`; what it logged.
fn free(fmu: Instance) -> Vec<Message> {
    let fmu = ManuallyDrop::new(fmu);
    let seen = fmu.log.messages().len();
    // SAFETY: a live instance, freed once here: `fmu` is never dropped.
    unsafe { (fmu.api.fmi2FreeInstance)(fmu.c) };
    // SAFETY: `fmu` is never dropped, so its log is moved out exactly once;
    // the freed instance no longer calls the logger that points to it.
    let log = unsafe { read(&fmu.log) };
    since(&log, seen)
}
