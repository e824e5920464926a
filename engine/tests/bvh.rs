//! The BVH path against brute force (the oracle), hit for hit: same triangle, same t, same
//! barycentrics, bit for bit. Soups with the hard cases (coincident, overlapping, slivers,
//! axis-aligned, tiny and huge coordinates), whole frames through pixels and arbitrary
//! rays, the brute-force re-cast of rays whose traversal runs out of iterations, and a mesh
//! past the 128 MiB storage-binding limit. The other queries (every hit up to K, any hit)
//! the same way, with brute force's lists checked against its own nearest hits.

mod common;

use common::*;
use vkpick_engine::{Accel, Context, Hit, Query, Ray, TileMode, Triangle, View};

/// Fixed-seed xorshift: a failure reproduces.
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn u(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.u()
    }
}

fn flagged(mut t: Triangle) -> Triangle {
    // The host's zero-area rule: an exactly zero float cross product never hits.
    let e1 = [t.v1[0] - t.v0[0], t.v1[1] - t.v0[1], t.v1[2] - t.v0[2]];
    let e2 = [t.v2[0] - t.v0[0], t.v2[1] - t.v0[1], t.v2[2] - t.v0[2]];
    let c = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    t.v0[3] = if c == [0.0; 3] { 0.0 } else { 1.0 };
    t
}

/// A soup of `n` triangles around the origin at scale `s`, mixing the hard cases.
fn soup(n: usize, s: f32, seed: u64) -> Vec<Triangle> {
    let mut r = Rng::new(seed);
    let mut out: Vec<Triangle> = Vec::with_capacity(n);
    while out.len() < n {
        let c = [r.range(-s, s), r.range(-s, s), r.range(-s, s)];
        let k = s * 0.2 * r.u();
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
        out.push(flagged(t));
    }
    out
}

/// A view from outside a cube of half-size `s`, looking at its centre.
fn view_of(s: f32, w: u32, h: u32, seed: u64) -> View {
    let mut r = Rng::new(seed);
    let eye = [
        r.range(-1.0, 1.0) * s * 3.0,
        r.range(-1.0, 1.0) * s * 3.0,
        s * 3.5,
    ];
    let at = [r.range(-0.2, 0.2) * s, r.range(-0.2, 0.2) * s, 0.0];
    let n = [eye[0] - at[0], eye[1] - at[1], eye[2] - at[2]];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let z = [n[0] / len, n[1] / len, n[2] / len];
    // x = up x z with up = (0, 1, 0); y = z x x.
    let xl = (z[2] * z[2] + z[0] * z[0]).sqrt();
    let x = [z[2] / xl, 0.0, -z[0] / xl];
    let y = [
        z[1] * x[2] - z[2] * x[1],
        z[2] * x[0] - z[0] * x[2],
        z[0] * x[1] - z[1] * x[0],
    ];
    let near = s * 0.5;
    View {
        eye: [eye[0], eye[1], eye[2], 0.0],
        x: [x[0], x[1], x[2], 0.0],
        y: [y[0], y[1], y[2], 0.0],
        z: [z[0], z[1], z[2], 0.0],
        frustum: [-near * 0.6, near * 0.6, -near * 0.45, near * 0.45],
        // The far plane cuts through the soup: depth clipping is compared too.
        depth: [near, s * 4.0, 0.0, 0.0],
        size: [w, h, 0, 0],
    }
}

fn frame(scene: &vkpick_engine::Scene, view: &View) -> Vec<Hit> {
    let n = (view.size[0] * view.size[1]) as usize;
    let mut hits = poisoned_hits(n);
    scene
        .query_frame(Query::Nearest, view, 0, &mut hits)
        .unwrap();
    hits
}

fn assert_same(bvh: &[Hit], brute: &[Hit], what: &str) {
    assert_eq!(bvh.len(), brute.len());
    let mut hit_count = 0;
    for (i, (a, b)) in bvh.iter().zip(brute).enumerate() {
        assert!(
            a.prim == b.prim
                && a.t.to_bits() == b.t.to_bits()
                && a.a.to_bits() == b.a.to_bits()
                && a.b.to_bits() == b.b.to_bits(),
            "{what}: ray {i}: bvh {a:?} brute {b:?}"
        );
        hit_count += usize::from(a.prim >= 0);
    }
    assert!(
        hit_count > 0,
        "{what}: nothing was hit; the comparison proves little"
    );
}

fn both(ctx: &Context, tris: &[Triangle]) -> (vkpick_engine::Scene, vkpick_engine::Scene) {
    both_in(ctx, tris, TileMode::Auto)
}

