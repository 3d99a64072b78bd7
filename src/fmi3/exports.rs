//! The exported FMI 3.0 functions of Model Exchange and Co-Simulation, and
//! those of the standard's other features, which this FMU refuses with a
//! message that says why: a thin C shim.
//!
//! The functions on an instance are generated from one table
//! (`fmu_boundary::instance_functions!`), as in FMI 2.0:
//! each row gives the C signature, the standard's [`Call`] for the state
//! machine, and the one call into [`crate::core`] it makes.

#![allow(non_snake_case)]

use std::ffi::c_char;

use fmu_boundary::fmi3::instantiate::{Request, co_simulation_refusal, instantiate};
use fmu_boundary::fmi3::{boolean, flag};
use fmu_boundary::pointers::{check_pointer, slice, slice_mut, write_out};
use fmu_boundary::{fmu_states, set_debug_logging};

use crate::core::{Instance, InterfaceKind, Outcome, Refusal, Success};
use crate::fmi3::logger::Logger;
use crate::fmi3::state_machine::Call;
use crate::fmi3::types::*;
use crate::interface::{
    CONTINUOUS_STATES, ENUMERATION_VARIABLES, FMI3_TIME, NUMBER_OF_EVENT_INDICATORS,
    ValueReference, Variable,
};

const OK: Outcome = Ok(Success::Ok);

/// Which variables a get or set function reads or writes: FMI 3.0 reads
/// and writes Enumerations with the Int64 functions only, and this FMU has
/// no other Int64 variables.
#[derive(Clone, Copy, PartialEq)]
enum Of {
    Enumerations,
    Others,
}

/// The value references of a get or set call, checked against `nValues`
/// (every variable of this FMU is a scalar, so there is one value each) and
/// against what the function reads or writes.
///
/// # Safety
/// A non-null `vrs` points to `nvr` value references.
unsafe fn scalars<'a>(
    vrs: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
    of: Of,
) -> Outcome<&'a [ValueReference]> {
    if n_values != nvr {
        return Err(Refusal::error(format!(
            "nValues = {n_values} for {nvr} value references; every variable of this FMU \
             is a scalar, so nValues must be {nvr}"
        )));
    }
    // SAFETY: as this function's contract says.
    let vrs = unsafe { slice(vrs, nvr, "valueReferences") }?;
    for &vr in vrs {
        let is_enumeration = ENUMERATION_VARIABLES.contains(&vr);
        if is_enumeration == (of == Of::Enumerations) {
            continue;
        }
        let name = Variable::find(vr).map_or("?", |v| v.name);
        return Err(Refusal::error(if is_enumeration {
            format!(
                "{name} (value reference {vr}) is an Enumeration, which FMI 3.0 reads and \
                 writes with fmi3GetInt64/fmi3SetInt64 only"
            )
        } else {
            format!(
                "{name} (value reference {vr}) is no Enumeration; fmi3GetInt64/fmi3SetInt64 \
                 read and write this FMU's Enumerations only ({})",
                enumeration_names()
            )
        }));
    }
    Ok(vrs)
}

/// The names of the Enumeration variables, for messages.
fn enumeration_names() -> String {
    let names: Vec<&str> = ENUMERATION_VARIABLES
        .iter()
        .filter_map(|&vr| Variable::find(vr).map(|v| v.name))
        .collect();
    names.join(", ")
}

/// `fmi3GetFloat64`: the core's Reals, and FMI 3.0's independent variable,
/// the time, which the FMI 2.0 source does not declare.
fn get_float64(instance: &Instance<Logger>, vrs: &[ValueReference], values: &mut [f64]) -> Outcome {
    if !vrs.contains(&FMI3_TIME) {
        // The stepping path: one call, one evaluation of the model.
        return instance.get_real(vrs, values);
    }
    for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
        if vr == FMI3_TIME {
            *value = instance.simulation().time;
        } else {
            instance.get_real(&[vr], std::slice::from_mut(value))?;
        }
    }
    OK
}

/// The Int64 values of Enumerations, as the core's integers.
fn enumeration_codes(vrs: &[ValueReference], values: &[i64]) -> Outcome<Vec<i32>> {
    vrs.iter()
        .zip(values)
        .map(|(&vr, &value)| {
            i32::try_from(value).map_err(|_| {
                let name = Variable::find(vr).map_or("?", |v| v.name);
                Refusal::error(format!(
                    "{name} = {value} is no code of its Enumeration type (see its items in the \
                     model description)"
                ))
            })
        })
        .collect()
}

