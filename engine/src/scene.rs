//! A scene: its triangles, uploaded once, and the per-scene resources casting reuses
//! (ray batch buffers, descriptor sets, command buffer, fence).
//!
//! A storage binding covers at most maxStorageBufferRange bytes (128 MiB on lavapipe), so a
//! larger mesh is bound as several triangle WINDOWS of one buffer, each with its own
//! descriptor set; the shader indexes `tris[k - tri_base]` and still reports prim = k.

use std::sync::Arc;

use ash::vk;

use crate::buffer::Buffer;
use crate::cast::Limits;
use crate::device::{CommandPool, DeviceShared, Fence};
use crate::error::{Error, Result};
use crate::gpu_types::{
    Hit, Ray, Triangle, View, BINDING_HITS, BINDING_PIXELS, BINDING_RAYS, BINDING_TRIANGLES,
    BINDING_VIEW,
};
use crate::memory;
use crate::pipeline::{DescriptorPool, Pipeline};

const MIB: f64 = 1024.0 * 1024.0;
const TRIANGLE_BYTES: u64 = size_of::<Triangle>() as u64;
/// Bytes per ray of the batch buffers: a pixel, a ray and a hit.
const PIXEL_BYTES: u64 = size_of::<[u32; 2]>() as u64;
const RAY_BYTES: u64 = size_of::<Ray>() as u64;
const HIT_BYTES: u64 = size_of::<Hit>() as u64;

/// Triangles `base .. base + count` of the scene, bound by one descriptor set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    pub base: u32,
    pub count: u32,
}

