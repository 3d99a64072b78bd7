//! The exported FMI 3.0 functions of Model Exchange and Co-Simulation, and
//! those of the standard's other features, which this FMU refuses with a
//! message that says why: a thin C shim.
//!
//! The functions on an instance are generated from one table
//! (`fmu_boundary::instance_functions!`), as in FMI 2.0:
//! each row gives the C signature, the standard's [`Call`] for the state
//! machine, and the one call into [`crate::core`] it makes. The rows every
//! FMU of the workspace shares are `fmu_boundary::fmi3_functions_of_every_fmu!`'s;
//! here are the car's own.

#![allow(non_snake_case)]

use fmu_boundary::fmi3::instantiate::{Request, co_simulation_refusal, instantiate};
use fmu_boundary::fmi3::{flag, get_float64, refuse_setting_time};
use fmu_boundary::pointers::{check_pointer, slice, slice_mut, write_out};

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
/// (`fmu_boundary::fmi3::scalars`) and against what the function reads or
/// writes.
///
/// # Safety
/// A non-null `vrs` points to `nvr` value references.
unsafe fn scalars<'a>(
    vrs: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
    of: Of,
) -> Outcome<&'a [ValueReference]> {
    // SAFETY: as this function's contract says.
    let vrs = unsafe { fmu_boundary::fmi3::scalars(vrs, nvr, n_values) }?;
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

/// The value references of a call of a type this FMU has no variables of.
///
/// # Safety
/// A non-null `vrs` points to `nvr` value references.
unsafe fn other_scalars<'a>(
    vrs: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
) -> Outcome<&'a [ValueReference]> {
    // SAFETY: as this function's contract says.
    unsafe { scalars(vrs, nvr, n_values, Of::Others) }
}

/// The names of the Enumeration variables, for messages.
fn enumeration_names() -> String {
    let names: Vec<&str> = ENUMERATION_VARIABLES
        .iter()
        .filter_map(|&vr| Variable::find(vr).map(|v| v.name))
        .collect();
    names.join(", ")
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

// ---------------------------------------------------------------------------
// Functions without an instance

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

// ---------------------------------------------------------------------------
// The functions whose body every FMU of the workspace shares: fmi3GetVersion,
// fmi3FreeInstance, the lifecycle, the types without variables, the clocks,
// the FMU states, Co-Simulation's.

fmu_boundary::fmi3_functions_of_every_fmu!(
    instance_type: Instance<Logger>,
    value_references: other_scalars,
);

// ---------------------------------------------------------------------------
// The car's own

fmu_boundary::instance_functions! {
    instance: fmi3Instance, instance_type: Instance<Logger>, status: fmi3Status, call: Call;

    /// `fmi3EnterEventMode`.
    fn fmi3EnterEventMode() = EnterEventMode => |instance| instance.enter_event_mode();

    // Getting and setting variable values

    /// `fmi3GetFloat64`: the core's Reals, and FMI 3.0's independent
    /// variable, the time, which the FMI 2.0 source does not declare.
    fn fmi3GetFloat64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *mut fmi3Float64,
        nValues: usize,
    ) = Get("Float64") => |instance| get_float64(
        scalars(valueReferences, nValueReferences, nValues, Of::Others)?,
        slice_mut(values, nValues, "values")?,
        FMI3_TIME,
        instance.simulation().time,
        |vrs, values| instance.get_real(vrs, values),
    );

    /// `fmi3SetFloat64`.
    fn fmi3SetFloat64(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        values: *const fmi3Float64,
        nValues: usize,
    ) = SetFloat64 => |instance| {
        let vrs = scalars(valueReferences, nValueReferences, nValues, Of::Others)?;
        refuse_setting_time(vrs, FMI3_TIME)?;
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

    // Event Mode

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
