//! Brute force, the oracle: every ray against every triangle (shaders/pick.comp).
//!
//! The triangles live in one device-local buffer. A storage binding covers at most
//! maxStorageBufferRange bytes (128 MiB on lavapipe), so a larger mesh is bound as several
//! triangle WINDOWS of that buffer, each with its own descriptor set; the shader indexes
//! `tris[k - tri_base]` and still reports prim = k.
//!
//! A batch is cast in chunks of triangles per dispatch and dispatches per submission
//! ([`plan_batch`], see limits.rs for why); [`cast_chunks`] records and submits that plan,
//! for this pipeline and for the BVH's brute-force re-cast of the rays its traversal gave
//! up on.

use std::sync::Arc;

use ash::vk;

use super::{Accel, Acceleration, SceneStats, Shader};
use crate::batch::{Batch, BatchBindings, Loaded};
use crate::error::{Error, Result};
use crate::gpu_types::{
    Dispatch, Hit, Pod, Triangle, BINDING_HITS, BINDING_PIXELS, BINDING_RAYS, BINDING_TRIANGLES,
    BINDING_VIEW, WORKGROUP_SIZE,
};
use crate::memory::{self, Buffer, Location};
use crate::pipeline::{DescriptorPool, Pipeline};

const MIB: f64 = 1024.0 * 1024.0;
const TRIANGLE_BYTES: u64 = size_of::<Triangle>() as u64;

/// shaders/pick.comp (compiled by CMake, see build.rs): the triangles are a storage buffer
/// window.
pub const SHADER: Shader = Shader {
    name: "pick.comp.spv",
    spirv: include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick.comp.spv")),
    batch: BatchBindings {
        view: BINDING_VIEW,
        pixels: BINDING_PIXELS,
        rays: BINDING_RAYS,
        hits: BINDING_HITS,
    },
    data: &[(BINDING_TRIANGLES, vk::DescriptorType::STORAGE_BUFFER)],
    push_bytes: size_of::<Dispatch>() as u32,
};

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

/// One dispatch: triangles `tri_begin..tri_end` of window `window`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DispatchPlan {
    pub window: usize,
    pub tri_begin: u32,
    pub tri_end: u32,
    /// The batch's first dispatch: start from a miss instead of the hit buffer.
    pub init: bool,
}

/// The dispatches for a batch of `rays` rays, grouped into submissions of at most
/// `tests_per_submission` tests (a single dispatch may exceed it only when one triangle
/// per ray already does). Every triangle is tested exactly once, in index order.
pub fn plan_batch(
    rays: u32,
    windows: &[Window],
    chunk_triangles: u32,
    tests_per_submission: u64,
) -> Vec<Vec<DispatchPlan>> {
    let rays = u64::from(rays.max(1));
    // Fewer triangles per dispatch for big batches, so one dispatch stays within budget.
    let chunk = (tests_per_submission / rays).clamp(1, u64::from(chunk_triangles.max(1))) as u32;
    let mut submissions = Vec::new();
    let mut current: Vec<DispatchPlan> = Vec::new();
    let mut tests = 0u64;
    for (w, window) in windows.iter().enumerate() {
        let mut begin = window.base;
        while begin < window.end() {
            let end = begin + chunk.min(window.end() - begin);
            let cost = rays * u64::from(end - begin);
            if !current.is_empty() && tests + cost > tests_per_submission {
                submissions.push(std::mem::take(&mut current));
                tests = 0;
            }
            current.push(DispatchPlan {
                window: w,
                tri_begin: begin,
                tri_end: end,
                init: submissions.is_empty() && current.is_empty(),
            });
            tests += cost;
            begin = end;
        }
    }
    if !current.is_empty() {
        submissions.push(current);
    }
    submissions
}

/// The scene's triangles on the device, one descriptor set per window.
pub struct Brute {
    windows: Vec<Window>,
    // Field order is drop order: the sets go before the buffer they name.
    descriptors: DescriptorPool,
    /// Read by the GPU through the descriptor sets only.
    _triangles: Buffer,
    pipeline: Arc<Pipeline>,
}

impl Brute {
    pub fn new(
        pipeline: &Arc<Pipeline>,
        batch: &mut Batch,
        triangles: &[Triangle],
    ) -> Result<Brute> {
        let device = &pipeline.device;
        let count = super::triangle_count(triangles.len())?;
        let phys = &device.physical;
        let lim = &phys.limits;
        let max_range = u64::from(lim.max_storage_buffer_range);
        let max_window_bytes =
            max_range.min(u64::from(batch.limits.window_triangles) * TRIANGLE_BYTES);
        let windows = plan_windows(
            count,
            max_window_bytes,
            lim.min_storage_buffer_offset_alignment,
        )?;
        // Refuse what cannot fit before allocating the triangles.
        check_scene_size(
            count,
            batch.bytes(),
            phys.max_memory_allocation_size,
            memory::heap_size(phys, Location::DeviceLocal),
        )?;
        let buffer = Buffer::with_data(
            device,
            triangles,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            &mut batch.submitter,
            "triangle buffer",
        )?;
        let descriptors = DescriptorPool::new(pipeline, windows.len() as u32)?;
        for (window, &set) in windows.iter().zip(&descriptors.sets) {
            let info = [vk::DescriptorBufferInfo::default()
                .buffer(buffer.raw)
                .offset(u64::from(window.base) * TRIANGLE_BYTES)
                .range(u64::from(window.count) * TRIANGLE_BYTES)];
            // The triangle offset is aligned (plan_windows).
            let triangles = vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(BINDING_TRIANGLES)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&info);
            batch.write_descriptors(set, &SHADER.batch, &[triangles]);
        }
        Ok(Brute {
            windows,
            descriptors,
            _triangles: buffer,
            pipeline: pipeline.clone(),
        })
    }
}

