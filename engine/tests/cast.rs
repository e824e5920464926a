//! Casting on the device against hand-computed answers.

mod common;

use common::*;
use vkpick_engine::{Accel, Error, Hit, Limits, Query, Triangle};

#[test]
fn single_triangle_hit_and_misses() {
    let ctx = context();
    let scene = ctx.create_scene(&[unit_tri()], Accel::Bvh).unwrap();
    let rays = [
        down_z(0.0, 0.0),
        // Beside the triangle.
        down_z(5.0, 0.0),
        // Pointing away: t would be -5.
        ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.0, f32::INFINITY),
        // tmax < 5 and tmin > 5.
        ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 0.0, 4.99),
        ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 5.01, f32::INFINITY),
        // t is in units of |direction|: direction (0, 0, -2) hits at t = 2.5.
        ray([0.0, 0.0, 0.0], [0.0, 0.0, -2.0], 0.0, f32::INFINITY),
        // tmin = tmax = t still hits (closed interval).
        ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 5.0, 5.0),
    ];
    let hits = cast_rays(&scene, &rays);
    assert_eq!(hits[0], unit_tri_hit(0));
    assert_eq!(hits[1], miss());
    assert_eq!(hits[2], miss());
    assert_eq!(hits[3], miss());
    assert_eq!(hits[4], miss());
    assert_eq!(
        hits[5],
        Hit {
            t: 2.5,
            prim: 0,
            a: 0.25,
            b: 0.5
        }
    );
    assert_eq!(hits[6], unit_tri_hit(0));
    assert!(hits[1].t.is_infinite() && hits[1].t > 0.0);
}

#[test]
fn zero_area_triangles_are_never_hit_and_ties_go_to_the_lowest_index() {
    let ctx = context();
    let mut zero_area = tri([-1.0, -1.0, -3.0], [1.0, -1.0, -3.0], [0.0, 1.0, -3.0]);
    zero_area.v0[3] = 0.0; // flagged zero-area by the host: skipped even though it is in front

    // Both searches: the BVH's leaf order must not change the tie winner.
    for accel in [Accel::Bvh, Accel::Brute] {
        let scene = ctx
            .create_scene(&[zero_area, unit_tri(), unit_tri(), zero_area], accel)
            .unwrap();
        let hits = cast_rays(&scene, &[down_z(0.0, 0.0), down_z(0.5, -0.5)]);
        assert_eq!(hits[0], unit_tri_hit(1), "{accel:?}");
        // (1.5, 0.5) = a (2, 0) + b (1, 2): b = 0.25, a = 0.625.
        assert_eq!(
            hits[1],
            Hit {
                t: 5.0,
                prim: 1,
                a: 0.625,
                b: 0.25
            },
            "{accel:?}"
        );
    }
}

#[test]
fn a_brute_force_scene_of_only_zero_area_triangles_holds_nothing_and_misses() {
    let ctx = context();
    let mut zero_area = unit_tri();
    zero_area.v0[3] = 0.0;
    let scene = ctx
        .create_scene(&[zero_area, zero_area], Accel::Brute)
        .unwrap();
    assert_eq!(scene.stats().unwrap().device_bytes, 0);
    assert_eq!(cast_rays(&scene, &[down_z(0.0, 0.0)]), [miss()]);
}

#[test]
fn nearest_of_several() {
    let ctx = context();
    let far = tri([-1.0, -1.0, -9.0], [1.0, -1.0, -9.0], [0.0, 1.0, -9.0]);
    let near = tri([-1.0, -1.0, -2.0], [1.0, -1.0, -2.0], [0.0, 1.0, -2.0]);
    for accel in [Accel::Bvh, Accel::Brute] {
        let scene = ctx.create_scene(&[far, unit_tri(), near], accel).unwrap();
        let hits = cast_rays(&scene, &[down_z(0.0, 0.0)]);
        assert_eq!(
            hits[0],
            Hit {
                t: 2.0,
                prim: 2,
                a: 0.25,
                b: 0.5
            },
            "{accel:?}"
        );
    }
}

/// A big triangle at z = -5 seen through simple_view's 2x2 viewport.
fn pixel_scene_triangles() -> Vec<Triangle> {
    vec![tri(
        [-10.0, -10.0, -5.0],
        [10.0, -10.0, -5.0],
        [0.0, 10.0, -5.0],
    )]
}

