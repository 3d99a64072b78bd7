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

/// Implements [`Hosted`] for an FMU's `Instance<Logger<C>>`, for the
/// logger of either face, each method forwarding to the instance's inherent
/// method of the same name and signature:
///
/// ```text
/// fmu_boundary::hosted_by_inherent_methods!(Instance);
/// ```
///
/// An FMU's core keeps its methods generic over any logger (its unit tests
/// use one of their own) and gets the trait for the faces' loggers from this
/// one line.
#[macro_export]
macro_rules! hosted_by_inherent_methods {
    ($instance:ident) => {
        impl<C: $crate::logging::Callback + 'static> $crate::Hosted
            for $instance<$crate::logging::Logger<C>>
        {
            type Callback = C;

            fn interface(&self) -> $crate::InterfaceKind {
                $instance::interface(self)
            }

            fn phase(&self) -> $crate::Phase {
                $instance::phase(self)
            }

            fn logger(&self) -> &$crate::logging::Logger<C> {
                $instance::logger(self)
            }

            fn logger_mut(&mut self) -> &mut $crate::logging::Logger<C> {
                $instance::logger_mut(self)
            }

            fn enter_error_phase(&mut self) {
                $instance::enter_error_phase(self);
            }

            fn get_fmu_state(&mut self, handle: $crate::Handle) -> $crate::Outcome<$crate::Handle> {
                $instance::get_fmu_state(self, handle)
            }

            fn set_fmu_state(&mut self, handle: $crate::Handle) -> $crate::Outcome {
                $instance::set_fmu_state(self, handle)
            }

            fn free_fmu_state(&mut self, handle: $crate::Handle) -> $crate::Outcome {
                $instance::free_fmu_state(self, handle)
            }

            fn serialized_fmu_state_size(&self, handle: $crate::Handle) -> $crate::Outcome<usize> {
                $instance::serialized_fmu_state_size(self, handle)
            }

            fn serialize_fmu_state(
                &self,
                handle: $crate::Handle,
                out: &mut [u8],
            ) -> $crate::Outcome {
                $instance::serialize_fmu_state(self, handle, out)
            }

            fn deserialize_fmu_state(
                &mut self,
                bytes: &[u8],
                handle: $crate::Handle,
            ) -> $crate::Outcome<$crate::Handle> {
                $instance::deserialize_fmu_state(self, bytes, handle)
            }
        }
    };
}
