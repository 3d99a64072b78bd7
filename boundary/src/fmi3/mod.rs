//! FMI 3.0's own, for any FMU: its C types, its state machines of Model
//! Exchange and Co-Simulation, its logger callback and the checks of its
//! instantiation functions. An FMU's exported `fmi3*` functions are written
//! with these.

pub mod functions;
pub mod instantiate;
pub mod logger;
pub mod state_machine;
pub mod types;

use crate::pointers::slice;
use crate::{Outcome, Refusal, Returned, ValueReference};
use types::{fmi3Boolean, fmi3False, fmi3Status, fmi3True, fmi3ValueReference};

/// An importer's `fmi3Boolean`, received as its byte: any value but 0 is true.
pub fn boolean(b: fmi3Boolean) -> bool {
    b != fmi3False
}

/// A Rust `bool` as the importer reads it.
pub fn flag(b: bool) -> fmi3Boolean {
    if b { fmi3True } else { fmi3False }
}

/// What a guarded call came to, as the importer reads it.
impl From<Returned> for fmi3Status {
    fn from(returned: Returned) -> Self {
        match returned {
            Returned::Ok => fmi3Status::fmi3OK,
            Returned::Warning => fmi3Status::fmi3Warning,
            Returned::Discard => fmi3Status::fmi3Discard,
            Returned::Error => fmi3Status::fmi3Error,
        }
    }
}

/// A capability the FMU does not provide, and the attribute that says so.
pub fn not_provided(what: &str) -> Outcome {
    Err(Refusal::error(format!("this FMU {what}")))
}

/// The value references of a get or set call, checked against `nValues`:
/// every variable of the workspace's FMUs is a scalar, so there is one
/// value each.
///
/// # Safety
/// A non-null `vrs` points to `nvr` value references.
pub unsafe fn scalars<'a>(
    vrs: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
) -> Outcome<&'a [ValueReference]> {
    if n_values != nvr {
        return Err(Refusal::error(format!(
            "nValues = {n_values} for {nvr} value references; every variable of this FMU \
             is a scalar, so nValues must be {nvr}"
        )));
    }
    // SAFETY: as this function's contract says.
    Ok(unsafe { slice(vrs, nvr, "valueReferences") }?)
}

/// `fmi3GetFloat64` of an FMU whose FMI 3.0 model description adds the
/// independent variable, the time (value reference `time_vr`), to the
/// variables of its FMI 2.0 source: `get_real` reads the others, in one
/// call unless the time is among them.
pub fn get_float64(
    vrs: &[ValueReference],
    values: &mut [f64],
    time_vr: ValueReference,
    time: f64,
    get_real: impl Fn(&[ValueReference], &mut [f64]) -> Outcome,
) -> Outcome {
    if !vrs.contains(&time_vr) {
        // The stepping path: one call, one evaluation of the model.
        return get_real(vrs, values);
    }
    for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
        if vr == time_vr {
            *value = time;
        } else {
            get_real(&[vr], std::slice::from_mut(value))?;
        }
    }
    Ok(crate::Success::Ok)
}

/// Refuses an `fmi3SetFloat64` of the independent variable, the time
/// (value reference `time_vr`), which the importer never sets directly.
pub fn refuse_setting_time(vrs: &[ValueReference], time_vr: ValueReference) -> Outcome<()> {
    if vrs.contains(&time_vr) {
        Err(Refusal::error(format!(
            "value reference {time_vr} is the independent variable, the time: Model \
             Exchange sets it with fmi3SetTime, and fmi3DoStep advances it in Co-Simulation"
        )))
    } else {
        Ok(())
    }
}
