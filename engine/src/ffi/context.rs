//! Devices and contexts: the device listing, a context on the chosen device, and what it
//! reports (device properties, validation, memory paths, pipeline cache).

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::error::{guard, invalid, VkpStatus};
use super::pointers::{destroy_boxed, out_param, read_into};
use crate::{Context, ContextDesc, DeviceInfo, DeviceOverride, Result};

/// How to pick the device. A NULL desc means automatic choice without validation.
#[repr(C)]
pub struct VkpContextDesc {
    /// Index in enumeration order, or -1 for automatic choice.
    pub device_index: i32,
    /// NULL, or a case-insensitive substring of the device name.
    pub device_name: *const c_char,
    /// Nonzero: enable the Khronos validation layer.
    pub validation: u32,
}

/// One physical device. Strings are NUL-terminated UTF-8, truncated to fit.
#[repr(C)]
pub struct VkpDeviceInfo {
    pub name: [c_char; 256],
    pub driver_name: [c_char; 256],
    pub driver_info: [c_char; 256],
    /// A VkPhysicalDeviceType value.
    pub device_type: u32,
    pub api_version: u32,
    pub vendor_id: u32,
    pub device_id: u32,
    pub max_storage_buffer_range: u64,
    pub max_memory_allocation_size: u64,
    pub device_local_heap_bytes: u64,
    pub max_compute_workgroup_invocations: u32,
    /// 1 when the device has DEVICE_LOCAL memory the host can map (unified memory or
    /// resizable BAR): scene data is written in place rather than staged (unless
    /// VKPICK_FORCE_STAGED).
    pub device_local_mappable: u32,
    /// 1 for the device the selection picks.
    pub chosen: u32,
    /// 1 when the device meets the requirements (compute queue, Vulkan 1.2).
    pub suitable: u32,
    /// Why the device was not chosen; empty for the chosen one.
    pub reject_reason: [c_char; 256],
}

/// A device with the pick pipeline (opaque).
pub struct VkpContext {
    pub(super) inner: Context,
}

/// # Safety
/// `desc` is NULL or points to a valid VkpContextDesc whose device_name is NULL or a
/// NUL-terminated string.
pub(super) unsafe fn context_desc(desc: *const VkpContextDesc) -> Result<ContextDesc> {
    // SAFETY: forwarded from the caller.
    let Some(desc) = (unsafe { desc.as_ref() }) else {
        return Ok(ContextDesc::default());
    };
    let name = if desc.device_name.is_null() {
        None
    } else {
        // SAFETY: a non-null device_name is a NUL-terminated string (caller's contract).
        let name = unsafe { CStr::from_ptr(desc.device_name) };
        Some(
            name.to_str()
                .map_err(|_| invalid("device_name is not UTF-8"))?
                .to_owned(),
        )
    };
    let device = match (desc.device_index, name) {
        (-1, None) => DeviceOverride::Automatic,
        (-1, Some(name)) => DeviceOverride::Name(name),
        (index, None) if index >= 0 => DeviceOverride::Index(index as u32),
        (index, None) => {
            return Err(invalid(&format!(
                "device_index is {index}; use -1 (automatic) or a device index"
            )))
        }
        (index, Some(_)) => {
            return Err(invalid(&format!(
                "device_index is {index} and device_name is set; give only one"
            )))
        }
    };
    Ok(ContextDesc {
        device,
        validation: desc.validation != 0,
        ..ContextDesc::default()
    })
}

pub(super) fn copy_str(out: &mut [c_char; 256], s: &str) {
    let mut end = s.len().min(out.len() - 1);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    out.fill(0);
    for (o, &b) in out.iter_mut().zip(&s.as_bytes()[..end]) {
        *o = b as c_char;
    }
}

pub(super) fn to_c_info(info: &DeviceInfo, out: &mut VkpDeviceInfo) {
    copy_str(&mut out.name, &info.name);
    copy_str(&mut out.driver_name, &info.driver_name);
    copy_str(&mut out.driver_info, &info.driver_info);
    out.device_type = info.device_type;
    out.api_version = info.api_version;
    out.vendor_id = info.vendor_id;
    out.device_id = info.device_id;
    out.max_storage_buffer_range = info.max_storage_buffer_range;
    out.max_memory_allocation_size = info.max_memory_allocation_size;
    out.device_local_heap_bytes = info.device_local_heap_bytes;
    out.max_compute_workgroup_invocations = info.max_compute_workgroup_invocations;
    out.device_local_mappable = u32::from(info.device_local_mappable);
    out.chosen = u32::from(info.chosen);
    out.suitable = u32::from(info.suitable);
    copy_str(&mut out.reject_reason, &info.reject_reason);
}

