//! A BVH built on the host with no device, and the scene uploaded from it to any context.

use super::context::VkpContext;
use super::error::{guard, invalid, VkpStatus};
use super::pointers::{as_ref, as_slice, destroy_boxed, out_param};
use super::scene::VkpScene;
use super::VkpTriangle;
use crate::HostBvh;

/// A BVH built on the host, with no device (opaque): vkp_bvh_build makes it, and
/// vkp_scene_create_from_bvh uploads it to any context without building it again.
pub struct VkpBvh {
    pub(super) inner: HostBvh,
}

/// Builds the BVH of count triangles (count > 0) on the host, as vkp_scene_create's BVH
/// scene would (the same tree and answers; triangle i is prim i), with no device or
/// context. Destroy it with vkp_bvh_destroy; scenes made from it do not need it to live.
///
/// # Safety
/// triangles points to count VkpTriangle; out is writable.
#[no_mangle]
pub unsafe extern "C" fn vkp_bvh_build(
    triangles: *const VkpTriangle,
    count: u32,
    out: *mut *mut VkpBvh,
) -> VkpStatus {
    guard(|| {
        out_param(out, "out")?;
        if count == 0 {
            return Err(invalid("count is 0; a BVH needs at least one triangle"));
        }
        // SAFETY: the caller's contract.
        let triangles = unsafe { as_slice(triangles, count, "triangles") }?;
        let bvh = Box::new(VkpBvh {
            inner: HostBvh::build(triangles)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(bvh)) };
        Ok(())
    })
}

/// Destroys a host BVH (NULL is fine). Scenes made from it stay usable.
///
/// # Safety
/// bvh is NULL or from vkp_bvh_build, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn vkp_bvh_destroy(bvh: *mut VkpBvh) {
    // SAFETY: the pointer came from Box::into_raw in vkp_bvh_build (or is NULL).
    unsafe { destroy_boxed(bvh) }
}

/// Uploads a host BVH to ctx's device: a BVH scene (VKP_ACCEL_BVH) answering exactly as
/// vkp_scene_create's of the same triangles, built nowhere here (its stats' build_ms is 0).
///
/// # Safety
/// ctx is a live context; bvh is a live VkpBvh; out is writable.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_create_from_bvh(
    ctx: *mut VkpContext,
    bvh: *const VkpBvh,
    out: *mut *mut VkpScene,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let ctx = unsafe { as_ref(ctx.cast_const(), "ctx") }?;
        // SAFETY: the caller's contract.
        let bvh = unsafe { as_ref(bvh, "bvh") }?;
        out_param(out, "out")?;
        let scene = Box::new(VkpScene {
            inner: ctx.inner.create_scene_from_bvh(&bvh.inner)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(scene)) };
        Ok(())
    })
}
