//! The C boundary every face shares: what an exported function does the
//! same way whatever its FMI version.
//!
//! - [`pointers`]: the importer's arrays, strings and out-parameters, checked
//!   before they are read or written;
//! - [`live_instances`]: the table that says which addresses are instances of
//!   which face, so that a freed, foreign or made-up pointer is refused
//!   without being dereferenced;
//! - [`logging`]: the log categories of the model description and what the
//!   importer asked to hear;
//! - [`fmu_states`]: the FMU-state functions, whose C signatures agree;
//! - [`guard`]: the safety contract of a call on an instance, written once:
//!   look-up, state-machine check, caught panics, refusals logged, and the
//!   `instance_functions!` table that generates
//!   the exported functions of a face.
//!
//! A face (`fmi2`, `fmi3`) keeps only what its standard makes different: its
//! C types, its state-machine table, how its logger callback is called, and
//! its rows of exported functions.

pub mod fmu_states;
pub mod guard;
pub mod live_instances;
pub mod logging;
pub mod pointers;

pub(crate) use guard::instance_functions;
pub use guard::{MachineCall, Returned, adopt, free, set_debug_logging, with_instance};
pub use live_instances::Version;
