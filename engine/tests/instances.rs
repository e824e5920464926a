//! Instanced scenes (the two-level BVH) against brute force over the flattened soup, hit
//! for hit and bit for bit: the soup is made here, independently of the engine, by the
//! contract's formula (each local vertex through the instance's matrix in double, row r
//! `float((m0 x + m1 y) + (m2 z + m3))`, and the host's zero-area rule on the world
//! vertices). Random rotations, non-uniform scales, mirrors, large translations, tiny
//! scales, several meshes, many instances of one, every query on pixels, frames and rays,
//! before and after moving the instances several times; seams where two instances meet
//! along shared edges; the brute-force re-cast; memory; refusals.

mod common;

use common::*;
use vkpick_engine::{
    Accel, Context, Hit, MeshInstance, Query, Ray, Scene, TileMode, Triangle, View,
};

struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn u(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.u()
    }
}

fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Triangle {
    Triangle {
        v0: [a[0], a[1], a[2], 1.0],
        v1: [b[0], b[1], b[2], 0.0],
        v2: [c[0], c[1], c[2], 0.0],
    }
}

/// The contract's world vertex, written here on its own.
fn to_world(m: &[f64; 12], v: &[f32; 4]) -> [f32; 4] {
    let p = [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])];
    let r = |k: usize| {
        let a = m[4 * k] * p[0] + m[4 * k + 1] * p[1];
        let b = m[4 * k + 2] * p[2] + m[4 * k + 3];
        (a + b) as f32
    };
    [r(0), r(1), r(2), 0.0]
}

/// The flattened soup: gaps are zero-area triangles.
fn flatten(meshes: &[Vec<Triangle>], instances: &[MeshInstance]) -> Vec<Triangle> {
    let total = instances
        .iter()
        .map(|i| i.first_triangle as usize + meshes[i.mesh as usize].len())
        .max()
        .unwrap();
    let mut out = vec![tri([0.0; 3], [0.0; 3], [0.0; 3]); total];
    for inst in instances {
        for (j, t) in meshes[inst.mesh as usize].iter().enumerate() {
            let (a, b, c) = (
                to_world(&inst.world, &t.v0),
                to_world(&inst.world, &t.v1),
                to_world(&inst.world, &t.v2),
            );
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let cross = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let flag = if cross == [0.0; 3] { 0.0 } else { 1.0 };
            out[inst.first_triangle as usize + j] = Triangle {
                v0: [a[0], a[1], a[2], flag],
                v1: b,
                v2: c,
            };
        }
    }
    out
}

/// A soup of `n` triangles in the cube [-1, 1]^3 with slivers, coincident and tiny ones.
fn mesh_soup(n: usize, seed: u64) -> Vec<Triangle> {
    let mut r = Rng::new(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let c = [r.range(-0.8, 0.8), r.range(-0.8, 0.8), r.range(-0.8, 0.8)];
        let k = 0.2 * r.u();
        let mut v = || {
            [
                (c[0] + r.range(-k, k)) as f32,
                (c[1] + r.range(-k, k)) as f32,
                (c[2] + r.range(-k, k)) as f32,
            ]
        };
        let (a, b, d) = (v(), v(), v());
        let t = match out.len() % 5 {
            1 => tri(
                a,
                b,
                [
                    (a[0] + b[0]) * 0.5,
                    (a[1] + b[1]) * 0.5 + 1e-3,
                    (a[2] + b[2]) * 0.5,
                ],
            ),
            3 if !out.is_empty() => *out.last().unwrap(),
            _ => tri(a, b, d),
        };
        out.push(t);
    }
    out
}

/// An n x n grid of quads over [-1, 1]^2 at z = 0: shared edges everywhere.
fn grid(n: usize, x0: usize, x1: usize) -> Vec<Triangle> {
    let p = |i: usize, j: usize| {
        [
            -1.0 + 2.0 * i as f32 / n as f32,
            -1.0 + 2.0 * j as f32 / n as f32,
            0.0,
        ]
    };
    let mut out = Vec::new();
    for i in x0..x1 {
        for j in 0..n {
            out.push(tri(p(i, j), p(i + 1, j), p(i + 1, j + 1)));
            out.push(tri(p(i, j), p(i + 1, j + 1), p(i, j + 1)));
        }
    }
    out
}

