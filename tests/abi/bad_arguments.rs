//! Every bad argument an importer can pass, through the raw C symbols (docs/fmu.md,
//! "Behaviour an importer can rely on"; FMI 2.0.4, 2.1 and 4.2): each is
//! answered with the status the contract requires, a message through the
//! importer's logger that says which function refused what and why, and no
//! damage to the instance: a refused value is not stored, and the instance
//! steps afterwards.
//!
//! Odd but admissible arguments (a null logger, any resource location, a
//! communication point off by accumulated round-off) are tried here too and
//! must work. Each test counts what it tried and asserts the count, so that a
//! loop over the model description cannot silently lose its cases.
//!
//! This is the suite's one harness for bad calls: what any C importer sees.
//! Calls in a state that forbids them are checked function by function and
//! state by state in `state_machine.rs` and `state_machine_me.rs`.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::ptr::{null, null_mut};

use crate::raw::{
    Api, Instance, Log, Message, Variable, api, callbacks, fmi2CallbackFunctions, fmi2CoSimulation,
    fmi2Component, fmi2Error, fmi2EventInfo, fmi2FMUstate, fmi2False, fmi2LastSuccessfulTime,
    fmi2ModelExchange, fmi2OK, fmi2Status, fmi2String, fmi2Terminated, fmi2True,
    fmi2ValueReference, fmi2Warning, model, ni, nx, vr,
};
use fmu_test_kit::logger::FORMAT_VIOLATION;

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

// --- Counting and judging the answers -------------------------------------------

/// The bad (or odd) inputs one test tried, and how each was answered.
struct Tally {
    test: &'static str,
    tried: usize,
}

impl Tally {
    fn new(test: &'static str) -> Tally {
        Tally { test, tried: 0 }
    }

    /// `call` must return `fmi2Error` and log exactly one message, with
    /// status `fmi2Error` under `logStatusError`, that names `function` and
    /// mentions every one of `mentions`.
    fn refused(
        &mut self,
        fmu: &Instance,
        function: &str,
        what: &str,
        mentions: &[&str],
        call: impl FnOnce() -> fmi2Status,
    ) {
        self.tried += 1;
        fmu.log.clear();
        let status = call();
        assert_eq!(status, fmi2Error, "{function} with {what}: the status");
        let message = only_message(&fmu.log, fmi2Error, &format!("{function} with {what}"));
        assert_eq!(message.category, "logStatusError", "{function} with {what}");
        for mention in std::iter::once(&function).chain(mentions) {
            assert!(
                message.text.contains(mention),
                "{function} with {what}: the message {:?} should mention {mention:?}",
                message.text
            );
        }
    }

    /// `call` must return `fmi2Warning`; if `logged`, with exactly one warning
    /// under `logStatusWarning` that names `variable`, else with none.
    fn clamped(
        &mut self,
        fmu: &Instance,
        what: &str,
        variable: &str,
        logged: bool,
        call: impl FnOnce() -> fmi2Status,
    ) {
        self.tried += 1;
        fmu.log.clear();
        let status = call();
        assert_eq!(status, fmi2Warning, "{what}: the status");
        if logged {
            let message = only_message(&fmu.log, fmi2Warning, what);
            assert_eq!(message.category, "logStatusWarning", "{what}");
            assert!(
                message.text.contains(variable),
                "{what}: the warning {:?} should name {variable}",
                message.text
            );
        } else {
            assert_eq!(
                complaints(&fmu.log),
                Vec::<Message>::new(),
                "{what}: logged again"
            );
        }
    }

    /// `call` must return `fmi2OK` and log neither a warning nor an error.
    fn accepted(&mut self, fmu: &Instance, what: &str, call: impl FnOnce() -> fmi2Status) {
        self.tried += 1;
        fmu.log.clear();
        let status = call();
        assert_eq!(
            status,
            fmi2OK,
            "{what}: the status, log {:?}",
            fmu.log.messages()
        );
        assert_eq!(complaints(&fmu.log), Vec::<Message>::new(), "{what}");
    }

    /// A bad input answered where there is no instance to log to: only the status counts.
    fn silently_refused(&mut self, what: &str, status: fmi2Status) {
        self.tried += 1;
        assert_eq!(status, fmi2Error, "{what}: the status");
    }

    /// Another input tried whose answer the caller checks itself.
    fn tried(&mut self) {
        self.tried += 1;
    }

    fn finish(self, expected: usize) {
        println!("{}: {} bad inputs tried", self.test, self.tried);
        assert_eq!(
            self.tried, expected,
            "{}: the number of bad inputs tried changed",
            self.test
        );
    }
}

/// The messages with a status other than `fmi2OK`.
fn complaints(log: &Log) -> Vec<Message> {
    log.messages()
        .into_iter()
        .filter(|m| m.status != fmi2OK)
        .collect()
}

/// The one complaint logged, which must have `status`.
fn only_message(log: &Log, status: fmi2Status, what: &str) -> Message {
    let complaints = complaints(log);
    assert!(
        complaints.len() == 1 && complaints[0].status == status,
        "{what}: one message of status {status} expected, got {complaints:#?}"
    );
    // The text must reach the logger as the argument of a "%s" format, so
    // that a '%' in it is not read as a conversion.
    assert!(
        !complaints[0].text.starts_with(FORMAT_VIOLATION),
        "{what}: {:?}",
        complaints[0].text
    );
    complaints[0].clone()
}

// --- The instance before and after ---------------------------------------------------

/// The FMU's time, `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
fn time(fmu: &Instance) -> f64 {
    let mut t = f64::NAN;
    // SAFETY: a live instance and a place for the value.
    let status = unsafe { (fmu.api.fmi2GetRealStatus)(fmu.c, fmi2LastSuccessfulTime, &mut t) };
    assert_eq!(status, fmi2OK, "fmi2GetRealStatus(fmi2LastSuccessfulTime)");
    t
}

fn reals() -> Vec<&'static Variable> {
    model()
        .variables
        .iter()
        .filter(|v| v.kind == "Real")
        .collect()
}

fn integers() -> Vec<&'static Variable> {
    model()
        .variables
        .iter()
        .filter(|v| v.kind == "Integer")
        .collect()
}

/// The states: outputs whose start value is the initial condition.
fn states() -> Vec<&'static Variable> {
    model()
        .with_causality("output")
        .filter(|v| v.start.is_some())
        .collect()
}

/// Every Real (as bits) and every Integer of the instance: equal values mean
/// that nothing was changed.
fn everything(fmu: &Instance) -> (Vec<u64>, Vec<i32>) {
    let (status, values) = fmu.all_reals();
    assert_eq!(status, fmi2OK, "fmi2GetReal of every Real");
    let vrs: Vec<u32> = integers().iter().map(|v| v.value_reference).collect();
    let (status, integers) = fmu.get_integers(&vrs);
    assert_eq!(status, fmi2OK, "fmi2GetInteger of every Integer");
    (values.into_iter().map(f64::to_bits).collect(), integers)
}

/// The instance, stepped, is unharmed: the step succeeds, the time advances
/// by it and every Real is finite.
fn steps_on(fmu: &Instance) {
    let t = time(fmu);
    fmu.log.clear();
    assert_eq!(fmu.do_step(t, 0.01), fmi2OK, "a step after the bad inputs");
    assert_eq!(time(fmu), t + 0.01);
    let (status, values) = fmu.all_reals();
    assert_eq!(status, fmi2OK);
    assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
    assert_eq!(complaints(&fmu.log), Vec::<Message>::new());
}

/// An instance in initialisation mode, all categories logged.
fn initializing(name: &str) -> Instance {
    let fmu = Instance::new(name);
    assert_eq!(fmu.set_debug_logging(true, &[]), fmi2OK);
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    fmu
}

fn value_of(fmu: &Instance, variable: &Variable) -> f64 {
    if variable.kind == "Real" {
        fmu.real(&variable.name)
    } else {
        let (status, values) = fmu.get_integers(&[variable.value_reference]);
        assert_eq!(status, fmi2OK, "fmi2GetInteger({})", variable.name);
        f64::from(values[0])
    }
}

// --- The eight value accessors, with untyped value pointers ------------------------

/// `fmi2Get*` or `fmi2Set*`, its value array passed as an untyped pointer.
struct Accessor {
    name: &'static str,
    /// The FMI type the function reads or writes.
    kind: &'static str,
    call: fn(&Api, fmi2Component, *const fmi2ValueReference, usize, *mut c_void) -> fmi2Status,
}

