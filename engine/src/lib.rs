//! vkpick's engine: nearest-hit picking in a Vulkan compute shader (shaders/pick_bvh.comp),
//! through a BVH built on the host (the default) or by brute force over every triangle
//! (the shader's brute mode, the oracle), behind a safe Rust API ([`Context`], [`Scene`]) and a
//! C ABI (`ffi`, header in include/vkpick_engine.h).

#![warn(clippy::undocumented_unsafe_blocks)]

mod accel;
mod batch;
pub mod bvh;
mod checks;
mod cull;
mod error;
pub mod ffi;
pub mod gpu_types;
pub mod instances;
mod limits;
mod query;
#[cfg(test)]
#[path = "../tests/common/rng.rs"]
#[allow(dead_code)] // the integration tests use all of it
mod test_rng;
#[cfg(test)]
#[path = "../tests/common/view.rs"]
mod test_view;
mod vulkan;

use std::sync::{Arc, Mutex, MutexGuard};

pub use accel::tiles::TileMode;
pub use accel::{Accel, BvhStats, SceneStats};
pub use error::{Error, Result};
pub use gpu_types::{Hit, Ray, Triangle, View};
pub use instances::MeshInstance;
pub use limits::{Limits, MAX_CHUNK_TRIANGLES};
pub use query::Query;
pub use vulkan::device::InvalidCall;
pub use vulkan::device_select::DeviceOverride;
pub use vulkan::physical_device::DeviceInfo;

use accel::{Acceleration, Pipelines};
use batch::{Batch, Source};
use vulkan::device::DeviceShared;
use vulkan::physical_device;
use vulkan::pipeline_cache::PipelineCache;
use vulkan::vulkan_instance::{self, VulkanInstance};

/// How to create a [`Context`].
#[derive(Debug, Clone, Default)]
pub struct ContextDesc {
    pub device: DeviceOverride,
    /// Enable VK_LAYER_KHRONOS_validation (with synchronization validation when available).
    pub validation: bool,
    pub limits: Limits,
    /// Take a discrete GPU's memory paths on any device, for tests on unified-memory
    /// devices such as lavapipe: scene data always goes through a staging buffer and a
    /// copy, and mapped memory is always flushed after host writes and invalidated before
    /// host reads, as non-coherent memory must be. VKPICK_FORCE_STAGED=1 in the
    /// environment sets it too.
    pub force_staged: bool,
    /// Tests only: a deliberately invalid Vulkan call (the validation canary), honoured
    /// only with `validation`. VKPICK_TEST_INVALID_CALL=1 (at start) or `teardown` (when
    /// the device is destroyed) in the environment sets it too.
    #[doc(hidden)]
    pub test_invalid_call: Option<InvalidCall>,
}

/// Whether environment variable `name` is set to something other than "" or "0".
fn env_flag(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| !v.is_empty() && v != "0")
}

/// The test-only invalid call VKPICK_TEST_INVALID_CALL asks for: `teardown`, else any
/// other value but "" and "0" for one at start.
fn env_invalid_call() -> Option<InvalidCall> {
    let value = std::env::var_os("VKPICK_TEST_INVALID_CALL")?;
    match value.to_str() {
        Some("" | "0") => None,
        Some("teardown") => Some(InvalidCall::AtTeardown),
        _ => Some(InvalidCall::Now),
    }
}

/// Validation warnings and errors reported so far by every context of this process,
/// including those reported while a device or instance was being destroyed (after the
/// context is gone, so that [`Context::validation_messages`] cannot count them).
pub fn validation_messages_total() -> u32 {
    vulkan_instance::messages_total()
}

/// Lists every physical device, marking the one `desc` would choose and why the others
/// were not.
pub fn enumerate_devices(desc: &ContextDesc) -> Result<Vec<DeviceInfo>> {
    let instance = VulkanInstance::new(desc.validation)?;
    let (devices, _) = physical_device::enumerate(&instance, &desc.device)?;
    Ok(devices.into_iter().map(|d| d.info).collect())
}

/// A Vulkan device with the pick pipelines, from which scenes are made.
pub struct Context {
    pipelines: Pipelines,
    pipeline_cache_warm: bool,
    device: Arc<DeviceShared>,
    info: DeviceInfo,
    limits: Limits,
}

