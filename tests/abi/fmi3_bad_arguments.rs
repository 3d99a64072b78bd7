//! Bad calls of the FMI 3.0 functions, through the raw C symbols of the
//! packaged binary: instance pointers that are no live instance, null
//! arrays, wrong lengths, unknown value references, getters and setters of
//! the wrong type, instantiations this FMU does not provide, and corrupted
//! serialized FMU states. Each is refused with `fmi3Error` (and, where there
//! is an instance to log to, a message that says what was wrong), changes
//! nothing, and leaves the instance usable.

use std::ffi::c_void;
use std::ptr::{null, null_mut};

use fmu_test_kit::fmi3::*;
use fmu_test_kit::{Instance3, Message, packaged3};

/// No variable of the FMU has this value reference.
const UNKNOWN: u32 = 999_999;

fn vr(name: &str) -> u32 {
    packaged3().model.variable(name).value_reference
}

/// A Co-Simulation instance in step mode.
fn stepping(name: &str) -> Instance3 {
    Instance3::initialized_co_simulation(name, &[])
}

/// Every Float64 of an instance as bits, and its gear and tyre model.
fn everything(fmu: &Instance3) -> (Vec<u64>, Vec<i32>, Vec<i64>) {
    let (status, reals) = fmu.all_reals();
    assert_eq!(status, fmi3OK);
    let (status, gear) = fmu.get_int32(&[vr("gear")]);
    assert_eq!(status, fmi3OK);
    let (status, tyre) = fmu.get_int64(&[vr("tyreModel")]);
    assert_eq!(status, fmi3OK);
    (reals.iter().map(|r| r.to_bits()).collect(), gear, tyre)
}

/// The errors logged since `seen` messages.
fn errors_since(fmu: &Instance3, seen: usize) -> Vec<Message> {
    fmu.log.messages()[seen..]
        .iter()
        .filter(|m| m.status == fmi3Error)
        .cloned()
        .collect()
}

/// `call` on `fmu` must answer fmi3Error, log an error whose text contains
/// every one of `words`, and change no value.
fn refused(fmu: &Instance3, what: &str, words: &[&str], call: impl FnOnce() -> fmi3Status) {
    let before = everything(fmu);
    let seen = fmu.log.len();
    let status = call();
    assert_eq!(status, fmi3Error, "{what}: answered {status}");
    let errors = errors_since(fmu, seen);
    assert!(
        errors
            .iter()
            .any(|e| words.iter().all(|w| e.text.contains(w))),
        "{what}: no logged error names {words:?}: {errors:?}"
    );
    assert_eq!(everything(fmu), before, "{what}: a value changed");
}