impl Acceleration for Brute {
    fn cast_batch(
        &mut self,
        batch: &mut Batch,
        loaded: &Loaded<'_>,
        out: &mut [Hit],
    ) -> Result<()> {
        let windows = &self.windows;
        cast_chunks(
            batch,
            &self.pipeline,
            loaded.count,
            windows,
            &self.descriptors.sets,
            |plan| Dispatch {
                mode: loaded.mode(),
                count: loaded.count,
                first: loaded.first_pixel(),
                tri_begin: plan.tri_begin,
                tri_end: plan.tri_end,
                init: u32::from(plan.init),
                tri_base: windows[plan.window].base,
                pad1: 0,
            },
        )?;
        batch.read_hits(out)
    }

    fn stats(&self, triangles: u64) -> SceneStats {
        SceneStats {
            accel: Accel::Brute,
            triangles,
            device_bytes: triangles * TRIANGLE_BYTES,
            bvh: None,
            retried_rays: 0,
        }
    }
}

/// Casts the `rays` rays loaded into `batch` by brute force over the triangles of
/// `windows` with `pipeline`, in the chunks and submissions of [`plan_batch`]: window `w`
/// is bound by `sets[w]`, and `push` gives a chunk's push constants. The nearest hits are
/// left in the batch's hit buffer.
pub fn cast_chunks<P: Pod>(
    batch: &mut Batch,
    pipeline: &Pipeline,
    rays: u32,
    windows: &[Window],
    sets: &[vk::DescriptorSet],
    push: impl Fn(&DispatchPlan) -> P,
) -> Result<()> {
    let plan = plan_batch(
        rays,
        windows,
        batch.limits.chunk_triangles,
        batch.limits.tests_per_submission,
    );
    let groups = [rays.div_ceil(WORKGROUP_SIZE), 1];
    for submission in &plan {
        batch.submitter.submit_and_wait(|rec| {
            let mut bound = None;
            for chunk in submission {
                match bound {
                    None => rec.bind(pipeline, sets[chunk.window]),
                    Some(w) if w != chunk.window => rec.bind_set(sets[chunk.window]),
                    Some(_) => {}
                }
                bound = Some(chunk.window);
                rec.dispatch(&push(chunk), groups);
            }
            Ok(())
        })?;
    }
    Ok(())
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

    fn check_plan(rays: u32, windows: &[Window], chunk: u32, budget: u64) {
        let plan = plan_batch(rays, windows, chunk, budget);
        let all: Vec<DispatchPlan> = plan.iter().flatten().copied().collect();
        let mut next = windows[0].base;
        for (i, d) in all.iter().enumerate() {
            assert_eq!(d.init, i == 0);
            assert_eq!(d.tri_begin, next, "triangles tested once, in order");
            assert!(d.tri_end > d.tri_begin);
            assert!(d.tri_end - d.tri_begin <= chunk);
            let w = windows[d.window];
            assert!(
                d.tri_begin >= w.base && d.tri_end <= w.end(),
                "dispatch inside its window"
            );
            next = d.tri_end;
        }
        assert_eq!(next, windows.last().unwrap().end());
        for s in &plan {
            let tests: u64 = s
                .iter()
                .map(|d| u64::from(rays) * u64::from(d.tri_end - d.tri_begin))
                .sum();
            assert!(
                tests <= budget || s.len() == 1,
                "{tests} tests in one submission"
            );
        }
    }

    #[test]
    fn plans_cover_all_triangles_within_limits() {
        let one = [Window {
            base: 0,
            count: 70_001,
        }];
        check_plan(1, &one, 16_384, 1 << 26);
        check_plan(262_144, &one, 16_384, 1 << 26);
        check_plan(1000, &one, 16_384, 1 << 26);
        check_plan(7, &[Window { base: 0, count: 5 }], 2, 3);
        let split = [
            Window {
                base: 0,
                count: 30_000,
            },
            Window {
                base: 30_000,
                count: 30_000,
            },
            Window {
                base: 60_000,
                count: 17,
            },
        ];
        check_plan(3, &split, 16_384, 1 << 26);
        check_plan(100_000, &split, 16_384, 1 << 26);
    }

    #[test]
    fn big_batches_use_small_chunks() {
        let plan = plan_batch(
            262_144,
            &[Window {
                base: 0,
                count: 70_000,
            }],
            16_384,
            1 << 26,
        );
        assert_eq!(plan[0].len(), 1);
        assert_eq!(plan[0][0].tri_end - plan[0][0].tri_begin, 256);
    }

    #[test]
    fn small_batches_pack_chunks_into_one_submission() {
        let plan = plan_batch(
            10,
            &[Window {
                base: 0,
                count: 70_000,
            }],
            16_384,
            1 << 26,
        );
        assert_eq!(plan.len(), 1);
        assert_eq!(plan[0].len(), 5);
    }

    #[test]
    fn push_constants_are_the_dispatch_struct() {
        let d = Dispatch {
            mode: 1,
            count: 2,
            first: 3,
            tri_begin: 4,
            tri_end: 5,
            init: 6,
            tri_base: 7,
            pad1: 8,
        };
        let bytes = bytemuck::bytes_of(&d);
        assert_eq!(&bytes[20..24], &6u32.to_ne_bytes());
        assert_eq!(&bytes[24..28], &7u32.to_ne_bytes());
    }

    #[test]
    fn embedded_spirv_loads() {
        assert_eq!(SHADER.words().unwrap()[0], 0x0723_0203);
    }
}
