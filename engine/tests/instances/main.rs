//! Instanced scenes (the two-level BVH) against brute force over the flattened soup, hit
//! for hit and bit for bit: the soup is made here, independently of the engine, by the
//! contract's formula (each local vertex through the instance's matrix in double, row r
//! `float((m0 x + m1 y) + (m2 z + m3))`, and the host's zero-area rule on the world
//! vertices). Random rotations, non-uniform scales, mirrors, large translations, tiny
//! scales, several meshes, many instances of one, every query on pixels, frames and rays,
//! before and after moving the instances several times; seams where two instances meet
//! along shared edges; the brute-force re-cast; memory; refusals. scenes.rs builds the soups,
//! matrices, views and rays and compares the scenes.

#[path = "../common/mod.rs"]
mod common;
mod scenes;

use common::*;
use scenes::*;
use vkpick_engine::{Accel, MeshInstance, Query, Ray, TileMode};

#[test]
fn instanced_scenes_agree_with_brute_force_over_the_flattened_soup_at_several_times() {
    let ctx = context();
    let meshes = vec![mesh_soup(200, 1), grid(6, 0, 6)];
    // Unit size at the origin, small meshes far out (exhaustive), tiny scales, and large
    // meshes far out (the bound holds for the grid's instances there).
    for (case, (centre, s)) in [
        ([0.0, 0.0, 0.0], 1.0),
        ([3e5, -2e5, 1e5], 10.0),
        ([0.0, 0.0, 0.0], 1e-3),
        ([1e6, 5e5, -2e6], 3e3),
    ]
    .into_iter()
    .enumerate()
    {
        let mut r = Rng::new(10 + case as u64);
        let mut instances = placements(&mut r, &meshes, 12, centre, s);
        let mut pair = scene_pair(&ctx, &meshes, &instances);
        for time in 0..3 {
            // Frames traversed, and through the bins of the flattened soup (made again
            // after each move, at the first frame).
            for mode in [TileMode::Always, TileMode::Never] {
                pair.inst.set_tile_mode(mode).unwrap();
                let what = format!("centre {centre:?} size {s}, time {time}, tiles {mode:?}");
                pair.check_all(&ctx, centre, s, 100 + time, &what);
            }
            let what = format!("centre {centre:?} size {s}, time {time}");
            // Small meshes far out are exhaustive; elsewhere the bound holds for the grid.
            let exhaustive = pair.inst.stats().unwrap().exhaustive_instances;
            assert!(
                case == 1 || exhaustive < 12,
                "{what}: {exhaustive} exhaustive"
            );
            instances = moved(&mut r, &instances, centre, s);
            pair.move_to(&instances);
        }
        let stats = pair.inst.stats().unwrap();
        assert_eq!(stats.instances, 12);
        // Binned once per time: the nearest and any-hit frames share one view.
        assert_eq!(stats.tile_frames, 3, "frames through the bins");
    }
}

#[test]
fn many_instances_of_one_mesh_and_exhaustive_ones_agree() {
    let ctx = context();
    // Translations of thousands, tiny scales: the margin's rounding bound fails for the
    // tiny ones, which are cast exhaustively, and holds for the others; a mesh with a
    // zero-area triangle is always exhaustive.
    let mut degenerate = mesh_soup(40, 3);
    degenerate.push(tri([0.0, 0.0, 0.0], [0.5, 0.5, 0.5], [1.0, 1.0, 1.0]));
    let meshes = vec![grid(6, 0, 6), degenerate];
    let centre = [2e3, 1e3, -3e3];
    let mut r = Rng::new(7);
    let mut first = 0;
    let instances: Vec<MeshInstance> = (0..60)
        .map(|i| {
            let mesh = u32::from(i % 10 == 9);
            let s = if i % 2 == 0 { 0.05 } else { 2.0 };
            let t = [
                centre[0] + r.range64(-20.0, 20.0),
                centre[1] + r.range64(-20.0, 20.0),
                centre[2] + r.range64(-20.0, 20.0),
            ];
            let inst = MeshInstance {
                mesh,
                world: matrix(&mut r, [s, s * 1.7, s * 0.6], t),
                first_triangle: first,
            };
            first += meshes[mesh as usize].len() as u32;
            inst
        })
        .collect();
    let pair = scene_pair(&ctx, &meshes, &instances);
    let stats = pair.inst.stats().unwrap();
    assert!(
        stats.exhaustive_instances > 0 && stats.exhaustive_instances < 60,
        "{stats:?}"
    );
    pair.check_all(&ctx, centre, 20.0, 5, "far and tiny");
}