impl Window {
    pub fn end(&self) -> u32 {
        self.base + self.count
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Splits `triangles` into windows of at most `max_window_bytes` whose byte offsets are
/// multiples of `offset_alignment` (minStorageBufferOffsetAlignment).
pub fn plan_windows(
    triangles: u32,
    max_window_bytes: u64,
    offset_alignment: u64,
) -> Result<Vec<Window>> {
    let alignment = offset_alignment.max(1);
    // The smallest triangle count whose byte size is a multiple of the alignment.
    let step = alignment / gcd(alignment, TRIANGLE_BYTES);
    let mut per_window = max_window_bytes / TRIANGLE_BYTES;
    per_window -= per_window % step;
    if per_window == 0 {
        return Err(Error::TooLarge(format!(
            "a triangle window must hold {step} triangles ({} bytes) to keep offsets aligned \
             to {alignment} bytes; the storage binding limit is {max_window_bytes} bytes",
            step * TRIANGLE_BYTES
        )));
    }
    let per_window = per_window.min(u64::from(u32::MAX) / step * step) as u32;
    let mut windows = Vec::new();
    let mut base = 0u32;
    while base < triangles {
        let count = per_window.min(triangles - base);
        windows.push(Window { base, count });
        base += count;
    }
    Ok(windows)
}

/// Refuses a mesh of `count` triangles (plus `batch_bytes` of ray buffers) that cannot fit
/// one allocation (`max_allocation`, 0 if unknown) or the memory heap (`heap_size`).
pub fn check_scene_size(
    count: u32,
    batch_bytes: u64,
    max_allocation: u64,
    heap_size: Option<u64>,
) -> Result<()> {
    let triangle_bytes = u64::from(count) * TRIANGLE_BYTES;
    if max_allocation != 0 && triangle_bytes > max_allocation {
        return Err(Error::TooLarge(format!(
            "mesh needs {:.1} MiB of device memory in one allocation ({count} triangles); \
             the device allows {:.1} MiB per allocation (maxMemoryAllocationSize)",
            triangle_bytes as f64 / MIB,
            max_allocation as f64 / MIB
        )));
    }
    let total = triangle_bytes + batch_bytes;
    match heap_size {
        Some(heap) if total > heap => Err(Error::TooLarge(format!(
            "mesh needs {:.1} MiB of device memory ({count} triangles plus {:.1} MiB of ray \
             buffers); the device allows {:.1} MiB (the size of its memory heap)",
            total as f64 / MIB,
            batch_bytes as f64 / MIB,
            heap as f64 / MIB
        ))),
        _ => Ok(()),
    }
}

/// Everything a scene owns on the device. Casting (cast.rs) borrows it mutably.
pub struct SceneResources {
    pub windows: Vec<Window>,
    pub batch_capacity: u32,
    pub limits: Limits,
    /// A submission was made whose fence has not been waited for (a wait timed out).
    pub pending: bool,
    pub descriptors: DescriptorPool,
    pub commands: CommandPool,
    pub fence: Fence,
    pub view: Buffer,
    pub pixels: Buffer,
    pub rays: Buffer,
    pub hits: Buffer,
    /// Read by the GPU through the descriptor sets only.
    pub _triangles: Buffer,
    pub pipeline: Arc<Pipeline>,
    pub device: Arc<DeviceShared>,
}

/// The triangle count of a new scene (brute-force or BVH): at least one, and at most
/// i32::MAX, since prim is a signed 32-bit index in the shaders.
pub fn triangle_count(len: usize) -> Result<u32> {
    if len == 0 {
        return Err(Error::InvalidArgument(
            "a scene needs at least one triangle (count is 0)".to_owned(),
        ));
    }
    u32::try_from(len)
        .ok()
        .filter(|&c| c <= i32::MAX as u32)
        .ok_or_else(|| {
            Error::TooLarge(format!(
                "the mesh has {len} triangles; at most {} fit (prim is a 32-bit signed index)",
                i32::MAX
            ))
        })
}

impl SceneResources {
    pub fn new(
        device: &Arc<DeviceShared>,
        pipeline: &Arc<Pipeline>,
        triangles: &[Triangle],
        limits: &Limits,
    ) -> Result<SceneResources> {
        let count = triangle_count(triangles.len())?;
        let phys = &device.physical;
        let lim = &phys.limits;
        let max_range = u64::from(lim.max_storage_buffer_range);

        let batch_capacity = [
            u64::from(limits.batch_rays),
            max_range / RAY_BYTES,
            u64::from(lim.max_compute_work_group_count[0])
                * u64::from(crate::gpu_types::WORKGROUP_SIZE),
        ]
        .into_iter()
        .min()
        .unwrap_or(1)
        .max(1) as u32;
        let max_window_bytes = max_range.min(u64::from(limits.window_triangles) * TRIANGLE_BYTES);
        let windows = plan_windows(
            count,
            max_window_bytes,
            lim.min_storage_buffer_offset_alignment,
        )?;

        // Refuse what cannot fit before allocating anything.
        let triangle_bytes = u64::from(count) * TRIANGLE_BYTES;
        let batch_bytes = u64::from(batch_capacity) * (PIXEL_BYTES + RAY_BYTES + HIT_BYTES);
        let types = memory::type_flags(&phys.memory);
        let heap_size =
            memory::choose_memory_type(&types, u32::MAX, memory::PREFERRED, memory::REQUIRED).map(
                |t| {
                    let heap = phys.memory.memory_types[t as usize].heap_index;
                    phys.memory.memory_heaps[heap as usize].size
                },
            );
        check_scene_size(
            count,
            batch_bytes,
            phys.max_memory_allocation_size,
            heap_size,
        )?;

        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut triangle_buffer = Buffer::new(device, triangle_bytes, storage, "triangle buffer")?;
        triangle_buffer.write(0, triangles)?;
        let cap = u64::from(batch_capacity);
        let view = Buffer::new(
            device,
            size_of::<View>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            "view uniform buffer",
        )?;
        let pixels = Buffer::new(device, cap * PIXEL_BYTES, storage, "pixel buffer")?;
        let rays = Buffer::new(device, cap * RAY_BYTES, storage, "ray buffer")?;
        let mut hits = Buffer::new(device, cap * HIT_BYTES, storage, "hit buffer")?;
        hits.write(0, &vec![Hit::MISS; batch_capacity as usize])?;

        let descriptors = DescriptorPool::new(pipeline, windows.len() as u32)?;
        for (window, &set) in windows.iter().zip(&descriptors.sets) {
            let info = |buffer: &Buffer, offset: u64, range: u64| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(buffer.raw)
                    .offset(offset)
                    .range(range)]
            };
            let view_info = info(&view, 0, view.size());
            let tri_info = info(
                &triangle_buffer,
                u64::from(window.base) * TRIANGLE_BYTES,
                u64::from(window.count) * TRIANGLE_BYTES,
            );
            let pixel_info = info(&pixels, 0, pixels.size());
            let ray_info = info(&rays, 0, rays.size());
            let hit_info = info(&hits, 0, hits.size());
            fn write<'a>(
                set: vk::DescriptorSet,
                binding: u32,
                ty: vk::DescriptorType,
                buffer: &'a [vk::DescriptorBufferInfo; 1],
            ) -> vk::WriteDescriptorSet<'a> {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(ty)
                    .buffer_info(buffer)
            }
            let storage = vk::DescriptorType::STORAGE_BUFFER;
            let writes = [
                write(
                    set,
                    BINDING_VIEW,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    &view_info,
                ),
                write(set, BINDING_TRIANGLES, storage, &tri_info),
                write(set, BINDING_PIXELS, storage, &pixel_info),
                write(set, BINDING_RAYS, storage, &ray_info),
                write(set, BINDING_HITS, storage, &hit_info),
            ];
            // SAFETY: the set and buffers are live and unused by the GPU; ranges lie within
            // the buffers and the triangle offset is aligned (plan_windows).
            unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        }

        Ok(SceneResources {
            windows,
            batch_capacity,
            limits: limits.clone(),
            pending: false,
            descriptors,
            commands: CommandPool::new(device)?,
            fence: Fence::new(device)?,
            view,
            pixels,
            rays,
            hits,
            _triangles: triangle_buffer,
            pipeline: pipeline.clone(),
            device: device.clone(),
        })
    }
}