/// Rotation by a random unit quaternion, scaled per axis, then translated.
fn matrix(r: &mut Rng, scale: [f64; 3], t: [f64; 3]) -> [f64; 12] {
    let q = loop {
        let q = [
            r.range(-1.0, 1.0),
            r.range(-1.0, 1.0),
            r.range(-1.0, 1.0),
            r.range(-1.0, 1.0),
        ];
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        if n > 0.1 && n < 1.0 {
            break q.map(|v| v / n);
        }
    };
    let [w, x, y, z] = q;
    let rot = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut m = [0.0; 12];
    for i in 0..3 {
        for k in 0..3 {
            m[4 * i + k] = rot[i][k] * scale[k];
        }
        m[4 * i + 3] = t[i];
    }
    m
}

/// A pinhole view from `eye` at `at`, w x h pixels, near and far from the distance.
fn view(eye: [f32; 3], at: [f32; 3], w: u32, h: u32) -> View {
    let n = [eye[0] - at[0], eye[1] - at[1], eye[2] - at[2]];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let z = [n[0] / len, n[1] / len, n[2] / len];
    let xl = (z[2] * z[2] + z[0] * z[0]).sqrt();
    let x = [z[2] / xl, 0.0, -z[0] / xl];
    let y = [
        z[1] * x[2] - z[2] * x[1],
        z[2] * x[0] - z[0] * x[2],
        z[0] * x[1] - z[1] * x[0],
    ];
    let near = len * 0.05;
    View {
        eye: [eye[0], eye[1], eye[2], 0.0],
        x: [x[0], x[1], x[2], 0.0],
        y: [y[0], y[1], y[2], 0.0],
        z: [z[0], z[1], z[2], 0.0],
        frustum: [-near * 0.6, near * 0.6, -near * 0.45, near * 0.45],
        depth: [near, len * 3.0, 0.0, 0.0],
        size: [w, h, 0, 0],
    }
}

fn assert_same(got: &[Hit], want: &[Hit], what: &str) -> usize {
    assert_eq!(got.len(), want.len());
    let mut hits = 0;
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            a.prim == b.prim
                && a.t.to_bits() == b.t.to_bits()
                && a.a.to_bits() == b.a.to_bits()
                && a.b.to_bits() == b.b.to_bits(),
            "{what}: ray {i}: instanced {a:?} brute {b:?}"
        );
        hits += usize::from(a.prim >= 0);
    }
    assert!(
        hits > 0,
        "{what}: nothing was hit; the comparison proves little"
    );
    hits
}

/// Any-hit answers: some hit exactly where the nearest query hits.
fn assert_any(any: &[Hit], nearest: &[Hit], what: &str) {
    for (i, (a, n)) in any.iter().zip(nearest).enumerate() {
        assert_eq!(
            a.prim >= 0,
            n.prim >= 0,
            "{what}: ray {i}: any {a:?} nearest {n:?}"
        );
    }
}

fn frame(scene: &Scene, query: Query, v: &View) -> Vec<Hit> {
    let n = (v.size[0] * v.size[1]) as usize * query.slots() as usize;
    let mut hits = poisoned_hits(n);
    scene.query_frame(query, v, 0, &mut hits).unwrap();
    hits
}

fn rays(scene: &Scene, query: Query, rays: &[Ray]) -> Vec<Hit> {
    let mut hits = poisoned_hits(rays.len() * query.slots() as usize);
    scene.query_rays(query, rays, &mut hits).unwrap();
    hits
}

fn pixels(scene: &Scene, query: Query, v: &View, px: &[[u32; 2]]) -> Vec<Hit> {
    let mut hits = poisoned_hits(px.len() * query.slots() as usize);
    scene.query_pixels(query, v, px, &mut hits).unwrap();
    hits
}

