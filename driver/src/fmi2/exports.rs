//! The driver's exported FMI 2.0 functions: the 25 common functions and the
//! 9 of Co-Simulation, 34 in all; Model Exchange's are not exported, since
//! the model description has no `<ModelExchange>` and FMI 2.0 asks a
//! Co-Simulation FMU for none of them.
//!
//! All but two are `fmu_boundary::fmi2_functions_of_every_fmu!`'s, whose
//! bodies every FMU of the workspace shares; the driver's own are
//! `fmi2SetInteger` and `fmi2GetDirectionalDerivative`. `fmi2Instantiate`
//! with `fmi2ModelExchange` returns null after a message: the core refuses
//! any interface but Co-Simulation.

#![allow(non_snake_case)]

use fmu_boundary::Refusal;
use fmu_boundary::fmi2::logger::Logger;
use fmu_boundary::fmi2::state_machine::Call;
use fmu_boundary::fmi2::types::*;
use fmu_boundary::pointers::slice;

use crate::core::Instance;

/// What an `fmi2Component` points to.
type Component = Instance<Logger>;

fmu_boundary::fmi2_functions_of_every_fmu!(instance_type: Component);

fmu_boundary::instance_functions! {
    instance: fmi2Component, instance_type: Component, status: fmi2Status, call: Call;

    /// `fmi2SetInteger`: the parameters `course` and `gear_start` before
    /// initialization ends.
    fn fmi2SetInteger(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer)
        = SetInteger
        => |instance| instance.set_integer(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);

    /// `fmi2GetDirectionalDerivative`: not provided
    /// (`providesDirectionalDerivative="false"`).
    fn fmi2GetDirectionalDerivative(
        _vUnknown_ref: *const fmi2ValueReference,
        _nUnknown: usize,
        _vKnown_ref: *const fmi2ValueReference,
        _nKnown: usize,
        _dvKnown: *const fmi2Real,
        _dvUnknown: *mut fmi2Real,
    ) = GetDirectionalDerivative => |_instance| Err(Refusal::error(
        "this FMU provides no directional derivatives (providesDirectionalDerivative=\"false\"): \
         the driver is a sampled controller whose outputs do not depend on its inputs directly",
    ));
}
