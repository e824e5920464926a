//! The Vulkan plumbing the casting modules stand on: the loader and instance with
//! validation (vulkan_instance.rs), the physical devices and the choice among them
//! (physical_device.rs, device_select.rs), the logical device (device.rs), the one
//! allocator (memory.rs), recording and submitting (submit.rs), compute pipelines checked
//! against their SPIR-V (pipeline.rs, spirv.rs) and the pipeline cache on disk
//! (pipeline_cache.rs).

pub mod device;
pub mod device_select;
pub mod memory;
pub mod physical_device;
pub mod pipeline;
pub mod pipeline_cache;
pub mod spirv;
pub mod submit;
pub mod vulkan_instance;
