//! The C ABI. Every exported body runs inside `catch_unwind`; failures return a status and
//! leave a message for `vkp_last_error` on the calling thread. Null pointers are reported
//! as VKP_INVALID_ARGUMENT, never dereferenced.

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::gpu_types::{Hit, Ray, Triangle, View};
use crate::{
    Accel, Context, ContextDesc, DeviceInfo, DeviceOverride, Error, HostBvh, MeshInstance, Query,
    Result, Scene,
};

/// Status of every fallible call. VKP_OK is success; anything else leaves a message for
/// vkp_last_error().
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum VkpStatus {
    VKP_OK = 0,
    VKP_INVALID_ARGUMENT = 1,
    VKP_NO_DEVICE = 2,
    VKP_OUT_OF_HOST_MEMORY = 3,
    VKP_OUT_OF_DEVICE_MEMORY = 4,
    VKP_DEVICE_LOST = 5,
    VKP_TOO_LARGE = 6,
    VKP_TIMEOUT = 7,
    VKP_VULKAN_ERROR = 8,
    VKP_PANIC = 9,
}

/// How to pick the device. A NULL desc means automatic choice without validation.
#[repr(C)]
pub struct VkpContextDesc {
    /// Index in enumeration order, or -1 for automatic choice.
    pub device_index: i32,
    /// NULL, or a case-insensitive substring of the device name.
    pub device_name: *const c_char,
    /// Nonzero: enable the Khronos validation layer.
    pub validation: u32,
}

/// One physical device. Strings are NUL-terminated UTF-8, truncated to fit.
#[repr(C)]
pub struct VkpDeviceInfo {
    pub name: [c_char; 256],
    pub driver_name: [c_char; 256],
    pub driver_info: [c_char; 256],
    /// A VkPhysicalDeviceType value.
    pub device_type: u32,
    pub api_version: u32,
    pub vendor_id: u32,
    pub device_id: u32,
    pub max_storage_buffer_range: u64,
    pub max_memory_allocation_size: u64,
    pub device_local_heap_bytes: u64,
    pub max_compute_workgroup_invocations: u32,
    /// 1 when the device has DEVICE_LOCAL memory the host can map (unified memory or
    /// resizable BAR): scene data is written in place rather than staged (unless
    /// VKPICK_FORCE_STAGED).
    pub device_local_mappable: u32,
    /// 1 for the device the selection picks.
    pub chosen: u32,
    /// 1 when the device meets the requirements (compute queue, Vulkan 1.2).
    pub suitable: u32,
    /// Why the device was not chosen; empty for the chosen one.
    pub reject_reason: [c_char; 256],
}

