//! A logger that records every message an instance sends, wanted or not,
//! for the unit tests of the FMUs' cores (feature `recording-logger`).
//!
//! It names the types in FMI 3.0's words and the functions as a face would,
//! without a prefix (`GetInt32`, `setup`), but some in a way of its own
//! (`SetContinuousStates` as `set-continuous-states`, every phase but step
//! mode as "another phase"), so that a test can tell that a message takes
//! its names from the logger.

use std::cell::RefCell;

use crate::log::{Function, Log, LogKind};
use crate::phase::Phase;
use crate::variable::Kind;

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
            Function::SetupExperiment => self.setup_function().to_owned(),
            Function::Get(kind) => format!("Get{}", self.type_name(kind)),
            Function::Set(kind) => format!("Set{}", self.type_name(kind)),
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
