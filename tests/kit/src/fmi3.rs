//! The FMI 3.0 C types the harness needs (fmi3PlatformTypes.h,
//! fmi3FunctionTypes.h), declared here from the headers so that nothing
//! depends on the FMU crate's Rust types, and [`Api`]: every function of the
//! headers (Model Exchange, Co-Simulation and Scheduled Execution), resolved
//! from a library by its symbol names.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_void};

use crate::model_description::ModelDescription;

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C's `bool`, which Rust's `bool` is laid out as.
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;

/// `fmi3Status`, a C enumeration: an `int`.
pub type fmi3Status = c_int;
pub const fmi3OK: fmi3Status = 0;
pub const fmi3Warning: fmi3Status = 1;
pub const fmi3Discard: fmi3Status = 2;
pub const fmi3Error: fmi3Status = 3;
pub const fmi3Fatal: fmi3Status = 4;

/// Every value an `fmi3Status` may take.
pub const STATUSES: [fmi3Status; 5] = [fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal];

/// `fmi3DependencyKind`, a C enumeration.
pub type fmi3DependencyKind = c_int;
pub const fmi3Independent: fmi3DependencyKind = 0;
pub const fmi3Constant: fmi3DependencyKind = 1;
pub const fmi3Fixed: fmi3DependencyKind = 2;
pub const fmi3Tunable: fmi3DependencyKind = 3;
pub const fmi3Discrete: fmi3DependencyKind = 4;
pub const fmi3Dependent: fmi3DependencyKind = 5;

/// `fmi3IntervalQualifier`, a C enumeration.
pub type fmi3IntervalQualifier = c_int;

/// `(instanceEnvironment, status, category, message)`: FMI 3.0's logger
/// takes the message itself, with no format and no variadic arguments.
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
pub type fmi3ClockUpdateCallback = unsafe extern "C" fn(fmi3InstanceEnvironment);
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    fmi3Float64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
);
pub type fmi3LockPreemptionCallback = unsafe extern "C" fn();
pub type fmi3UnlockPreemptionCallback = unsafe extern "C" fn();

type Vrs = *const fmi3ValueReference;