// The shared structs of shaders/shared/types.h are the ABI's own: the header includes
// types.h and names them VkpView, VkpTriangle, VkpRay and VkpHit (typedefs of the C mode's
// structs in C and of vkpick::gpu's in C++), so callers pass them without a copy or a cast.
pub type VkpView = View;
pub type VkpTriangle = Triangle;
pub type VkpRay = Ray;
pub type VkpHit = Hit;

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
unsafe fn query_of(query: *const VkpQuery) -> Result<(Query, usize)> {
    // SAFETY: the caller's contract.
    let q = match unsafe { query.as_ref() } {
        None => Query::Nearest,
        Some(q) => Query::from_raw(q.kind, q.slots)?,
    };
    Ok((q, q.slots() as usize))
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

/// A device with the pick pipeline (opaque).
pub struct VkpContext {
    inner: Context,
}

/// Triangles uploaded to a context's device (opaque).
pub struct VkpScene {
    inner: Scene,
}

/// A BVH built on the host, with no device (opaque): vkp_bvh_build makes it, and
/// vkp_scene_create_from_bvh uploads it to any context without building it again.
pub struct VkpBvh {
    inner: HostBvh,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: String) {
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // try_with: during thread teardown the message is simply lost.
    let _ = LAST_ERROR.try_with(|e| *e.borrow_mut() = message);
}

fn status_of(error: &Error) -> VkpStatus {
    match error {
        Error::NoDevice(_) => VkpStatus::VKP_NO_DEVICE,
        // The device was found and works, but lacks a memory type: a Vulkan-level
        // limitation of that device, not a missing driver.
        Error::NoMemoryType(_) | Error::ValidationUnavailable(_) | Error::Vulkan { .. } => {
            VkpStatus::VKP_VULKAN_ERROR
        }
        Error::InvalidArgument(_) => VkpStatus::VKP_INVALID_ARGUMENT,
        Error::TooLarge(_) => VkpStatus::VKP_TOO_LARGE,
        Error::Timeout => VkpStatus::VKP_TIMEOUT,
        Error::DeviceLost { .. } => VkpStatus::VKP_DEVICE_LOST,
        Error::OutOfDeviceMemory { .. } => VkpStatus::VKP_OUT_OF_DEVICE_MEMORY,
        Error::OutOfHostMemory { .. } => VkpStatus::VKP_OUT_OF_HOST_MEMORY,
        Error::Panic(_) => VkpStatus::VKP_PANIC,
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_owned())
}

/// Runs an exported body: panics become VKP_PANIC, errors their status, and both leave a
/// message for vkp_last_error.
fn guard(body: impl FnOnce() -> Result<()>) -> VkpStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => VkpStatus::VKP_OK,
        Ok(Err(error)) => {
            set_last_error(error.to_string());
            status_of(&error)
        }
        Err(payload) => {
            set_last_error(format!("internal panic: {}", panic_message(&*payload)));
            VkpStatus::VKP_PANIC
        }
    }
}

fn invalid(message: &str) -> Error {
    Error::InvalidArgument(message.to_owned())
}

/// A shared reference from a C pointer: null and misaligned pointers are errors.
///
/// # Safety
/// A non-null, aligned `ptr` must point to a valid T that outlives 'a and is not mutated
/// through another pointer meanwhile.
unsafe fn as_ref<'a, T>(ptr: *const T, name: &str) -> Result<&'a T> {
    if !ptr.is_aligned() {
        return Err(invalid(&format!("{name} is not aligned for its type")));
    }
    // SAFETY: the caller's contract above; as_ref checks null.
    unsafe { ptr.as_ref() }.ok_or_else(|| invalid(&format!("{name} is NULL")))
}

/// Checks an out-parameter before any work is done: NULL is an error.
fn out_param<T>(ptr: *mut T, name: &str) -> Result<()> {
    if ptr.is_null() {
        return Err(invalid(&format!("{name} is NULL")));
    }
    Ok(())
}

/// A slice of `count` elements from a C pointer; NULL is allowed only when count is 0.
///
/// # Safety
/// A non-null `ptr` must point to `count` valid elements that outlive 'a.
unsafe fn as_slice<'a, T>(ptr: *const T, count: u32, name: &str) -> Result<&'a [T]> {
    if count == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(invalid(&format!("{name} is NULL but count is {count}")));
    }
    if !ptr.is_aligned() {
        return Err(invalid(&format!("{name} is not aligned for its type")));
    }
    // SAFETY: non-null and aligned; the caller guarantees count valid elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, count as usize) })
}

/// The hit output slice; it must not overlap the input.
///
/// # Safety
/// A non-null `ptr` must point to `count` writable elements that outlive 'a.
unsafe fn hits_slice<'a>(
    ptr: *mut VkpHit,
    count: usize,
    input: (*const u8, usize),
) -> Result<&'a mut [Hit]> {
    if count == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(invalid(&format!("hits is NULL but count is {count}")));
    }
    if !ptr.is_aligned() {
        return Err(invalid("hits is not aligned for VkpHit"));
    }
    let start = ptr as usize;
    let end = start + count * size_of::<VkpHit>();
    let (in_start, in_len) = (input.0 as usize, input.1);
    if in_len > 0 && start < in_start + in_len && in_start < end {
        return Err(invalid("hits overlaps the input array"));
    }
    // SAFETY: non-null, aligned, not overlapping the input; the caller guarantees count
    // writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, count) })
}