#[test]
fn pixels_through_a_view_match_hand_computed_rays() {
    let ctx = context();
    let scene = ctx
        .create_scene(&pixel_scene_triangles(), Accel::Bvh)
        .unwrap();
    let view = simple_view(2, 2);
    let pixels = [[0u32, 0u32], [1, 1], [1, 0], [0, 1]];
    let mut hits = vec![miss(); 4];
    scene
        .query_pixels(Query::Nearest, &view, &pixels, &mut hits)
        .unwrap();
    // Pixel (0, 0): xn = -1 + 2 (0.5 / 2) = -0.5, yn = 1 - 2 (0.5 / 2) = 0.5, so the ray
    // runs along (-0.5, 0.5, -1) / sqrt(1.5) and meets z = -5 at (-2.5, 2.5, -5), at
    // t = 5 sqrt(1.5). From v0 = (-10, -10): (7.5, 12.5) = a (20, 0) + b (10, 20).
    let t = 5.0 * 1.5f64.sqrt();
    let expect = |p: [f64; 2]| {
        let b = (p[1] + 10.0) / 20.0;
        let a = (p[0] + 10.0 - 10.0 * b) / 20.0;
        (a, b)
    };
    let points = [[-2.5, 2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, -2.5]];
    for (i, (hit, p)) in hits.iter().zip(points).enumerate() {
        let (a, b) = expect(p);
        assert_eq!(hit.prim, 0, "pixel {i}");
        close(hit.t, t, &format!("pixel {i} t"));
        close(hit.a, a, &format!("pixel {i} a"));
        close(hit.b, b, &format!("pixel {i} b"));
    }
    // The same rays given explicitly land on the same hits.
    let s = 1.5f32.sqrt();
    let rays: Vec<_> = points
        .iter()
        .map(|p| {
            let d = [p[0] as f32 / 5.0 / s, p[1] as f32 / 5.0 / s, -1.0 / s];
            ray([0.0; 3], d, 0.0, f32::INFINITY)
        })
        .collect();
    for (i, (h, r)) in cast_rays(&scene, &rays).iter().zip(&hits).enumerate() {
        assert_eq!(h.prim, r.prim);
        close(h.t, f64::from(r.t), &format!("ray {i} t"));
        close(h.a, f64::from(r.a), &format!("ray {i} a"));
        close(h.b, f64::from(r.b), &format!("ray {i} b"));
    }
}

#[test]
fn pixel_depth_range_is_eye_depth() {
    let ctx = context();
    // Closer than the near plane (depth 0.5), then beyond the far plane (depth 200).
    let too_near = tri([-10.0, -10.0, -0.5], [10.0, -10.0, -0.5], [0.0, 10.0, -0.5]);
    let too_far = tri(
        [-10.0, -10.0, -200.0],
        [10.0, -10.0, -200.0],
        [0.0, 10.0, -200.0],
    );
    let scene = ctx.create_scene(&[too_near, too_far], Accel::Bvh).unwrap();
    let mut hits = vec![miss(); 1];
    scene
        .query_pixels(Query::Nearest, &simple_view(2, 2), &[[0, 0]], &mut hits)
        .unwrap();
    assert_eq!(hits[0], miss());
    let scene = ctx
        .create_scene(&[too_near, unit_tri(), too_far], Accel::Bvh)
        .unwrap();
    // A 1x1 view's only pixel looks straight down -z: depth 5 is inside [1, 100].
    scene
        .query_pixels(Query::Nearest, &simple_view(1, 1), &[[0, 0]], &mut hits)
        .unwrap();
    assert_eq!(
        hits[0],
        Hit {
            t: 5.0,
            prim: 1,
            a: 0.25,
            b: 0.5
        }
    );
}

#[test]
fn frame_mode_equals_pixel_mode() {
    // Small batches so the frame's first pixel advances across batches too.
    let ctx = context_with(Limits {
        batch_rays: 8,
        ..Limits::default()
    });
    let tris = vec![
        tri([-10.0, -10.0, -5.0], [10.0, -10.0, -5.0], [0.0, 10.0, -5.0]),
        tri([-0.3, -2.0, -3.0], [0.8, -1.0, -3.0], [0.1, 3.0, -4.0]),
    ];
    for accel in [Accel::Bvh, Accel::Brute] {
        let scene = ctx.create_scene(&tris, accel).unwrap();
        let view = simple_view(7, 5);
        let (first, count) = (3u32, 30usize);
        let mut frame = vec![miss(); count];
        scene
            .query_frame(Query::Nearest, &view, first, &mut frame)
            .unwrap();
        let pixels: Vec<[u32; 2]> = (first..first + count as u32)
            .map(|k| [k % 7, k / 7])
            .collect();
        let mut by_pixel = vec![miss(); count];
        scene
            .query_pixels(Query::Nearest, &view, &pixels, &mut by_pixel)
            .unwrap();
        assert_eq!(frame, by_pixel, "{accel:?}");
        assert!(frame.iter().any(|h| h.prim == 1) && frame.iter().any(|h| h.prim == 0));
        // The whole frame at once too.
        let mut all = vec![miss(); 35];
        scene
            .query_frame(Query::Nearest, &view, 0, &mut all)
            .unwrap();
        assert_eq!(&all[3..33], &frame[..], "{accel:?}");
    }
}

