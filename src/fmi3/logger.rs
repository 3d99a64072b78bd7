//! Messages to the importer through its `fmi3LogMessageCallback`, which
//! takes the message as it is (FMI 3.0 has no format string). Warnings and
//! errors always reach the callback; other messages only while debug logging
//! is on for their category.

use std::ffi::CString;

use super::state_machine::state_name;
use super::types::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status};
use crate::boundary::logging::{Category, Filter, Level, to_c_string};
use crate::boundary::{Face, Version};
use crate::core::{Function, Log, LogKind, Phase};
use crate::interface::Kind;

/// The importer's callback and what it wants to hear.
#[derive(Debug)]
pub struct Logger {
    callback: Option<fmi3LogMessageCallback>,
    environment: fmi3InstanceEnvironment,
    filter: Filter,
}

impl Logger {
    /// A logger calling `callback` (if any) with `environment`.
    pub fn new(
        callback: Option<fmi3LogMessageCallback>,
        environment: fmi3InstanceEnvironment,
        debug_logging: bool,
    ) -> Self {
        Self {
            callback,
            environment,
            filter: Filter::new(debug_logging),
        }
    }

    /// `fmi3SetDebugLogging`: `categories` empty means all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        self.filter.set(on, categories)
    }
}

impl Face for Logger {
    const VERSION: Version = Version::Fmi3;

    fn send(&self, level: Level, category: Category, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if !self.filter.passes(level, category) {
            return;
        }
        let message: CString = to_c_string(message);
        // SAFETY: the importer gave this callback at instantiation for this
        // instance; both strings are NUL-terminated and live until it returns.
        unsafe {
            callback(
                self.environment,
                status(level),
                category.c_name().as_ptr(),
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
        state_name(phase)
    }

    fn function_name(&self, function: Function) -> String {
        match function {
            Function::SetupExperiment => "fmi3EnterInitializationMode".to_owned(),
            Function::ExitInitializationMode => "fmi3ExitInitializationMode".to_owned(),
            Function::EnterEventMode => "fmi3EnterEventMode".to_owned(),
            Function::SetContinuousStates => "fmi3SetContinuousStates".to_owned(),
            Function::Get(kind) => format!("fmi3Get{}", self.type_name(kind)),
            Function::Set(kind) => format!("fmi3Set{}", self.type_name(kind)),
        }
    }

    fn type_name(&self, kind: Kind) -> &'static str {
        match kind {
            Kind::Real => "Float64",
            Kind::Integer => "Int32",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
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