/// A capability this FMU does not provide, and the attribute that says so.
fn not_provided(what: &str) -> Outcome {
    Err(Refusal::error(format!("this FMU {what}")))
}

// ---------------------------------------------------------------------------
// Functions without an instance

/// `fmi3GetVersion`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

/// `fmi3InstantiateModelExchange`: null when the arguments do not describe
/// an instance of this FMU.
///
/// # Safety
/// Every pointer is null or valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    // SAFETY: the strings are null or NUL-terminated, as this function's contract says.
    unsafe {
        instantiate(
            Request {
                function: "fmi3InstantiateModelExchange",
                interface: InterfaceKind::ModelExchange,
                refusal: None,
            },
            instanceName,
            instantiationToken,
            loggingOn,
            instanceEnvironment,
            logMessage,
            Instance::instantiate,
        )
    }
}

/// `fmi3InstantiateCoSimulation`: null when the arguments do not describe an
/// instance of this FMU, or ask for event mode or early return, which it does
/// not provide (`hasEventMode="false"`, `mightReturnEarlyFromDoStep="false"`).
///
/// # Safety
/// Every pointer is null or valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    // Early return is only permitted, and this FMU never returns early.
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: Option<fmi3LogMessageCallback>,
    _intermediateUpdate: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance {
    let refusal = co_simulation_refusal(eventModeUsed, nRequiredIntermediateVariables);
    // SAFETY: the strings are null or NUL-terminated, as this function's contract says.
    unsafe {
        instantiate(
            Request {
                function: "fmi3InstantiateCoSimulation",
                interface: InterfaceKind::CoSimulation,
                refusal,
            },
            instanceName,
            instantiationToken,
            loggingOn,
            instanceEnvironment,
            logMessage,
            Instance::instantiate,
        )
    }
}

/// `fmi3InstantiateScheduledExecution`: always null, after a message, since
/// the model description has no `<ScheduledExecution>`.
///
/// # Safety
/// Every pointer is null or valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: Option<fmi3LogMessageCallback>,
    _clockUpdate: Option<fmi3ClockUpdateCallback>,
    _lockPreemption: Option<fmi3LockPreemptionCallback>,
    _unlockPreemption: Option<fmi3UnlockPreemptionCallback>,
) -> fmi3Instance {
    // SAFETY: the strings are null or NUL-terminated, as this function's contract says.
    unsafe {
        instantiate(
            Request {
                function: "fmi3InstantiateScheduledExecution",
                interface: InterfaceKind::CoSimulation,
                refusal: Some(
                    "this FMU provides no Scheduled Execution (its model description has no \
                     <ScheduledExecution>); instantiate it for Co-Simulation or Model Exchange",
                ),
            },
            instanceName,
            instantiationToken,
            loggingOn,
            instanceEnvironment,
            logMessage,
            Instance::instantiate,
        )
    }
}

/// `fmi3FreeInstance`, which also frees the FMU states the importer did not.
/// A pointer that is no live FMI 3.0 instance is left alone.
///
/// # Safety
/// `instance` is any pointer; no other call on the same instance runs at the same time.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // SAFETY: as this function's contract says.
    unsafe { fmu_boundary::free::<Instance<Logger>>(instance) }
}

/// Rows for the get and set functions of a type this FMU has no variables of.
macro_rules! no_variables_of {
    ($($get:ident, $set:ident: $type:ty, $name:literal;)*) => {
        fmu_boundary::instance_functions! {
            instance: fmi3Instance, instance_type: Instance<Logger>, status: fmi3Status, call: Call;
            $(
                #[doc = concat!("`fmi3Get", $name, "`: this FMU has no ", $name, " variables.")]
                fn $get(
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *mut $type,
                    nValues: usize,
                ) = Get($name) => |instance| {
                    slice_mut(values, nValues, "values")?;
                    instance.refuse_type(scalars(valueReferences, nValueReferences, nValues, Of::Others)?, $name)
                };

                #[doc = concat!("`fmi3Set", $name, "`: this FMU has no ", $name, " variables.")]
                fn $set(
                    valueReferences: *const fmi3ValueReference,
                    nValueReferences: usize,
                    values: *const $type,
                    nValues: usize,
                ) = SetDiscrete($name) => |instance| {
                    slice(values, nValues, "values")?;
                    instance.refuse_type(scalars(valueReferences, nValueReferences, nValues, Of::Others)?, $name)
                };
            )*
        }
    };
}

