//! Arbitrary rays that cannot reach the scene, answered on the host: the rays of a cast
//! that miss the scene's box (grown by more than the traversal's own margin) are misses
//! without a dispatch, and only the others are uploaded and traversed. For primary rays
//! around one object most rays leave this way, and the device then casts a shorter,
//! denser batch (the rays that missed would idle a SIMD lane beside the ones that hit).
//!
//! The test is conservative. The traversal's root test (shaders/pick_bvh.comp) relies on
//! every point the triangle test accepts lying inside the scene box grown by
//! `BVH_MARGIN * max(scene_extent, |o|_inf) * root_amp` (bvh.h), over t in the ray's
//! interval; the traversal itself culls with twice that margin. Here the box is grown by
//! four times it and the interval widened by 2^-19 of its ends; the float slab test's
//! rounding is under 2^-8 of the difference (RayCull::may_hit). A ray
//! with a NaN, an infinity or a zero direction is never culled: it is uploaded and traversed
//! (and re-cast by brute force) like every ray that may hit.

use rayon::prelude::*;

use crate::bvh::gpu::BVH_MARGIN;
use crate::bvh::Aabb;
use crate::error::{Error, Result};
use crate::gpu_types::{Hit, Ray};

/// VKPICK_CULL=auto|never (unset: auto): whether BVH scenes answer the rays that miss
/// their box on the host (never: every ray goes to the device, for benchmarks and tests).
pub fn enabled_from_env() -> Result<bool> {
    match std::env::var("VKPICK_CULL") {
        Err(_) => Ok(true),
        Ok(v) => match v.as_str() {
            "" | "auto" => Ok(true),
            "never" => Ok(false),
            other => Err(Error::InvalidArgument(format!(
                "VKPICK_CULL is {other:?}; expected auto or never"
            ))),
        },
    }
}

/// The scene bounds a ray must come near to hit anything.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayCull {
    lo: [f32; 3],
    hi: [f32; 3],
    extent: f32,
    /// The box's growth per unit of reach: 4 times the traversal's root margin,
    /// 2 * BVH_MARGIN * amp.
    grow: f32,
}

/// Rays per chunk of the parallel passes (one chunk's rays stay in cache between the check
/// and the copy).
const CHUNK: usize = 16 * 1024;

impl RayCull {
    /// The culling bounds of a scene with box `scene_box`, extent (largest |coordinate| of
    /// its vertices) `extent` and root amplification `amp`; None for an empty box.
    pub fn new(scene_box: &Aabb, extent: f32, amp: f32) -> Option<RayCull> {
        let (lo, hi) = (scene_box.lo, scene_box.hi);
        if !(0..3).all(|k| lo[k] <= hi[k]) || !extent.is_finite() || !amp.is_finite() {
            return None;
        }
        Some(RayCull {
            lo,
            hi,
            extent: extent.max(7.888609e-31), // the traversal's floor, 2^-100
            grow: 4.0 * 2.0 * BVH_MARGIN * amp.max(1.0),
        })
    }

    /// Whether `ray` may hit a triangle inside the box (true whenever in doubt).
    ///
    /// In float: each slab value `(plane - o) / d` takes four roundings of at most 2^-24
    /// each, so it is within 2^-21 * |plane - o| / |d| < 2^-20 * reach / |d| of the true one,
    /// while the
    /// box here is grown by 6 * 2^-16 * reach * amp more than the traversal's root test
    /// (reach = max(extent, |o|_inf) bounds |plane - o| / 2): a ray culled here misses
    /// the traversal's box by a wide margin. A slab value that is NaN (a zero direction
    /// component with the origin on a plane, or infinities) keeps the ray.
    pub fn may_hit(&self, ray: &Ray) -> bool {
        let o = [ray.origin[0], ray.origin[1], ray.origin[2]];
        let d = [ray.direction[0], ray.direction[1], ray.direction[2]];
        let (tmin, tmax) = (ray.origin[3], ray.direction[3]);
        let finite = o.iter().chain(&d).all(|v| v.is_finite());
        if !finite || d == [0.0; 3] || tmin.is_nan() || tmax.is_nan() {
            return true;
        }
        // The triangle test accepts only t > 0 (raytrace.h).
        let mut enter = if tmin > 0.0 {
            tmin * (1.0 - 1.0 / 524_288.0)
        } else {
            0.0
        };
        let mut exit = tmax + tmax.abs() * (1.0 / 524_288.0); // +inf stays +inf
        let reach = o.iter().fold(self.extent, |e, v| e.max(v.abs()));
        let grow = self.grow * reach;
        for k in 0..3 {
            let inv = 1.0 / d[k];
            let a = (self.lo[k] - grow - o[k]) * inv;
            let b = (self.hi[k] + grow - o[k]) * inv;
            if a.is_nan() || b.is_nan() {
                return true;
            }
            enter = enter.max(a.min(b));
            exit = exit.min(a.max(b));
        }
        enter <= exit
    }
}

