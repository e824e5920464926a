//! The acceleration structure: a binned SAH BVH built on the host over both cores
//! (builder.rs, which sees only boxes), converted to a 4-wide GPU node format
//! (layout.rs, format in shaders/shared/bvh.h, mirrored in gpu.rs) that
//! shaders/pick_bvh.comp traverses. See docs/architecture.md, "The BVH".

mod aabb;
pub mod builder;
pub mod gpu;
pub mod layout;
mod parallel;

pub use aabb::Aabb;
pub use builder::{build, BuildConfig, Bvh2};
pub use layout::GpuBvh;

use crate::error::Result;
use crate::gpu_types::Triangle;

/// The box of a triangle's three vertices (exact).
pub fn triangle_box(t: &Triangle) -> Aabb {
    Aabb::of_points(&[
        [t.v0[0], t.v0[1], t.v0[2]],
        [t.v1[0], t.v1[1], t.v1[2]],
        [t.v2[0], t.v2[1], t.v2[2]],
    ])
}

/// How much the watertight test's reach exceeds a triangle near its corners:
/// 2 / sin(smallest angle), at least 2 (see BVH_MARGIN in shaders/shared/bvh.h). The sine
/// at a corner is |e x f| / (|e| |f|) for the two edges e, f that meet there, and |e x f|
/// is twice the area at every corner, so the smallest sine is at the corner between the
/// two longest edges: 2 / sin = 2 |e| |f| / |e x f|, one square root. Computed in double
/// precision; capped so the shader's products stay finite (a triangle without area, or
/// with a non-finite vertex, gets the cap).
pub fn amplification(t: &Triangle) -> f32 {
    let p = [t.v0, t.v1, t.v2].map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]);
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3]| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    let e = [sub(p[1], p[0]), sub(p[2], p[1]), sub(p[0], p[2])];
    let c = [
        e[0][1] * e[2][2] - e[0][2] * e[2][1],
        e[0][2] * e[2][0] - e[0][0] * e[2][2],
        e[0][0] * e[2][1] - e[0][1] * e[2][0],
    ];
    let [l0, l1, l2] = e.map(dot);
    // The product of the two largest squared lengths.
    let longest2 = (l0 * l1).max(l1 * l2).max(l2 * l0);
    let r = 2.0 * (longest2 / dot(c)).sqrt();
    if r.is_nan() {
        1e30
    } else {
        r.clamp(2.0, 1e30) as f32
    }
}

/// Builds the GPU BVH of `triangles`. Zero-area triangles (v0.w == 0) are left out: they
/// never hit. Leaves report the original triangle indices.
///
/// When at least half the triangles pair up with a neighbour in the order (`pair_up`: mesh
/// triangles that share an edge often stand next to each other, as the two halves of a
/// quad do), the builder works on the groups, about half as many primitives, with leaves
/// of half as many groups, so a leaf still holds at most `cfg.max_leaf` triangles and a
/// pair never straddles two leaves. Measured on a generated 1M-triangle scene of such
/// quads: the build 1.45x faster, the traversal within 1%.
pub fn build_bvh(triangles: &[Triangle], cfg: &BuildConfig) -> Result<GpuBvh> {
    // Below PARALLEL_MIN triangles the pool is not started (with_pool).
    parallel::with_pool(builder::threads(cfg), triangles.len(), |par| {
        let (mut groups, mut boxes) = pair_up(triangles, par);
        let pairs = groups
            .iter()
            .filter(|g| g[1] != layout::NO_TRIANGLE)
            .count();
        let mut group_cfg = cfg.clone();
        if cfg.max_leaf >= 2 && 2 * (2 * pairs) >= groups.len() + pairs {
            // At least half the triangles are in pairs: build over the groups.
            group_cfg.max_leaf = cfg.max_leaf / 2;
        } else {
            // Every triangle alone, in the same order.
            groups = groups
                .iter()
                .flat_map(|&[a, b]| [a, b])
                .filter(|&t| t != layout::NO_TRIANGLE)
                .map(|t| [t, layout::NO_TRIANGLE])
                .collect();
            boxes = parallel::map(par, &groups, |g| triangle_box(&triangles[g[0] as usize]));
        }
        let amp_of = |&[a, b]: &[u32; 2]| {
            let amp = |i: u32| amplification(&triangles[i as usize]);
            if b == layout::NO_TRIANGLE {
                amp(a)
            } else {
                amp(a).max(amp(b))
            }
        };
        // The amplifications are only needed by the layout, so they are computed beside the
        // build (a worker takes them while the other builds).
        let (bvh, amps) = parallel::join(
            par,
            || builder::build_with(groups.len(), &group_cfg, |g| boxes[g]),
            || parallel::map(par, &groups, amp_of),
        );
        drop(boxes);
        layout::layout(&bvh, &groups, &amps, triangles, par)
    })
}

