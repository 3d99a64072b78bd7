//! The driver's instance as the C boundary hosts it: the `fmu_boundary`
//! trait [`Hosted`], for an instance with the logger of either face, each
//! method one of the instance's own.

use fmu_boundary::logging::{Callback, Logger};
use fmu_boundary::{Handle, Hosted, InterfaceKind, Outcome, Phase};

use crate::core::Instance;

impl<C: Callback + 'static> Hosted for Instance<Logger<C>> {
    type Callback = C;

    fn interface(&self) -> InterfaceKind {
        Instance::interface(self)
    }

    fn phase(&self) -> Phase {
        Instance::phase(self)
    }

    fn logger(&self) -> &Logger<C> {
        Instance::logger(self)
    }

    fn logger_mut(&mut self) -> &mut Logger<C> {
        Instance::logger_mut(self)
    }

    fn enter_error_phase(&mut self) {
        Instance::enter_error_phase(self);
    }

    fn get_fmu_state(&mut self, handle: Handle) -> Outcome<Handle> {
        Instance::get_fmu_state(self, handle)
    }

    fn set_fmu_state(&mut self, handle: Handle) -> Outcome {
        Instance::set_fmu_state(self, handle)
    }

    fn free_fmu_state(&mut self, handle: Handle) -> Outcome {
        Instance::free_fmu_state(self, handle)
    }

    fn serialized_fmu_state_size(&self, handle: Handle) -> Outcome<usize> {
        Instance::serialized_fmu_state_size(self, handle)
    }

    fn serialize_fmu_state(&self, handle: Handle, out: &mut [u8]) -> Outcome {
        Instance::serialize_fmu_state(self, handle, out)
    }

    fn deserialize_fmu_state(&mut self, bytes: &[u8], handle: Handle) -> Outcome<Handle> {
        Instance::deserialize_fmu_state(self, bytes, handle)
    }
}
