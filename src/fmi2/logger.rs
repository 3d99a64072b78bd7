//! Messages to the importer through its `fmi2CallbackLogger`.
//!
//! A message is always passed as the argument of a `"%s"` format, never as the
//! format itself, so that a `%` in a message cannot read the importer's stack.
//! Warnings and errors always reach the logger; other messages only when debug
//! logging is on for their category.

use std::ffi::{CString, c_int};

use super::state_machine::MachineState;
use super::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::core::{Function, Log, LogKind, Phase};
use crate::interface::Kind;

/// The `<LogCategories>` of the model description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// Lifecycle of the instance.
    Events,
    /// Calls that returned `fmi2Warning`.
    StatusWarning,
    /// Calls that returned `fmi2Error`.
    StatusError,
    /// Everything else, such as solver statistics.
    All,
}

impl Category {
    const ALL: [Category; 4] = [
        Category::Events,
        Category::StatusWarning,
        Category::StatusError,
        Category::All,
    ];

    fn name(self) -> &'static str {
        match self {
            Category::Events => "logEvents",
            Category::StatusWarning => "logStatusWarning",
            Category::StatusError => "logStatusError",
            Category::All => "logAll",
        }
    }

    fn c_name(self) -> &'static std::ffi::CStr {
        match self {
            Category::Events => c"logEvents",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusError => c"logStatusError",
            Category::All => c"logAll",
        }
    }

    fn from_name(name: &str) -> Option<Category> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The importer's logger and what it wants to hear.
#[derive(Debug)]
pub struct Logger {
    callback: Option<fmi2CallbackLogger>,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    debug_logging: bool,
    enabled: [bool; 4],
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
            debug_logging,
            enabled: [true; 4],
        }
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// `fmi2SetDebugLogging`: `categories` empty means all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut enabled = [categories.is_empty(); 4];
        for name in categories {
            let category = Category::from_name(name).ok_or_else(|| {
                format!(
                    "unknown log category \"{name}\"; the categories are logEvents, \
                     logStatusWarning, logStatusError and logAll"
                )
            })?;
            enabled[category as usize] = true;
        }
        self.debug_logging = on;
        self.enabled = enabled;
        Ok(())
    }

    /// Whether the importer wants messages of this status and category: the
    /// stepping path asks before it formats one, so that it allocates nothing
    /// while debug logging is off.
    pub fn wants_status(&self, status: fmi2Status, category: Category) -> bool {
        self.callback.is_some()
            && (status >= fmi2Status::fmi2Warning
                || (self.debug_logging && self.enabled[category as usize]))
    }

    /// Passes `message` to the importer if it wants messages of this status and category.
    pub fn log_status(&self, status: fmi2Status, category: Category, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if !self.wants_status(status, category) {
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
                status as c_int,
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
        let (status, category) = status_and_category(kind);
        self.wants_status(status, category)
    }

    fn log(&self, kind: LogKind, message: &str) {
        let (status, category) = status_and_category(kind);
        self.log_status(status, category, message);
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

fn status_and_category(kind: LogKind) -> (fmi2Status, Category) {
    match kind {
        LogKind::Event => (fmi2Status::fmi2OK, Category::Events),
        LogKind::Detail => (fmi2Status::fmi2OK, Category::All),
        LogKind::Warning => (fmi2Status::fmi2Warning, Category::StatusWarning),
        LogKind::Error => (fmi2Status::fmi2Error, Category::StatusError),
    }
}

/// A C string of `text`, with any interior NUL replaced so nothing is lost silently.
fn to_c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).unwrap_or_default()
}
