//! The structs and constants of shaders/shared/bvh.h, generated from its C mode by bindgen
//! (build.rs): the node and triangle texel format, the traversal's fixed sizes and the BVH
//! pipeline's push constants (BvhDispatch), with bindgen's compile-time layout checks.

// bindgen writes BVH_MARGIN (2^-16, exact in f32) with all its decimal digits.
#[allow(non_camel_case_types, dead_code, clippy::excessive_precision)]
mod shared {
    include!(concat!(env!("OUT_DIR"), "/bvh.rs"));
}
pub use shared::*;

/// Children per node, as an array length (shadows the generated `u32`).
pub const BVH_WIDTH: usize = shared::BVH_WIDTH as usize;

const _: () = {
    // The stack bound of bvh.h: internal nodes at 4-wide depth <= (cap - 1) / 2, each level
    // leaving at most 3 entries.
    assert!(3 * ((BVH_MAX_DEPTH2 - 1) / 2 + 1) <= BVH_STACK_SIZE);
    assert!(BVH_MAX_LEAF <= 1 << (31 - BVH_LEAF_COUNT_SHIFT));
};

impl BvhDispatch {
    /// The scene fields of a traversal's push constants (the rest zero): the box of the
    /// root, its largest |coordinate| `extent` and the root's error amplitude `root_amp`.
    pub fn scene(scene_box: &super::Aabb, extent: f32, root_amp: f32) -> BvhDispatch {
        let (lo, hi) = (scene_box.lo, scene_box.hi);
        BvhDispatch {
            scene_extent: extent,
            root_amp,
            scene_lo_x: lo[0],
            scene_lo_y: lo[1],
            scene_lo_z: lo[2],
            scene_hi_x: hi[0],
            scene_hi_y: hi[1],
            scene_hi_z: hi[2],
            ..BvhDispatch::default()
        }
    }
}
