//! FMI 2.0's own, for any FMU: its C types, its state machines of
//! Co-Simulation and Model Exchange, its logger callback and the checks of
//! `fmi2Instantiate`. An FMU's exported `fmi2*` functions are written with
//! these.

pub mod functions;
pub mod instantiate;
pub mod logger;
pub mod state_machine;
pub mod types;

use crate::{Outcome, Refusal, Returned};
use types::{fmi2Boolean, fmi2False, fmi2Status, fmi2StatusKind, fmi2True};

/// An importer's `fmi2Boolean`: any value but `fmi2False` is true.
pub fn boolean(b: fmi2Boolean) -> bool {
    b != fmi2False
}

/// A Rust `bool` as the importer reads it.
pub fn flag(b: bool) -> fmi2Boolean {
    if b { fmi2True } else { fmi2False }
}

/// What a guarded call came to, as the importer reads it.
impl From<Returned> for fmi2Status {
    fn from(returned: Returned) -> Self {
        match returned {
            Returned::Ok => fmi2Status::fmi2OK,
            Returned::Warning => fmi2Status::fmi2Warning,
            Returned::Discard => fmi2Status::fmi2Discard,
            Returned::Error => fmi2Status::fmi2Error,
        }
    }
}

/// A status kind that no status function of the workspace's FMUs reports.
pub fn not_available(kind: fmi2StatusKind) -> Outcome {
    Err(Refusal::discard(format!(
        "status kind {kind} is not available; this FMU never returns fmi2Pending or fmi2Discard from fmi2DoStep"
    )))
}
