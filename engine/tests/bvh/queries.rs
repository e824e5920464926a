//! The queries beyond the nearest hit (every hit up to K, any hit) through the BVH against
//! brute force, with brute force's lists checked against its own nearest hits.

use crate::common::*;
use crate::soups::*;
use vkpick_engine::{Accel, Hit, Query, Ray};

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

#[test]
fn k_hit_frames_agree_with_brute_force_and_its_nearest_hits() {
    let ctx = context();
    for (i, &scale) in [1e-3f32, 1.0, 1e5].iter().enumerate() {
        let (bvh, brute) = both(&ctx, &soup(3000, scale, 300 + i as u64));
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
}

#[test]
fn a_shorter_list_is_the_start_of_a_longer_one() {
    let ctx = context();
    let (bvh, brute) = both(&ctx, &soup(4000, 1.0, 41));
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
}

#[test]
fn k_hit_rays_agree_including_intervals() {
    let ctx = context();
    let (bvh, brute) = both(&ctx, &soup(5000, 10.0, 43));
    let mut r = Rng::new(12);
    let rays: Vec<Ray> = (0..6000)
        .map(|i| {
            let (o, d) = ray_at_soup(&mut r, i);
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
}

#[test]
fn rays_along_shared_edges_report_every_triangle_of_the_edge() {
    // The grid of quads: a ray straight down a shared vertex of four quads is accepted by
    // up to six triangles, all at the same t; each is reported, lowest index first.
    let ctx = context();
    let (bvh, brute) = both(&ctx, &grid_quads(8));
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
}

#[test]
fn long_lists_span_batches_and_small_chunks() {
    // 1024 slots: a batch of 64 rays fills the hit buffer (the batch layer takes fewer rays
    // per batch) and brute force tests 57 triangles per dispatch (its loop budget).
    let ctx = context_with(vkpick_engine::Limits {
        batch_rays: 64,
        ..Default::default()
    });
    let (bvh, brute) = both(&ctx, &soup(1500, 1.0, 47));
    let view = view_of(1.0, 40, 30, 5);
    let k = vkpick_engine::gpu_types::QUERY_MAX_SLOTS;
    let b = frame_query(&brute, Query::Hits(k), &view);
    assert_lists(&b, &frame(&brute, &view), k as usize, "K = max");
    assert_same(&frame_query(&bvh, Query::Hits(k), &view), &b, "K = max");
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
}
