//! A read-only buffer the GPU reads fast: device-local memory, filled once.
//!
//! Where device-local memory is also host-visible (lavapipe and other unified-memory
//! devices, or a discrete GPU with resizable BAR) it is mapped and written directly: no
//! staging copy. Otherwise (a discrete GPU) the data goes through a host-visible staging
//! buffer and a transfer, in slices, so the staging buffer stays small.

use std::sync::Arc;

use ash::vk;

use crate::buffer::Buffer;
use crate::device::{CommandPool, DeviceShared, Fence};
use crate::error::{Error, Result};
use crate::gpu_types::Pod;
use crate::memory;

const MIB: f64 = 1024.0 * 1024.0;
/// Staging slice size: large enough that per-copy overhead does not matter.
const STAGING_BYTES: u64 = 64 << 20;

/// How a [`DeviceBuffer`] was filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Upload {
    /// Written through a mapping of device-local memory (no copy on the device).
    Mapped,
    /// Copied from a host-visible staging buffer into device-local memory.
    Staged,
}

pub struct DeviceBuffer {
    device: Arc<DeviceShared>,
    pub raw: vk::Buffer,
    memory: vk::DeviceMemory,
    pub size: u64,
    pub upload: Upload,
}

impl DeviceBuffer {
    /// A buffer holding `data`; `usage` is what the shader binds it as; `what` names it in
    /// errors. A staged upload also needs TRANSFER_DST, which is added here.
    pub fn new<T: Pod>(
        device: &Arc<DeviceShared>,
        data: &[T],
        usage: vk::BufferUsageFlags,
        what: &str,
    ) -> Result<DeviceBuffer> {
        let size = (std::mem::size_of_val(data) as u64).max(16);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage | vk::BufferUsageFlags::TRANSFER_DST)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info for a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }?;
        let mut buffer = DeviceBuffer {
            device: device.clone(),
            raw,
            memory: vk::DeviceMemory::null(),
            size,
            upload: Upload::Mapped,
        };
        // SAFETY: raw is a buffer of this device.
        let req = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let props = &device.physical.memory;
        let types = memory::type_flags(props);
        let local = vk::MemoryPropertyFlags::DEVICE_LOCAL;
        let mapped =
            local | vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
        let (type_index, upload) =
            match memory::choose_memory_type(&types, req.memory_type_bits, mapped, local) {
                Some(t) if types[t as usize].contains(mapped) => (t, Upload::Mapped),
                Some(t) => (t, Upload::Staged),
                None => {
                    return Err(Error::NoDevice(format!(
                        "\"{}\" has no device-local memory type for the {what}",
                        device.physical.info.name
                    )))
                }
            };
        let heap = props.memory_heaps[props.memory_types[type_index as usize].heap_index as usize];
        let max_alloc = device.physical.max_memory_allocation_size;
        if req.size > heap.size || (max_alloc != 0 && req.size > max_alloc) {
            let allowed = if max_alloc == 0 {
                heap.size
            } else {
                heap.size.min(max_alloc)
            };
            return Err(Error::TooLarge(format!(
                "the {what} needs {:.1} MiB of device memory in one allocation; the device \
                 allows {:.1} MiB",
                req.size as f64 / MIB,
                allowed as f64 / MIB
            )));
        }
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(type_index);
        // SAFETY: the type index is one the buffer allows; the size is its requirement.
        buffer.memory = unsafe { device.raw.allocate_memory(&alloc, None) }?;
        // SAFETY: fresh buffer and memory of a suitable type and size, offset 0.
        unsafe { device.raw.bind_buffer_memory(raw, buffer.memory, 0) }?;
        buffer.upload = upload;
        let bytes: &[u8] = bytemuck::cast_slice(data);
        match upload {
            Upload::Mapped => {
                // SAFETY: host-visible memory of this buffer, mapped for this copy only.
                let ptr = unsafe {
                    device.raw.map_memory(
                        buffer.memory,
                        0,
                        vk::WHOLE_SIZE,
                        vk::MemoryMapFlags::empty(),
                    )
                }?;
                // SAFETY: the mapping covers req.size >= bytes.len(); it cannot overlap data.
                unsafe {
                    std::ptr::copy_nonoverlapping(bytes.as_ptr(), ptr.cast::<u8>(), bytes.len());
                    device.raw.unmap_memory(buffer.memory);
                }
            }
            Upload::Staged => buffer.stage(bytes)?,
        }
        Ok(buffer)
    }

    fn stage(&self, bytes: &[u8]) -> Result<()> {
        let device = &self.device;
        let slice = STAGING_BYTES.min(bytes.len() as u64).max(16);
        let mut staging = Buffer::new(
            device,
            slice,
            vk::BufferUsageFlags::TRANSFER_SRC,
            "staging buffer",
        )?;
        let pool = CommandPool::new(device)?;
        let fence = Fence::new(device)?;
        for chunk_start in (0..bytes.len()).step_by(slice as usize) {
            let chunk = &bytes[chunk_start..bytes.len().min(chunk_start + slice as usize)];
            staging.write(0, chunk)?;
            let cb = pool.buffer;
            let region = [vk::BufferCopy::default()
                .src_offset(0)
                .dst_offset(chunk_start as u64)
                .size(chunk.len() as u64)];
            // Later shader reads (after the fence) see the copy.
            let barrier = [vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::SHADER_READ)];
            // SAFETY: the command buffer is idle (the previous slice's fence was waited for);
            // both buffers are live and the region lies inside them.
            unsafe {
                device
                    .raw
                    .reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())?;
                let begin = vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
                device.raw.begin_command_buffer(cb, &begin)?;
                device
                    .raw
                    .cmd_copy_buffer(cb, staging.raw, self.raw, &region);
                device.raw.cmd_pipeline_barrier(
                    cb,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::DependencyFlags::empty(),
                    &barrier,
                    &[],
                    &[],
                );
                device.raw.end_command_buffer(cb)?;
            }
            device.submit(cb, fence.raw)?;
            if let Err(e) = fence.wait_and_reset(std::time::Duration::from_secs(60)) {
                // The copy may still run: keep the staging buffer alive until it is done.
                let _ = device.wait_idle();
                return Err(e);
            }
        }
        Ok(())
    }
}

