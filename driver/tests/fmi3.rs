//! The driver's FMI 3.0 functions through the C ABI, in process: all 75 of
//! `fmi3Functions.h` in every state of Co-Simulation (FMI 3.0.2, 2.3 and
//! 4.2), Model Exchange's and Scheduled Execution's refused, bad arguments,
//! the time, FMU states and their serialization, and instances on two
//! threads.

mod common;

use std::ptr::{null, null_mut};

use common::{
    Face, Fmi2, Fmi3, GUID, REAL_OUTPUTS, State, drive, on_the_lane_change, refused_in_state, vr,
};
use fmu_boundary::fmi3::types::fmi3Status::{fmi3Error, fmi3OK, fmi3Warning};
use fmu_boundary::fmi3::types::*;
use fmu_test_kit::Log;
use fmu_test_kit::logger::environment;
use singletrack_driver::fmi2::exports as fmi2;
use singletrack_driver::fmi3::exports::*;

use State::{Error, InitializationMode, Instantiated, StepComplete, Terminated};

/// FMI 3.0's independent variable, the time (docs/fmu.md, "FMI 3.0").
const TIME: fmi3ValueReference = 0;

/// What a call the state machine allows gives.
#[derive(Clone, Copy, Debug)]
enum Allowed {
    Ok,
    /// Refused whatever the state, with a message containing this.
    Refused(&'static str),
    /// A function of Model Exchange, refused on a Co-Simulation instance in
    /// every state.
    ModelExchange,
}

/// One function of the table: its name, the states of FMI 3.0.2 in which
/// it may be called (of those the driver can be in), what it gives there,
/// and a call of it with valid arguments.
struct Row {
    name: &'static str,
    allowed: &'static [State],
    gives: Allowed,
    call: fn(fmi3Instance) -> fmi3Status,
}

const ALL: &[State] = &State::ALL;
const NONE: &[State] = &[];
const SETTABLE: &[State] = &[Instantiated, InitializationMode, StepComplete];
const INITIALIZED: &[State] = &[InitializationMode, StepComplete, Terminated, Error];
const STEPPED: &[State] = &[StepComplete, Terminated, Error];

/// A call of the table: `|c| body`, the body called on the instance `c`.
macro_rules! call {
    (|$c:ident| $body:expr) => {
        |$c| {
            // SAFETY: `c` is a live instance, the arrays are as long as
            // announced (null when empty) and the out-parameters writable.
            unsafe { $body }
        }
    };
}

/// A state got and handed to `then`, which returns the status of the call under test.
fn with_state(
    c: fmi3Instance,
    then: fn(fmi3Instance, &mut fmi3FMUState) -> fmi3Status,
) -> fmi3Status {
    let mut state: fmi3FMUState = null_mut();
    // SAFETY: `c` is a live instance; `state` is writable.
    let status = unsafe { fmi3GetFMUState(c, &mut state) };
    assert_eq!(status, fmi3OK);
    then(c, &mut state)
}

/// The get and set rows of a type: `get` allowed everywhere (start values
/// in Instantiated, FMI 3.0.2 2.3.2), `set` where variables can be set.
macro_rules! get_and_set {
    ($get:ident, $set:ident, $type:ty) => {
        [
            Row {
                name: stringify!($get),
                allowed: ALL,
                gives: Allowed::Ok,
                call: call!(|c| $get(c, null(), 0, null_mut::<$type>(), 0)),
            },
            Row {
                name: stringify!($set),
                allowed: SETTABLE,
                gives: Allowed::Ok,
                call: call!(|c| $set(c, null(), 0, null::<$type>(), 0)),
            },
        ]
    };
}

fn rows() -> Vec<Row> {
    let mut rows = vec![
        Row {
            name: "fmi3SetDebugLogging",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetDebugLogging(c, fmi3True, 0, null())),
        },
        Row {
            name: "fmi3EnterInitializationMode",
            allowed: &[Instantiated],
            gives: Allowed::Ok,
            call: call!(|c| fmi3EnterInitializationMode(c, fmi3True, 1e-6, 0.0, fmi3False, 0.0)),
        },
        Row {
            name: "fmi3ExitInitializationMode",
            allowed: &[InitializationMode],
            gives: Allowed::Ok,
            call: call!(|c| fmi3ExitInitializationMode(c)),
        },
        Row {
            name: "fmi3Terminate",
            allowed: &[StepComplete],
            gives: Allowed::Ok,
            call: call!(|c| fmi3Terminate(c)),
        },
        Row {
            name: "fmi3Reset",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3Reset(c)),
        },
        Row {
            name: "fmi3GetFloat64",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetFloat64(c, &vr::delta, 1, &mut 0.0, 1)),
        },
        Row {
            name: "fmi3SetFloat64",
            allowed: SETTABLE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetFloat64(c, &vr::x, 1, &-30.0, 1)),
        },
        Row {
            name: "fmi3GetInt32",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetInt32(c, &vr::gear, 1, &mut 0, 1)),
        },
        Row {
            name: "fmi3SetInt32",
            allowed: SETTABLE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetInt32(c, null(), 0, null(), 0)),
        },
        Row {
            name: "fmi3GetBinary",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetBinary(c, null(), 0, null_mut(), null_mut(), 0)),
        },
        Row {
            name: "fmi3SetBinary",
            allowed: SETTABLE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetBinary(c, null(), 0, null(), null(), 0)),
        },
        Row {
            name: "fmi3GetClock",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetClock(c, null(), 0, null_mut())),
        },
        Row {
            name: "fmi3SetClock",
            allowed: SETTABLE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetClock(c, null(), 0, null())),
        },
        Row {
            name: "fmi3GetNumberOfVariableDependencies",
            allowed: INITIALIZED,
            gives: Allowed::Refused("providesPerElementDependencies=\"false\""),
            call: call!(|c| fmi3GetNumberOfVariableDependencies(c, vr::delta, &mut 0)),
        },
        Row {
            name: "fmi3GetVariableDependencies",
            allowed: INITIALIZED,
            gives: Allowed::Refused("providesPerElementDependencies=\"false\""),
            call: call!(|c| fmi3GetVariableDependencies(
                c,
                vr::delta,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0
            )),
        },
        Row {
            name: "fmi3GetFMUState",
            allowed: ALL,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetFMUState(c, &mut null_mut())),
        },
        Row {
            name: "fmi3SetFMUState",
            allowed: ALL,
            gives: Allowed::Ok,
            call: |c| {
                with_state(c, |c, state| {
                    // SAFETY: a live instance and one of its states.
                    unsafe { fmi3SetFMUState(c, *state) }
                })
            },
        },
        Row {
            name: "fmi3FreeFMUState",
            allowed: ALL,
            gives: Allowed::Ok,
            call: |c| {
                with_state(c, |c, state| {
                    // SAFETY: a live instance and one of its states.
                    unsafe { fmi3FreeFMUState(c, state) }
                })
            },
        },
        Row {
            name: "fmi3SerializedFMUStateSize",
            allowed: ALL,
            gives: Allowed::Ok,
            call: |c| {
                with_state(c, |c, state| {
                    // SAFETY: a live instance, one of its states and a writable size.
                    unsafe { fmi3SerializedFMUStateSize(c, *state, &mut 0) }
                })
            },
        },
        Row {
            name: "fmi3SerializeFMUState",
            allowed: ALL,
            gives: Allowed::Ok,
            call: |c| {
                with_state(c, |c, state| {
                    let mut bytes = vec![0; serialized_size(c, *state)];
                    // SAFETY: a live instance, one of its states and a buffer of its size.
                    unsafe { fmi3SerializeFMUState(c, *state, bytes.as_mut_ptr(), bytes.len()) }
                })
            },
        },
        Row {
            name: "fmi3DeserializeFMUState",
            allowed: ALL,
            gives: Allowed::Ok,
            call: |c| {
                with_state(c, |c, state| {
                    let bytes = serialized(c, *state);
                    // SAFETY: a live instance, the bytes of one of its states and a writable handle.
                    unsafe { fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), state) }
                })
            },
        },
        Row {
            name: "fmi3GetDirectionalDerivative",
            allowed: INITIALIZED,
            gives: Allowed::Refused("providesDirectionalDerivatives=\"false\""),
            call: call!(|c| fmi3GetDirectionalDerivative(
                c,
                &vr::delta,
                1,
                &vr::x,
                1,
                &1.0,
                1,
                &mut 0.0,
                1
            )),
        },
        Row {
            name: "fmi3GetAdjointDerivative",
            allowed: INITIALIZED,
            gives: Allowed::Refused("providesAdjointDerivatives=\"false\""),
            call: call!(|c| fmi3GetAdjointDerivative(
                c,
                &vr::delta,
                1,
                &vr::x,
                1,
                &1.0,
                1,
                &mut 0.0,
                1
            )),
        },
        // Only for FMUs with structural parameters, clocks or Scheduled
        // Execution, or from Co-Simulation's Event Mode: none is the driver's.
        Row {
            name: "fmi3EnterConfigurationMode",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3EnterConfigurationMode(c)),
        },
        Row {
            name: "fmi3ExitConfigurationMode",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3ExitConfigurationMode(c)),
        },
        Row {
            name: "fmi3GetIntervalDecimal",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetIntervalDecimal(c, null(), 0, null_mut(), null_mut())),
        },
        Row {
            name: "fmi3GetIntervalFraction",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetIntervalFraction(
                c,
                null(),
                0,
                null_mut(),
                null_mut(),
                null_mut()
            )),
        },
        Row {
            name: "fmi3GetShiftDecimal",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetShiftDecimal(c, null(), 0, null_mut())),
        },
        Row {
            name: "fmi3GetShiftFraction",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3GetShiftFraction(c, null(), 0, null_mut(), null_mut())),
        },
        Row {
            name: "fmi3SetIntervalDecimal",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetIntervalDecimal(c, null(), 0, null())),
        },
        Row {
            name: "fmi3SetIntervalFraction",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetIntervalFraction(c, null(), 0, null(), null())),
        },
        Row {
            name: "fmi3SetShiftDecimal",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetShiftDecimal(c, null(), 0, null())),
        },
        Row {
            name: "fmi3SetShiftFraction",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3SetShiftFraction(c, null(), 0, null(), null())),
        },
        Row {
            name: "fmi3EnterStepMode",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3EnterStepMode(c)),
        },
        Row {
            name: "fmi3ActivateModelPartition",
            allowed: NONE,
            gives: Allowed::Ok,
            call: call!(|c| fmi3ActivateModelPartition(c, 0, 0.0)),
        },
        Row {
            name: "fmi3GetOutputDerivatives",
            allowed: STEPPED,
            gives: Allowed::Refused("maxOutputDerivativeOrder=\"0\""),
            call: call!(|c| fmi3GetOutputDerivatives(c, &vr::delta, 1, &1, &mut 0.0, 1)),
        },
        Row {
            name: "fmi3DoStep",
            allowed: &[StepComplete],
            gives: Allowed::Ok,
            call: call!(|c| fmi3DoStep(c, 0.0, 0.01, fmi3True, &mut 0, &mut 0, &mut 0, &mut 0.0)),
        },
        // Model Exchange.
        Row {
            name: "fmi3EnterEventMode",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3EnterEventMode(c)),
        },
        Row {
            name: "fmi3EvaluateDiscreteStates",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3EvaluateDiscreteStates(c)),
        },
        Row {
            name: "fmi3UpdateDiscreteStates",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3UpdateDiscreteStates(
                c, &mut 0, &mut 0, &mut 0, &mut 0, &mut 0, &mut 0.0
            )),
        },
        Row {
            name: "fmi3EnterContinuousTimeMode",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3EnterContinuousTimeMode(c)),
        },
        Row {
            name: "fmi3CompletedIntegratorStep",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3CompletedIntegratorStep(c, fmi3True, &mut 0, &mut 0)),
        },
        Row {
            name: "fmi3SetTime",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3SetTime(c, 0.0)),
        },
        Row {
            name: "fmi3SetContinuousStates",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3SetContinuousStates(c, null(), 0)),
        },
        Row {
            name: "fmi3GetContinuousStateDerivatives",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3GetContinuousStateDerivatives(c, null_mut(), 0)),
        },
        Row {
            name: "fmi3GetEventIndicators",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3GetEventIndicators(c, null_mut(), 0)),
        },
        Row {
            name: "fmi3GetContinuousStates",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3GetContinuousStates(c, null_mut(), 0)),
        },
        Row {
            name: "fmi3GetNominalsOfContinuousStates",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3GetNominalsOfContinuousStates(c, null_mut(), 0)),
        },
        Row {
            name: "fmi3GetNumberOfEventIndicators",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3GetNumberOfEventIndicators(c, &mut 0)),
        },
        Row {
            name: "fmi3GetNumberOfContinuousStates",
            allowed: NONE,
            gives: Allowed::ModelExchange,
            call: call!(|c| fmi3GetNumberOfContinuousStates(c, &mut 0)),
        },
    ];
    rows.extend(get_and_set!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32));
    rows.extend(get_and_set!(fmi3GetInt8, fmi3SetInt8, fmi3Int8));
    rows.extend(get_and_set!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8));
    rows.extend(get_and_set!(fmi3GetInt16, fmi3SetInt16, fmi3Int16));
    rows.extend(get_and_set!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16));
    rows.extend(get_and_set!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32));
    rows.extend(get_and_set!(fmi3GetInt64, fmi3SetInt64, fmi3Int64));
    rows.extend(get_and_set!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64));
    rows.extend(get_and_set!(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean));
    rows.extend(get_and_set!(fmi3GetString, fmi3SetString, fmi3String));
    rows
}

