//! A logger that records what the instance says, for the unit tests.

use std::cell::RefCell;

use crate::core::instance::Instance;
use crate::core::log::{Log, LogKind};
use crate::core::phase::{InterfaceKind, Phase};
use crate::interface::GUID;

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
