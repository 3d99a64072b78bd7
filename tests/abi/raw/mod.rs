//! The raw-ABI harness: the packaged `SingleTrack.fmu`'s binary loaded by its
//! symbols and driven through raw pointers, the way a C importer calls it
//! (the test kit, `tests/kit`), and what the checks of the two state machines
//! share.

pub use fmu_test_kit::*;

pub mod state_machine;
