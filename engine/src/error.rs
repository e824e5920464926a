//! The engine's one error type.

use ash::vk;

/// Result with the engine's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// No usable Vulkan device: the loader is missing, there are no physical devices, or
    /// every device was rejected (the message gives the reason for each one).
    #[error("no suitable Vulkan device: {0}")]
    NoDevice(String),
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
    #[error("Vulkan device lost")]
    DeviceLost,
    #[error("out of device memory")]
    OutOfDeviceMemory,
    #[error("out of host memory")]
    OutOfHostMemory,
    #[error("Vulkan error {0:?}")]
    Vulkan(vk::Result),
    /// A panic inside the engine, or an object left unusable by an earlier one.
    #[error("internal panic: {0}")]
    Panic(String),
}

impl From<vk::Result> for Error {
    fn from(result: vk::Result) -> Self {
        match result {
            vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost,
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => Error::OutOfDeviceMemory,
            vk::Result::ERROR_OUT_OF_HOST_MEMORY => Error::OutOfHostMemory,
            vk::Result::TIMEOUT => Error::Timeout,
            other => Error::Vulkan(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vulkan_results_map_to_variants() {
        assert_eq!(
            Error::from(vk::Result::ERROR_DEVICE_LOST),
            Error::DeviceLost
        );
        assert_eq!(
            Error::from(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY),
            Error::OutOfDeviceMemory
        );
        assert_eq!(
            Error::from(vk::Result::ERROR_OUT_OF_HOST_MEMORY),
            Error::OutOfHostMemory
        );
        assert_eq!(
            Error::from(vk::Result::ERROR_INITIALIZATION_FAILED),
            Error::Vulkan(vk::Result::ERROR_INITIALIZATION_FAILED)
        );
    }
}
