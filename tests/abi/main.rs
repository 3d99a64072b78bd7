//! The packaged binary as an importer sees it: loaded by its symbols from the
//! archive `SINGLETRACK_FMU` names, driven through raw pointers (the harness
//! in `raw`). One test crate, so that the suite links once.

mod raw;

mod bad_arguments;
mod exports;
mod extremes;
mod fmi3_bad_arguments;
mod fmi3_derivatives;
mod fmi3_state_machine;
mod properties;
mod state_machine;
mod state_machine_me;
mod threads;
