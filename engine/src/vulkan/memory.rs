//! The engine's one allocation path: a [`Buffer`] with its own memory at an explicit
//! [`Location`].
//!
//! - `Upload`: inputs the host writes for every batch (view, pixels, rays), mapped for the
//!   buffer's lifetime; device-local where the host can map such memory.
//! - `Readback`: what the host reads back (hits), mapped; HOST_CACHED where the device has
//!   it, since on a discrete GPU device-local host-visible memory is uncached and slow to
//!   read.
//! - `DeviceLocal`: scene data the GPU reads fast, filled once ([`Buffer::with_data`]).
//!   Where device-local memory is also host-visible (lavapipe and other unified-memory
//!   devices, or a discrete GPU with resizable BAR) it is written through a mapping: no
//!   copy. Otherwise (a discrete GPU) the data goes through an upload buffer and a copy, in
//!   slices so the staging buffer stays small, submitted by the caller's [`Submitter`].
//!
//! The memory type is chosen by a pure function: the lowest-index type with every flag of
//! the first of the location's tiers that any type has (gpu-allocator's MemoryLocation
//! idea). Coherent memory is preferred, but a mapping may be non-coherent: then every host
//! write is flushed (vkFlushMappedMemoryRanges) and every host read is preceded by an
//! invalidate (vkInvalidateMappedMemoryRanges), over ranges widened to nonCoherentAtomSize.
//!
//! The device's `force_staged` (the VKPICK_FORCE_STAGED test knob, see lib.rs) takes a
//! discrete GPU's paths on any device: device-local data is never mapped, so it is always
//! staged, and every mapping is treated as non-coherent.

use std::ptr::NonNull;
use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkCall};
use crate::gpu_types::Pod;
use crate::vulkan::device::DeviceShared;
use crate::vulkan::physical_device::PhysicalDevice;
use crate::vulkan::submit::Submitter;

const MIB: f64 = 1024.0 * 1024.0;
/// Staging slice size: large enough that per-copy overhead does not matter.
const STAGING_BYTES: u64 = 64 << 20;

/// Where a buffer's memory lives, by what the host and the GPU do with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// Written by the host, read by the GPU, again and again.
    Upload,
    /// Written by the GPU, read by the host.
    Readback,
    /// Read by the GPU only, filled once.
    DeviceLocal,
}

const DEVICE_LOCAL: vk::MemoryPropertyFlags = vk::MemoryPropertyFlags::DEVICE_LOCAL;
const VISIBLE: vk::MemoryPropertyFlags = vk::MemoryPropertyFlags::HOST_VISIBLE;
const COHERENT: vk::MemoryPropertyFlags = vk::MemoryPropertyFlags::HOST_COHERENT;
const CACHED: vk::MemoryPropertyFlags = vk::MemoryPropertyFlags::HOST_CACHED;
const fn all(flags: &[vk::MemoryPropertyFlags]) -> vk::MemoryPropertyFlags {
    let mut raw = 0;
    let mut i = 0;
    while i < flags.len() {
        raw |= flags[i].as_raw();
        i += 1;
    }
    vk::MemoryPropertyFlags::from_raw(raw)
}

impl Location {
    /// The memory property flags a buffer here asks for, best first; the last tier is
    /// what it needs. Coherent mappings come before non-coherent ones, except that cached
    /// memory comes first for readback (uncached reads are slow).
    pub fn tiers(self) -> &'static [vk::MemoryPropertyFlags] {
        const UPLOAD: &[vk::MemoryPropertyFlags] = &[
            all(&[DEVICE_LOCAL, VISIBLE, COHERENT]),
            all(&[VISIBLE, COHERENT]),
            VISIBLE,
        ];
        const READBACK: &[vk::MemoryPropertyFlags] = &[
            all(&[VISIBLE, COHERENT, CACHED]),
            all(&[VISIBLE, CACHED]),
            all(&[VISIBLE, COHERENT]),
            VISIBLE,
        ];
        const LOCAL: &[vk::MemoryPropertyFlags] = &[
            all(&[DEVICE_LOCAL, VISIBLE, COHERENT]),
            all(&[DEVICE_LOCAL, VISIBLE]),
            DEVICE_LOCAL,
        ];
        match self {
            Location::Upload => UPLOAD,
            Location::Readback => READBACK,
            Location::DeviceLocal => LOCAL,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Location::Upload | Location::Readback => "host-visible",
            Location::DeviceLocal => "device-local",
        }
    }
}