#[test]
fn world_triangles_without_area_never_hit() {
    let ctx = context();
    // Collinear triangles with exact coordinates, placed by exact matrices (power-of-two
    // scales, axis swaps, integer translations), stay collinear: their world cross product
    // is exactly zero, and brute force over the soup skips them. Rays aimed at points of
    // their lines from every side; a few triangles with area so something is hit.
    let mut r = Rng::new(31);
    let mut mesh = Vec::new();
    let mut aims = Vec::new();
    for k in 0..200 {
        let p = [0, 1, 2].map(|_| (r.range64(-8.0, 8.0) as i32) as f32 * 0.125);
        let d = [0, 1, 2].map(|_| (r.range64(-4.0, 4.0) as i32) as f32 * 0.0625);
        let at = |s: f32| [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]];
        mesh.push(if k % 10 == 0 {
            tri(at(0.0), at(1.0), [p[0], p[1] + 0.25, p[2]])
        } else {
            tri(at(0.0), at(1.0), at(3.0))
        });
        aims.push((k, [at(0.5), at(2.0), at(0.0)]));
    }
    let m0 = [2.0, 0.0, 0.0, 3.0, 0.0, 0.5, 0.0, -1.0, 0.0, 0.0, 1.0, 2.0];
    let m1 = [0.0, 1.0, 0.0, -2.0, 0.0, 0.0, 4.0, 0.0, -1.0, 0.0, 0.0, 1.0];
    let instances = vec![
        MeshInstance {
            mesh: 0,
            world: m0,
            first_triangle: 0,
        },
        MeshInstance {
            mesh: 0,
            world: m1,
            first_triangle: 200,
        },
    ];
    let meshes = vec![mesh];
    let ScenePair { inst, brute, .. } = scene_pair(&ctx, &meshes, &instances);
    let soup = flatten(&meshes, &instances);
    assert!(
        soup.iter().filter(|t| t.v0[3] == 0.0).count() >= 300,
        "the placements keep them collinear"
    );
    let oracle = ctx.create_scene(&soup, Accel::Brute).unwrap();
    let mut rs = Vec::new();
    for inst_m in [&m0, &m1] {
        for (k, pts) in &aims {
            for (i, p) in pts.iter().enumerate() {
                let w = to_world(inst_m, &[p[0], p[1], p[2], 0.0]);
                let dir = [[1.0, 0.3, -0.2], [-0.1, 1.0, 0.7], [0.0, 0.0, -1.0]][(k + i) % 3];
                let o = [
                    w[0] - 3.0 * dir[0],
                    w[1] - 3.0 * dir[1],
                    w[2] - 3.0 * dir[2],
                ];
                rs.push(Ray {
                    origin: [o[0], o[1], o[2], 0.0],
                    direction: [w[0] - o[0], w[1] - o[1], w[2] - o[2], f32::INFINITY],
                });
            }
        }
    }
    for query in [Query::Nearest, Query::Hits(4)] {
        let want = rays(&oracle, query, &rs);
        assert_same(
            &rays(&inst, query, &rs),
            &want,
            &format!("zero area, {query:?}"),
        );
        assert_same(
            &rays(&brute, query, &rs),
            &want,
            &format!("zero area, brute {query:?}"),
        );
    }
}

