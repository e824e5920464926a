//! The acceleration structure: a binned SAH BVH built on the host over both cores
//! (builder.rs, which sees only boxes), converted to a 4-wide GPU node format
//! (layout.rs, format in shaders/shared/bvh.h, mirrored in gpu.rs) that
//! shaders/pick_bvh.comp traverses. See docs/architecture.md, "The BVH".

mod aabb;
pub mod builder;
pub mod gpu;
pub mod layout;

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

/// Builds the GPU BVH of `triangles`. Zero-area triangles (v0.w == 0) are left out: they
/// never hit. Leaves report the original triangle indices.
pub fn build_bvh(triangles: &[Triangle], cfg: &BuildConfig) -> Result<GpuBvh> {
    let ids: Vec<u32> = (0..triangles.len() as u32)
        .filter(|&i| triangles[i as usize].v0[3] != 0.0)
        .collect();
    let boxes: Vec<Aabb> = ids
        .iter()
        .map(|&i| triangle_box(&triangles[i as usize]))
        .collect();
    let bvh = build(&boxes, cfg);
    layout::layout(&bvh, &ids, triangles)
}
