//! The C boundary of an FMU, shared by every FMU of the workspace: what an
//! exported function does the same way whatever the model behind it, and
//! whatever its FMI version.
//!
//! What an instance is to an FMI face, knowing no model:
//!
//! - [`phase`]: the interface it was made for and the phase of its life;
//! - [`status`]: what a call on it gives back, a success or a refusal;
//! - [`log`]: how it talks to the importer, through a logger the face gives;
//! - [`variable`]: the types of variables and their value references;
//! - [`hosted`]: the [`Hosted`] trait an FMU's instance implements so that
//!   the functions below can look it up, guard it and free it.
//!
//! The C side, generic over the instance:
//!
//! - [`pointers`]: the importer's arrays, strings and out-parameters, checked
//!   before they are read or written;
//! - [`live_instances`]: the table that says which addresses are instances of
//!   which type, so that a freed, foreign or made-up pointer, or an instance
//!   of the other face, is refused without being dereferenced;
//! - [`logging`]: the log categories of the model descriptions and what the
//!   importer asked to hear;
//! - [`fmu_states`]: the states an instance keeps for the importer, and the
//!   FMU-state functions, whose C signatures agree;
//! - [`serialized`]: the frame of a serialized FMU state, its checksum, and
//!   the writer and reader of its payload;
//! - [`guard`]: the safety contract of a call on an instance, written once:
//!   look-up, state-machine check, caught panics, refusals logged, and the
//!   [`instance_functions!`] table that generates the exported functions of
//!   a face.
//!
//! Each FMI version's own, but no FMU's: [`fmi2`] and [`fmi3`], their C
//! types, their state machines and how their logger callbacks are called.
//! An FMU keeps only its rows of exported functions and its core.
//!
//! This crate exports no C function itself (no `#[no_mangle]`): each FMU's
//! library exports its own, and only its own.

pub mod fmi2;
pub mod fmi3;
pub mod fmu_states;
pub mod guard;
pub mod hosted;
pub mod live_instances;
pub mod log;
pub mod logging;
pub mod phase;
pub mod pointers;
pub mod serialized;
pub mod status;
pub mod variable;

pub use fmu_states::{FmuStates, Handle};
pub use guard::{MachineCall, Returned, adopt, free, set_debug_logging, with_instance};
pub use hosted::Hosted;
pub use log::{Function, Log, LogKind};
pub use phase::{InterfaceKind, Phase};
pub use status::{Outcome, Refusal, Severity, Success};
pub use variable::{Kind, ValueReference};
