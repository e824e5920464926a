//! The structs and constants of shaders/shared/types.h, generated from its C mode by
//! bindgen (build.rs): View, Triangle, Ray, Hit, MODE_*, WORKGROUP_SIZE, and the GLSL-named aliases their fields use (`vec4` is `[f32; 4]`).
//! bindgen checks each Rust layout against clang's at compile time, and src/vulkan/spirv.rs's
//! tests check them against the compiled shaders'.
//!
//! Every struct is bytemuck `Pod`: plain data copied to and from GPU buffers byte for byte.

pub use bytemuck::Pod;

#[allow(non_camel_case_types, dead_code)]
mod shared {
    include!(concat!(env!("OUT_DIR"), "/types.rs"));
}
pub use shared::*;

impl Hit {
    pub const MISS: Hit = Hit {
        t: f32::INFINITY,
        prim: -1,
        a: 0.0,
        b: 0.0,
    };
}