/// All eight, each forwarding its pointers unchanged; a value array must hold
/// 8-byte aligned elements of 8 bytes (enough for any FMI type).
fn accessors() -> [Accessor; 8] {
    [
        Accessor {
            name: "fmi2GetReal",
            kind: "Real",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe { (api.fmi2GetReal)(c, vr, n, value.cast()) },
        },
        Accessor {
            name: "fmi2GetInteger",
            kind: "Integer",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe { (api.fmi2GetInteger)(c, vr, n, value.cast()) },
        },
        Accessor {
            name: "fmi2GetBoolean",
            kind: "Boolean",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe { (api.fmi2GetBoolean)(c, vr, n, value.cast()) },
        },
        Accessor {
            name: "fmi2GetString",
            kind: "String",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe { (api.fmi2GetString)(c, vr, n, value.cast()) },
        },
        Accessor {
            name: "fmi2SetReal",
            kind: "Real",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe {
                (api.fmi2SetReal)(c, vr, n, value.cast_const().cast())
            },
        },
        Accessor {
            name: "fmi2SetInteger",
            kind: "Integer",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe {
                (api.fmi2SetInteger)(c, vr, n, value.cast_const().cast())
            },
        },
        Accessor {
            name: "fmi2SetBoolean",
            kind: "Boolean",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe {
                (api.fmi2SetBoolean)(c, vr, n, value.cast_const().cast())
            },
        },
        Accessor {
            name: "fmi2SetString",
            kind: "String",
            // SAFETY: the caller's pointers, forwarded unchanged.
            call: |api, c, vr, n, value| unsafe {
                (api.fmi2SetString)(c, vr, n, value.cast_const().cast())
            },
        },
    ]
}

impl Accessor {
    /// Whether a variable of the description's `kind` is read and written by this function.
    fn serves(&self, kind: &str) -> bool {
        self.kind == kind
    }

    /// Calls it on `vrs` with a value array of valid (zero) elements.
    fn on(&self, fmu: &Instance, vrs: &[u32]) -> fmi2Status {
        // Zero bits are a valid value of every FMI type (a String is then null,
        // which is never read: this FMU has no String variables).
        let mut values = vec![0u64; vrs.len().max(1)];
        (self.call)(
            fmu.api,
            fmu.c,
            vrs.as_ptr(),
            vrs.len(),
            values.as_mut_ptr().cast(),
        )
    }
}

// --- Null components ------------------------------------------------------------------

#[test]
fn a_null_component_is_an_error_for_every_function_and_freeing_it_does_nothing() {
    let mut tally = Tally::new("null component");
    let bystander = Instance::initialized("bystander", None, &[]);
    let before = everything(&bystander);
    let api = api();
    let vrs = [vr("x")];
    let order = [1];
    let mut real = [0.0];
    let mut integer = [0];
    let mut boolean = [0];
    let mut string: [fmi2String; 1] = [null()];
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0usize;
    let mut bytes = [0 as c_char; 16];
    let mut status = fmi2OK;
    let mut event_info = fmi2EventInfo::default();
    let mut flags = [fmi2False; 2];
    let mut x = [0.0; 6];
    let category = c"logAll".as_ptr();
    macro_rules! with_null_component {
        ($($function:ident($($argument:expr),*);)*) => {
            [$((stringify!($function), (api.$function)(null_mut(), $($argument),*)),)*]
        };
    }
    // SAFETY: every argument but the component is valid for the call; the
    // FMU must recognise the null component before it uses anything else.
    let answers = unsafe {
        with_null_component! {
            fmi2SetDebugLogging(fmi2True, 1, &category);
            fmi2SetupExperiment(fmi2False, 0.0, 0.0, fmi2False, 0.0);
            fmi2EnterInitializationMode();
            fmi2ExitInitializationMode();
            fmi2Terminate();
            fmi2Reset();
            fmi2GetReal(vrs.as_ptr(), 1, real.as_mut_ptr());
            fmi2GetInteger(vrs.as_ptr(), 1, integer.as_mut_ptr());
            fmi2GetBoolean(vrs.as_ptr(), 1, boolean.as_mut_ptr());
            fmi2GetString(vrs.as_ptr(), 1, string.as_mut_ptr());
            fmi2SetReal(vrs.as_ptr(), 1, real.as_ptr());
            fmi2SetInteger(vrs.as_ptr(), 1, integer.as_ptr());
            fmi2SetBoolean(vrs.as_ptr(), 1, boolean.as_ptr());
            fmi2SetString(vrs.as_ptr(), 1, string.as_ptr());
            fmi2GetFMUstate(&mut state);
            fmi2SetFMUstate(state);
            fmi2FreeFMUstate(&mut state);
            fmi2SerializedFMUstateSize(state, &mut size);
            fmi2SerializeFMUstate(state, bytes.as_mut_ptr(), bytes.len());
            fmi2DeSerializeFMUstate(bytes.as_ptr(), bytes.len(), &mut state);
            fmi2GetDirectionalDerivative(vrs.as_ptr(), 1, vrs.as_ptr(), 1, real.as_ptr(), real.as_mut_ptr());
            fmi2SetRealInputDerivatives(vrs.as_ptr(), 1, order.as_ptr(), real.as_ptr());
            fmi2GetRealOutputDerivatives(vrs.as_ptr(), 1, order.as_ptr(), real.as_mut_ptr());
            fmi2DoStep(0.0, 0.1, fmi2True);
            fmi2CancelStep();
            fmi2GetStatus(0, &mut status);
            fmi2GetRealStatus(fmi2LastSuccessfulTime, real.as_mut_ptr());
            fmi2GetIntegerStatus(0, integer.as_mut_ptr());
            fmi2GetBooleanStatus(fmi2Terminated, boolean.as_mut_ptr());
            fmi2GetStringStatus(1, string.as_mut_ptr());
            fmi2EnterEventMode();
            fmi2NewDiscreteStates(&mut event_info);
            fmi2EnterContinuousTimeMode();
            fmi2CompletedIntegratorStep(fmi2True, &mut flags[0], &mut flags[1]);
            fmi2SetTime(0.0);
            fmi2SetContinuousStates(x.as_ptr(), x.len());
            fmi2GetDerivatives(x.as_mut_ptr(), x.len());
            fmi2GetEventIndicators(real.as_mut_ptr(), 1);
            fmi2GetContinuousStates(x.as_mut_ptr(), x.len());
            fmi2GetNominalsOfContinuousStates(x.as_mut_ptr(), x.len());
        }
    };
    for (function, status) in answers {
        tally.silently_refused(&format!("{function}(NULL, ...)"), status);
    }
    assert!(state.is_null(), "no FMU state was handed out");

    // SAFETY: the standard makes fmi2FreeInstance(NULL) a no-op.
    unsafe { (api.fmi2FreeInstance)(null_mut()) };
    tally.tried();

    // Every function that takes a component, except fmi2FreeInstance.
    let taking_a_component = crate::raw::FUNCTIONS.len() - 4;
    assert_eq!(answers.len(), taking_a_component);
    assert_eq!(
        everything(&bystander),
        before,
        "another instance is untouched"
    );
    assert_eq!(complaints(&bystander.log), Vec::<Message>::new());
    steps_on(&bystander);
    tally.finish(taking_a_component + 1);
}

// --- Value arrays and value references ------------------------------------------------

#[test]
fn null_value_arrays_are_errors_when_elements_are_announced_and_fine_when_none_are() {
    let mut tally = Tally::new("null value arrays");
    let fmu = Instance::initialized("null arrays", None, &[("delta", 0.1)]);
    let before = everything(&fmu);
    let api = fmu.api;
    for accessor in accessors() {
        // A value reference of the function's own type where there is one.
        let own = model()
            .variables
            .iter()
            .find(|v| accessor.serves(&v.kind) && v.causality == "input")
            .map_or(vr("delta"), |v| v.value_reference);
        let vrs = [own];
        let mut values = [0u64; 1];
        let values = values.as_mut_ptr().cast::<c_void>();
        for (what, vr_array, value_array) in [
            ("vr = NULL, nvr = 1", null(), values),
            ("value = NULL, nvr = 1", vrs.as_ptr(), null_mut()),
            ("vr = value = NULL, nvr = 1", null(), null_mut()),
        ] {
            tally.refused(
                &fmu,
                accessor.name,
                what,
                &["is null, but 1 elements were announced"],
                || (accessor.call)(api, fmu.c, vr_array, 1, value_array),
            );
        }
        tally.accepted(
            &fmu,
            &format!("{} with nvr = 0 and null arrays", accessor.name),
            || (accessor.call)(api, fmu.c, null(), 0, null_mut()),
        );
    }
    assert_eq!(everything(&fmu), before, "nothing was set");
    steps_on(&fmu);
    tally.finish(8 * 4);
}