crate::c_api::api! {
    "Every FMI 3.0 function of the headers, resolved from the binary.";
    fmi3GetVersion: fn() -> *const c_char;
    fmi3SetDebugLogging: fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
    fmi3InstantiateModelExchange: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>) -> fmi3Instance;
    fmi3InstantiateCoSimulation: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean, Vrs, usize, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>, Option<fmi3IntermediateUpdateCallback>) -> fmi3Instance;
    fmi3InstantiateScheduledExecution: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>, Option<fmi3ClockUpdateCallback>, Option<fmi3LockPreemptionCallback>, Option<fmi3UnlockPreemptionCallback>) -> fmi3Instance;
    fmi3FreeInstance: fn(fmi3Instance);
    fmi3EnterInitializationMode: fn(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64) -> fmi3Status;
    fmi3ExitInitializationMode: fn(fmi3Instance) -> fmi3Status;
    fmi3EnterEventMode: fn(fmi3Instance) -> fmi3Status;
    fmi3Terminate: fn(fmi3Instance) -> fmi3Status;
    fmi3Reset: fn(fmi3Instance) -> fmi3Status;
    fmi3GetFloat32: fn(fmi3Instance, Vrs, usize, *mut fmi3Float32, usize) -> fmi3Status;
    fmi3GetFloat64: fn(fmi3Instance, Vrs, usize, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetInt8: fn(fmi3Instance, Vrs, usize, *mut fmi3Int8, usize) -> fmi3Status;
    fmi3GetUInt8: fn(fmi3Instance, Vrs, usize, *mut fmi3UInt8, usize) -> fmi3Status;
    fmi3GetInt16: fn(fmi3Instance, Vrs, usize, *mut fmi3Int16, usize) -> fmi3Status;
    fmi3GetUInt16: fn(fmi3Instance, Vrs, usize, *mut fmi3UInt16, usize) -> fmi3Status;
    fmi3GetInt32: fn(fmi3Instance, Vrs, usize, *mut fmi3Int32, usize) -> fmi3Status;
    fmi3GetUInt32: fn(fmi3Instance, Vrs, usize, *mut fmi3UInt32, usize) -> fmi3Status;
    fmi3GetInt64: fn(fmi3Instance, Vrs, usize, *mut fmi3Int64, usize) -> fmi3Status;
    fmi3GetUInt64: fn(fmi3Instance, Vrs, usize, *mut fmi3UInt64, usize) -> fmi3Status;
    fmi3GetBoolean: fn(fmi3Instance, Vrs, usize, *mut fmi3Boolean, usize) -> fmi3Status;
    fmi3GetString: fn(fmi3Instance, Vrs, usize, *mut fmi3String, usize) -> fmi3Status;
    fmi3GetBinary: fn(fmi3Instance, Vrs, usize, *mut usize, *mut fmi3Binary, usize) -> fmi3Status;
    fmi3GetClock: fn(fmi3Instance, Vrs, usize, *mut fmi3Clock) -> fmi3Status;
    fmi3SetFloat32: fn(fmi3Instance, Vrs, usize, *const fmi3Float32, usize) -> fmi3Status;
    fmi3SetFloat64: fn(fmi3Instance, Vrs, usize, *const fmi3Float64, usize) -> fmi3Status;
    fmi3SetInt8: fn(fmi3Instance, Vrs, usize, *const fmi3Int8, usize) -> fmi3Status;
    fmi3SetUInt8: fn(fmi3Instance, Vrs, usize, *const fmi3UInt8, usize) -> fmi3Status;
    fmi3SetInt16: fn(fmi3Instance, Vrs, usize, *const fmi3Int16, usize) -> fmi3Status;
    fmi3SetUInt16: fn(fmi3Instance, Vrs, usize, *const fmi3UInt16, usize) -> fmi3Status;
    fmi3SetInt32: fn(fmi3Instance, Vrs, usize, *const fmi3Int32, usize) -> fmi3Status;
    fmi3SetUInt32: fn(fmi3Instance, Vrs, usize, *const fmi3UInt32, usize) -> fmi3Status;
    fmi3SetInt64: fn(fmi3Instance, Vrs, usize, *const fmi3Int64, usize) -> fmi3Status;
    fmi3SetUInt64: fn(fmi3Instance, Vrs, usize, *const fmi3UInt64, usize) -> fmi3Status;
    fmi3SetBoolean: fn(fmi3Instance, Vrs, usize, *const fmi3Boolean, usize) -> fmi3Status;
    fmi3SetString: fn(fmi3Instance, Vrs, usize, *const fmi3String, usize) -> fmi3Status;
    fmi3SetBinary: fn(fmi3Instance, Vrs, usize, *const usize, *const fmi3Binary, usize) -> fmi3Status;
    fmi3SetClock: fn(fmi3Instance, Vrs, usize, *const fmi3Clock) -> fmi3Status;
    fmi3GetNumberOfVariableDependencies: fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
    fmi3GetVariableDependencies: fn(fmi3Instance, fmi3ValueReference, *mut usize, *mut fmi3ValueReference, *mut usize, *mut fmi3DependencyKind, usize) -> fmi3Status;
    fmi3GetFMUState: fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    fmi3SetFMUState: fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
    fmi3FreeFMUState: fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    fmi3SerializedFMUStateSize: fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
    fmi3SerializeFMUState: fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
    fmi3DeserializeFMUState: fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
    fmi3GetDirectionalDerivative: fn(fmi3Instance, Vrs, usize, Vrs, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetAdjointDerivative: fn(fmi3Instance, Vrs, usize, Vrs, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3EnterConfigurationMode: fn(fmi3Instance) -> fmi3Status;
    fmi3ExitConfigurationMode: fn(fmi3Instance) -> fmi3Status;
    fmi3GetIntervalDecimal: fn(fmi3Instance, Vrs, usize, *mut fmi3Float64, *mut fmi3IntervalQualifier) -> fmi3Status;
    fmi3GetIntervalFraction: fn(fmi3Instance, Vrs, usize, *mut fmi3UInt64, *mut fmi3UInt64, *mut fmi3IntervalQualifier) -> fmi3Status;
    fmi3GetShiftDecimal: fn(fmi3Instance, Vrs, usize, *mut fmi3Float64) -> fmi3Status;
    fmi3GetShiftFraction: fn(fmi3Instance, Vrs, usize, *mut fmi3UInt64, *mut fmi3UInt64) -> fmi3Status;
    fmi3SetIntervalDecimal: fn(fmi3Instance, Vrs, usize, *const fmi3Float64) -> fmi3Status;
    fmi3SetIntervalFraction: fn(fmi3Instance, Vrs, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
    fmi3SetShiftDecimal: fn(fmi3Instance, Vrs, usize, *const fmi3Float64) -> fmi3Status;
    fmi3SetShiftFraction: fn(fmi3Instance, Vrs, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
    fmi3EvaluateDiscreteStates: fn(fmi3Instance) -> fmi3Status;
    fmi3UpdateDiscreteStates: fn(fmi3Instance, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Float64) -> fmi3Status;
    fmi3EnterContinuousTimeMode: fn(fmi3Instance) -> fmi3Status;
    fmi3CompletedIntegratorStep: fn(fmi3Instance, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> fmi3Status;
    fmi3SetTime: fn(fmi3Instance, fmi3Float64) -> fmi3Status;
    fmi3SetContinuousStates: fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
    fmi3GetContinuousStateDerivatives: fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetEventIndicators: fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetContinuousStates: fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetNominalsOfContinuousStates: fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3GetNumberOfEventIndicators: fn(fmi3Instance, *mut usize) -> fmi3Status;
    fmi3GetNumberOfContinuousStates: fn(fmi3Instance, *mut usize) -> fmi3Status;
    fmi3EnterStepMode: fn(fmi3Instance) -> fmi3Status;
    fmi3GetOutputDerivatives: fn(fmi3Instance, Vrs, usize, *const fmi3Int32, *mut fmi3Float64, usize) -> fmi3Status;
    fmi3DoStep: fn(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Float64) -> fmi3Status;
    fmi3ActivateModelPartition: fn(fmi3Instance, fmi3ValueReference, fmi3Float64) -> fmi3Status;
}

/// The functions fmi3FunctionTypes.h declares for Model Exchange only.
pub const MODEL_EXCHANGE_FUNCTIONS: [&str; 10] = [
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
];

/// The functions fmi3FunctionTypes.h declares for Co-Simulation only.
pub const CO_SIMULATION_FUNCTIONS: [&str; 3] = [
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
];

/// The functions of clocks and Scheduled Execution, which this FMU has none
/// of: each answers for an empty request or refuses.
pub const CLOCK_FUNCTIONS: [&str; 12] = [
    "fmi3GetClock",
    "fmi3SetClock",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3ActivateModelPartition",
    "fmi3EvaluateDiscreteStates",
];

crate::c_api::version! {
    name: "FMI 3.0",
    binary: "binaries/x86_64-linux/SingleTrack.so",
    description: description,
    serialize: fmi3SerializeFMUState,
    deserialize: fmi3DeserializeFMUState,
    byte: fmi3Byte,
    shared: {
        free_instance: fmi3FreeInstance,
        exit_initialization_mode: fmi3ExitInitializationMode,
        terminate: fmi3Terminate,
        reset: fmi3Reset,
        enter_event_mode: fmi3EnterEventMode,
        enter_continuous_time_mode: fmi3EnterContinuousTimeMode,
        set_time: fmi3SetTime,
        set_continuous_states: fmi3SetContinuousStates,
        get_continuous_states: fmi3GetContinuousStates,
        get_derivatives: fmi3GetContinuousStateDerivatives,
        get_event_indicators: fmi3GetEventIndicators,
        get_nominals_of_continuous_states: fmi3GetNominalsOfContinuousStates,
        get_state: fmi3GetFMUState,
        set_state: fmi3SetFMUState,
        free_state: fmi3FreeFMUState,
        serialized_size: fmi3SerializedFMUStateSize,
    }
}

/// The FMI 3.0 description is generated from the single-source FMI 2.0
/// one with the same names, value references and structure, so the kit
/// reads that source (what its variables are called and where they are),
/// after checking that `xml` is FMI 3.0's and carries the source's GUID
/// as its `instantiationToken`. The `fmi` crate's importer reads the
/// FMI 3.0 text itself (tests/fmu), and compares.
fn description(xml: &str) -> Result<ModelDescription, String> {
    let source = crate::model_description::parse(include_str!(
        "../../../modelDescription/modelDescription.xml"
    ));
    if !xml.contains(r#"fmiVersion="3.0""#) {
        return Err(r#"the FMI 3.0 archive's modelDescription.xml has no fmiVersion="3.0""#.into());
    }
    let token = format!(r#"instantiationToken="{}""#, source.guid);
    if !xml.contains(&token) {
        return Err(format!(
            "the FMI 3.0 archive's modelDescription.xml has no {token}: it is not generated from this repository's model description"
        ));
    }
    Ok(source)
}

/// The FMI 3.0 type of a variable of the (FMI 2.0) description: `Float64`
/// for a `Real`, `Enumeration` for an `Integer` annotated as one (read and
/// written through `fmi3GetInt64`/`fmi3SetInt64`), `Int32` for the other
/// `Integer`s.
pub fn fmi3_type(variable: &crate::model_description::Variable) -> &'static str {
    match variable.kind.as_str() {
        "Real" => "Float64",
        "Integer" if variable.enumeration.is_some() => "Enumeration",
        "Integer" => "Int32",
        "Enumeration" => "Enumeration",
        "Boolean" => "Boolean",
        "String" => "String",
        other => panic!("{}: a variable of the unknown type {other}", variable.name),
    }
}
