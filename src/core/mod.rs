//! The instance as any FMI version sees it, knowing no FMI version: its
//! lifecycle, the admission and clamping of values, FMU states and their
//! serialization, the Model Exchange event iteration and the directional
//! derivatives.
//!
//! A face (such as [`crate::fmi2`]) converts the importer's C arguments,
//! checks its standard's state machine against the instance's [`Phase`],
//! calls one method here, and maps the [`Success`] or [`Refusal`] to its
//! status codes. Arrows run one way: face → core → simulation → model.
//!
//! What any FMU's instance has in common with this one (its phases, the
//! outcome of a call, the logger it is given) is `fmu_boundary`'s, re-exported
//! here; [`hosted`] is how the boundary sees this instance.

pub mod derivatives;
pub mod hosted;
pub mod instance;
pub mod model_exchange;
pub mod snapshot;
#[cfg(test)]
mod test_logger;

pub use fmu_boundary::{
    Function, Handle, InterfaceKind, Log, LogKind, Outcome, Phase, Refusal, Severity, Success,
};
pub use instance::{Experiment, FmuState, Instance, MIN_TOLERANCE};
pub use model_exchange::EventInfo;