no_variables_of! {
    fmi3GetFloat32, fmi3SetFloat32: fmi3Float32, "Float32";
    fmi3GetInt8, fmi3SetInt8: fmi3Int8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8: fmi3UInt8, "UInt8";
    fmi3GetInt16, fmi3SetInt16: fmi3Int16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16: fmi3UInt16, "UInt16";
    fmi3GetUInt32, fmi3SetUInt32: fmi3UInt32, "UInt32";
    fmi3GetUInt64, fmi3SetUInt64: fmi3UInt64, "UInt64";
    fmi3GetBoolean, fmi3SetBoolean: fmi3Boolean, "Boolean";
    fmi3GetString, fmi3SetString: fmi3String, "String";
}

/// Rows for the clock functions: this FMU has no clocks.
macro_rules! no_clocks {
    ($($name:ident = $call:literal ($($argument:ident: $type:ty),*);)*) => {
        fmu_boundary::instance_functions! {
            instance: fmi3Instance, instance_type: Instance<Logger>, status: fmi3Status, call: Call;
            $(
                #[doc = concat!("`fmi3", $call, "`: this FMU has no clocks.")]
                fn $name($($argument: $type),*) = Clock($call)
                    => |_instance| not_provided("has no clocks");
            )*
        }
    };
}

no_clocks! {
    fmi3GetIntervalDecimal = "GetIntervalDecimal"(
        _vrs: *const fmi3ValueReference, _n: usize, _intervals: *mut fmi3Float64,
        _qualifiers: *mut fmi3IntervalQualifier);
    fmi3GetIntervalFraction = "GetIntervalFraction"(
        _vrs: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64, _qualifiers: *mut fmi3IntervalQualifier);
    fmi3GetShiftDecimal = "GetShiftDecimal"(
        _vrs: *const fmi3ValueReference, _n: usize, _shifts: *mut fmi3Float64);
    fmi3GetShiftFraction = "GetShiftFraction"(
        _vrs: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64);
    fmi3SetIntervalDecimal = "SetIntervalDecimal"(
        _vrs: *const fmi3ValueReference, _n: usize, _intervals: *const fmi3Float64);
    fmi3SetIntervalFraction = "SetIntervalFraction"(
        _vrs: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64);
    fmi3SetShiftDecimal = "SetShiftDecimal"(
        _vrs: *const fmi3ValueReference, _n: usize, _shifts: *const fmi3Float64);
    fmi3SetShiftFraction = "SetShiftFraction"(
        _vrs: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64);
}

