//! FMU states: the states an instance keeps for the importer
//! ([`FmuStates`]), and the FMU-state functions of either version, whose C
//! signatures agree. A handle is the address of one of the instance's own
//! states, looked up before it is used, never read through, so a stale or
//! foreign pointer is refused; freeing the instance frees whatever the
//! importer did not.

use std::ffi::c_void;

use crate::hosted::Hosted;
use crate::pointers::{free_handle, slice, slice_mut, update_handle, write_out};
use crate::status::{Outcome, Success};

/// An FMU state as the importer holds it (`fmi2FMUstate`, `fmi3FMUState`):
/// the address of a state the instance keeps.
pub type Handle = *mut c_void;

/// The FMU states of type `S` one instance has handed out and not yet freed.
#[derive(Debug)]
pub struct FmuStates<S> {
    /// Boxed: a state's address is the handle the importer holds, so it
    /// must not move when the vector grows.
    states: Vec<Box<S>>,
}

impl<S> Default for FmuStates<S> {
    fn default() -> Self {
        Self { states: Vec::new() }
    }
}

impl<S> FmuStates<S> {
    /// Stores `saved` in the state `handle`, or in a new state if `handle`
    /// is null; returns the state's handle.
    pub fn store(&mut self, handle: Handle, saved: S) -> Result<Handle, String> {
        if handle.is_null() {
            let mut state = Box::new(saved);
            let handle = std::ptr::from_mut::<S>(&mut state).cast::<c_void>();
            self.states.push(state);
            Ok(handle)
        } else {
            let index = self.find(handle)?;
            *self.states[index] = saved;
            Ok(handle)
        }
    }

    /// The FMU state saved in `handle`.
    pub fn get(&self, handle: Handle) -> Result<&S, String> {
        Ok(&self.states[self.find(handle)?])
    }

    /// Frees the state `handle`.
    pub fn free(&mut self, handle: Handle) -> Result<(), String> {
        let index = self.find(handle)?;
        self.states.swap_remove(index);
        Ok(())
    }

    fn find(&self, handle: Handle) -> Result<usize, String> {
        if handle.is_null() {
            return Err("the FMU state is null".into());
        }
        self.states
            .iter()
            .position(|state| std::ptr::eq::<S>(&**state, handle.cast()))
            .ok_or_else(|| {
                "the FMU state is not one this instance made, or it was freed; \
                 to move a state between instances, serialize it"
                    .to_owned()
            })
    }
}

/// `GetFMUState`: copies the instance into `*target`, reusing the state already there.
///
/// # Safety
/// A non-null `target` points to a readable and writable handle.
pub unsafe fn get<I: Hosted>(instance: &mut I, target: *mut Handle) -> Outcome {
    // SAFETY: as this function's contract says.
    unsafe { update_handle(target, |handle| instance.get_fmu_state(handle)) }
}

/// `FreeFMUState`: frees `*target` and sets it to null.
///
/// # Safety
/// A non-null `target` points to a readable and writable handle.
pub unsafe fn free<I: Hosted>(instance: &mut I, target: *mut Handle) -> Outcome {
    // SAFETY: as this function's contract says.
    unsafe { free_handle(target, |handle| instance.free_fmu_state(handle)) }
}

/// `SerializedFMUStateSize`: writes the size to `*size`.
///
/// # Safety
/// A non-null `size` points to a writable `usize`.
pub unsafe fn serialized_size<I: Hosted>(
    instance: &I,
    handle: Handle,
    size: *mut usize,
) -> Outcome {
    let n = instance.serialized_fmu_state_size(handle)?;
    // SAFETY: as this function's contract says.
    unsafe { write_out(size, n, "size") }?;
    Ok(Success::Ok)
}

/// `SerializeFMUState`: into the `size` bytes at `bytes`.
///
/// # Safety
/// A non-null `bytes` points to `size` writable bytes.
pub unsafe fn serialize<I: Hosted>(
    instance: &I,
    handle: Handle,
    bytes: *mut u8,
    size: usize,
) -> Outcome {
    // SAFETY: as this function's contract says.
    let out = unsafe { slice_mut(bytes, size, "serializedState") }?;
    instance.serialize_fmu_state(handle, out)
}

/// `DeserializeFMUState`: from the `size` bytes at `bytes` into the state at
/// `*target`, or a new one.
///
/// # Safety
/// A non-null `bytes` points to `size` readable bytes; a non-null `target`
/// to a readable and writable handle.
pub unsafe fn deserialize<I: Hosted>(
    instance: &mut I,
    bytes: *const u8,
    size: usize,
    target: *mut Handle,
) -> Outcome {
    // SAFETY: as this function's contract says.
    let bytes = unsafe { slice(bytes, size, "serializedState") }?;
    // SAFETY: as this function's contract says.
    unsafe {
        update_handle(target, |handle| {
            instance.deserialize_fmu_state(bytes, handle)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_is_found_by_its_handle_until_it_is_freed_and_others_are_refused() {
        let mut states = FmuStates::default();
        let first = states.store(std::ptr::null_mut(), 1.0).unwrap();
        let second = states.store(std::ptr::null_mut(), 2.0).unwrap();
        assert_ne!(first, second);
        assert_eq!(states.get(first), Ok(&1.0));
        assert_eq!(states.store(first, 3.0), Ok(first));
        assert_eq!(states.get(first), Ok(&3.0));
        states.free(first).unwrap();
        assert!(
            states
                .get(first)
                .unwrap_err()
                .contains("not one this instance made")
        );
        assert_eq!(states.get(second), Ok(&2.0));
        assert!(states.free(first).is_err());
        assert_eq!(
            states.get(std::ptr::null_mut()),
            Err("the FMU state is null".into())
        );
        let mut foreign = 2.0;
        let foreign = std::ptr::from_mut(&mut foreign).cast::<c_void>();
        assert!(states.get(foreign).is_err());
    }
}