/// # Safety
/// `desc` is NULL or points to a valid VkpContextDesc whose device_name is NULL or a
/// NUL-terminated string.
unsafe fn context_desc(desc: *const VkpContextDesc) -> Result<ContextDesc> {
    // SAFETY: forwarded from the caller.
    let Some(desc) = (unsafe { desc.as_ref() }) else {
        return Ok(ContextDesc::default());
    };
    let name = if desc.device_name.is_null() {
        None
    } else {
        // SAFETY: a non-null device_name is a NUL-terminated string (caller's contract).
        let name = unsafe { CStr::from_ptr(desc.device_name) };
        Some(
            name.to_str()
                .map_err(|_| invalid("device_name is not UTF-8"))?
                .to_owned(),
        )
    };
    let device = match (desc.device_index, name) {
        (-1, None) => DeviceOverride::Automatic,
        (-1, Some(name)) => DeviceOverride::Name(name),
        (index, None) if index >= 0 => DeviceOverride::Index(index as u32),
        (index, None) => {
            return Err(invalid(&format!(
                "device_index is {index}; use -1 (automatic) or a device index"
            )))
        }
        (index, Some(_)) => {
            return Err(invalid(&format!(
                "device_index is {index} and device_name is set; give only one"
            )))
        }
    };
    Ok(ContextDesc {
        device,
        validation: desc.validation != 0,
        ..ContextDesc::default()
    })
}

fn copy_str(out: &mut [c_char; 256], s: &str) {
    let mut end = s.len().min(out.len() - 1);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    out.fill(0);
    for (o, &b) in out.iter_mut().zip(&s.as_bytes()[..end]) {
        *o = b as c_char;
    }
}

fn to_c_info(info: &DeviceInfo, out: &mut VkpDeviceInfo) {
    copy_str(&mut out.name, &info.name);
    copy_str(&mut out.driver_name, &info.driver_name);
    copy_str(&mut out.driver_info, &info.driver_info);
    out.device_type = info.device_type;
    out.api_version = info.api_version;
    out.vendor_id = info.vendor_id;
    out.device_id = info.device_id;
    out.max_storage_buffer_range = info.max_storage_buffer_range;
    out.max_memory_allocation_size = info.max_memory_allocation_size;
    out.device_local_heap_bytes = info.device_local_heap_bytes;
    out.max_compute_workgroup_invocations = info.max_compute_workgroup_invocations;
    out.device_local_mappable = u32::from(info.device_local_mappable);
    out.chosen = u32::from(info.chosen);
    out.suitable = u32::from(info.suitable);
    copy_str(&mut out.reject_reason, &info.reject_reason);
}

/// The engine version, a static NUL-terminated string.
#[no_mangle]
pub extern "C" fn vkp_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The message of the last failed call on this thread, or "" if none failed. Valid until
/// the next failing call on this thread.
#[no_mangle]
pub extern "C" fn vkp_last_error() -> *const c_char {
    catch_unwind(|| LAST_ERROR.try_with(|e| e.borrow().as_ptr()).ok())
        .ok()
        .flatten()
        .unwrap_or(c"".as_ptr())
}

