//! The driver's exported FMI 3.0 functions: all 75 of `fmi3Functions.h`.
//! Co-Simulation is the driver's only interface: instantiating it for Model
//! Exchange or Scheduled Execution returns null after a message, so the
//! functions of those interfaces never find an instance of theirs, and the
//! state machine refuses them on a Co-Simulation instance, naming the
//! interface they belong to.
//!
//! 52 functions are `fmu_boundary::fmi3_functions_of_every_fmu!`'s, whose
//! bodies every FMU of the workspace shares; here are the driver's own.

#![allow(non_snake_case)]

use fmu_boundary::fmi3::instantiate::{Request, co_simulation_refusal, instantiate};
use fmu_boundary::fmi3::logger::Logger;
use fmu_boundary::fmi3::state_machine::Call;
use fmu_boundary::fmi3::types::*;
use fmu_boundary::fmi3::{get_float64, not_provided, refuse_setting_time, scalars};
use fmu_boundary::pointers::{slice, slice_mut};
use fmu_boundary::{InterfaceKind, Outcome};

use crate::core::Instance;
use crate::interface::FMI3_TIME;

/// What an `fmi3Instance` points to.
type Component = Instance<Logger>;

/// The refusal of a function of an interface the driver does not provide,
/// which the state machine reaches first: no instance of it can exist.
fn co_simulation_only() -> Outcome {
    not_provided("provides Co-Simulation only (its model description has no <ModelExchange>)")
}

fmu_boundary::fmi3_functions_of_every_fmu!(instance_type: Component, value_references: scalars);

// ---------------------------------------------------------------------------
// Instantiation: Co-Simulation only

/// `fmi3InstantiateModelExchange`: always null, after a message, since the
/// model description has no `<ModelExchange>`.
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
                refusal: Some(
                    "this FMU provides Co-Simulation only (its model description has no \
                     <ModelExchange>): the driver is a sampled controller with no derivatives; \
                     instantiate it with fmi3InstantiateCoSimulation",
                ),
            },
            instanceName,
            instantiationToken,
            loggingOn,
            instanceEnvironment,
            logMessage,
            Component::instantiate,
        )
    }
}

/// `fmi3InstantiateCoSimulation`: null when the arguments do not describe an
/// instance of this FMU, or ask for event mode or intermediate update, which
/// it does not provide (`hasEventMode="false"`,
/// `providesIntermediateUpdate="false"`).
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
            Component::instantiate,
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
                     <ScheduledExecution>); instantiate it with fmi3InstantiateCoSimulation",
                ),
            },
            instanceName,
            instantiationToken,
            loggingOn,
            instanceEnvironment,
            logMessage,
            Component::instantiate,
        )
    }
}