#[test]
fn unknown_value_references_and_those_of_another_type_are_errors_and_change_nothing() {
    let mut tally = Tally::new("value references");
    let fmu = Instance::initialized("value references", None, &[("delta", 0.1), ("phi", 0.3)]);
    let before = everything(&fmu);
    let known: Vec<u32> = model()
        .variables
        .iter()
        .map(|v| v.value_reference)
        .collect();
    let unknown: Vec<u32> = [0, 6, 9, 16, 31, 99, 135, 199, 201, 1000, u32::MAX]
        .into_iter()
        .filter(|vr| !known.contains(vr))
        .collect();
    assert_eq!(
        unknown.len(),
        11,
        "the probes are no value references of the description"
    );

    for accessor in accessors() {
        for &vr in &unknown {
            let unknown = format!("value reference {vr} is not a variable of this FMU");
            tally.refused(
                &fmu,
                accessor.name,
                &format!("vr = {vr}"),
                &[&unknown],
                || accessor.on(&fmu, &[vr]),
            );
        }
        // Every variable of the description that this function does not serve:
        // the FMU has no Boolean and no String variables, so for those two
        // functions that is every variable.
        for variable in model()
            .variables
            .iter()
            .filter(|v| !accessor.serves(&v.kind))
        {
            let named = format!(
                "{} (value reference {}) is a",
                variable.name, variable.value_reference
            );
            let wanted = format!("not a{} {}", article(accessor.kind), accessor.kind);
            tally.refused(
                &fmu,
                accessor.name,
                &format!("{} (a {})", variable.name, variable.kind),
                &[&named, &wanted],
                || accessor.on(&fmu, &[variable.value_reference]),
            );
        }
    }

    // One bad value reference spoils the whole call, the good ones included.
    tally.refused(&fmu, "fmi2SetReal", "[delta, 1000]", &["1000"], || {
        fmu.set_reals(&[vr("delta"), 1000], &[0.4, 1.0])
    });
    tally.refused(&fmu, "fmi2SetInteger", "[gear, delta]", &["delta"], || {
        fmu.set_integers(&[vr("gear"), vr("delta")], &[5, 0])
    });
    assert_eq!(everything(&fmu), before, "nothing was set");
    steps_on(&fmu);
    let variables = model().variables.len();
    let (reals, integers) = (reals().len(), integers().len());
    assert_eq!((variables, reals, integers), (66, 64, 2));
    // Unknown ones for all eight functions; Reals to the two Integer functions,
    // Integers to the two Real functions, everything to the four others.
    let expected = 8 * unknown.len() + 2 * reals + 2 * integers + 4 * variables + 2;
    tally.finish(expected);
    assert_eq!(expected, 486);
}

/// "n" before a type name that starts with a vowel: "an Integer".
fn article(kind: &str) -> &'static str {
    if kind.starts_with(['A', 'E', 'I', 'O', 'U']) {
        "n"
    } else {
        ""
    }
}

#[test]
fn computed_outputs_cannot_be_set_at_all() {
    let mut tally = Tally::new("outputs set");
    let fmu = Instance::initialized("outputs", None, &[]);
    let before = everything(&fmu);
    for output in model()
        .with_causality("output")
        .filter(|v| v.start.is_none())
    {
        let computed = format!(
            "{} (value reference {}) is an output computed by the model; it cannot be set",
            output.name, output.value_reference
        );
        tally.refused(&fmu, "fmi2SetReal", &output.name, &[&computed], || {
            fmu.set_reals(&[output.value_reference], &[1.0])
        });
    }
    assert_eq!(everything(&fmu), before);
    steps_on(&fmu);
    tally.finish(11);
}

// --- Parameters and start values ------------------------------------------------------------

/// An admissible value other than the start value.
fn another_value(variable: &Variable, factor: f64) -> f64 {
    match variable.kind.as_str() {
        // The other code of tyreModel, the only Integer parameter (AT = 1, Pacejka = 2).
        "Integer" => 3.0 - variable.start.expect("a start value"),
        _ => match variable.start.expect("a start value") {
            0.0 => factor - 1.0,
            start => start * factor,
        },
    }
}

#[test]
fn parameters_and_start_values_are_set_before_initialisation_and_refused_after() {
    let mut tally = Tally::new("fixed after initialisation");
    let fixed: Vec<&Variable> = model()
        .with_causality("parameter")
        .chain(states())
        .collect();
    assert!(
        fixed
            .iter()
            .all(|v| v.causality != "parameter" || v.variability == "fixed")
    );

    let fmu = Instance::new("fixed");
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    // Instantiated: every parameter and start value may be set.
    for variable in &fixed {
        let value = another_value(variable, 1.1);
        assert_eq!(
            fmu.set_by_name(&variable.name, value),
            fmi2OK,
            "{}",
            variable.name
        );
    }
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    // Initialisation mode: they still may, and the first setting was kept.
    for variable in &fixed {
        assert_eq!(
            value_of(&fmu, variable),
            another_value(variable, 1.1),
            "{}",
            variable.name
        );
        let value = another_value(variable, 1.2);
        assert_eq!(
            fmu.set_by_name(&variable.name, value),
            fmi2OK,
            "{}",
            variable.name
        );
        assert_eq!(value_of(&fmu, variable), value, "{}", variable.name);
    }
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    let states_before = fmu.all_reals().1;

    // Step complete, before and after a step: refused, unchanged.
    for stepped in [false, true] {
        if stepped {
            assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
        }
        let before = everything(&fmu);
        for variable in &fixed {
            let start = variable.start.expect("a start value");
            let function = if variable.kind == "Real" {
                "fmi2SetReal"
            } else {
                "fmi2SetInteger"
            };
            let what = if variable.causality == "parameter" {
                "a fixed parameter"
            } else {
                "the initial value of a state"
            };
            let fixed = format!(
                "{} (value reference {}) is {what}; it can be set only before",
                variable.name, variable.value_reference
            );
            tally.refused(
                &fmu,
                function,
                &format!("{} = {start}", variable.name),
                &[&fixed],
                || fmu.set_by_name(&variable.name, start),
            );
        }
        assert_eq!(
            everything(&fmu),
            before,
            "nothing was set (stepped: {stepped})"
        );
    }
    for variable in fixed.iter().filter(|v| v.causality == "parameter") {
        assert_eq!(
            value_of(&fmu, variable),
            another_value(variable, 1.2),
            "{}",
            variable.name
        );
    }
    assert_ne!(fmu.all_reals().1, states_before, "the car moved");
    steps_on(&fmu);
    assert_eq!(fixed.len(), 36 + 6);
    tally.finish(2 * fixed.len());
}

