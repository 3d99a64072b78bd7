//! What an FMU's instance must offer the boundary: the trait [`Hosted`].

use crate::fmu_states::Handle;
use crate::logging::{Callback, Logger};
use crate::phase::{InterfaceKind, Phase};
use crate::status::Outcome;

/// An FMU's instance, as the C boundary hosts it: the guarded call
/// ([`crate::with_instance`]) reads its interface and phase to check the
/// face's state machine, logs refusals through its logger and puts it into
/// the error phase after a caught panic; [`crate::set_debug_logging`]
/// changes its logger's filter; [`crate::fmu_states`] calls its FMU-state
/// methods. Each FMU implements it for its instance with the logger of a
/// face, `Instance<Logger<C>>`, and the live-instance table records the
/// implementing type, so an instance of one face (or one FMU) is never read
/// as another.
///
/// An FMU state handle is the address of a state the instance keeps: it is
/// looked up among the instance's own states before it is used, never read
/// through.
pub trait Hosted: 'static {
    /// The importer's logger callback of the face that made the instance.
    type Callback: Callback;

    /// The interface the instance was instantiated for.
    fn interface(&self) -> InterfaceKind;

    /// The instance's phase, which the face maps to its standard's state.
    fn phase(&self) -> Phase;

    /// The importer's logger.
    fn logger(&self) -> &Logger<Self::Callback>;

    /// The importer's logger, to change what it passes on.
    fn logger_mut(&mut self) -> &mut Logger<Self::Callback>;

    /// Puts the instance into the error phase, after a failure that left it
    /// in an unknown state (a panic caught at the C ABI).
    fn enter_error_phase(&mut self);

    /// Copies the instance into the state `handle`, or into a new state if
    /// `handle` is null; returns the state's handle.
    fn get_fmu_state(&mut self, handle: Handle) -> Outcome<Handle>;

    /// Restores the instance from the state `handle`.
    fn set_fmu_state(&mut self, handle: Handle) -> Outcome;

    /// Frees the state `handle`.
    fn free_fmu_state(&mut self, handle: Handle) -> Outcome;

    /// The size in bytes of the state `handle` serialized.
    fn serialized_fmu_state_size(&self, handle: Handle) -> Outcome<usize>;

    /// Writes the state `handle` into `out`, of the serialized size.
    fn serialize_fmu_state(&self, handle: Handle, out: &mut [u8]) -> Outcome;

    /// Reads serialized bytes into the state `handle`, or into a new state
    /// if `handle` is null; returns the state's handle. Nothing changes
    /// unless the bytes are a state this instance can be in.
    fn deserialize_fmu_state(&mut self, bytes: &[u8], handle: Handle) -> Outcome<Handle>;
}
