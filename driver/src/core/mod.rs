//! The driver's instance as any FMI version sees it, knowing no FMI
//! version: its lifecycle, the admission and clamping of values, the step,
//! FMU states and their serialization.
//!
//! A face (`fmi2`, `fmi3`) converts the importer's C arguments, checks its
//! standard's state machine against the instance's [`Phase`], calls one
//! method here, and maps the [`Success`] or [`Refusal`] to its status codes.
//! Arrows run one way: face → core → controller → course.
//!
//! What any FMU's instance has in common with this one (its phases, the
//! outcome of a call, the logger it is given) is `fmu_boundary`'s,
//! re-exported here; [`hosted`] is how the boundary sees this instance.

pub mod hosted;
pub mod instance;
pub mod snapshot;
#[cfg(test)]
mod test_logger;
#[cfg(test)]
mod tests;

pub use fmu_boundary::{
    Function, Handle, InterfaceKind, Log, LogKind, Outcome, Phase, Refusal, Severity, Success,
};
pub use instance::{Experiment, FmuState, Instance};
