//! The exported FMI 2.0 functions of both interfaces: a thin C shim.
//!
//! The functions on an instance are generated from one table
//! (`fmu_boundary::instance_functions!`): each row gives the C
//! signature, the standard's [`Call`] for the state machine, and the one call
//! into [`crate::core`] it makes. The safety contract is written once, in
//! `fmu_boundary::with_instance`, for both FMI versions and every FMU.

#![allow(non_snake_case)]

use std::ffi::c_char;

use fmu_boundary::fmi2::instantiate::instantiate;
use fmu_boundary::fmi2::{boolean, flag};
use fmu_boundary::pointers::{check_pointer, slice, slice_mut, write_out};
use fmu_boundary::{fmu_states, set_debug_logging};

use crate::core::{Instance, Outcome, Refusal, Success};
use crate::fmi2::logger::Logger;
use crate::fmi2::state_machine::Call;
use crate::fmi2::types::*;
use crate::interface::Kind;

/// What an `fmi2Component` points to.
type Component = Instance<Logger>;

const OK: Outcome = Ok(Success::Ok);

/// A status kind that no status function of this FMU reports.
fn not_available(kind: fmi2StatusKind) -> Outcome {
    Err(Refusal::discard(format!(
        "status kind {kind} is not available; this FMU never returns fmi2Pending or fmi2Discard from fmi2DoStep"
    )))
}

// ---------------------------------------------------------------------------
// Functions without an instance

/// `fmi2GetTypesPlatform`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

/// `fmi2GetVersion`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

/// `fmi2Instantiate`: null when the arguments do not describe an instance of this FMU.
///
/// # Safety
/// Every pointer is null or valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: the pointers are null or valid, as this function's contract says.
    unsafe {
        instantiate(
            instanceName,
            fmuType,
            fmuGUID,
            functions,
            loggingOn,
            Component::instantiate,
        )
    }
}

/// `fmi2FreeInstance`, which also frees the FMU states the importer did not.
/// A pointer that is no live instance is left alone.
///
/// # Safety
/// `c` is any pointer; no other call on the same instance runs at the same time.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: as this function's contract says.
    unsafe { fmu_boundary::free::<Component>(c) }
}

