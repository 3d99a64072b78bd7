//! The exported FMI 2.0 functions of both interfaces: a thin C shim.
//!
//! The functions on an instance are generated from one table
//! (`fmu_boundary::instance_functions!`): each row gives the C
//! signature, the standard's [`Call`] for the state machine, and the one call
//! into [`crate::core`] it makes. The safety contract is written once, in
//! `fmu_boundary::with_instance`, for both FMI versions and every FMU. The
//! rows every FMU of the workspace shares are
//! `fmu_boundary::fmi2_functions_of_every_fmu!`'s; here are the car's own.

#![allow(non_snake_case)]

use fmu_boundary::fmi2::flag;
use fmu_boundary::pointers::{check_pointer, slice, slice_mut, write_out};

use crate::core::{Instance, Outcome, Success};
use crate::fmi2::logger::Logger;
use crate::fmi2::state_machine::Call;
use crate::fmi2::types::*;

/// What an `fmi2Component` points to.
type Component = Instance<Logger>;

const OK: Outcome = Ok(Success::Ok);

// ---------------------------------------------------------------------------
// The functions whose body every FMU of the workspace shares: the functions
// without an instance, the common ones but fmi2SetInteger and
// fmi2GetDirectionalDerivative, and Co-Simulation's.

fmu_boundary::fmi2_functions_of_every_fmu!(instance_type: Component);

// ---------------------------------------------------------------------------
// The car's own

fmu_boundary::instance_functions! {
    instance: fmi2Component, instance_type: Component, status: fmi2Status, call: Call;

    /// `fmi2SetInteger`. An unchanged discrete input in continuous-time mode
    /// is accepted (docs/fmu.md).
    fn fmi2SetInteger(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer)
        = SetInteger
        unless |instance| match (slice(vr, nvr, "vr"), slice(value, nvr, "value")) {
            (Ok(vrs), Ok(values)) => instance.holds_integer_inputs(vrs, values),
            _ => false,
        }
        => |instance| instance.set_integer(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);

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
