//! The FMU-state functions of either version, whose C signatures agree: a
//! handle is looked up among the instance's own states, never read through.

use std::ffi::c_void;

use crate::hosted::Hosted;
use crate::pointers::{free_handle, slice, slice_mut, update_handle, write_out};
use crate::status::{Outcome, Success};

/// An FMU state as the importer holds it (`fmi2FMUstate`, `fmi3FMUState`):
/// the address of a state the instance keeps.
pub type Handle = *mut c_void;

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
