//! The soups, views and comparisons the BVH tests share: random soups with the hard cases
//! (coincident, overlapping, slivers, axis-aligned, flagged), views from outside them, and
//! BVH and brute-force scenes of the same triangles compared hit for hit.

use crate::common::*;
use vkpick_engine::instances::flag_zero_area;
use vkpick_engine::{Accel, Context, Hit, Query, TileMode, Triangle, View};

/// A soup of `n` triangles around the origin at scale `s`, mixing the hard cases.
pub fn soup(n: usize, s: f32, seed: u64) -> Vec<Triangle> {
    let mut r = Rng::new(seed);
    let mut out: Vec<Triangle> = Vec::with_capacity(n);
    while out.len() < n {
        let c = [r.range(-s, s), r.range(-s, s), r.range(-s, s)];
        let k = s * 0.2 * r.f32();
        let v = |r: &mut Rng| {
            [
                c[0] + r.range(-k, k),
                c[1] + r.range(-k, k),
                c[2] + r.range(-k, k),
            ]
        };
        let t = match out.len() % 7 {
            // Axis-aligned (all z equal) and axis-aligned in x.
            1 => {
                let (a, b, d) = (v(&mut r), v(&mut r), v(&mut r));
                tri(a, [b[0], b[1], a[2]], [d[0], d[1], a[2]])
            }
            2 => {
                let (a, b, d) = (v(&mut r), v(&mut r), v(&mut r));
                tri(a, [a[0], b[1], b[2]], [a[0], d[1], d[2]])
            }
            // A sliver: the third vertex nearly on the first edge.
            3 => {
                let (a, b) = (v(&mut r), v(&mut r));
                let m = [
                    (a[0] + b[0]) * 0.5,
                    (a[1] + b[1]) * 0.5 + k * 1e-4,
                    (a[2] + b[2]) * 0.5,
                ];
                tri(a, b, m)
            }
            // Coincident with the previous triangle (ties: the lower index must win).
            4 if !out.is_empty() => *out.last().unwrap(),
            // The previous one reversed (same plane, overlapping, other winding).
            5 if !out.is_empty() => {
                let p = *out.last().unwrap();
                Triangle {
                    v0: p.v2,
                    v1: p.v1,
                    v2: p.v0,
                }
            }
            // A degenerate one (zero area).
            6 => {
                let a = v(&mut r);
                tri(a, a, v(&mut r))
            }
            _ => tri(v(&mut r), v(&mut r), v(&mut r)),
        };
        // The host's zero-area rule, as the host applies it before a scene is made.
        out.push(flag_zero_area(t));
    }
    out
}

/// A view from outside a cube of half-size `s`, looking at its centre.
pub fn view_of(s: f32, w: u32, h: u32, seed: u64) -> View {
    let mut r = Rng::new(seed);
    let eye = [
        r.range(-1.0, 1.0) * s * 3.0,
        r.range(-1.0, 1.0) * s * 3.0,
        s * 3.5,
    ];
    let at = [r.range(-0.2, 0.2) * s, r.range(-0.2, 0.2) * s, 0.0];
    // The far plane cuts through the soup: depth clipping is compared too.
    look_at(eye, at, w, h, |_| (s * 0.5, s * 4.0))
}

/// The nearest hits of the whole frame of `view`.
pub fn frame(scene: &vkpick_engine::Scene, view: &View) -> Vec<Hit> {
    frame_query(scene, Query::Nearest, view)
}

pub fn assert_same(bvh: &[Hit], brute: &[Hit], what: &str) {
    assert_bit_same(bvh, brute, what, ["bvh", "brute"]);
}

pub fn both(ctx: &Context, tris: &[Triangle]) -> (vkpick_engine::Scene, vkpick_engine::Scene) {
    both_in(ctx, tris, TileMode::Auto)
}

/// A BVH scene casting frames the `mode` way (tiles.rs) and its brute-force oracle.
pub fn both_in(
    ctx: &Context,
    tris: &[Triangle],
    mode: TileMode,
) -> (vkpick_engine::Scene, vkpick_engine::Scene) {
    let bvh = ctx.create_scene(tris, Accel::Bvh).unwrap();
    bvh.set_tile_mode(mode).unwrap();
    let brute = ctx.create_scene(tris, Accel::Brute).unwrap();
    assert_eq!(bvh.accel(), Accel::Bvh);
    (bvh, brute)
}

/// Soups over 1e-6 .. 1e7 with a view of each: (scale, triangles, view).
pub fn magnitude_cases() -> Vec<(f32, Vec<Triangle>, View)> {
    [1e-6f32, 1e-2, 1.0, 1e3, 1e7]
        .iter()
        .enumerate()
        .map(|(i, &scale)| {
            let view = view_of(scale, 64, 48, 7 + i as u64);
            (scale, soup(3000, scale, 100 + i as u64), view)
        })
        .collect()
}

/// `query`'s answers for the whole frame of `view`.
/// Ray `i` of a random set through a soup of scale 10: its origin in the ±30 cube, its
/// direction towards a point of the ±8 cube; every third ray parallel to an axis plane.
pub fn ray_at_soup(r: &mut Rng, i: usize) -> ([f32; 3], [f32; 3]) {
    let o = [
        r.range(-30.0, 30.0),
        r.range(-30.0, 30.0),
        r.range(-30.0, 30.0),
    ];
    let a = [r.range(-8.0, 8.0), r.range(-8.0, 8.0), r.range(-8.0, 8.0)];
    let mut d = [a[0] - o[0], a[1] - o[1], a[2] - o[2]];
    if i % 3 == 0 {
        d[i % 9 / 3] = 0.0;
    }
    (o, d)
}

pub fn frame_query(scene: &vkpick_engine::Scene, query: Query, view: &View) -> Vec<Hit> {
    let n = (view.size[0] * view.size[1]) as usize;
    let mut hits = poisoned_hits(n * query.slots() as usize);
    scene.query_frame(query, view, 0, &mut hits).unwrap();
    hits
}

/// An n x n grid of axis-aligned unit quads at z = -10 centred on the z axis, two
/// triangles each.
pub fn grid_quads(n: usize) -> Vec<Triangle> {
    let half = (n / 2) as f32;
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (i as f32 - half, j as f32 - half);
            tris.push(tri(
                [x, y, -10.0],
                [x + 1.0, y, -10.0],
                [x + 1.0, y + 1.0, -10.0],
            ));
            tris.push(tri(
                [x, y, -10.0],
                [x + 1.0, y + 1.0, -10.0],
                [x, y + 1.0, -10.0],
            ));
        }
    }
    tris
}
