//! The BVH path against brute force (the oracle), hit for hit: same triangle, same t, same
//! barycentrics, bit for bit. Soups with the hard cases (coincident, overlapping, slivers,
//! axis-aligned, tiny and huge coordinates), whole frames through pixels and arbitrary
//! rays, the brute-force re-cast of rays whose traversal runs out of iterations (for every
//! query), and a mesh past the 128 MiB storage-binding limit. The other queries (every hit
//! up to K, any hit) the same way (queries.rs), and frames through screen-tile bins
//! (tiles.rs); soups.rs makes the soups and views and compares the scenes.

#[path = "../common/mod.rs"]
mod common;
mod queries;
mod soups;
mod tiles;

use common::*;
use soups::*;
use vkpick_engine::{Accel, Hit, Query, Ray, TileMode, Triangle, View};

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
}

#[test]
fn arbitrary_rays_agree_including_axis_parallel_ones() {
    let ctx = context();
    let tris = soup(5000, 10.0, 3);
    let (bvh, brute) = both(&ctx, &tris);
    let mut r = Rng::new(11);
    let mut rays = Vec::new();
    for i in 0..20_000 {
        let (o, mut d) = ray_at_soup(&mut r, i);
        // Some rays along an axis.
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
}

/// `n` triangles around the origin at scale `s`, each with its corners at about a third
/// of a turn from each other around its centre, in a random plane.
fn well_shaped_soup(n: usize, s: f32, seed: u64) -> Vec<Triangle> {
    let mut r = Rng::new(seed);
    (0..n)
        .map(|_| {
            let c = [r.range(-s, s), r.range(-s, s), r.range(-s, s)];
            let k = s * 0.05 * (0.2 + r.f32());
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
    let (bvh, brute) = both(&ctx, &grid_quads(40));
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
}

#[test]
fn rays_out_of_iterations_are_recast_by_brute_force() {
    let ctx = context();
    let (bvh, brute) = both(&ctx, &soup(4000, 1.0, 5));
    bvh.set_max_iterations(3).unwrap();
    let view = view_of(1.0, 40, 30, 9);
    let nearest = frame(&brute, &view);
    assert_same(&frame(&bvh, &view), &nearest, "retry");
    let retried = bvh.stats().unwrap().retried_rays;
    assert!(
        retried > 100,
        "a 3-iteration cap should send many rays to brute force: {retried}"
    );
    // The other queries are recast too.
    assert_same(
        &frame_query(&bvh, Query::Hits(5), &view),
        &frame_query(&brute, Query::Hits(5), &view),
        "retry, K = 5",
    );
    assert_any(&frame_query(&bvh, Query::Any, &view), &nearest, "retry any");
}

/// Frame pixels 123 .. w*h - 45 of a 77x53 view in batches of 1,000 rays, against the
/// brute-force frame; returns the BVH scene (cast the `mode` way).
fn partial_frame_agrees(mode: TileMode, what: &str) -> vkpick_engine::Scene {
    let ctx = context_with(vkpick_engine::Limits {
        batch_rays: 1000,
        ..Default::default()
    });
    let (bvh, brute) = both_in(&ctx, &soup(2000, 1.0, 8), mode);
    let view = view_of(1.0, 77, 53, 4);
    let full = frame(&brute, &view);
    let (first, count) = (123u32, 77 * 53 - 123 - 45);
    let mut part = vec![Hit::MISS; count];
    bvh.query_frame(Query::Nearest, &view, first, &mut part)
        .unwrap();
    assert_same(&part, &full[first as usize..first as usize + count], what);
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
    }
    let e = vkpick_engine::HostBvh::build(&[])
        .err()
        .expect("no triangles");
    assert!(e.to_string().contains("triangle"), "{e}");
}
