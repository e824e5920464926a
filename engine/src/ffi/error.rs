//! Status codes and the last error: every exported body runs inside [`guard`], which turns
//! an error into its status and a panic into VKP_PANIC, and leaves the message for
//! vkp_last_error on the calling thread.

use std::cell::RefCell;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::{Error, Result};

/// Status of every fallible call. VKP_OK is success; anything else leaves a message for
/// vkp_last_error().
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum VkpStatus {
    VKP_OK = 0,
    VKP_INVALID_ARGUMENT = 1,
    VKP_NO_DEVICE = 2,
    VKP_OUT_OF_HOST_MEMORY = 3,
    VKP_OUT_OF_DEVICE_MEMORY = 4,
    VKP_DEVICE_LOST = 5,
    VKP_TOO_LARGE = 6,
    VKP_TIMEOUT = 7,
    VKP_VULKAN_ERROR = 8,
    VKP_PANIC = 9,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

pub(super) fn set_last_error(message: String) {
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // try_with: during thread teardown the message is simply lost.
    let _ = LAST_ERROR.try_with(|e| *e.borrow_mut() = message);
}

pub(super) fn status_of(error: &Error) -> VkpStatus {
    match error {
        Error::NoDevice(_) => VkpStatus::VKP_NO_DEVICE,
        // The device was found and works, but lacks a memory type: a Vulkan-level
        // limitation of that device, not a missing driver.
        Error::NoMemoryType(_) | Error::ValidationUnavailable(_) | Error::Vulkan { .. } => {
            VkpStatus::VKP_VULKAN_ERROR
        }
        Error::InvalidArgument(_) => VkpStatus::VKP_INVALID_ARGUMENT,
        Error::TooLarge(_) => VkpStatus::VKP_TOO_LARGE,
        Error::Timeout => VkpStatus::VKP_TIMEOUT,
        Error::DeviceLost { .. } => VkpStatus::VKP_DEVICE_LOST,
        Error::OutOfDeviceMemory { .. } => VkpStatus::VKP_OUT_OF_DEVICE_MEMORY,
        Error::OutOfHostMemory { .. } => VkpStatus::VKP_OUT_OF_HOST_MEMORY,
        Error::Panic(_) => VkpStatus::VKP_PANIC,
    }
}

pub(super) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_owned())
}

/// Runs an exported body: panics become VKP_PANIC, errors their status, and both leave a
/// message for vkp_last_error.
pub(super) fn guard(body: impl FnOnce() -> Result<()>) -> VkpStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => VkpStatus::VKP_OK,
        Ok(Err(error)) => {
            set_last_error(error.to_string());
            status_of(&error)
        }
        Err(payload) => {
            set_last_error(format!("internal panic: {}", panic_message(&*payload)));
            VkpStatus::VKP_PANIC
        }
    }
}

pub(super) fn invalid(message: &str) -> Error {
    Error::InvalidArgument(message.to_owned())
}

/// The message of the last failed call on this thread, or "" if none failed. Valid until
/// the next failing call on this thread.
#[no_mangle]
pub extern "C" fn vkp_last_error() -> *const c_char {
    catch_unwind(|| LAST_ERROR.try_with(|e| e.borrow().as_ptr()).ok())
        .ok()
        .flatten()
        .unwrap_or(c"".as_ptr())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_memory_type_is_not_reported_as_a_missing_device() {
        let e = Error::NoMemoryType("\"GPU\" has no device-local memory type".into());
        assert_eq!(status_of(&e), VkpStatus::VKP_VULKAN_ERROR);
        let e = Error::vulkan(
            "vkAllocateMemory",
            ash::vk::Result::ERROR_OUT_OF_DEVICE_MEMORY,
        );
        assert_eq!(status_of(&e), VkpStatus::VKP_OUT_OF_DEVICE_MEMORY);
        assert_eq!(e.to_string(), "out of device memory (in vkAllocateMemory)");
        assert_eq!(
            status_of(&Error::NoDevice("none".into())),
            VkpStatus::VKP_NO_DEVICE
        );
    }
}
