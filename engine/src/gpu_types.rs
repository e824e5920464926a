//! `#[repr(C)]` mirrors of the structs and constants in shaders/shared/types.h. The sizes
//! and field offsets are checked at compile time; a change on one side without the other
//! fails the build instead of corrupting buffers.

use std::mem::{offset_of, size_of};

pub const BINDING_VIEW: u32 = 0;
pub const BINDING_TRIANGLES: u32 = 1;
pub const BINDING_PIXELS: u32 = 2;
pub const BINDING_RAYS: u32 = 3;
pub const BINDING_HITS: u32 = 4;

pub const MODE_PIXELS: u32 = 0;
pub const MODE_FRAME: u32 = 1;
pub const MODE_RAYS: u32 = 2;

pub const WORKGROUP_SIZE: u32 = 64;

/// The camera: view frame, frustum on the near plane, pickable depth range, viewport.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct View {
    /// xyz: eye position (world).
    pub eye: [f32; 4],
    /// xyz: view frame x axis.
    pub x: [f32; 4],
    /// xyz: view frame y axis.
    pub y: [f32; 4],
    /// xyz: view frame z axis; the camera looks along -z.
    pub z: [f32; 4],
    /// l, r, b, t on the near plane.
    pub frustum: [f32; 4],
    /// n, f, 0, 0: eye depth range that can be picked.
    pub depth: [f32; 4],
    /// Viewport width w, height h, 0, 0.
    pub size: [u32; 4],
}

/// One triangle; `v0[3]` is 1 for a triangle that can be hit, 0 for a zero-area one.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Triangle {
    pub v0: [f32; 4],
    pub v1: [f32; 4],
    pub v2: [f32; 4],
}

/// An arbitrary ray; `origin[3]` is tmin and `direction[3]` is tmax.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ray {
    pub origin: [f32; 4],
    pub direction: [f32; 4],
}

/// The nearest hit of one ray; a miss is t = +inf, prim = -1, a = b = 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: i32,
    pub a: f32,
    pub b: f32,
}

impl Hit {
    pub const MISS: Hit = Hit {
        t: f32::INFINITY,
        prim: -1,
        a: 0.0,
        b: 0.0,
    };
}

/// Per-dispatch parameters (push constants).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Dispatch {
    pub mode: u32,
    pub count: u32,
    pub first: u32,
    pub tri_begin: u32,
    pub tri_end: u32,
    pub init: u32,
    pub tri_base: u32,
    pub pad1: u32,
}

const _: () = {
    assert!(size_of::<View>() == 112);
    assert!(offset_of!(View, eye) == 0);
    assert!(offset_of!(View, x) == 16);
    assert!(offset_of!(View, y) == 32);
    assert!(offset_of!(View, z) == 48);
    assert!(offset_of!(View, frustum) == 64);
    assert!(offset_of!(View, depth) == 80);
    assert!(offset_of!(View, size) == 96);

    assert!(size_of::<Triangle>() == 48);
    assert!(offset_of!(Triangle, v0) == 0);
    assert!(offset_of!(Triangle, v1) == 16);
    assert!(offset_of!(Triangle, v2) == 32);

    assert!(size_of::<Ray>() == 32);
    assert!(offset_of!(Ray, origin) == 0);
    assert!(offset_of!(Ray, direction) == 16);

    assert!(size_of::<Hit>() == 16);
    assert!(offset_of!(Hit, t) == 0);
    assert!(offset_of!(Hit, prim) == 4);
    assert!(offset_of!(Hit, a) == 8);
    assert!(offset_of!(Hit, b) == 12);

    assert!(size_of::<Dispatch>() == 32);
    assert!(offset_of!(Dispatch, mode) == 0);
    assert!(offset_of!(Dispatch, count) == 4);
    assert!(offset_of!(Dispatch, first) == 8);
    assert!(offset_of!(Dispatch, tri_begin) == 12);
    assert!(offset_of!(Dispatch, tri_end) == 16);
    assert!(offset_of!(Dispatch, init) == 20);
    assert!(offset_of!(Dispatch, tri_base) == 24);
    assert!(offset_of!(Dispatch, pad1) == 28);
};

/// Plain data that may be copied to and from GPU buffers byte for byte.
///
/// # Safety
/// Implementors are `#[repr(C)]` (or primitive) with no padding bytes, and every bit
/// pattern is a valid value.
pub unsafe trait Pod: Copy + 'static {}

// SAFETY: all of these are repr(C) structs of 4-byte scalars with sizes checked above (no
// padding), or arrays of u32; any bits are a valid f32/i32/u32.
unsafe impl Pod for View {}
// SAFETY: as above.
unsafe impl Pod for Triangle {}
// SAFETY: as above.
unsafe impl Pod for Ray {}
// SAFETY: as above.
unsafe impl Pod for Hit {}
// SAFETY: as above.
unsafe impl Pod for Dispatch {}
// SAFETY: as above.
unsafe impl Pod for [u32; 2] {}
