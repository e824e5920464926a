//! vkpick's engine: nearest-hit picking in Vulkan compute shaders, through a BVH built on
//! the host (shaders/pick_bvh.comp, the default) or by brute force over every triangle
//! (shaders/pick.comp, the oracle), behind a safe Rust API ([`Context`], [`Scene`]) and a
//! C ABI (`ffi`, header in include/vkpick_engine.h).

#![warn(clippy::undocumented_unsafe_blocks)]

mod buffer;
pub mod bvh;
mod bvh_scene;
mod cast;
mod device;
mod device_buffer;
pub mod device_select;
mod error;
pub mod ffi;
pub mod gpu_types;
mod instance;
mod memory;
mod physical_device;
mod pipeline;
mod pipeline_cache;
mod scene;
mod spirv;

use std::sync::{Arc, Mutex, MutexGuard};

pub use cast::{Limits, MAX_CHUNK_TRIANGLES};
pub use device_select::DeviceOverride;
pub use error::{Error, Result};
pub use gpu_types::{Hit, Ray, Triangle, View};
pub use physical_device::DeviceInfo;

pub use bvh_scene::BvhStats;
use bvh_scene::{BvhPipeline, BvhResources};
use cast::Source;
use device::DeviceShared;
use instance::Instance;
use pipeline::Pipeline;
use pipeline_cache::PipelineCache;
use scene::SceneResources;

/// How to create a [`Context`].
#[derive(Debug, Clone, Default)]
pub struct ContextDesc {
    pub device: DeviceOverride,
    /// Enable VK_LAYER_KHRONOS_validation (with synchronization validation when available).
    pub validation: bool,
    pub limits: Limits,
}

/// Lists every physical device, marking the one `desc` would choose and why the others
/// were not.
pub fn enumerate_devices(desc: &ContextDesc) -> Result<Vec<DeviceInfo>> {
    let instance = Instance::new(desc.validation)?;
    let (devices, _) = physical_device::enumerate(&instance, &desc.device)?;
    Ok(devices.into_iter().map(|d| d.info).collect())
}

/// A Vulkan device with the pick pipeline, from which scenes are made.
pub struct Context {
    pipeline: Arc<Pipeline>,
    bvh_pipeline: Arc<BvhPipeline>,
    pipeline_cache_warm: bool,
    device: Arc<DeviceShared>,
    info: DeviceInfo,
    limits: Limits,
}

impl Context {
    pub fn new(desc: &ContextDesc) -> Result<Context> {
        desc.limits.check()?;
        let instance = Instance::new(desc.validation)?;
        let (devices, selection) = physical_device::enumerate(&instance, &desc.device)?;
        let Some(chosen) = selection.chosen else {
            let candidates: Vec<_> = devices.iter().map(|d| d.candidate.clone()).collect();
            return Err(Error::NoDevice(selection.failure_message(&candidates)));
        };
        let physical = devices[chosen].clone();
        let info = physical.info.clone();
        let device = DeviceShared::new(instance, physical)?;
        let cache = PipelineCache::open(&device, shader_hash()?)?;
        let pipeline = Pipeline::new(&device, &cache)?;
        let bvh_pipeline = bvh_scene::bvh_pipeline(&device, &cache)?;
        cache.save();
        Ok(Context {
            pipeline,
            bvh_pipeline,
            pipeline_cache_warm: cache.warm,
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

    /// Whether the pipelines came from a saved pipeline cache (no shader compile).
    pub fn pipeline_cache_warm(&self) -> bool {
        self.pipeline_cache_warm
    }

    /// Uploads a scene with a BVH. Triangle `i` is reported as prim `i`.
    pub fn create_scene(&self, triangles: &[Triangle]) -> Result<Scene> {
        self.create_scene_with(triangles, Accel::default())
    }

    /// Uploads a scene cast with `accel`. Both answer exactly the same.
    pub fn create_scene_with(&self, triangles: &[Triangle], accel: Accel) -> Result<Scene> {
        let resources = match accel {
            Accel::Brute => Resources::Brute(SceneResources::new(
                &self.device,
                &self.pipeline,
                triangles,
                &self.limits,
            )?),
            Accel::Bvh => Resources::Bvh(BvhResources::new(
                &self.device,
                &self.bvh_pipeline,
                triangles,
                &self.limits,
            )?),
        };
        Ok(Scene {
            resources: Mutex::new(resources),
            triangle_count: triangles.len(),
            accel,
        })
    }
}

/// How a scene finds the nearest triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Accel {
    /// A BVH built on the host and traversed in the shader (the default).
    #[default]
    Bvh,
    /// Every ray against every triangle: the oracle.
    Brute,
}

/// What a scene holds on the device.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneStats {
    pub accel: Accel,
    pub triangles: u64,
    /// Device bytes of the scene's geometry (BVH nodes and triangles, or the triangles).
    pub device_bytes: u64,
    /// The BVH's build figures (None for brute force).
    pub bvh: Option<BvhStats>,
    /// Rays the BVH traversal gave up on and brute force answered, so far.
    pub retried_rays: u64,
}

enum Resources {
    Brute(SceneResources),
    Bvh(BvhResources),
}

/// A hash of every shader the context compiles: part of the pipeline cache's key.
fn shader_hash() -> Result<u64> {
    let mut words = pipeline::pick_spirv()?;
    words.extend(bvh_scene::pick_bvh_spirv()?);
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    Ok(pipeline_cache::fnv1a(&bytes))
}

/// Triangles on the device, ready to cast against. A scene keeps its device alive, so it
/// may outlive the [`Context`] it came from.
pub struct Scene {
    // Casting reuses one set of buffers and one command buffer; the mutex keeps concurrent
    // misuse from interleaving them.
    resources: Mutex<Resources>,
    triangle_count: usize,
    accel: Accel,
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
        Ok(match &*self.lock()? {
            Resources::Brute(r) => r.device.instance.validation_messages(),
            Resources::Bvh(r) => r.validation_messages(),
        })
    }

