//! The exported C functions called in-process, as a C importer calls them:
//! null pointers, calls in the wrong state, bad values, and the messages
//! that explain each refusal.

use std::ffi::c_int;
use std::ptr::{null, null_mut};

use fmu_test_kit::logger::FORMAT_VIOLATION;
use fmu_test_kit::{Log, Message};

use singletrack::fmi2::exports::*;
use singletrack::fmi2::types::*;
use singletrack::interface::{GUID, vr};

use fmi2Status::{fmi2Discard, fmi2Error, fmi2OK, fmi2Warning};

/// The test kit's recording logger, in the FMU crate's callback struct: the
/// same C layout, field by field.
fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    let recording = fmu_test_kit::callbacks(log);
    fmi2CallbackFunctions {
        logger: recording.logger,
        allocateMemory: recording.allocateMemory,
        freeMemory: recording.freeMemory,
        stepFinished: recording.stepFinished,
        componentEnvironment: recording.componentEnvironment,
    }
}

/// An instance with a recording logger; freed on drop.
struct Fmu {
    c: fmi2Component,
    log: Box<Log>,
}

impl Fmu {
    fn instantiate() -> Self {
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let guid = std::ffi::CString::new(GUID).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            fmi2Instantiate(
                c"test".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                null(),
                &functions,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null());
        Self { c, log }
    }

    /// Instantiated, initialised with the default experiment, at t = 0.
    fn initialized() -> Self {
        let fmu = Self::instantiate();
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
        }
        fmu
    }

    fn set_real(&self, vr: u32, value: f64) -> fmi2Status {
        // SAFETY: one element each.
        unsafe { fmi2SetReal(self.c, &vr, 1, &value) }
    }

    fn real(&self, vr: u32) -> f64 {
        let mut value = f64::NAN;
        // SAFETY: one element each.
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr, 1, &mut value) }, fmi2OK);
        value
    }

    fn set_integer(&self, vr: u32, value: i32) -> fmi2Status {
        // SAFETY: one element each.
        unsafe { fmi2SetInteger(self.c, &vr, 1, &value) }
    }

    fn integer(&self, vr: u32) -> i32 {
        let mut value = i32::MIN;
        assert_eq!(
            // SAFETY: one element each.
            unsafe { fmi2GetInteger(self.c, &vr, 1, &mut value) },
            fmi2OK
        );
        value
    }

    fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    fn messages(&self) -> Vec<Message> {
        self.log.messages()
    }

    fn last_error(&self) -> String {
        self.messages()
            .iter()
            .rev()
            .find(|m| m.status == fmi2Error as c_int)
            .map(|m| m.text.clone())
            .unwrap_or_default()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

#[test]
fn every_function_refuses_a_null_instance() {
    let c = null_mut();
    let mut real = 0.0;
    let mut integer = 0;
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0;
    // SAFETY: null instances must be refused before anything is dereferenced.
    unsafe {
        assert_eq!(fmi2SetDebugLogging(c, fmi2True, 0, null()), fmi2Error);
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2Error
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2Error);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Error);
        assert_eq!(fmi2Terminate(c), fmi2Error);
        assert_eq!(fmi2Reset(c), fmi2Error);
        assert_eq!(fmi2GetReal(c, &vr::v, 1, &mut real), fmi2Error);
        assert_eq!(fmi2SetReal(c, &vr::delta, 1, &real), fmi2Error);
        assert_eq!(fmi2GetInteger(c, &vr::gear, 1, &mut integer), fmi2Error);
        assert_eq!(fmi2SetInteger(c, &vr::gear, 1, &integer), fmi2Error);
        assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2Error);
        assert_eq!(fmi2SetFMUstate(c, state), fmi2Error);
        assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2Error);
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), fmi2Error);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, fmi2True), fmi2Error);
        assert_eq!(fmi2CancelStep(c), fmi2Error);
        assert_eq!(
            fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut real),
            fmi2Error
        );
        fmi2FreeInstance(c);
    }
}