fmu_boundary::instance_functions! {
    instance: fmi3Instance, instance_type: Instance<Logger>, status: fmi3Status, call: Call;

    /// `fmi3SetDebugLogging`: `categories` holds `nCategories` C strings.
    fn fmi3SetDebugLogging(
        loggingOn: fmi3Boolean,
        nCategories: usize,
        categories: *const fmi3String,
    ) = SetDebugLogging
        => |instance| set_debug_logging(instance, boolean(loggingOn), nCategories, categories);

    // Initialisation, termination, reset

    /// `fmi3EnterInitializationMode`, with the experiment's tolerance, start
    /// and stop time (FMI 2.0's `fmi2SetupExperiment`).
    fn fmi3EnterInitializationMode(
        toleranceDefined: fmi3Boolean,
        tolerance: fmi3Float64,
        startTime: fmi3Float64,
        stopTimeDefined: fmi3Boolean,
        stopTime: fmi3Float64,
    ) = EnterInitializationMode => |instance| {
        let setup = instance.setup_experiment(
            boolean(toleranceDefined).then_some(tolerance),
            startTime,
            boolean(stopTimeDefined).then_some(stopTime),
        )?;
        instance.enter_initialization_mode()?;
        Ok(setup)
    };

    /// `fmi3ExitInitializationMode`.
    fn fmi3ExitInitializationMode() = ExitInitializationMode
        => |instance| instance.exit_initialization_mode();

    /// `fmi3EnterEventMode`.
    fn fmi3EnterEventMode() = EnterEventMode => |instance| instance.enter_event_mode();

    /// `fmi3Terminate`.
    fn fmi3Terminate() = Terminate => |instance| instance.terminate();

    /// `fmi3Reset`.
    fn fmi3Reset() = Reset => |instance| instance.reset();

    // Getting and setting variable values

    /// `fmi3GetFloat64`.
    fn fmi3GetFloat64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Float64,
        nValues: usize,
    ) = Get("Float64") => |instance| get_float64(
        instance,
        scalars(valueReferences, nValueReferences, nValues, Of::Others)?,
        slice_mut(values, nValues, "values")?,
    );

    /// `fmi3SetFloat64`.
    fn fmi3SetFloat64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Float64,
        nValues: usize,
    ) = SetFloat64 => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues, Of::Others)?;
        if vrs.contains(&FMI3_TIME) {
            return Err(Refusal::error(format!(
                "value reference {FMI3_TIME} is the independent variable, the time: Model \
                 Exchange sets it with fmi3SetTime, and fmi3DoStep advances it in Co-Simulation"
            )));
        }
        instance.set_real(vrs, slice(values, nValues, "values")?)
    };

    /// `fmi3GetInt32`: the Integers but the Enumerations.
    fn fmi3GetInt32(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Int32,
        nValues: usize,
    ) = Get("Int32") => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues, Of::Others)?;
        instance.get_integer(vrs, slice_mut(values, nValues, "values")?)
    };

    /// `fmi3SetInt32`: the Integers but the Enumerations. An unchanged
    /// discrete input in Continuous-Time Mode is accepted (docs/fmu.md).
    fn fmi3SetInt32(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Int32,
        nValues: usize,
    ) = SetDiscrete("Int32")
        unless |instance| match (
            scalars(valueReferences, nValueReferences, nValues, Of::Others),
            slice(values, nValues, "values"),
        ) {
            (Ok(vrs), Ok(values)) => instance.holds_integer_inputs(vrs, values),
            _ => false,
        }
        => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues, Of::Others)?;
        instance.set_integer(vrs, slice(values, nValues, "values")?)
    };

    /// `fmi3GetInt64`: the Enumerations, as their codes.
    fn fmi3GetInt64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Int64,
        nValues: usize,
    ) = Get("Int64") => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues, Of::Enumerations)?;
        let out = slice_mut(values, nValues, "values")?;
        let mut codes = vec![0; vrs.len()];
        let status = instance.get_integer(vrs, &mut codes)?;
        for (value, code) in out.iter_mut().zip(codes) {
            *value = i64::from(code);
        }
        Ok(status)
    };

    /// `fmi3SetInt64`: the Enumerations, by their codes.
    fn fmi3SetInt64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Int64,
        nValues: usize,
    ) = SetDiscrete("Int64") => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues, Of::Enumerations)?;
        let codes = enumeration_codes(vrs, slice(values, nValues, "values")?)?;
        instance.set_integer(vrs, &codes)
    };

    /// `fmi3GetBinary`: this FMU has no Binary variables.
    fn fmi3GetBinary(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        valueSizes: *mut usize,
        values: *mut fmi3Binary,
        nValues: usize,
    ) = Get("Binary") => |instance| {
        slice_mut(valueSizes, nValues, "valueSizes")?;
        slice_mut(values, nValues, "values")?;
        instance.refuse_type(scalars(valueReferences, nValueReferences, nValues, Of::Others)?, "Binary")
    };

    /// `fmi3SetBinary`: this FMU has no Binary variables.
    fn fmi3SetBinary(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        valueSizes: *const usize,
        values: *const fmi3Binary,
        nValues: usize,
    ) = SetDiscrete("Binary") => |instance| {
        slice(valueSizes, nValues, "valueSizes")?;
        slice(values, nValues, "values")?;
        instance.refuse_type(scalars(valueReferences, nValueReferences, nValues, Of::Others)?, "Binary")
    };

    /// `fmi3GetClock`: this FMU has no clocks.
    fn fmi3GetClock(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Clock,
    ) = Get("Clock") => |instance| {
        slice_mut(values, nValueReferences, "values")?;
        instance.refuse_type(slice(valueReferences, nValueReferences, "valueReferences")?, "Clock")
    };

    /// `fmi3SetClock`: this FMU has no clocks.
    fn fmi3SetClock(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Clock,
    ) = SetDiscrete("Clock") => |instance| {
        slice(values, nValueReferences, "values")?;
        instance.refuse_type(slice(valueReferences, nValueReferences, "valueReferences")?, "Clock")
    };

    // Variable dependencies: the model description's ModelStructure gives them.

    /// `fmi3GetNumberOfVariableDependencies`: not provided
    /// (`providesPerElementDependencies="false"`).
    fn fmi3GetNumberOfVariableDependencies(
        _valueReference: fmi3ValueReference,
        _nDependencies: *mut usize,
    ) = GetNumberOfVariableDependencies => |_instance| not_provided(
        "gives its dependencies in the model description's <ModelStructure> only \
         (providesPerElementDependencies=\"false\")",
    );

    /// `fmi3GetVariableDependencies`: not provided
    /// (`providesPerElementDependencies="false"`).
    fn fmi3GetVariableDependencies(
        _dependent: fmi3ValueReference,
        _elementIndicesOfDependent: *mut usize,
        _independents: *mut fmi3ValueReference,
        _elementIndicesOfIndependents: *mut usize,
        _dependencyKinds: *mut fmi3DependencyKind,
        _nDependencies: usize,
    ) = GetVariableDependencies => |_instance| not_provided(
        "gives its dependencies in the model description's <ModelStructure> only \
         (providesPerElementDependencies=\"false\")",
    );

    // FMU states: a handle is looked up among the instance's own, not read.

    /// `fmi3GetFMUState`: copies the instance into `*FMUState`, reusing the
    /// state already there.
    fn fmi3GetFMUState(FMUState: *mut fmi3FMUState) = GetFMUState
        => |instance| fmu_states::get(instance, FMUState);

    /// `fmi3SetFMUState`: restores time, state, inputs, parameters and phase.
    fn fmi3SetFMUState(FMUState: fmi3FMUState) = SetFMUState => |instance| instance.set_fmu_state(FMUState);

    /// `fmi3FreeFMUState`: frees `*FMUState` and sets it to null.
    fn fmi3FreeFMUState(FMUState: *mut fmi3FMUState) = FreeFMUState
        => |instance| fmu_states::free(instance, FMUState);

    /// `fmi3SerializedFMUStateSize`.
    fn fmi3SerializedFMUStateSize(FMUState: fmi3FMUState, size: *mut usize) = SerializedFMUStateSize
        => |instance| fmu_states::serialized_size(instance, FMUState, size);

    /// `fmi3SerializeFMUState`.
    fn fmi3SerializeFMUState(FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize)
        = SerializeFMUState
        => |instance| fmu_states::serialize(instance, FMUState, serializedState.cast(), size);

    /// `fmi3DeserializeFMUState`: into the state at `*FMUState`, or a new one.
    fn fmi3DeserializeFMUState(
        serializedState: *const fmi3Byte,
        size: usize,
        FMUState: *mut fmi3FMUState,
    ) = DeserializeFMUState
        => |instance| fmu_states::deserialize(instance, serializedState.cast(), size, FMUState);

    // Derivatives, exact by automatic differentiation

    /// `fmi3GetDirectionalDerivative`: `sensitivity = J * seed`.
    fn fmi3GetDirectionalDerivative(
        unknowns: *const fmi3ValueReference,
        nUnknowns: usize,
        knowns: *const fmi3ValueReference,
        nKnowns: usize,
        seed: *const fmi3Float64,
        nSeed: usize,
        sensitivity: *mut fmi3Float64,
        nSensitivity: usize,
    ) = GetDirectionalDerivative => |instance| {
        check_lengths(nSeed, "nSeed", nKnowns, "nKnowns")?;
        check_lengths(nSensitivity, "nSensitivity", nUnknowns, "nUnknowns")?;
        instance.get_directional_derivative(
            slice(unknowns, nUnknowns, "unknowns")?,
            slice(knowns, nKnowns, "knowns")?,
            slice(seed, nSeed, "seed")?,
            slice_mut(sensitivity, nSensitivity, "sensitivity")?,
        )
    };

    /// `fmi3GetAdjointDerivative`: `sensitivity = Jᵀ * seed`.
    fn fmi3GetAdjointDerivative(
        unknowns: *const fmi3ValueReference,
        nUnknowns: usize,
        knowns: *const fmi3ValueReference,
        nKnowns: usize,
        seed: *const fmi3Float64,
        nSeed: usize,
        sensitivity: *mut fmi3Float64,
        nSensitivity: usize,
    ) = GetAdjointDerivative => |instance| {
        check_lengths(nSeed, "nSeed", nUnknowns, "nUnknowns")?;
        check_lengths(nSensitivity, "nSensitivity", nKnowns, "nKnowns")?;
        instance.get_adjoint_derivative(
            slice(unknowns, nUnknowns, "unknowns")?,
            slice(knowns, nKnowns, "knowns")?,
            slice(seed, nSeed, "seed")?,
            slice_mut(sensitivity, nSensitivity, "sensitivity")?,
        )
    };

    // Configuration: this FMU has no structural parameters.

    /// `fmi3EnterConfigurationMode`: this FMU has no structural parameters.
    fn fmi3EnterConfigurationMode() = EnterConfigurationMode
        => |_instance| not_provided("has no structural parameters");

    /// `fmi3ExitConfigurationMode`: this FMU has no structural parameters.
    fn fmi3ExitConfigurationMode() = ExitConfigurationMode
        => |_instance| not_provided("has no structural parameters");

    // Event Mode

    /// `fmi3EvaluateDiscreteStates`: not provided
    /// (`providesEvaluateDiscreteStates="false"`).
    fn fmi3EvaluateDiscreteStates() = EvaluateDiscreteStates => |_instance| not_provided(
        "evaluates its discrete states in fmi3UpdateDiscreteStates only \
         (providesEvaluateDiscreteStates=\"false\")",
    );

    /// `fmi3UpdateDiscreteStates`: one call settles the mode.
    fn fmi3UpdateDiscreteStates(
        discreteStatesNeedUpdate: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean,
        nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
        valuesOfContinuousStatesChanged: *mut fmi3Boolean,
        nextEventTimeDefined: *mut fmi3Boolean,
        nextEventTime: *mut fmi3Float64,
    ) = UpdateDiscreteStates => |instance| {
        // Checked before the event iteration changes anything.
        check_pointer(discreteStatesNeedUpdate, "discreteStatesNeedUpdate", 1)?;
        check_pointer(terminateSimulation, "terminateSimulation", 1)?;
        check_pointer(nominalsOfContinuousStatesChanged, "nominalsOfContinuousStatesChanged", 1)?;
        check_pointer(valuesOfContinuousStatesChanged, "valuesOfContinuousStatesChanged", 1)?;
        check_pointer(nextEventTimeDefined, "nextEventTimeDefined", 1)?;
        check_pointer(nextEventTime, "nextEventTime", 1)?;
        let info = instance.new_discrete_states()?;
        write_out(discreteStatesNeedUpdate, flag(info.new_discrete_states_needed), "")?;
        write_out(terminateSimulation, flag(info.terminate_simulation), "")?;
        write_out(
            nominalsOfContinuousStatesChanged,
            flag(info.nominals_of_continuous_states_changed),
            "",
        )?;
        write_out(
            valuesOfContinuousStatesChanged,
            flag(info.values_of_continuous_states_changed),
            "",
        )?;
        write_out(nextEventTimeDefined, flag(info.next_event_time.is_some()), "")?;
        write_out(nextEventTime, info.next_event_time.unwrap_or(0.0), "")?;
        OK
    };

    // Model Exchange

    /// `fmi3EnterContinuousTimeMode`.
    fn fmi3EnterContinuousTimeMode() = EnterContinuousTimeMode
        => |instance| instance.enter_continuous_time_mode();

    /// `fmi3CompletedIntegratorStep`.
    fn fmi3CompletedIntegratorStep(
        _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        enterEventMode: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean,
    ) = CompletedIntegratorStep => |instance| {
        check_pointer(enterEventMode, "enterEventMode", 1)?;
        check_pointer(terminateSimulation, "terminateSimulation", 1)?;
        let (event, terminate) = instance.completed_integrator_step()?;
        write_out(enterEventMode, flag(event), "enterEventMode")?;
        write_out(terminateSimulation, flag(terminate), "terminateSimulation")?;
        OK
    };

    /// `fmi3SetTime`.
    fn fmi3SetTime(time: fmi3Float64) = SetTime => |instance| instance.set_time(time);

    /// `fmi3SetContinuousStates`.
    fn fmi3SetContinuousStates(continuousStates: *const fmi3Float64, nContinuousStates: usize)
        = SetContinuousStates
        => |instance| instance.set_continuous_states(
            slice(continuousStates, nContinuousStates, "continuousStates")?,
        );

    /// `fmi3GetContinuousStateDerivatives`.
    fn fmi3GetContinuousStateDerivatives(derivatives: *mut fmi3Float64, nContinuousStates: usize)
        = GetContinuousStateDerivatives
        => |instance| instance.get_derivatives(
            slice_mut(derivatives, nContinuousStates, "derivatives")?,
        );

    /// `fmi3GetEventIndicators`.
    fn fmi3GetEventIndicators(eventIndicators: *mut fmi3Float64, nEventIndicators: usize)
        = GetEventIndicators
        => |instance| instance.get_event_indicators(
            slice_mut(eventIndicators, nEventIndicators, "eventIndicators")?,
        );

    /// `fmi3GetContinuousStates`.
    fn fmi3GetContinuousStates(continuousStates: *mut fmi3Float64, nContinuousStates: usize)
        = GetContinuousStates
        => |instance| instance.get_continuous_states(
            slice_mut(continuousStates, nContinuousStates, "continuousStates")?,
        );

    /// `fmi3GetNominalsOfContinuousStates`.
    fn fmi3GetNominalsOfContinuousStates(nominals: *mut fmi3Float64, nContinuousStates: usize)
        = GetNominalsOfContinuousStates
        => |instance| instance.get_nominals_of_continuous_states(
            slice_mut(nominals, nContinuousStates, "nominals")?,
        );

    /// `fmi3GetNumberOfEventIndicators`.
    fn fmi3GetNumberOfEventIndicators(nEventIndicators: *mut usize) = GetNumberOfEventIndicators
        => |_instance| {
        write_out(nEventIndicators, NUMBER_OF_EVENT_INDICATORS, "nEventIndicators")?;
        OK
    };

    /// `fmi3GetNumberOfContinuousStates`.
    fn fmi3GetNumberOfContinuousStates(nContinuousStates: *mut usize)
        = GetNumberOfContinuousStates => |_instance| {
        write_out(nContinuousStates, CONTINUOUS_STATES.len(), "nContinuousStates")?;
        OK
    };

    // Co-Simulation

    /// `fmi3EnterStepMode`: Co-Simulation's event mode is never entered.
    fn fmi3EnterStepMode() = EnterStepMode => |_instance| not_provided(
        "has no event mode in Co-Simulation (hasEventMode=\"false\")",
    );

    /// `fmi3GetOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
    fn fmi3GetOutputDerivatives(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _orders: *const fmi3Int32,
        _values: *mut fmi3Float64,
        _nValues: usize,
    ) = GetOutputDerivatives => |_instance| not_provided(
        "provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
    );

    /// `fmi3DoStep`: integrates to the end of the communication step, which
    /// it always reaches unless it fails; it never returns early and never
    /// asks for event handling or termination.
    fn fmi3DoStep(
        currentCommunicationPoint: fmi3Float64,
        communicationStepSize: fmi3Float64,
        _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        eventHandlingNeeded: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean,
        earlyReturn: *mut fmi3Boolean,
        lastSuccessfulTime: *mut fmi3Float64,
    ) = DoStep => |instance| {
        // Checked before the step changes anything.
        check_pointer(eventHandlingNeeded, "eventHandlingNeeded", 1)?;
        check_pointer(terminateSimulation, "terminateSimulation", 1)?;
        check_pointer(earlyReturn, "earlyReturn", 1)?;
        check_pointer(lastSuccessfulTime, "lastSuccessfulTime", 1)?;
        let stepped = instance.do_step(currentCommunicationPoint, communicationStepSize);
        write_out(eventHandlingNeeded, fmi3False, "eventHandlingNeeded")?;
        write_out(terminateSimulation, fmi3False, "terminateSimulation")?;
        write_out(earlyReturn, fmi3False, "earlyReturn")?;
        write_out(lastSuccessfulTime, instance.last_successful_time(), "lastSuccessfulTime")?;
        stepped
    };

    // Scheduled Execution

    /// `fmi3ActivateModelPartition`: this FMU provides no Scheduled Execution.
    fn fmi3ActivateModelPartition(
        _clockReference: fmi3ValueReference,
        _activationTime: fmi3Float64,
    ) = ActivateModelPartition => |_instance| not_provided(
        "provides no Scheduled Execution",
    );
}

