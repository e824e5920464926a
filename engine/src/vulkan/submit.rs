//! Recording, submitting and waiting for GPU work: the one place that owns a command
//! buffer's reuse, the fence, the timeout, the "a submission may still be running" state and
//! the barriers between the steps of a submission. Casting (batch.rs) and the staged
//! upload (memory.rs) both submit through a [`Submitter`].

use std::sync::Arc;
use std::time::Duration;

use ash::vk;

use crate::error::{Result, VkCall};
use crate::gpu_types::Pod;
use crate::vulkan::device::DeviceShared;
use crate::vulkan::pipeline::Pipeline;

/// One resettable command buffer and a fence, used one submission at a time.
pub struct Submitter {
    device: Arc<DeviceShared>,
    pool: vk::CommandPool,
    buffer: vk::CommandBuffer,
    fence: vk::Fence,
    timeout: Duration,
    /// A submission was made whose fence has not been waited for (its wait timed out):
    /// the GPU may still use the command buffer and the buffers it names.
    pending: bool,
}

impl Submitter {
    /// Waits at most `timeout` for each submission before giving up with `Error::Timeout`.
    pub fn new(device: &Arc<DeviceShared>, timeout: Duration) -> Result<Submitter> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info for a live device.
        let pool =
            unsafe { device.raw.create_command_pool(&info, None) }.call("vkCreateCommandPool")?;
        // Filled one handle at a time so Drop destroys whatever was made.
        let mut submitter = Submitter {
            device: device.clone(),
            pool,
            buffer: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            timeout,
            pending: false,
        };
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created.
        submitter.buffer = unsafe { device.raw.allocate_command_buffers(&alloc) }
            .call("vkAllocateCommandBuffers")?[0];
        // SAFETY: valid create info for a live device; the fence starts unsignalled.
        submitter.fence = unsafe {
            device
                .raw
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .call("vkCreateFence")?;
        Ok(submitter)
    }

    /// Waits for a submission whose earlier wait timed out, so the buffers it used may be
    /// written again. Call before writing any buffer a submission reads.
    pub fn settle(&mut self) -> Result<()> {
        if self.pending {
            self.wait()?;
        }
        Ok(())
    }

    /// One dispatch of `pipeline` over `groups` with descriptor set `set` and push
    /// constants `push`, submitted and waited for (`submit_and_wait`).
    pub fn submit_dispatch<P: Pod>(
        &mut self,
        pipeline: &Pipeline,
        set: vk::DescriptorSet,
        push: &P,
        groups: [u32; 2],
    ) -> Result<()> {
        self.submit_and_wait(|rec| {
            rec.bind(pipeline, set);
            rec.dispatch(push, groups);
            Ok(())
        })
    }