#[test]
fn non_finite_values_are_refused_for_every_real_input_parameter_and_start_value() {
    let mut tally = Tally::new("NaN and Inf");
    let settable: Vec<&Variable> = reals()
        .into_iter()
        .filter(|v| v.causality == "input" || v.causality == "parameter" || v.start.is_some())
        .collect();
    let inputs: Vec<&Variable> = settable
        .iter()
        .copied()
        .filter(|v| v.causality == "input")
        .collect();
    assert_eq!((settable.len(), inputs.len()), (45, 4));

    // Instantiated, where nothing can be read yet: every start value stays.
    let fresh = Instance::new("non-finite, instantiated");
    refuse_all(&mut tally, &fresh, &settable, false);
    assert_eq!(fresh.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(fresh.enter_initialization_mode(), fmi2OK);
    for variable in &settable {
        let start = variable.start.unwrap_or(0.0);
        assert_eq!(fresh.real(&variable.name), start, "{}", variable.name);
    }
    drop(fresh);

    let fmu = initializing("non-finite");
    let good = [
        ("delta", 0.1),
        ("F_B", 100.0),
        ("phi", 0.2),
        ("v_wind", 3.0),
    ];
    for (name, value) in good {
        assert_eq!(fmu.set_by_name(name, value), fmi2OK);
    }
    refuse_all(&mut tally, &fmu, &settable, true);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    refuse_all(&mut tally, &fmu, &inputs, true);

    // A NaN among good values: the call changes nothing at all.
    let before = everything(&fmu);
    tally.refused(
        &fmu,
        "fmi2SetReal",
        "[delta = 0.2, F_B = NaN]",
        &["F_B"],
        || fmu.set_reals(&[vr("delta"), vr("F_B")], &[0.2, f64::NAN]),
    );
    assert_eq!(everything(&fmu), before);
    for (name, value) in good {
        assert_eq!(fmu.real(name), value, "{name}");
    }
    steps_on(&fmu);
    tally.finish(2 * 3 * settable.len() + 3 * inputs.len() + 1);
}

/// Each of `variables` set to NaN, +Inf and -Inf is refused and, if the
/// instance can be `read` in its state, keeps its value.
fn refuse_all(tally: &mut Tally, fmu: &Instance, variables: &[&Variable], read: bool) {
    let value = |variable: &Variable| read.then(|| fmu.real(&variable.name).to_bits());
    for variable in variables {
        for bad in NON_FINITE {
            let before = value(variable);
            let not_finite = format!(
                "{} = {bad} is not a finite number; the value stays",
                variable.name
            );
            tally.refused(
                fmu,
                "fmi2SetReal",
                &format!("{} = {bad}", variable.name),
                &[&not_finite],
                || fmu.set_reals(&[variable.value_reference], &[bad]),
            );
            assert_eq!(value(variable), before, "{} kept its value", variable.name);
        }
    }
}

#[test]
fn out_of_range_inputs_are_clamped_with_one_warning_per_variable_and_episode() {
    let mut tally = Tally::new("clamped inputs");
    let ranged: Vec<&Variable> = model()
        .with_causality("input")
        .filter(|v| v.min.is_some() || v.max.is_some())
        .collect();
    let names: Vec<&str> = ranged.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["delta", "F_B", "phi", "v_wind", "gear"]);

    let fmu = Instance::initialized("clamping", None, &[]);
    for variable in &ranged {
        let (min, max) = (variable.min.expect("a min"), variable.max.expect("a max"));
        let name = variable.name.as_str();
        // The bounds themselves are in range.
        for bound in [min, max] {
            tally.accepted(&fmu, &format!("{name} = {bound}"), || {
                fmu.set_by_name(name, bound)
            });
            assert_eq!(value_of(&fmu, variable), bound, "{name}");
        }
        let cases: Vec<(f64, f64)> = if variable.kind == "Integer" {
            // docs/fmu.md: gear is an Integer input 1..5; no neutral, no sixth gear.
            [0, 6, -1, i32::MIN, i32::MAX]
                .into_iter()
                .map(|gear| (f64::from(gear), f64::from(gear).clamp(min, max)))
                .collect()
        } else {
            [
                min - 1.0,
                max + 1.0,
                -f64::MAX,
                f64::MAX,
                min - 1e-9,
                max + 1e-9,
            ]
            .into_iter()
            .map(|value| (value, value.clamp(min, max)))
            .collect()
        };
        for (i, (value, bound)) in cases.into_iter().enumerate() {
            let what = format!("{name} = {value}");
            tally.clamped(&fmu, &what, name, i == 0, || fmu.set_by_name(name, value));
            if i == 0 {
                let warning = &fmu.log.warnings()[0];
                let clamped =
                    format!("{name} = {value} is outside its range [{min}, {max}]; using {bound}");
                assert!(warning.contains(&clamped), "{warning:?}: {clamped:?}");
            }
            assert_eq!(
                value_of(&fmu, variable),
                bound,
                "{what} is clamped to {bound}"
            );
            if name == "gear" {
                // The clamped gear is the one that drives the engine:
                // w_mot = max(v i_g i_t / R, w_idle) at v = 20 m/s.
                let i_g = fmu.real(&format!("i_g{bound}"));
                let w_mot = (20.0 * i_g * fmu.real("i_t") / fmu.real("R")).max(fmu.real("w_idle"));
                let got = fmu.real("w_mot");
                assert!(
                    (got - w_mot).abs() <= 1e-14 * w_mot,
                    "{what}: w_mot = {got}, not {w_mot}"
                );
            }
        }
    }
    // The clamped value is what the model uses: delta_w = i_L*delta.
    tally.clamped(&fmu, "delta = 0.9 again", "delta", false, || {
        fmu.set_by_name("delta", 0.9)
    });
    assert_eq!(fmu.real("delta_w"), fmu.real("i_L") * 0.5);
    // At the start (beta = w_z = 0) the front slip angle is the steering angle.
    assert_eq!(fmu.real("alpha_f"), 0.5);
    // Within one episode, no variable warns again, not even after a step.
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    for variable in &ranged {
        let name = variable.name.as_str();
        let above = variable.max.expect("a max") + 1.0;
        tally.clamped(
            &fmu,
            &format!("{name} = {above} after a step"),
            name,
            false,
            || fmu.set_by_name(name, above),
        );
    }
    steps_on(&fmu);

    // fmi2Reset starts a new episode: every variable warns once more.
    assert_eq!(fmu.reset(), fmi2OK);
    fmu.log.clear();
    let status = fmu.set_reals(&[vr("delta"), vr("F_B"), vr("phi")], &[0.1, 20000.0, -1.0]);
    tally.tried();
    assert_eq!(status, fmi2Warning, "after fmi2Reset");
    let warnings = fmu.log.warnings();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(
        warnings[0].contains("F_B") && warnings[1].contains("phi"),
        "{warnings:?}"
    );
    tally.clamped(&fmu, "gear = 9 after fmi2Reset", "gear", true, || {
        fmu.set_by_name("gear", 9.0)
    });
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(
        [
            fmu.real("delta"),
            fmu.real("F_B"),
            fmu.real("phi"),
            value_of(&fmu, model().variable("gear"))
        ],
        [0.1, 15000.0, 0.0, 5.0]
    );
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    steps_on(&fmu);
    // Per real input: 2 bounds, 6 clamped; gear: 2 bounds, 5 clamped; then
    // delta once more, the 5 after a step, and 2 after the reset.
    tally.finish(4 * 8 + 7 + 1 + 5 + 2);
}

#[test]
fn out_of_range_parameters_and_unknown_tyre_model_codes_are_refused() {
    let mut tally = Tally::new("parameter ranges");
    let fmu = initializing("parameter ranges");
    let ranged: Vec<&Variable> = model()
        .with_causality("parameter")
        .filter(|v| v.kind == "Real" && (v.min.is_some() || v.max.is_some()))
        .collect();
    assert_eq!(ranged.len(), 31);
    for variable in &ranged {
        let name = variable.name.as_str();
        let start = fmu.real(name);
        let mut outside = Vec::new();
        if let Some(min) = variable.min {
            outside.extend([min - 1.0, min - 1e-9 * min.abs().max(1.0), -f64::MAX]);
            // On the bound is in range.
            tally.accepted(&fmu, &format!("{name} = {min}"), || {
                fmu.set_by_name(name, min)
            });
            assert_eq!(fmu.set_by_name(name, start), fmi2OK);
        }
        if let Some(max) = variable.max {
            outside.extend([max + 1.0, f64::MAX]);
        }
        for value in outside {
            let refused = format!("{name} = {value} is outside its range");
            let stays = format!("; the value stays {start}");
            tally.refused(
                &fmu,
                "fmi2SetReal",
                &format!("{name} = {value}"),
                &[&refused, &stays],
                || fmu.set_by_name(name, value),
            );
            assert_eq!(fmu.real(name), start, "{name} kept its value");
        }
    }
    // The mass, explicitly: docs/fmu.md requires masses > 0.
    for m in [0.0, -1239.0] {
        let refused = format!("m = {m} is outside its range [1, inf); the value stays 1239");
        tally.refused(
            &fmu,
            "fmi2SetReal",
            &format!("m = {m}"),
            &[&refused],
            || fmu.set_by_name("m", m),
        );
    }
    assert_eq!(fmu.real("m"), 1239.0);
    // A start value below its minimum: the speed is v >= 0.
    let refused = "v = -1 is outside its range [0, inf); the value stays 20";
    tally.refused(&fmu, "fmi2SetReal", "v = -1", &[refused], || {
        fmu.set_by_name("v", -1.0)
    });
    assert_eq!(fmu.real("v"), 20.0);

    // The tyre model's codes are AT = 1 and Pacejka = 2; the message names the range.
    let tyre = model().variable("tyreModel");
    for code in [0, 3, -1, i32::MIN, i32::MAX] {
        let text = code.to_string();
        tally.refused(
            &fmu,
            "fmi2SetInteger",
            &format!("tyreModel = {code}"),
            &["tyreModel", &text, "[1, 2]", "the value stays 2"],
            || fmu.set_integers(&[tyre.value_reference], &[code]),
        );
        assert_eq!(value_of(&fmu, tyre), 2.0, "tyreModel stays Pacejka");
    }
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    steps_on(&fmu);
    tally.finish(31 * 4 + 2 + 1 + 5);
}

// --- Stepping ---------------------------------------------------------------------------------

