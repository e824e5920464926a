//! Casting rays against a scene: argument checks, the plan of batches, chunks and
//! submissions, and recording/submitting it.
//!
//! llvmpipe silently ends a shader invocation's loops after 65,535 iterations in total, so
//! a dispatch tests at most `chunk_triangles` (16,384) triangles per ray; the best hit so
//! far stays in the hit buffer between the chunks of a batch. Submissions are kept to about
//! `tests_per_submission` ray-triangle tests so none runs for long on a CPU device, and
//! every fence wait is bounded.

use std::time::Duration;

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu_types::{
    Dispatch, Hit, Ray, View, MODE_FRAME, MODE_PIXELS, MODE_RAYS, WORKGROUP_SIZE,
};
use crate::scene::{SceneResources, Window};

/// How casting splits its work. The defaults suit every device; tests lower them to reach
/// the multi-batch and multi-window paths with small inputs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limits {
    /// Rays per batch (further capped by the device's binding and dispatch limits).
    pub batch_rays: u32,
    /// Triangles one dispatch tests per ray (at most 16,384, see above).
    pub chunk_triangles: u32,
    /// Ray-triangle tests one submission aims not to exceed.
    pub tests_per_submission: u64,
    /// Triangles per descriptor window (further capped by maxStorageBufferRange).
    pub window_triangles: u32,
    /// How long to wait for one submission before giving up with `Error::Timeout`.
    pub fence_timeout: Duration,
}

/// The most triangles one dispatch may test per ray (see the module comment).
pub const MAX_CHUNK_TRIANGLES: u32 = 16_384;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            batch_rays: 256 * 1024,
            chunk_triangles: MAX_CHUNK_TRIANGLES,
            tests_per_submission: 1 << 26,
            window_triangles: u32::MAX,
            fence_timeout: Duration::from_secs(30),
        }
    }
}

