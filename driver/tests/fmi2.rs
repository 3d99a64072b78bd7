//! The driver's FMI 2.0 functions through the C ABI, in process: the
//! Co-Simulation state machine of FMI 2.0.4 (4.2.4) function by function
//! and state by state, bad arguments, FMU states and their serialization,
//! and instances on two threads.

mod common;

use std::ptr::{null, null_mut};

use common::{
    Face, Fmi2, GUID, REAL_OUTPUTS, State, drive, instantiate2, on_the_lane_change,
    refused_in_state, vr,
};
use fmu_boundary::fmi2::types::fmi2Status::{fmi2Discard, fmi2Error, fmi2OK, fmi2Warning};
use fmu_boundary::fmi2::types::*;
use fmu_test_kit::Log;
use singletrack_driver::fmi2::exports::*;
use singletrack_driver::fmi3::exports as fmi3;

use State::{Error, InitializationMode, Instantiated, StepComplete, Terminated};

/// What a call the state machine allows gives.
#[derive(Clone, Copy, Debug)]
enum Allowed {
    Ok,
    /// Discarded: a status kind that does not apply.
    Discard,
    /// Refused whatever the state, with a message containing this.
    Refused(&'static str),
}

/// One function of the table: its name, the states of FMI 2.0.4's table in
/// which it may be called (of those the driver can be in), what it gives
/// there, and a call of it with valid arguments.
struct Row {
    name: &'static str,
    allowed: &'static [State],
    gives: Allowed,
    call: fn(fmi2Component) -> fmi2Status,
}

const ALL: &[State] = &State::ALL;
const READABLE: &[State] = &[InitializationMode, StepComplete, Terminated, Error];
const SETTABLE: &[State] = &[Instantiated, InitializationMode, StepComplete];
const STATUS: &[State] = &[StepComplete, Terminated];

/// A state got and handed to `then`, which returns the status of the call under test.
fn with_state(
    c: fmi2Component,
    then: fn(fmi2Component, &mut fmi2FMUstate) -> fmi2Status,
) -> fmi2Status {
    let mut state: fmi2FMUstate = null_mut();
    // SAFETY: `c` is a live instance; `state` is writable.
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut state) }, fmi2OK);
    then(c, &mut state)
}

/// A call of the table: `|c| body`, the body called on the instance `c`.
macro_rules! call {
    (|$c:ident| $body:expr) => {
        |$c| {
            // SAFETY: `c` is a live instance (or one the function refuses
            // by its address), the arrays are as long as announced and the
            // out-parameters writable.
            unsafe { $body }
        }
    };
    (|$c:ident, $state:ident| $body:expr) => {
        |$c, $state| {
            // SAFETY: `c` is a live instance and `state` one of its FMU
            // states; the arrays are as long as announced.
            unsafe { $body }
        }
    };
}

