//! Times the BVH build phase by phase on a generated soup of N triangles (default 1M), a
//! 1M-triangle grid of quads (`grid`, which the build pairs up) or the triangles of an OBJ
//! file, on one thread and on all cores:
//! `cargo run --release --example bvh_build [N | grid | mesh.obj]`. It also prints the binary
//! tree's SAH cost (internal nodes cost 1, each triangle 1, areas relative to the root's)
//! and a hash of the tree, so a change to the builder can show it builds the same tree. CPU time
//! per thread comes from /proc/thread-self/schedstat, so a loaded machine distorts it
//! less than wall time.

use std::time::Instant;

use vkpick_engine::bvh::{self, BuildConfig};
use vkpick_engine::Triangle;

#[path = "../tests/common/rng.rs"]
#[allow(dead_code)] // the tests use all of it
mod rng;
use rng::Rng;

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|w| w.parse().ok()))
        .unwrap_or(0)
}

fn soup(n: usize) -> Vec<Triangle> {
    let mut rng = Rng::new(1);
    let mut u = move || rng.f32() * 2.0 - 1.0;
    (0..n)
        .map(|_| {
            let c = [u() * 100.0, u() * 100.0, u() * 100.0];
            let mut v = |w: f32| [c[0] + u(), c[1] + u(), c[2] + u(), w];
            Triangle {
                v0: v(1.0),
                v1: v(0.0),
                v2: v(0.0),
            }
        })
        .collect()
}

/// A w x h grid of quads on a wavy surface, each quad's two triangles next to each other
/// (the order meshes from modelling tools have): the input the build pairs up.
fn grid(w: usize, h: usize) -> Vec<Triangle> {
    let p = |x: usize, y: usize| {
        let (fx, fy) = (x as f32 * 0.01, y as f32 * 0.01);
        [fx, fy, (fx * 7.0).sin() * (fy * 5.0).cos() * 0.2, 1.0]
    };
    let mut out = Vec::with_capacity(2 * w * h);
    for j in 0..h {
        for i in 0..w {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            out.push(Triangle {
                v0: a,
                v1: b,
                v2: c,
            });
            out.push(Triangle {
                v0: a,
                v1: c,
                v2: d,
            });
        }
    }
    out
}

/// The triangles of an OBJ file (`v` and `f` lines; polygons fanned).
fn obj(path: &str) -> Vec<Triangle> {
    let text = std::fs::read_to_string(path).expect("read the OBJ file");
    let mut v: Vec<[f32; 3]> = Vec::new();
    let mut tris = Vec::new();
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let c: Vec<f32> = w.take(3).map(|x| x.parse().expect("vertex")).collect();
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let idx: Vec<usize> = w
                    .map(|x| {
                        let i: i64 = x.split('/').next().unwrap().parse().expect("face");
                        if i < 0 {
                            (v.len() as i64 + i) as usize
                        } else {
                            i as usize - 1
                        }
                    })
                    .collect();
                for k in 1..idx.len().saturating_sub(1) {
                    let p = |i: usize, w: f32| [v[i][0], v[i][1], v[i][2], w];
                    tris.push(Triangle {
                        v0: p(idx[0], 1.0),
                        v1: p(idx[k], 0.0),
                        v2: p(idx[k + 1], 0.0),
                    });
                }
            }
            _ => {}
        }
    }
    tris
}

/// SAH cost of the binary tree, and an FNV-1a hash of its nodes and primitive order.
fn sah_and_hash(b: &bvh::Bvh2) -> (f64, u64) {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: u32| {
        h ^= u64::from(x);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    let root = f64::from(b.nodes[0].bounds.half_area());
    let mut cost = 0.0;
    for n in &b.nodes {
        for k in 0..3 {
            eat(n.bounds.lo[k].to_bits());
            eat(n.bounds.hi[k].to_bits());
        }
        let a = f64::from(n.bounds.half_area()) / root;
        if n.is_leaf() {
            let (first, count) = n.prims();
            eat(first);
            eat(count);
            cost += a * f64::from(count);
        } else {
            let (l, r) = n.children();
            eat(l);
            eat(r);
            cost += a;
        }
    }
    for &p in &b.prims {
        eat(p);
    }
    (cost, h)
}

fn main() {
    let arg = std::env::args().nth(1);
    let tris = match arg.as_deref() {
        Some(a) if a.ends_with(".obj") => obj(a),
        Some("grid") => grid(1000, 500),
        a => soup(a.and_then(|a| a.parse().ok()).unwrap_or(1_000_000)),
    };
    let n = tris.len();
    for threads in [1, 0] {
        let cfg = BuildConfig {
            threads,
            ..BuildConfig::default()
        };
        let (w, c) = (Instant::now(), cpu_ns());
        let boxes: Vec<_> = tris.iter().map(bvh::triangle_box).collect();
        let amps: Vec<f32> = tris.iter().map(bvh::amplification).collect();
        let t_prep = (w.elapsed().as_secs_f64(), (cpu_ns() - c) as f64 * 1e-9);
        let (w, c) = (Instant::now(), cpu_ns());
        let b2 = bvh::build(&boxes, &cfg);
        let t_build = (w.elapsed().as_secs_f64(), (cpu_ns() - c) as f64 * 1e-9);
        let (sah, hash) = sah_and_hash(&b2);
        println!("{n} triangles: SAH cost {sah:.3}, tree hash {hash:016x}");
        let none = bvh::layout::NO_TRIANGLE;
        let groups: Vec<bvh::layout::Group> =
            (0..n as u32).map(|i| [i, none, none, none]).collect();
        let (w, c) = (Instant::now(), cpu_ns());
        let g = bvh::layout::layout(&b2, &groups, &amps, &tris, threads != 1).expect("layout");
        let t_layout = (w.elapsed().as_secs_f64(), (cpu_ns() - c) as f64 * 1e-9);
        let w = Instant::now();
        let g2 = bvh::build_bvh(&tris, &cfg).expect("build");
        let total = w.elapsed().as_secs_f64();
        assert_eq!(g2.triangle_count(), g.triangle_count());
        println!(
            "threads {}: prep {:.0} ms (cpu {:.0}), build {:.0} ms (main-thread cpu {:.0}), \
             layout {:.0} ms (cpu {:.0}); build_bvh {:.0} ms = {:.2} Mtris/s, {} nodes ({} from singles)",
            if threads == 0 {
                "all".into()
            } else {
                threads.to_string()
            },
            t_prep.0 * 1e3,
            t_prep.1 * 1e3,
            t_build.0 * 1e3,
            t_build.1 * 1e3,
            t_layout.0 * 1e3,
            t_layout.1 * 1e3,
            total * 1e3,
            n as f64 / total / 1e6,
            g2.node_count(),
            g.node_count()
        );
    }
}