#[test]
fn instantiation_refuses_a_wrong_guid_an_unknown_fmu_type_and_null_arguments() {
    let log = Log::default();
    let functions = callbacks(&log);
    let guid = std::ffi::CString::new(GUID).unwrap();
    // SAFETY: valid or null pointers, as the cases require.
    unsafe {
        let wrong = fmi2Instantiate(
            c"a".as_ptr(),
            fmi2CoSimulation,
            c"{not-it}".as_ptr(),
            null(),
            &functions,
            0,
            0,
        );
        assert!(wrong.is_null());
        // fmi2Type has two values, fmi2ModelExchange (0) and fmi2CoSimulation (1).
        let unknown_type =
            fmi2Instantiate(c"b".as_ptr(), 2, guid.as_ptr(), null(), &functions, 0, 0);
        assert!(unknown_type.is_null());
        let unnamed = fmi2Instantiate(
            null(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &functions,
            0,
            0,
        );
        assert!(unnamed.is_null());
        let no_callbacks = fmi2Instantiate(
            c"c".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            null(),
            0,
            0,
        );
        assert!(no_callbacks.is_null());
    }
    let messages = log.messages();
    assert_eq!(messages.len(), 3, "{messages:?}");
    assert!(messages[0].text.contains("{not-it}") && messages[0].text.contains(GUID));
    assert!(
        messages[1].text.contains("fmuType = 2")
            && messages[1].text.contains("fmi2ModelExchange")
            && messages[1].text.contains("fmi2CoSimulation"),
        "{:?}",
        messages[1]
    );
    assert!(messages[2].text.contains("instanceName"));
    assert!(
        messages
            .iter()
            .all(|m| m.status == fmi2Error as c_int && m.category == "logStatusError")
    );
}

#[test]
fn instantiation_for_model_exchange_gives_an_instance_that_refuses_co_simulation_calls() {
    let log = Log::default();
    let functions = callbacks(&log);
    let guid = std::ffi::CString::new(GUID).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance, which is
    // freed at the end.
    unsafe {
        let c = fmi2Instantiate(
            c"exchange".as_ptr(),
            fmi2ModelExchange,
            guid.as_ptr(),
            null(),
            &functions,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, fmi2True), fmi2Error);
        let mut info = std::mem::MaybeUninit::<fmi2EventInfo>::zeroed();
        assert_eq!(fmi2NewDiscreteStates(c, info.as_mut_ptr()), fmi2OK);
        assert_eq!(info.assume_init().newDiscreteStatesNeeded, fmi2False);
        fmi2FreeInstance(c);
    }
    let messages = log.messages();
    let errors: Vec<&String> = messages
        .iter()
        .filter(|m| m.status == fmi2Error as c_int)
        .map(|m| &m.text)
        .collect();
    assert_eq!(errors.len(), 1, "{messages:?}");
    assert!(
        errors[0].contains("fmi2DoStep is a Co-Simulation function"),
        "{}",
        errors[0]
    );
}

#[test]
fn an_instance_without_a_logger_works_and_stays_silent() {
    let functions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let guid = std::ffi::CString::new(GUID).unwrap();
    // SAFETY: valid pointers; the instance is freed at the end.
    unsafe {
        let c = fmi2Instantiate(
            c"quiet".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &functions,
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, fmi2True), fmi2Error);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, fmi2True), fmi2OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn messages_are_passed_as_the_argument_of_a_percent_s_format() {
    let fmu = Fmu::instantiate();
    // A '%' in the message must not be read as a format by the importer.
    assert_eq!(fmu.step(0.0, 0.1), fmi2Error);
    let messages = fmu.messages();
    assert!(!messages.is_empty());
    assert!(
        messages
            .iter()
            .all(|m| !m.text.starts_with(FORMAT_VIOLATION)),
        "{messages:?}"
    );
}

#[test]
fn calls_in_the_wrong_state_are_refused_and_the_instance_still_works() {
    let fmu = Fmu::instantiate();
    let mut value = 0.0;
    // SAFETY: a live instance, one element.
    unsafe {
        assert_eq!(fmi2GetReal(fmu.c, &vr::v, 1, &mut value), fmi2Error);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2Error);
        assert_eq!(fmi2Terminate(fmu.c), fmi2Error);
    }
    assert_eq!(fmu.step(0.0, 0.1), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("fmi2DoStep must not be called in the state instantiated")
    );
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2Error);
    }
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2Terminate(fmu.c), fmi2OK);
    }
    assert_eq!(fmu.step(0.1, 0.1), fmi2Error);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2Reset(fmu.c), fmi2OK);
    }
    assert_eq!(fmu.set_real(vr::v, 25.0), fmi2OK);
}

