//! FMI 3.0's own, for any FMU: its C types, its state machines of Model
//! Exchange and Co-Simulation, its logger callback and the checks of its
//! instantiation functions. An FMU's exported `fmi3*` functions are written
//! with these.

pub mod instantiate;
pub mod logger;
pub mod state_machine;
pub mod types;

use crate::Returned;
use types::{fmi3Boolean, fmi3False, fmi3Status, fmi3True};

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