/// Rays from around `centre` (radius `s`) towards points near it, some with intervals.
fn random_rays(r: &mut Rng, centre: [f64; 3], s: f64, n: usize) -> Vec<Ray> {
    (0..n)
        .map(|i| {
            let o = [
                centre[0] + r.range(-2.0, 2.0) * s,
                centre[1] + r.range(-2.0, 2.0) * s,
                centre[2] + 2.5 * s,
            ];
            let at = [
                centre[0] + r.range(-0.7, 0.7) * s,
                centre[1] + r.range(-0.7, 0.7) * s,
                centre[2] + r.range(-0.7, 0.7) * s,
            ];
            let d = [at[0] - o[0], at[1] - o[1], at[2] - o[2]];
            let (tmin, tmax) = if i % 4 == 3 {
                (0.4, 0.9)
            } else {
                (0.0, f32::INFINITY)
            };
            Ray {
                origin: [o[0] as f32, o[1] as f32, o[2] as f32, tmin],
                direction: [d[0] as f32, d[1] as f32, d[2] as f32, tmax],
            }
        })
        .collect()
}

/// Rays aimed exactly at world vertices and edge points of the soup (where a triangle's box
/// is tight: its corners and faces), from near and far, some along an axis: the rays the
/// margin exists for.
fn grazing_rays(r: &mut Rng, soup: &[Triangle], centre: [f64; 3], s: f64, n: usize) -> Vec<Ray> {
    let hittable: Vec<&Triangle> = soup.iter().filter(|t| t.v0[3] != 0.0).collect();
    (0..n)
        .map(|i| {
            let t = hittable[(r.u() * hittable.len() as f64) as usize % hittable.len()];
            let v = [t.v0, t.v1, t.v2][i % 3];
            let w = [t.v0, t.v1, t.v2][(i + 1) % 3];
            // A vertex, or a point of an edge (rounded to float, so on it up to rounding).
            let f = if i % 2 == 0 { 0.0 } else { r.u() as f32 };
            let p = [0, 1, 2].map(|k| v[k] + f * (w[k] - v[k]));
            let dist = s * [0.01, 1.0, 3.0, 100.0][i % 4];
            let mut d = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
            if i % 5 == 0 {
                d = [0.0, 0.0, -1.0]; // axis-parallel
            }
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
            let o = [0, 1, 2].map(|k| (f64::from(p[k]) - dist * d[k] / len) as f32);
            let _ = centre;
            Ray {
                origin: [o[0], o[1], o[2], 0.0],
                direction: [p[0] - o[0], p[1] - o[1], p[2] - o[2], f32::INFINITY],
            }
        })
        .collect()
}

/// Every query on a frame, pixels and rays: the instanced BVH and the instanced brute force
/// against brute force over the soup flattened here.
#[allow(clippy::too_many_arguments)]
fn check_all(
    ctx: &Context,
    inst: &Scene,
    inst_brute: &Scene,
    meshes: &[Vec<Triangle>],
    instances: &[MeshInstance],
    centre: [f64; 3],
    s: f64,
    seed: u64,
    what: &str,
) {
    let soup = flatten(meshes, instances);
    let oracle = ctx.create_scene(&soup, Accel::Brute).unwrap();
    let c = centre.map(|v| v as f32);
    let v = view(
        [
            c[0] + 0.3 * s as f32,
            c[1] + 0.5 * s as f32,
            c[2] + 2.5 * s as f32,
        ],
        c,
        48,
        36,
    );
    let mut r = Rng::new(seed);
    let mut rs = random_rays(&mut r, centre, s, 300);
    rs.extend(grazing_rays(&mut r, &soup, centre, s, 300));
    let px: Vec<[u32; 2]> = (0..200).map(|i| [(i * 7) % 48, (i * 13) % 36]).collect();
    for query in [Query::Nearest, Query::Hits(4)] {
        let want = frame(&oracle, query, &v);
        assert_same(
            &frame(inst, query, &v),
            &want,
            &format!("{what}: frame {query:?}"),
        );
        assert_same(
            &frame(inst_brute, query, &v),
            &want,
            &format!("{what}: brute frame {query:?}"),
        );
        let want = rays(&oracle, query, &rs);
        assert_same(
            &rays(inst, query, &rs),
            &want,
            &format!("{what}: rays {query:?}"),
        );
        let want = pixels(&oracle, query, &v, &px);
        assert_same(
            &pixels(inst, query, &v, &px),
            &want,
            &format!("{what}: pixels {query:?}"),
        );
    }
    let nearest = frame(&oracle, Query::Nearest, &v);
    assert_any(
        &frame(inst, Query::Any, &v),
        &nearest,
        &format!("{what}: any frame"),
    );
    let nearest = rays(&oracle, Query::Nearest, &rs);
    assert_any(
        &rays(inst, Query::Any, &rs),
        &nearest,
        &format!("{what}: any rays"),
    );
}