#[test]
fn nan_and_infinity_are_refused_and_the_stored_value_is_unchanged() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_real(vr::delta, 0.1), fmi2OK);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for input in [vr::delta, vr::F_B, vr::phi, vr::v_wind] {
            let before = fmu.real(input);
            assert_eq!(fmu.set_real(input, bad), fmi2Error);
            assert_eq!(fmu.real(input).to_bits(), before.to_bits());
        }
    }
    assert!(
        fmu.last_error()
            .contains("is not a finite number; the value stays")
    );
    let fresh = Fmu::instantiate();
    assert_eq!(fresh.set_real(vr::m, f64::NAN), fmi2Error);
    assert_eq!(fresh.set_real(vr::m, f64::INFINITY), fmi2Error);
}

#[test]
fn a_refused_value_among_several_changes_none_of_them() {
    let fmu = Fmu::initialized();
    let vrs = [vr::delta, vr::phi];
    let values = [0.2, f64::NAN];
    assert_eq!(
        // SAFETY: two elements each.
        unsafe { fmi2SetReal(fmu.c, vrs.as_ptr(), 2, values.as_ptr()) },
        fmi2Error
    );
    assert_eq!(fmu.real(vr::delta), 0.0);
}

#[test]
fn an_input_outside_its_range_is_clamped_with_a_warning_logged_once() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_real(vr::delta, 0.8), fmi2Warning);
    assert_eq!(fmu.real(vr::delta), 0.5);
    assert_eq!(fmu.set_real(vr::delta, -0.9), fmi2Warning);
    assert_eq!(fmu.real(vr::delta), -0.5);
    assert_eq!(fmu.set_real(vr::F_B, 20000.0), fmi2Warning);
    assert_eq!(fmu.real(vr::F_B), 15000.0);
    let warnings: Vec<String> = fmu
        .messages()
        .into_iter()
        .filter(|m| m.status == fmi2Warning as c_int)
        .map(|m| m.text)
        .collect();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].starts_with("delta = 0.8 is outside its range [-0.5, 0.5]; using 0.5"));
    assert!(warnings[1].starts_with("F_B = 20000"));
}

#[test]
fn gears_outside_one_to_five_are_clamped_with_a_warning() {
    let fmu = Fmu::initialized();
    for (given, stored) in [(0, 1), (6, 5), (-1, 1), (4, 4)] {
        let expected = if given == stored { fmi2OK } else { fmi2Warning };
        assert_eq!(fmu.set_integer(vr::gear, given), expected, "gear {given}");
        assert_eq!(fmu.integer(vr::gear), stored);
    }
}

#[test]
fn unknown_and_mistyped_value_references_are_refused_with_their_names() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_real(999, 1.0), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("value reference 999 is not a variable of this FMU")
    );
    assert_eq!(fmu.set_real(vr::gear, 2.0), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("gear (value reference 5) is an Integer, not a Real")
    );
    assert_eq!(fmu.set_integer(vr::v, 2), fmi2Error);
    assert_eq!(fmu.set_real(vr::a_x, 1.0), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("a_x (value reference 20) is an output")
    );
    let mut flag = 0;
    assert_eq!(
        // SAFETY: one element each.
        unsafe { fmi2GetBoolean(fmu.c, &vr::v, 1, &mut flag) },
        fmi2Error
    );
    assert_eq!(
        // SAFETY: an empty request with null arrays is allowed.
        unsafe { fmi2GetBoolean(fmu.c, null(), 0, null_mut()) },
        fmi2OK
    );
}

#[test]
fn null_arrays_with_elements_announced_are_refused() {
    let fmu = Fmu::initialized();
    let mut value = 0.0;
    // SAFETY: null arrays must be refused before they are read.
    unsafe {
        assert_eq!(fmi2GetReal(fmu.c, null(), 1, &mut value), fmi2Error);
        assert_eq!(fmi2GetReal(fmu.c, &vr::v, 1, null_mut()), fmi2Error);
        assert_eq!(fmi2SetReal(fmu.c, &vr::delta, 1, null()), fmi2Error);
        assert_eq!(fmi2GetFMUstate(fmu.c, null_mut()), fmi2Error);
        assert_eq!(
            fmi2GetRealStatus(fmu.c, fmi2LastSuccessfulTime, null_mut()),
            fmi2Error
        );
    }
    assert!(fmu.last_error().contains("is null"));
}