    pub fn stats(&self) -> Result<SceneStats> {
        let triangles = self.triangle_count as u64;
        Ok(match &*self.lock()? {
            Resources::Brute(_) => SceneStats {
                accel: Accel::Brute,
                triangles,
                device_bytes: triangles * size_of::<Triangle>() as u64,
                bvh: None,
                retried_rays: 0,
            },
            Resources::Bvh(r) => SceneStats {
                accel: Accel::Bvh,
                triangles,
                device_bytes: r.stats.device_bytes,
                bvh: Some(r.stats.clone()),
                retried_rays: r.retried,
            },
        })
    }

    /// Caps the BVH traversal loop (tests use a tiny cap to force the brute-force re-cast
    /// of unfinished rays); no effect on a brute-force scene.
    #[doc(hidden)]
    pub fn set_max_iterations(&self, n: u32) -> Result<()> {
        if let Resources::Bvh(r) = &mut *self.lock()? {
            r.max_iterations = n.clamp(1, bvh::gpu::BVH_MAX_ITERATIONS);
        }
        Ok(())
    }

    fn cast(&self, view: Option<&View>, source: Source<'_>, hits: &mut [Hit]) -> Result<()> {
        match &mut *self.lock()? {
            Resources::Brute(r) => cast::cast(r, view, source, hits),
            Resources::Bvh(r) => r.cast(view, source, hits),
        }
    }

    fn lock(&self) -> Result<MutexGuard<'_, Resources>> {
        self.resources.lock().map_err(|_| {
            Error::Panic("an earlier call on this scene panicked; the scene is unusable".into())
        })
    }

    /// Nearest hits of the rays through the centres of `pixels` ((x, y), (0, 0) top left).
    pub fn cast_pixels(&self, view: &View, pixels: &[[u32; 2]], hits: &mut [Hit]) -> Result<()> {
        same_len(pixels.len(), hits.len())?;
        cast::check_view(view)?;
        cast::check_pixels(view, pixels)?;
        self.cast(Some(view), Source::Pixels(pixels), hits)
    }

    /// Nearest hits of row-major frame pixels `first_pixel .. first_pixel + hits.len()`.
    pub fn cast_frame(&self, view: &View, first_pixel: u32, hits: &mut [Hit]) -> Result<()> {
        cast::check_view(view)?;
        cast::check_frame(view, first_pixel, hits.len())?;
        self.cast(Some(view), Source::Frame { first: first_pixel }, hits)
    }

    /// Nearest hits of arbitrary rays.
    pub fn cast_rays(&self, rays: &[Ray], hits: &mut [Hit]) -> Result<()> {
        same_len(rays.len(), hits.len())?;
        cast::check_rays(rays)?;
        self.cast(None, Source::Rays(rays), hits)
    }
}

fn same_len(inputs: usize, hits: usize) -> Result<()> {
    if inputs != hits {
        return Err(Error::InvalidArgument(format!(
            "{inputs} inputs but room for {hits} hits"
        )));
    }
    Ok(())
}

/// The crate version.
pub fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