/// Refuses an array length that is not the length of the array it goes with.
fn check_lengths(n: usize, name: &str, expected: usize, expected_name: &str) -> Outcome<()> {
    if n == expected {
        Ok(())
    } else {
        Err(Refusal::error(format!(
            "{name} = {n} but {expected_name} = {expected}; they must be equal"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::exports as fmi2;
    use fmi3Status::{fmi3Error, fmi3OK};

    fn instantiate_co_simulation() -> fmi3Instance {
        let token = std::ffi::CString::new(crate::interface::GUID).unwrap();
        // SAFETY: valid strings; no callbacks.
        unsafe {
            fmi3InstantiateCoSimulation(
                c"test".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                fmi3False,
                fmi3False,
                fmi3False,
                fmi3False,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                None,
            )
        }
    }

    #[test]
    fn an_instance_of_the_other_version_is_refused_without_being_read() {
        let fmi3_instance = instantiate_co_simulation();
        assert!(!fmi3_instance.is_null());
        let functions = crate::fmi2::types::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let guid = std::ffi::CString::new(crate::interface::GUID).unwrap();
        // SAFETY: valid strings and callbacks; every instance pointer is
        // looked up before it is read.
        unsafe {
            let fmi2_instance = fmi2::fmi2Instantiate(
                c"test".as_ptr(),
                crate::fmi2::types::fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &functions,
                0,
                0,
            );
            assert!(!fmi2_instance.is_null());
            assert_eq!(fmi3Terminate(fmi2_instance), fmi3Error);
            assert_eq!(
                fmi2::fmi2Terminate(fmi3_instance),
                crate::fmi2::types::fmi2Status::fmi2Error
            );
            // Freeing through the wrong face leaves both alive.
            fmi3FreeInstance(fmi2_instance);
            fmi2::fmi2FreeInstance(fmi3_instance);
            assert_eq!(
                fmi3EnterInitializationMode(fmi3_instance, fmi3False, 0.0, 0.0, fmi3False, 0.0),
                fmi3OK
            );
            assert_eq!(
                fmi2::fmi2EnterInitializationMode(fmi2_instance),
                crate::fmi2::types::fmi2Status::fmi2OK
            );
            fmi3FreeInstance(fmi3_instance);
            fmi2::fmi2FreeInstance(fmi2_instance);
            assert_eq!(fmi3Terminate(fmi3_instance), fmi3Error);
        }
    }

    #[test]
    fn a_step_reports_where_it_ended_and_that_it_needs_nothing_else() {
        let instance = instantiate_co_simulation();
        let (mut event, mut terminate, mut early, mut time) = (2u8, 2u8, 2u8, f64::NAN);
        // SAFETY: `instance` is live; the out-parameters are writable.
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(instance, fmi3False, 0.0, 0.0, fmi3False, 0.0),
                fmi3OK
            );
            assert_eq!(fmi3ExitInitializationMode(instance), fmi3OK);
            let status = fmi3DoStep(
                instance,
                0.0,
                0.125,
                fmi3False,
                &mut event,
                &mut terminate,
                &mut early,
                &mut time,
            );
            assert_eq!(status, fmi3OK);
            assert_eq!((event, terminate, early, time), (0, 0, 0, 0.125));
            // The independent variable reads the time, and cannot be set.
            let mut read = [f64::NAN; 2];
            let vrs = [crate::interface::vr::v, FMI3_TIME];
            assert_eq!(
                fmi3GetFloat64(instance, vrs.as_ptr(), 2, read.as_mut_ptr(), 2),
                fmi3OK
            );
            assert_eq!(read[1], 0.125);
            assert!(read[0] > 0.0);
            assert_eq!(fmi3SetFloat64(instance, &FMI3_TIME, 1, &1.0, 1), fmi3Error);
            fmi3FreeInstance(instance);
        }
    }
}