#[test]
fn parameters_and_initial_states_are_fixed_after_initialisation_but_inputs_are_not() {
    let fmu = Fmu::instantiate();
    assert_eq!(fmu.set_real(vr::m, 1500.0), fmi2OK);
    assert_eq!(fmu.set_real(vr::v, 25.0), fmi2OK);
    assert_eq!(fmu.set_integer(vr::tyreModel, 1), fmi2OK);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
    }
    assert_eq!(fmu.set_real(vr::l_f, 1.2), fmi2OK);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
    }
    assert_eq!(fmu.set_real(vr::m, 1600.0), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("m (value reference 100) is a fixed parameter")
    );
    assert_eq!(fmu.set_real(vr::v, 30.0), fmi2Error);
    assert_eq!(fmu.set_integer(vr::tyreModel, 2), fmi2Error);
    assert_eq!(
        (fmu.real(vr::m), fmu.real(vr::v), fmu.integer(vr::tyreModel)),
        (1500.0, 25.0, 1)
    );
    assert_eq!(fmu.set_real(vr::delta, 0.1), fmi2OK);
}

#[test]
fn parameters_outside_their_range_and_unknown_tyre_models_are_refused() {
    let fmu = Fmu::instantiate();
    assert_eq!(fmu.set_real(vr::m, -1.0), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("m = -1 is outside its range [1, inf); the value stays 1239")
    );
    assert_eq!(fmu.set_real(vr::v, -1.0), fmi2Error);
    assert_eq!(fmu.set_integer(vr::tyreModel, 3), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("tyreModel = 3 is outside its range [1, 2]; the value stays 2")
    );
}

#[test]
fn a_car_started_at_rest_stays_there_and_the_log_tells_when_it_pulls_away() {
    let fmu = Fmu::instantiate();
    assert_eq!(fmu.set_real(vr::v, 0.0), fmi2OK);
    // SAFETY: a live instance; nCategories = 0 enables every category.
    unsafe {
        assert_eq!(fmi2SetDebugLogging(fmu.c, fmi2True, 0, null()), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
    }
    for k in 0..10 {
        assert_eq!(fmu.step(f64::from(k) * 0.1, 0.1), fmi2OK);
    }
    assert_eq!((fmu.real(vr::v), fmu.real(vr::x)), (0.0, 0.0));
    assert_eq!(fmu.real(vr::a_x), 0.0);
    assert_eq!(fmu.set_real(vr::phi, 1.0), fmi2OK);
    assert_eq!(fmu.step(1.0, 0.1), fmi2OK);
    assert!(fmu.real(vr::v) > 0.0);
    let pulled_away = fmu
        .messages()
        .iter()
        .any(|m| m.category == "logEvents" && m.text.contains("the car pulled away at t = 1 s"));
    assert!(pulled_away, "{:?}", fmu.messages());
}

#[test]
fn an_output_beyond_what_f64_can_evaluate_is_an_error_not_an_infinity() {
    let fmu = Fmu::instantiate();
    // Admissible (v has no upper bound), but the air drag 0.27*v^2 overflows.
    assert_eq!(fmu.set_real(vr::v, 1e160), fmi2OK);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
    }
    assert_eq!(fmu.real(vr::v), 1e160);
    let mut a_x = 0.0;
    // SAFETY: one element each.
    let status = unsafe { fmi2GetReal(fmu.c, &vr::a_x, 1, &mut a_x) };
    assert_eq!(status, fmi2Error);
    assert!(
        fmu.last_error().contains("a_x = NaN is not finite"),
        "{}",
        fmu.last_error()
    );
}

