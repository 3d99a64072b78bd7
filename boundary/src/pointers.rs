//! The importer's pointers, checked before they are read or written: arrays
//! of the length the importer announced, out-parameters, C strings and FMU
//! state handles.

use std::borrow::Cow;
use std::ffi::{CStr, c_char};

use crate::fmu_states::Handle;
use crate::status::{Outcome, Success};

/// A slice of `n` elements at `pointer`, which may be null only when `n` is 0.
///
/// # Safety
/// A non-null `pointer` points to `n` initialised elements that live as long as `'a`.
pub unsafe fn slice<'a, T>(pointer: *const T, n: usize, name: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    check_pointer(pointer, name, n)?;
    // SAFETY: non-null and aligned (checked), and the caller guarantees `n` elements.
    Ok(unsafe { std::slice::from_raw_parts(pointer, n) })
}

/// A mutable slice of `n` elements at `pointer`, which may be null only when `n` is 0.
///
/// # Safety
/// A non-null `pointer` points to `n` writable elements that live as long as `'a`.
pub unsafe fn slice_mut<'a, T>(
    pointer: *mut T,
    n: usize,
    name: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_pointer(pointer, name, n)?;
    // SAFETY: non-null and aligned (checked), and the caller guarantees `n` elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(pointer, n) })
}

/// Refuses a null or misaligned pointer to `n` elements.
pub fn check_pointer<T>(pointer: *const T, name: &str, n: usize) -> Result<(), String> {
    if pointer.is_null() {
        Err(format!(
            "the array {name} is null, but {n} elements were announced"
        ))
    } else if !pointer.is_aligned() {
        Err(format!(
            "the array {name} is not aligned for its element type"
        ))
    } else {
        Ok(())
    }
}

/// Writes `value` to the importer's `pointer`.
///
/// # Safety
/// A non-null `pointer` points to writable memory for one `T`.
pub unsafe fn write_out<T>(pointer: *mut T, value: T, name: &str) -> Result<(), String> {
    check_pointer(pointer, name, 1)?;
    // SAFETY: non-null and aligned (checked); writable by the caller's guarantee.
    unsafe { pointer.write(value) };
    Ok(())
}

/// Replaces the FMU state handle at `target` by what `update` makes of it.
///
/// # Safety
/// A non-null `target` points to a readable and writable handle.
pub unsafe fn update_handle(
    target: *mut Handle,
    update: impl FnOnce(Handle) -> Outcome<Handle>,
) -> Outcome {
    check_pointer(target, "FMUState", 1)?;
    // SAFETY: non-null and aligned (checked), readable by the caller's guarantee.
    let handle = update(unsafe { target.read() })?;
    // SAFETY: as above, writable by the caller's guarantee.
    unsafe { target.write(handle) };
    Ok(Success::Ok)
}

/// Frees the FMU state at `*target` with `free`, unless it is null, and sets
/// `*target` to null.
///
/// # Safety
/// A non-null `target` points to a readable and writable handle.
pub unsafe fn free_handle(target: *mut Handle, free: impl FnOnce(Handle) -> Outcome) -> Outcome {
    // Null and misaligned pointers are refused before the read and the write.
    check_pointer(target, "FMUState", 1)?;
    // SAFETY: non-null and aligned (checked), readable by the caller's guarantee.
    let handle = unsafe { target.read() };
    if !handle.is_null() {
        free(handle)?;
        // SAFETY: as above, writable by the caller's guarantee.
        unsafe { target.write(std::ptr::null_mut()) };
    }
    Ok(Success::Ok)
}

/// The text of a C string, or `None` for null.
///
/// # Safety
/// A non-null `s` points to a NUL-terminated string.
pub unsafe fn text<'a>(s: *const c_char) -> Option<Cow<'a, str>> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-null, and NUL-terminated by the caller's guarantee.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy())
    }
}

/// The C strings of an array of `n` of them, none of them null.
///
/// # Safety
/// A non-null `strings` points to `n` pointers, each null or NUL-terminated.
pub unsafe fn texts<'a>(
    strings: *const *const c_char,
    n: usize,
    name: &str,
) -> Result<Vec<Cow<'a, str>>, String> {
    // SAFETY: as this function's contract says.
    let pointers = unsafe { slice(strings, n, name) }?;
    let mut texts = Vec::with_capacity(pointers.len());
    for &pointer in pointers {
        // SAFETY: each is null or NUL-terminated, as this function's contract says.
        let text = unsafe { text(pointer) }.ok_or_else(|| format!("a string of {name} is null"))?;
        texts.push(text);
    }
    Ok(texts)
}
