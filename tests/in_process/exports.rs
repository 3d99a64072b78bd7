//! The exported C functions called in-process, with the crate's own types:
//! a run's event log, an output the model cannot evaluate, directional
//! derivatives, FMU states and independent instances. (The calls the FMU
//! refuses are tested over the packaged binary's raw C symbols, in
//! tests/abi/bad_arguments.rs.)

use std::ffi::c_int;
use std::ptr::{null, null_mut};

use fmu_test_kit::{Log, Message};

use singletrack::fmi2::exports::*;
use singletrack::fmi2::types::*;
use singletrack::interface::{GUID, vr};

use fmi2Status::{fmi2Error, fmi2OK};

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
fn fmu_states_restore_the_instance_and_survive_serialization() {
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
            fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size),
            fmi2OK
        );
        let mut copy: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(fmu.c, bytes.as_ptr(), size, &mut copy),
            fmi2OK
        );
        // The copy is the state: restored, it steps to the same bits.
        assert_eq!(fmi2SetFMUstate(fmu.c, copy), fmi2OK);
        assert_eq!(fmu.real(vr::psi), 0.0);
        assert_eq!(fmu.step(0.0, 0.5), fmi2OK);
        assert_eq!(fmu.real(vr::psi).to_bits(), after.to_bits());

        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut copy), fmi2OK);
        assert!(copy.is_null());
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