/// 70,001 triangles of which only the last lies on the rays' paths: a shader loop that
/// stops early (llvmpipe ends an invocation's loops after 65,535 iterations) or a chunk
/// plan that drops the tail reports a miss.
fn last_triangle_scene() -> Vec<Triangle> {
    let mut tris: Vec<Triangle> = (0..70_000)
        .map(|i| {
            let x = 100.0 + (i % 100) as f32 * 3.0;
            let y = (i / 100) as f32 * 3.0;
            tri([x, y, -5.0], [x + 2.0, y, -5.0], [x + 1.0, y + 2.0, -5.0])
        })
        .collect();
    tris.push(unit_tri());
    tris
}

fn grid_rays(n: usize) -> Vec<vkpick_engine::Ray> {
    (0..n)
        .map(|i| {
            let x = ((i % 50) as f32 - 25.0) / 100.0;
            let y = ((i / 50 % 50) as f32 - 25.0) / 100.0;
            down_z(x, y)
        })
        .collect()
}

fn check_last_triangle_hits(rays: &[vkpick_engine::Ray], hits: &[Hit], prim: i32) {
    for (i, (r, h)) in rays.iter().zip(hits).enumerate() {
        // p - v0 = (x + 1, y + 1) = a (2, 0) + b (1, 2).
        let (x, y) = (f64::from(r.origin[0]), f64::from(r.origin[1]));
        let b = (y + 1.0) / 2.0;
        let a = (x + 1.0 - b) / 2.0;
        assert_eq!(h.prim, prim, "ray {i}: {h:?}");
        // Translating the vertices to an off-centre origin rounds.
        close(h.t, 5.0, &format!("ray {i} t"));
        close(h.a, a, &format!("ray {i} a"));
        close(h.b, b, &format!("ray {i} b"));
    }
}

#[test]
fn only_the_last_of_70001_triangles_is_hit() {
    let ctx = context();
    for accel in [Accel::Bvh, Accel::Brute] {
        let scene = ctx.create_scene(&last_triangle_scene(), accel).unwrap();
        let rays = grid_rays(64);
        check_last_triangle_hits(&rays, &cast_rays(&scene, &rays), 70_000);
    }
}

#[test]
fn last_triangle_with_more_rays_than_a_batch_and_several_windows() {
    // Brute force's plan: 2,500 rays in batches of 1,000; the triangles in windows of
    // 30,000 (the shader then indexes tris[k - tri_base] with tri_base = 60,000 for the
    // last one).
    let ctx = context_with(Limits {
        batch_rays: 1000,
        window_triangles: 30_000,
        ..Limits::default()
    });
    let mut tris = last_triangle_scene();
    let scene = ctx.create_scene(&tris, Accel::Brute).unwrap();
    let rays = grid_rays(2500);
    check_last_triangle_hits(&rays, &cast_rays(&scene, &rays), 70_000);
    // A copy of the hit triangle in the second window wins the tie: prim is the global
    // index, not the index within its window.
    tris[45_000] = unit_tri();
    let scene = ctx.create_scene(&tris, Accel::Brute).unwrap();
    let rays = grid_rays(100);
    check_last_triangle_hits(&rays, &cast_rays(&scene, &rays), 45_000);
}

#[test]
fn more_rays_than_one_default_batch() {
    let ctx = context();
    let scene = ctx.create_scene(&[unit_tri()], Accel::Bvh).unwrap();
    let n = 256 * 1024 + 1000;
    let mut rays = grid_rays(n);
    // Every 7th ray misses: beside the triangle.
    for r in rays.iter_mut().step_by(7) {
        r.origin[0] += 10.0;
    }
    let hits = cast_rays(&scene, &rays);
    for (i, (r, h)) in rays.iter().zip(&hits).enumerate() {
        if i % 7 == 0 {
            assert_eq!(*h, miss(), "ray {i}");
        } else {
            assert_eq!(h.prim, 0, "ray {i}");
            close(h.t, 5.0, &format!("ray {i} t"));
            let b = (f64::from(r.origin[1]) + 1.0) / 2.0;
            close(h.b, b, &format!("ray {i} b"));
        }
    }
}