fn scene_pair(
    ctx: &Context,
    meshes: &[Vec<Triangle>],
    instances: &[MeshInstance],
) -> (Scene, Scene) {
    let refs: Vec<&[Triangle]> = meshes.iter().map(Vec::as_slice).collect();
    (
        ctx.create_instanced_scene(&refs, instances, Accel::Bvh)
            .unwrap(),
        ctx.create_instanced_scene(&refs, instances, Accel::Brute)
            .unwrap(),
    )
}

/// Instances of two meshes over the cube of half-size `s` at `centre`: random rotations,
/// non-uniform scales (some mirrored), in order of their triangle ranges with gaps.
fn placements(
    r: &mut Rng,
    meshes: &[Vec<Triangle>],
    n: usize,
    centre: [f64; 3],
    s: f64,
) -> Vec<MeshInstance> {
    let mut first = 0u32;
    (0..n)
        .map(|i| {
            let mesh = (i % meshes.len()) as u32;
            let k = s * 0.3;
            let mut scale = [
                k * r.range(0.3, 1.5),
                k * r.range(0.3, 1.5),
                k * r.range(0.3, 1.5),
            ];
            if i % 3 == 1 {
                scale[1] = -scale[1]; // a mirror: negative determinant
            }
            let t = [
                centre[0] + r.range(-0.7, 0.7) * s,
                centre[1] + r.range(-0.7, 0.7) * s,
                centre[2] + r.range(-0.7, 0.7) * s,
            ];
            let inst = MeshInstance {
                mesh,
                world: matrix(r, scale, t),
                first_triangle: first,
            };
            first += meshes[mesh as usize].len() as u32 + (i % 2) as u32 * 5;
            inst
        })
        .collect()
}

fn moved(r: &mut Rng, instances: &[MeshInstance], centre: [f64; 3], s: f64) -> Vec<MeshInstance> {
    let mut out = instances.to_vec();
    for (i, inst) in out.iter_mut().enumerate() {
        let k = s * 0.3;
        let mut scale = [
            k * r.range(0.3, 1.5),
            k * r.range(0.3, 1.5),
            k * r.range(0.3, 1.5),
        ];
        if i % 4 == 2 {
            scale[0] = -scale[0];
        }
        let t = [
            centre[0] + r.range(-0.7, 0.7) * s,
            centre[1] + r.range(-0.7, 0.7) * s,
            centre[2] + r.range(-0.7, 0.7) * s,
        ];
        inst.world = matrix(r, scale, t);
    }
    out
}

