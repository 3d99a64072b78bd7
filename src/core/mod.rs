//! The instance as any FMI version sees it, knowing no FMI version: its
//! lifecycle, the admission and clamping of values, FMU states and their
//! serialization, the Model Exchange event iteration and the directional
//! derivatives.
//!
//! A face (such as [`crate::fmi2`]) converts the importer's C arguments,
//! checks its standard's state machine against the instance's [`Phase`],
//! calls one method here, and maps the [`Success`] or [`Refusal`] to its
//! status codes. Arrows run one way: face → core → simulation → model.

pub mod derivatives;
pub mod instance;
pub mod log;
pub mod model_exchange;
pub mod phase;
pub mod snapshot;
pub mod status;
#[cfg(test)]
mod test_logger;

pub use instance::{Experiment, FmuState, Instance, MIN_TOLERANCE};
pub use log::{Function, Log, LogKind};
pub use model_exchange::EventInfo;
pub use phase::{InterfaceKind, Phase};
pub use snapshot::Handle;
pub use status::{Outcome, Refusal, Severity, Success};