/// The rays of a cast that may hit: per chunk of `CHUNK` rays, the indices (within the
/// chunk) it keeps, and the kept rays in order. A scene keeps one between casts: its
/// buffers are reused, since fresh memory costs a page fault per 4 KiB, about as much as
/// the pass that fills it.
#[derive(Default)]
pub struct Kept {
    chunks: Vec<Vec<u32>>,
    /// Where each chunk's kept rays start in `rays`.
    starts: Vec<usize>,
    /// How many rays were kept.
    count: usize,
    /// The kept rays, unless every ray was kept (then the cast's own rays are cast).
    rays: Vec<Ray>,
    /// The kept rays' answers, `slots` each ([`Kept::cast_parts`]).
    answers: Vec<Hit>,
}

impl Kept {
    /// Checks every ray for NaN (the error names the lowest such ray, as
    /// `checks::check_rays`) and keeps those `cull` says may hit, on every core.
    pub fn select(&mut self, rays: &[Ray], cull: &RayCull) -> Result<()> {
        let n_chunks = rays.len().div_ceil(CHUNK);
        self.chunks.resize_with(n_chunks, Vec::new);
        let checks: Vec<Result<()>> = rays
            .par_chunks(CHUNK)
            .zip(self.chunks.par_iter_mut())
            .enumerate()
            .map(|(j, (chunk, index))| {
                crate::checks::check_rays_from(j * CHUNK, chunk)?;
                index.clear();
                index.extend(
                    chunk
                        .iter()
                        .enumerate()
                        .filter(|(_, r)| cull.may_hit(r))
                        .map(|(i, _)| i as u32),
                );
                Ok(())
            })
            .collect();
        checks.into_iter().collect::<Result<Vec<()>>>()?;
        self.starts.clear();
        let mut at = 0;
        for index in &self.chunks {
            self.starts.push(at);
            at += index.len();
        }
        self.count = at;
        if at == rays.len() {
            self.rays.clear();
            return Ok(());
        }
        // Every kept ray is written below before it is read.
        self.rays.resize(at, Ray::default());
        let mut rest = &mut self.rays[..];
        let mut parts = Vec::with_capacity(n_chunks);
        for index in &self.chunks {
            let (part, tail) = rest.split_at_mut(index.len());
            parts.push(part);
            rest = tail;
        }
        parts
            .into_par_iter()
            .zip(self.chunks.par_iter())
            .enumerate()
            .for_each(|(j, (part, index))| {
                let chunk = &rays[j * CHUNK..];
                for (to, &i) in part.iter_mut().zip(index) {
                    *to = chunk[i as usize];
                }
            });
        Ok(())
    }

    /// How many rays were kept.
    pub fn len(&self) -> usize {
        self.count
    }

    /// The kept rays in order (none when every ray was kept), and room for their answers,
    /// `slots` each, for the cast to fill before [`Kept::scatter`].
    pub fn cast_parts(&mut self, slots: usize) -> (&[Ray], &mut [Hit]) {
        self.answers.resize(self.rays.len() * slots, Hit::MISS);
        (&self.rays, &mut self.answers)
    }

