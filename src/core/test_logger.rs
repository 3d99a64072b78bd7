//! A logger that records what the instance says, for the unit tests.

use std::cell::RefCell;

use crate::core::instance::Instance;
use crate::core::{Function, InterfaceKind, Log, LogKind, Phase};
use crate::interface::{GUID, Kind};

/// Every message, wanted or not, with its kind.
#[derive(Debug, Default)]
pub struct RecordingLogger {
    pub messages: RefCell<Vec<(LogKind, String)>>,
}

impl RecordingLogger {
    /// The messages of `kind`.
    pub fn of(&self, kind: LogKind) -> Vec<String> {
        self.messages
            .borrow()
            .iter()
            .filter(|(k, _)| *k == kind)
            .map(|(_, m)| m.clone())
            .collect()
    }
}

impl Log for RecordingLogger {
    fn wants(&self, _kind: LogKind) -> bool {
        true
    }

    fn log(&self, kind: LogKind, message: &str) {
        self.messages.borrow_mut().push((kind, message.to_owned()));
    }

    fn prefix(&self) -> &'static str {
        ""
    }

    fn identity_argument(&self) -> &'static str {
        "token"
    }

    fn setup_function(&self) -> &'static str {
        "setup"
    }

    fn function_name(&self, function: Function) -> String {
        match function {
            Function::SetContinuousStates => "set-continuous-states".to_owned(),
            other => format!("{other:?}"),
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

    fn phase_name(&self, phase: Phase) -> &'static str {
        match phase {
            Phase::StepMode => "step mode",
            _ => "another phase",
        }
    }
}

/// A fresh instance of `interface` with a recording logger.
pub fn test_instance(interface: InterfaceKind) -> Instance<RecordingLogger> {
    Instance::instantiate(interface, GUID, RecordingLogger::default())
        .map_err(|(_, refusal)| refusal)
        .unwrap()
}
