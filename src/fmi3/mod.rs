//! FMI 3.0's own: its C types, its state machine, its logger, and the
//! exported functions of Model Exchange and Co-Simulation, in the same binary
//! as FMI 2.0's.
//!
//! A call from an importer enters [`exports`], which finds the instance among
//! the live FMI 3.0 instances of [`crate::boundary`], checks the
//! [`state_machine`] of its interface, and makes one call on the
//! [`crate::core`] instance. Messages reach the importer through its
//! [`logger`].

pub mod exports;
pub mod logger;
pub mod state_machine;
pub mod types;
