//! The logical device and its compute queue, shared by every object made from it through
//! `Arc<DeviceShared>`; plus the small per-owner objects built on it (command pool, fence).

use std::sync::{Arc, Mutex};
use std::time::Duration;

use ash::vk;

use crate::error::{Error, Result};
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
        }?;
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
        unsafe { self.raw.queue_submit(*queue, &submit, fence) }?;
        Ok(())
    }

    pub fn wait_idle(&self) -> Result<()> {
        // vkDeviceWaitIdle needs every queue externally synchronised.
        let _queue = self
            .queue
            .lock()
            .map_err(|_| Error::Panic("the queue lock was poisoned".to_owned()))?;
        // SAFETY: the device is alive; its queue is held.
        unsafe { self.raw.device_wait_idle() }?;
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

/// A command pool with one resettable primary command buffer.
pub struct CommandPool {
    device: Arc<DeviceShared>,
    raw: vk::CommandPool,
    pub buffer: vk::CommandBuffer,
}

impl CommandPool {
    pub fn new(device: &Arc<DeviceShared>) -> Result<CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info for a live device.
        let raw = unsafe { device.raw.create_command_pool(&info, None) }?;
        let mut pool = CommandPool {
            device: device.clone(),
            raw,
            buffer: vk::CommandBuffer::null(),
        };
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created; on error Drop destroys it.
        pool.buffer = unsafe { device.raw.allocate_command_buffers(&alloc) }?[0];
        Ok(pool)
    }

    /// Resets the command buffer and begins a one-time recording.
    ///
    /// # Safety
    /// The buffer must be idle: its last submission's fence waited for.
    pub unsafe fn begin(&self) -> Result<()> {
        let d = &self.device.raw;
        d.reset_command_buffer(self.buffer, vk::CommandBufferResetFlags::empty())?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        d.begin_command_buffer(self.buffer, &begin)?;
        Ok(())
    }

    /// Ends the recording begun by `begin`; with `host_read`, after a barrier that makes the
    /// compute shaders' writes visible to the host's reads once the fence signals.
    ///
    /// # Safety
    /// The buffer must be recording (`begin`).
    pub unsafe fn end(&self, host_read: bool) -> Result<()> {
        let d = &self.device.raw;
        if host_read {
            let host_barrier = [vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ)];
            d.cmd_pipeline_barrier(
                self.buffer,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &host_barrier,
                &[],
                &[],
            );
        }
        d.end_command_buffer(self.buffer)?;
        Ok(())
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        // SAFETY: owners wait for their submissions before dropping; destroying the pool
        // frees its command buffer.
        unsafe { self.device.raw.destroy_command_pool(self.raw, None) };
    }
}

/// A fence, created unsignalled.
pub struct Fence {
    device: Arc<DeviceShared>,
    pub raw: vk::Fence,
}

impl Fence {
    pub fn new(device: &Arc<DeviceShared>) -> Result<Fence> {
        // SAFETY: valid create info for a live device.
        let raw = unsafe {
            device
                .raw
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }?;
        Ok(Fence {
            device: device.clone(),
            raw,
        })
    }

    /// Waits at most `timeout` for the fence, then resets it for the next submission.
    pub fn wait_and_reset(&self, timeout: Duration) -> Result<()> {
        let nanos = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the fence belongs to this device.
        unsafe {
            self.device.raw.wait_for_fences(&[self.raw], true, nanos)?;
            self.device.raw.reset_fences(&[self.raw])?;
        }
        Ok(())
    }
}

impl Drop for Fence {
    fn drop(&mut self) {
        // SAFETY: owners wait for their submissions before dropping.
        unsafe { self.device.raw.destroy_fence(self.raw, None) };
    }
}
