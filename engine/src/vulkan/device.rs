//! The logical device and its compute queue, shared by every object made from it through
//! `Arc<DeviceShared>`. Recording and submitting work on it is submit.rs's.

use std::sync::{Arc, Mutex};

use ash::vk;

use crate::error::{Error, Result, VkCall};
use crate::vulkan::physical_device::PhysicalDevice;
use crate::vulkan::vulkan_instance::VulkanInstance;

pub struct DeviceShared {
    pub raw: ash::Device,
    pub physical: PhysicalDevice,
    pub queue_family: u32,
    /// Take a discrete GPU's memory paths on any device (memory.rs): device-local data is
    /// always staged, mapped memory is always flushed and invalidated.
    pub force_staged: bool,
    /// vkQueueSubmit needs the queue externally synchronised; scenes submit from any thread.
    queue: Mutex<vk::Queue>,
    // Dropped after `raw` is destroyed (fields drop after Drop::drop runs).
    pub instance: Arc<VulkanInstance>,
}

impl DeviceShared {
    pub fn new(
        instance: Arc<VulkanInstance>,
        physical: PhysicalDevice,
        force_staged: bool,
    ) -> Result<Arc<DeviceShared>> {
        let queue_family = physical.queue_family.ok_or_else(|| {
            Error::NoDevice(format!(
                "\"{}\" has no compute queue family",
                physical.info.name
            ))
        })?;
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        // The triangle test's double-precision edge functions (shaders/shared/raytrace.h);
        // device selection refuses a device without them.
        let features = vk::PhysicalDeviceFeatures::default().shader_float64(true);
        let create_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_features(&features);
        // SAFETY: the physical device comes from this instance and the family index from its
        // queue family list; create_info points at locals that outlive the call.
        let raw = unsafe {
            instance
                .raw
                .create_device(physical.handle, &create_info, None)
        }
        .call("vkCreateDevice")?;
        // SAFETY: queue 0 of a family the device was created with.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        Ok(Arc::new(DeviceShared {
            raw,
            physical,
            queue_family,
            force_staged,
            queue: Mutex::new(queue),
            instance,
        }))
    }

    /// Submits one command buffer that signals `fence`.
    pub fn submit(&self, command_buffer: vk::CommandBuffer, fence: vk::Fence) -> Result<()> {
        let buffers = [command_buffer];
        let submit = [vk::SubmitInfo::default().command_buffers(&buffers)];
        let queue = self
            .queue
            .lock()
            .map_err(|_| Error::Panic("the queue lock was poisoned".to_owned()))?;
        // SAFETY: the queue is held under its mutex; the caller passes a fully recorded
        // command buffer and an unsignalled fence of this device.
        unsafe { self.raw.queue_submit(*queue, &submit, fence) }.call("vkQueueSubmit")?;
        Ok(())
    }

    pub fn wait_idle(&self) -> Result<()> {
        // vkDeviceWaitIdle needs every queue externally synchronised.
        let _queue = self
            .queue
            .lock()
            .map_err(|_| Error::Panic("the queue lock was poisoned".to_owned()))?;
        // SAFETY: the device is alive; its queue is held.
        unsafe { self.raw.device_wait_idle() }.call("vkDeviceWaitIdle")?;
        Ok(())
    }

    /// The test-only invalid call (see [`InvalidCall`]), made once on a new device.
    pub fn make_invalid_call(&self, when: InvalidCall) -> Result<()> {
        let info = vk::BufferCreateInfo::default()
            .size(16)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        match when {
            InvalidCall::Now => {
                // A buffer with no usage flags: VUID-VkBufferCreateInfo-usage-requiredbitmask.
                // SAFETY: invalid usage on purpose, of a kind drivers tolerate; the buffer is
                // destroyed at once.
                let buffer =
                    unsafe { self.raw.create_buffer(&info, None) }.call("vkCreateBuffer")?;
                // SAFETY: the buffer was just made and is unused.
                unsafe { self.raw.destroy_buffer(buffer, None) };
            }
            InvalidCall::AtTeardown => {
                // A valid buffer never destroyed: vkDestroyDevice reports it.
                let info = info.usage(vk::BufferUsageFlags::STORAGE_BUFFER);
                // SAFETY: valid create info for a live device; the buffer is left for
                // vkDestroyDevice on purpose.
                unsafe { self.raw.create_buffer(&info, None) }.call("vkCreateBuffer")?;
            }
        }
        Ok(())
    }
}

/// A deliberately invalid Vulkan call for the validation canary (tests only, and only with
/// validation on; VKPICK_TEST_INVALID_CALL, see lib.rs): the layer must report it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InvalidCall {
    /// When the context is made.
    Now,
    /// A buffer left alive, reported when the device is destroyed.
    AtTeardown,
}

impl Drop for DeviceShared {
    fn drop(&mut self) {
        // SAFETY: this is the last reference, so no other object of this device is left;
        // waiting idle first means nothing is in flight when the device goes. A failed wait
        // (device lost) leaves nothing to wait for.
        unsafe {
            let _ = self.raw.device_wait_idle();
            self.raw.destroy_device(None);
        }
    }
}