/// Lists the physical devices: *count receives how many there are, and the first
/// min(count, capacity) are written to out (which may be NULL when capacity is 0).
///
/// # Safety
/// desc as for vkp_context_create; out points to capacity writable VkpDeviceInfo;
/// count points to a writable uint32_t.
#[no_mangle]
pub unsafe extern "C" fn vkp_enumerate_devices(
    desc: *const VkpContextDesc,
    out: *mut VkpDeviceInfo,
    capacity: u32,
    count: *mut u32,
) -> VkpStatus {
    guard(|| {
        out_param(count, "count")?;
        if out.is_null() && capacity > 0 {
            return Err(invalid(&format!("out is NULL but capacity is {capacity}")));
        }
        // SAFETY: the caller's contract for desc.
        let desc = unsafe { context_desc(desc) }?;
        let devices = crate::enumerate_devices(&desc)?;
        for (i, info) in devices.iter().take(capacity as usize).enumerate() {
            // SAFETY: i < capacity, and out points to capacity elements.
            to_c_info(info, unsafe { &mut *out.add(i) });
        }
        let n = u32::try_from(devices.len()).unwrap_or(u32::MAX);
        // SAFETY: checked non-null above; the caller guarantees it is writable.
        unsafe { count.write(n) };
        Ok(())
    })
}

/// Creates a context on the chosen device.
///
/// # Safety
/// desc is NULL or a valid VkpContextDesc; out points to a writable VkpContext pointer.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_create(
    desc: *const VkpContextDesc,
    out: *mut *mut VkpContext,
) -> VkpStatus {
    guard(|| {
        out_param(out, "out")?;
        // SAFETY: the caller's contract for desc.
        let desc = unsafe { context_desc(desc) }?;
        let context = Box::new(VkpContext {
            inner: Context::new(&desc)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(context)) };
        Ok(())
    })
}

/// The chosen device's properties.
///
/// # Safety
/// ctx is a live context; out points to a writable VkpDeviceInfo.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_device_info(
    ctx: *const VkpContext,
    out: *mut VkpDeviceInfo,
) -> VkpStatus {
    // SAFETY: the caller's contract.
    unsafe {
        read_into(ctx, "ctx", out, |ctx| {
            // SAFETY: VkpDeviceInfo is integers and arrays of them, for which zero is valid.
            let mut info: VkpDeviceInfo = std::mem::zeroed();
            to_c_info(ctx.inner.device_info(), &mut info);
            Ok(info)
        })
    }
}

/// Validation warnings and errors seen so far (0 when validation is off or ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_validation_messages(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| c.inner.validation_messages())
    }))
    .unwrap_or(0)
}

/// 1 when the context was made with the validation layer on and its messages counted,
/// else 0 (also when ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_validation_enabled(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| u32::from(c.inner.validation_enabled()))
    }))
    .unwrap_or(0)
}

/// 1 when the context takes a discrete GPU's memory paths on any device
/// (VKPICK_FORCE_STAGED): staged scene data, non-coherent mappings. 0 otherwise (also
/// when ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_force_staged(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| u32::from(c.inner.force_staged()))
    }))
    .unwrap_or(0)
}

/// Validation warnings and errors reported so far by every context of this process,
/// including those reported while a context's device and instance were destroyed (which
/// vkp_context_validation_messages cannot see). A process that ran with validation checks
/// this last, after destroying its scenes and contexts.
#[no_mangle]
pub extern "C" fn vkp_validation_messages_total() -> u32 {
    catch_unwind(crate::validation_messages_total).unwrap_or(0)
}

/// 1 when the context's pipelines came from the saved pipeline cache (no shader compile),
/// else 0 (also when ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_pipeline_cache_warm(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| u32::from(c.inner.pipeline_cache_warm()))
    }))
    .unwrap_or(0)
}

/// Destroys a context (NULL is fine). Scenes made from it stay usable.
///
/// # Safety
/// ctx is NULL or a context from vkp_context_create, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_destroy(ctx: *mut VkpContext) {
    // SAFETY: the pointer came from Box::into_raw in vkp_context_create (or is NULL).
    unsafe { destroy_boxed(ctx) }
}
