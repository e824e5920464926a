//! The engine's one error type, and [`VkCall`], which names the Vulkan call that failed.

use ash::vk;

/// Result with the engine's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// No usable Vulkan device: the loader is missing, there are no physical devices, or
    /// every device was rejected (the message gives the reason for each one).
    #[error("no suitable Vulkan device: {0}")]
    NoDevice(String),
    /// The chosen device has no memory type a buffer needs (the message says which and
    /// for what). Installing another driver does not help with this device.
    #[error("unsupported device memory: {0}")]
    NoMemoryType(String),
    /// Validation was requested but the layer (or what it needs) is not installed.
    #[error("validation unavailable: {0}")]
    ValidationUnavailable(String),
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The request does not fit the device; the message says how large and what fits.
    #[error("too large: {0}")]
    TooLarge(String),
    /// The GPU did not finish a submission in time.
    #[error("timed out waiting for the GPU")]
    Timeout,
    #[error("Vulkan device lost (in {call})")]
    DeviceLost { call: &'static str },
    #[error("out of device memory (in {call})")]
    OutOfDeviceMemory { call: &'static str },
    #[error("out of host memory (in {call})")]
    OutOfHostMemory { call: &'static str },
    /// Any other failed Vulkan call.
    #[error("{call} failed: {result:?}")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },
    /// A panic inside the engine, or an object left unusable by an earlier one.
    #[error("internal panic: {0}")]
    Panic(String),
}

impl Error {
    /// The error of Vulkan call `call` (its C name, e.g. "vkAllocateMemory") returning
    /// `result`.
    pub fn vulkan(call: &'static str, result: vk::Result) -> Error {
        match result {
            vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost { call },
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => Error::OutOfDeviceMemory { call },
            vk::Result::ERROR_OUT_OF_HOST_MEMORY => Error::OutOfHostMemory { call },
            vk::Result::TIMEOUT => Error::Timeout,
            result => Error::Vulkan { call, result },
        }
    }
}

/// Names the Vulkan call behind a `VkResult`: `unsafe { d.create_buffer(..) }
/// .call("vkCreateBuffer")?`.
pub trait VkCall<T> {
    fn call(self, call: &'static str) -> Result<T>;
}

impl<T> VkCall<T> for std::result::Result<T, vk::Result> {
    fn call(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::vulkan(call, result))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vulkan_results_map_to_variants_naming_the_call() {
        let fail = |r| Err::<(), _>(r).call("vkQueueSubmit").unwrap_err();
        assert_eq!(
            fail(vk::Result::ERROR_DEVICE_LOST),
            Error::DeviceLost {
                call: "vkQueueSubmit"
            }
        );
        assert_eq!(
            fail(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY),
            Error::OutOfDeviceMemory {
                call: "vkQueueSubmit"
            }
        );
        assert_eq!(
            fail(vk::Result::ERROR_OUT_OF_HOST_MEMORY),
            Error::OutOfHostMemory {
                call: "vkQueueSubmit"
            }
        );
        assert_eq!(fail(vk::Result::TIMEOUT), Error::Timeout);
        let e = fail(vk::Result::ERROR_INITIALIZATION_FAILED);
        assert_eq!(
            e,
            Error::Vulkan {
                call: "vkQueueSubmit",
                result: vk::Result::ERROR_INITIALIZATION_FAILED
            }
        );
        assert_eq!(
            e.to_string(),
            "vkQueueSubmit failed: ERROR_INITIALIZATION_FAILED"
        );
    }
}