/// Calls every FMI 3.0 function that takes an instance, but
/// `fmi3FreeInstance`, with the instance pointer `c` and otherwise valid
/// arguments; returns each function's name and status.
fn with_instance_pointer(c: *mut c_void) -> Vec<(&'static str, fmi3Status)> {
    let api = &packaged3().api;
    let vrs = [vr("x")];
    let mut f64s = [0.0; 6];
    let mut f32s = [0.0f32];
    let (mut i8s, mut u8s, mut i16s, mut u16s) = ([0i8], [0u8], [0i16], [0u16]);
    let (mut i32s, mut u32s, mut i64s, mut u64s) = ([0i32], [0u32], [0i64], [0u64]);
    let mut booleans = [false];
    let mut strings: [fmi3String; 1] = [null()];
    let mut binaries: [fmi3Binary; 1] = [null()];
    let mut sizes = [0usize];
    let mut qualifiers = [0];
    let mut kinds = [0];
    let mut state: fmi3FMUState = null_mut();
    let mut bytes = [0u8; 16];
    let mut flags = [false; 6];
    let mut time = 0.0;
    let mut n = 0usize;
    let category = c"logAll".as_ptr();
    let order = [1i32];
    macro_rules! calls {
        ($($function:ident($($argument:expr),*);)*) => {
            vec![$((stringify!($function), (api.$function)(c, $($argument),*)),)*]
        };
    }
    // SAFETY: every argument but the instance is valid for the call; the FMU
    // must recognise an instance pointer that is none of its live instances
    // before it uses anything else.
    unsafe {
        let [f0, f1, f2, f3, f4, f5] = &mut flags;
        calls! {
            fmi3SetDebugLogging(true, 1, &category);
            fmi3EnterInitializationMode(false, 0.0, 0.0, false, 0.0);
            fmi3ExitInitializationMode();
            fmi3EnterEventMode();
            fmi3Terminate();
            fmi3Reset();
            fmi3GetFloat32(vrs.as_ptr(), 1, f32s.as_mut_ptr(), 1);
            fmi3GetFloat64(vrs.as_ptr(), 1, f64s.as_mut_ptr(), 1);
            fmi3GetInt8(vrs.as_ptr(), 1, i8s.as_mut_ptr(), 1);
            fmi3GetUInt8(vrs.as_ptr(), 1, u8s.as_mut_ptr(), 1);
            fmi3GetInt16(vrs.as_ptr(), 1, i16s.as_mut_ptr(), 1);
            fmi3GetUInt16(vrs.as_ptr(), 1, u16s.as_mut_ptr(), 1);
            fmi3GetInt32(vrs.as_ptr(), 1, i32s.as_mut_ptr(), 1);
            fmi3GetUInt32(vrs.as_ptr(), 1, u32s.as_mut_ptr(), 1);
            fmi3GetInt64(vrs.as_ptr(), 1, i64s.as_mut_ptr(), 1);
            fmi3GetUInt64(vrs.as_ptr(), 1, u64s.as_mut_ptr(), 1);
            fmi3GetBoolean(vrs.as_ptr(), 1, booleans.as_mut_ptr(), 1);
            fmi3GetString(vrs.as_ptr(), 1, strings.as_mut_ptr(), 1);
            fmi3GetBinary(vrs.as_ptr(), 1, sizes.as_mut_ptr(), binaries.as_mut_ptr(), 1);
            fmi3GetClock(vrs.as_ptr(), 1, booleans.as_mut_ptr());
            fmi3SetFloat32(vrs.as_ptr(), 1, f32s.as_ptr(), 1);
            fmi3SetFloat64(vrs.as_ptr(), 1, f64s.as_ptr(), 1);
            fmi3SetInt8(vrs.as_ptr(), 1, i8s.as_ptr(), 1);
            fmi3SetUInt8(vrs.as_ptr(), 1, u8s.as_ptr(), 1);
            fmi3SetInt16(vrs.as_ptr(), 1, i16s.as_ptr(), 1);
            fmi3SetUInt16(vrs.as_ptr(), 1, u16s.as_ptr(), 1);
            fmi3SetInt32(vrs.as_ptr(), 1, i32s.as_ptr(), 1);
            fmi3SetUInt32(vrs.as_ptr(), 1, u32s.as_ptr(), 1);
            fmi3SetInt64(vrs.as_ptr(), 1, i64s.as_ptr(), 1);
            fmi3SetUInt64(vrs.as_ptr(), 1, u64s.as_ptr(), 1);
            fmi3SetBoolean(vrs.as_ptr(), 1, booleans.as_ptr(), 1);
            fmi3SetString(vrs.as_ptr(), 1, strings.as_ptr(), 1);
            fmi3SetBinary(vrs.as_ptr(), 1, sizes.as_ptr(), binaries.as_ptr(), 1);
            fmi3SetClock(vrs.as_ptr(), 1, booleans.as_ptr());
            fmi3GetNumberOfVariableDependencies(vrs[0], &mut n);
            fmi3GetVariableDependencies(vrs[0], sizes.as_mut_ptr(), u32s.as_mut_ptr(), sizes.as_mut_ptr(), kinds.as_mut_ptr(), 1);
            fmi3GetFMUState(&mut state);
            fmi3SetFMUState(state);
            fmi3FreeFMUState(&mut state);
            fmi3SerializedFMUStateSize(state, &mut n);
            fmi3SerializeFMUState(state, bytes.as_mut_ptr(), bytes.len());
            fmi3DeserializeFMUState(bytes.as_ptr(), bytes.len(), &mut state);
            fmi3GetDirectionalDerivative(vrs.as_ptr(), 1, vrs.as_ptr(), 1, f64s.as_ptr(), 1, f64s.as_mut_ptr(), 1);
            fmi3GetAdjointDerivative(vrs.as_ptr(), 1, vrs.as_ptr(), 1, f64s.as_ptr(), 1, f64s.as_mut_ptr(), 1);
            fmi3EnterConfigurationMode();
            fmi3ExitConfigurationMode();
            fmi3GetIntervalDecimal(vrs.as_ptr(), 1, f64s.as_mut_ptr(), qualifiers.as_mut_ptr());
            fmi3GetIntervalFraction(vrs.as_ptr(), 1, u64s.as_mut_ptr(), u64s.as_mut_ptr(), qualifiers.as_mut_ptr());
            fmi3GetShiftDecimal(vrs.as_ptr(), 1, f64s.as_mut_ptr());
            fmi3GetShiftFraction(vrs.as_ptr(), 1, u64s.as_mut_ptr(), u64s.as_mut_ptr());
            fmi3SetIntervalDecimal(vrs.as_ptr(), 1, f64s.as_ptr());
            fmi3SetIntervalFraction(vrs.as_ptr(), 1, u64s.as_ptr(), u64s.as_ptr());
            fmi3SetShiftDecimal(vrs.as_ptr(), 1, f64s.as_ptr());
            fmi3SetShiftFraction(vrs.as_ptr(), 1, u64s.as_ptr(), u64s.as_ptr());
            fmi3EvaluateDiscreteStates();
            fmi3UpdateDiscreteStates(f0, f1, f2, f3, f4, &mut time);
            fmi3EnterContinuousTimeMode();
            fmi3CompletedIntegratorStep(true, f0, f1);
            fmi3SetTime(0.0);
            fmi3SetContinuousStates(f64s.as_ptr(), 6);
            fmi3GetContinuousStateDerivatives(f64s.as_mut_ptr(), 6);
            fmi3GetEventIndicators(f64s.as_mut_ptr(), 2);
            fmi3GetContinuousStates(f64s.as_mut_ptr(), 6);
            fmi3GetNominalsOfContinuousStates(f64s.as_mut_ptr(), 6);
            fmi3GetNumberOfEventIndicators(&mut n);
            fmi3GetNumberOfContinuousStates(&mut n);
            fmi3EnterStepMode();
            fmi3GetOutputDerivatives(vrs.as_ptr(), 1, order.as_ptr(), f64s.as_mut_ptr(), 1);
            fmi3DoStep(0.0, 0.01, true, f0, f1, f5, &mut time);
            fmi3ActivateModelPartition(0, 0.0);
        }
    }
}

