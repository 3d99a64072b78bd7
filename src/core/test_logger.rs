//! The recording logger of the unit tests (the boundary's), and a fresh
//! instance that logs to one.

pub use fmu_boundary::recording::RecordingLogger;

use crate::core::InterfaceKind;
use crate::core::instance::Instance;
use crate::interface::GUID;

/// A fresh instance of `interface` with a recording logger.
pub fn test_instance(interface: InterfaceKind) -> Instance<RecordingLogger> {
    Instance::instantiate(interface, GUID, RecordingLogger::default())
        .map_err(|(_, refusal)| refusal)
        .unwrap()
}
