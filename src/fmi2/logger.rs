//! Messages to the importer through its `fmi2CallbackLogger`.
//!
//! A message is always passed as the argument of a `"%s"` format, never as the
//! format itself, so that a `%` in a message cannot read the importer's stack.
//! Warnings and errors always reach the logger; other messages only when debug
//! logging is on for their category.

use std::ffi::{CString, c_int};

use crate::boundary::logging::{Category, Filter, Level, to_c_string};
use crate::boundary::{Face, Version};

use super::state_machine::MachineState;
use super::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::core::{Function, Log, LogKind, Phase};
use crate::interface::Kind;

/// The importer's logger and what it wants to hear.
#[derive(Debug)]
pub struct Logger {
    callback: Option<fmi2CallbackLogger>,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    filter: Filter,
}

impl Logger {
    /// A logger calling `callback` (if any) with `environment` and `instance_name`.
    pub fn new(
        callback: Option<fmi2CallbackLogger>,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        debug_logging: bool,
    ) -> Self {
        Self {
            callback,
            environment,
            instance_name: to_c_string(instance_name),
            filter: Filter::new(debug_logging),
        }
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// `fmi2SetDebugLogging`: `categories` empty means all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        self.filter.set(on, categories)
    }
}

impl Face for Logger {
    const VERSION: Version = Version::Fmi2;

    fn send(&self, level: Level, category: Category, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if !self.filter.passes(level, category) {
            return;
        }
        let message = to_c_string(message);
        // SAFETY: the importer gave this callback to fmi2Instantiate for this
        // instance; every pointer passed is a NUL-terminated string that lives
        // until the call returns, and the message is the argument of "%s".
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status(level) as c_int,
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

/// The core's messages, in the categories of the model description.
impl Log for Logger {
    fn wants(&self, kind: LogKind) -> bool {
        let (level, category) = Level::of(kind);
        self.callback.is_some() && self.filter.passes(level, category)
    }

    fn log(&self, kind: LogKind, message: &str) {
        let (level, category) = Level::of(kind);
        self.send(level, category, message);
    }

    fn phase_name(&self, phase: Phase) -> &'static str {
        MachineState::of(phase).name()
    }

    fn function_name(&self, function: Function) -> String {
        match function {
            Function::SetupExperiment => "fmi2SetupExperiment".to_owned(),
            Function::ExitInitializationMode => "fmi2ExitInitializationMode".to_owned(),
            Function::EnterEventMode => "fmi2EnterEventMode".to_owned(),
            Function::SetContinuousStates => "fmi2SetContinuousStates".to_owned(),
            Function::Get(kind) => format!("fmi2Get{}", self.type_name(kind)),
            Function::Set(kind) => format!("fmi2Set{}", self.type_name(kind)),
        }
    }

    fn type_name(&self, kind: Kind) -> &'static str {
        match kind {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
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