#[test]
fn bad_step_sizes_and_communication_points_are_refused_and_leave_the_instance_where_it_was() {
    let mut tally = Tally::new("fmi2DoStep arguments");
    let fmu = Instance::initialized("do step", None, &[("delta", 0.05), ("phi", 0.5)]);
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    let t = time(&fmu);
    let before = everything(&fmu);
    for h in [
        -0.1,
        0.0,
        -0.0,
        -f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        let refused = format!("communicationStepSize = {h} must be a positive finite number");
        tally.refused(&fmu, "fmi2DoStep", &format!("h = {h}"), &[&refused], || {
            fmu.do_step(t, h)
        });
        assert_eq!(
            (time(&fmu), everything(&fmu)),
            (t, before.clone()),
            "h = {h}"
        );
    }
    // Clearly not the FMU's time: non-finite, in the future, in the past, a
    // tenth of the step away, the start.
    for point in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        t + 0.5,
        t - 0.05,
        t + 1e-3,
        0.0,
    ] {
        let refused = format!("currentCommunicationPoint = {point} is not the FMU's time {t}");
        tally.refused(
            &fmu,
            "fmi2DoStep",
            &format!("t = {point}"),
            &[&refused],
            || fmu.do_step(point, 0.01),
        );
        assert_eq!(
            (time(&fmu), everything(&fmu)),
            (t, before.clone()),
            "t = {point}"
        );
    }
    steps_on(&fmu);

    // Communication points off by accumulated round-off are the FMU's time
    // (docs/fmu.md): ten steps of 0.1 added up are 0.9999999999999999, not 1.
    let tenths = (0..10).fold(0.0, |t: f64, _| t + 0.1);
    assert_ne!(tenths, 1.0);
    let exact = Instance::initialized("exact importer", None, &[]);
    assert_eq!(exact.do_step(0.0, 1.0), fmi2OK);
    tally.accepted(
        &exact,
        "t = 0.1 added up ten times after a step to 1",
        || exact.do_step(tenths, 0.1),
    );
    let summing = Instance::initialized("summing importer", None, &[]);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(summing.do_step(t, 0.1), fmi2OK);
        t += 0.1;
    }
    tally.accepted(&summing, "t = 1 after ten steps of 0.1 added up", || {
        summing.do_step(1.0, 0.1)
    });
    assert!((time(&summing) - 1.1).abs() < 1e-12 && (time(&exact) - 1.1).abs() < 1e-12);

    // Three steps of 0.1 end at 0.30000000000000004, whatever the FMU's own
    // sum; the points a neighbouring ulp or two away are the same point.
    for point in [0.3, 0.30000000000000004, 0.3 + 1e-16, 0.3 - 1e-16] {
        let other = Instance::initialized("three tenths", None, &[]);
        for k in 0..3 {
            assert_eq!(other.do_step(f64::from(k) * 0.1, 0.1), fmi2OK);
        }
        tally.accepted(
            &other,
            &format!("t = {point:e} after three steps of 0.1"),
            || other.do_step(point, 0.1),
        );
    }
    // A whole run whose communication points are added up ends at the stop time.
    t += 0.1;
    for _ in 0..89 {
        assert_eq!(summing.do_step(t, 0.1), fmi2OK);
        t += 0.1;
    }
    assert!((time(&summing) - 10.0).abs() < 1e-13, "{}", time(&summing));
    tally.finish(7 + 7 + 2 + 4);
}

// --- Calls in a state that forbids them -----------------------------------------------------

/// `state_machine.rs` calls every function in every reachable state and asks
/// that the refusal names the function or the state; here the whole message
/// of the commonest mistakes, and a terminated instance whose final values stay
/// readable.
#[test]
fn a_call_in_a_state_that_forbids_it_names_the_function_and_the_state() {
    let mut tally = Tally::new("forbidden states");
    let fresh = Instance::new("instantiated");
    tally.refused(
        &fresh,
        "fmi2DoStep",
        "before initialisation",
        &["fmi2DoStep must not be called in the state instantiated"],
        || fresh.do_step(0.0, 0.1),
    );
    runs(&fresh);

    let fmu = Instance::initialized("terminated", None, &[]);
    for k in 0..10 {
        assert_eq!(fmu.do_step(f64::from(k) * 0.01, 0.01), fmi2OK);
    }
    let t = time(&fmu);
    let before = everything(&fmu);
    assert_eq!(fmu.terminate(), fmi2OK);
    assert_eq!(everything(&fmu), before, "the final values are readable");
    tally.refused(
        &fmu,
        "fmi2DoStep",
        "after fmi2Terminate",
        &["fmi2DoStep must not be called in the state terminated"],
        || fmu.do_step(t, 0.01),
    );
    tally.refused(
        &fmu,
        "fmi2SetReal",
        "delta after fmi2Terminate",
        &["fmi2SetReal must not be called in the state terminated"],
        || fmu.set_by_name("delta", 0.1),
    );
    assert_eq!(everything(&fmu), before, "nothing was set");
    assert_eq!(fmu.reset(), fmi2OK);
    runs(&fmu);
    tally.finish(3);
}

// --- fmi2Instantiate --------------------------------------------------------------------------

/// `fmi2Instantiate` with every argument as given (`None` is null).
fn instantiate(
    name: Option<&CStr>,
    fmu_type: c_int,
    guid: Option<&CStr>,
    resources: Option<&CStr>,
    functions: Option<&fmi2CallbackFunctions>,
) -> fmi2Component {
    let text = |s: Option<&CStr>| s.map_or(null(), CStr::as_ptr);
    // SAFETY: each pointer is null or valid for the call.
    unsafe {
        (api().fmi2Instantiate)(
            text(name),
            fmu_type,
            text(guid),
            text(resources),
            functions.map_or(null(), std::ptr::from_ref),
            fmi2False,
            fmi2True,
        )
    }
}

fn guid() -> std::ffi::CString {
    std::ffi::CString::new(model().guid.as_str()).expect("no NUL")
}

#[test]
fn instantiate_refuses_arguments_that_describe_no_instance_of_this_fmu() {
    let mut tally = Tally::new("fmi2Instantiate refusals");
    let ours = guid();
    let ours = Some(ours.as_c_str());
    let other_guid = c"{00000000-0000-0000-0000-000000000000}";
    // A wrong GUID's message gives both, the one passed and this FMU's.
    let own = model().guid.as_str();
    // What is refused, the instance name, fmuType, fmuGUID, what the message mentions.
    type Case<'a> = (
        &'a str,
        Option<&'a CStr>,
        c_int,
        Option<&'a CStr>,
        &'a [&'a str],
    );
    let cases: [Case; 9] = [
        (
            "a wrong GUID",
            Some(c"name"),
            fmi2CoSimulation,
            Some(other_guid),
            &["GUID", "{00000000-0000", own],
        ),
        (
            "an empty GUID",
            Some(c"name"),
            fmi2CoSimulation,
            Some(c""),
            &["GUID"],
        ),
        (
            "a null GUID",
            Some(c"name"),
            fmi2CoSimulation,
            None,
            &["fmuGUID", "null"],
        ),
        (
            "a null instance name",
            None,
            fmi2CoSimulation,
            ours,
            &["instanceName", "null"],
        ),
        (
            "an empty instance name",
            Some(c""),
            fmi2CoSimulation,
            ours,
            &["instanceName"],
        ),
        (
            "fmuType = 2",
            Some(c"name"),
            2,
            ours,
            &["fmuType", "2", "fmi2ModelExchange", "fmi2CoSimulation"],
        ),
        (
            "fmuType = -1",
            Some(c"name"),
            -1,
            ours,
            &["fmuType", "-1", "fmi2ModelExchange", "fmi2CoSimulation"],
        ),
        (
            "fmuType = i32::MAX",
            Some(c"name"),
            c_int::MAX,
            ours,
            &["fmuType", "2147483647"],
        ),
        (
            "a wrong GUID for Model Exchange",
            Some(c"name"),
            fmi2ModelExchange,
            Some(other_guid),
            &["GUID", "{00000000-0000", own],
        ),
    ];
    for (what, name, fmu_type, guid, mentions) in cases {
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let c = instantiate(name, fmu_type, guid, Some(c"file:///tmp"), Some(&functions));
        tally.tried();
        assert!(c.is_null(), "{what}: no instance");
        let message = only_message(&log, fmi2Error, what);
        assert_eq!(message.category, "logStatusError", "{what}");
        for mention in std::iter::once(&"fmi2Instantiate").chain(mentions) {
            assert!(
                message.text.contains(mention),
                "{what}: {:?} should mention {mention:?}",
                message.text
            );
        }
    }
    // No callbacks at all: nobody to tell, but no instance either.
    let c = instantiate(Some(c"name"), fmi2CoSimulation, ours, None, None);
    tally.tried();
    assert!(c.is_null(), "a null functions pointer: no instance");
    tally.finish(cases.len() + 1);
}

