//! Messages to the importer through its `fmi2CallbackLogger`.
//!
//! A message is always passed as the argument of a `"%s"` format, never as the
//! format itself, so that a `%` in a message cannot read the importer's stack.

use std::ffi::{CStr, CString, c_int};

use super::state_machine::MachineState;
use super::types::{fmi2CallbackLogger, fmi2Status};
use crate::Phase;
use crate::logging::{self, Category, Environment, Level, to_c_string};
use crate::variable::Kind;

/// An FMI 2.0 instance's logger.
pub type Logger = logging::Logger<Callback>;

/// The importer's `fmi2CallbackLogger` and the instance name it is called with.
#[derive(Debug)]
pub struct Callback {
    function: fmi2CallbackLogger,
    instance_name: CString,
}

impl Callback {
    /// `function`, called with `instance_name`.
    pub fn new(function: fmi2CallbackLogger, instance_name: &str) -> Self {
        Self {
            function,
            instance_name: to_c_string(instance_name),
        }
    }
}

impl logging::Callback for Callback {
    const PREFIX: &'static str = "fmi2";
    const SETUP_FUNCTION: &'static str = "SetupExperiment";
    const IDENTITY_ARGUMENT: &'static str = "fmuGUID";

    fn phase_name(phase: Phase) -> &'static str {
        MachineState::of(phase).name()
    }

    fn type_name(kind: Kind) -> &'static str {
        match kind {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }

    fn call(&self, environment: Environment, level: Level, category: Category, message: &CStr) {
        // SAFETY: the importer gave this callback to fmi2Instantiate for this
        // instance; every pointer passed is a NUL-terminated string that lives
        // until the call returns, and the message is the argument of "%s".
        unsafe {
            (self.function)(
                environment.0,
                self.instance_name.as_ptr(),
                status(level) as c_int,
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

/// The status a message of `level` is logged with.
fn status(level: Level) -> fmi2Status {
    match level {
        Level::Ok => fmi2Status::fmi2OK,
        Level::Warning => fmi2Status::fmi2Warning,
        Level::Discard => fmi2Status::fmi2Discard,
        Level::Error => fmi2Status::fmi2Error,
    }
}