/// Lists the physical devices: *count receives how many there are, and the first
/// min(count, capacity) are written to out (which may be NULL when capacity is 0).
///
/// # Safety
/// desc as for vkp_context_create; out points to capacity writable VkpDeviceInfo;
/// count points to a writable uint32_t.
#[no_mangle]
pub unsafe extern "C" fn vkp_enumerate_devices(
    desc: *const VkpContextDesc,
    out: *mut VkpDeviceInfo,
    capacity: u32,
    count: *mut u32,
) -> VkpStatus {
    guard(|| {
        out_param(count, "count")?;
        if out.is_null() && capacity > 0 {
            return Err(invalid(&format!("out is NULL but capacity is {capacity}")));
        }
        // SAFETY: the caller's contract for desc.
        let desc = unsafe { context_desc(desc) }?;
        let devices = crate::enumerate_devices(&desc)?;
        for (i, info) in devices.iter().take(capacity as usize).enumerate() {
            // SAFETY: i < capacity, and out points to capacity elements.
            to_c_info(info, unsafe { &mut *out.add(i) });
        }
        let n = u32::try_from(devices.len()).unwrap_or(u32::MAX);
        // SAFETY: checked non-null above; the caller guarantees it is writable.
        unsafe { count.write(n) };
        Ok(())
    })
}

/// Creates a context on the chosen device.
///
/// # Safety
/// desc is NULL or a valid VkpContextDesc; out points to a writable VkpContext pointer.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_create(
    desc: *const VkpContextDesc,
    out: *mut *mut VkpContext,
) -> VkpStatus {
    guard(|| {
        out_param(out, "out")?;
        // SAFETY: the caller's contract for desc.
        let desc = unsafe { context_desc(desc) }?;
        let context = Box::new(VkpContext {
            inner: Context::new(&desc)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(context)) };
        Ok(())
    })
}

/// The chosen device's properties.
///
/// # Safety
/// ctx is a live context; out points to a writable VkpDeviceInfo.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_device_info(
    ctx: *const VkpContext,
    out: *mut VkpDeviceInfo,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let ctx = unsafe { as_ref(ctx, "ctx") }?;
        out_param(out, "out")?;
        // SAFETY: checked non-null; the caller guarantees a writable VkpDeviceInfo.
        to_c_info(ctx.inner.device_info(), unsafe { &mut *out });
        Ok(())
    })
}

/// Validation warnings and errors seen so far (0 when validation is off or ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_validation_messages(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| c.inner.validation_messages())
    }))
    .unwrap_or(0)
}

/// 1 when the context was made with the validation layer on and its messages counted,
/// else 0 (also when ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_validation_enabled(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| u32::from(c.inner.validation_enabled()))
    }))
    .unwrap_or(0)
}

/// 1 when the context takes a discrete GPU's memory paths on any device
/// (VKPICK_FORCE_STAGED): staged scene data, non-coherent mappings. 0 otherwise (also
/// when ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_force_staged(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| u32::from(c.inner.force_staged()))
    }))
    .unwrap_or(0)
}

/// Validation warnings and errors reported so far by every context of this process,
/// including those reported while a context's device and instance were destroyed (which
/// vkp_context_validation_messages cannot see). A process that ran with validation checks
/// this last, after destroying its scenes and contexts.
#[no_mangle]
pub extern "C" fn vkp_validation_messages_total() -> u32 {
    catch_unwind(crate::validation_messages_total).unwrap_or(0)
}

/// 1 when the context's pipelines came from the saved pipeline cache (no shader compile),
/// else 0 (also when ctx is NULL).
///
/// # Safety
/// ctx is NULL or a live context.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_pipeline_cache_warm(ctx: *const VkpContext) -> u32 {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { ctx.as_ref() }.map_or(0, |c| u32::from(c.inner.pipeline_cache_warm()))
    }))
    .unwrap_or(0)
}

/// Destroys a context (NULL is fine). Scenes made from it stay usable.
///
/// # Safety
/// ctx is NULL or a context from vkp_context_create, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn vkp_context_destroy(ctx: *mut VkpContext) {
    // SAFETY: the pointer came from Box::into_raw in vkp_context_create (or is NULL).
    unsafe { destroy_boxed(ctx) }
}

/// Uploads count triangles (count > 0) with the default acceleration (a BVH); triangle i
/// is reported as prim i.
///
/// # Safety
/// ctx is a live context; triangles points to count VkpTriangle; out is writable.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_create(
    ctx: *mut VkpContext,
    triangles: *const VkpTriangle,
    count: u32,
    out: *mut *mut VkpScene,
) -> VkpStatus {
    // SAFETY: forwarded from the caller; a NULL desc means the defaults.
    unsafe { vkp_scene_create_ex(ctx, std::ptr::null(), triangles, count, out) }
}

