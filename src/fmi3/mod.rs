//! FMI 3.0's face of the car: the exported functions of Model Exchange and
//! Co-Simulation, in the same binary as FMI 2.0's.
//!
//! A call from an importer enters [`exports`], which finds the instance among
//! the live FMI 3.0 instances of `fmu_boundary`, checks the [`state_machine`]
//! of its interface, and makes one call on the [`crate::core`] instance.
//! Messages reach the importer through its [`logger`]. The C types, the
//! state machine and the logger are any FMU's, `fmu_boundary::fmi3`'s,
//! re-exported here.

pub mod exports;

pub use fmu_boundary::fmi3::{logger, state_machine, types};
