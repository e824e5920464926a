//! Casts: the rays through pixels, through a frame's pixels, or given, answering a query.

use super::error::{guard, VkpStatus};
use super::pointers::{as_ref, as_slice, hits_slice};
use super::scene::VkpScene;
use super::{VkpHit, VkpRay, VkpView};
use crate::{Query, Result};

/// What a cast answers per ray (docs/conventions.md, "Queries"). A NULL query means the
/// nearest hit.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct VkpQuery {
    /// QUERY_NEAREST, QUERY_HITS or QUERY_ANY (shared/types.h).
    pub kind: u32,
    /// Hits per ray: K for QUERY_HITS (1 to QUERY_MAX_SLOTS), else 1. The hits array of
    /// a cast holds count * slots VkpHit, ray i's at i * slots.
    pub slots: u32,
}

/// The query `query` points to (NULL: the nearest hit) and its slot count.
///
/// # Safety
/// `query` is NULL or points to a valid VkpQuery.
pub(super) unsafe fn query_of(query: *const VkpQuery) -> Result<(Query, usize)> {
    // SAFETY: the caller's contract.
    let q = match unsafe { query.as_ref() } {
        None => Query::Nearest,
        Some(q) => Query::from_raw(q.kind, q.slots)?,
    };
    Ok((q, q.slots() as usize))
}

/// The scene and query arguments of a cast (as_ref's checks for the scene) and the
/// query's slot count.
///
/// # Safety
/// As for as_ref for `scene`, and for query_of for `query`.
unsafe fn scene_and_query<'a>(
    scene: *mut VkpScene,
    query: *const VkpQuery,
) -> Result<(&'a VkpScene, Query, usize)> {
    // SAFETY: the caller's contract.
    let scene = unsafe { as_ref(scene.cast_const(), "scene") }?;
    // SAFETY: the caller's contract.
    let (query, slots) = unsafe { query_of(query) }?;
    Ok((scene, query, slots))
}

/// The scene, view and query arguments of a pixel or frame cast, as scene_and_query and
/// as_ref check them, and the query's slot count.
///
/// # Safety
/// As for scene_and_query, and for as_ref for `view`.
unsafe fn scene_view_and_query<'a>(
    scene: *mut VkpScene,
    view: *const VkpView,
    query: *const VkpQuery,
) -> Result<(&'a VkpScene, &'a VkpView, Query, usize)> {
    // SAFETY: the caller's contract.
    let (scene, query, slots) = unsafe { scene_and_query(scene, query) }?;
    // SAFETY: the caller's contract.
    let view = unsafe { as_ref(view, "view") }?;
    Ok((scene, view, query, slots))
}

/// Casts the rays through the centres of count pixels, given as (x, y) pairs in
/// pixels_xy ((0, 0) is the top-left pixel), answering `query` (NULL: the nearest hit):
/// hits holds count * query->slots VkpHit, pixel i's at i * slots.
///
/// # Safety
/// scene and view are valid; query is NULL or valid; pixels_xy holds 2 * count uint32_t;
/// hits holds count * slots VkpHit.
#[no_mangle]
pub unsafe extern "C" fn vkp_query_pixels(
    scene: *mut VkpScene,
    query: *const VkpQuery,
    view: *const VkpView,
    pixels_xy: *const u32,
    count: u32,
    hits: *mut VkpHit,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let (scene, view, query, slots) = unsafe { scene_view_and_query(scene, view, query) }?;
        // SAFETY: pixels_xy holds count (x, y) pairs; [u32; 2] has u32's alignment.
        let pixels = unsafe { as_slice(pixels_xy.cast::<[u32; 2]>(), count, "pixels_xy") }?;
        let input = (pixels.as_ptr().cast::<u8>(), size_of_val(pixels));
        // SAFETY: the caller's contract.
        let hits = unsafe { hits_slice(hits, count as usize * slots, input) }?;
        scene.inner.query_pixels(query, view, pixels, hits)
    })
}

/// Casts row-major frame pixels first_pixel .. first_pixel + count of the view, answering
/// `query` (NULL: the nearest hit): hits holds count * query->slots VkpHit, pixel
/// first_pixel + i's at i * slots.
///
/// # Safety
/// scene and view are valid; query is NULL or valid; hits holds count * slots VkpHit.
#[no_mangle]
pub unsafe extern "C" fn vkp_query_frame(
    scene: *mut VkpScene,
    query: *const VkpQuery,
    view: *const VkpView,
    first_pixel: u32,
    count: u32,
    hits: *mut VkpHit,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let (scene, view, query, slots) = unsafe { scene_view_and_query(scene, view, query) }?;
        // SAFETY: the caller's contract.
        let hits = unsafe { hits_slice(hits, count as usize * slots, (std::ptr::null(), 0)) }?;
        scene.inner.query_frame(query, view, first_pixel, hits)
    })
}

/// Casts count arbitrary rays, answering `query` (NULL: the nearest hit): hits holds
/// count * query->slots VkpHit, ray i's at i * slots.
///
/// # Safety
/// scene is valid; query is NULL or valid; rays holds count VkpRay; hits holds
/// count * slots VkpHit.
#[no_mangle]
pub unsafe extern "C" fn vkp_query_rays(
    scene: *mut VkpScene,
    query: *const VkpQuery,
    rays: *const VkpRay,
    count: u32,
    hits: *mut VkpHit,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let (scene, query, slots) = unsafe { scene_and_query(scene, query) }?;
        // SAFETY: the caller's contract.
        let rays = unsafe { as_slice(rays, count, "rays") }?;
        let input = (rays.as_ptr().cast::<u8>(), size_of_val(rays));
        // SAFETY: the caller's contract.
        let hits = unsafe { hits_slice(hits, count as usize * slots, input) }?;
        scene.inner.query_rays(query, rays, hits)
    })
}
