//! FMI 3.0's face of the driver: all the functions of FMI 3.0, those of
//! Model Exchange and Scheduled Execution refused with a message, in the
//! same binary as FMI 2.0's.
//!
//! A call from an importer enters [`exports`], which finds the instance among
//! the live FMI 3.0 instances of `fmu_boundary`, checks FMI 3.0's state
//! machine, and makes one call on the [`crate::core`] instance. The C types,
//! the state machine and the logger are `fmu_boundary::fmi3`'s.

pub mod exports;