impl Limits {
    pub fn check(&self) -> Result<()> {
        if self.batch_rays == 0 || self.tests_per_submission == 0 || self.window_triangles == 0 {
            return Err(Error::InvalidArgument(format!(
                "casting limits must be positive: {self:?}"
            )));
        }
        if self.chunk_triangles == 0 || self.chunk_triangles > MAX_CHUNK_TRIANGLES {
            return Err(Error::InvalidArgument(format!(
                "chunk_triangles must be 1..={MAX_CHUNK_TRIANGLES}, not {}",
                self.chunk_triangles
            )));
        }
        Ok(())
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

/// What a cast reads its rays from.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    Pixels(&'a [[u32; 2]]),
    Frame { first: u32 },
    Rays(&'a [Ray]),
}

fn check_floats(what: &str, names: &[&str], values: &[[f32; 4]]) -> Result<()> {
    for (name, v) in names.iter().zip(values) {
        if let Some(i) = v.iter().position(|x| x.is_nan()) {
            return Err(Error::InvalidArgument(format!("{what}.{name}[{i}] is NaN")));
        }
    }
    Ok(())
}

pub fn check_view(view: &View) -> Result<()> {
    check_floats(
        "view",
        &["eye", "x", "y", "z", "frustum", "depth"],
        &[view.eye, view.x, view.y, view.z, view.frustum, view.depth],
    )?;
    let [w, h, ..] = view.size;
    if w == 0 || h == 0 {
        return Err(Error::InvalidArgument(format!(
            "view size is {w}x{h}; width and height must be positive"
        )));
    }
    Ok(())
}

pub fn check_pixels(view: &View, pixels: &[[u32; 2]]) -> Result<()> {
    let [w, h, ..] = view.size;
    match pixels.iter().position(|&[x, y]| x >= w || y >= h) {
        Some(i) => Err(Error::InvalidArgument(format!(
            "pixel {i} is ({}, {}), outside the {w}x{h} view",
            pixels[i][0], pixels[i][1]
        ))),
        None => Ok(()),
    }
}

pub fn check_frame(view: &View, first: u32, count: usize) -> Result<()> {
    let [w, h, ..] = view.size;
    let pixels = u64::from(w) * u64::from(h);
    let end = u64::from(first) + count as u64;
    if end > pixels {
        return Err(Error::InvalidArgument(format!(
            "frame pixels {first}..{end} reach beyond the {w}x{h} view ({pixels} pixels)"
        )));
    }
    // The shader indexes frame pixels with a 32-bit uint.
    if end > 1 << 32 {
        return Err(Error::InvalidArgument(format!(
            "frame pixels {first}..{end} go past pixel index 2^32 - 1"
        )));
    }
    Ok(())
}

pub fn check_rays(rays: &[Ray]) -> Result<()> {
    for (i, r) in rays.iter().enumerate() {
        check_floats(
            &format!("ray {i}"),
            &["origin", "direction"],
            &[r.origin, r.direction],
        )?;
    }
    Ok(())
}

/// Casts every ray of `source` (hits.len() of them) and writes the nearest hits.
/// Arguments must have been checked (check_*).
pub fn cast(
    res: &mut SceneResources,
    view: Option<&View>,
    source: Source<'_>,
    hits: &mut [Hit],
) -> Result<()> {
    let timeout = res.limits.fence_timeout;
    if res.pending {
        // An earlier wait timed out; the GPU may still use the buffers.
        res.fence.wait_and_reset(timeout)?;
        res.pending = false;
    }
    if hits.is_empty() {
        return Ok(());
    }
    if let Some(view) = view {
        res.view.write(0, std::slice::from_ref(view))?;
    }
    let (mode, first) = match source {
        Source::Pixels(_) => (MODE_PIXELS, 0),
        Source::Frame { first } => (MODE_FRAME, first),
        Source::Rays(_) => (MODE_RAYS, 0),
    };
    let capacity = res.batch_capacity as usize;
    let mut start = 0usize;
    while start < hits.len() {
        let n = capacity.min(hits.len() - start);
        match source {
            Source::Pixels(pixels) => res.pixels.write(0, &pixels[start..start + n])?,
            Source::Rays(rays) => res.rays.write(0, &rays[start..start + n])?,
            Source::Frame { .. } => {}
        }
        let batch = Batch {
            mode,
            count: n as u32,
            // check_frame keeps first + start below 2^32.
            first: first.wrapping_add(start as u32),
        };
        let plan = plan_batch(
            batch.count,
            &res.windows,
            res.limits.chunk_triangles,
            res.limits.tests_per_submission,
        );
        for (i, submission) in plan.iter().enumerate() {
            record(res, &batch, submission, i + 1 == plan.len())?;
            res.device.submit(res.commands.buffer, res.fence.raw)?;
            res.pending = true;
            res.fence.wait_and_reset(timeout)?;
            res.pending = false;
        }
        res.hits.read(&mut hits[start..start + n])?;
        start += n;
    }
    Ok(())
}

struct Batch {
    mode: u32,
    count: u32,
    first: u32,
}

fn push_constant_bytes(d: &Dispatch) -> [u8; 32] {
    let fields = [
        d.mode,
        d.count,
        d.first,
        d.tri_begin,
        d.tri_end,
        d.init,
        d.tri_base,
        d.pad1,
    ];
    let mut bytes = [0u8; 32];
    for (chunk, field) in bytes.chunks_exact_mut(4).zip(fields) {
        chunk.copy_from_slice(&field.to_ne_bytes());
    }
    bytes
}

fn record(
    res: &SceneResources,
    batch: &Batch,
    dispatches: &[DispatchPlan],
    last: bool,
) -> Result<()> {
    let d = &res.device.raw;
    let cb = res.commands.buffer;
    let pipeline = &res.pipeline;
    let groups = batch.count.div_ceil(WORKGROUP_SIZE);
    // The hit buffer is read-modify-written by every chunk of a batch.
    let chunk_barrier = [vk::MemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::SHADER_WRITE)
        .dst_access_mask(vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE)];
    // SAFETY: the command buffer is not in use (its last submission's fence was waited
    // for), and every handle recorded belongs to this scene's device and is alive.
    unsafe {
        res.commands.begin()?;
        d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        let mut bound = None;
        for plan in dispatches {
            if bound != Some(plan.window) {
                d.cmd_bind_descriptor_sets(
                    cb,
                    vk::PipelineBindPoint::COMPUTE,
                    pipeline.layout,
                    0,
                    &[res.descriptors.sets[plan.window]],
                    &[],
                );
                bound = Some(plan.window);
            }
            // Also before a submission's first dispatch: it orders this batch after the
            // previous submission's accesses to the hit buffer.
            d.cmd_pipeline_barrier(
                cb,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::DependencyFlags::empty(),
                &chunk_barrier,
                &[],
                &[],
            );
            let push = Dispatch {
                mode: batch.mode,
                count: batch.count,
                first: batch.first,
                tri_begin: plan.tri_begin,
                tri_end: plan.tri_end,
                init: u32::from(plan.init),
                tri_base: res.windows[plan.window].base,
                pad1: 0,
            };
            d.cmd_push_constants(
                cb,
                pipeline.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                &push_constant_bytes(&push),
            );
            d.cmd_dispatch(cb, groups, 1, 1);
        }
        res.commands.end(last)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let bytes = push_constant_bytes(&d);
        assert_eq!(&bytes[20..24], &6u32.to_ne_bytes());
        assert_eq!(&bytes[24..28], &7u32.to_ne_bytes());
    }

    fn view(w: u32, h: u32) -> View {
        View {
            size: [w, h, 0, 0],
            ..View::default()
        }
    }

    #[test]
    fn argument_checks_name_the_bad_value() {
        let mut v = view(4, 3);
        v.frustum[2] = f32::NAN;
        let e = check_view(&v).unwrap_err();
        assert_eq!(e, Error::InvalidArgument("view.frustum[2] is NaN".into()));
        let e = check_view(&view(0, 3)).unwrap_err();
        assert!(e.to_string().contains("0x3"), "{e}");
        let e = check_pixels(&view(4, 3), &[[0, 0], [3, 2], [1, 3]]).unwrap_err();
        assert!(
            e.to_string()
                .contains("pixel 2 is (1, 3), outside the 4x3 view"),
            "{e}"
        );
        assert!(check_frame(&view(4, 3), 10, 2).is_ok());
        let e = check_frame(&view(4, 3), 10, 3).unwrap_err();
        assert!(e.to_string().contains("10..13"), "{e}");
        let mut r = Ray::default();
        r.direction[3] = f32::NAN;
        let e = check_rays(&[Ray::default(), r]).unwrap_err();
        assert!(e.to_string().contains("ray 1.direction[3] is NaN"), "{e}");
        assert!(check_frame(&view(u32::MAX, u32::MAX), u32::MAX, 2).is_err());
    }
}
