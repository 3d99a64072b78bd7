//! FMI 2.0's own, for any FMU: its C types, its state machines of
//! Co-Simulation and Model Exchange, and its logger callback. An FMU's
//! exported `fmi2*` functions are written with these.

pub mod logger;
pub mod state_machine;
pub mod types;

use crate::Returned;
use types::fmi2Status;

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