/// The triangles with area (v0.w != 0), in order, grouped into neighbouring pairs where
/// the two boxes fit together: the half area of their union is at most the sum of theirs
/// (two triangles sharing an edge nearly always pass; two from different parts of a mesh
/// do not). The rest stay alone, as [id, NO_TRIANGLE]. Returns the groups and their boxes.
/// Runs on chunks of the triangles in parallel when `par`; pairs never cross a chunk
/// boundary, so the result depends on the chunk size only.
pub(crate) fn pair_up(triangles: &[Triangle], par: bool) -> (Vec<[u32; 2]>, Vec<Aabb>) {
    const CHUNK: u32 = 1 << 16;
    let chunk = |&start: &u32| -> (Vec<[u32; 2]>, Vec<Aabb>) {
        let end = (start + CHUNK).min(triangles.len() as u32);
        let mut groups = Vec::with_capacity((end - start) as usize / 2 + 1);
        let mut boxes = Vec::with_capacity((end - start) as usize / 2 + 1);
        let mut out = |g: [u32; 2], b: Aabb| {
            groups.push(g);
            boxes.push(b);
        };
        let mut pending: Option<(u32, Aabb)> = None;
        for i in start..end {
            let t = &triangles[i as usize];
            if t.v0[3] == 0.0 {
                continue;
            }
            let b = triangle_box(t);
            match pending.take() {
                None => pending = Some((i, b)),
                Some((a, ba)) => {
                    let mut u = ba;
                    u.grow(&b);
                    if u.half_area() <= ba.half_area() + b.half_area() {
                        out([a, i], u);
                    } else {
                        out([a, layout::NO_TRIANGLE], ba);
                        pending = Some((i, b));
                    }
                }
            }
        }
        if let Some((a, ba)) = pending {
            out([a, layout::NO_TRIANGLE], ba);
        }
        (groups, boxes)
    };
    let starts: Vec<u32> = (0..triangles.len() as u32)
        .step_by(CHUNK as usize)
        .collect();
    let parts = parallel::map(par, &starts, chunk);
    let groups: Vec<&[[u32; 2]]> = parts.iter().map(|p| p.0.as_slice()).collect();
    let boxes: Vec<&[Aabb]> = parts.iter().map(|p| p.1.as_slice()).collect();
    (groups.concat(), boxes.concat())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Triangle {
        let w = |v: [f32; 3]| [v[0], v[1], v[2], 1.0];
        Triangle {
            v0: w(a),
            v1: w(b),
            v2: w(c),
        }
    }

    /// 2 / sin of the smallest angle, corner by corner: sin = |e x f| / (|e| |f|) of the
    /// two edges at each corner, each from its own cross product.
    fn per_corner(t: &Triangle) -> f64 {
        let p = [t.v0, t.v1, t.v2].map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]);
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        (0..3)
            .map(|k| {
                let (e, f) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
                2.0 / (norm(cross(e, f)) / (norm(e) * norm(f)))
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn amplification_is_two_over_the_sine_of_the_smallest_angle() {
        let cases = [
            tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.75f32.sqrt(), 0.0]), // equilateral
            tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),            // right isosceles
            tri([3.0, -1.0, 2.0], [4.0, 5.0, -2.0], [-1.0, 0.5, 7.0]),
            tri([0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [50.0, 0.01, 0.0]), // needle
            tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1000.0, 0.001, 0.0]), // obtuse sliver
        ];
        for t in &cases {
            let want = per_corner(t);
            let got = f64::from(amplification(t));
            assert!(
                (got - want).abs() <= 1e-4 * want,
                "{t:?}: {got} against {want}"
            );
        }
        assert!(
            (f64::from(amplification(&cases[0])) - 2.0 / 60f64.to_radians().sin()).abs() < 1e-6
        );
    }

    #[test]
    fn pairs_cover_every_triangle_with_area_once_in_order() {
        // More than two chunks of a quad grid, with zero-area triangles among them.
        let tris = crate::bvh::layout::tests::quad_grid(400, 200);
        let (groups, boxes) = pair_up(&tris, false);
        let flat: Vec<u32> = groups
            .iter()
            .flat_map(|&[a, b]| [a, b])
            .filter(|&t| t != layout::NO_TRIANGLE)
            .collect();
        let hittable: Vec<u32> = (0..tris.len() as u32)
            .filter(|&i| tris[i as usize].v0[3] != 0.0)
            .collect();
        assert_eq!(flat, hittable);
        for (g, b) in groups.iter().zip(&boxes) {
            let mut want = triangle_box(&tris[g[0] as usize]);
            if g[1] != layout::NO_TRIANGLE {
                want.grow(&triangle_box(&tris[g[1] as usize]));
            }
            assert_eq!(*b, want);
        }
        let (pg, pb) = pair_up(&tris, true);
        assert_eq!(pg, groups, "the same pairs on the workers");
        assert_eq!(pb, boxes);
    }

    #[test]
    fn amplification_caps_degenerate_and_non_finite_triangles() {
        let flat = tri([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]);
        assert_eq!(amplification(&flat), 1e30);
        let point = tri([1.0; 3], [1.0; 3], [1.0; 3]);
        assert_eq!(amplification(&point), 1e30);
        let inf = tri([0.0; 3], [f32::INFINITY, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(amplification(&inf), 1e30);
        let nan = tri([0.0; 3], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(amplification(&nan), 1e30);
    }
}
