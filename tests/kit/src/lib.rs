//! What the FMU's tests, fuzz targets and leak check share, written once:
//!
//! - [`fmi2`]: the FMI 2.0 C types and [`fmi2::Api`], every function of
//!   both interfaces resolved by its symbol name, from the packaged binary
//!   (what any C importer sees) or linked in-process (the fuzz targets);
//! - [`package`]: the packaged FMU, its binary and its model description
//!   ([`model_description`], the kit's one reader of it);
//! - [`logger`]: the recording logger, the one place that reads the
//!   variadic C logger as a fixed-argument function;
//! - [`instance`]: one instance with its log, freed on drop;
//! - [`call_sequence`]: the random FMI call-sequence model and the reference
//!   state machine that predicts each call's status;
//! - [`scenario`]: what an importer does with every function, one cycle at a
//!   time, which the leak check repeats under valgrind;
//! - [`driver`]: the same for the driver FMU, `SingleTrackDriver`.
//!
//! Nothing here uses the FMU crate's Rust types: the kit sees the FMU through
//! its C ABI only.

// The harness hands the FMU pointers it handed out, or deliberately foreign,
// freed or null ones, which the FMU must look up rather than read through;
// that is what the tests check, so these calls are safe functions.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod c_api;
pub mod call_sequence;
pub mod driver;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod instance3;
pub mod logger;
pub mod model_description;
pub mod package;
pub mod scenario;

pub use fmi2::*;
pub use instance::Instance;
pub use instance3::Instance3;
pub use logger::{Log, Message, callbacks, text};
pub use model_description::{ModelDescription, Variable};
pub use package::{
    Fmu, Fmu3, api, fmu_path, fmu3_path, model, ni, nx, packaged, packaged_file, packaged3, vr,
};
pub use proptest;