#[test]
fn steps_must_start_at_the_fmu_time_and_have_a_positive_size() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.0), fmi2Error);
    assert_eq!(fmu.step(0.0, -0.1), fmi2Error);
    assert_eq!(fmu.step(0.0, f64::NAN), fmi2Error);
    assert_eq!(fmu.step(f64::NAN, 0.1), fmi2Error);
    assert_eq!(fmu.step(0.5, 0.1), fmi2Error);
    assert!(
        fmu.last_error()
            .contains("currentCommunicationPoint = 0.5 is not the FMU's time 0")
    );
    // Three steps of 0.1 add up to 0.30000000000000004: still the same point.
    let mut t = 0.0;
    for _ in 0..3 {
        assert_eq!(fmu.step(t, 0.1), fmi2OK);
        t += 0.1;
    }
    assert_eq!(fmu.step(0.3, 0.1), fmi2OK);
    let mut time = 0.0;
    assert_eq!(
        // SAFETY: one element.
        unsafe { fmi2GetRealStatus(fmu.c, fmi2LastSuccessfulTime, &mut time) },
        fmi2OK
    );
    assert!((time - 0.4).abs() < 1e-15);
}

#[test]
fn a_step_past_the_stop_time_is_refused() {
    let fmu = Fmu::instantiate();
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(fmu.c, fmi2True, 1e-6, 0.0, fmi2True, 1.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
    }
    assert_eq!(fmu.step(0.0, 1.0), fmi2OK);
    assert_eq!(fmu.step(1.0, 0.1), fmi2Error);
    assert!(fmu.last_error().contains("after the stopTime 1"));
}

#[test]
fn bad_experiments_are_refused() {
    let fmu = Fmu::instantiate();
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(fmu.c, fmi2True, -1.0, 0.0, fmi2False, 0.0),
            fmi2Error
        );
        assert_eq!(
            fmi2SetupExperiment(fmu.c, fmi2True, f64::NAN, 0.0, fmi2False, 0.0),
            fmi2Error
        );
        assert_eq!(
            fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 1.0, fmi2True, 0.5),
            fmi2Error
        );
        assert_eq!(
            fmi2SetupExperiment(fmu.c, fmi2True, 1e-20, 0.0, fmi2False, 0.0),
            fmi2Warning
        );
    }
}

#[test]
fn unsupported_functions_answer_with_an_error_and_a_reason() {
    let fmu = Fmu::initialized();
    let (mut value, order) = (0.0, 1);
    // SAFETY: a live instance; the arrays are not read.
    unsafe {
        assert_eq!(
            fmi2SetRealInputDerivatives(fmu.c, &vr::delta, 1, &order, &1.0),
            fmi2Error
        );
        assert!(fmu.last_error().contains("canInterpolateInputs"));
        assert_eq!(
            fmi2GetRealOutputDerivatives(fmu.c, &vr::v, 1, &order, &mut value),
            fmi2Error
        );
        assert!(fmu.last_error().contains("maxOutputDerivativeOrder"));
        assert_eq!(fmi2CancelStep(fmu.c), fmi2Error);
        let mut status = fmi2OK;
        assert_eq!(
            fmi2GetStatus(fmu.c, fmi2DoStepStatus, &mut status),
            fmi2Discard
        );
        let mut terminated = fmi2True;
        assert_eq!(
            fmi2GetBooleanStatus(fmu.c, fmi2Terminated, &mut terminated),
            fmi2OK
        );
        assert_eq!(terminated, fmi2False);
    }
}

#[test]
fn the_directional_derivative_of_an_output_by_an_input_is_the_slope_of_the_output() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_real(vr::delta, 0.02), fmi2OK);
    let mut derivative = f64::NAN;
    // SAFETY: a live instance; one element in each array.
    let status = unsafe {
        fmi2GetDirectionalDerivative(fmu.c, &vr::a_y, 1, &vr::delta, 1, &1.0, &mut derivative)
    };
    assert_eq!(status, fmi2OK, "{}", fmu.last_error());
    // Central difference with a step of 1e-6 rad: its truncation error (of
    // order h^2 times the third derivative) and its round-off (1e-16 a_y / h)
    // are both far below 1e-6 of the slope.
    let h = 1e-6;
    let a_y_at = |delta| {
        assert_eq!(fmu.set_real(vr::delta, delta), fmi2OK);
        fmu.real(vr::a_y)
    };
    let slope = (a_y_at(0.02 + h) - a_y_at(0.02 - h)) / (2.0 * h);
    assert!(
        (derivative - slope).abs() <= 1e-6 * slope.abs(),
        "d a_y / d delta = {derivative}, the slope is {slope}"
    );
    // Steering left pushes the car left, by several m/s2 per 0.1 rad.
    assert!(derivative > 10.0, "{derivative}");
}

