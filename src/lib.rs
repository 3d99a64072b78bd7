//! SingleTrack: the single track vehicle model of M. Gerdts as an FMI 2.0
//! Co-Simulation FMU.
//!
//! Three layers with one direction of dependency:
//!
//! - [`model`]: the physics of `docs/model.md` in plain Rust;
//! - [`solver`]: the adaptive Dormand–Prince integrator;
//! - [`fmi2`]: the FMI 2.0 C ABI: exported functions, the instance and its
//!   state machine, logging, FMU states.
//!
//! [`interface`] is generated from the model description and binds the
//! variables of the XML to the fields of the model's structs.

pub mod fmi2;
pub mod interface;
pub mod model;
pub mod simulation;
pub mod solver;