const ROWS: &[Row] = &[
    Row {
        name: "fmi2SetDebugLogging",
        allowed: ALL,
        gives: Allowed::Ok,
        call: call!(|c| fmi2SetDebugLogging(c, fmi2True, 0, null())),
    },
    Row {
        name: "fmi2SetupExperiment",
        allowed: &[Instantiated],
        gives: Allowed::Ok,
        call: call!(|c| fmi2SetupExperiment(c, fmi2True, 1e-6, 0.0, fmi2False, 0.0)),
    },
    Row {
        name: "fmi2EnterInitializationMode",
        allowed: &[Instantiated],
        gives: Allowed::Ok,
        call: call!(|c| fmi2EnterInitializationMode(c)),
    },
    Row {
        name: "fmi2ExitInitializationMode",
        allowed: &[InitializationMode],
        gives: Allowed::Ok,
        call: call!(|c| fmi2ExitInitializationMode(c)),
    },
    Row {
        name: "fmi2Terminate",
        allowed: &[StepComplete],
        gives: Allowed::Ok,
        call: call!(|c| fmi2Terminate(c)),
    },
    Row {
        name: "fmi2Reset",
        allowed: ALL,
        gives: Allowed::Ok,
        call: call!(|c| fmi2Reset(c)),
    },
    Row {
        name: "fmi2GetReal",
        allowed: READABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetReal(c, &vr::delta, 1, &mut 0.0)),
    },
    Row {
        name: "fmi2GetInteger",
        allowed: READABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetInteger(c, &vr::gear, 1, &mut 0)),
    },
    Row {
        name: "fmi2GetBoolean",
        allowed: READABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetBoolean(c, null(), 0, null_mut())),
    },
    Row {
        name: "fmi2GetString",
        allowed: READABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetString(c, null(), 0, null_mut())),
    },
    Row {
        name: "fmi2SetReal",
        allowed: SETTABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2SetReal(c, &vr::x, 1, &-30.0)),
    },
    Row {
        name: "fmi2SetInteger",
        allowed: SETTABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2SetInteger(c, null(), 0, null())),
    },
    Row {
        name: "fmi2SetBoolean",
        allowed: SETTABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2SetBoolean(c, null(), 0, null())),
    },
    Row {
        name: "fmi2SetString",
        allowed: SETTABLE,
        gives: Allowed::Ok,
        call: call!(|c| fmi2SetString(c, null(), 0, null())),
    },
    Row {
        name: "fmi2GetFMUstate",
        allowed: ALL,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetFMUstate(c, &mut null_mut())),
    },
    Row {
        name: "fmi2SetFMUstate",
        allowed: ALL,
        gives: Allowed::Ok,
        call: |c| with_state(c, call!(|c, state| fmi2SetFMUstate(c, *state))),
    },
    Row {
        name: "fmi2FreeFMUstate",
        allowed: ALL,
        gives: Allowed::Ok,
        call: |c| with_state(c, call!(|c, state| fmi2FreeFMUstate(c, state))),
    },
    Row {
        name: "fmi2SerializedFMUstateSize",
        allowed: ALL,
        gives: Allowed::Ok,
        call: |c| {
            with_state(
                c,
                call!(|c, state| fmi2SerializedFMUstateSize(c, *state, &mut 0)),
            )
        },
    },
    Row {
        name: "fmi2SerializeFMUstate",
        allowed: ALL,
        gives: Allowed::Ok,
        call: |c| {
            with_state(
                c,
                call!(|c, state| {
                    let mut size = 0;
                    assert_eq!(fmi2SerializedFMUstateSize(c, *state, &mut size), fmi2OK);
                    let mut bytes = vec![0; size];
                    fmi2SerializeFMUstate(c, *state, bytes.as_mut_ptr(), size)
                }),
            )
        },
    },
    Row {
        name: "fmi2DeSerializeFMUstate",
        allowed: ALL,
        gives: Allowed::Ok,
        call: |c| {
            with_state(
                c,
                call!(|c, state| {
                    let mut size = 0;
                    assert_eq!(fmi2SerializedFMUstateSize(c, *state, &mut size), fmi2OK);
                    let mut bytes = vec![0; size];
                    assert_eq!(
                        fmi2SerializeFMUstate(c, *state, bytes.as_mut_ptr(), size),
                        fmi2OK
                    );
                    fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, state)
                }),
            )
        },
    },
    Row {
        name: "fmi2GetDirectionalDerivative",
        allowed: READABLE,
        gives: Allowed::Refused("providesDirectionalDerivative=\"false\""),
        call: call!(|c| fmi2GetDirectionalDerivative(c, &vr::delta, 1, &vr::x, 1, &1.0, &mut 0.0)),
    },
    Row {
        name: "fmi2SetRealInputDerivatives",
        allowed: SETTABLE,
        gives: Allowed::Refused("canInterpolateInputs=\"false\""),
        call: call!(|c| fmi2SetRealInputDerivatives(c, &vr::x, 1, &1, &1.0)),
    },
    Row {
        name: "fmi2GetRealOutputDerivatives",
        allowed: &[StepComplete, Terminated, Error],
        gives: Allowed::Refused("maxOutputDerivativeOrder=\"0\""),
        call: call!(|c| fmi2GetRealOutputDerivatives(c, &vr::delta, 1, &1, &mut 0.0)),
    },
    Row {
        name: "fmi2DoStep",
        allowed: &[StepComplete],
        gives: Allowed::Ok,
        call: call!(|c| fmi2DoStep(c, 0.0, 0.01, fmi2True)),
    },
    // Only a pending step may be canceled, and the driver's steps complete.
    Row {
        name: "fmi2CancelStep",
        allowed: &[],
        gives: Allowed::Ok,
        call: call!(|c| fmi2CancelStep(c)),
    },
    Row {
        name: "fmi2GetStatus",
        allowed: STATUS,
        gives: Allowed::Discard,
        call: call!(|c| fmi2GetStatus(c, fmi2DoStepStatus, &mut fmi2OK)),
    },
    Row {
        name: "fmi2GetRealStatus",
        allowed: STATUS,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut 0.0)),
    },
    Row {
        name: "fmi2GetIntegerStatus",
        allowed: STATUS,
        gives: Allowed::Discard,
        call: call!(|c| fmi2GetIntegerStatus(c, fmi2LastSuccessfulTime, &mut 0)),
    },
    Row {
        name: "fmi2GetBooleanStatus",
        allowed: STATUS,
        gives: Allowed::Ok,
        call: call!(|c| fmi2GetBooleanStatus(c, fmi2Terminated, &mut 1)),
    },
    Row {
        name: "fmi2GetStringStatus",
        allowed: STATUS,
        gives: Allowed::Discard,
        call: call!(|c| fmi2GetStringStatus(c, fmi2PendingStatus, &mut null())),
    },
];