/// The size of the serialized state `state` of `c`.
fn serialized_size(c: fmi3Instance, state: fmi3FMUState) -> usize {
    let mut size = 0;
    // SAFETY: a live instance, one of its states and a writable size.
    let status = unsafe { fmi3SerializedFMUStateSize(c, state, &mut size) };
    assert_eq!(status, fmi3OK);
    size
}

/// The serialized bytes of the FMU state `state` of `c`.
fn serialized(c: fmi3Instance, state: fmi3FMUState) -> Vec<u8> {
    let mut bytes = vec![0; serialized_size(c, state)];
    // SAFETY: a live instance, one of its states and a buffer of its size.
    let status = unsafe { fmi3SerializeFMUState(c, state, bytes.as_mut_ptr(), bytes.len()) };
    assert_eq!(status, fmi3OK);
    bytes
}

#[test]
fn every_function_is_allowed_in_the_states_of_the_standard_and_refused_in_the_others() {
    let mut failures = Vec::new();
    for row in rows() {
        for state in State::ALL {
            let instance = Fmi3::in_state(state);
            let status = (row.call)(instance.c);
            let errors = instance.log.errors();
            let outcome = match row.gives {
                Allowed::ModelExchange => {
                    let expected = format!(
                        "{} is a Model Exchange function, and this instance was instantiated for Co-Simulation",
                        row.name
                    );
                    if status == fmi3Error && errors.iter().any(|m| m == &expected) {
                        Ok(())
                    } else {
                        Err(format!("{} in {state:?}: {status:?}, {errors:?}", row.name))
                    }
                }
                _ if !row.allowed.contains(&state) => {
                    if status == fmi3Error {
                        let allowed: Vec<&str> =
                            row.allowed.iter().map(|s| s.fmi3_name()).collect();
                        refused_in_state(&instance.log, row.name, state.fmi3_name(), &allowed)
                    } else {
                        Err(format!(
                            "{} in {state:?} gave {status:?}, not fmi3Error",
                            row.name
                        ))
                    }
                }
                Allowed::Ok if status == fmi3OK => Ok(()),
                Allowed::Refused(reason)
                    if status == fmi3Error && errors.iter().any(|m| m.contains(reason)) =>
                {
                    Ok(())
                }
                _ => Err(format!("{} in {state:?}: {status:?}, {errors:?}", row.name)),
            };
            if let Err(failure) = outcome {
                failures.push(failure);
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_table_holds_every_function_of_the_header_on_an_instance() {
    // fmi3Functions.h: 75 functions, of which fmi3GetVersion, the three
    // instantiation functions and fmi3FreeInstance take no instance.
    let rows = rows();
    assert_eq!(rows.len(), 75 - 5);
    let mut names: Vec<&str> = rows.iter().map(|row| row.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), rows.len());
    assert_eq!(fmu_test_kit::text(fmi3GetVersion()).as_deref(), Some("3.0"));
}

#[test]
fn only_co_simulation_is_instantiated_and_its_arguments_are_checked() {
    let refused = |reason: &str, instantiate: &dyn Fn(&Log) -> fmi3Instance| {
        let log = Log::default();
        let instance = instantiate(&log);
        assert!(instance.is_null(), "{reason}");
        let errors = log.errors();
        assert!(
            errors.iter().any(|m| m.contains(reason)),
            "{reason}: {errors:?}"
        );
    };
    let recorder = Some(common::fmi3_recorder());
    refused("Co-Simulation only", &|log| {
        // SAFETY: valid strings or null, and `log` outlives the call.
        unsafe {
            fmi3InstantiateModelExchange(
                c"driver".as_ptr(),
                GUID.as_ptr(),
                null(),
                fmi3False,
                fmi3False,
                environment(log),
                recorder,
            )
        }
    });
    refused("no Scheduled Execution", &|log| {
        // SAFETY: valid strings or null, and `log` outlives the call.
        unsafe {
            fmi3InstantiateScheduledExecution(
                c"driver".as_ptr(),
                GUID.as_ptr(),
                null(),
                fmi3False,
                fmi3False,
                environment(log),
                recorder,
                None,
                None,
                None,
            )
        }
    });
    refused("eventModeUsed = true", &|log| {
        common::instantiate3(log, GUID.as_ptr(), fmi3True)
    });
    refused("does not name this FMU", &|log| {
        common::instantiate3(
            log,
            c"{70c49fe2-0000-408d-b6b6-f508a488608c}".as_ptr(),
            fmi3False,
        )
    });
    refused("must not be null", &|log| {
        common::instantiate3(log, null(), fmi3False)
    });
    refused("intermediate variables", &|log| {
        // SAFETY: valid strings or null, and `log` outlives the call.
        unsafe {
            fmi3InstantiateCoSimulation(
                c"driver".as_ptr(),
                GUID.as_ptr(),
                null(),
                fmi3False,
                fmi3False,
                fmi3False,
                fmi3False,
                &vr::delta,
                1,
                environment(log),
                recorder,
                None,
            )
        }
    });
}

#[test]
fn null_freed_foreign_and_fmi2_instances_are_refused_without_being_read() {
    let live = Fmi3::new();
    let other_version = Fmi2::new();
    let freed = Fmi3::new().c;
    let mut foreign = [u64::MAX; 64];
    let foreign: fmi3Instance = foreign.as_mut_ptr().cast();
    for c in [null_mut(), freed, foreign, other_version.c] {
        // SAFETY: none of these is a live FMI 3.0 instance: each is refused
        // by its address before anything is read through it.
        unsafe {
            assert_eq!(fmi3ExitInitializationMode(c), fmi3Error);
            assert_eq!(fmi3GetFloat64(c, &vr::delta, 1, &mut 0.0, 1), fmi3Error);
            fmi3FreeInstance(c);
        }
    }
    live.drive_to(StepComplete);
    live.step(0.0, 0.01);
    other_version.drive_to(StepComplete);
    other_version.step(0.0, 0.01);
    // SAFETY: an FMI 3.0 instance is refused by FMI 2.0's functions alike.
    unsafe {
        assert_eq!(
            fmi2::fmi2Terminate(live.c),
            fmu_boundary::fmi2::types::fmi2Status::fmi2Error
        );
        fmi2::fmi2FreeInstance(live.c);
    }
    live.step(0.01, 0.01);
}

#[test]
fn counts_references_types_and_the_time_are_checked_naming_what_is_wrong() {
    let instance = Fmi3::in_state(StepComplete);
    let c = instance.c;
    let last_error = || instance.log.errors().last().cloned().unwrap_or_default();
    let mut values = [0.0; 2];
    // SAFETY: a live instance; every array is as long as announced, or null
    // and refused before it is read.
    unsafe {
        assert_eq!(
            fmi3GetFloat64(c, &vr::delta, 1, values.as_mut_ptr(), 2),
            fmi3Error
        );
        assert!(
            last_error().contains("nValues = 2 for 1 value references"),
            "{}",
            last_error()
        );
        assert_eq!(
            fmi3GetFloat64(c, null(), 1, values.as_mut_ptr(), 1),
            fmi3Error
        );
        assert!(
            last_error().contains("valueReferences is null"),
            "{}",
            last_error()
        );
        assert_eq!(fmi3GetFloat64(c, &vr::delta, 1, null_mut(), 1), fmi3Error);
        assert_eq!(
            fmi3GetFloat64(c, &12345, 1, values.as_mut_ptr(), 1),
            fmi3Error
        );
        assert!(last_error().contains("12345"), "{}", last_error());
        assert_eq!(
            fmi3GetFloat64(c, &vr::gear, 1, values.as_mut_ptr(), 1),
            fmi3Error
        );
        assert!(last_error().contains("gear"), "{}", last_error());
        assert_eq!(fmi3GetInt64(c, &vr::gear, 1, &mut 0, 1), fmi3Error);
        assert!(last_error().contains("Int32"), "{}", last_error());
        assert_eq!(fmi3GetFloat32(c, &vr::delta, 1, &mut 0.0, 1), fmi3Error);
        assert!(last_error().contains("Float64"), "{}", last_error());
        assert_eq!(fmi3SetInt32(c, &vr::gear, 1, &3, 1), fmi3Error);
        assert!(last_error().contains("output"), "{}", last_error());
        // The time reads as the FMU's time and is never set.
        assert_eq!(fmi3SetFloat64(c, &TIME, 1, &1.0, 1), fmi3Error);
        assert!(
            last_error().contains("independent variable"),
            "{}",
            last_error()
        );
    }
    instance.step(0.0, 0.01);
    instance.step(0.01, 0.01);
    assert_eq!(instance.reals(&[TIME, vr::v_target])[0], 0.02);
    // A negative speed is taken as 0, with a warning.
    // SAFETY: a live instance and one-element arrays.
    let status = unsafe { fmi3SetFloat64(c, &vr::v, 1, &-1.0, 1) };
    assert_eq!(status, fmi3Warning);
}

#[test]
fn a_step_reports_where_it_ended_and_the_outputs_are_those_of_the_specification() {
    let instance = Fmi3::new();
    // SAFETY: a live instance and one-element arrays.
    let status = unsafe { fmi3SetInt32(instance.c, &vr::gear_start, 1, &3, 1) };
    assert_eq!(status, fmi3OK);
    instance.set_car(-30.0, -0.5, 0.0, 0.0);
    instance.drive_to(StepComplete);
    assert_eq!(instance.integer(vr::gear), 3);
    let (mut event, mut terminate, mut early, mut last) = (fmi3True, fmi3True, fmi3True, f64::NAN);
    // SAFETY: a live instance and writable out-parameters.
    let status = unsafe {
        fmi3DoStep(
            instance.c,
            0.0,
            0.01,
            fmi3True,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    assert_eq!(status, fmi3OK);
    assert_eq!(
        (event, terminate, early, last),
        (fmi3False, fmi3False, fmi3False, 0.01)
    );
    // Half a metre right of the centre line, at rest: the steering turns
    // left at the rate limit, steering_rate h = 0.005 rad, with full pedal.
    let [delta, phi, f_b, _, e_lat, ..] = instance.reals(&REAL_OUTPUTS)[..] else {
        unreachable!()
    };
    assert!((delta - 0.005).abs() < 1e-15, "delta = {delta}");
    assert_eq!((phi, f_b), (1.0, 0.0));
    assert!((e_lat + 0.5).abs() < 1e-12, "e_lat = {e_lat}");
    // A null out-parameter is refused before the step is made.
    // SAFETY: a live instance; the null pointer is refused before it is written.
    let status = unsafe {
        fmi3DoStep(
            instance.c,
            0.01,
            0.01,
            fmi3True,
            null_mut(),
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    assert_eq!(status, fmi3Error);
    assert_eq!(instance.reals(&[TIME])[0], 0.01);
}

#[test]
fn a_deserialized_fmu_state_resumes_bit_for_bit_and_damaged_bytes_are_refused() {
    let (instance, mut car) = on_the_lane_change::<Fmi3>();
    drive(&instance, &mut car, 0.0, 120);
    let mut state: fmi3FMUState = null_mut();
    // SAFETY: a live instance and a writable handle.
    let status = unsafe { fmi3GetFMUState(instance.c, &mut state) };
    assert_eq!(status, fmi3OK);
    let car_then = car;
    let first = drive(&instance, &mut car, 1.2, 150);
    let bytes = serialized(instance.c, state);

    let (other, _) = on_the_lane_change::<Fmi3>();
    let deserialize = |bytes: &[u8]| {
        let mut target: fmi3FMUState = null_mut();
        // SAFETY: a live instance, `bytes.len()` readable bytes and a writable handle.
        let status =
            unsafe { fmi3DeserializeFMUState(other.c, bytes.as_ptr(), bytes.len(), &mut target) };
        (status, target)
    };
    for i in 0..bytes.len() {
        let mut corrupted = bytes.clone();
        corrupted[i] = corrupted[i].wrapping_add(1);
        assert_eq!(deserialize(&corrupted).0, fmi3Error, "byte {i} changed");
    }
    for length in 0..bytes.len() {
        assert_eq!(
            deserialize(&bytes[..length]).0,
            fmi3Error,
            "truncated to {length}"
        );
    }
    let (status, copy) = deserialize(&bytes);
    assert_eq!(status, fmi3OK);
    // SAFETY: the other instance's own state.
    let status = unsafe { fmi3SetFMUState(other.c, copy) };
    assert_eq!(status, fmi3OK);
    let mut car_elsewhere = car_then;
    assert_eq!(drive(&other, &mut car_elsewhere, 1.2, 150), first);
    // An FMI 2.0 instance reads the same bytes: the state is the core's.
    let fmi2_instance = Fmi2::new();
    let mut fmi2_state = null_mut();
    // SAFETY: a live FMI 2.0 instance, the bytes and a writable handle.
    let status = unsafe {
        fmi2::fmi2DeSerializeFMUstate(
            fmi2_instance.c,
            bytes.as_ptr().cast(),
            bytes.len(),
            &mut fmi2_state,
        )
    };
    assert_eq!(status, fmu_boundary::fmi2::types::fmi2Status::fmi2OK);
}

#[test]
fn two_instances_on_two_threads_drive_the_lane_change_to_the_same_bits() {
    let (_, car) = common::lane_change_on_two_threads::<Fmi3>();
    // The stand-in went through the lane change: past section 5's start.
    assert!(car.x > 95.0, "{car:?}");
}
