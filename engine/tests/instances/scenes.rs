//! What the instanced-scene tests build and compare: the flattened soup (the oracle, by the
//! contract's formula, written here on its own), meshes, random matrices and placements,
//! views and rays, and the instanced scene checked against brute force on every query.

use crate::common::*;
use vkpick_engine::instances::quaternion_matrix;
use vkpick_engine::{Accel, Context, Hit, MeshInstance, Query, Ray, Scene, Triangle, View};

/// The contract's world vertex, written here on its own.
pub fn to_world(m: &[f64; 12], v: &[f32; 4]) -> [f32; 4] {
    let p = [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])];
    let r = |k: usize| {
        let a = m[4 * k] * p[0] + m[4 * k + 1] * p[1];
        let b = m[4 * k + 2] * p[2] + m[4 * k + 3];
        (a + b) as f32
    };
    [r(0), r(1), r(2), 0.0]
}

/// The flattened soup: gaps are zero-area triangles.
pub fn flatten(meshes: &[Vec<Triangle>], instances: &[MeshInstance]) -> Vec<Triangle> {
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
pub fn mesh_soup(n: usize, seed: u64) -> Vec<Triangle> {
    let mut r = Rng::new(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let c = [
            r.range64(-0.8, 0.8),
            r.range64(-0.8, 0.8),
            r.range64(-0.8, 0.8),
        ];
        let k = 0.2 * r.f64();
        let mut v = || {
            [
                (c[0] + r.range64(-k, k)) as f32,
                (c[1] + r.range64(-k, k)) as f32,
                (c[2] + r.range64(-k, k)) as f32,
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
pub fn grid(n: usize, x0: usize, x1: usize) -> Vec<Triangle> {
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
pub fn matrix(r: &mut Rng, scale: [f64; 3], t: [f64; 3]) -> [f64; 12] {
    let q = loop {
        let q = [
            r.range64(-1.0, 1.0),
            r.range64(-1.0, 1.0),
            r.range64(-1.0, 1.0),
            r.range64(-1.0, 1.0),
        ];
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        if n > 0.1 && n < 1.0 {
            break q.map(|v| v / n);
        }
    };
    let rot = quaternion_matrix(q);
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
pub fn view(eye: [f32; 3], at: [f32; 3], w: u32, h: u32) -> View {
    look_at(eye, at, w, h, |len| (len * 0.05, len * 3.0))
}

pub fn assert_same(got: &[Hit], want: &[Hit], what: &str) -> usize {
    assert_bit_same(got, want, what, ["instanced", "brute"])
}

pub fn frame(scene: &Scene, query: Query, v: &View) -> Vec<Hit> {
    let n = (v.size[0] * v.size[1]) as usize * query.slots() as usize;
    let mut hits = poisoned_hits(n);
    scene.query_frame(query, v, 0, &mut hits).unwrap();
    hits
}

pub fn rays(scene: &Scene, query: Query, rays: &[Ray]) -> Vec<Hit> {
    let mut hits = poisoned_hits(rays.len() * query.slots() as usize);
    scene.query_rays(query, rays, &mut hits).unwrap();
    hits
}

pub fn pixels(scene: &Scene, query: Query, v: &View, px: &[[u32; 2]]) -> Vec<Hit> {
    let mut hits = poisoned_hits(px.len() * query.slots() as usize);
    scene.query_pixels(query, v, px, &mut hits).unwrap();
    hits
}

/// Rays from around `centre` (radius `s`) towards points near it, some with intervals.
pub fn random_rays(r: &mut Rng, centre: [f64; 3], s: f64, n: usize) -> Vec<Ray> {
    (0..n)
        .map(|i| {
            let o = [
                centre[0] + r.range64(-2.0, 2.0) * s,
                centre[1] + r.range64(-2.0, 2.0) * s,
                centre[2] + 2.5 * s,
            ];
            let at = [
                centre[0] + r.range64(-0.7, 0.7) * s,
                centre[1] + r.range64(-0.7, 0.7) * s,
                centre[2] + r.range64(-0.7, 0.7) * s,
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
pub fn grazing_rays(
    r: &mut Rng,
    soup: &[Triangle],
    centre: [f64; 3],
    s: f64,
    n: usize,
) -> Vec<Ray> {
    let hittable: Vec<&Triangle> = soup.iter().filter(|t| t.v0[3] != 0.0).collect();
    (0..n)
        .map(|i| {
            let t = hittable[(r.f64() * hittable.len() as f64) as usize % hittable.len()];
            let v = [t.v0, t.v1, t.v2][i % 3];
            let w = [t.v0, t.v1, t.v2][(i + 1) % 3];
            // A vertex, or a point of an edge (rounded to float, so on it up to rounding).
            let f = if i % 2 == 0 { 0.0 } else { r.f64() as f32 };
            let p = [0, 1, 2].map(|k| v[k] + f * (w[k] - v[k]));
            let dist = s * [0.01, 1.0, 3.0, 100.0][i % 4];
            let mut d = [
                r.range64(-1.0, 1.0),
                r.range64(-1.0, 1.0),
                r.range64(-1.0, 1.0),
            ];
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

/// One instanced scene made twice, by the instanced BVH and by the instanced brute force,
/// with the meshes and the instances it holds.
pub struct ScenePair {
    pub inst: Scene,
    pub brute: Scene,
    meshes: Vec<Vec<Triangle>>,
    instances: Vec<MeshInstance>,
}

pub fn scene_pair(
    ctx: &Context,
    meshes: &[Vec<Triangle>],
    instances: &[MeshInstance],
) -> ScenePair {
    let refs: Vec<&[Triangle]> = meshes.iter().map(Vec::as_slice).collect();
    ScenePair {
        inst: ctx
            .create_instanced_scene(&refs, instances, Accel::Bvh)
            .unwrap(),
        brute: ctx
            .create_instanced_scene(&refs, instances, Accel::Brute)
            .unwrap(),
        meshes: meshes.to_vec(),
        instances: instances.to_vec(),
    }
}

impl ScenePair {
    /// Moves the instances of both scenes to `instances`' matrices.
    pub fn move_to(&mut self, instances: &[MeshInstance]) {
        let worlds: Vec<[f64; 12]> = instances.iter().map(|i| i.world).collect();
        for scene in [&self.inst, &self.brute] {
            scene.set_instance_transforms(&worlds).unwrap();
        }
        self.instances = instances.to_vec();
    }

    /// Every query on a frame, pixels and rays: the instanced BVH and the instanced brute
    /// force against brute force over the soup flattened here.
    pub fn check_all(&self, ctx: &Context, centre: [f64; 3], s: f64, seed: u64, what: &str) {
        let soup = flatten(&self.meshes, &self.instances);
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
                &frame(&self.inst, query, &v),
                &want,
                &format!("{what}: frame {query:?}"),
            );
            assert_same(
                &frame(&self.brute, query, &v),
                &want,
                &format!("{what}: brute frame {query:?}"),
            );
            let want = rays(&oracle, query, &rs);
            assert_same(
                &rays(&self.inst, query, &rs),
                &want,
                &format!("{what}: rays {query:?}"),
            );
            let want = pixels(&oracle, query, &v, &px);
            assert_same(
                &pixels(&self.inst, query, &v, &px),
                &want,
                &format!("{what}: pixels {query:?}"),
            );
        }
        let nearest = frame(&oracle, Query::Nearest, &v);
        assert_any(
            &frame(&self.inst, Query::Any, &v),
            &nearest,
            &format!("{what}: any frame"),
        );
        let nearest = rays(&oracle, Query::Nearest, &rs);
        assert_any(
            &rays(&self.inst, Query::Any, &rs),
            &nearest,
            &format!("{what}: any rays"),
        );
    }
}

/// A random world transform near `centre` at scale `s`: a rotation, a scale of 0.09 s to
/// 0.45 s per axis (negated on axis `mirror`), a translation within 0.7 s of `centre`.
fn random_world(r: &mut Rng, centre: [f64; 3], s: f64, mirror: Option<usize>) -> [f64; 12] {
    let k = s * 0.3;
    let mut scale = [
        k * r.range64(0.3, 1.5),
        k * r.range64(0.3, 1.5),
        k * r.range64(0.3, 1.5),
    ];
    if let Some(axis) = mirror {
        scale[axis] = -scale[axis];
    }
    let t = [
        centre[0] + r.range64(-0.7, 0.7) * s,
        centre[1] + r.range64(-0.7, 0.7) * s,
        centre[2] + r.range64(-0.7, 0.7) * s,
    ];
    matrix(r, scale, t)
}

/// Instances of two meshes over the cube of half-size `s` at `centre`: random rotations,
/// non-uniform scales (some mirrored), in order of their triangle ranges with gaps.
pub fn placements(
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
            // Some mirrored in y: negative determinant.
            let world = random_world(r, centre, s, (i % 3 == 1).then_some(1));
            let inst = MeshInstance {
                mesh,
                world,
                first_triangle: first,
            };
            first += meshes[mesh as usize].len() as u32 + (i % 2) as u32 * 5;
            inst
        })
        .collect()
}

pub fn moved(
    r: &mut Rng,
    instances: &[MeshInstance],
    centre: [f64; 3],
    s: f64,
) -> Vec<MeshInstance> {
    let mut out = instances.to_vec();
    for (i, inst) in out.iter_mut().enumerate() {
        inst.world = random_world(r, centre, s, (i % 4 == 2).then_some(0));
    }
    out
}