#[test]
fn every_function_is_allowed_in_the_states_of_the_standard_and_refused_in_the_others() {
    let mut failures = Vec::new();
    for row in ROWS {
        for state in State::ALL {
            let instance = Fmi2::in_state(state);
            let status = (row.call)(instance.c);
            let outcome = if row.allowed.contains(&state) {
                match row.gives {
                    Allowed::Ok if status == fmi2OK => Ok(()),
                    Allowed::Discard if status == fmi2Discard => Ok(()),
                    Allowed::Refused(reason) if status == fmi2Error => instance
                        .log
                        .errors()
                        .iter()
                        .any(|m| m.contains(reason))
                        .then_some(())
                        .ok_or(format!("{}: no message names {reason}", row.name)),
                    _ => Err(format!(
                        "{} in {state:?}: {status:?}, {:?}",
                        row.name,
                        instance.log.messages()
                    )),
                }
            } else if status == fmi2Error {
                let allowed: Vec<&str> = row.allowed.iter().map(|s| s.fmi2_name()).collect();
                refused_in_state(&instance.log, row.name, state.fmi2_name(), &allowed)
            } else {
                Err(format!(
                    "{} in {state:?} gave {status:?}, not fmi2Error",
                    row.name
                ))
            };
            if let Err(failure) = outcome {
                failures.push(failure);
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_table_holds_every_function_on_an_instance_but_free_instance() {
    // docs/driver.md's 34 exported functions: 25 common, 9 of Co-Simulation;
    // GetTypesPlatform, GetVersion, Instantiate and FreeInstance take no instance.
    assert_eq!(ROWS.len(), 34 - 4);
    let mut names: Vec<&str> = ROWS.iter().map(|row| row.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), ROWS.len());
}

#[test]
fn the_version_and_platform_are_the_standards() {
    let text = |s: *const std::ffi::c_char| fmu_test_kit::text(s).unwrap();
    assert_eq!(text(fmi2GetVersion()), "2.0");
    assert_eq!(text(fmi2GetTypesPlatform()), "default");
}

#[test]
fn instantiation_is_refused_with_a_message_for_model_exchange_a_foreign_guid_and_missing_names() {
    let cases: [(&std::ffi::CStr, fmi2Type, *const std::ffi::c_char, &str); 5] = [
        (
            c"driver",
            fmi2ModelExchange,
            GUID.as_ptr(),
            "Co-Simulation only",
        ),
        (
            c"driver",
            fmi2CoSimulation,
            c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
            "does not name this FMU",
        ),
        (c"driver", fmi2CoSimulation, null(), "must not be null"),
        (c"", fmi2CoSimulation, GUID.as_ptr(), "must not be empty"),
        (
            c"driver",
            7,
            GUID.as_ptr(),
            "fmuType = 7 is no FMI 2.0 interface",
        ),
    ];
    for (name, fmu_type, guid, reason) in cases {
        let log = Log::default();
        let c = instantiate2(&log, name, fmu_type, guid);
        assert!(c.is_null(), "{reason}");
        let errors = log.errors();
        assert!(
            errors.iter().any(|m| m.contains(reason)),
            "{reason}: {errors:?}"
        );
    }
    // No callbacks at all: nothing to log to, and no instance.
    // SAFETY: valid strings; a null callback structure is refused before it is read.
    let c = unsafe {
        fmi2Instantiate(
            c"driver".as_ptr(),
            fmi2CoSimulation,
            GUID.as_ptr(),
            null(),
            null(),
            fmi2False,
            fmi2False,
        )
    };
    assert!(c.is_null());
}

#[test]
fn null_freed_foreign_and_misaligned_instances_and_fmi3_instances_are_refused_without_being_read() {
    let live = Fmi2::new();
    let other_version = common::Fmi3::new();
    let freed = Fmi2::new().c;
    let mut foreign = [u64::MAX; 64];
    let foreign: fmi2Component = foreign.as_mut_ptr().cast();
    let misaligned: fmi2Component = live.c.cast::<u8>().wrapping_add(1).cast();
    for c in [null_mut(), freed, foreign, misaligned, other_version.c] {
        // SAFETY: none of these is a live FMI 2.0 instance: each is refused
        // by its address before anything is read through it.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), fmi2Error);
            assert_eq!(fmi2GetReal(c, &vr::delta, 1, &mut 0.0), fmi2Error);
            assert_eq!(fmi2DoStep(c, 0.0, 0.01, fmi2True), fmi2Error);
            fmi2FreeInstance(c);
        }
    }
    // Both live instances are untouched and go on.
    live.drive_to(StepComplete);
    live.step(0.0, 0.01);
    other_version.drive_to(StepComplete);
    other_version.step(0.0, 0.01);
    // SAFETY: an FMI 2.0 instance is refused by FMI 3.0's functions alike.
    unsafe {
        assert_eq!(
            fmi3::fmi3Terminate(live.c),
            fmu_boundary::fmi3::types::fmi3Status::fmi3Error
        );
        fmi3::fmi3FreeInstance(live.c);
    }
    live.step(0.01, 0.01);
}

#[test]
fn null_arrays_unknown_references_and_wrong_types_are_refused_naming_them() {
    let instance = Fmi2::in_state(StepComplete);
    let c = instance.c;
    let last_error = || instance.log.errors().last().cloned().unwrap_or_default();
    let mut value = 0.0;
    let mut integer = 0;
    // SAFETY: a live instance; the null arrays are announced with n > 0 and
    // must be refused before they are read.
    unsafe {
        assert_eq!(fmi2GetReal(c, null(), 1, &mut value), fmi2Error);
        assert!(
            last_error().contains("the array vr is null, but 1 elements were announced"),
            "{}",
            last_error()
        );
        assert_eq!(fmi2GetReal(c, &vr::delta, 1, null_mut()), fmi2Error);
        assert!(
            last_error().contains("the array value is null"),
            "{}",
            last_error()
        );
        assert_eq!(fmi2SetReal(c, null(), 2, null()), fmi2Error);
        assert_eq!(fmi2SetDebugLogging(c, fmi2True, 1, null()), fmi2Error);
        assert!(last_error().contains("categories"), "{}", last_error());

        assert_eq!(fmi2GetReal(c, &999, 1, &mut value), fmi2Error);
        assert!(last_error().contains("999"), "{}", last_error());
        assert_eq!(fmi2GetReal(c, &vr::gear, 1, &mut value), fmi2Error);
        assert!(last_error().contains("gear"), "{}", last_error());
        assert_eq!(fmi2GetInteger(c, &vr::delta, 1, &mut integer), fmi2Error);
        assert!(last_error().contains("delta"), "{}", last_error());
        assert_eq!(fmi2GetBoolean(c, &vr::delta, 1, &mut 0), fmi2Error);
        assert_eq!(fmi2SetReal(c, &vr::delta, 1, &0.1), fmi2Error);
        assert!(last_error().contains("output"), "{}", last_error());
        assert_eq!(fmi2SetReal(c, &vr::x, 1, &f64::NAN), fmi2Error);
        assert!(last_error().contains("finite"), "{}", last_error());
        let category = c"logNothing".as_ptr();
        assert_eq!(fmi2SetDebugLogging(c, fmi2True, 1, &category), fmi2Error);
        assert!(last_error().contains("logEvents"), "{}", last_error());
    }
    // Nothing refused changed the instance: it steps on from t = 0.
    instance.step(0.0, 0.01);
}

#[test]
fn parameters_out_of_their_range_are_refused_and_inputs_are_clamped_with_a_warning() {
    let instance = Fmi2::new();
    let c = instance.c;
    // SAFETY: a live instance and one-element arrays.
    unsafe {
        // course: 1 or 2; gear_start: 1 to 5; k_stanley >= 0 (the model description).
        assert_eq!(fmi2SetInteger(c, &vr::course, 1, &3), fmi2Error);
        assert_eq!(fmi2SetInteger(c, &vr::gear_start, 1, &0), fmi2Error);
        assert_eq!(fmi2SetReal(c, &vr::k_stanley, 1, &-1.0), fmi2Error);
        let errors = instance.log.errors();
        assert!(
            errors.iter().any(|m| m.contains("course = 3")),
            "{errors:?}"
        );
        assert!(
            errors.iter().any(|m| m.contains("gear_start = 0")),
            "{errors:?}"
        );
        assert_eq!(fmi2SetInteger(c, &vr::gear_start, 1, &2), fmi2OK);
        // The car's speed is at least 0: a negative one is taken as 0.
        assert_eq!(fmi2SetReal(c, &vr::v, 1, &-5.0), fmi2Warning);
    }
    instance.drive_to(StepComplete);
    assert_eq!(instance.reals(&[vr::v]), [0.0]);
    // docs/driver.md, "Timing": before the first step, gear = gear_start.
    assert_eq!(instance.integer(vr::gear), 2);
    // A fixed parameter cannot change once initialized.
    // SAFETY: a live instance and one-element arrays.
    unsafe {
        assert_eq!(fmi2SetInteger(c, &vr::course, 1, &2), fmi2Error);
        assert_eq!(fmi2SetReal(c, &vr::v_ref, 1, &10.0), fmi2Error);
    }
}

#[test]
fn the_outputs_at_initialization_and_after_one_step_are_those_of_the_specification() {
    let instance = Fmi2::new();
    instance.set_car(-30.0, 0.0, 0.0, 0.0);
    instance.drive_to(InitializationMode);
    // docs/driver.md, "Timing": before the course is sampled, s, e_lat,
    // e_psi and v_target read 0, the commands their initial values.
    assert_eq!(instance.reals(&REAL_OUTPUTS), [0.0; 7]);
    assert_eq!(instance.integer(vr::gear), 4);
    // SAFETY: a live instance in initialization mode.
    assert_eq!(unsafe { fmi2ExitInitializationMode(instance.c) }, fmi2OK);
    // The lane change's centre line is y = 0 up to x = 15 - into = 10 m and
    // starts at x_start = -50 m: the front axle at x = -30 + l_f is
    // 20 + 1.19016 m along it, on it, heading along it; the target is v_ref.
    let [delta, phi, f_b, s, e_lat, e_psi, v_target] = instance.reals(&REAL_OUTPUTS)[..] else {
        unreachable!()
    };
    assert_eq!((delta, phi, f_b), (0.0, 0.0, 0.0));
    assert!((s - 21.19016).abs() < 1e-9, "s = {s}");
    assert!(
        e_lat.abs() < 1e-12 && e_psi.abs() < 1e-12,
        "{e_lat} {e_psi}"
    );
    assert!((v_target - 22.2222).abs() < 1e-12, "{v_target}");

    // Half a metre left of the centre line, at rest: Stanley wants
    // -atan(k_stanley 0.5 / k_soft) = -0.98 rad, which the rate limit cuts to
    // steering_rate h = 0.005 rad; the PI wants kp 22.2222 > 1: full pedal.
    instance.set_car(-30.0, 0.5, 0.0, 0.0);
    instance.step(0.0, 0.01);
    let [delta, phi, f_b, _, e_lat, ..] = instance.reals(&REAL_OUTPUTS)[..] else {
        unreachable!()
    };
    assert!((delta + 0.5 * 0.01).abs() < 1e-15, "delta = {delta}");
    assert_eq!((phi, f_b), (1.0, 0.0));
    assert!((e_lat - 0.5).abs() < 1e-12, "e_lat = {e_lat}");
    // No shift within t_shift = 1 s.
    assert_eq!(instance.integer(vr::gear), 4);
    let mut time = f64::NAN;
    // SAFETY: a live instance and a writable value.
    let status = unsafe { fmi2GetRealStatus(instance.c, fmi2LastSuccessfulTime, &mut time) };
    assert_eq!(status, fmi2OK);
    assert_eq!(time, 0.01);
}

/// The serialized bytes of the FMU state `state` of `c`.
fn serialized(c: fmi2Component, state: fmi2FMUstate) -> Vec<u8> {
    let mut size = 0;
    // SAFETY: a live instance, one of its states, and writable buffers.
    unsafe {
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), fmi2OK);
        let mut bytes = vec![0; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size),
            fmi2OK
        );
        bytes.into_iter().map(|b| b as u8).collect()
    }
}

