//! SingleTrackDriver: a path-following driver for the SingleTrack car as an
//! FMI 2.0 and FMI 3.0 Co-Simulation FMU (docs/driver.md).
//!
//! Layers with one direction of dependency:
//!
//! - [`course`]: the double lane change and the closed track as samples,
//!   the projection onto them and the speed profile;
//! - [`controller`]: Stanley steering with feedforward, the speed PI, the
//!   brake and the gears, one communication step at a time;
//! - [`core`]: the instance as any FMI version sees it: its phases, values,
//!   step and FMU states;
//! - the FMI faces over the core, on the C boundary of `fmu_boundary`.
//!
//! [`interface`] is generated from `modelDescription/SingleTrackDriver.xml`
//! and binds its variables to the fields of the structs.

pub mod controller;
pub mod core;
pub mod course;
pub mod interface;
