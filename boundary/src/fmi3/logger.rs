//! Messages to the importer through its `fmi3LogMessageCallback`, which
//! takes the message as it is (FMI 3.0 has no format string).

use std::ffi::CStr;

use super::state_machine::state_name;
use super::types::{fmi3LogMessageCallback, fmi3Status};
use crate::Phase;
use crate::logging::{self, Category, Environment, Level};
use crate::variable::Kind;

/// An FMI 3.0 instance's logger.
pub type Logger = logging::Logger<Callback>;

/// The importer's `fmi3LogMessageCallback`.
#[derive(Debug)]
pub struct Callback(pub fmi3LogMessageCallback);

impl logging::Callback for Callback {
    const PREFIX: &'static str = "fmi3";
    const SETUP_FUNCTION: &'static str = "EnterInitializationMode";
    const IDENTITY_ARGUMENT: &'static str = "instantiationToken";

    fn phase_name(phase: Phase) -> &'static str {
        state_name(phase)
    }

    fn type_name(kind: Kind) -> &'static str {
        match kind {
            Kind::Real => "Float64",
            Kind::Integer => "Int32",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }

    fn call(&self, environment: Environment, level: Level, category: Category, message: &CStr) {
        // SAFETY: the importer gave this callback at instantiation for this
        // instance; both strings are NUL-terminated and live until it returns.
        unsafe {
            (self.0)(
                environment.0,
                status(level),
                category.c_name().as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// The status a message of `level` is logged with.
fn status(level: Level) -> fmi3Status {
    match level {
        Level::Ok => fmi3Status::fmi3OK,
        Level::Warning => fmi3Status::fmi3Warning,
        Level::Discard => fmi3Status::fmi3Discard,
        Level::Error => fmi3Status::fmi3Error,
    }
}