/// A BVH scene casting frames the `mode` way (tiles.rs) and its brute-force oracle.
fn both_in(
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
fn magnitude_cases() -> Vec<(f32, Vec<Triangle>, View)> {
    [1e-6f32, 1e-2, 1.0, 1e3, 1e7]
        .iter()
        .enumerate()
        .map(|(i, &scale)| {
            let view = view_of(scale, 64, 48, 7 + i as u64);
            (scale, soup(3000, scale, 100 + i as u64), view)
        })
        .collect()
}

#[test]
fn soups_over_many_magnitudes_agree_pixel_for_pixel() {
    let ctx = context();
    for (scale, tris, view) in magnitude_cases() {
        let (bvh, brute) = both(&ctx, &tris);
        assert_same(
            &frame(&bvh, &view),
            &frame(&brute, &view),
            &format!("scale {scale}"),
        );
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn arbitrary_rays_agree_including_axis_parallel_ones() {
    let ctx = context();
    let tris = soup(5000, 10.0, 3);
    let (bvh, brute) = both(&ctx, &tris);
    let mut r = Rng::new(11);
    let mut rays = Vec::new();
    for i in 0..20_000 {
        let o = [
            r.range(-30.0, 30.0),
            r.range(-30.0, 30.0),
            r.range(-30.0, 30.0),
        ];
        let a = [r.range(-8.0, 8.0), r.range(-8.0, 8.0), r.range(-8.0, 8.0)];
        let mut d = [a[0] - o[0], a[1] - o[1], a[2] - o[2]];
        // Every third ray parallel to an axis plane, some along an axis.
        if i % 3 == 0 {
            d[i % 9 / 3] = 0.0;
        }
        if i % 11 == 0 {
            d = [0.0, 0.0, if i % 2 == 0 { 1.0 } else { -1.0 }];
        }
        let (tmin, tmax) = if i % 5 == 0 {
            (0.3, 0.9)
        } else {
            (0.0, f32::INFINITY)
        };
        rays.push(ray(o, d, tmin, tmax));
    }
    // Rays from exactly on triangle planes and vertices.
    for t in tris.iter().take(500) {
        rays.push(ray(
            [t.v0[0], t.v0[1], t.v0[2]],
            [0.3, -0.2, 1.0],
            0.0,
            f32::INFINITY,
        ));
        let target = [t.v1[0], t.v1[1], t.v1[2]];
        rays.push(ray(
            [target[0] + 5.0, target[1], target[2]],
            [-1.0, 0.0, 0.0],
            0.0,
            f32::INFINITY,
        ));
    }
    assert_same(&cast_rays(&bvh, &rays), &cast_rays(&brute, &rays), "rays");
    assert_no_validation_messages(&ctx);
}

/// The vertices of hittable triangles with the least and the greatest coordinate on each
/// axis (they span the scene box): (vertex, axis, whether the greatest), axis by axis.
fn extreme_vertices(tris: &[Triangle]) -> Vec<([f32; 3], usize, bool)> {
    let hittable = tris.iter().filter(|t| t.v0[3] != 0.0);
    let mut out = Vec::new();
    for k in 0..3 {
        for pick_max in [false, true] {
            let key = |v: &[f32; 4]| if pick_max { v[k] } else { -v[k] };
            let v = hittable
                .clone()
                .flat_map(|t| [t.v0, t.v1, t.v2])
                .max_by(|a, b| key(a).total_cmp(&key(b)))
                .unwrap();
            out.push(([v[0], v[1], v[2]], k, pick_max));
        }
    }
    out
}

#[test]
fn rays_grazing_the_scene_box_agree() {
    // The shader's scene-box test runs before the root: rays at the vertices that span the
    // box, and rays lying in its faces, must be kept exactly as the root's test keeps them.
    let ctx = context();
    let tris = soup(3000, 50.0, 21);
    let (bvh, brute) = both(&ctx, &tris);
    let extremes: Vec<[f32; 3]> = extreme_vertices(&tris)
        .into_iter()
        .map(|(p, _, _)| p)
        .collect();
    let mut rays = Vec::new();
    let mut r = Rng::new(5);
    for p in &extremes {
        for _ in 0..200 {
            // From far outside, straight at the extreme vertex.
            let d = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
            let o = [
                p[0] - 400.0 * d[0],
                p[1] - 400.0 * d[1],
                p[2] - 400.0 * d[2],
            ];
            rays.push(ray(o, d, 0.0, f32::INFINITY));
        }
        for k in 0..3 {
            // In the box face through the vertex, along each other axis, both ways.
            for s in [-1.0f32, 1.0] {
                let mut d = [0.0f32; 3];
                d[(k + 1) % 3] = s;
                let mut o = *p;
                o[(k + 1) % 3] -= 400.0 * s;
                rays.push(ray(o, d, 0.0, f32::INFINITY));
            }
        }
    }
    let bvh_hits = cast_rays(&bvh, &rays);
    assert!(
        bvh_hits.iter().any(|h| h.prim >= 0),
        "some rays at the extreme vertices must hit"
    );
    assert_same(&bvh_hits, &cast_rays(&brute, &rays), "grazing rays");
    assert_no_validation_messages(&ctx);
}

/// `n` triangles around the origin at scale `s`, each with its corners at about a third
/// of a turn from each other around its centre, in a random plane.
fn well_shaped_soup(n: usize, s: f32, seed: u64) -> Vec<Triangle> {
    let mut r = Rng::new(seed);
    (0..n)
        .map(|_| {
            let c = [r.range(-s, s), r.range(-s, s), r.range(-s, s)];
            let k = s * 0.05 * (0.2 + r.u());
            // Two orthonormal vectors of a random plane.
            let a = normalize([
                r.range(-1.0, 1.0),
                r.range(-1.0, 1.0),
                r.range(-1.0, 1.0) + 0.1,
            ]);
            let b = normalize(cross(
                a,
                normalize([r.range(-1.0, 1.0), 1.0, r.range(-1.0, 1.0)]),
            ));
            let phase = r.range(0.0, std::f32::consts::TAU);
            let corner = |j: f32, r: &mut Rng| {
                let angle = phase + j * std::f32::consts::TAU / 3.0 + r.range(-0.3, 0.3);
                let (u, v) = (k * angle.cos(), k * angle.sin());
                [
                    c[0] + u * a[0] + v * b[0],
                    c[1] + u * a[1] + v * b[1],
                    c[2] + u * a[2] + v * b[2],
                ]
            };
            tri(
                corner(0.0, &mut r),
                corner(1.0, &mut r),
                corner(2.0, &mut r),
            )
        })
        .collect()
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(v: [f32; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

#[test]
fn rays_answered_on_the_host_agree_at_the_box_faces_and_interval_ends() {
    // Arbitrary rays that miss the scene's box are answered on the host without a
    // dispatch (src/cull.rs). Its test must keep every ray that hits: rays at the vertices
    // that span the box, from outside, some nearly in a face; each hit again with its
    // interval ending exactly at the hit (tmax = t, tmin = t: still a hit) and one float
    // short of it (tmax just below t, tmin just above: that triangle is gone); and rays
    // that leave the box or stop short of it, which the host answers. The triangles are
    // well shaped (no angle under about 25 degrees), so the box's margin, which grows with
    // the thinnest triangle's amplification (bvh.h), stays small and the host culls.
    let ctx = context();
    let tris = well_shaped_soup(2000, 50.0, 33);
    let (bvh, brute) = both(&ctx, &tris);
    let mut rays = Vec::new();
    let mut r = Rng::new(9);
    for (p, k, pick_max) in extreme_vertices(&tris) {
        let outward = if pick_max { 1.0 } else { -1.0 };
        for i in 0..300 {
            // Into the box through the face at p, steeply or (every other ray) almost
            // in the face's plane.
            let mut d = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
            d[k] = -outward
                * if i % 2 == 0 {
                    r.range(0.2, 1.0)
                } else {
                    r.range(1e-4, 1e-2)
                };
            let o = [p[0] - 60.0 * d[0], p[1] - 60.0 * d[1], p[2] - 60.0 * d[2]];
            rays.push(ray(o, d, 0.0, f32::INFINITY));
            // Leaving the box from just outside the face.
            let mut o = [p[0], p[1], p[2]];
            o[k] += outward * 0.5;
            let mut away = d;
            away[k] = -d[k];
            rays.push(ray(o, away, 0.0, f32::INFINITY));
        }
    }
    let first = cast_rays(&brute, &rays);
    let below = |t: f32| f32::from_bits(t.to_bits() - 1);
    let above = |t: f32| f32::from_bits(t.to_bits() + 1);
    let mut ends = Vec::new();
    for (base, h) in rays.iter().zip(&first) {
        if h.prim < 0 {
            continue;
        }
        let (o, d) = (
            [base.origin[0], base.origin[1], base.origin[2]],
            [base.direction[0], base.direction[1], base.direction[2]],
        );
        ends.push(ray(o, d, 0.0, h.t));
        ends.push(ray(o, d, h.t, f32::INFINITY));
        ends.push(ray(o, d, 0.0, below(h.t)));
        ends.push(ray(o, d, above(h.t), f32::INFINITY));
        // Stopping well short of the hit.
        ends.push(ray(o, d, 0.0, 0.5 * h.t));
    }
    assert!(
        ends.len() > 500,
        "too few hits to end intervals at: {}",
        ends.len()
    );
    rays.extend(ends);
    let bvh_hits = cast_rays(&bvh, &rays);
    assert_same(&bvh_hits, &cast_rays(&brute, &rays), "rays at the box");
    assert_no_validation_messages(&ctx);
}

/// A 40x40 grid of axis-aligned unit quads at z = -10, two triangles each.
fn grid_quads() -> Vec<Triangle> {
    let mut tris = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            let (x, y) = (i as f32 - 20.0, j as f32 - 20.0);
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

/// The grid head-on from the origin: the frustum [-2, 2]^2 at n = 1, 80x80 pixels.
fn grid_view() -> View {
    let mut view = simple_view(80, 80);
    view.frustum = [-2.0, 2.0, -2.0, 2.0];
    view
}

#[test]
fn grid_of_shared_edges_agrees() {
    // An axis-aligned grid of quads: pixel rays run exactly along shared edges and box faces.
    let ctx = context();
    let tris = grid_quads();
    let (bvh, brute) = both(&ctx, &tris);
    let view = grid_view();
    assert_same(&frame(&bvh, &view), &frame(&brute, &view), "grid");
    let pixels: Vec<[u32; 2]> = (0..80)
        .flat_map(|y| (0..80).map(move |x| [x, y]))
        .step_by(3)
        .collect();
    let mut a = vec![Hit::MISS; pixels.len()];
    let mut b = vec![Hit::MISS; pixels.len()];
    bvh.query_pixels(Query::Nearest, &view, &pixels, &mut a)
        .unwrap();
    brute
        .query_pixels(Query::Nearest, &view, &pixels, &mut b)
        .unwrap();
    assert_same(&a, &b, "grid pixels");
    assert_no_validation_messages(&ctx);
}

#[test]
fn rays_out_of_iterations_are_recast_by_brute_force() {
    let ctx = context();
    let tris = soup(4000, 1.0, 5);
    let (bvh, brute) = both(&ctx, &tris);
    bvh.set_max_iterations(3).unwrap();
    let view = view_of(1.0, 40, 30, 9);
    assert_same(&frame(&bvh, &view), &frame(&brute, &view), "retry");
    let retried = bvh.stats().unwrap().retried_rays;
    assert!(
        retried > 100,
        "a 3-iteration cap should send many rays to brute force: {retried}"
    );
    assert_no_validation_messages(&ctx);
}

/// Frame pixels 123 .. w*h - 45 of a 77x53 view in batches of 1,000 rays, against the
/// brute-force frame; returns the BVH scene (cast the `mode` way).
fn partial_frame_agrees(mode: TileMode, what: &str) -> vkpick_engine::Scene {
    let ctx = context_with(vkpick_engine::Limits {
        batch_rays: 1000,
        ..Default::default()
    });
    let tris = soup(2000, 1.0, 8);
    let (bvh, brute) = both_in(&ctx, &tris, mode);
    let view = view_of(1.0, 77, 53, 4);
    let full = frame(&brute, &view);
    let (first, count) = (123u32, 77 * 53 - 123 - 45);
    let mut part = vec![Hit::MISS; count];
    bvh.query_frame(Query::Nearest, &view, first, &mut part)
        .unwrap();
    assert_same(&part, &full[first as usize..first as usize + count], what);
    assert_no_validation_messages(&ctx);
    bvh
}

#[test]
fn frame_ranges_that_start_mid_row_and_span_batches() {
    partial_frame_agrees(TileMode::Auto, "partial frame");
}

#[test]
fn stats_report_memory_per_triangle() {
    let ctx = context();
    let tris = soup(10_000, 1.0, 2);
    let scene = ctx.create_scene(&tris, Accel::Bvh).unwrap();
    let stats = scene.stats().unwrap();
    let bvh = stats.bvh.expect("BVH stats");
    let per_tri = stats.device_bytes as f64 / tris.len() as f64;
    assert!(
        per_tri > 48.0 && per_tri < 120.0,
        "{per_tri} bytes per triangle"
    );
    assert!(
        bvh.triangles < tris.len() as u64,
        "zero-area triangles are left out"
    );
    assert!(bvh.max_stack <= 60);
    assert_memory_paths(&ctx, &scene, force_staged_env());
}

/// The discrete-GPU memory paths, forced on whatever device this is: scene data staged
/// through a copy and every mapping flushed and invalidated (the staging slices are
/// reached by the 3M-triangle mesh below, when the suite runs with VKPICK_FORCE_STAGED). They answer bit for bit as the default paths, over several batches, for
/// both accelerations, with validation checking every flushed and invalidated range.
#[test]
fn forced_staging_and_non_coherent_mappings_answer_the_same() {
    let limits = vkpick_engine::Limits {
        batch_rays: 1000,
        ..vkpick_engine::Limits::default()
    };
    let plain = context_with(limits.clone());
    let forced = context_desc(vkpick_engine::ContextDesc {
        limits,
        force_staged: true,
        ..vkpick_engine::ContextDesc::default()
    });
    let tris = soup(4000, 1.0, 21);
    let view = view_of(1.0, 61, 47, 5);
    let mut r = Rng::new(8);
    let rays: Vec<Ray> = (0..2500)
        .map(|_| {
            let o = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), 3.0];
            ray(
                o,
                [r.range(-0.3, 0.3), r.range(-0.3, 0.3), -1.0],
                0.0,
                f32::INFINITY,
            )
        })
        .collect();
    for accel in [Accel::Bvh, Accel::Brute] {
        let expected = plain.create_scene(&tris, accel).unwrap();
        let scene = forced.create_scene(&tris, accel).unwrap();
        assert_memory_paths(&forced, &scene, true);
        let what = format!("{accel:?}, forced staging");
        assert_same(&frame(&scene, &view), &frame(&expected, &view), &what);
        assert_same(
            &cast_rays(&scene, &rays),
            &cast_rays(&expected, &rays),
            &what,
        );
    }
    assert_no_validation_messages(&plain);
    assert_no_validation_messages(&forced);
}

/// 3M triangles = 144 MiB of leaf-ordered triangles: past lavapipe's 128 MiB storage
/// binding (maxStorageBufferRange), in one uniform texel buffer binding.
#[test]
fn mesh_past_128_mib_agrees_on_sampled_rays() {
    let ctx = context();
    let n = 3_000_000;
    let mut r = Rng::new(77);
    let tris: Vec<Triangle> = (0..n)
        .map(|_| {
            let c = [
                r.range(-100.0, 100.0),
                r.range(-100.0, 100.0),
                r.range(-100.0, 100.0),
            ];
            let mut v = || {
                [
                    c[0] + r.range(-1.0, 1.0),
                    c[1] + r.range(-1.0, 1.0),
                    c[2] + r.range(-1.0, 1.0),
                ]
            };
            tri(v(), v(), v())
        })
        .collect();
    let (bvh, brute) = both(&ctx, &tris);
    let stats = bvh.stats().unwrap();
    assert!(stats.bvh.unwrap().triangles * 48 > 128 << 20);
    let mut rays: Vec<Ray> = Vec::new();
    for _ in 0..400 {
        let o = [r.range(-150.0, 150.0), r.range(-150.0, 150.0), 300.0];
        let a = [
            r.range(-100.0, 100.0),
            r.range(-100.0, 100.0),
            r.range(-100.0, 100.0),
        ];
        rays.push(ray(
            o,
            [a[0] - o[0], a[1] - o[1], a[2] - o[2]],
            0.0,
            f32::INFINITY,
        ));
    }
    let hits = cast_rays(&bvh, &rays);
    assert_same(&hits, &cast_rays(&brute, &rays), "3M triangles");
    // Triangles from the last 16 MiB must be reachable too.
    assert!(
        hits.iter().any(|h| h.prim as usize > n - n / 9),
        "no hit in the tail of the mesh"
    );
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_scene_of_only_zero_area_triangles_is_empty_and_misses() {
    let ctx = context();
    let flat = tri([0.0, 0.0, -5.0], [1.0, 1.0, -5.0], [2.0, 2.0, -5.0]);
    let zero = Triangle {
        v0: [flat.v0[0], flat.v0[1], flat.v0[2], 0.0],
        ..flat
    };
    let scene = ctx.create_scene(&[zero, zero], Accel::Bvh).unwrap();
    assert_eq!(scene.stats().unwrap().bvh.unwrap().triangles, 0);
    let hits = cast_rays(
        &scene,
        &[ray([1.0, 1.0, 0.0], [0.0, 0.0, -1.0], 0.0, f32::INFINITY)],
    );
    assert_eq!(hits[0], Hit::MISS);
    assert_no_validation_messages(&ctx);
}

// --- Queries beyond the nearest hit ------------------------------------------------------

fn frame_query(scene: &vkpick_engine::Scene, query: Query, view: &View) -> Vec<Hit> {
    let n = (view.size[0] * view.size[1]) as usize;
    let mut hits = poisoned_hits(n * query.slots() as usize);
    scene.query_frame(query, view, 0, &mut hits).unwrap();
    hits
}

fn rays_query(scene: &vkpick_engine::Scene, query: Query, rays: &[Ray]) -> Vec<Hit> {
    let mut hits = poisoned_hits(rays.len() * query.slots() as usize);
    scene.query_rays(query, rays, &mut hits).unwrap();
    hits
}

/// The shape every K-hit list must have, whichever acceleration made it: slot 0 is the
/// nearest hit, the hits are in strictly increasing (t, prim) order (so no triangle twice),
/// then only misses; and, for K > 1, at least one ray has more than one hit.
fn assert_lists(lists: &[Hit], nearest: &[Hit], k: usize, what: &str) {
    assert_eq!(lists.len(), nearest.len() * k);
    let mut multi = 0;
    for (i, (list, near)) in lists.chunks_exact(k).zip(nearest).enumerate() {
        let first = list[0];
        assert!(
            first.prim == near.prim && first.t.to_bits() == near.t.to_bits(),
            "{what}: ray {i}: slot 0 {first:?} is not the nearest hit {near:?}"
        );
        let n = list.iter().take_while(|h| h.prim >= 0).count();
        for h in &list[n..] {
            assert!(
                h.prim == -1 && h.t == f32::INFINITY && h.a == 0.0 && h.b == 0.0,
                "{what}: ray {i}: {h:?} after the last hit is not a miss"
            );
        }
        for w in list[..n].windows(2) {
            assert!(
                w[0].t < w[1].t || (w[0].t == w[1].t && w[0].prim < w[1].prim),
                "{what}: ray {i}: {:?} then {:?} is not in (t, prim) order",
                w[0],
                w[1]
            );
        }
        multi += usize::from(n > 1);
    }
    assert!(
        k == 1 || multi > 0,
        "{what}: no ray has two hits; the lists prove little"
    );
}

/// Any-hit answers: hit exactly where the nearest query hits.
fn assert_any(any: &[Hit], nearest: &[Hit], what: &str) {
    for (i, (a, n)) in any.iter().zip(nearest).enumerate() {
        assert_eq!(
            a.prim >= 0,
            n.prim >= 0,
            "{what}: ray {i}: any {a:?} nearest {n:?}"
        );
        assert!(a.prim >= -1, "{what}: ray {i}: {a:?}");
    }
}

#[test]
fn k_hit_frames_agree_with_brute_force_and_its_nearest_hits() {
    let ctx = context();
    for (i, &scale) in [1e-3f32, 1.0, 1e5].iter().enumerate() {
        let tris = soup(3000, scale, 300 + i as u64);
        let (bvh, brute) = both(&ctx, &tris);
        let view = view_of(scale, 48, 36, 17 + i as u64);
        let nearest = frame(&brute, &view);
        for k in [1u32, 2, 8] {
            let what = format!("scale {scale}, K = {k}");
            let b = frame_query(&brute, Query::Hits(k), &view);
            assert_lists(&b, &nearest, k as usize, &what);
            assert_same(&frame_query(&bvh, Query::Hits(k), &view), &b, &what);
        }
        for scene in [&bvh, &brute] {
            assert_any(&frame_query(scene, Query::Any, &view), &nearest, "any");
        }
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_shorter_list_is_the_start_of_a_longer_one() {
    let ctx = context();
    let tris = soup(4000, 1.0, 41);
    let (bvh, brute) = both(&ctx, &tris);
    let view = view_of(1.0, 40, 30, 3);
    let long = frame_query(&brute, Query::Hits(32), &view);
    for scene in [&bvh, &brute] {
        let short = frame_query(scene, Query::Hits(3), &view);
        let prefix: Vec<Hit> = long
            .chunks_exact(32)
            .flat_map(|l| l[..3].to_vec())
            .collect();
        assert_same(&short, &prefix, "K = 3 against the first 3 of K = 32");
    }
    assert_same(&frame_query(&bvh, Query::Hits(32), &view), &long, "K = 32");
    assert_no_validation_messages(&ctx);
}

#[test]
fn k_hit_rays_agree_including_intervals() {
    let ctx = context();
    let tris = soup(5000, 10.0, 43);
    let (bvh, brute) = both(&ctx, &tris);
    let mut r = Rng::new(12);
    let rays: Vec<Ray> = (0..6000)
        .map(|i| {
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
            // Segments: some rays end inside the soup, some start inside it.
            let (tmin, tmax) = match i % 4 {
                0 => (0.0, 0.5),
                1 => (0.4, f32::INFINITY),
                _ => (0.0, f32::INFINITY),
            };
            ray(o, d, tmin, tmax)
        })
        .collect();
    let nearest = cast_rays(&brute, &rays);
    let b = rays_query(&brute, Query::Hits(6), &rays);
    assert_lists(&b, &nearest, 6, "rays");
    assert_same(&rays_query(&bvh, Query::Hits(6), &rays), &b, "rays, K = 6");
    for scene in [&bvh, &brute] {
        assert_any(&rays_query(scene, Query::Any, &rays), &nearest, "any rays");
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn rays_along_shared_edges_report_every_triangle_of_the_edge() {
    // The grid of quads: a ray straight down a shared vertex of four quads is accepted by
    // up to six triangles, all at the same t; each is reported, lowest index first.
    let ctx = context();
    let mut tris = Vec::new();
    for i in 0..8 {
        for j in 0..8 {
            let (x, y) = (i as f32 - 4.0, j as f32 - 4.0);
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
    let (bvh, brute) = both(&ctx, &tris);
    let rays: Vec<Ray> = (-3..4)
        .flat_map(|x| (-3..4).map(move |y| down_z(x as f32, y as f32)))
        .chain((0..7).map(|k| down_z(k as f32 - 3.0 + 0.5, -2.0)))
        .collect();
    let lists = rays_query(&brute, Query::Hits(8), &rays);
    assert_same(&rays_query(&bvh, Query::Hits(8), &rays), &lists, "edges");
    for (i, list) in lists.chunks_exact(8).enumerate() {
        let n = list.iter().take_while(|h| h.prim >= 0).count();
        assert!(
            n >= 2,
            "ray {i} through a grid vertex or edge: {n} hits {list:?}"
        );
        assert!(list[..n].iter().all(|h| h.t == list[0].t), "ray {i}: one t");
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn k_hit_and_any_rays_out_of_iterations_are_recast_by_brute_force() {
    let ctx = context();
    let tris = soup(4000, 1.0, 45);
    let (bvh, brute) = both(&ctx, &tris);
    bvh.set_max_iterations(3).unwrap();
    let view = view_of(1.0, 40, 30, 9);
    let b = frame_query(&brute, Query::Hits(5), &view);
    assert_same(
        &frame_query(&bvh, Query::Hits(5), &view),
        &b,
        "retry, K = 5",
    );
    assert_any(
        &frame_query(&bvh, Query::Any, &view),
        &frame(&brute, &view),
        "retry any",
    );
    assert!(bvh.stats().unwrap().retried_rays > 100);
    assert_no_validation_messages(&ctx);
}

#[test]
fn long_lists_span_batches_and_small_chunks() {
    // 1024 slots: a batch of 64 rays fills the hit buffer (the batch layer takes fewer rays
    // per batch) and brute force tests 57 triangles per dispatch (its loop budget).
    let ctx = context_with(vkpick_engine::Limits {
        batch_rays: 64,
        ..Default::default()
    });
    let tris = soup(1500, 1.0, 47);
    let (bvh, brute) = both(&ctx, &tris);
    let view = view_of(1.0, 40, 30, 5);
    let k = vkpick_engine::gpu_types::QUERY_MAX_SLOTS;
    let b = frame_query(&brute, Query::Hits(k), &view);
    assert_lists(&b, &frame(&brute, &view), k as usize, "K = max");
    assert_same(&frame_query(&bvh, Query::Hits(k), &view), &b, "K = max");
    assert_no_validation_messages(&ctx);
}

#[test]
fn bad_queries_are_refused() {
    let ctx = context();
    let scene = ctx.create_scene(&[unit_tri()], Accel::Bvh).unwrap();
    let rays = [down_z(0.2, 0.2)];
    let mut hits = vec![Hit::MISS; 4];
    for (q, n, says) in [
        (Query::Hits(0), 0, "1 to 1024 hits per ray, not 0"),
        (Query::Hits(1025), 1025, "not 1025"),
        (
            Query::Hits(4),
            3,
            "1 inputs of 4 hits each but room for 3 hits",
        ),
    ] {
        let mut h = vec![Hit::MISS; n];
        let e = scene.query_rays(q, &rays, &mut h).unwrap_err();
        assert!(e.to_string().contains(says), "{e}");
    }
    scene.query_rays(Query::Hits(4), &rays, &mut hits).unwrap();
    assert_eq!(hits[0].prim, 0);
    assert_eq!(hits[1], Hit::MISS);
    assert_no_validation_messages(&ctx);
}

// Screen-tile bins (tiles.rs): the same frames through the bins, bit for bit brute force's.

fn tile_frames(scene: &vkpick_engine::Scene) -> u64 {
    scene.stats().unwrap().tile_frames
}

#[test]
fn tiled_frames_agree_with_brute_force_over_many_magnitudes() {
    let ctx = context();
    for (scale, tris, view) in magnitude_cases() {
        let (bins, brute) = both_in(&ctx, &tris, TileMode::Always);
        let what = format!("tiles, scale {scale}");
        assert_same(&frame(&bins, &view), &frame(&brute, &view), &what);
        assert_eq!(
            tile_frames(&bins),
            1,
            "{what}: the frame did not go through the bins"
        );
        let any = frame_query(&bins, Query::Any, &view);
        assert_any(&any, &frame(&brute, &view), &what);
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn tiled_frames_agree_with_the_eye_inside_the_soup_and_on_shared_edges() {
    let ctx = context();
    // Triangles all around the eye, some crossing its plane and the near plane.
    let tris = soup(4000, 1.0, 31);
    let (bins, brute) = both_in(&ctx, &tris, TileMode::Always);
    let mut view = view_of(1.0, 72, 40, 3);
    view.eye = [0.05, -0.02, 0.1, 0.0];
    view.depth = [0.01, 50.0, 0.0, 0.0];
    view.frustum = [-0.012, 0.009, -0.006, 0.007];
    assert_same(
        &frame(&bins, &view),
        &frame(&brute, &view),
        "tiles, eye inside",
    );
    // An axis-aligned grid seen head-on: pixel rays along shared edges and vertices.
    let grid = grid_quads();
    let (bins, brute) = both_in(&ctx, &grid, TileMode::Always);
    let mut view = grid_view();
    assert_same(&frame(&bins, &view), &frame(&brute, &view), "tiles, grid");
    // Shifted by half a pixel, so that grid lines run through pixel centres, and every
    // fourth through the first column and row of a tile: a tile's bin must keep the
    // triangles whose edge meets its border.
    view.frustum = [-2.025, 1.975, -1.975, 2.025];
    assert_same(
        &frame(&bins, &view),
        &frame(&brute, &view),
        "tiles, grid on pixel centres",
    );
    assert_eq!(tile_frames(&bins), 2);

    assert_no_validation_messages(&ctx);
}

#[test]
fn tiled_partial_frames_start_mid_row_and_span_batches() {
    let bins = partial_frame_agrees(TileMode::Always, "tiles, partial frame");
    // One view binned once, for all its batches.
    assert_eq!(tile_frames(&bins), 1);
}

#[test]
fn a_tile_over_its_cap_is_traversed_and_auto_keeps_long_lists_off_the_bins() {
    let ctx = context();
    // 50,000 overlapping triangles in front of the frame's four middle tiles: more than
    // TILE_MAX_ENTRIES (49,152) each, so those tiles' rays come back for the traversal.
    let mut r = Rng::new(77);
    let tris: Vec<Triangle> = (0..50_000)
        .map(|_| {
            let (x, y, z) = (
                r.range(-0.5, -0.4),
                r.range(-0.5, -0.4),
                r.range(-11.0, -9.0),
            );
            flagged(tri([x, y, z], [x + 1.0, y, z], [x, y + 1.0, z + 0.01]))
        })
        .collect();
    let (bins, brute) = both_in(&ctx, &tris, TileMode::Always);
    // 32x32 pixels: the triangles cover pixel centres 15 and 16 and are binned to columns
    // and rows 14 .. 17, tiles 1 and 2 of each axis; the tiles around them have empty lists.
    let view = simple_view(32, 32);
    assert_same(
        &frame(&bins, &view),
        &frame(&brute, &view),
        "tiles, overflowing tile",
    );
    assert_eq!(tile_frames(&bins), 1);
    // The same frame under Auto: the lists are far too long, so it is traversed.
    let auto = ctx.create_scene(&tris, Accel::Bvh).unwrap();
    auto.set_tile_mode(TileMode::Auto).unwrap();
    assert_same(
        &frame(&auto, &view),
        &frame(&brute, &view),
        "auto, long lists",
    );
    assert_eq!(
        tile_frames(&auto),
        0,
        "auto took the bins for lists of ~50,000"
    );
    assert_no_validation_messages(&ctx);
}

#[test]
fn views_the_bins_cannot_serve_are_traversed() {
    let ctx = context();
    let tris = soup(500, 1.0, 12);
    let (bins, brute) = both_in(&ctx, &tris, TileMode::Always);
    let mut view = view_of(1.0, 32, 24, 5);
    view.frustum[0] = 0.0; // l == r: every column the centre ray
    view.frustum[1] = 0.0;
    assert_same(&frame(&bins, &view), &frame(&brute, &view), "l == r");
    assert_eq!(tile_frames(&bins), 0);
    // Pixel lists and hit lists are traversed too.
    let view = view_of(1.0, 32, 24, 5);
    let pixels: Vec<[u32; 2]> = (0..24).flat_map(|y| (0..32).map(move |x| [x, y])).collect();
    let mut a = vec![Hit::MISS; pixels.len()];
    bins.query_pixels(Query::Nearest, &view, &pixels, &mut a)
        .unwrap();
    assert_same(&a, &frame(&brute, &view), "pixels");
    let lists = frame_query(&bins, Query::Hits(3), &view);
    assert_eq!(lists, frame_query(&brute, Query::Hits(3), &view));
    assert_eq!(tile_frames(&bins), 0);
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_bvh_built_on_the_host_uploads_to_new_contexts_without_a_build() {
    let tris = soup(20_000, 10.0, 77);
    let view = view_of(10.0, 96, 64, 78);
    let host = vkpick_engine::HostBvh::build(&tris).unwrap();
    assert_eq!(host.triangle_count(), tris.len());
    assert!(host.build_seconds() > 0.0 && host.bytes() > 0);
    let rays: Vec<Ray> = (0..500)
        .map(|i| {
            let x = (i % 25) as f32 * 0.8 - 10.0;
            let y = (i / 25) as f32 * 0.8 - 8.0;
            ray([x, y, 40.0], [0.01 * x, -0.02, -1.0], 0.0, f32::INFINITY)
        })
        .collect();
    let mut wants = None;
    // Two contexts in turn, as a service makes a device again after a loss; the second
    // after the first is gone, the host copy outliving both.
    for round in 0..2 {
        let ctx = context();
        let brute = ctx.create_scene(&tris, Accel::Brute).unwrap();
        let uploaded = ctx.create_scene_from_bvh(&host).unwrap();
        assert_eq!(uploaded.accel(), Accel::Bvh);
        assert_eq!(uploaded.triangle_count(), tris.len());
        let stats = uploaded.stats().unwrap();
        assert_eq!(
            stats.bvh.as_ref().unwrap().build_seconds,
            0.0,
            "round {round}: built again"
        );
        let built = ctx.create_scene(&tris, Accel::Bvh).unwrap();
        assert!(built.stats().unwrap().bvh.unwrap().build_seconds > 0.0);
        assert_eq!(stats.device_bytes, built.stats().unwrap().device_bytes);
        let got = (frame(&uploaded, &view), cast_rays(&uploaded, &rays));
        assert_same(
            &got.0,
            &frame(&brute, &view),
            &format!("round {round}: frame"),
        );
        assert_same(
            &got.1,
            &cast_rays(&brute, &rays),
            &format!("round {round}: rays"),
        );
        if let Some(w) = &wants {
            assert_eq!(&got, w, "round {round}: another device, other answers");
        }
        wants = Some(got);
        assert_no_validation_messages(&ctx);
    }
    let e = vkpick_engine::HostBvh::build(&[])
        .err()
        .expect("no triangles");
    assert!(e.to_string().contains("triangle"), "{e}");
}