    /// Writes every ray's `slots` answers into `hits`: the kept rays' from the answers
    /// the cast wrote ([`Kept::cast_parts`]), misses for the rest.
    pub fn scatter(&self, slots: usize, hits: &mut [Hit]) {
        let answers = &self.answers;
        assert_eq!(
            answers.len(),
            self.len() * slots,
            "answers of the kept rays"
        );
        hits.par_chunks_mut(CHUNK * slots)
            .zip(self.chunks.par_iter().zip(self.starts.par_iter()))
            .for_each(|(out, (index, &start))| {
                out.fill(Hit::MISS);
                for (k, &i) in index.iter().enumerate() {
                    let (from, to) = ((start + k) * slots, i as usize * slots);
                    out[to..to + slots].copy_from_slice(&answers[from..from + slots]);
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f32; 3], d: [f32; 3], tmin: f32, tmax: f32) -> Ray {
        Ray {
            origin: [o[0], o[1], o[2], tmin],
            direction: [d[0], d[1], d[2], tmax],
        }
    }

    fn unit_box() -> RayCull {
        let b = Aabb {
            lo: [0.0, 0.0, 0.0],
            hi: [1.0, 1.0, 1.0],
        };
        RayCull::new(&b, 1.0, 1.0).unwrap()
    }

    #[test]
    fn rays_that_pass_the_box_are_kept_and_others_culled() {
        let c = unit_box();
        let inf = f32::INFINITY;
        // Straight through, from outside and from inside.
        assert!(c.may_hit(&ray([0.5, 0.5, -5.0], [0.0, 0.0, 1.0], 0.0, inf)));
        assert!(c.may_hit(&ray([0.5, 0.5, 0.5], [1.0, 2.0, 3.0], 0.0, inf)));
        // Pointing away, or stopped short by tmax, or starting past it by tmin.
        assert!(!c.may_hit(&ray([0.5, 0.5, -5.0], [0.0, 0.0, -1.0], 0.0, inf)));
        assert!(!c.may_hit(&ray([0.5, 0.5, -5.0], [0.0, 0.0, 1.0], 0.0, 4.9)));
        assert!(!c.may_hit(&ray([0.5, 0.5, -5.0], [0.0, 0.0, 1.0], 6.1, inf)));
        // Beside the box, parallel to a face.
        assert!(!c.may_hit(&ray([1.01, 0.5, -5.0], [0.0, 0.0, 1.0], 0.0, inf)));
        // Grazing a face within the margin is kept: 4 times the traversal's 2 * 2^-16 of
        // the larger of the extent and |o| (5 here).
        let g = 8.0 * BVH_MARGIN * 5.0;
        assert!(c.may_hit(&ray([1.0 + 0.9 * g, 0.5, -5.0], [0.0, 0.0, 1.0], 0.0, inf)));
        assert!(!c.may_hit(&ray([1.0 + 1.1 * g, 0.5, -5.0], [0.0, 0.0, 1.0], 0.0, inf)));
        // The grown box is entered at t = 5 - g: a tmax short of it by less than 2^-19
        // of it is kept, by more is culled.
        let entry = 5.0 - g;
        assert!(c.may_hit(&ray(
            [0.5, 0.5, -5.0],
            [0.0, 0.0, 1.0],
            0.0,
            entry * (1.0 - 1.0 / 1_048_576.0)
        )));
        assert!(!c.may_hit(&ray(
            [0.5, 0.5, -5.0],
            [0.0, 0.0, 1.0],
            0.0,
            entry * (1.0 - 1.0 / 131_072.0)
        )));
        // Whatever the traversal must see for itself is kept.
        for r in [
            ray([f32::NAN, 0.0, 0.0], [0.0, 0.0, 1.0], 0.0, inf),
            ray([inf, 0.0, 0.0], [0.0, 0.0, -1.0], 0.0, inf),
            ray([5.0, 5.0, 5.0], [0.0, 0.0, 0.0], 0.0, inf),
            ray([5.0, 5.0, 5.0], [1.0, 0.0, 0.0], f32::NAN, inf),
        ] {
            assert!(c.may_hit(&r), "{r:?}");
        }
        // The margin grows with the origin's distance, as the traversal's.
        let far = 1e6f32;
        let g = 8.0 * BVH_MARGIN * far;
        assert!(c.may_hit(&ray([1.0 + 0.9 * g, 0.5, -far], [0.0, 0.0, 1.0], 0.0, inf)));
        assert!(!c.may_hit(&ray([1.0 + 1.1 * g, 0.5, -far], [0.0, 0.0, 1.0], 0.0, inf)));
    }

    #[test]
    fn an_empty_box_culls_nothing() {
        assert!(RayCull::new(&Aabb::EMPTY, 1.0, 1.0).is_none());
    }

    #[test]
    fn select_and_scatter_keep_the_order_and_name_the_first_nan() {
        let c = unit_box();
        let n = 3 * CHUNK + 17;
        let rays: Vec<Ray> = (0..n)
            .map(|i| {
                let d = if i % 3 == 0 { 1.0 } else { -1.0 };
                ray([0.5, 0.5, -5.0], [0.0, 0.0, d], 0.0, f32::INFINITY)
            })
            .collect();
        let mut kept = Kept::default();
        // Twice, the second time with buffers already grown.
        kept.select(&rays[..CHUNK + 3], &c).unwrap();
        kept.select(&rays, &c).unwrap();
        assert_eq!(kept.len(), n.div_ceil(3));
        let count = kept.len();
        // Answer kept ray k with prim k, two slots each.
        let (list, answers) = kept.cast_parts(2);
        assert!(list.iter().all(|r| r.direction[2] == 1.0));
        assert_eq!((list.len(), answers.len()), (count, count * 2));
        for (j, h) in answers.iter_mut().enumerate() {
            *h = Hit {
                t: 1.0,
                prim: (j / 2) as i32,
                a: (j % 2) as f32,
                b: 0.0,
            };
        }
        let mut hits = vec![
            Hit {
                t: 0.0,
                prim: 7,
                a: 0.0,
                b: 0.0
            };
            n * 2
        ];
        kept.scatter(2, &mut hits);
        for i in 0..n {
            for s in 0..2 {
                let h = hits[2 * i + s];
                if i % 3 == 0 {
                    assert_eq!((h.prim, h.a), ((i / 3) as i32, s as f32), "ray {i}");
                } else {
                    assert_eq!(h, Hit::MISS, "ray {i}");
                }
            }
        }
        let mut bad = rays.clone();
        bad[2 * CHUNK + 5].direction[1] = f32::NAN;
        bad[3 * CHUNK + 1].origin[0] = f32::NAN;
        let e = kept.select(&bad, &c).err().unwrap();
        let first = 2 * CHUNK + 5;
        assert!(
            e.to_string()
                .contains(&format!("ray {first}.direction[1] is NaN")),
            "{e}"
        );
    }
}
