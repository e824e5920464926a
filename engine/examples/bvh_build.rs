//! Times the BVH build phase by phase on a generated soup of N triangles (default 1M), on
//! one thread and on all cores: `cargo run --release --example bvh_build [N]`. CPU time
//! per thread comes from /proc/thread-self/schedstat, so a loaded machine distorts it
//! less than wall time.

use std::time::Instant;

use vkpick_engine::bvh::{self, BuildConfig};
use vkpick_engine::Triangle;

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|w| w.parse().ok()))
        .unwrap_or(0)
}

fn soup(n: usize) -> Vec<Triangle> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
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

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let tris = soup(n);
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
        let ids: Vec<u32> = (0..n as u32).collect();
        let (w, c) = (Instant::now(), cpu_ns());
        let g = bvh::layout::layout(&b2, &ids, &amps, &tris, threads != 1).expect("layout");
        let t_layout = (w.elapsed().as_secs_f64(), (cpu_ns() - c) as f64 * 1e-9);
        let w = Instant::now();
        let g2 = bvh::build_bvh(&tris, &cfg).expect("build");
        let total = w.elapsed().as_secs_f64();
        assert_eq!(g2.nodes.len(), g.nodes.len());
        println!(
            "threads {}: prep {:.0} ms (cpu {:.0}), build {:.0} ms (main-thread cpu {:.0}), \
             layout {:.0} ms (cpu {:.0}); build_bvh {:.0} ms = {:.2} Mtris/s",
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
            n as f64 / total / 1e6
        );
    }
}