#[test]
fn seams_between_instances_are_watertight() {
    let ctx = context();
    // Two halves of one grid as two meshes under the same matrix: their shared column of
    // vertices maps to the same world vertices, so rays through the seam must hit one.
    let n = 8;
    let meshes = vec![grid(n, 0, n / 2), grid(n, n / 2, n)];
    let mut r = Rng::new(11);
    for time in 0..3 {
        let tx = r.range64(-1.0, 1.0);
        let m = matrix(&mut r, [1.5, 0.7, 1.0], [tx, 0.5, -0.25]);
        let instances = vec![
            MeshInstance {
                mesh: 0,
                world: m,
                first_triangle: 0,
            },
            MeshInstance {
                mesh: 1,
                world: m,
                first_triangle: meshes[0].len() as u32,
            },
        ];
        let ScenePair { inst, brute, .. } = scene_pair(&ctx, &meshes, &instances);
        let soup = flatten(&meshes, &instances);
        let oracle = ctx.create_scene(&soup, Accel::Brute).unwrap();
        // Rays at points of the seam (local x = 0) and of the grid's shared edges, along
        // the grid's normal, from both sides.
        let mut rs = Vec::new();
        for k in 0..64 {
            let y = -1.0 + 2.0 * (k / 2) as f32 / 32.0;
            let x = if k % 3 == 0 {
                0.0
            } else {
                -1.0 + 2.0 * (1 + k % (n - 1)) as f32 / n as f32
            };
            let p = to_world(&m, &[x, y * 0.999, 0.0, 0.0]);
            let nrm = [m[2] as f32, m[6] as f32, m[10] as f32];
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            let o = [
                p[0] + 3.0 * side * nrm[0],
                p[1] + 3.0 * side * nrm[1],
                p[2] + 3.0 * side * nrm[2],
            ];
            rs.push(Ray {
                origin: [o[0], o[1], o[2], 0.0],
                direction: [p[0] - o[0], p[1] - o[1], p[2] - o[2], f32::INFINITY],
            });
        }
        let want = rays(&oracle, Query::Nearest, &rs);
        let got = rays(&inst, Query::Nearest, &rs);
        let hits = assert_same(&got, &want, &format!("seam, time {time}"));
        assert_eq!(
            hits,
            rs.len(),
            "a ray through a seam hits one side (time {time})"
        );
        assert_same(&rays(&brute, Query::Nearest, &rs), &want, "seam, brute");
        let want = rays(&oracle, Query::Hits(8), &rs);
        assert_same(&rays(&inst, Query::Hits(8), &rs), &want, "seam, hits");
    }
}

#[test]
fn rays_out_of_iterations_are_recast_by_brute_force_per_instance() {
    let ctx = context();
    let meshes = vec![mesh_soup(150, 4), grid(4, 0, 4)];
    let mut r = Rng::new(21);
    let instances = placements(&mut r, &meshes, 9, [1.0, 2.0, 3.0], 2.0);
    let ScenePair { inst, .. } = scene_pair(&ctx, &meshes, &instances);
    let oracle = ctx
        .create_scene(&flatten(&meshes, &instances), Accel::Brute)
        .unwrap();
    inst.set_max_iterations(3).unwrap();
    let rs = random_rays(&mut r, [1.0, 2.0, 3.0], 2.0, 200);
    for query in [Query::Nearest, Query::Hits(3), Query::Any] {
        let got = rays(&inst, query, &rs);
        let want = rays(&oracle, query, &rs);
        if query == Query::Any {
            assert_any(&got, &rays(&oracle, Query::Nearest, &rs), "any, recast");
        } else {
            assert_same(&got, &want, &format!("{query:?}, recast"));
        }
    }
    assert!(inst.stats().unwrap().retried_rays >= 400);
}

/// 24 rays a cell of the 100 x 100 grid of cells 3 apart, nearly straight down from z = 5
/// onto the middle of the cell.
fn rays_down_onto_cells(r: &mut Rng, cells: &[usize]) -> Vec<Ray> {
    let mut rs = Vec::new();
    for &c in cells {
        for _ in 0..24 {
            let (x, y) = (
                3.0 * (c % 100) as f64 + r.range64(-1.2, 1.2),
                3.0 * (c / 100) as f64 + r.range64(-1.2, 1.2),
            );
            rs.push(Ray {
                origin: [x as f32, y as f32, 5.0, 0.0],
                direction: [
                    r.range64(-0.01, 0.01) as f32,
                    r.range64(-0.01, 0.01) as f32,
                    -1.0,
                    f32::INFINITY,
                ],
            });
        }
    }
    rs
}

