//! C pointers made Rust references and slices, with the checks that name a bad argument
//! (NULL, misaligned, an output overlapping its input), and the drop of what the ABI boxed.

use std::panic::{catch_unwind, AssertUnwindSafe};

use super::error::{guard, invalid, VkpStatus};
use super::VkpHit;
use crate::{Hit, Result};

/// A shared reference from a C pointer: null and misaligned pointers are errors.
///
/// # Safety
/// A non-null, aligned `ptr` must point to a valid T that outlives 'a and is not mutated
/// through another pointer meanwhile.
pub(super) unsafe fn as_ref<'a, T>(ptr: *const T, name: &str) -> Result<&'a T> {
    if !ptr.is_aligned() {
        return Err(invalid(&format!("{name} is not aligned for its type")));
    }
    // SAFETY: the caller's contract above; as_ref checks null.
    unsafe { ptr.as_ref() }.ok_or_else(|| invalid(&format!("{name} is NULL")))
}

/// Checks an out-parameter before any work is done: NULL is an error.
pub(super) fn out_param<T>(ptr: *mut T, name: &str) -> Result<()> {
    if ptr.is_null() {
        return Err(invalid(&format!("{name} is NULL")));
    }
    Ok(())
}

/// The whole of an entry point that answers a question about one live handle: checks
/// `handle` (named `name` in errors) and `out`, then writes what `read` makes of the handle
/// to *out.
///
/// # Safety
/// A non-null, aligned `handle` must point to a live H; a non-null `out` must be writable.
pub(super) unsafe fn read_into<H, T>(
    handle: *const H,
    name: &str,
    out: *mut T,
    read: impl FnOnce(&H) -> Result<T>,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let handle = unsafe { as_ref(handle, name) }?;
        out_param(out, "out")?;
        let value = read(handle)?;
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(value) };
        Ok(())
    })
}

/// A slice of `count` elements from a C pointer; NULL is allowed only when count is 0.
///
/// # Safety
/// A non-null `ptr` must point to `count` valid elements that outlive 'a.
pub(super) unsafe fn as_slice<'a, T>(ptr: *const T, count: u32, name: &str) -> Result<&'a [T]> {
    if count == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(invalid(&format!("{name} is NULL but count is {count}")));
    }
    if !ptr.is_aligned() {
        return Err(invalid(&format!("{name} is not aligned for its type")));
    }
    // SAFETY: non-null and aligned; the caller guarantees count valid elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, count as usize) })
}

/// The hit output slice; it must not overlap the input.
///
/// # Safety
/// A non-null `ptr` must point to `count` writable elements that outlive 'a.
pub(super) unsafe fn hits_slice<'a>(
    ptr: *mut VkpHit,
    count: usize,
    input: (*const u8, usize),
) -> Result<&'a mut [Hit]> {
    if count == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(invalid(&format!("hits is NULL but count is {count}")));
    }
    if !ptr.is_aligned() {
        return Err(invalid("hits is not aligned for VkpHit"));
    }
    let start = ptr as usize;
    let end = start + count * size_of::<VkpHit>();
    let (in_start, in_len) = (input.0 as usize, input.1);
    if in_len > 0 && start < in_start + in_len && in_start < end {
        return Err(invalid("hits overlaps the input array"));
    }
    // SAFETY: non-null, aligned, not overlapping the input; the caller guarantees count
    // writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, count) })
}

/// Drops what `Box::into_raw` made (NULL is fine); a panic in the drop stays here.
///
/// # Safety
/// p is NULL or from Box::into_raw of a Box<T>, not used afterwards.
pub(super) unsafe fn destroy_boxed<T>(p: *mut T) {
    if p.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        drop(unsafe { Box::from_raw(p) });
    }));
}
