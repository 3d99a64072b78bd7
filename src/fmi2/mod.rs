//! FMI 2.0's own: its C types, its state machine, its logger, and the
//! exported functions of both interfaces, Co-Simulation and Model Exchange,
//! in one binary.
//!
//! A call from an importer enters [`exports`], which finds the instance among
//! the live instances of [`crate::boundary`], checks the [`state_machine`] of
//! its interface, and makes one call on the [`crate::core`] instance.
//! Messages reach the importer through its [`logger`].

pub mod exports;
pub mod logger;
pub mod state_machine;
pub mod types;