#[test]
fn ten_thousand_instances_cost_one_mesh_plus_a_record_each() {
    let ctx = context();
    let mesh = mesh_soup(1000, 9);
    let meshes = vec![mesh.clone()];
    // A 100 x 100 grid of cells 3 apart, each a turned copy of the mesh.
    let mut r = Rng::new(5);
    let place = |n: usize, r: &mut Rng| -> Vec<MeshInstance> {
        (0..n)
            .map(|i| MeshInstance {
                mesh: 0,
                world: matrix(
                    r,
                    [1.0, 1.0, 1.0],
                    [3.0 * (i % 100) as f64, 3.0 * (i / 100) as f64, 0.0],
                ),
                first_triangle: (i * 1000) as u32,
            })
            .collect()
    };
    let one = place(1, &mut r);
    let many = place(10_000, &mut r);
    let refs = [mesh.as_slice()];
    let small = ctx.create_instanced_scene(&refs, &one, Accel::Bvh).unwrap();
    let big = ctx
        .create_instanced_scene(&refs, &many, Accel::Bvh)
        .unwrap();
    assert_eq!(big.triangle_count(), 10_000_000);
    let (b1, b2) = (
        small.stats().unwrap().device_bytes,
        big.stats().unwrap().device_bytes,
    );
    let per_instance = (b2 - b1) as f64 / 9_999.0;
    assert!(
        per_instance < 512.0,
        "{per_instance} device bytes per instance ({b1} for one)"
    );
    // 100 of them (100,000 triangles flattened): under tiles::MAX_TRIANGLES, yet no
    // flattened soup is kept for the bins, since the mesh repeats (its bytes would be 48
    // a triangle), even after a frame asked for the bins. A lone instance keeps one
    // (48,000 bytes), which costs nothing saved, and only from its first frame on.
    let hundred = ctx
        .create_instanced_scene(&refs, &many[..100], Accel::Bvh)
        .unwrap();
    hundred.set_tile_mode(TileMode::Always).unwrap();
    let v = view([150.0, 1.5, 60.0], [150.0, 1.5, 0.0], 32, 24);
    frame(&hundred, Query::Nearest, &v);
    let b100 = hundred.stats().unwrap();
    assert!(
        (b100.device_bytes as f64) < b1 as f64 + 99.0 * 512.0,
        "{} device bytes for 100 instances, {b1} for one",
        b100.device_bytes
    );
    assert_eq!(b100.tile_frames, 0);
    small.set_tile_mode(TileMode::Always).unwrap();
    frame(&small, Query::Nearest, &v);
    let after = small.stats().unwrap();
    assert_eq!(after.tile_frames, 1);
    assert_eq!(
        after.device_bytes,
        b1 + 48_000,
        "the soup, made at the first frame"
    );
    // Rays down onto a few cells against brute force over those cells' instances (no other
    // instance reaches them), their prims mapped to the scene's numbering.
    let cells = [0usize, 1, 99, 100, 4321, 5050, 9999, 7777];
    let picked: Vec<MeshInstance> = cells
        .iter()
        .enumerate()
        .map(|(k, &c)| MeshInstance {
            first_triangle: (k * 1000) as u32,
            ..many[c]
        })
        .collect();
    let oracle = ctx
        .create_scene(&flatten(&meshes, &picked), Accel::Brute)
        .unwrap();
    let rs = rays_down_onto_cells(&mut r, &cells);
    let got = rays(&big, Query::Nearest, &rs);
    let mut want = rays(&oracle, Query::Nearest, &rs);
    for h in &mut want {
        if h.prim >= 0 {
            let k = h.prim as usize / 1000;
            h.prim = (cells[k] * 1000 + h.prim as usize % 1000) as i32;
        }
    }
    assert_same(&got, &want, "10,000 instances");
}

