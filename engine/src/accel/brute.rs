//! Brute force, the oracle: every ray against every triangle (the pick shader's brute
//! mode, shaders/pick_bvh.comp with `brute = 1`).
//!
//! The hittable triangles live in one device-local buffer in the BVH's triangle format
//! (three RGBA32UI texels, the original index in v0's w; zero-area ones are left out), in
//! index order, read through uniform texel buffers. A texel binding covers at most
//! maxTexelBufferElements texels (2^27 on lavapipe, at least 65,536 anywhere), so a larger
//! mesh is bound as several triangle WINDOWS of that buffer, each with its own descriptor
//! set; the shader reads triangle j at j - tri_base of its window and reports its original
//! index.
//!
//! A batch is cast in chunks of triangles per dispatch and dispatches per submission
//! ([`plan_batch`], see limits.rs for why); [`cast_chunks`] records and submits that plan,
//! for this scene and for the BVH's brute-force re-cast of the rays its traversal gave up
//! on.

use std::sync::Arc;

use ash::vk;

use super::{texel_write, Accel, Acceleration, SceneStats, TexelView, PICK};
use crate::batch::{Batch, BatchCast};
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_NODES, BVH_BINDING_TRIANGLES, BVH_MAX_ITERATIONS, BVH_TRI_TEXELS,
};
use crate::bvh::layout::triangle_texels;
use crate::error::{Error, Result};
use crate::gpu_types::{Hit, Triangle, QUERY_HITS, WORKGROUP_SIZE};
use crate::vulkan::memory::{self, Buffer, Location};
use crate::vulkan::pipeline::{DescriptorPool, Pipeline};

const MIB: f64 = 1024.0 * 1024.0;
/// Device bytes of one triangle: BVH_TRI_TEXELS texels of 16 bytes, as a Triangle's.
const TRIANGLE_BYTES: u64 = BVH_TRI_TEXELS as u64 * 16;
const _: () = assert!(TRIANGLE_BYTES == size_of::<Triangle>() as u64);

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
/// multiples of `offset_alignment` (minTexelBufferOffsetAlignment).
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
             to {alignment} bytes; the texel binding limit is {max_window_bytes} bytes",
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
    /// Triangles on the device (the hittable ones).
    hittable: u32,
    // Field order is drop order: the sets and views go before the buffer they name.
    descriptors: DescriptorPool,
    _views: Vec<TexelView>,
    triangle_buffer: Buffer,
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
        // Refuse what cannot fit before building the texels.
        check_scene_size(
            count,
            batch.bytes(),
            phys.max_memory_allocation_size,
            memory::heap_size(phys, Location::DeviceLocal),
        )?;
        let texels: Vec<[u32; 4]> = (0..count)
            .filter(|&k| triangles[k as usize].v0[3] != 0.0)
            .flat_map(|k| triangle_texels(triangles, k))
            .collect();
        let hittable = (texels.len() / BVH_TRI_TEXELS as usize) as u32;
        let max_texels = u64::from(lim.max_texel_buffer_elements);
        let max_window_bytes = (max_texels / u64::from(BVH_TRI_TEXELS) * TRIANGLE_BYTES)
            .min(u64::from(batch.limits.window_triangles) * TRIANGLE_BYTES);
        let mut windows = plan_windows(
            hittable,
            max_window_bytes,
            lim.min_texel_buffer_offset_alignment,
        )?;
        if windows.is_empty() {
            // No triangle can be hit: nothing is dispatched, but the set stays complete.
            windows.push(Window { base: 0, count: 0 });
        }
        let buffer = Buffer::with_data(
            device,
            &texels,
            vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
            &mut batch.submitter,
            "triangle buffer",
        )?;
        drop(texels);
        let descriptors = DescriptorPool::new(pipeline, windows.len() as u32)?;
        let mut views = Vec::with_capacity(windows.len());
        for (window, &set) in windows.iter().zip(&descriptors.sets) {
            let texel = |k: u32| u64::from(k) * u64::from(BVH_TRI_TEXELS);
            // The window's offset is aligned (plan_windows).
            let view = TexelView::new(
                device,
                &buffer,
                texel(window.base),
                texel(window.count),
                "triangle window",
            )?;
            // Brute force reads no nodes; the triangle view fills their binding.
            let v = [view.raw];
            batch.write_descriptors(
                set,
                &PICK.batch,
                &[
                    texel_write(set, BVH_BINDING_NODES, &v),
                    texel_write(set, BVH_BINDING_TRIANGLES, &v),
                ],
            );
            views.push(view);
        }
        Ok(Brute {
            windows,
            hittable,
            descriptors,
            _views: views,
            triangle_buffer: buffer,
            pipeline: pipeline.clone(),
        })
    }
}

impl Acceleration for Brute {
    fn cast_batch(&mut self, cast: BatchCast<'_, '_>) -> Result<()> {
        let BatchCast { batch, loaded, out } = cast;
        if self.hittable == 0 {
            out.fill(Hit::MISS);
            return Ok(());
        }
        cast_chunks(
            batch,
            &self.pipeline,
            &self.windows,
            &self.descriptors.sets,
            BvhDispatch {
                mode: loaded.mode(),
                count: loaded.count,
                first: loaded.first_pixel(),
                query: loaded.query.kind(),
                slots: loaded.query.slots(),
                ..BvhDispatch::default()
            },
        )?;
        batch.read_hits(out)
    }

    fn stats(&self, triangles: u64) -> SceneStats {
        SceneStats {
            accel: Accel::Brute,
            triangles,
            device_bytes: u64::from(self.hittable) * TRIANGLE_BYTES,
            bvh: None,
            retried_rays: 0,
            tile_frames: 0,
            staged: self.triangle_buffer.staged(),
            non_coherent: false,
            instances: 0,
            exhaustive_instances: 0,
        }
    }
}

/// Triangles one dispatch may test per ray for a query with `slots` hit slots: a hits
/// query's insertions move up to `slots` hits each, in loop iterations that count against
/// llvmpipe's total like the triangle loop's (limits.rs), as do the slots' first fill or
/// scan. `chunk` is the nearest query's.
pub fn chunk_for(chunk: u32, query: u32, slots: u32) -> u32 {
    if query != QUERY_HITS {
        return chunk;
    }
    let budget = BVH_MAX_ITERATIONS.saturating_sub(slots);
    (budget / (slots + 1)).clamp(1, chunk.max(1))
}

/// Casts the `base.count` rays loaded into `batch` by brute force over the triangles of
/// `windows` with the pick pipeline, in the chunks and submissions of [`plan_batch`]:
/// window `w` is bound by `sets[w]`, and each chunk's push constants are `base` (the
/// batch's mode, count and first pixel) with the chunk's brute-force fields. The nearest
/// hits are left in the batch's hit buffer.
pub fn cast_chunks(
    batch: &mut Batch,
    pipeline: &Pipeline,
    windows: &[Window],
    sets: &[vk::DescriptorSet],
    base: BvhDispatch,
) -> Result<()> {
    let rays = base.count;
    let plan = plan_batch(
        rays,
        windows,
        chunk_for(batch.limits.chunk_triangles, base.query, base.slots),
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
                let push = BvhDispatch {
                    brute: 1,
                    tri_begin: chunk.tri_begin,
                    tri_end: chunk.tri_end,
                    init: u32::from(chunk.init),
                    tri_base: windows[chunk.window].base,
                    ..base
                };
                rec.dispatch(&push, groups);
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
    fn embedded_spirv_loads() {
        assert_eq!(PICK.words().unwrap()[0], 0x0723_0203);
    }
}
