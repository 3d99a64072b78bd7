//! How the instance talks to the importer: through a logger the face
//! provides, which knows the importer's callback, what it wants to hear, and
//! the names its standard gives the phases, functions and types.

use crate::phase::Phase;
use crate::variable::Kind;

/// The kinds of message the instance sends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogKind {
    /// A step in the instance's life: instantiated, initialized, an event
    /// of the model (the car stopped).
    Event,
    /// Solver statistics and the like.
    Detail,
    /// Something was adjusted and the call went on.
    Warning,
    /// A call was refused.
    Error,
}

/// The functions of its standard that the instance's messages point the
/// importer to; the face names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetupExperiment,
    ExitInitializationMode,
    EnterEventMode,
    SetContinuousStates,
    Get(Kind),
    Set(Kind),
}

/// A logger, as the face provides it.
pub trait Log {
    /// Whether the importer wants messages of this kind. The stepping path
    /// asks before it formats one, so that it allocates nothing while debug
    /// logging is off.
    fn wants(&self, kind: LogKind) -> bool;

    /// Passes `message` on if the importer wants messages of this kind.
    fn log(&self, kind: LogKind, message: &str);

    /// The standard's name of `phase`, for messages ("step complete" in FMI
    /// 2.0 is "Step Mode" in FMI 3.0).
    fn phase_name(&self, phase: Phase) -> &'static str;

    /// The prefix of the standard's function names (`fmi2`, `fmi3`).
    fn prefix(&self) -> &'static str;

    /// The standard's name, without the prefix, of the function that sets the
    /// tolerance, start and stop time (`SetupExperiment`, `EnterInitializationMode`).
    fn setup_function(&self) -> &'static str;

    /// The standard's name of `function`, for messages (`fmi2SetReal`, `fmi3SetFloat64`).
    fn function_name(&self, function: Function) -> String {
        let prefix = self.prefix();
        match function {
            Function::SetupExperiment => format!("{prefix}{}", self.setup_function()),
            Function::ExitInitializationMode => format!("{prefix}ExitInitializationMode"),
            Function::EnterEventMode => format!("{prefix}EnterEventMode"),
            Function::SetContinuousStates => format!("{prefix}SetContinuousStates"),
            Function::Get(kind) => format!("{prefix}Get{}", self.type_name(kind)),
            Function::Set(kind) => format!("{prefix}Set{}", self.type_name(kind)),
        }
    }

    /// The argument of instantiation that names the FMU (`fmuGUID`,
    /// `instantiationToken`), for messages.
    fn identity_argument(&self) -> &'static str;

    /// The standard's name of a variable type, for messages (`Real`, `Float64`).
    fn type_name(&self, kind: Kind) -> &'static str;

    fn error(&self, message: &str) {
        self.log(LogKind::Error, message);
    }

    fn event(&self, message: &str) {
        self.log(LogKind::Event, message);
    }

    fn warning(&self, message: &str) {
        self.log(LogKind::Warning, message);
    }

    /// An event, formatted only if it is wanted.
    fn event_with(&self, message: impl FnOnce() -> String)
    where
        Self: Sized,
    {
        if self.wants(LogKind::Event) {
            self.log(LogKind::Event, &message());
        }
    }

    /// A detail, formatted only if it is wanted.
    fn detail_with(&self, message: impl FnOnce() -> String)
    where
        Self: Sized,
    {
        if self.wants(LogKind::Detail) {
            self.log(LogKind::Detail, &message());
        }
    }
}