#[test]
fn a_restored_fmu_state_resumes_bit_for_bit_in_the_same_instance_and_deserialized_in_another() {
    let (instance, mut car) = on_the_lane_change::<Fmi2>();
    drive(&instance, &mut car, 0.0, 150);
    let mut state: fmi2FMUstate = null_mut();
    // SAFETY: a live instance and a writable handle.
    assert_eq!(unsafe { fmi2GetFMUstate(instance.c, &mut state) }, fmi2OK);
    let car_then = car;
    let first = drive(&instance, &mut car, 1.5, 200);

    // SAFETY: the instance's own state.
    assert_eq!(unsafe { fmi2SetFMUstate(instance.c, state) }, fmi2OK);
    let mut car_again = car_then;
    assert_eq!(drive(&instance, &mut car_again, 1.5, 200), first);

    let bytes = serialized(instance.c, state);
    let (other, _) = on_the_lane_change::<Fmi2>();
    let mut copy: fmi2FMUstate = null_mut();
    // SAFETY: a live instance, `bytes.len()` readable bytes and a writable handle.
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(other.c, bytes.as_ptr().cast(), bytes.len(), &mut copy),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(other.c, copy), fmi2OK);
    }
    let mut car_elsewhere = car_then;
    assert_eq!(drive(&other, &mut car_elsewhere, 1.5, 200), first);
    // The same state serializes to the same bytes wherever it is.
    assert_eq!(serialized(other.c, copy), bytes);
}

