//! The C ABI, one file per area; cbindgen writes its header, include/vkpick_engine.h,
//! from these files. Every exported body runs inside `catch_unwind`; failures return a
//! status and leave a message for `vkp_last_error` on the calling thread. Null pointers are
//! reported as VKP_INVALID_ARGUMENT, never dereferenced.

// cbindgen writes the header's functions module by module in this order (each in a group
// of its own, which rustfmt keeps as it is).
mod error;

mod context;

mod scene;

mod bvh;

mod instances;

mod query;

mod pointers;

use std::ffi::c_char;

pub use bvh::*;
pub use context::*;
pub use error::*;
pub use instances::*;
pub use query::*;
pub use scene::*;

use crate::gpu_types::{Hit, Ray, Triangle, View};

// The shared structs of shaders/shared/types.h are the ABI's own: the header includes
// types.h and names them VkpView, VkpTriangle, VkpRay and VkpHit (typedefs of the C mode's
// structs in C and of vkpick::gpu's in C++), so callers pass them without a copy or a cast.
pub type VkpView = View;
pub type VkpTriangle = Triangle;
pub type VkpRay = Ray;
pub type VkpHit = Hit;

/// The engine version, a static NUL-terminated string.
#[no_mangle]
pub extern "C" fn vkp_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
