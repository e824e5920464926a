//! A buffer with its own persistently mapped, host-visible memory.

use std::ptr::NonNull;
use std::sync::Arc;

use ash::vk;

use crate::device::DeviceShared;
use crate::error::{Error, Result};
use crate::gpu_types::Pod;
use crate::memory;

const MIB: f64 = 1024.0 * 1024.0;

pub struct Buffer {
    device: Arc<DeviceShared>,
    pub raw: vk::Buffer,
    memory: vk::DeviceMemory,
    mapped: NonNull<u8>,
    size: u64,
    coherent: bool,
}

// SAFETY: the mapping is memory this Buffer owns; writes go through &mut self and reads
// through &self, so Rust's borrow rules keep host accesses exclusive. Vulkan handles may be
// used from any thread.
unsafe impl Send for Buffer {}
// SAFETY: as above; &self only allows reads of the mapping.
unsafe impl Sync for Buffer {}

impl Buffer {
    /// A buffer of `size` bytes; `what` names it in errors.
    pub fn new(
        device: &Arc<DeviceShared>,
        size: u64,
        usage: vk::BufferUsageFlags,
        what: &str,
    ) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info for a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }?;
        let destroy_buffer = |e: Error| {
            // SAFETY: the buffer was created above and is not bound or used.
            unsafe { device.raw.destroy_buffer(raw, None) };
            e
        };
        // SAFETY: raw is a buffer of this device.
        let req = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let props = &device.physical.memory;
        let types = memory::type_flags(props);
        let Some(type_index) = memory::choose_memory_type(
            &types,
            req.memory_type_bits,
            memory::PREFERRED,
            memory::REQUIRED,
        ) else {
            return Err(destroy_buffer(Error::NoDevice(format!(
                "\"{}\" has no host-visible, coherent memory type for the {what}",
                device.physical.info.name
            ))));
        };
        let heap = props.memory_heaps[props.memory_types[type_index as usize].heap_index as usize];
        let max_alloc = device.physical.max_memory_allocation_size;
        if req.size > heap.size || (max_alloc != 0 && req.size > max_alloc) {
            let allowed = if max_alloc == 0 {
                heap.size
            } else {
                heap.size.min(max_alloc)
            };
            return Err(destroy_buffer(Error::TooLarge(format!(
                "the {what} needs {:.1} MiB of device memory; the device allows {:.1} MiB",
                req.size as f64 / MIB,
                allowed as f64 / MIB
            ))));
        }
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(type_index);
        // SAFETY: the type index is one the buffer allows; the size is its requirement.
        let memory = unsafe { device.raw.allocate_memory(&alloc, None) }
            .map_err(|e| destroy_buffer(e.into()))?;
        let free_all = |e: Error| {
            // SAFETY: both objects were created above and nothing uses them yet.
            unsafe { device.raw.free_memory(memory, None) };
            destroy_buffer(e)
        };
        // SAFETY: fresh buffer and memory of a suitable type and size, offset 0.
        unsafe { device.raw.bind_buffer_memory(raw, memory, 0) }.map_err(|e| free_all(e.into()))?;
        // SAFETY: host-visible memory, mapped once for its whole lifetime.
        let ptr = unsafe {
            device
                .raw
                .map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())
        }
        .map_err(|e| free_all(e.into()))?;
        let mapped = NonNull::new(ptr.cast::<u8>())
            .ok_or_else(|| free_all(Error::Vulkan(vk::Result::ERROR_MEMORY_MAP_FAILED)))?;
        let coherent = types[type_index as usize].contains(vk::MemoryPropertyFlags::HOST_COHERENT);
        Ok(Buffer {
            device: device.clone(),
            raw,
            memory,
            mapped,
            size,
            coherent,
        })
    }

    pub fn size(&self) -> u64 {
        self.size
    }

    /// Copies `data` into the buffer starting at element `first` (in units of T).
    pub fn write<T: Pod>(&mut self, first: usize, data: &[T]) -> Result<()> {
        let offset = first * size_of::<T>();
        let bytes = std::mem::size_of_val(data);
        assert!(
            (offset + bytes) as u64 <= self.size,
            "buffer write out of bounds"
        );
        // SAFETY: the range was checked against the mapping's size; T is plain data; the
        // mapping cannot overlap `data`, which is host memory of the caller.
        unsafe {
            std::ptr::copy_nonoverlapping(
                data.as_ptr().cast::<u8>(),
                self.mapped.as_ptr().add(offset),
                bytes,
            );
        }
        if !self.coherent {
            let range = self.whole_range();
            // SAFETY: the memory is mapped; the whole-size range from 0 is always valid.
            unsafe { self.device.raw.flush_mapped_memory_ranges(&[range]) }?;
        }
        Ok(())
    }

    /// Copies the first `out.len()` elements of the buffer into `out`.
    pub fn read<T: Pod>(&self, out: &mut [T]) -> Result<()> {
        out.copy_from_slice(self.host_view(out.len())?);
        Ok(())
    }

    /// Like `read`, passing each element through `f` on the way (one pass over the data).
    pub fn read_map<T: Pod>(&self, out: &mut [T], f: impl Fn(T) -> T) -> Result<()> {
        let src = self.host_view::<T>(out.len())?;
        for (o, &s) in out.iter_mut().zip(src) {
            *o = f(s);
        }
        Ok(())
    }

    /// The first `len` elements as the host sees them, made visible first when the memory
    /// is not coherent. The GPU must be done with the buffer (the caller waited on its
    /// fence).
    fn host_view<T: Pod>(&self, len: usize) -> Result<&[T]> {
        let bytes = len * std::mem::size_of::<T>();
        assert!(bytes as u64 <= self.size, "buffer read out of bounds");
        assert!(
            self.mapped.as_ptr().align_offset(std::mem::align_of::<T>()) == 0,
            "mapped memory is aligned to at least minMemoryMapAlignment"
        );
        if !self.coherent {
            let range = self.whole_range();
            // SAFETY: the memory is mapped; the whole-size range from 0 is always valid.
            unsafe { self.device.raw.invalidate_mapped_memory_ranges(&[range]) }?;
        }
        // SAFETY: the range and the alignment were checked; every bit pattern is a valid T
        // (Pod); the GPU no longer writes the memory, and `&self` keeps it mapped for the
        // borrow.
        Ok(unsafe { std::slice::from_raw_parts(self.mapped.as_ptr().cast::<T>(), len) })
    }

    fn whole_range(&self) -> vk::MappedMemoryRange<'static> {
        vk::MappedMemoryRange::default()
            .memory(self.memory)
            .offset(0)
            .size(vk::WHOLE_SIZE)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: owners wait for the GPU before dropping; freeing the memory unmaps it.
        unsafe {
            self.device.raw.destroy_buffer(self.raw, None);
            self.device.raw.free_memory(self.memory, None);
        }
    }
}
