//! The acceleration structure: a binned SAH BVH built on the host over both cores
//! (builder.rs, which sees only boxes), converted to a 4-wide GPU node format
//! (layout.rs, format in shaders/shared/bvh.h, mirrored in gpu.rs) that
//! shaders/pick_bvh.comp traverses. See docs/architecture.md, "The BVH".

mod aabb;
mod bins;
pub mod builder;
pub mod gpu;
pub mod layout;
mod parallel;
pub mod top;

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
/// Mesh triangles that share an edge often stand next to each other in the order, as the
/// two halves of a quad and neighbouring quads of a strip do. When at least half the
/// triangles pair up with their neighbour, the builder works on groups (`group_up`):
/// pairs, or, from QUADS_MIN triangles on and where at least half the triangles are also
/// in pairs of pairs, groups of up to four, with leaves of as many groups as keep a leaf
/// within `cfg.max_leaf` triangles. A group never straddles two leaves; the builder sees a
/// half or a quarter of the primitives.
pub fn build_bvh(triangles: &[Triangle], cfg: &BuildConfig) -> Result<GpuBvh> {
    use layout::{group_size, Group, NO_TRIANGLE as NO};
    // Below PARALLEL_MIN triangles the pool is not started (with_pool).
    parallel::with_pool(builder::threads(cfg), triangles.len(), |par| {
        let (quads, quad_boxes) = group_up(triangles, par);
        let total: usize = quads.iter().map(group_size).sum();
        // How many triangles are in groups of exactly k.
        let in_size = |k: usize| k * quads.iter().filter(|g| group_size(g) == k).count();
        let mut group_cfg = cfg.clone();
        let (groups, boxes) = if cfg.max_leaf >= 4 && total >= QUADS_MIN && 2 * in_size(4) >= total
        {
            group_cfg.max_leaf = cfg.max_leaf / 4;
            (quads, quad_boxes)
        } else if cfg.max_leaf >= 2 && 2 * (in_size(4) + in_size(2)) >= total {
            group_cfg.max_leaf = cfg.max_leaf / 2;
            split_groups(&quads, &quad_boxes, 2, triangles, par)
        } else {
            split_groups(&quads, &quad_boxes, 1, triangles, par)
        };
        let amp_of = |g: &Group| {
            g.iter()
                .filter(|&&t| t != NO)
                .map(|&t| amplification(&triangles[t as usize]))
                .fold(0.0, f32::max)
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

/// `groups` (boxes `boxes`) with every group of more than `k` triangles split into groups
/// of `k` (k = 1 or 2), in the same order; the boxes of the groups left whole are kept, the
/// others' made from their triangles.
fn split_groups(
    groups: &[layout::Group],
    boxes: &[Aabb],
    k: usize,
    triangles: &[Triangle],
    par: bool,
) -> (Vec<layout::Group>, Vec<Aabb>) {
    use layout::{group_size, NO_TRIANGLE as NO};
    // (group, its box when it stays whole)
    let mut parts: Vec<(layout::Group, Option<Aabb>)> = Vec::with_capacity(groups.len());
    for (g, b) in groups.iter().zip(boxes) {
        let n = group_size(g);
        if n <= k {
            parts.push((*g, Some(*b)));
            continue;
        }
        for piece in g[..n].chunks(k) {
            let mut part = [NO; 4];
            part[..piece.len()].copy_from_slice(piece);
            parts.push((part, None));
        }
    }
    let boxes = parallel::map(par, &parts, |(g, b)| {
        b.unwrap_or_else(|| {
            let mut bx = Aabb::EMPTY;
            for &t in g.iter().filter(|&&t| t != NO) {
                bx.grow(&triangle_box(&triangles[t as usize]));
            }
            bx
        })
    });
    (parts.into_iter().map(|(g, _)| g).collect(), boxes)
}

/// From this many triangles on the build may work on groups of four: it is where build
/// time counts most, and leaves of two neighbouring quads cost the traversal 3-5% on the
/// generated scenes and 17% on the room of large quads (builtin:room), against pairs.
pub(crate) const QUADS_MIN: usize = 1 << 19;

/// Whether two neighbouring boxes fit together: the half area of their union is at most
/// the sum of theirs (two triangles sharing an edge nearly always pass; two from different
/// parts of a mesh do not). Returns the union when they do.
fn fits(a: &Aabb, b: &Aabb) -> Option<Aabb> {
    let mut u = *a;
    u.grow(b);
    (u.half_area() <= a.half_area() + b.half_area()).then_some(u)
}

/// The triangles with area (v0.w != 0), in order, in groups: neighbouring triangles whose
/// boxes fit together (`fits`) make a pair, and neighbouring pairs whose boxes fit
/// together a group of four; the rest stay in pairs or alone. Returns the groups (entries
/// first, NO_TRIANGLE after) and their boxes, in the order of the triangles. Runs on
/// chunks of the triangles in parallel when `par`; groups never cross a chunk, so the
/// result depends on the chunk size only.
pub(crate) fn group_up(triangles: &[Triangle], par: bool) -> (Vec<layout::Group>, Vec<Aabb>) {
    use layout::NO_TRIANGLE as NO;
    const CHUNK: usize = 1 << 16;
    let n = triangles.len();
    let chunk = |&start: &usize| -> (Vec<layout::Group>, Vec<Aabb>) {
        let mut groups = Vec::with_capacity(CHUNK / 4 + 2);
        let mut boxes = Vec::with_capacity(CHUNK / 4 + 2);
        let mut emit = |g: layout::Group, b: Aabb| {
            groups.push(g);
            boxes.push(b);
        };
        // A pair waiting for a second pair, and a triangle waiting for a partner; when both
        // wait, the pair's triangles come first.
        let mut pair: Option<([u32; 2], Aabb)> = None;
        let mut single: Option<(u32, Aabb)> = None;
        let end = (start + CHUNK).min(n);
        for (i, t) in (start as u32..).zip(&triangles[start..end]) {
            if t.v0[3] == 0.0 {
                continue;
            }
            let bt = triangle_box(t);
            let Some((a, ba)) = single.take() else {
                single = Some((i, bt));
                continue;
            };
            if let Some(u) = fits(&ba, &bt) {
                match pair.take() {
                    Some((p, bp)) => match fits(&bp, &u) {
                        Some(q) => emit([p[0], p[1], a, i], q),
                        None => {
                            emit([p[0], p[1], NO, NO], bp);
                            pair = Some(([a, i], u));
                        }
                    },
                    None => pair = Some(([a, i], u)),
                }
            } else {
                if let Some((p, bp)) = pair.take() {
                    emit([p[0], p[1], NO, NO], bp);
                }
                emit([a, NO, NO, NO], ba);
                single = Some((i, bt));
            }
        }
        if let Some((p, bp)) = pair {
            emit([p[0], p[1], NO, NO], bp);
        }
        if let Some((a, ba)) = single {
            emit([a, NO, NO, NO], ba);
        }
        (groups, boxes)
    };
    let starts: Vec<usize> = (0..n).step_by(CHUNK).collect();
    let parts = parallel::map(par, &starts, chunk);
    let groups: Vec<&[layout::Group]> = parts.iter().map(|p| p.0.as_slice()).collect();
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
    fn groups_cover_every_triangle_with_area_once_in_order() {
        // More than two chunks of a quad grid, with zero-area triangles among them.
        let tris = crate::bvh::layout::tests::quad_grid(400, 200);
        let (groups, boxes) = group_up(&tris, false);
        let flat: Vec<u32> = groups
            .iter()
            .flatten()
            .copied()
            .filter(|&t| t != layout::NO_TRIANGLE)
            .collect();
        let hittable: Vec<u32> = (0..tris.len() as u32)
            .filter(|&i| tris[i as usize].v0[3] != 0.0)
            .collect();
        assert_eq!(flat, hittable, "every triangle with area once, in order");
        for (g, b) in groups.iter().zip(&boxes) {
            let n = layout::group_size(g);
            assert!([1, 2, 4].contains(&n), "{g:?}");
            assert!(
                g[..n].iter().all(|&t| t != layout::NO_TRIANGLE),
                "entries first"
            );
            let mut want = Aabb::EMPTY;
            for &t in &g[..n] {
                want.grow(&triangle_box(&tris[t as usize]));
            }
            assert_eq!(*b, want);
        }
        let fours = groups.iter().filter(|g| layout::group_size(g) == 4).count();
        assert!(
            10 * 4 * fours > 7 * flat.len(),
            "{fours} groups of four of {} triangles",
            flat.len()
        );
        assert_eq!(
            group_up(&tris, true),
            (groups, boxes),
            "the same on the workers"
        );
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