/// An [`Instance`] of a component made by [`instantiate`], freed on drop.
fn adopt(c: fmi2Component, log: Box<Log>, what: &str) -> Instance {
    assert!(
        !c.is_null(),
        "{what}: fmi2Instantiate returned null, log {:?}",
        log.messages()
    );
    Instance {
        fmu: crate::raw::packaged(),
        api: api(),
        c,
        log,
    }
}

/// Initialises with the default experiment and steps 0.1 s from the default start.
fn runs(fmu: &Instance) {
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    runs_from_setup(fmu);
}

/// Initialises as set up and steps 0.1 s from the default start.
fn runs_from_setup(fmu: &Instance) {
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    let x = fmu.real("x");
    assert!(x > 1.9 && x < 2.0, "20 m/s for 0.1 s: x = {x}");
}

#[test]
fn instantiate_without_a_logger_or_with_any_resource_location_gives_a_working_instance() {
    let mut tally = Tally::new("odd fmi2Instantiate arguments");
    let guid = guid();
    let guid = Some(guid.as_c_str());
    // No callbacks at all (and logging on): the FMU works silently, bad
    // calls included.
    let log = Box::new(Log::default());
    let silent = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let fmu = adopt(
        instantiate(Some(c"silent"), fmi2CoSimulation, guid, None, Some(&silent)),
        log,
        "a null logger",
    );
    tally.tried();
    runs(&fmu);
    assert_eq!(fmu.set_by_name("delta", f64::NAN), fmi2Error);
    assert_eq!(fmu.set_by_name("delta", 2.0), fmi2Warning);
    assert_eq!(fmu.do_step(5.0, 0.1), fmi2Error);
    assert_eq!(fmu.do_step(0.1, 0.1), fmi2OK);
    assert_eq!(
        fmu.log.messages(),
        Vec::<Message>::new(),
        "no logger was called"
    );
    drop(fmu);

    // This FMU has no resources (docs/fmu.md lists none in the archive), so it
    // must not depend on where they would be.
    let locations: [Option<&CStr>; 5] = [
        None,
        Some(c""),
        Some(c"file:///nonexistent"),
        Some(c"not a URI: %s%n\\?*"),
        Some(c"http://example.com/resources"),
    ];
    for location in locations {
        let what = format!("fmuResourceLocation = {location:?}");
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let fmu = adopt(
            instantiate(
                Some(c"resources"),
                fmi2CoSimulation,
                guid,
                location,
                Some(&functions),
            ),
            log,
            &what,
        );
        tally.tried();
        runs(&fmu);
        assert_eq!(complaints(&fmu.log), Vec::<Message>::new(), "{what}");
    }
    tally.finish(1 + locations.len());
}

// --- fmi2SetDebugLogging and fmi2SetupExperiment ---------------------------------------------

#[test]
fn set_debug_logging_refuses_unknown_categories_and_null_pointers_and_keeps_its_settings() {
    let mut tally = Tally::new("fmi2SetDebugLogging");
    let fmu = Instance::initialized("debug logging", None, &[]);
    let function = "fmi2SetDebugLogging";
    for (on, categories, unknown) in [
        (true, &["logNonsense"][..], "logNonsense"),
        (true, &[""][..], ""),
        (true, &["logall"][..], "logall"),
        (true, &["logEvents", "logBogus"][..], "logBogus"),
        (false, &["logBogus"][..], "logBogus"),
    ] {
        let mention = format!("unknown log category \"{unknown}\"");
        tally.refused(
            &fmu,
            function,
            &format!("{categories:?}"),
            &[&mention],
            || fmu.set_debug_logging(on, categories),
        );
    }
    let events = c"logEvents".as_ptr();
    let with_null: [fmi2String; 2] = [events, null()];
    for (what, n, array) in [
        ("nCategories = 2, categories = NULL", 2, null()),
        ("categories = [\"logEvents\", NULL]", 2, with_null.as_ptr()),
        ("categories = [NULL]", 1, with_null[1..].as_ptr()),
    ] {
        tally.refused(&fmu, function, what, &["null"], || {
            // SAFETY: a live instance; `array` is null or holds `n` pointers.
            unsafe { (fmu.api.fmi2SetDebugLogging)(fmu.c, fmi2True, n, array) }
        });
    }
    // All categories are still logged: a step reports under logAll.
    fmu.log.clear();
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    let logged = fmu.log.messages();
    assert!(logged.iter().any(|m| m.category == "logAll"), "{logged:?}");
    // A known category alone is accepted.
    tally.accepted(&fmu, "[\"logEvents\"]", || {
        fmu.set_debug_logging(true, &["logEvents"])
    });
    tally.finish(5 + 3 + 1);
}

#[test]
fn setup_experiment_refuses_impossible_experiments_and_keeps_the_last_good_one() {
    let mut tally = Tally::new("fmi2SetupExperiment");
    let fmu = Instance::new("setup");
    let function = "fmi2SetupExperiment";
    // Undefined tolerance and stop time: their values mean nothing.
    tally.accepted(&fmu, "undefined NaN tolerance and stop time", || {
        // SAFETY: a live instance.
        unsafe {
            (fmu.api.fmi2SetupExperiment)(fmu.c, fmi2False, f64::NAN, 0.0, fmi2False, f64::NAN)
        }
    });
    assert_eq!(fmu.setup_experiment(Some(1e-6), 2.0, Some(3.0)), fmi2OK);
    let cases: [(Option<f64>, f64, Option<f64>, &str); 12] = [
        (Some(f64::NAN), 0.0, None, "tolerance"),
        (Some(-1e-6), 0.0, None, "tolerance"),
        (Some(0.0), 0.0, None, "tolerance"),
        (Some(f64::INFINITY), 0.0, None, "tolerance"),
        (Some(f64::NEG_INFINITY), 0.0, None, "tolerance"),
        (None, f64::NAN, None, "startTime"),
        (None, f64::INFINITY, None, "startTime"),
        (None, f64::NEG_INFINITY, None, "startTime"),
        (None, 5.0, Some(1.0), "stopTime"),
        (None, 0.0, Some(-1.0), "stopTime"),
        (None, 0.0, Some(f64::NAN), "stopTime"),
        (None, 0.0, Some(f64::INFINITY), "stopTime"),
    ];
    for (tolerance, start, stop, mention) in cases {
        let what = format!("tolerance {tolerance:?}, startTime {start}, stopTime {stop:?}");
        tally.refused(&fmu, function, &what, &[mention], || {
            fmu.setup_experiment(tolerance, start, stop)
        });
    }
    // A tolerance finer than double precision can meet is raised to what it can, with a warning.
    let fine = Instance::new("fine tolerance");
    fine.log.clear();
    assert_eq!(fine.setup_experiment(Some(1e-20), 0.0, None), fmi2Warning);
    tally.tried();
    let warning = only_message(&fine.log, fmi2Warning, "tolerance = 1e-20");
    assert!(warning.text.contains("tolerance"), "{warning:?}");
    runs_from_setup(&fine);
    // The good experiment stands: start at 2, stop at 3.
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    assert_eq!(time(&fmu), 2.0);
    assert_eq!(fmu.do_step(2.0, 1.0), fmi2OK);
    let before = everything(&fmu);
    tally.refused(
        &fmu,
        "fmi2DoStep",
        "a step past stopTime",
        &["after the stopTime 3"],
        || fmu.do_step(3.0, 0.5),
    );
    assert_eq!((time(&fmu), everything(&fmu)), (3.0, before));
    tally.finish(1 + cases.len() + 1 + 1);
}

// --- FMU states -------------------------------------------------------------------------------

/// Deterministic bytes that look like nothing the FMU wrote (xorshift64).
fn noise(len: usize) -> Vec<u8> {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..len)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x.to_le_bytes()[0]
        })
        .collect()
}