fn accel_of(value: u32) -> Result<Accel> {
    match value {
        v if v == VkpAccel::VKP_ACCEL_BVH as u32 => Ok(Accel::Bvh),
        v if v == VkpAccel::VKP_ACCEL_BRUTE as u32 => Ok(Accel::Brute),
        v => Err(invalid(&format!(
            "desc.accel is {v}; use VKP_ACCEL_BVH (0) or VKP_ACCEL_BRUTE (1)"
        ))),
    }
}

/// Uploads count triangles (count > 0) as desc says (NULL: the defaults); triangle i is
/// reported as prim i.
///
/// # Safety
/// ctx is a live context; desc is NULL or a valid VkpSceneDesc; triangles points to count
/// VkpTriangle; out is writable.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_create_ex(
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
            inner: ctx.inner.create_scene_with(triangles, accel)?,
        });
        // SAFETY: checked non-null; the caller guarantees it is writable.
        unsafe { out.write(Box::into_raw(scene)) };
        Ok(())
    })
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

/// The scene's figures (memory, BVH build) into *out.
///
/// # Safety
/// scene is a live scene; out points to a writable VkpSceneStats.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_stats(
    scene: *const VkpScene,
    out: *mut VkpSceneStats,
) -> VkpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let scene = unsafe { as_ref(scene, "scene") }?;
        out_param(out, "out")?;
        let s = scene.inner.stats()?;
        let bvh = s.bvh.unwrap_or_default();
        let stats = VkpSceneStats {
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
        };
        // SAFETY: checked non-null; the caller guarantees a writable VkpSceneStats.
        unsafe { out.write(stats) };
        Ok(())
    })
}

/// Destroys a scene (NULL is fine).
///
/// # Safety
/// scene is NULL or a scene from vkp_scene_create, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn vkp_scene_destroy(scene: *mut VkpScene) {
    // SAFETY: the pointer came from Box::into_raw in vkp_scene_create_ex (or is NULL).
    unsafe { destroy_boxed(scene) }
}

/// Drops what `Box::into_raw` made (NULL is fine); a panic in the drop stays here.
///
/// # Safety
/// p is NULL or from Box::into_raw of a Box<T>, not used afterwards.
unsafe fn destroy_boxed<T>(p: *mut T) {
    if p.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        drop(unsafe { Box::from_raw(p) });
    }));
}

/// The scene and view arguments of a pixel or frame cast (as_ref's checks for each).
///
/// # Safety
/// As for as_ref, for both pointers.
unsafe fn scene_and_view<'a>(
    scene: *mut VkpScene,
    view: *const VkpView,
) -> Result<(&'a VkpScene, &'a VkpView)> {
    // SAFETY: the caller's contract.
    let scene = unsafe { as_ref(scene.cast_const(), "scene") }?;
    // SAFETY: the caller's contract.
    let view = unsafe { as_ref(view, "view") }?;
    Ok((scene, view))
}

/// Casts the rays through the centres of count pixels, given as (x, y) pairs in
/// pixels_xy ((0, 0) is the top-left pixel), into hits[0 .. count).
///
/// # Safety
/// scene and view are valid; pixels_xy holds 2 * count uint32_t; hits holds count VkpHit.
#[no_mangle]
pub unsafe extern "C" fn vkp_cast_pixels(
    scene: *mut VkpScene,
    view: *const VkpView,
    pixels_xy: *const u32,
    count: u32,
    hits: *mut VkpHit,
) -> VkpStatus {
    // SAFETY: the caller's contract; a NULL query is the nearest hit.
    unsafe { vkp_query_pixels(scene, std::ptr::null(), view, pixels_xy, count, hits) }
}