impl Drop for DeviceBuffer {
    fn drop(&mut self) {
        // SAFETY: owners wait for the GPU before dropping; null handles are ignored.
        unsafe {
            self.device.raw.destroy_buffer(self.raw, None);
            self.device.raw.free_memory(self.memory, None);
        }
    }
}

/// A uniform texel buffer view (RGBA32UI) over a whole [`DeviceBuffer`].
pub struct TexelView {
    device: Arc<DeviceShared>,
    pub raw: vk::BufferView,
}

impl TexelView {
    pub fn new(buffer: &DeviceBuffer, texels: u64, what: &str) -> Result<TexelView> {
        let device = &buffer.device;
        assert!(texels * 16 <= buffer.size, "texel view beyond its buffer");
        let max = u64::from(device.physical.limits.max_texel_buffer_elements);
        if texels > max {
            return Err(Error::TooLarge(format!(
                "the {what} has {texels} texels; the device binds at most {max} \
                 (maxTexelBufferElements)"
            )));
        }
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.raw)
            .format(vk::Format::R32G32B32A32_UINT)
            .offset(0)
            .range(texels.max(1) * 16);
        // SAFETY: the buffer has UNIFORM_TEXEL_BUFFER usage (the caller made it so) and
        // the range lies inside it.
        let raw = unsafe { device.raw.create_buffer_view(&info, None) }?;
        Ok(TexelView {
            device: device.clone(),
            raw,
        })
    }
}

impl Drop for TexelView {
    fn drop(&mut self) {
        // SAFETY: owners wait for the GPU before dropping.
        unsafe { self.device.raw.destroy_buffer_view(self.raw, None) };
    }
}