#[test]
fn corrupted_truncated_or_extended_bytes_and_freed_or_foreign_states_are_refused() {
    let (instance, mut car) = on_the_lane_change::<Fmi2>();
    drive(&instance, &mut car, 0.0, 20);
    let mut state: fmi2FMUstate = null_mut();
    // SAFETY: a live instance and a writable handle.
    assert_eq!(unsafe { fmi2GetFMUstate(instance.c, &mut state) }, fmi2OK);
    let bytes = serialized(instance.c, state);
    let deserialize = |bytes: &[u8]| {
        let mut target: fmi2FMUstate = null_mut();
        // SAFETY: a live instance, `bytes.len()` readable bytes and a writable handle.
        unsafe {
            fmi2DeSerializeFMUstate(instance.c, bytes.as_ptr().cast(), bytes.len(), &mut target)
        }
    };
    for i in 0..bytes.len() {
        let mut corrupted = bytes.clone();
        corrupted[i] ^= 0x10;
        assert_eq!(deserialize(&corrupted), fmi2Error, "byte {i} changed");
    }
    for length in [0, 1, 4, bytes.len() / 2, bytes.len() - 1] {
        assert_eq!(
            deserialize(&bytes[..length]),
            fmi2Error,
            "truncated to {length}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(deserialize(&longer), fmi2Error);
    assert!(
        instance
            .log
            .errors()
            .iter()
            .any(|m| m.contains("corrupted")),
        "{:?}",
        instance.log.errors()
    );

    let mut small = vec![0; bytes.len() - 1];
    let other = Fmi2::new();
    let mut foreign: fmi2FMUstate = null_mut();
    // SAFETY: live instances, their handles and buffers of the announced sizes.
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(instance.c, state, small.as_mut_ptr(), small.len()),
            fmi2Error
        );
        assert_eq!(fmi2GetFMUstate(other.c, &mut foreign), fmi2OK);
        assert_eq!(fmi2SetFMUstate(instance.c, foreign), fmi2Error);
        assert!(
            instance
                .log
                .errors()
                .last()
                .unwrap()
                .contains("not one this instance made")
        );
        let freed = state;
        assert_eq!(fmi2FreeFMUstate(instance.c, &mut state), fmi2OK);
        assert!(state.is_null());
        assert_eq!(fmi2SetFMUstate(instance.c, freed), fmi2Error);
        assert_eq!(
            fmi2SerializedFMUstateSize(instance.c, freed, &mut 0),
            fmi2Error
        );
        // Freeing a null state is a no-op.
        assert_eq!(fmi2FreeFMUstate(instance.c, &mut null_mut()), fmi2OK);
    }
    // The good bytes are still good.
    assert_eq!(deserialize(&bytes), fmi2OK);
}

#[test]
fn two_instances_on_two_threads_drive_the_lane_change_to_the_same_bits() {
    let (_, car) = common::lane_change_on_two_threads::<Fmi2>();
    // The stand-in went through the lane change: past section 5's start.
    assert!(car.x > 95.0, "{car:?}");
}
