//! FMI 3.0's own, for any FMU: its C types, its state machines of Model
//! Exchange and Co-Simulation, and its logger callback. An FMU's exported
//! `fmi3*` functions are written with these.

pub mod logger;
pub mod state_machine;
pub mod types;

use crate::Returned;
use types::fmi3Status;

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