#[test]
fn invalid_arguments_are_reported() {
    let ctx = context();
    assert!(matches!(
        ctx.create_scene(&[], Accel::Bvh),
        Err(Error::InvalidArgument(_))
    ));
    let scene = ctx.create_scene(&[unit_tri()], Accel::Bvh).unwrap();
    let view = simple_view(4, 3);
    let mut hits = vec![miss(); 2];
    let err = scene
        .query_pixels(Query::Nearest, &view, &[[0, 0], [4, 0]], &mut hits)
        .unwrap_err();
    assert_eq!(
        err,
        Error::InvalidArgument("pixel 1 is (4, 0), outside the 4x3 view".into())
    );
    let err = scene
        .query_frame(Query::Nearest, &view, 11, &mut hits)
        .unwrap_err();
    assert!(
        matches!(&err, Error::InvalidArgument(m) if m.contains("11..13")),
        "{err}"
    );
    let mut bad = view;
    bad.size[1] = 0;
    assert!(matches!(
        scene.query_frame(Query::Nearest, &bad, 0, &mut hits),
        Err(Error::InvalidArgument(_))
    ));
    let mut bad = view;
    bad.eye[1] = f32::NAN;
    let err = scene
        .query_pixels(Query::Nearest, &bad, &[[0, 0], [1, 1]], &mut hits)
        .unwrap_err();
    assert_eq!(err, Error::InvalidArgument("view.eye[1] is NaN".into()));
    let mut r = down_z(0.0, 0.0);
    r.origin[3] = f32::NAN;
    let err = scene
        .query_rays(Query::Nearest, &[down_z(0.0, 0.0), r], &mut hits)
        .unwrap_err();
    assert_eq!(err, Error::InvalidArgument("ray 1.origin[3] is NaN".into()));
    // A length mismatch between inputs and hits.
    assert!(matches!(
        scene.query_rays(Query::Nearest, &[down_z(0.0, 0.0)], &mut hits),
        Err(Error::InvalidArgument(_))
    ));
    // The scene still works after refused calls.
    let hits = cast_rays(&scene, &[down_z(0.0, 0.0)]);
    assert_eq!(hits[0].prim, 0);
}

#[test]
fn scene_outlives_its_context() {
    let ctx = context();
    let scene = ctx.create_scene(&[unit_tri()], Accel::Bvh).unwrap();
    drop(ctx);
    let hits = cast_rays(&scene, &[down_z(0.0, 0.0)]);
    assert_eq!(hits[0], unit_tri_hit(0));
    assert_eq!(scene.validation_messages().unwrap(), 0);
}

#[test]
fn empty_casts_are_fine() {
    let ctx = context();
    let scene = ctx.create_scene(&[unit_tri()], Accel::Bvh).unwrap();
    scene.query_rays(Query::Nearest, &[], &mut []).unwrap();
    scene
        .query_frame(Query::Nearest, &simple_view(2, 2), 4, &mut [])
        .unwrap();
}

#[test]
fn a_wait_that_runs_out_is_a_timeout_and_the_scene_still_drops_cleanly() {
    // A zero fence timeout cannot be met by a second's worth of work.
    let ctx = context_with(Limits {
        fence_timeout: std::time::Duration::ZERO,
        ..Limits::default()
    });
    let staged = ctx.force_staged() || !ctx.device_info().device_local_mappable;
    if staged {
        // A staged upload waits for its copy, and that wait is bounded too: a copy of a
        // million triangles (48 MB, tens of milliseconds) surely outlasts a zero wait. The
        // scene is not made, and what the upload made is freed cleanly. (The cast's wait
        // below is the same bounded wait, submit.rs, which the unstaged run checks.)
        let big: Vec<Triangle> = (0..1_000_000)
            .map(|i| {
                let (x, y) = ((i % 1000) as f32 * 3.0, (i / 1000) as f32 * 3.0);
                tri([x, y, -5.0], [x + 2.0, y, -5.0], [x + 1.0, y + 2.0, -5.0])
            })
            .collect();
        match ctx.create_scene(&big, Accel::Brute) {
            Err(Error::Timeout) => {}
            Ok(_) => panic!("a staged upload of 48 MB met a zero wait: the wait is not bounded"),
            Err(e) => panic!("creating the scene: {e}"),
        }
    } else {
        // In place: no upload wait. Brute force: its 70,001 x 2,500 tests surely outlast a
        // zero wait.
        let scene = ctx
            .create_scene(&last_triangle_scene(), Accel::Brute)
            .expect("an unstaged scene is written in place, with no wait to run out");
        let rays = grid_rays(2500);
        let mut hits = vec![miss(); rays.len()];
        assert_eq!(
            scene.query_rays(Query::Nearest, &rays, &mut hits),
            Err(Error::Timeout)
        );
        // The submission is still in flight: the next call waits for it first (and times
        // out again), and dropping the scene waits for the device before freeing its buffers.
        assert_eq!(
            scene.query_rays(Query::Nearest, &rays, &mut hits),
            Err(Error::Timeout)
        );
        drop(scene);
    }
}
