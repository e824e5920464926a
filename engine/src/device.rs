//! The logical device and its compute queue, shared by every object made from it through
//! `Arc<DeviceShared>`. Recording and submitting work on it is submit.rs's.

use std::sync::{Arc, Mutex};

use ash::vk;

use crate::error::{Error, Result, VkCall};
use crate::instance::Instance;
use crate::physical_device::PhysicalDevice;

pub struct DeviceShared {
    pub raw: ash::Device,
    pub physical: PhysicalDevice,
    pub queue_family: u32,
    /// vkQueueSubmit needs the queue externally synchronised; scenes submit from any thread.
    queue: Mutex<vk::Queue>,
    // Dropped after `raw` is destroyed (fields drop after Drop::drop runs).
    pub instance: Arc<Instance>,
}

impl DeviceShared {
    pub fn new(instance: Arc<Instance>, physical: PhysicalDevice) -> Result<Arc<DeviceShared>> {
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
        let create_info = vk::DeviceCreateInfo::default().queue_create_infos(&queues);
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