#[test]
fn fmu_state_functions_refuse_null_foreign_freed_and_wrongly_sized_states() {
    let mut tally = Tally::new("FMU states");
    let a = Instance::initialized("a", None, &[("delta", 0.05)]);
    let b = Instance::initialized("b", None, &[("delta", -0.05), ("phi", 0.4)]);
    assert_eq!(a.do_step(0.0, 0.2), fmi2OK);
    assert_eq!(b.do_step(0.0, 0.3), fmi2OK);
    let (status, saved_a) = a.get_state();
    assert_eq!(status, fmi2OK);
    let (status, saved_b) = b.get_state();
    assert_eq!(status, fmi2OK);
    let (values_a, values_b) = (everything(&a), everything(&b));
    let (status, bytes) = a.serialize(saved_a);
    assert_eq!(status, fmi2OK);
    let n = bytes.len();
    let size = n.to_string();
    let api = a.api;
    let c = a.c;
    let mut buffer = vec![0 as c_char; n + 1];
    let out = buffer.as_mut_ptr();
    let input = bytes.as_ptr().cast::<c_char>();

    // The six functions, their pointers as given.
    let get = |target: *mut fmi2FMUstate| {
        // SAFETY: a live instance; `target` is null or points to a handle.
        unsafe { (api.fmi2GetFMUstate)(c, target) }
    };
    let set = |state: fmi2FMUstate| {
        // SAFETY: a live instance; the FMU looks the handle up before use.
        unsafe { (api.fmi2SetFMUstate)(c, state) }
    };
    let free = |target: *mut fmi2FMUstate| {
        // SAFETY: a live instance; `target` is null or points to a handle.
        unsafe { (api.fmi2FreeFMUstate)(c, target) }
    };
    let size_of = |state: fmi2FMUstate, size: *mut usize| {
        // SAFETY: a live instance; `size` is null or writable.
        unsafe { (api.fmi2SerializedFMUstateSize)(c, state, size) }
    };
    let serialize = |state: fmi2FMUstate, out: *mut c_char, size: usize| {
        // SAFETY: a live instance; `out` is null or holds n + 1 >= `size` bytes.
        unsafe { (api.fmi2SerializeFMUstate)(c, state, out, size) }
    };
    let deserialize = |bytes: *const c_char, size: usize, target: *mut fmi2FMUstate| {
        // SAFETY: a live instance; `bytes` is null or holds `size` bytes;
        // `target` is null or points to a handle.
        unsafe { (api.fmi2DeSerializeFMUstate)(c, bytes, size, target) }
    };
    let mut size_out = 0usize;
    let mut new_state: fmi2FMUstate = null_mut();
    let (size_out, new_state) = (&raw mut size_out, &raw mut new_state);

    // Null pointers.
    let nulls: [(&str, &str, &dyn Fn() -> fmi2Status); 9] = [
        ("fmi2GetFMUstate", "FMUstate = NULL", &|| get(null_mut())),
        ("fmi2SetFMUstate", "FMUstate = NULL", &|| set(null_mut())),
        ("fmi2FreeFMUstate", "FMUstate = NULL", &|| free(null_mut())),
        ("fmi2SerializedFMUstateSize", "FMUstate = NULL", &|| {
            size_of(null_mut(), size_out)
        }),
        ("fmi2SerializedFMUstateSize", "size = NULL", &|| {
            size_of(saved_a, null_mut())
        }),
        ("fmi2SerializeFMUstate", "FMUstate = NULL", &|| {
            serialize(null_mut(), out, n)
        }),
        ("fmi2SerializeFMUstate", "serializedState = NULL", &|| {
            serialize(saved_a, null_mut(), n)
        }),
        ("fmi2DeSerializeFMUstate", "serializedState = NULL", &|| {
            deserialize(null(), n, new_state)
        }),
        ("fmi2DeSerializeFMUstate", "FMUstate = NULL", &|| {
            deserialize(input, n, null_mut())
        }),
    ];
    for (function, what, call) in nulls {
        tally.refused(&a, function, what, &["null"], call);
    }
    // The standard: a null state to free is ignored.
    let mut none: fmi2FMUstate = null_mut();
    tally.accepted(&a, "fmi2FreeFMUstate(&NULL)", || free(&mut none));

    // Wrong sizes: the message gives the right one.
    let longer: Vec<c_char> = bytes.iter().map(|&b| b as c_char).chain([0]).collect();
    for wrong in [n - 1, n + 1, 0] {
        let what = format!("size = {wrong}");
        tally.refused(&a, "fmi2SerializeFMUstate", &what, &[&size], || {
            serialize(saved_a, out, wrong)
        });
        tally.refused(&a, "fmi2DeSerializeFMUstate", &what, &[&size], || {
            deserialize(longer.as_ptr(), wrong, &mut null_mut())
        });
    }
    // Bytes of the right size that are no state of this FMU.
    let mut flipped = bytes.clone();
    flipped[n / 2] ^= 0x10;
    tally.refused(
        &a,
        "fmi2DeSerializeFMUstate",
        "a flipped bit",
        &["the bytes are corrupted"],
        || deserialize(flipped.as_ptr().cast(), n, &mut null_mut()),
    );
    for (what, garbage) in [("zeros", vec![0u8; n]), ("noise", noise(n))] {
        tally.refused(&a, "fmi2DeSerializeFMUstate", what, &[], || {
            deserialize(garbage.as_ptr().cast(), n, &mut null_mut())
        });
    }
    // Bytes of another size, given with their own size.
    let text = b"SingleTrack state, honest".to_vec();
    for (what, garbage) in [
        ("the first half", bytes[..n / 2].to_vec()),
        ("a text", text),
    ] {
        tally.refused(&a, "fmi2DeSerializeFMUstate", what, &[], || {
            deserialize(garbage.as_ptr().cast(), garbage.len(), &mut null_mut())
        });
    }

    // A state of another instance: move it by serializing, not by handle.
    let mut foreign = saved_b;
    tally.refused(
        &a,
        "fmi2SetFMUstate",
        "b's state",
        &["serialize it"],
        || set(foreign),
    );
    tally.refused(&a, "fmi2GetFMUstate", "into b's state", &["state"], || {
        get(&mut foreign)
    });
    tally.refused(&a, "fmi2FreeFMUstate", "b's state", &["state"], || {
        free(&mut foreign)
    });
    assert_eq!(foreign, saved_b, "the importer's handle is untouched");
    tally.refused(
        &a,
        "fmi2SerializedFMUstateSize",
        "b's state",
        &["state"],
        || size_of(foreign, &mut 0),
    );
    tally.refused(&a, "fmi2SerializeFMUstate", "b's state", &["state"], || {
        serialize(foreign, out, n)
    });

    // A freed state (no state is made in between, so its address is not reused).
    let (status, mut freed) = a.get_state();
    assert_eq!(status, fmi2OK);
    let stale = freed;
    assert_eq!(a.free_state(&mut freed), fmi2OK);
    assert!(freed.is_null(), "fmi2FreeFMUstate sets the handle to null");
    let mut copy = stale;
    tally.refused(&a, "fmi2SetFMUstate", "a freed state", &["state"], || {
        set(stale)
    });
    tally.refused(&a, "fmi2FreeFMUstate", "a freed state", &["state"], || {
        free(&mut copy)
    });
    tally.refused(
        &a,
        "fmi2GetFMUstate",
        "into a freed state",
        &["state"],
        || get(&mut copy),
    );
    tally.refused(
        &a,
        "fmi2SerializedFMUstateSize",
        "a freed state",
        &["state"],
        || size_of(stale, &mut 0),
    );
    tally.refused(
        &a,
        "fmi2SerializeFMUstate",
        "a freed state",
        &["state"],
        || serialize(stale, out, n),
    );
    assert_eq!(copy, stale, "the importer's handle is untouched");

    // A pointer to something that is no FMU state at all: compared, never read.
    let mut bogus = 12345_u64;
    let bogus: fmi2FMUstate = std::ptr::from_mut(&mut bogus).cast();
    tally.refused(&a, "fmi2SetFMUstate", "a bogus pointer", &["state"], || {
        set(bogus)
    });

    // Both instances and their states are unharmed.
    assert_eq!(a.do_step(0.2, 0.1), fmi2OK);
    assert_eq!(b.do_step(0.3, 0.1), fmi2OK);
    assert_eq!(a.set_state(saved_a), fmi2OK);
    assert_eq!(b.set_state(saved_b), fmi2OK);
    assert_eq!((everything(&a), everything(&b)), (values_a, values_b));
    assert_eq!(a.serialize(saved_a), (fmi2OK, bytes));
    steps_on(&a);
    steps_on(&b);
    tally.finish(9 + 1 + 3 + 3 + 1 + 2 + 2 + 5 + 5 + 1);
}

#[test]
fn status_queries_with_a_null_value_pointer_are_errors() {
    let mut tally = Tally::new("status queries");
    let fmu = Instance::initialized("status", None, &[]);
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    tally.refused(&fmu, "fmi2GetRealStatus", "value = NULL", &["null"], || {
        // SAFETY: a live instance; the FMU checks the null pointer.
        unsafe { (fmu.api.fmi2GetRealStatus)(fmu.c, fmi2LastSuccessfulTime, null_mut()) }
    });
    tally.refused(
        &fmu,
        "fmi2GetBooleanStatus",
        "value = NULL",
        &["null"],
        || {
            // SAFETY: a live instance; the FMU checks the null pointer.
            unsafe { (fmu.api.fmi2GetBooleanStatus)(fmu.c, fmi2Terminated, null_mut()) }
        },
    );
    assert_eq!(time(&fmu), 0.1);
    steps_on(&fmu);
    tally.finish(2);
}