impl Drop for SceneResources {
    fn drop(&mut self) {
        // A submission whose wait timed out may still be running: wait for the device
        // before the fields (buffers, command pool) are destroyed.
        if self.pending {
            let _ = self.device.wait_idle();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_window_when_everything_fits() {
        let w = plan_windows(1000, 128 << 20, 16).unwrap();
        assert_eq!(
            w,
            vec![Window {
                base: 0,
                count: 1000
            }]
        );
    }

    #[test]
    fn windows_cover_every_triangle_once_with_aligned_offsets() {
        for &(count, bytes, align) in &[
            (70_001u32, 48 * 10_000u64, 64u64),
            (10, 48 * 3 + 5, 16),
            (100, 1000, 256),
            (2_796_203 * 2 + 7, 128 << 20, 64),
        ] {
            let windows = plan_windows(count, bytes, align).unwrap();
            let mut next = 0;
            for w in &windows {
                assert_eq!(w.base, next);
                assert!(w.count > 0);
                assert!(u64::from(w.count) * TRIANGLE_BYTES <= bytes);
                assert_eq!(u64::from(w.base) * TRIANGLE_BYTES % align, 0);
                next = w.end();
            }
            assert_eq!(next, count);
        }
    }

    #[test]
    fn sizes_are_checked_against_allocation_and_heap() {
        let gib = 1u64 << 30;
        assert!(check_scene_size(1_000_000, 14 << 20, 2 * gib, Some(8 * gib)).is_ok());
        // 50M triangles = 2288.8 MiB > 2048 MiB per allocation (lavapipe's limit).
        let e = check_scene_size(50_000_000, 0, 2 * gib, Some(8 * gib)).unwrap_err();
        assert_eq!(
            e,
            Error::TooLarge(
                "mesh needs 2288.8 MiB of device memory in one allocation (50000000 \
                 triangles); the device allows 2048.0 MiB per allocation \
                 (maxMemoryAllocationSize)"
                    .into()
            )
        );
        let e = check_scene_size(40_000_000, 14 << 20, 0, Some(gib)).unwrap_err();
        assert!(
            e.to_string()
                .contains("the device allows 1024.0 MiB (the size of its memory heap)"),
            "{e}"
        );
        assert!(check_scene_size(40_000_000, 0, 0, None).is_ok());
    }

    #[test]
    fn window_too_small_for_alignment_is_refused() {
        // 256-byte alignment needs 16 triangles (768 bytes) per window.
        assert!(matches!(
            plan_windows(100, 700, 256),
            Err(Error::TooLarge(_))
        ));
        assert_eq!(plan_windows(100, 768, 256).unwrap()[0].count, 16);
    }
}