/// The property flags of each memory type of a device, in type index order.
pub fn type_flags(props: &vk::PhysicalDeviceMemoryProperties) -> Vec<vk::MemoryPropertyFlags> {
    props.memory_types[..props.memory_type_count as usize]
        .iter()
        .map(|t| t.property_flags)
        .collect()
}

/// The lowest memory type index allowed by `type_bits` (VkMemoryRequirements) that has all
/// the flags of the first tier any allowed type has.
pub fn choose_memory_type(
    types: &[vk::MemoryPropertyFlags],
    type_bits: u32,
    tiers: &[vk::MemoryPropertyFlags],
) -> Option<u32> {
    tiers.iter().find_map(|&wanted| {
        types
            .iter()
            .enumerate()
            .take(32)
            .find(|(i, flags)| type_bits & (1u32 << i) != 0 && flags.contains(wanted))
            .map(|(i, _)| i as u32)
    })
}

/// The range to flush or invalidate for host access to bytes `offset .. offset + len` of
/// a mapped allocation of `memory_size` bytes: widened to multiples of `atom`
/// (nonCoherentAtomSize), or to the end of the allocation, as vkFlushMappedMemoryRanges
/// requires. Returns (offset, size).
pub fn atom_range(offset: u64, len: u64, atom: u64, memory_size: u64) -> (u64, u64) {
    let atom = atom.max(1);
    let start = offset / atom * atom;
    let end = (offset + len)
        .div_ceil(atom)
        .saturating_mul(atom)
        .min(memory_size);
    (start, end - start)
}

/// The memory type `location` gets for a buffer allowing `type_bits`.
fn memory_type(physical: &PhysicalDevice, type_bits: u32, location: Location) -> Option<u32> {
    choose_memory_type(&type_flags(&physical.memory), type_bits, location.tiers())
}

/// The size of the memory heap `location` allocates from (any buffer type), for refusing
/// what cannot fit before allocating.
pub fn heap_size(physical: &PhysicalDevice, location: Location) -> Option<u64> {
    let props = &physical.memory;
    memory_type(physical, u32::MAX, location).map(|t| {
        let heap = props.memory_types[t as usize].heap_index;
        props.memory_heaps[heap as usize].size
    })
}

/// A buffer bound to memory of its own, mapped for its whole lifetime when the memory is
/// host-visible (and not device-local data under `force_staged`).
pub struct Buffer {
    device: Arc<DeviceShared>,
    pub raw: vk::Buffer,
    memory: vk::DeviceMemory,
    /// The allocation's size (the buffer's memory requirement, at least `size`).
    memory_size: u64,
    mapped: Option<NonNull<u8>>,
    /// Whether host accesses of the mapping need no flush or invalidate.
    coherent: bool,
    size: u64,
    staged: bool,
}

// SAFETY: the mapping is memory this Buffer owns; writes go through &mut self and reads
// through &self, so Rust's borrow rules keep host accesses exclusive. Vulkan handles may be
// used from any thread.
unsafe impl Send for Buffer {}
// SAFETY: as above; &self only allows reads of the mapping.
unsafe impl Sync for Buffer {}