#[test]
fn fmu_states_restore_the_instance_and_reject_foreign_bytes() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_real(vr::delta, 0.05), fmi2OK);
    let mut state: fmi2FMUstate = null_mut();
    // SAFETY: a live instance and states it created.
    unsafe {
        assert_eq!(fmi2GetFMUstate(fmu.c, &mut state), fmi2OK);
        assert_eq!(fmu.step(0.0, 0.5), fmi2OK);
        let after = fmu.real(vr::psi);
        assert_eq!(fmi2SetFMUstate(fmu.c, state), fmi2OK);
        assert_eq!(fmu.real(vr::psi), 0.0);
        assert_eq!(fmu.step(0.0, 0.5), fmi2OK);
        assert_eq!(fmu.real(vr::psi).to_bits(), after.to_bits());

        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(fmu.c, state, &mut size), fmi2OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size - 1),
            fmi2Error
        );
        assert_eq!(
            fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size),
            fmi2OK
        );
        let mut copy: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(fmu.c, bytes.as_ptr(), size, &mut copy),
            fmi2OK
        );
        bytes[size / 2] ^= 1;
        assert_eq!(
            fmi2DeSerializeFMUstate(fmu.c, bytes.as_ptr(), size, &mut copy),
            fmi2Error
        );
        assert!(fmu.last_error().contains("corrupted"));
        let garbage = [7 as fmi2Byte; 16];
        assert_eq!(
            fmi2DeSerializeFMUstate(fmu.c, garbage.as_ptr(), 16, &mut copy),
            fmi2Error
        );

        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut copy), fmi2OK);
        assert!(copy.is_null());
        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut copy), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut state), fmi2OK);
    }
}

#[test]
fn instances_are_independent() {
    let a = Fmu::initialized();
    let b = Fmu::initialized();
    assert_eq!(a.set_real(vr::delta, 0.1), fmi2OK);
    assert_eq!(a.step(0.0, 1.0), fmi2OK);
    assert_eq!(b.step(0.0, 1.0), fmi2OK);
    assert!(a.real(vr::psi) > 0.0);
    assert_eq!(b.real(vr::psi), 0.0);
}

#[test]
fn an_unknown_log_category_is_refused() {
    let fmu = Fmu::instantiate();
    let categories = [c"logEvents".as_ptr(), c"logNothing".as_ptr()];
    assert_eq!(
        // SAFETY: two valid C strings.
        unsafe { fmi2SetDebugLogging(fmu.c, fmi2True, 2, categories.as_ptr()) },
        fmi2Error
    );
    assert!(
        fmu.last_error()
            .contains("unknown log category \"logNothing\"")
    );
    assert_eq!(
        // SAFETY: one valid C string.
        unsafe { fmi2SetDebugLogging(fmu.c, fmi2True, 1, categories.as_ptr()) },
        fmi2OK
    );
}

#[test]
fn a_state_of_another_instance_or_a_freed_one_is_refused_without_being_read() {
    let a = Fmu::initialized();
    let b = Fmu::initialized();
    let mut state: fmi2FMUstate = null_mut();
    let mut bogus = 12345_u64;
    // SAFETY: live instances; the foreign and bogus pointers are only compared, never read.
    unsafe {
        assert_eq!(fmi2GetFMUstate(a.c, &mut state), fmi2OK);
        assert_eq!(fmi2SetFMUstate(b.c, state), fmi2Error);
        assert!(b.last_error().contains("serialize it"));
        assert_eq!(
            fmi2SetFMUstate(a.c, std::ptr::from_mut(&mut bogus).cast()),
            fmi2Error
        );
        let kept = state;
        assert_eq!(fmi2FreeFMUstate(a.c, &mut state), fmi2OK);
        assert_eq!(fmi2SetFMUstate(a.c, kept), fmi2Error);
        // A state the importer never frees is freed with its instance.
        assert_eq!(fmi2GetFMUstate(a.c, &mut state), fmi2OK);
    }
}
