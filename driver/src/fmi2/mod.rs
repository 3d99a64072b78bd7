//! FMI 2.0's face of the driver: the exported functions of the common part
//! and of Co-Simulation, the driver's only interface.
//!
//! A call from an importer enters [`exports`], which finds the instance among
//! the live instances of `fmu_boundary`, checks FMI 2.0's Co-Simulation
//! state machine, and makes one call on the [`crate::core`] instance. The C
//! types, the state machine and the logger are `fmu_boundary::fmi2`'s.

pub mod exports;