impl Buffer {
    /// A buffer of `size` bytes at `location`; `what` names it in errors.
    pub fn new(
        device: &Arc<DeviceShared>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: Location,
        what: &str,
    ) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info for a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.call("vkCreateBuffer")?;
        // Filled one handle at a time so Drop frees whatever was made.
        let mut buffer = Buffer {
            device: device.clone(),
            raw,
            memory: vk::DeviceMemory::null(),
            memory_size: 0,
            mapped: None,
            coherent: true,
            size,
            staged: false,
        };
        // SAFETY: raw is a buffer of this device.
        let req = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let physical = &device.physical;
        let Some(type_index) = memory_type(physical, req.memory_type_bits, location) else {
            return Err(Error::NoMemoryType(format!(
                "\"{}\" has no {} memory type for the {what}",
                physical.info.name,
                location.describe()
            )));
        };
        let props = &physical.memory;
        let heap = props.memory_heaps[props.memory_types[type_index as usize].heap_index as usize];
        let max_alloc = physical.max_memory_allocation_size;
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
        buffer.memory =
            unsafe { device.raw.allocate_memory(&alloc, None) }.call("vkAllocateMemory")?;
        buffer.memory_size = req.size;
        // SAFETY: fresh buffer and memory of a suitable type and size, offset 0.
        unsafe { device.raw.bind_buffer_memory(raw, buffer.memory, 0) }
            .call("vkBindBufferMemory")?;
        let flags = props.memory_types[type_index as usize].property_flags;
        let staged_only = location == Location::DeviceLocal && device.force_staged;
        if flags.contains(VISIBLE) && !staged_only {
            buffer.coherent = flags.contains(COHERENT) && !device.force_staged;
            // SAFETY: host-visible memory, mapped once for its whole lifetime.
            let ptr = unsafe {
                device.raw.map_memory(
                    buffer.memory,
                    0,
                    vk::WHOLE_SIZE,
                    vk::MemoryMapFlags::empty(),
                )
            }
            .call("vkMapMemory")?;
            buffer.mapped = Some(NonNull::new(ptr.cast::<u8>()).ok_or(Error::Vulkan {
                call: "vkMapMemory",
                result: vk::Result::ERROR_MEMORY_MAP_FAILED,
            })?);
        }
        Ok(buffer)
    }

    /// A device-local buffer holding `data`; `usage` is what the shader binds it as (a
    /// staged upload's TRANSFER_DST is added here). A staged upload submits through
    /// `submitter`.
    pub fn with_data<T: Pod>(
        device: &Arc<DeviceShared>,
        data: &[T],
        usage: vk::BufferUsageFlags,
        submitter: &mut Submitter,
        what: &str,
    ) -> Result<Buffer> {
        let bytes = bytemuck::cast_slice(data);
        let size = (bytes.len() as u64).max(16);
        let usage = usage | vk::BufferUsageFlags::TRANSFER_DST;
        let mut buffer = Buffer::new(device, size, usage, Location::DeviceLocal, what)?;
        if buffer.mapped.is_some() {
            buffer.write(0, bytes)?;
        } else {
            buffer.staged = true;
            buffer.stage(bytes, submitter)?;
        }
        Ok(buffer)
    }

    fn stage(&self, bytes: &[u8], submitter: &mut Submitter) -> Result<()> {
        let slice = STAGING_BYTES.min(bytes.len() as u64).max(16);
        let mut staging = Buffer::new(
            &self.device,
            slice,
            vk::BufferUsageFlags::TRANSFER_SRC,
            Location::Upload,
            "staging buffer",
        )?;
        for (i, chunk) in bytes.chunks(slice as usize).enumerate() {
            submitter.settle()?;
            staging.write(0, chunk)?;
            let region = vk::BufferCopy::default()
                .src_offset(0)
                .dst_offset(i as u64 * slice)
                .size(chunk.len() as u64);
            let copied = submitter.submit_and_wait(|rec| {
                rec.copy(staging.raw, self.raw, region);
                Ok(())
            });
            if let Err(e) = copied {
                // The copy may still run: keep the staging buffer alive until it is done.
                let _ = self.device.wait_idle();
                return Err(e);
            }
        }
        Ok(())
    }

    pub fn size(&self) -> u64 {
        self.size
    }

    /// Whether `with_data` filled the buffer through a staging copy (not a mapping).
    pub fn staged(&self) -> bool {
        self.staged
    }

    /// Whether the buffer is mapped and host accesses flush and invalidate it.
    pub fn non_coherent(&self) -> bool {
        self.mapped.is_some() && !self.coherent
    }

    /// Makes host writes to bytes `offset .. offset + len` visible to the device
    /// (non-coherent memory only).
    fn flush(&self, offset: u64, len: u64) -> Result<()> {
        let Some(range) = self.sync_range(offset, len) else {
            return Ok(());
        };
        // SAFETY: the memory is mapped (whole) and the range lies inside the allocation,
        // aligned as the spec requires (atom_range).
        unsafe { self.device.raw.flush_mapped_memory_ranges(&range) }
            .call("vkFlushMappedMemoryRanges")
    }

    /// Makes device writes to bytes `offset .. offset + len` visible to the host
    /// (non-coherent memory only). The GPU must be done with them.
    fn invalidate(&self, offset: u64, len: u64) -> Result<()> {
        let Some(range) = self.sync_range(offset, len) else {
            return Ok(());
        };
        // SAFETY: as in `flush`.
        unsafe { self.device.raw.invalidate_mapped_memory_ranges(&range) }
            .call("vkInvalidateMappedMemoryRanges")
    }

    /// What `flush` and `invalidate` pass for bytes `offset .. offset + len`: the range
    /// widened to whole non-coherent atoms; None for coherent memory or no bytes.
    fn sync_range(&self, offset: u64, len: u64) -> Option<[vk::MappedMemoryRange<'static>; 1]> {
        if self.coherent || len == 0 {
            return None;
        }
        let atom = self.device.physical.limits.non_coherent_atom_size;
        let (offset, size) = atom_range(offset, len, atom, self.memory_size);
        Some([vk::MappedMemoryRange::default()
            .memory(self.memory)
            .offset(offset)
            .size(size)])
    }

    /// The mapping, for `bytes` bytes from offset 0.
    fn mapping(&self, bytes: usize) -> NonNull<u8> {
        assert!(bytes as u64 <= self.size, "buffer access out of bounds");
        self.mapped
            .expect("the host maps only Upload and Readback buffers")
    }

    /// Copies `data` into the buffer starting at element `first` (in units of T).
    pub fn write<T: Pod>(&mut self, first: usize, data: &[T]) -> Result<()> {
        let offset = first * size_of::<T>();
        let bytes = bytemuck::cast_slice(data);
        let mapped = self.mapping(offset + bytes.len());
        // SAFETY: the range was checked against the mapping's size; the mapping cannot
        // overlap `data`, which is host memory of the caller.
        unsafe {
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), mapped.as_ptr().add(offset), bytes.len());
        }
        self.flush(offset as u64, bytes.len() as u64)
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

    /// The first `len` elements as the host sees them (invalidated first where the memory
    /// is not coherent). The GPU must be done with the buffer (the caller waited on its
    /// fence).
    fn host_view<T: Pod>(&self, len: usize) -> Result<&[T]> {
        let bytes = len * size_of::<T>();
        let mapped = self.mapping(bytes);
        self.invalidate(0, bytes as u64)?;
        assert!(
            mapped.as_ptr().align_offset(align_of::<T>()) == 0,
            "mapped memory is aligned to at least minMemoryMapAlignment"
        );
        // SAFETY: the range and the alignment were checked; every bit pattern is a valid T
        // (Pod); the GPU no longer writes the memory and its writes were made visible to
        // the host (coherent, or invalidated above), and `&self` keeps it mapped for the
        // borrow.
        Ok(unsafe { std::slice::from_raw_parts(mapped.as_ptr().cast::<T>(), len) })
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: owners wait for the GPU before dropping; freeing the memory unmaps it;
        // null handles are ignored.
        unsafe {
            self.device.raw.destroy_buffer(self.raw, None);
            self.device.raw.free_memory(self.memory, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::MemoryPropertyFlags as M;

    fn choose(types: &[M], bits: u32, location: Location) -> Option<u32> {
        choose_memory_type(types, bits, location.tiers())
    }

    const MAPPABLE: M = M::from_raw(M::HOST_VISIBLE.as_raw() | M::HOST_COHERENT.as_raw());
    const BAR: M = M::from_raw(M::DEVICE_LOCAL.as_raw() | MAPPABLE.as_raw());
    /// A discrete GPU with resizable BAR: plain device-local, host memory (uncached and
    /// cached), BAR memory.
    const DISCRETE: [M; 4] = [
        M::DEVICE_LOCAL,
        MAPPABLE,
        M::from_raw(MAPPABLE.as_raw() | M::HOST_CACHED.as_raw()),
        BAR,
    ];

    #[test]
    fn each_location_on_a_discrete_gpu() {
        assert_eq!(choose(&DISCRETE, 0b1111, Location::Upload), Some(3));
        assert_eq!(choose(&DISCRETE, 0b1111, Location::Readback), Some(2));
        assert_eq!(choose(&DISCRETE, 0b1111, Location::DeviceLocal), Some(3));
        // Without BAR memory: uploads from host memory, scene data staged into plain
        // device-local memory.
        assert_eq!(choose(&DISCRETE, 0b0111, Location::Upload), Some(1));
        assert_eq!(choose(&DISCRETE, 0b0111, Location::DeviceLocal), Some(0));
        // Without cached memory, readback takes any coherent mapping.
        assert_eq!(choose(&DISCRETE, 0b1011, Location::Readback), Some(1));
    }

    #[test]
    fn respects_type_bits() {
        assert_eq!(choose(&[BAR, MAPPABLE], 0b10, Location::Upload), Some(1));
        assert_eq!(choose(&[BAR, MAPPABLE], 0b00, Location::Upload), None);
        assert_eq!(choose(&[MAPPABLE], 0b1, Location::DeviceLocal), None);
        assert_eq!(choose(&[M::DEVICE_LOCAL], 0b1, Location::Readback), None);
    }

    #[test]
    fn non_coherent_memory_is_mapped_when_nothing_coherent_is_there() {
        let types = [M::DEVICE_LOCAL | M::HOST_VISIBLE, M::DEVICE_LOCAL];
        for location in [Location::Upload, Location::Readback, Location::DeviceLocal] {
            assert_eq!(choose(&types, 0b11, location), Some(0));
        }
        // Coherent memory first where there is some, for uploads.
        let types = [M::HOST_VISIBLE | M::HOST_CACHED, MAPPABLE];
        assert_eq!(choose(&types, 0b11, Location::Upload), Some(1));
        // Cached memory first for readback, coherent or not.
        assert_eq!(choose(&types, 0b11, Location::Readback), Some(0));
    }

    #[test]
    fn lavapipe_single_type() {
        let types = [M::DEVICE_LOCAL | M::HOST_VISIBLE | M::HOST_COHERENT | M::HOST_CACHED];
        for location in [Location::Upload, Location::Readback, Location::DeviceLocal] {
            assert_eq!(choose(&types, 0b1, location), Some(0));
        }
    }

    #[test]
    fn lowest_index_among_equals() {
        assert_eq!(
            choose(&[MAPPABLE, MAPPABLE], 0b11, Location::Upload),
            Some(0)
        );
    }

    #[test]
    fn flushed_ranges_are_whole_atoms_or_reach_the_end() {
        // Inside the allocation: offset down and end up to multiples of the atom.
        assert_eq!(atom_range(0, 1, 64, 4096), (0, 64));
        assert_eq!(atom_range(100, 10, 64, 4096), (64, 64));
        assert_eq!(atom_range(64, 64, 64, 4096), (64, 64));
        assert_eq!(atom_range(60, 10, 64, 4096), (0, 128));
        // Past the last whole atom: up to the end of the allocation.
        assert_eq!(atom_range(4000, 90, 64, 4090), (3968, 122));
        // An atom of 1 (lavapipe) changes nothing; 0 is treated as 1.
        assert_eq!(atom_range(7, 5, 1, 100), (7, 5));
        assert_eq!(atom_range(7, 5, 0, 100), (7, 5));
        for (offset, len, atom, size) in [
            (3u64, 17u64, 16u64, 64u64),
            (50, 14, 16, 64),
            (0, 64, 256, 64),
        ] {
            let (o, n) = atom_range(offset, len, atom, size);
            assert!(o <= offset && o + n >= offset + len && o + n <= size);
            assert!(o % atom == 0 && (n % atom == 0 || o + n == size));
        }
    }
}