/// Casts row-major frame pixels first_pixel .. first_pixel + count of the view into
/// hits[0 .. count).
///
/// # Safety
/// scene and view are valid; hits holds count VkpHit.
#[no_mangle]
pub unsafe extern "C" fn vkp_cast_frame(
    scene: *mut VkpScene,
    view: *const VkpView,
    first_pixel: u32,
    count: u32,
    hits: *mut VkpHit,
) -> VkpStatus {
    // SAFETY: the caller's contract; a NULL query is the nearest hit.
    unsafe { vkp_query_frame(scene, std::ptr::null(), view, first_pixel, count, hits) }
}

/// Casts count arbitrary rays into hits[0 .. count).
///
/// # Safety
/// scene is valid; rays holds count VkpRay; hits holds count VkpHit.
#[no_mangle]
pub unsafe extern "C" fn vkp_cast_rays(
    scene: *mut VkpScene,
    rays: *const VkpRay,
    count: u32,
    hits: *mut VkpHit,
) -> VkpStatus {
    // SAFETY: the caller's contract; a NULL query is the nearest hit.
    unsafe { vkp_query_rays(scene, std::ptr::null(), rays, count, hits) }
}

/// vkp_cast_pixels answering `query` (NULL: the nearest hit): hits holds
/// count * query->slots VkpHit, pixel i's at i * slots.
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
        let (scene, view) = unsafe { scene_and_view(scene, view) }?;
        // SAFETY: the caller's contract.
        let (query, slots) = unsafe { query_of(query) }?;
        // SAFETY: pixels_xy holds count (x, y) pairs; [u32; 2] has u32's alignment.
        let pixels = unsafe { as_slice(pixels_xy.cast::<[u32; 2]>(), count, "pixels_xy") }?;
        let input = (pixels.as_ptr().cast::<u8>(), size_of_val(pixels));
        // SAFETY: the caller's contract.
        let hits = unsafe { hits_slice(hits, count as usize * slots, input) }?;
        scene.inner.query_pixels(query, view, pixels, hits)
    })
}

/// vkp_cast_frame answering `query` (NULL: the nearest hit): hits holds
/// count * query->slots VkpHit, pixel first_pixel + i's at i * slots.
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
        let (scene, view) = unsafe { scene_and_view(scene, view) }?;
        // SAFETY: the caller's contract.
        let (query, slots) = unsafe { query_of(query) }?;
        // SAFETY: the caller's contract.
        let hits = unsafe { hits_slice(hits, count as usize * slots, (std::ptr::null(), 0)) }?;
        scene.inner.query_frame(query, view, first_pixel, hits)
    })
}

/// vkp_cast_rays answering `query` (NULL: the nearest hit): hits holds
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
        let scene = unsafe { as_ref(scene.cast_const(), "scene") }?;
        // SAFETY: the caller's contract.
        let (query, slots) = unsafe { query_of(query) }?;
        // SAFETY: the caller's contract.
        let rays = unsafe { as_slice(rays, count, "rays") }?;
        let input = (rays.as_ptr().cast::<u8>(), size_of_val(rays));
        // SAFETY: the caller's contract.
        let hits = unsafe { hits_slice(hits, count as usize * slots, input) }?;
        scene.inner.query_rays(query, rays, hits)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_memory_type_is_not_reported_as_a_missing_device() {
        let e = Error::NoMemoryType("\"GPU\" has no device-local memory type".into());
        assert_eq!(status_of(&e), VkpStatus::VKP_VULKAN_ERROR);
        let e = Error::vulkan(
            "vkAllocateMemory",
            ash::vk::Result::ERROR_OUT_OF_DEVICE_MEMORY,
        );
        assert_eq!(status_of(&e), VkpStatus::VKP_OUT_OF_DEVICE_MEMORY);
        assert_eq!(e.to_string(), "out of device memory (in vkAllocateMemory)");
        assert_eq!(
            status_of(&Error::NoDevice("none".into())),
            VkpStatus::VKP_NO_DEVICE
        );
    }
}
