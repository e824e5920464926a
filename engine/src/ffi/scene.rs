//! Scenes of triangles: their creation with an acceleration, their stats and their end.

use super::context::VkpContext;
use super::error::{guard, invalid, VkpStatus};
use super::pointers::{as_ref, as_slice, destroy_boxed, out_param, read_into};
use super::VkpTriangle;
use crate::{Accel, Result, Scene};

/// How a scene finds the nearest triangle. Both answer exactly the same (the conventions'
/// nearest hit and tie rule).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum VkpAccel {
    /// A BVH built on the host and traversed in the shader (the default).
    VKP_ACCEL_BVH = 0,
    /// Every ray against every triangle: the oracle.
    VKP_ACCEL_BRUTE = 1,
}

/// How to create a scene. A NULL desc (or a zeroed one) means the defaults.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct VkpSceneDesc {
    /// A VkpAccel value.
    pub accel: u32,
}

/// What a scene holds on the device, and what building it took.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct VkpSceneStats {
    /// The scene's VkpAccel value.
    pub accel: u32,
    /// 1 when the scene data went through a staging buffer and a copy (a discrete GPU
    /// without resizable BAR, or VKPICK_FORCE_STAGED), else 0.
    pub staged: u32,
    /// Triangles given to the scene.
    pub triangles: u64,
    /// Triangles in the BVH (zero-area ones are left out); 0 for brute force.
    pub bvh_triangles: u64,
    /// BVH nodes; 0 for brute force.
    pub nodes: u64,
    /// Device bytes of the geometry: BVH nodes and leaf-ordered triangles, or the triangles.
    pub device_bytes: u64,
    /// device_bytes / triangles.
    pub bytes_per_triangle: f64,
    /// Milliseconds the BVH build took on the host when the scene was made (0 for brute
    /// force, and for a scene uploaded from a VkpBvh built before).
    pub build_ms: f64,
    /// The deepest traversal stack the BVH can need (0 for brute force).
    pub max_stack: u32,
    /// 1 when the scene's mapped ray and hit buffers are non-coherent memory (or treated
    /// as such under VKPICK_FORCE_STAGED): host writes are flushed, reads invalidated.
    pub non_coherent: u32,
    /// Rays whose traversal ran out of iterations and were cast again by brute force.
    pub retried_rays: u64,
    /// Frame views cast through screen-tile bins rather than the BVH traversal.
    pub tile_frames: u64,
    /// Instances of an instanced scene (0 for a scene of triangles).
    pub instances: u64,
    /// Instances the BVH casts exhaustively (their margin bound does not hold; see
    /// vkp_scene_create_instanced).
    pub exhaustive_instances: u64,
}

/// Triangles uploaded to a context's device (opaque).
pub struct VkpScene {
    pub(super) inner: Scene,
}

pub(super) fn accel_of(value: u32) -> Result<Accel> {
    match value {
        v if v == VkpAccel::VKP_ACCEL_BVH as u32 => Ok(Accel::Bvh),
        v if v == VkpAccel::VKP_ACCEL_BRUTE as u32 => Ok(Accel::Brute),
        v => Err(invalid(&format!(
            "desc.accel is {v}; use VKP_ACCEL_BVH (0) or VKP_ACCEL_BRUTE (1)"
        ))),
    }
}

/// Uploads count triangles (count > 0) as desc says (NULL: the defaults, a BVH); triangle
/// i is reported as prim i.
///
/// # Safety
/// ctx is a live context; desc is NULL or a valid VkpSceneDesc; triangles points to count
/// VkpTriangle; out is writable.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_create(
    ctx: *mut VkpContext,
    desc: *const VkpSceneDesc,
    triangles: *const VkpTriangle,
    count: u32,
    out: *mut *mut VkpScene,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let ctx = unsafe { as_ref(ctx.cast_const(), "ctx") }?;
        let accel = if desc.is_null() {
            Accel::default()
        } else {
            // SAFETY: the caller's contract; non-null here.
            accel_of(unsafe { as_ref(desc, "desc") }?.accel)?
        };
        out_param(out, "out")?;
        if count == 0 {
            return Err(invalid("count is 0; a scene needs at least one triangle"));
        }
        // SAFETY: the caller's contract.
        let triangles = unsafe { as_slice(triangles, count, "triangles") }?;
        let scene = Box::new(VkpScene {
            inner: ctx.inner.create_scene(triangles, accel)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(scene)) };
        Ok(())
    })
}

/// The scene's figures (memory, BVH build) into *out.
///
/// # Safety
/// scene is a live scene; out points to a writable VkpSceneStats.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_stats(
    scene: *const VkpScene,
    out: *mut VkpSceneStats,
) -> VkpStatus {
    // SAFETY: the caller's contract.
    unsafe { read_into(scene, "scene", out, scene_stats) }
}

/// The figures of vkp_scene_stats.
fn scene_stats(scene: &VkpScene) -> Result<VkpSceneStats> {
    let s = scene.inner.stats()?;
    let bvh = s.bvh.unwrap_or_default();
    Ok(VkpSceneStats {
        accel: match s.accel {
            Accel::Bvh => VkpAccel::VKP_ACCEL_BVH,
            Accel::Brute => VkpAccel::VKP_ACCEL_BRUTE,
        } as u32,
        staged: u32::from(s.staged),
        triangles: s.triangles,
        bvh_triangles: bvh.triangles,
        nodes: bvh.nodes,
        device_bytes: s.device_bytes,
        bytes_per_triangle: s.device_bytes as f64 / s.triangles.max(1) as f64,
        build_ms: bvh.build_seconds * 1e3,
        max_stack: bvh.max_stack,
        non_coherent: u32::from(s.non_coherent),
        retried_rays: s.retried_rays,
        tile_frames: s.tile_frames,
        instances: s.instances,
        exhaustive_instances: s.exhaustive_instances,
    })
}

/// Destroys a scene (NULL is fine).
///
/// # Safety
/// scene is NULL or a scene from a vkp_scene_create function, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_destroy(scene: *mut VkpScene) {
    // SAFETY: the pointer came from Box::into_raw in a vkp_scene_create function (or is NULL).
    unsafe { destroy_boxed(scene) }
}