impl Context {
    pub fn new(desc: &ContextDesc) -> Result<Context> {
        desc.limits.check()?;
        let instance = VulkanInstance::new(desc.validation)?;
        let (devices, selection) = physical_device::enumerate(&instance, &desc.device)?;
        let Some(chosen) = selection.chosen else {
            let candidates: Vec<_> = devices.iter().map(|d| d.candidate.clone()).collect();
            return Err(Error::NoDevice(selection.failure_message(&candidates)));
        };
        let physical = devices[chosen].clone();
        let info = physical.info.clone();
        let force_staged = desc.force_staged || env_flag("VKPICK_FORCE_STAGED");
        let validation = instance.validation_enabled();
        let device = DeviceShared::new(instance, physical, force_staged)?;
        if validation {
            if let Some(when) = desc.test_invalid_call.or_else(env_invalid_call) {
                device.make_invalid_call(when)?;
            }
        }
        let cache = PipelineCache::open(&device, Pipelines::shader_hash()?)?;
        let pipelines = Pipelines::new(&device, cache)?;
        Ok(Context {
            pipeline_cache_warm: pipelines.cache_warm(),
            pipelines,
            device,
            info,
            limits: desc.limits.clone(),
        })
    }

    pub fn device_info(&self) -> &DeviceInfo {
        &self.info
    }

    /// Validation warnings and errors seen so far (0 when validation is off).
    pub fn validation_messages(&self) -> u32 {
        self.device.instance.validation_messages()
    }

    /// Whether the validation layer is on, with its messages counted.
    pub fn validation_enabled(&self) -> bool {
        self.device.instance.validation_enabled()
    }

    /// Whether the context takes a discrete GPU's memory paths on any device
    /// ([`ContextDesc::force_staged`] or VKPICK_FORCE_STAGED).
    pub fn force_staged(&self) -> bool {
        self.device.force_staged
    }

    /// Whether the pipelines came from a saved pipeline cache (no shader compile).
    pub fn pipeline_cache_warm(&self) -> bool {
        self.pipeline_cache_warm
    }

    /// Uploads a scene cast with `accel` (a BVH by default; both answer exactly the same).
    /// Triangle `i` is reported as prim `i`.
    pub fn create_scene(&self, triangles: &[Triangle], accel: Accel) -> Result<Scene> {
        let mut batch = Batch::new(&self.device, &self.limits)?;
        let data = self.pipelines.create(accel, &mut batch, triangles)?;
        Ok(self.scene(batch, data, triangles.len(), accel))
    }

    /// A scene of this context's device: its batch buffers and acceleration data, made.
    fn scene(
        &self,
        batch: Batch,
        accel_data: Box<dyn Acceleration>,
        triangle_count: usize,
        accel: Accel,
    ) -> Scene {
        Scene {
            core: Mutex::new(SceneCore {
                batch,
                accel: accel_data,
                kept: cull::Kept::default(),
            }),
            triangle_count,
            accel,
            device: self.device.clone(),
        }
    }
}

/// A scene's BVH built on the host, with no device: [`Context::create_scene_from_bvh`]
/// uploads it to any context without building it again (a service keeps one, so that a
/// device made again after a loss gets the scene back at the cost of an upload). Cheap to
/// clone (shared).
#[derive(Clone)]
pub struct HostBvh {
    bvh: Arc<bvh::GpuBvh>,
    triangle_count: usize,
    build_seconds: f64,
}