fn move_to(scenes: &[&Scene], instances: &[MeshInstance]) {
    let worlds: Vec<[f64; 12]> = instances.iter().map(|i| i.world).collect();
    for s in scenes {
        s.set_instance_transforms(&worlds).unwrap();
    }
}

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
        let (inst, brute) = scene_pair(&ctx, &meshes, &instances);
        for time in 0..3 {
            // Frames traversed, and through the bins of the flattened soup (made again
            // after each move, at the first frame).
            for mode in [TileMode::Always, TileMode::Never] {
                inst.set_tile_mode(mode).unwrap();
                let what = format!("centre {centre:?} size {s}, time {time}, tiles {mode:?}");
                check_all(
                    &ctx,
                    &inst,
                    &brute,
                    &meshes,
                    &instances,
                    centre,
                    s,
                    100 + time,
                    &what,
                );
            }
            let what = format!("centre {centre:?} size {s}, time {time}");
            // Small meshes far out are exhaustive; elsewhere the bound holds for the grid.
            let exhaustive = inst.stats().unwrap().exhaustive_instances;
            assert!(
                case == 1 || exhaustive < 12,
                "{what}: {exhaustive} exhaustive"
            );
            instances = moved(&mut r, &instances, centre, s);
            move_to(&[&inst, &brute], &instances);
        }
        let stats = inst.stats().unwrap();
        assert_eq!(stats.instances, 12);
        // Binned once per time: the nearest and any-hit frames share one view.
        assert_eq!(stats.tile_frames, 3, "frames through the bins");
    }
    assert_no_validation_messages(&ctx);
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
                centre[0] + r.range(-20.0, 20.0),
                centre[1] + r.range(-20.0, 20.0),
                centre[2] + r.range(-20.0, 20.0),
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
    let (inst, brute) = scene_pair(&ctx, &meshes, &instances);
    let stats = inst.stats().unwrap();
    assert!(
        stats.exhaustive_instances > 0 && stats.exhaustive_instances < 60,
        "{stats:?}"
    );
    check_all(
        &ctx,
        &inst,
        &brute,
        &meshes,
        &instances,
        centre,
        20.0,
        5,
        "far and tiny",
    );
    assert_no_validation_messages(&ctx);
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
        let p = [0, 1, 2].map(|_| (r.range(-8.0, 8.0) as i32) as f32 * 0.125);
        let d = [0, 1, 2].map(|_| (r.range(-4.0, 4.0) as i32) as f32 * 0.0625);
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
    let (inst, brute) = scene_pair(&ctx, &meshes, &instances);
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
    assert_no_validation_messages(&ctx);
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
        let tx = r.range(-1.0, 1.0);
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
        let (inst, brute) = scene_pair(&ctx, &meshes, &instances);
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
    assert_no_validation_messages(&ctx);
}

#[test]
fn rays_out_of_iterations_are_recast_by_brute_force_per_instance() {
    let ctx = context();
    let meshes = vec![mesh_soup(150, 4), grid(4, 0, 4)];
    let mut r = Rng::new(21);
    let instances = placements(&mut r, &meshes, 9, [1.0, 2.0, 3.0], 2.0);
    let (inst, _) = scene_pair(&ctx, &meshes, &instances);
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
    assert_no_validation_messages(&ctx);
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
    let mut rs = Vec::new();
    for &c in &cells {
        for _ in 0..24 {
            let (x, y) = (
                3.0 * (c % 100) as f64 + r.range(-1.2, 1.2),
                3.0 * (c / 100) as f64 + r.range(-1.2, 1.2),
            );
            rs.push(Ray {
                origin: [x as f32, y as f32, 5.0, 0.0],
                direction: [
                    r.range(-0.01, 0.01) as f32,
                    r.range(-0.01, 0.01) as f32,
                    -1.0,
                    f32::INFINITY,
                ],
            });
        }
    }
    let got = rays(&big, Query::Nearest, &rs);
    let mut want = rays(&oracle, Query::Nearest, &rs);
    for h in &mut want {
        if h.prim >= 0 {
            let k = h.prim as usize / 1000;
            h.prim = (cells[k] * 1000 + h.prim as usize % 1000) as i32;
        }
    }
    assert_same(&got, &want, "10,000 instances");
    assert_no_validation_messages(&ctx);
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
    assert_no_validation_messages(&ctx);
}

/// A random turn and scale placed within 100 of the origin.
fn far(r: &mut Rng, scale: [f64; 3]) -> [f64; 12] {
    let t = [
        r.range(-100.0, 100.0),
        r.range(-100.0, 100.0),
        r.range(-100.0, 100.0),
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
