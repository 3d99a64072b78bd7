//! The FMI 2.0 interfaces, Co-Simulation and Model Exchange, in one binary.
//!
//! A call from an importer enters [`exports`], which checks its pointers and
//! the [`state_machine`] of the instance's interface, then becomes a method
//! call on an [`instance`]. A Co-Simulation instance advances its
//! [`crate::simulation::Simulation`] itself; a Model Exchange instance
//! ([`model_exchange`]) gives the importer's solver its derivatives and event
//! indicator. Both give exact Jacobians ([`directional_derivative`]), talk
//! back through the importer's [`logger`], and keep FMU states in [`snapshot`].

pub mod directional_derivative;
pub mod exports;
pub mod instance;
pub mod logger;
pub mod model_exchange;
pub mod snapshot;
pub mod state_machine;
pub mod types;