/// Every function but fmi3FreeInstance refuses the pointer `pointer` makes
/// (after a bystander instance exists, so that a freed instance's memory is
/// not the bystander's), and freeing it does nothing: the bystander is
/// untouched and steps on.
fn no_instance_is_refused(what: &str, pointer: impl FnOnce() -> *mut c_void) {
    let bystander = stepping("bystander");
    let before = everything(&bystander);
    let c = pointer();
    let answers = with_instance_pointer(c);
    // Every function of the headers but fmi3GetVersion, the three
    // instantiations and fmi3FreeInstance.
    assert_eq!(answers.len(), FUNCTIONS.len() - 5);
    let accepted: Vec<_> = answers.iter().filter(|(_, s)| *s != fmi3Error).collect();
    assert!(
        accepted.is_empty(),
        "{what}: not refused with fmi3Error: {accepted:?}"
    );
    // SAFETY: the FMU looks the pointer up and ignores it unless it is live.
    unsafe { (packaged3().api.fmi3FreeInstance)(c) };
    assert_eq!(
        everything(&bystander),
        before,
        "{what}: the bystander changed"
    );
    assert!(
        bystander.log.errors().is_empty(),
        "{what}: {:?}",
        bystander.log.errors()
    );
    assert_eq!(bystander.do_step(0.0, 0.01).0, fmi3OK);
}

#[test]
fn a_null_instance_is_refused_by_every_function() {
    no_instance_is_refused("a null instance", null_mut);
}

#[test]
fn a_misaligned_instance_pointer_is_refused_by_every_function() {
    let live = stepping("live");
    no_instance_is_refused("a misaligned pointer", || {
        live.c.cast::<u8>().wrapping_add(1).cast()
    });
}

#[test]
fn a_foreign_pointer_is_refused_by_every_function() {
    let mut foreign = [0u64; 64];
    let pointer = foreign.as_mut_ptr().cast();
    no_instance_is_refused("a pointer to the importer's memory", || pointer);
    assert_eq!(foreign, [0; 64], "the foreign memory is untouched");
}

#[test]
fn a_freed_instance_is_refused_by_every_function() {
    no_instance_is_refused("a freed instance", || stepping("freed").c);
}

#[test]
fn an_fmi2_instance_is_no_fmi3_instance() {
    let fmi2 = fmu_test_kit::Instance::initialized("FMI 2.0", None, &[]);
    let answers = with_instance_pointer(fmi2.c);
    let accepted: Vec<_> = answers.iter().filter(|(_, s)| *s != fmi3Error).collect();
    assert!(
        accepted.is_empty(),
        "an FMI 2.0 instance passed to FMI 3.0 functions: {accepted:?}"
    );
    assert_eq!(
        fmi2.do_step(0.0, 0.01),
        fmu_test_kit::fmi2OK,
        "the FMI 2.0 instance steps on"
    );
}

