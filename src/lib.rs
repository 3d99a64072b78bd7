//! SingleTrack: the single track vehicle model of M. Gerdts as an FMI 2.0
//! Co-Simulation FMU.
//!
//! Four layers with one direction of dependency:
//!
//! - [`model`]: the physics of `docs/model.md` in plain Rust;
//! - [`solver`]: the adaptive integrator, embedded Runge–Kutta pairs
//!   (Bogacki–Shampine 3(2), Tsitouras 5(4), Dormand–Prince 5(4)) chosen by
//!   the tolerance;
//! - [`core`]: the instance as any FMI version sees it: its phases, values,
//!   FMU states, event iteration and derivatives;
//! - [`fmi2`]: the FMI 2.0 C ABI over the core: exported functions, the
//!   standard's state machine, the importer's logger.
//!
//! [`interface`] is generated from the model description and binds the
//! variables of the XML to the fields of the model's structs.

pub mod core;
pub mod fmi2;
pub mod fmi3;
pub mod interface;
pub mod model;
pub mod simulation;
pub mod solver;