impl HostBvh {
    /// Builds the BVH of `triangles` as a BVH scene of them would (the same tree, the
    /// same answers); triangle i is prim i.
    pub fn build(triangles: &[Triangle]) -> Result<HostBvh> {
        accel::triangle_count(triangles.len())?;
        let start = std::time::Instant::now();
        let bvh = bvh::build_bvh(triangles, &bvh::BuildConfig::default())?;
        Ok(HostBvh {
            bvh: Arc::new(bvh),
            triangle_count: triangles.len(),
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }
    /// The triangles it was built from.
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }
    /// What the build took.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }
    /// Host bytes of its nodes and triangles (as many as a scene puts on the device).
    pub fn bytes(&self) -> u64 {
        self.bvh.bytes()
    }
}

impl Context {
    /// Uploads a BVH built before ([`HostBvh::build`]): a BVH scene answering exactly as
    /// one made from the triangles, whose stats report no build (`build_seconds` 0).
    pub fn create_scene_from_bvh(&self, bvh: &HostBvh) -> Result<Scene> {
        let mut batch = Batch::new(&self.device, &self.limits)?;
        let data = self.pipelines.create_from_bvh(&mut batch, &bvh.bvh)?;
        Ok(self.scene(batch, data, bvh.triangle_count, Accel::Bvh))
    }
}

impl Context {
    /// Uploads an instanced scene: `meshes` stored once each (one bottom-level BVH per
    /// mesh, built once), placed by `instances` (a top-level BVH over them), cast with
    /// `accel`. Instance i's triangle j is prim `instances[i].first_triangle + j`; ranges
    /// must come in increasing order without overlap (triangles in gaps never hit). Every
    /// query answers exactly what brute force answers on the flattened soup
    /// ([`instances::flatten`]: each local vertex through the instance's matrix in double,
    /// row r `float((M[r][0] x + M[r][1] y) + (M[r][2] z + M[r][3]))`, and the zero-area
    /// rule on the world vertices), which `Accel::Brute` casts. Non-finite, singular and
    /// ill-conditioned matrices are refused. Frames may go through screen-tile bins of the
    /// flattened soup where the engine keeps it (small soups, or meshes that do not
    /// repeat). docs/architecture.md, "Two-level BVH (instances)".
    pub fn create_instanced_scene(
        &self,
        meshes: &[&[Triangle]],
        instances: &[MeshInstance],
        accel: Accel,
    ) -> Result<Scene> {
        let total = instances::check(meshes, instances)?;
        let mut batch = Batch::new(&self.device, &self.limits)?;
        let data = self
            .pipelines
            .create_instanced(accel, &mut batch, meshes, instances)?;
        Ok(self.scene(batch, data, total as usize, accel))
    }
}

/// What a scene casts with: its batch buffers and its acceleration's data. The batch goes
/// first, so a submission still running is waited for before anything is freed.
struct SceneCore {
    batch: Batch,
    accel: Box<dyn Acceleration>,
    /// The arbitrary rays of the last cast that may hit, and their answers (cull.rs).
    kept: cull::Kept,
}

/// Casts `source` through `accel` in `batch`'s buffers (the parts of a [`SceneCore`]).
fn cast_with(
    batch: &mut Batch,
    accel: &mut dyn Acceleration,
    view: Option<&View>,
    source: Source<'_>,
    query: Query,
    hits: &mut [Hit],
) -> Result<()> {
    batch.cast(view, source, query, hits, |cast| accel.cast_batch(cast))
}

/// Triangles on the device, ready to cast against. A scene keeps its device alive, so it
/// may outlive the [`Context`] it came from.
pub struct Scene {
    // Casting reuses one set of buffers and one command buffer; the mutex keeps concurrent
    // misuse from interleaving them.
    core: Mutex<SceneCore>,
    triangle_count: usize,
    accel: Accel,
    device: Arc<DeviceShared>,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    pub fn accel(&self) -> Accel {
        self.accel
    }

    /// Validation warnings and errors seen so far on the scene's device.
    pub fn validation_messages(&self) -> Result<u32> {
        let _core = self.lock()?;
        Ok(self.device.instance.validation_messages())
    }

    pub fn stats(&self) -> Result<SceneStats> {
        let core = self.lock()?;
        let mut stats = core.accel.stats(self.triangle_count as u64);
        stats.non_coherent = core.batch.non_coherent();
        Ok(stats)
    }

    /// Caps the BVH traversal loop (tests use a tiny cap to force the brute-force re-cast
    /// of unfinished rays); no effect on a brute-force scene.
    #[doc(hidden)]
    pub fn set_max_iterations(&self, n: u32) -> Result<()> {
        self.lock()?.accel.set_max_iterations(n);
        Ok(())
    }