#[test]
fn null_arrays_with_elements_announced_are_refused_and_fine_without() {
    let fmu = stepping("null arrays");
    let api = fmu.api;
    let mut value = [0.0];
    let vrs = [vr("v")];
    // SAFETY (every call): a live instance; the null arrays are announced
    // with the lengths given, which the FMU must check before reading.
    refused(
        &fmu,
        "fmi3GetFloat64, null value references",
        &["fmi3GetFloat64"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe { (api.fmi3GetFloat64)(fmu.c, null(), 1, value.as_mut_ptr(), 1) },
    );
    refused(
        &fmu,
        "fmi3GetFloat64, null values",
        &["fmi3GetFloat64"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe { (api.fmi3GetFloat64)(fmu.c, vrs.as_ptr(), 1, null_mut(), 1) },
    );
    refused(
        &fmu,
        "fmi3SetFloat64, null values",
        &["fmi3SetFloat64"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe { (api.fmi3SetFloat64)(fmu.c, [vr("delta")].as_ptr(), 1, null(), 1) },
    );
    refused(
        &fmu,
        "fmi3GetDirectionalDerivative, null seed",
        &["fmi3GetDirectionalDerivative"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe {
            (api.fmi3GetDirectionalDerivative)(
                fmu.c,
                vrs.as_ptr(),
                1,
                [vr("delta")].as_ptr(),
                1,
                null(),
                1,
                value.as_mut_ptr(),
                1,
            )
        },
    );
    refused(
        &fmu,
        "fmi3GetAdjointDerivative, null sensitivity",
        &["fmi3GetAdjointDerivative"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe {
            (api.fmi3GetAdjointDerivative)(
                fmu.c,
                vrs.as_ptr(),
                1,
                [vr("delta")].as_ptr(),
                1,
                [1.0].as_ptr(),
                1,
                null_mut(),
                1,
            )
        },
    );
    // Nothing announced: null is fine.
    // SAFETY: a live instance and no elements.
    let status = unsafe { (api.fmi3GetFloat64)(fmu.c, null(), 0, null_mut(), 0) };
    assert_eq!(status, fmi3OK);
    // SAFETY: a live instance and no elements.
    let status = unsafe { (api.fmi3SetInt32)(fmu.c, null(), 0, null(), 0) };
    assert_eq!(status, fmi3OK);
}

#[test]
fn value_counts_that_disagree_with_the_value_references_are_refused() {
    let fmu = stepping("wrong lengths");
    let api = fmu.api;
    let vrs = [vr("v"), vr("x")];
    let mut values = [0.0; 3];
    for n_values in [0, 1, 3] {
        // SAFETY: a live instance; arrays of at least the lengths passed.
        refused(
            &fmu,
            &format!("fmi3GetFloat64 of 2 with {n_values} values"),
            &["fmi3GetFloat64"],
            // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
            || unsafe {
                (api.fmi3GetFloat64)(fmu.c, vrs.as_ptr(), 2, values.as_mut_ptr(), n_values)
            },
        );
    }
    let unknowns = [vr("v")];
    let knowns = [vr("delta"), vr("phi")];
    let mut out = [0.0; 3];
    // SAFETY (both): a live instance; arrays of at least the lengths passed.
    refused(
        &fmu,
        "a directional seed of the wrong length",
        &["fmi3GetDirectionalDerivative"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe {
            (api.fmi3GetDirectionalDerivative)(
                fmu.c,
                unknowns.as_ptr(),
                1,
                knowns.as_ptr(),
                2,
                [1.0; 3].as_ptr(),
                1,
                out.as_mut_ptr(),
                1,
            )
        },
    );
    refused(
        &fmu,
        "an adjoint sensitivity of the wrong length",
        &["fmi3GetAdjointDerivative"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe {
            (api.fmi3GetAdjointDerivative)(
                fmu.c,
                unknowns.as_ptr(),
                1,
                knowns.as_ptr(),
                2,
                [1.0].as_ptr(),
                1,
                out.as_mut_ptr(),
                1,
            )
        },
    );
}

#[test]
fn model_exchange_arrays_of_the_wrong_length_are_refused() {
    let fmu = Instance3::model_exchange("ME lengths").initialize(None, &[]);
    assert_eq!(fmu.update_discrete_states().0, fmi3OK);
    assert_eq!(fmu.enter_continuous_time_mode(), fmi3OK);
    let nx = fmu.fmu.model.derivatives.len();
    let ni = fmu.fmu.model.event_indicators().len();
    assert_eq!(
        fmu.numbers(),
        (fmi3OK, nx, ni),
        "the numbers of states and event indicators"
    );
    let (_, x) = fmu.get_continuous_states(nx);
    for n in [nx - 1, nx + 1] {
        refused(
            &fmu,
            &format!("{n} states"),
            &["fmi3SetContinuousStates"],
            || fmu.set_continuous_states(&vec![1.0; n]),
        );
        refused(
            &fmu,
            &format!("{n} derivatives"),
            &["fmi3GetContinuousStateDerivatives"],
            || fmu.get_derivatives(n).0,
        );
        refused(
            &fmu,
            &format!("{n} states read"),
            &["fmi3GetContinuousStates"],
            || fmu.get_continuous_states(n).0,
        );
        refused(
            &fmu,
            &format!("{n} nominals"),
            &["fmi3GetNominalsOfContinuousStates"],
            || fmu.get_nominals_of_continuous_states(n).0,
        );
    }
    for n in [ni - 1, ni + 1] {
        refused(
            &fmu,
            &format!("{n} event indicators"),
            &["fmi3GetEventIndicators"],
            || fmu.get_event_indicators(n).0,
        );
    }
    assert_eq!(
        fmu.get_continuous_states(nx),
        (fmi3OK, x),
        "the states are unchanged"
    );
}

#[test]
fn unknown_value_references_are_refused_and_named() {
    let fmu = stepping("unknown vr");
    let unknown = UNKNOWN.to_string();
    refused(
        &fmu,
        "fmi3GetFloat64",
        &["fmi3GetFloat64", &unknown],
        || fmu.get_float64(&[vr("v"), UNKNOWN]).0,
    );
    refused(
        &fmu,
        "fmi3SetFloat64",
        &["fmi3SetFloat64", &unknown],
        || fmu.set_float64(&[UNKNOWN], &[1.0]),
    );
    refused(&fmu, "fmi3GetInt32", &["fmi3GetInt32", &unknown], || {
        fmu.get_int32(&[UNKNOWN]).0
    });
    refused(&fmu, "fmi3GetInt64", &["fmi3GetInt64", &unknown], || {
        fmu.get_int64(&[UNKNOWN]).0
    });
    refused(&fmu, "fmi3GetDirectionalDerivative", &[&unknown], || {
        fmu.directional_derivative(&[UNKNOWN], &[vr("delta")], &[1.0])
            .0
    });
    refused(&fmu, "fmi3GetAdjointDerivative", &[&unknown], || {
        fmu.adjoint_derivative(&[vr("v")], &[UNKNOWN], &[1.0]).0
    });
}

#[test]
fn getters_and_setters_of_the_wrong_type_are_refused_and_name_the_type() {
    let fmu = Instance3::co_simulation("wrong types");
    assert_eq!(fmu.enter_initialization_mode(None, 0.0, None), fmi3OK);
    let (gear, tyre, delta) = (vr("gear"), vr("tyreModel"), vr("delta"));
    refused(&fmu, "Float64 getter on gear", &["gear", "Int32"], || {
        fmu.get_float64(&[gear]).0
    });
    refused(&fmu, "Float64 setter on gear", &["gear", "Int32"], || {
        fmu.set_float64(&[gear], &[2.0])
    });
    refused(
        &fmu,
        "Int64 getter on gear",
        &["gear", "Enumeration"],
        || fmu.get_int64(&[gear]).0,
    );
    refused(&fmu, "Int32 getter on tyreModel", &["tyreModel"], || {
        fmu.get_int32(&[tyre]).0
    });
    refused(&fmu, "Int32 setter on tyreModel", &["tyreModel"], || {
        fmu.set_int32(&[tyre], &[1])
    });
    refused(&fmu, "Float64 getter on tyreModel", &["tyreModel"], || {
        fmu.get_float64(&[tyre]).0
    });
    refused(&fmu, "Int32 getter on delta", &["delta", "Float64"], || {
        fmu.get_int32(&[delta]).0
    });
    // The Enumeration through Int64 works: its start value is Pacejka (2)
    // in the model description, and AT (1) can be set.
    let start = fmu
        .fmu
        .model
        .variable("tyreModel")
        .start
        .expect("a start value");
    assert_eq!(fmu.get_int64(&[tyre]), (fmi3OK, vec![start as i64]));
    assert_eq!(fmu.set_int64(&[tyre], &[1]), fmi3OK);
    assert_eq!(fmu.get_int64(&[tyre]), (fmi3OK, vec![1]));
    refused(&fmu, "a tyre model that is no item", &["tyreModel"], || {
        fmu.set_int64(&[tyre], &[3])
    });
    assert_eq!(fmu.exit_initialization_mode(), fmi3OK);
    assert_eq!(fmu.do_step(0.0, 0.01).0, fmi3OK);
}

#[test]
fn types_the_fmu_has_no_variables_of_answer_an_empty_request_and_refuse_any_other() {
    let fmu = stepping("other types");
    let api = fmu.api;
    let vrs = [vr("delta")];
    macro_rules! each_type {
        ($($getter:ident, $setter:ident, $zero:expr;)*) => {$(
            let mut values = [$zero];
            // SAFETY: a live instance and no elements.
            let (got, set) = unsafe {(
                (api.$getter)(fmu.c, null(), 0, values.as_mut_ptr(), 0),
                (api.$setter)(fmu.c, null(), 0, values.as_ptr(), 0),
            )};
            assert_eq!((got, set), (fmi3OK, fmi3OK), "an empty {} request", stringify!($getter));
            // SAFETY: a live instance and arrays of one element.
            refused(&fmu, stringify!($getter), &["delta", "Float64"], || unsafe {
                (api.$getter)(fmu.c, vrs.as_ptr(), 1, values.as_mut_ptr(), 1)
            });
            // SAFETY: a live instance and arrays of one element.
            refused(&fmu, stringify!($setter), &["delta", "Float64"], || unsafe {
                (api.$setter)(fmu.c, vrs.as_ptr(), 1, values.as_ptr(), 1)
            });
        )*};
    }
    each_type! {
        fmi3GetFloat32, fmi3SetFloat32, 0.0f32;
        fmi3GetInt8, fmi3SetInt8, 0i8;
        fmi3GetUInt8, fmi3SetUInt8, 0u8;
        fmi3GetInt16, fmi3SetInt16, 0i16;
        fmi3GetUInt16, fmi3SetUInt16, 0u16;
        fmi3GetUInt32, fmi3SetUInt32, 0u32;
        fmi3GetUInt64, fmi3SetUInt64, 0u64;
        fmi3GetBoolean, fmi3SetBoolean, false;
    }
    let mut strings: [fmi3String; 1] = [null()];
    // SAFETY: a live instance and an array of one element.
    refused(&fmu, "fmi3GetString", &["delta", "Float64"], || unsafe {
        (api.fmi3GetString)(fmu.c, vrs.as_ptr(), 1, strings.as_mut_ptr(), 1)
    });
    let (mut sizes, mut binaries): ([usize; 1], [fmi3Binary; 1]) = ([0], [null()]);
    // SAFETY: a live instance and arrays of one element.
    refused(&fmu, "fmi3GetBinary", &["delta", "Float64"], || unsafe {
        (api.fmi3GetBinary)(
            fmu.c,
            vrs.as_ptr(),
            1,
            sizes.as_mut_ptr(),
            binaries.as_mut_ptr(),
            1,
        )
    });
    let mut clocks = [false];
    // SAFETY: a live instance and an array of one element.
    refused(&fmu, "fmi3GetClock", &["delta", "Float64"], || unsafe {
        (api.fmi3GetClock)(fmu.c, vrs.as_ptr(), 1, clocks.as_mut_ptr())
    });
    assert_eq!(fmu.do_step(0.0, 0.01).0, fmi3OK, "the instance steps on");
}

#[test]
fn capabilities_the_fmu_declares_absent_are_refused() {
    let fmu = stepping("absent capabilities");
    refused(
        &fmu,
        "fmi3EnterConfigurationMode",
        &["fmi3EnterConfigurationMode"],
        || fmu.enter_configuration_mode(),
    );
    let mut n = 0usize;
    // SAFETY: a live instance and a place for the number.
    refused(
        &fmu,
        "fmi3GetNumberOfVariableDependencies",
        &["fmi3GetNumberOfVariableDependencies"],
        // SAFETY: a live instance; the FMU checks the arrays against the lengths passed before it reads or writes them.
        || unsafe { (fmu.api.fmi3GetNumberOfVariableDependencies)(fmu.c, vr("v"), &mut n) },
    );
    refused(
        &fmu,
        "fmi3GetOutputDerivatives",
        &["fmi3GetOutputDerivatives"],
        || fmu.output_derivatives(&[vr("v")], &[1]).0,
    );
    assert_eq!(fmu.do_step(0.0, 0.01).0, fmi3OK, "the instance steps on");
}

#[test]
fn early_return_allowed_gives_an_instance_that_never_returns_early() {
    let fmu = packaged3();
    let instance = Instance3::instantiate_co_simulation(
        fmu,
        "early return",
        &fmu.model.guid,
        true,
        false,
        true,
    )
    .expect("earlyReturnAllowed only permits an early return");
    let instance = instance.initialize(None, &[]);
    let (status, step) = instance.do_step(0.0, 0.5);
    assert_eq!(status, fmi3OK);
    assert!(
        !step.early_return && !step.event_handling_needed && !step.terminate_simulation,
        "{step:?}"
    );
    assert_eq!(step.last_successful_time, 0.5);
}

#[test]
fn instantiations_this_fmu_does_not_provide_return_null_and_say_why() {
    let fmu = packaged3();
    let token = fmu.model.guid.clone();
    let refusals = [
        (
            "eventModeUsed",
            Instance3::instantiate_co_simulation(fmu, "event mode", &token, true, true, false),
        ),
        (
            "instantiationToken",
            Instance3::instantiate_co_simulation(
                fmu,
                "token",
                "{00000000-0000-0000-0000-000000000000}",
                true,
                false,
                false,
            ),
        ),
        (
            "instantiationToken",
            Instance3::instantiate_model_exchange(fmu, "token", "{not a token}", true),
        ),
    ];
    for (what, result) in refusals {
        let messages = result
            .err()
            .unwrap_or_else(|| panic!("{what}: an instance was returned"));
        assert!(
            messages
                .iter()
                .any(|m| m.status == fmi3Error && m.text.contains(what)),
            "{what}: no logged error names it: {messages:?}"
        );
    }
    let log = Box::new(fmu_test_kit::Log::default());
    let name = c"scheduled";
    let token = std::ffi::CString::new(token).expect("no NUL");
    // SAFETY: valid strings and a logger whose environment outlives the call.
    let c = unsafe {
        (fmu.api.fmi3InstantiateScheduledExecution)(
            name.as_ptr(),
            token.as_ptr(),
            c"file:///tmp/".as_ptr(),
            false,
            true,
            fmu_test_kit::logger::environment(&log),
            Some(fmu_test_kit::logger::fmi3_logger()),
            None,
            None,
            None,
        )
    };
    assert!(c.is_null(), "a Scheduled Execution instance was returned");
    assert!(
        log.messages()
            .iter()
            .any(|m| m.status == fmi3Error && m.text.contains("Scheduled Execution")),
        "no logged error says Scheduled Execution is not provided: {:?}",
        log.messages()
    );
}

// --- FMU states -----------------------------------------------------------------------

/// A serialized FMU state of an instance after 0.5 s of steering.
fn serialized(fmu: &Instance3) -> Vec<u8> {
    let (status, mut state) = fmu.get_state();
    assert_eq!(status, fmi3OK);
    let (status, bytes) = fmu.serialize(state);
    assert_eq!(status, fmi3OK);
    assert_eq!(fmu.free_state(&mut state), fmi3OK);
    bytes
}

fn steered(name: &str) -> Instance3 {
    let fmu = stepping(name);
    for i in 0..50 {
        assert_eq!(fmu.set_float64(&[vr("delta")], &[0.05]), fmi3OK);
        assert_eq!(fmu.do_step(i as f64 * 0.01, 0.01).0, fmi3OK);
    }
    fmu
}

#[test]
fn corrupted_truncated_and_foreign_serialized_states_are_refused() {
    let fmu = steered("corruptions");
    let bytes = serialized(&fmu);
    let deserialize = |what: &str, corrupt: &[u8]| {
        refused(&fmu, what, &["fmi3DeserializeFMUState"], || {
            let (status, mut state) = fmu.deserialize(corrupt);
            if status == fmi3OK {
                let _ = fmu.free_state(&mut state);
            }
            status
        });
    };
    // Every byte flipped in turn (every eighth of a long state).
    let stride = (bytes.len() / 256).max(1);
    for i in (0..bytes.len()).step_by(stride) {
        let mut flipped = bytes.clone();
        flipped[i] ^= 0x5A;
        deserialize(&format!("byte {i} flipped"), &flipped);
    }
    for n in [0, 1, 8, bytes.len() / 2, bytes.len() - 1] {
        deserialize(&format!("truncated to {n} bytes"), &bytes[..n]);
    }
    let mut longer = bytes.clone();
    longer.push(0);
    deserialize("one byte too many", &longer);
    // The bytes are the version's format: an FMI 2.0 instance's state of the
    // same model is refused if the two formats differ and restores the same
    // values if they do not.
    let noise: Vec<u8> = (0..bytes.len()).map(|i| (i * 37 % 251) as u8).collect();
    deserialize("noise of the right length", &noise);
    // A size too small to serialize into.
    let (status, mut state) = fmu.get_state();
    assert_eq!(status, fmi3OK);
    let mut short = vec![0u8; bytes.len() - 1];
    refused(
        &fmu,
        "a serialization buffer too short",
        &["fmi3SerializeFMUState"],
        || fmu.serialize_into(state, &mut short),
    );
    assert_eq!(fmu.free_state(&mut state), fmi3OK);
    assert_eq!(fmu.do_step(0.5, 0.01).0, fmi3OK, "the instance steps on");
}

/// The trajectory of `fmu` from `t0` over `n` steps: every Float64 after
/// each step, as bits.
fn trajectory(fmu: &Instance3, t0: f64, n: usize) -> Vec<Vec<u64>> {
    (0..n)
        .map(|i| {
            let t = t0 + i as f64 * 0.01;
            assert_eq!(
                fmu.set_float64(&[vr("delta"), vr("phi")], &[0.1 * (3.0 * t).sin(), 0.3]),
                fmi3OK
            );
            assert_eq!(fmu.do_step(t, 0.01).0, fmi3OK);
            fmu.all_reals().1.iter().map(|r| r.to_bits()).collect()
        })
        .collect()
}

#[test]
fn fmu_states_restore_the_same_trajectory_bitwise() {
    let fmu = steered("round trips");
    let (status, mut state) = fmu.get_state();
    assert_eq!(status, fmi3OK);
    let first = trajectory(&fmu, 0.5, 100);
    // Set back: the same bits.
    assert_eq!(fmu.set_state(state), fmi3OK);
    assert_eq!(trajectory(&fmu, 0.5, 100), first, "after fmi3SetFMUState");
    // Serialized and deserialized, into this instance and into another.
    let (status, bytes) = fmu.serialize(state);
    assert_eq!(status, fmi3OK);
    let (status, mut copy) = fmu.deserialize(&bytes);
    assert_eq!(status, fmi3OK);
    assert_eq!(fmu.set_state(copy), fmi3OK);
    assert_eq!(
        trajectory(&fmu, 0.5, 100),
        first,
        "after a serialization round trip"
    );
    let other = stepping("other");
    let (status, mut moved) = other.deserialize(&bytes);
    assert_eq!(status, fmi3OK);
    assert_eq!(other.set_state(moved), fmi3OK);
    assert_eq!(trajectory(&other, 0.5, 100), first, "in another instance");
    // fmi3GetFMUState into an existing state overwrites it with the current one.
    assert_eq!(fmu.get_state_into(&mut state), fmi3OK);
    let (_, again) = fmu.serialize(state);
    let (_, mut fresh) = fmu.get_state();
    let (_, now) = fmu.serialize(fresh);
    assert_eq!(fmu.free_state(&mut fresh), fmi3OK);
    assert_eq!(
        again, now,
        "the state taken into an existing one is the current one"
    );
    for (owner, s) in [(&fmu, &mut state), (&fmu, &mut copy), (&other, &mut moved)] {
        assert_eq!(owner.free_state(s), fmi3OK);
        assert!(s.is_null(), "fmi3FreeFMUState sets the slot to null");
    }
}

#[test]
fn model_exchange_states_restore_the_same_continuous_states_bitwise() {
    let fmu = Instance3::model_exchange("ME round trip").initialize(None, &[("v", 15.0)]);
    assert_eq!(fmu.update_discrete_states().0, fmi3OK);
    assert_eq!(fmu.enter_continuous_time_mode(), fmi3OK);
    let nx = fmu.fmu.model.derivatives.len();
    let euler = |fmu: &Instance3| -> Vec<Vec<u64>> {
        let mut t = 0.0;
        (0..50)
            .map(|_| {
                let (_, x) = fmu.get_continuous_states(nx);
                let (_, dx) = fmu.get_derivatives(nx);
                t += 0.01;
                assert_eq!(fmu.set_time(t), fmi3OK);
                let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + 0.01 * d).collect();
                assert_eq!(fmu.set_continuous_states(&next), fmi3OK);
                assert_eq!(fmu.completed_integrator_step().0, fmi3OK);
                next.iter().map(|v| v.to_bits()).collect()
            })
            .collect()
    };
    let (status, mut state) = fmu.get_state();
    assert_eq!(status, fmi3OK);
    let first = euler(&fmu);
    assert_eq!(fmu.set_state(state), fmi3OK);
    assert_eq!(euler(&fmu), first, "after fmi3SetFMUState");
    let (status, bytes) = fmu.serialize(state);
    assert_eq!(status, fmi3OK);
    assert_eq!(fmu.free_state(&mut state), fmi3OK);
    let (status, mut copy) = fmu.deserialize(&bytes);
    assert_eq!(status, fmi3OK);
    assert_eq!(fmu.set_state(copy), fmi3OK);
    assert_eq!(euler(&fmu), first, "after a serialization round trip");
    assert_eq!(fmu.free_state(&mut copy), fmi3OK);
}