#[test]
fn bad_instanced_scenes_are_refused_by_name() {
    let ctx = context();
    let mesh = mesh_soup(10, 1);
    let refs = [mesh.as_slice()];
    let id = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let at = |mesh, first| MeshInstance {
        mesh,
        world: id,
        first_triangle: first,
    };
    let err = |instances: &[MeshInstance]| {
        ctx.create_instanced_scene(&refs, instances, Accel::Bvh)
            .err()
            .expect("refused")
            .to_string()
    };
    assert!(err(&[at(0, 0), at(1, 10)]).contains("instance 1: mesh 1 is out of range"));
    assert!(err(&[at(0, 0), at(0, 5)]).contains("instance 1: first_triangle 5"));
    assert!(err(&[at(0, 20), at(0, 0)]).contains("increasing order"));
    assert!(err(&[at(0, i32::MAX as u32 - 5)]).contains("at most"));
    let mut nan = at(0, 10);
    nan.world[5] = f64::INFINITY;
    assert!(err(&[at(0, 0), nan]).contains("instance 1: the world matrix has a non-finite entry"));
    let mut flat = at(0, 0);
    flat.world[10] = 0.0;
    assert!(err(&[flat]).contains("singular"));
    assert!(ctx
        .create_instanced_scene(&[], &[at(0, 0)], Accel::Bvh)
        .is_err());
    let scene = ctx
        .create_instanced_scene(&refs, &[at(0, 0), at(0, 10)], Accel::Bvh)
        .unwrap();
    let e = scene
        .set_instance_transforms(&[id])
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 world matrices for 2 instances"), "{e}");
    let mut bad = id;
    bad[0] = f64::NAN;
    let e = scene
        .set_instance_transforms(&[id, bad])
        .unwrap_err()
        .to_string();
    assert!(e.contains("instance 1"), "{e}");
    let plain = ctx.create_scene(&mesh, Accel::Bvh).unwrap();
    assert!(plain.set_instance_transforms(&[id]).is_err());
}

/// A random turn and scale placed within 100 of the origin.
fn far(r: &mut Rng, scale: [f64; 3]) -> [f64; 12] {
    let t = [
        r.range64(-100.0, 100.0),
        r.range64(-100.0, 100.0),
        r.range64(-100.0, 100.0),
    ];
    matrix(r, scale, t)
}

/// Prints the time of a top-level update for 1,000 moving instances (the placements, the
/// refit and the upload) and of a rebuild instead. A benchmark, not a test:
/// `cargo test --release --test instances -- --ignored --nocapture`.
#[test]
#[ignore]
fn bench_update_of_a_thousand_instances() {
    use std::time::Instant;
    let ctx = context();
    let mesh = mesh_soup(1000, 9);
    let mut r = Rng::new(3);
    let instances: Vec<MeshInstance> = (0..1000)
        .map(|i| MeshInstance {
            mesh: 0,
            world: far(&mut r, [1.0, 1.0, 1.0]),
            first_triangle: (i * 1000) as u32,
        })
        .collect();
    let scene = ctx
        .create_instanced_scene(&[mesh.as_slice()], &instances, Accel::Bvh)
        .unwrap();
    let frames: Vec<Vec<[f64; 12]>> = (0..100)
        .map(|_| (0..1000).map(|_| far(&mut r, [1.0, 1.2, 0.8])).collect())
        .collect();
    let mut times: Vec<f64> = frames
        .iter()
        .map(|w| {
            let t = Instant::now();
            scene.set_instance_transforms(w).unwrap();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!(
        "update of 1,000 instances (refit + upload): median {:.3} ms, min {:.3} ms, max {:.3} ms",
        times[50], times[0], times[99]
    );
    let boxes: Vec<vkpick_engine::bvh::Aabb> = frames[0]
        .iter()
        .map(|m| {
            let c = [m[3] as f32, m[7] as f32, m[11] as f32];
            vkpick_engine::bvh::Aabb {
                lo: c.map(|v| v - 2.0),
                hi: c.map(|v| v + 2.0),
            }
        })
        .collect();
    let amps = vec![40.0f32; 1000];
    let mut top = vkpick_engine::bvh::top::TopLevel::build(&boxes, &amps).unwrap();
    let mut build: Vec<f64> = (0..50)
        .map(|_| {
            let t = Instant::now();
            top = vkpick_engine::bvh::top::TopLevel::build(&boxes, &amps).unwrap();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    let mut refit: Vec<f64> = (0..50)
        .map(|_| {
            let t = Instant::now();
            top.refit(&boxes, &amps);
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    build.sort_by(f64::total_cmp);
    refit.sort_by(f64::total_cmp);
    println!(
        "top level of 1,000 boxes: build median {:.3} ms, refit median {:.3} ms",
        build[25], refit[25]
    );
}