    /// Records the commands `record` adds, submits them and waits for them (at most the
    /// timeout; then `Error::Timeout`, and the next call waits for them first). When it
    /// returns Ok, the host sees every buffer write the commands made.
    pub fn submit_and_wait(
        &mut self,
        record: impl FnOnce(&mut Recorder<'_>) -> Result<()>,
    ) -> Result<()> {
        self.settle()?;
        let d = &self.device.raw;
        let cb = self.buffer;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the command buffer is idle (settle waited for its last submission).
        unsafe {
            d.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
                .call("vkResetCommandBuffer")?;
            d.begin_command_buffer(cb, &begin)
                .call("vkBeginCommandBuffer")?;
        }
        let mut recorder = Recorder {
            device: d,
            buffer: cb,
            layout: vk::PipelineLayout::null(),
        };
        record(&mut recorder)?;
        // The shaders' and copies' writes become visible to the host once the fence
        // signals.
        recorder.barrier(
            (
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE,
            ),
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
        // SAFETY: the buffer is recording (begun above).
        unsafe { d.end_command_buffer(cb).call("vkEndCommandBuffer")? };
        self.device.submit(cb, self.fence)?;
        self.pending = true;
        self.wait()
    }

    fn wait(&mut self) -> Result<()> {
        let nanos = u64::try_from(self.timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the fence belongs to this device and was submitted with.
        unsafe {
            self.device
                .raw
                .wait_for_fences(&[self.fence], true, nanos)
                .call("vkWaitForFences")?;
            self.device
                .raw
                .reset_fences(&[self.fence])
                .call("vkResetFences")?;
        }
        self.pending = false;
        Ok(())
    }
}

impl Drop for Submitter {
    fn drop(&mut self) {
        // A submission whose wait timed out may still be running: wait for the device
        // before the command buffer (and its owner's buffers, dropped after this) go.
        if self.pending {
            let _ = self.device.wait_idle();
        }
        // SAFETY: nothing in flight uses them; destroying the pool frees its command
        // buffer; null handles are ignored.
        unsafe {
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}

/// The command buffer of one [`Submitter::submit_and_wait`], while it records.
pub struct Recorder<'a> {
    device: &'a ash::Device,
    buffer: vk::CommandBuffer,
    /// The layout of the pipeline bound last (push constants go through it).
    layout: vk::PipelineLayout,
}

impl Recorder<'_> {
    /// Binds `pipeline` with descriptor set `set`, which must be one of the pipeline's
    /// layout, alive until the submission is waited for.
    pub fn bind(&mut self, pipeline: &Pipeline, set: vk::DescriptorSet) {
        // SAFETY: the buffer is recording; the pipeline is alive (borrowed) and the set
        // is the caller's, of the pipeline's layout.
        unsafe {
            self.device.cmd_bind_pipeline(
                self.buffer,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.raw,
            );
            self.device.cmd_bind_descriptor_sets(
                self.buffer,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.layout,
                0,
                &[set],
                &[],
            );
        }
        self.layout = pipeline.layout;
    }

    /// Binds another descriptor set of the bound pipeline's layout.
    pub fn bind_set(&mut self, set: vk::DescriptorSet) {
        // SAFETY: as in `bind`; a pipeline is bound (layout is its).
        unsafe {
            self.device.cmd_bind_descriptor_sets(
                self.buffer,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[set],
                &[],
            );
        }
    }

    /// Dispatches `groups` workgroups of the bound pipeline with push constants `push`
    /// (the pipeline's push-constant struct). It runs after every earlier dispatch and
    /// copy of the submission has finished its writes: the hit buffer is read-modify-
    /// written by successive dispatches of one batch.
    pub fn dispatch<P: Pod>(&mut self, push: &P, groups: [u32; 2]) {
        assert!(
            self.layout != vk::PipelineLayout::null(),
            "dispatch before bind"
        );
        self.barrier(
            (
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE,
            ),
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE,
            ),
        );
        // SAFETY: the buffer is recording with a pipeline bound; the push range is the
        // pipeline's push-constant struct.
        unsafe {
            self.device.cmd_push_constants(
                self.buffer,
                self.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::bytes_of(push),
            );
            self.device
                .cmd_dispatch(self.buffer, groups[0], groups[1], 1);
        }
    }

    /// Copies `region` of `src` into `dst`; later dispatches (of this or a later
    /// submission, which wait on its fence) see the copy.
    pub fn copy(&mut self, src: vk::Buffer, dst: vk::Buffer, region: vk::BufferCopy) {
        // SAFETY: the buffer is recording; both buffers are the caller's, alive until the
        // submission is waited for, with the region inside them.
        unsafe {
            self.device
                .cmd_copy_buffer(self.buffer, src, dst, &[region]);
        }
        self.barrier(
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_READ,
            ),
        );
    }

    /// A global memory barrier: the `src` (stages, accesses) of earlier commands finish
    /// and become visible before the `dst` ones of later commands (or of the host).
    fn barrier(
        &mut self,
        src: (vk::PipelineStageFlags, vk::AccessFlags),
        dst: (vk::PipelineStageFlags, vk::AccessFlags),
    ) {
        let barrier = [vk::MemoryBarrier::default()
            .src_access_mask(src.1)
            .dst_access_mask(dst.1)];
        // SAFETY: the buffer is recording.
        unsafe {
            self.device.cmd_pipeline_barrier(
                self.buffer,
                src.0,
                dst.0,
                vk::DependencyFlags::empty(),
                &barrier,
                &[],
                &[],
            );
        }
    }
}
