//! Instanced scenes: meshes stored once, placed by instances, and the instances moved.

use super::context::VkpContext;
use super::error::{guard, invalid, VkpStatus};
use super::pointers::{as_ref, as_slice, out_param};
use super::scene::{accel_of, VkpScene};
use super::VkpTriangle;
use crate::MeshInstance;

/// One mesh of an instanced scene: count triangles in its local space (v0.w is ignored:
/// the zero-area rule is applied to each instance's world triangles).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct VkpMesh {
    pub triangles: *const VkpTriangle,
    pub count: u32,
}

/// One placement of a mesh: world is the row-major 3x4 matrix from the mesh's local
/// space to world space; its triangle j is reported as prim first_triangle + j.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct VkpInstance {
    pub mesh: u32,
    pub first_triangle: u32,
    pub world: [f64; 12],
}

/// Uploads an instanced scene: mesh_count meshes, each stored once on the device with one
/// BVH built once, placed by instance_count instances (a top-level BVH over them), cast
/// with accel (a VkpAccel value). Instance i's triangle j is prim
/// instances[i].first_triangle + j; the ranges must come in increasing order without
/// overlap and end below 2^31 (triangles in gaps never hit). Every query answers exactly
/// what brute force answers on the flattened soup: each local vertex through the
/// instance's matrix in double, row r float((M[r][0] x + M[r][1] y) + (M[r][2] z +
/// M[r][3])), with the zero-area rule on the world vertices (docs/architecture.md,
/// "Two-level BVH (instances)"). Non-finite, singular and ill-conditioned matrices are
/// refused (VKP_INVALID_ARGUMENT naming the instance). Frames may go through screen-tile
/// bins of the flattened soup where the engine keeps it (small soups, or meshes that do not
/// repeat: docs/architecture.md), else they are traversed.
///
/// # Safety
/// ctx is a live context; meshes points to mesh_count VkpMesh, each's triangles to its
/// count VkpTriangle; instances points to instance_count VkpInstance; out is writable.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_create_instanced(
    ctx: *mut VkpContext,
    meshes: *const VkpMesh,
    mesh_count: u32,
    instances: *const VkpInstance,
    instance_count: u32,
    accel: u32,
    out: *mut *mut VkpScene,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let ctx = unsafe { as_ref(ctx.cast_const(), "ctx") }?;
        let accel = accel_of(accel)?;
        out_param(out, "out")?;
        if mesh_count == 0 {
            return Err(invalid("mesh_count is 0; an instanced scene needs a mesh"));
        }
        if instance_count == 0 {
            return Err(invalid(
                "instance_count is 0; an instanced scene needs an instance",
            ));
        }
        // SAFETY: the caller's contract.
        let descs = unsafe { as_slice(meshes, mesh_count, "meshes") }?;
        let mut tris: Vec<&[VkpTriangle]> = Vec::with_capacity(descs.len());
        for (k, m) in descs.iter().enumerate() {
            if m.count == 0 {
                return Err(invalid(&format!("meshes[{k}].count is 0")));
            }
            // SAFETY: the caller's contract.
            tris.push(unsafe {
                as_slice(m.triangles, m.count, &format!("meshes[{k}].triangles"))
            }?);
        }
        // SAFETY: the caller's contract.
        let placed = unsafe { as_slice(instances, instance_count, "instances") }?;
        let placed: Vec<MeshInstance> = placed
            .iter()
            .map(|i| MeshInstance {
                mesh: i.mesh,
                world: i.world,
                first_triangle: i.first_triangle,
            })
            .collect();
        let scene = Box::new(VkpScene {
            inner: ctx.inner.create_instanced_scene(&tris, &placed, accel)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(scene)) };
        Ok(())
    })
}

/// Replaces every instance's world matrix: worlds holds count row-major 3x4 matrices (12
/// doubles each), count the scene's instance count. The BVH refits its top level on the
/// host and uploads only the instance table and the top-level nodes. Checked as at
/// creation; on an error nothing changes.
///
/// # Safety
/// scene is a live scene; worlds points to 12 * count doubles.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_set_instance_transforms(
    scene: *mut VkpScene,
    worlds: *const f64,
    count: u32,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let scene = unsafe { as_ref(scene.cast_const(), "scene") }?;
        let n = count
            .checked_mul(12)
            .ok_or_else(|| invalid(&format!("count {count} is too large")))?;
        // SAFETY: the caller's contract.
        let flat = unsafe { as_slice(worlds, n, "worlds") }?;
        let worlds: Vec<[f64; 12]> = flat
            .chunks_exact(12)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect();
        scene.inner.set_instance_transforms(&worlds)?;
        Ok(())
    })
}