    /// Which way a BVH scene casts frames: through screen-tile bins, the traversal, or
    /// whichever looks cheaper per view (the default, or VKPICK_TILES at creation). All
    /// answer the same.
    pub fn set_tile_mode(&self, mode: TileMode) -> Result<()> {
        self.lock()?.accel.set_tile_mode(mode);
        Ok(())
    }

    /// Replaces every instance's world matrix (an instanced scene's; `worlds[i]` for
    /// instance i, row-major 3x4). The BVH refits its top level on the host and rewrites
    /// only the instance table and the top-level nodes; the meshes and their BVHs stay as
    /// they are. Checked like the scene's matrices; on an error nothing changes.
    pub fn set_instance_transforms(&self, worlds: &[[f64; 12]]) -> Result<()> {
        let core = &mut *self.lock()?;
        core.accel.set_instance_transforms(&mut core.batch, worlds)
    }

    fn cast(
        &self,
        view: Option<&View>,
        source: Source<'_>,
        query: Query,
        hits: &mut [Hit],
    ) -> Result<()> {
        let core = &mut *self.lock()?;
        cast_with(
            &mut core.batch,
            core.accel.as_mut(),
            view,
            source,
            query,
            hits,
        )
    }

    fn lock(&self) -> Result<MutexGuard<'_, SceneCore>> {
        self.core.lock().map_err(|_| {
            Error::Panic("an earlier call on this scene panicked; the scene is unusable".into())
        })
    }

    /// `query`'s answers for the rays through the centres of `pixels`: `query.slots()`
    /// hits per pixel, pixel i's at `i * slots ..`.
    pub fn query_pixels(
        &self,
        query: Query,
        view: &View,
        pixels: &[[u32; 2]],
        hits: &mut [Hit],
    ) -> Result<()> {
        query.check()?;
        same_len(pixels.len(), query, hits.len())?;
        checks::check_view(view)?;
        checks::check_pixels(view, pixels)?;
        self.cast(Some(view), Source::Pixels(pixels), query, hits)
    }

    /// `query`'s answers for row-major frame pixels `first_pixel ..`, as many as `hits`
    /// holds answers (`hits.len() / query.slots()`, which must divide).
    pub fn query_frame(
        &self,
        query: Query,
        view: &View,
        first_pixel: u32,
        hits: &mut [Hit],
    ) -> Result<()> {
        query.check()?;
        let slots = query.slots() as usize;
        let count = hits.len() / slots;
        same_len(count, query, hits.len())?;
        checks::check_view(view)?;
        checks::check_frame(view, first_pixel, count)?;
        self.cast(
            Some(view),
            Source::Frame { first: first_pixel },
            query,
            hits,
        )
    }

    /// `query`'s answers for arbitrary rays.
    pub fn query_rays(&self, query: Query, rays: &[Ray], hits: &mut [Hit]) -> Result<()> {
        query.check()?;
        same_len(rays.len(), query, hits.len())?;
        let mut core = self.lock()?;
        let SceneCore { batch, accel, kept } = &mut *core;
        let Some(bounds) = accel.ray_cull() else {
            checks::check_rays(rays)?;
            return cast_with(batch, accel.as_mut(), None, Source::Rays(rays), query, hits);
        };
        // The rays that miss the scene's box are answered here (cull.rs); the check for
        // NaN is the same pass.
        kept.select(rays, &bounds)?;
        if kept.len() == rays.len() {
            return cast_with(batch, accel.as_mut(), None, Source::Rays(rays), query, hits);
        }
        let slots = query.slots() as usize;
        let (list, answers) = kept.cast_parts(slots);
        cast_with(
            batch,
            accel.as_mut(),
            None,
            Source::Rays(list),
            query,
            answers,
        )?;
        kept.scatter(slots, hits);
        Ok(())
    }
}

fn same_len(inputs: usize, query: Query, hits: usize) -> Result<()> {
    let slots = query.slots() as usize;
    if inputs.checked_mul(slots) != Some(hits) {
        return Err(Error::InvalidArgument(if slots == 1 {
            format!("{inputs} inputs but room for {hits} hits")
        } else {
            format!("{inputs} inputs of {slots} hits each but room for {hits} hits")
        }));
    }
    Ok(())
}

/// The crate version.
pub fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