fmu_boundary::instance_functions! {
    instance: fmi3Instance, instance_type: Component, status: fmi3Status, call: Call;

    // Getting and setting variable values

    /// `fmi3GetFloat64`: the driver's Reals, and FMI 3.0's independent
    /// variable, the time, which the FMI 2.0 source does not declare.
    fn fmi3GetFloat64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Float64,
        nValues: usize,
    ) = Get("Float64") => |instance| get_float64(
        scalars(valueReferences, nValueReferences, nValues)?,
        slice_mut(values, nValues, "values")?,
        FMI3_TIME,
        instance.time(),
        |vrs, values| instance.get_real(vrs, values),
    );

    /// `fmi3SetFloat64`: the inputs, and the parameters before
    /// initialization ends.
    fn fmi3SetFloat64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Float64,
        nValues: usize,
    ) = SetFloat64 => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues)?;
        refuse_setting_time(vrs, FMI3_TIME)?;
        instance.set_real(vrs, slice(values, nValues, "values")?)
    };

    /// `fmi3GetInt32`: `gear`, `course` and `gear_start`.
    fn fmi3GetInt32(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Int32,
        nValues: usize,
    ) = Get("Int32") => |instance| instance.get_integer(
        scalars(valueReferences, nValueReferences, nValues)?,
        slice_mut(values, nValues, "values")?,
    );

    /// `fmi3SetInt32`: the parameters `course` and `gear_start` before
    /// initialization ends.
    fn fmi3SetInt32(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Int32,
        nValues: usize,
    ) = SetDiscrete("Int32") => |instance| instance.set_integer(
        scalars(valueReferences, nValueReferences, nValues)?,
        slice(values, nValues, "values")?,
    );

    /// `fmi3GetInt64`: this FMU has no Int64 variables.
    fn fmi3GetInt64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Int64,
        nValues: usize,
    ) = Get("Int64") => |instance| {
        slice_mut(values, nValues, "values")?;
        instance.refuse_type(scalars(valueReferences, nValueReferences, nValues)?, "Int64")
    };

    /// `fmi3SetInt64`: this FMU has no Int64 variables.
    fn fmi3SetInt64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Int64,
        nValues: usize,
    ) = SetDiscrete("Int64") => |instance| {
        slice(values, nValues, "values")?;
        instance.refuse_type(scalars(valueReferences, nValueReferences, nValues)?, "Int64")
    };

    // Derivatives: none

    /// `fmi3GetDirectionalDerivative`: not provided
    /// (`providesDirectionalDerivatives="false"`).
    fn fmi3GetDirectionalDerivative(
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize,
    ) = GetDirectionalDerivative => |_instance| not_provided(
        "provides no directional derivatives (providesDirectionalDerivatives=\"false\")",
    );

    /// `fmi3GetAdjointDerivative`: not provided
    /// (`providesAdjointDerivatives="false"`).
    fn fmi3GetAdjointDerivative(
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize,
    ) = GetAdjointDerivative => |_instance| not_provided(
        "provides no adjoint derivatives (providesAdjointDerivatives=\"false\")",
    );

    // Model Exchange: refused by the state machine on a Co-Simulation instance

    /// `fmi3EnterEventMode`: Model Exchange only.
    fn fmi3EnterEventMode() = EnterEventMode => |_instance| co_simulation_only();

    /// `fmi3UpdateDiscreteStates`: Model Exchange only.
    fn fmi3UpdateDiscreteStates(
        _discreteStatesNeedUpdate: *mut fmi3Boolean,
        _terminateSimulation: *mut fmi3Boolean,
        _nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
        _valuesOfContinuousStatesChanged: *mut fmi3Boolean,
        _nextEventTimeDefined: *mut fmi3Boolean,
        _nextEventTime: *mut fmi3Float64,
    ) = UpdateDiscreteStates => |_instance| co_simulation_only();

    /// `fmi3EnterContinuousTimeMode`: Model Exchange only.
    fn fmi3EnterContinuousTimeMode() = EnterContinuousTimeMode => |_instance| co_simulation_only();

    /// `fmi3CompletedIntegratorStep`: Model Exchange only.
    fn fmi3CompletedIntegratorStep(
        _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        _enterEventMode: *mut fmi3Boolean,
        _terminateSimulation: *mut fmi3Boolean,
    ) = CompletedIntegratorStep => |_instance| co_simulation_only();

    /// `fmi3SetTime`: Model Exchange only.
    fn fmi3SetTime(_time: fmi3Float64) = SetTime => |_instance| co_simulation_only();

    /// `fmi3SetContinuousStates`: Model Exchange only.
    fn fmi3SetContinuousStates(_continuousStates: *const fmi3Float64, _nContinuousStates: usize)
        = SetContinuousStates => |_instance| co_simulation_only();

    /// `fmi3GetContinuousStateDerivatives`: Model Exchange only.
    fn fmi3GetContinuousStateDerivatives(_derivatives: *mut fmi3Float64, _nContinuousStates: usize)
        = GetContinuousStateDerivatives => |_instance| co_simulation_only();

    /// `fmi3GetEventIndicators`: Model Exchange only.
    fn fmi3GetEventIndicators(_eventIndicators: *mut fmi3Float64, _nEventIndicators: usize)
        = GetEventIndicators => |_instance| co_simulation_only();

    /// `fmi3GetContinuousStates`: Model Exchange only.
    fn fmi3GetContinuousStates(_continuousStates: *mut fmi3Float64, _nContinuousStates: usize)
        = GetContinuousStates => |_instance| co_simulation_only();

    /// `fmi3GetNominalsOfContinuousStates`: Model Exchange only.
    fn fmi3GetNominalsOfContinuousStates(_nominals: *mut fmi3Float64, _nContinuousStates: usize)
        = GetNominalsOfContinuousStates => |_instance| co_simulation_only();

    /// `fmi3GetNumberOfEventIndicators`: Model Exchange only.
    fn fmi3GetNumberOfEventIndicators(_nEventIndicators: *mut usize)
        = GetNumberOfEventIndicators => |_instance| co_simulation_only();

    /// `fmi3GetNumberOfContinuousStates`: Model Exchange only.
    fn fmi3GetNumberOfContinuousStates(_nContinuousStates: *mut usize)
        = GetNumberOfContinuousStates => |_instance| co_simulation_only();
}
