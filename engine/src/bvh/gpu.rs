//! `#[repr(C)]` mirrors of shaders/shared/bvh.h: the node and triangle texel format, the
//! traversal's fixed sizes and the BVH pipeline's push constants. Sizes and offsets are
//! checked at compile time.

use std::mem::{offset_of, size_of};

pub const BVH_BINDING_VIEW: u32 = 0;
pub const BVH_BINDING_NODES: u32 = 1;
pub const BVH_BINDING_TRIANGLES: u32 = 2;
pub const BVH_BINDING_PIXELS: u32 = 3;
pub const BVH_BINDING_RAYS: u32 = 4;
pub const BVH_BINDING_HITS: u32 = 5;

pub const BVH_NODE_TEXELS: u32 = 8;
pub const BVH_TRI_TEXELS: u32 = 3;
pub const BVH_WIDTH: usize = 4;
pub const BVH_MAX_LEAF: u32 = 4;
pub const BVH_EMPTY: u32 = 0xffff_ffff;
pub const BVH_LEAF_BIT: u32 = 0x8000_0000;
pub const BVH_LEAF_COUNT_SHIFT: u32 = 29;
pub const BVH_LEAF_FIRST_MASK: u32 = 0x1fff_ffff;
pub const BVH_MAX_DEPTH2: u32 = 40;
pub const BVH_STACK_SIZE: u32 = 60;
pub const BVH_MAX_ITERATIONS: u32 = 60_000;
pub const HIT_RETRY: i32 = -2;
pub const BVH_TILE: u32 = 8;
pub const BVH_MARGIN: f32 = 1.0 / 65536.0;

/// Push constants of the BVH pick pipeline.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BvhDispatch {
    pub mode: u32,
    pub count: u32,
    pub first: u32,
    pub first_row: u32,
    pub tiles_x: u32,
    pub brute: u32,
    pub tri_begin: u32,
    pub tri_end: u32,
    pub init: u32,
    pub max_iterations: u32,
    pub scene_extent: f32,
    pub root_amp: f32,
    pub scene_lo: [f32; 3],
    pub scene_hi: [f32; 3],
    pub pad: [u32; 2],
}

// SAFETY: a repr(C) struct of 4-byte scalars whose size is checked below (no padding);
// any bits are a valid u32/f32.
unsafe impl crate::gpu_types::Pod for BvhDispatch {}

const _: () = {
    assert!(size_of::<BvhDispatch>() == 80);
    assert!(offset_of!(BvhDispatch, tiles_x) == 16);
    assert!(offset_of!(BvhDispatch, brute) == 20);
    assert!(offset_of!(BvhDispatch, max_iterations) == 36);
    assert!(offset_of!(BvhDispatch, scene_extent) == 40);
    assert!(offset_of!(BvhDispatch, root_amp) == 44);
    assert!(offset_of!(BvhDispatch, scene_lo) == 48);
    assert!(offset_of!(BvhDispatch, scene_hi) == 60);
    // The stack bound of bvh.h: internal nodes at 4-wide depth <= (cap - 1) / 2, each level
    // leaving at most 3 entries.
    assert!(3 * ((BVH_MAX_DEPTH2 - 1) / 2 + 1) <= BVH_STACK_SIZE);
    assert!(BVH_MAX_LEAF <= 1 << (31 - BVH_LEAF_COUNT_SHIFT));
};

#[cfg(test)]
mod tests {
    use super::*;

    /// The constants must equal shaders/shared/bvh.h's (the header is the source).
    #[test]
    fn constants_match_the_shared_header() {
        let header = include_str!("../../../shaders/shared/bvh.h");
        let value = |name: &str| -> String {
            let line = header
                .lines()
                .find(|l| l.contains(&format!(" {name} = ")))
                .unwrap_or_else(|| panic!("{name} not in bvh.h"));
            let v = line.split(" = ").nth(1).unwrap();
            v[..v.find(';').unwrap()]
                .trim()
                .trim_end_matches('u')
                .to_owned()
        };
        let uint = |name: &str| -> u32 {
            let v = value(name);
            match v.strip_prefix("0x") {
                Some(hex) => u32::from_str_radix(hex, 16).unwrap(),
                None => v.parse().unwrap(),
            }
        };
        assert_eq!(uint("BVH_BINDING_VIEW"), BVH_BINDING_VIEW);
        assert_eq!(uint("BVH_BINDING_NODES"), BVH_BINDING_NODES);
        assert_eq!(uint("BVH_BINDING_TRIANGLES"), BVH_BINDING_TRIANGLES);
        assert_eq!(uint("BVH_BINDING_PIXELS"), BVH_BINDING_PIXELS);
        assert_eq!(uint("BVH_BINDING_RAYS"), BVH_BINDING_RAYS);
        assert_eq!(uint("BVH_BINDING_HITS"), BVH_BINDING_HITS);
        assert_eq!(uint("BVH_NODE_TEXELS"), BVH_NODE_TEXELS);
        assert_eq!(uint("BVH_TRI_TEXELS"), BVH_TRI_TEXELS);
        assert_eq!(uint("BVH_WIDTH") as usize, BVH_WIDTH);
        assert_eq!(uint("BVH_MAX_LEAF"), BVH_MAX_LEAF);
        assert_eq!(uint("BVH_EMPTY"), BVH_EMPTY);
        assert_eq!(uint("BVH_LEAF_BIT"), BVH_LEAF_BIT);
        assert_eq!(uint("BVH_LEAF_COUNT_SHIFT"), BVH_LEAF_COUNT_SHIFT);
        assert_eq!(uint("BVH_LEAF_FIRST_MASK"), BVH_LEAF_FIRST_MASK);
        assert_eq!(uint("BVH_MAX_DEPTH2"), BVH_MAX_DEPTH2);
        assert_eq!(uint("BVH_STACK_SIZE"), BVH_STACK_SIZE);
        assert_eq!(uint("BVH_MAX_ITERATIONS"), BVH_MAX_ITERATIONS);
        assert_eq!(value("HIT_RETRY").parse::<i32>().unwrap(), HIT_RETRY);
        assert_eq!(uint("BVH_TILE"), BVH_TILE);
        assert_eq!(
            value("BVH_MARGIN")
                .trim_end_matches('f')
                .parse::<f32>()
                .unwrap(),
            BVH_MARGIN
        );
    }
}