// --- Model Exchange --------------------------------------------------------------------------

#[test]
fn instantiate_for_model_exchange_gives_a_working_instance_of_that_interface() {
    let guid = guid();
    let log = Box::new(Log::default());
    let functions = callbacks(&log);
    let fmu = adopt(
        instantiate(
            Some(c"exchange"),
            fmi2ModelExchange,
            Some(guid.as_c_str()),
            Some(c"file:///tmp"),
            Some(&functions),
        ),
        log,
        "fmi2ModelExchange",
    );
    assert_eq!(complaints(&fmu.log), Vec::<Message>::new());
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    let (status, info) = fmu.new_discrete_states();
    assert_eq!((status, info.newDiscreteStatesNeeded), (fmi2OK, fmi2False));
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    let (status, dx) = fmu.get_derivatives(nx());
    assert_eq!(status, fmi2OK);
    assert_eq!(
        dx[0], 20.0,
        "dx/dt = v cos(psi - beta) = 20 m/s at the start"
    );
    // A Co-Simulation function on it is refused, and says why.
    fmu.log.clear();
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2Error);
    let message = only_message(&fmu.log, fmi2Error, "fmi2DoStep on Model Exchange");
    assert!(
        message
            .text
            .contains("fmi2DoStep is a Co-Simulation function"),
        "{message:?}"
    );
}

/// A Model Exchange instance in continuous-time mode at t = 0, its event
/// iteration done, all categories logged.
fn continuous_time(name: &str) -> Instance {
    let fmu = Instance::initialized_model_exchange(name, None, &[("delta", 0.05)]);
    let (status, info) = fmu.new_discrete_states();
    assert_eq!((status, info.newDiscreteStatesNeeded), (fmi2OK, fmi2False));
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    fmu
}

/// The continuous states as bits.
fn continuous_states(fmu: &Instance) -> Vec<u64> {
    let (status, x) = fmu.get_continuous_states(nx());
    assert_eq!(status, fmi2OK, "fmi2GetContinuousStates");
    x.into_iter().map(f64::to_bits).collect()
}

/// The Model Exchange instance, integrated one explicit Euler step of 1 ms
/// from `t`, is unharmed: every call succeeds and the states stay finite.
fn integrates_on(fmu: &Instance, t: f64) {
    fmu.log.clear();
    let (status, dx) = fmu.get_derivatives(nx());
    assert_eq!(status, fmi2OK, "fmi2GetDerivatives after the bad inputs");
    let (status, mut x) = fmu.get_continuous_states(nx());
    assert_eq!(status, fmi2OK);
    for (x, dx) in x.iter_mut().zip(&dx) {
        *x += 1e-3 * dx;
    }
    assert_eq!(fmu.set_time(t + 1e-3), fmi2OK);
    assert_eq!(fmu.set_continuous_states(&x), fmi2OK);
    let (status, enter_event_mode, terminate) = fmu.completed_integrator_step();
    assert_eq!(
        (status, enter_event_mode, terminate),
        (fmi2OK, fmi2False, fmi2False)
    );
    assert!(x.iter().all(|x| x.is_finite()), "{x:?}");
    assert_eq!(complaints(&fmu.log), Vec::<Message>::new());
}

#[test]
fn model_exchange_arrays_of_the_wrong_length_null_or_non_finite_are_errors_and_change_nothing() {
    let mut tally = Tally::new("Model Exchange arrays");
    let fmu = continuous_time("ME arrays");
    let (api, c) = (fmu.api, fmu.c);
    let n = nx();
    assert_eq!(n, 6, "x, y, v, beta, psi, w_z");
    let before = continuous_states(&fmu);
    let (status, good) = fmu.get_continuous_states(n);
    assert_eq!(status, fmi2OK);

    // Wrong lengths: one fewer, one more, none.
    for wrong in [n - 1, n + 1, 0] {
        let what = format!("nx = {wrong}");
        let mentions = ["nx", "6"];
        let mut x = good.clone();
        x.resize(wrong, 1.0);
        tally.refused(&fmu, "fmi2SetContinuousStates", &what, &mentions, || {
            fmu.set_continuous_states(&x)
        });
        tally.refused(&fmu, "fmi2GetContinuousStates", &what, &mentions, || {
            fmu.get_continuous_states(wrong).0
        });
        tally.refused(&fmu, "fmi2GetDerivatives", &what, &mentions, || {
            fmu.get_derivatives(wrong).0
        });
        tally.refused(
            &fmu,
            "fmi2GetNominalsOfContinuousStates",
            &what,
            &mentions,
            || fmu.get_nominals_of_continuous_states(wrong).0,
        );
    }
    for wrong in [0, ni() - 1, ni() + 1] {
        tally.refused(
            &fmu,
            "fmi2GetEventIndicators",
            &format!("ni = {wrong}"),
            &["ni", "numberOfEventIndicators"],
            || fmu.get_event_indicators(wrong).0,
        );
    }

    // Null arrays with elements announced.
    fmu.log.clear();
    // SAFETY: a live instance; the FMU checks each null pointer before use.
    let null_arrays = unsafe {
        [
            (
                "fmi2SetContinuousStates",
                (api.fmi2SetContinuousStates)(c, null(), n),
            ),
            (
                "fmi2GetContinuousStates",
                (api.fmi2GetContinuousStates)(c, null_mut(), n),
            ),
            (
                "fmi2GetDerivatives",
                (api.fmi2GetDerivatives)(c, null_mut(), n),
            ),
            (
                "fmi2GetNominalsOfContinuousStates",
                (api.fmi2GetNominalsOfContinuousStates)(c, null_mut(), n),
            ),
            (
                "fmi2GetEventIndicators",
                (api.fmi2GetEventIndicators)(c, null_mut(), 1),
            ),
        ]
    };
    for (function, status) in null_arrays {
        tally.tried();
        assert_eq!(status, fmi2Error, "{function} with a null array");
    }
    let errors = fmu.log.errors();
    assert_eq!(errors.len(), null_arrays.len(), "{errors:?}");
    for ((function, _), error) in null_arrays.iter().zip(&errors) {
        assert!(
            error.contains(function) && error.contains("null"),
            "{function}: {error:?}"
        );
    }

    // Non-finite states and times.
    for (i, bad) in [(2, f64::NAN), (0, f64::INFINITY), (5, f64::NEG_INFINITY)] {
        let mut x = good.clone();
        x[i] = bad;
        let index = format!("x[{i}]");
        tally.refused(
            &fmu,
            "fmi2SetContinuousStates",
            &format!("{index} = {bad}"),
            &[&index, &bad.to_string()],
            || fmu.set_continuous_states(&x),
        );
    }
    for bad in NON_FINITE {
        tally.refused(
            &fmu,
            "fmi2SetTime",
            &format!("time = {bad}"),
            &["time"],
            || fmu.set_time(bad),
        );
    }
    assert_eq!(continuous_states(&fmu), before, "no state was changed");

    // Null places for the flags of fmi2CompletedIntegratorStep.
    let mut flag = fmi2False;
    for (what, enter, terminate) in [
        ("enterEventMode = NULL", null_mut(), &raw mut flag),
        ("terminateSimulation = NULL", &raw mut flag, null_mut()),
    ] {
        let mention = what.split(' ').next().expect("a name");
        tally.refused(
            &fmu,
            "fmi2CompletedIntegratorStep",
            what,
            &[mention, "null"],
            || {
                // SAFETY: a live instance; one pointer is null, the other writable.
                unsafe { (api.fmi2CompletedIntegratorStep)(c, fmi2True, enter, terminate) }
            },
        );
    }
    integrates_on(&fmu, 0.0);

    // In event mode: a null event info is refused before anything changes.
    assert_eq!(fmu.enter_event_mode(), fmi2OK);
    tally.refused(
        &fmu,
        "fmi2NewDiscreteStates",
        "fmi2eventInfo = NULL",
        &["fmi2eventInfo", "null"],
        || {
            // SAFETY: a live instance; the FMU checks the null pointer.
            unsafe { (api.fmi2NewDiscreteStates)(c, null_mut()) }
        },
    );
    assert_eq!(fmu.new_discrete_states().0, fmi2OK);
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    integrates_on(&fmu, 1e-3);
    tally.finish(3 * 4 + 3 + 5 + 3 + 3 + 2 + 1);
}