fmu_boundary::instance_functions! {
    instance: fmi2Component, instance_type: Component, status: fmi2Status, call: Call;

    /// `fmi2SetDebugLogging`: `categories` holds `nCategories` C strings.
    fn fmi2SetDebugLogging(
        loggingOn: fmi2Boolean,
        nCategories: usize,
        categories: *const fmi2String,
    ) = SetDebugLogging
        => |instance| set_debug_logging(instance, boolean(loggingOn), nCategories, categories);

    // Initialisation, termination, reset

    /// `fmi2SetupExperiment`.
    fn fmi2SetupExperiment(
        toleranceDefined: fmi2Boolean,
        tolerance: fmi2Real,
        startTime: fmi2Real,
        stopTimeDefined: fmi2Boolean,
        stopTime: fmi2Real,
    ) = SetupExperiment => |instance| instance.setup_experiment(
        boolean(toleranceDefined).then_some(tolerance),
        startTime,
        boolean(stopTimeDefined).then_some(stopTime),
    );

    /// `fmi2EnterInitializationMode`.
    fn fmi2EnterInitializationMode() = EnterInitializationMode
        => |instance| instance.enter_initialization_mode();

    /// `fmi2ExitInitializationMode`.
    fn fmi2ExitInitializationMode() = ExitInitializationMode
        => |instance| instance.exit_initialization_mode();

    /// `fmi2Terminate`.
    fn fmi2Terminate() = Terminate => |instance| instance.terminate();

    /// `fmi2Reset`.
    fn fmi2Reset() = Reset => |instance| instance.reset();

    // Getting and setting variable values

    /// `fmi2GetReal`.
    fn fmi2GetReal(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) = GetReal
        => |instance| instance.get_real(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);

    /// `fmi2GetInteger`.
    fn fmi2GetInteger(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer)
        = GetInteger
        => |instance| instance.get_integer(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);

    /// `fmi2GetBoolean`: this FMU has no Boolean variables.
    fn fmi2GetBoolean(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean)
        = GetBoolean => |instance| {
        slice_mut(value, nvr, "value")?;
        instance.refuse_unknown_kind(slice(vr, nvr, "vr")?, Kind::Boolean)
    };

    /// `fmi2GetString`: this FMU has no String variables.
    fn fmi2GetString(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String)
        = GetString => |instance| {
        slice_mut(value, nvr, "value")?;
        instance.refuse_unknown_kind(slice(vr, nvr, "vr")?, Kind::String)
    };

    /// `fmi2SetReal`.
    fn fmi2SetReal(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) = SetReal
        => |instance| instance.set_real(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);

    /// `fmi2SetInteger`. An unchanged discrete input in continuous-time mode
    /// is accepted (docs/fmu.md).
    fn fmi2SetInteger(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer)
        = SetInteger
        unless |instance| match (slice(vr, nvr, "vr"), slice(value, nvr, "value")) {
            (Ok(vrs), Ok(values)) => instance.holds_integer_inputs(vrs, values),
            _ => false,
        }
        => |instance| instance.set_integer(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);

    /// `fmi2SetBoolean`: this FMU has no Boolean variables.
    fn fmi2SetBoolean(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean)
        = SetBoolean => |instance| {
        slice(value, nvr, "value")?;
        instance.refuse_unknown_kind(slice(vr, nvr, "vr")?, Kind::Boolean)
    };

    /// `fmi2SetString`: this FMU has no String variables.
    fn fmi2SetString(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String)
        = SetString => |instance| {
        slice(value, nvr, "value")?;
        instance.refuse_unknown_kind(slice(vr, nvr, "vr")?, Kind::String)
    };

    // FMU states: a handle is looked up among the instance's own, not read.

    /// `fmi2GetFMUstate`: copies the instance into `*FMUstate`, reusing the
    /// state already there.
    fn fmi2GetFMUstate(FMUstate: *mut fmi2FMUstate) = GetFMUstate
        => |instance| fmu_states::get(instance, FMUstate);

    /// `fmi2SetFMUstate`: restores time, state, inputs, parameters and phase.
    fn fmi2SetFMUstate(FMUstate: fmi2FMUstate) = SetFMUstate => |instance| instance.set_fmu_state(FMUstate);

    /// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to null.
    fn fmi2FreeFMUstate(FMUstate: *mut fmi2FMUstate) = FreeFMUstate
        => |instance| fmu_states::free(instance, FMUstate);

    /// `fmi2SerializedFMUstateSize`.
    fn fmi2SerializedFMUstateSize(FMUstate: fmi2FMUstate, size: *mut usize) = SerializedFMUstateSize
        => |instance| fmu_states::serialized_size(instance, FMUstate, size);

    /// `fmi2SerializeFMUstate`.
    fn fmi2SerializeFMUstate(FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize)
        = SerializeFMUstate
        => |instance| fmu_states::serialize(instance, FMUstate, serializedState.cast(), size);

    /// `fmi2DeSerializeFMUstate`: into the state at `*FMUstate`, or a new one.
    fn fmi2DeSerializeFMUstate(
        serializedState: *const fmi2Byte,
        size: usize,
        FMUstate: *mut fmi2FMUstate,
    ) = DeSerializeFMUstate
        => |instance| fmu_states::deserialize(instance, serializedState.cast(), size, FMUstate);

    // Derivatives

    /// `fmi2GetDirectionalDerivative`: exact, by automatic differentiation.
    fn fmi2GetDirectionalDerivative(
        vUnknown_ref: *const fmi2ValueReference,
        nUnknown: usize,
        vKnown_ref: *const fmi2ValueReference,
        nKnown: usize,
        dvKnown: *const fmi2Real,
        dvUnknown: *mut fmi2Real,
    ) = GetDirectionalDerivative => |instance| instance.get_directional_derivative(
        slice(vUnknown_ref, nUnknown, "vUnknown_ref")?,
        slice(vKnown_ref, nKnown, "vKnown_ref")?,
        slice(dvKnown, nKnown, "dvKnown")?,
        slice_mut(dvUnknown, nUnknown, "dvUnknown")?,
    );

    /// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
    fn fmi2SetRealInputDerivatives(
        _vr: *const fmi2ValueReference,
        _nvr: usize,
        _order: *const fmi2Integer,
        _value: *const fmi2Real,
    ) = SetRealInputDerivatives => |_instance| Err(Refusal::error(
        "this FMU holds inputs constant over a step and cannot interpolate them \
         (canInterpolateInputs=\"false\")",
    ));

    /// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder="0"`).
    fn fmi2GetRealOutputDerivatives(
        _vr: *const fmi2ValueReference,
        _nvr: usize,
        _order: *const fmi2Integer,
        _value: *mut fmi2Real,
    ) = GetRealOutputDerivatives => |_instance| Err(Refusal::error(
        "this FMU provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
    ));

    // Co-Simulation: stepping and status

    /// `fmi2DoStep`.
    fn fmi2DoStep(
        currentCommunicationPoint: fmi2Real,
        communicationStepSize: fmi2Real,
        _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    ) = DoStep => |instance| instance.do_step(currentCommunicationPoint, communicationStepSize);

    /// `fmi2CancelStep`: there is never a pending step to cancel.
    fn fmi2CancelStep() = CancelStep => |_instance| OK;

    /// `fmi2GetStatus`: no step is ever pending, so no status kind applies.
    fn fmi2GetStatus(s: fmi2StatusKind, _value: *mut fmi2Status) = GetStatus
        => |_instance| not_available(s);

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the FMU's time.
    fn fmi2GetRealStatus(s: fmi2StatusKind, value: *mut fmi2Real) = GetRealStatus
        => |instance| {
        if s == fmi2LastSuccessfulTime {
            write_out(value, instance.last_successful_time(), "value")?;
            OK
        } else {
            not_available(s)
        }
    };

    /// `fmi2GetIntegerStatus`: no integer status kind exists.
    fn fmi2GetIntegerStatus(s: fmi2StatusKind, _value: *mut fmi2Integer) = GetIntegerStatus
        => |_instance| not_available(s);

    /// `fmi2GetBooleanStatus`: `fmi2Terminated` is always false (the model
    /// never asks to stop).
    fn fmi2GetBooleanStatus(s: fmi2StatusKind, value: *mut fmi2Boolean) = GetBooleanStatus
        => |_instance| {
        if s == fmi2Terminated {
            write_out(value, fmi2False, "value")?;
            OK
        } else {
            not_available(s)
        }
    };

    /// `fmi2GetStringStatus`: `fmi2PendingStatus` applies only to pending steps.
    fn fmi2GetStringStatus(s: fmi2StatusKind, _value: *mut fmi2String) = GetStringStatus
        => |_instance| not_available(s);

    // Model Exchange

    /// `fmi2EnterEventMode`.
    fn fmi2EnterEventMode() = EnterEventMode => |instance| instance.enter_event_mode();

    /// `fmi2NewDiscreteStates`.
    fn fmi2NewDiscreteStates(fmi2eventInfo: *mut fmi2EventInfo) = NewDiscreteStates
        => |instance| {
        // Checked before the event iteration changes anything.
        check_pointer(fmi2eventInfo, "fmi2eventInfo", 1)?;
        let info = instance.new_discrete_states()?;
        let event_info = fmi2EventInfo {
            newDiscreteStatesNeeded: flag(info.new_discrete_states_needed),
            terminateSimulation: flag(info.terminate_simulation),
            nominalsOfContinuousStatesChanged: flag(info.nominals_of_continuous_states_changed),
            valuesOfContinuousStatesChanged: flag(info.values_of_continuous_states_changed),
            nextEventTimeDefined: flag(info.next_event_time.is_some()),
            nextEventTime: info.next_event_time.unwrap_or(0.0),
        };
        write_out(fmi2eventInfo, event_info, "fmi2eventInfo")?;
        OK
    };

    /// `fmi2EnterContinuousTimeMode`.
    fn fmi2EnterContinuousTimeMode() = EnterContinuousTimeMode
        => |instance| instance.enter_continuous_time_mode();

    /// `fmi2CompletedIntegratorStep`.
    fn fmi2CompletedIntegratorStep(
        _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
        enterEventMode: *mut fmi2Boolean,
        terminateSimulation: *mut fmi2Boolean,
    ) = CompletedIntegratorStep => |instance| {
        check_pointer(enterEventMode, "enterEventMode", 1)?;
        check_pointer(terminateSimulation, "terminateSimulation", 1)?;
        let (event, terminate) = instance.completed_integrator_step()?;
        write_out(enterEventMode, flag(event), "enterEventMode")?;
        write_out(terminateSimulation, flag(terminate), "terminateSimulation")?;
        OK
    };

    /// `fmi2SetTime`.
    fn fmi2SetTime(time: fmi2Real) = SetTime => |instance| instance.set_time(time);

    /// `fmi2SetContinuousStates`.
    fn fmi2SetContinuousStates(x: *const fmi2Real, nx: usize) = SetContinuousStates
        => |instance| instance.set_continuous_states(slice(x, nx, "x")?);

    /// `fmi2GetDerivatives`.
    fn fmi2GetDerivatives(derivatives: *mut fmi2Real, nx: usize) = GetDerivatives
        => |instance| instance.get_derivatives(slice_mut(derivatives, nx, "derivatives")?);

    /// `fmi2GetEventIndicators`.
    fn fmi2GetEventIndicators(eventIndicators: *mut fmi2Real, ni: usize) = GetEventIndicators
        => |instance| instance.get_event_indicators(slice_mut(eventIndicators, ni, "eventIndicators")?);

    /// `fmi2GetContinuousStates`.
    fn fmi2GetContinuousStates(x: *mut fmi2Real, nx: usize) = GetContinuousStates
        => |instance| instance.get_continuous_states(slice_mut(x, nx, "x")?);

    /// `fmi2GetNominalsOfContinuousStates`.
    fn fmi2GetNominalsOfContinuousStates(x_nominal: *mut fmi2Real, nx: usize)
        = GetNominalsOfContinuousStates
        => |instance| instance.get_nominals_of_continuous_states(slice_mut(x_nominal, nx, "x_nominal")?);
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2Status::{fmi2Discard, fmi2Error, fmi2OK};

    fn instantiate(fmu_type: fmi2Type) -> fmi2Component {
        let functions = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let guid = std::ffi::CString::new(crate::interface::GUID).unwrap();
        // SAFETY: valid strings and callbacks, copied by fmi2Instantiate.
        unsafe {
            fmi2Instantiate(
                c"test".as_ptr(),
                fmu_type,
                guid.as_ptr(),
                std::ptr::null(),
                &functions,
                fmi2False,
                fmi2False,
            )
        }
    }

    #[test]
    fn a_freed_foreign_or_misaligned_component_is_refused_without_being_read() {
        let live = instantiate(fmi2CoSimulation);
        assert!(!live.is_null());
        // SAFETY: `live` is an instance; the others are refused before any read.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(live), fmi2OK);
            let misaligned = live.cast::<u8>().wrapping_add(1).cast();
            assert_eq!(fmi2ExitInitializationMode(misaligned), fmi2Error);
            // Memory that is no instance, filled with what a stale read would see.
            let mut foreign = [u64::MAX; 64];
            assert_eq!(fmi2Terminate(foreign.as_mut_ptr().cast()), fmi2Error);
            assert_eq!(fmi2Reset(std::ptr::null_mut()), fmi2Error);
            fmi2FreeInstance(live);
            assert_eq!(fmi2Terminate(live), fmi2Error);
            // A second free is a no-op, not a double free.
            fmi2FreeInstance(live);
            fmi2FreeInstance(foreign.as_mut_ptr().cast());
        }
    }

    #[test]
    fn instances_stay_distinct_while_others_come_and_go() {
        let first = instantiate(fmi2CoSimulation);
        let second = instantiate(fmi2ModelExchange);
        // SAFETY: both are instances until they are freed below.
        unsafe {
            fmi2FreeInstance(first);
            assert_eq!(fmi2EnterInitializationMode(second), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(second), fmi2OK);
            assert_eq!(fmi2EnterContinuousTimeMode(second), fmi2OK);
            fmi2FreeInstance(second);
        }
    }

    #[test]
    fn a_status_kind_that_does_not_apply_is_discarded() {
        let c = instantiate(fmi2CoSimulation);
        // SAFETY: `c` is an instance; `value` is writable.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
            let mut value = fmi2OK;
            assert_eq!(fmi2GetStatus(c, fmi2DoStepStatus, &mut value), fmi2Discard);
            let mut time = f64::NAN;
            assert_eq!(
                fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut time),
                fmi2OK
            );
            assert_eq!(time, 0.0);
            fmi2FreeInstance(c);
        }
    }
}
