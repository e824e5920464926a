//! The acceleration structure: a binned SAH BVH built on the host over both cores
//! (builder.rs, which sees only boxes), converted to a 4-wide GPU node format
//! (layout.rs, format in shaders/shared/bvh.h, mirrored in gpu.rs) that
//! shaders/pick_bvh.comp traverses. See docs/architecture.md, "The BVH".

mod aabb;
pub mod builder;
pub mod gpu;
pub mod layout;
mod parallel;

pub use aabb::Aabb;
pub use builder::{build, BuildConfig, Bvh2};
pub use layout::GpuBvh;

use crate::error::Result;
use crate::gpu_types::Triangle;

/// The box of a triangle's three vertices (exact).
pub fn triangle_box(t: &Triangle) -> Aabb {
    Aabb::of_points(&[
        [t.v0[0], t.v0[1], t.v0[2]],
        [t.v1[0], t.v1[1], t.v1[2]],
        [t.v2[0], t.v2[1], t.v2[2]],
    ])
}

/// How much the watertight test's reach exceeds a triangle near its corners:
/// 2 / sin(smallest angle), at least 2 (see BVH_MARGIN in shaders/shared/bvh.h). Computed
/// in double precision; capped so the shader's products stay finite.
pub fn amplification(t: &Triangle) -> f32 {
    let p = [t.v0, t.v1, t.v2].map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]);
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let mut min_sin = f64::INFINITY;
    for k in 0..3 {
        let (a, b) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
        let c = cross(a, b);
        let s = dot(c, c).sqrt() / (dot(a, a).sqrt() * dot(b, b).sqrt());
        min_sin = min_sin.min(if s.is_nan() { 0.0 } else { s });
    }
    (2.0 / min_sin).clamp(2.0, 1e30) as f32
}

/// Builds the GPU BVH of `triangles`. Zero-area triangles (v0.w == 0) are left out: they
/// never hit. Leaves report the original triangle indices.
pub fn build_bvh(triangles: &[Triangle], cfg: &BuildConfig) -> Result<GpuBvh> {
    let ids: Vec<u32> = (0..triangles.len() as u32)
        .filter(|&i| triangles[i as usize].v0[3] != 0.0)
        .collect();
    parallel::with_pool(builder::threads(cfg), ids.len(), |par| {
        let boxes: Vec<Aabb> = parallel::map(par, &ids, |&i| triangle_box(&triangles[i as usize]));
        // The boxes feed the build; the amplifications are only needed by the layout, so
        // they are computed beside the build (a worker takes them while the other builds).
        let (bvh, amps) = parallel::join(
            par,
            || build(&boxes, cfg),
            || parallel::map(par, &ids, |&i| amplification(&triangles[i as usize])),
        );
        drop(boxes);
        layout::layout(&bvh, &ids, &amps, triangles, par)
    })
}
