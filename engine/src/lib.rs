//! vkpick's engine: nearest-hit picking with a brute-force Vulkan compute shader
//! (shaders/pick.comp), behind a safe Rust API ([`Context`], [`Scene`]) and a C ABI
//! (`ffi`, header in include/vkpick_engine.h).

#![warn(clippy::undocumented_unsafe_blocks)]

mod buffer;
mod cast;
mod device;
pub mod device_select;
mod error;
pub mod ffi;
pub mod gpu_types;
mod instance;
mod memory;
mod physical_device;
mod pipeline;
mod scene;

use std::sync::{Arc, Mutex, MutexGuard};

pub use cast::{Limits, MAX_CHUNK_TRIANGLES};
pub use device_select::DeviceOverride;
pub use error::{Error, Result};
pub use gpu_types::{Hit, Ray, Triangle, View};
pub use physical_device::DeviceInfo;

use cast::Source;
use device::DeviceShared;
use instance::Instance;
use pipeline::Pipeline;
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
        let pipeline = Pipeline::new(&device)?;
        Ok(Context {
            pipeline,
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

    /// Uploads a scene. Triangle `i` is reported as prim `i`.
    pub fn create_scene(&self, triangles: &[Triangle]) -> Result<Scene> {
        let resources = SceneResources::new(&self.device, &self.pipeline, triangles, &self.limits)?;
        Ok(Scene {
            resources: Mutex::new(resources),
            triangle_count: triangles.len(),
        })
    }
}

/// Triangles on the device, ready to cast against. A scene keeps its device alive, so it
/// may outlive the [`Context`] it came from.
pub struct Scene {
    // Casting reuses one set of buffers and one command buffer; the mutex keeps concurrent
    // misuse from interleaving them.
    resources: Mutex<SceneResources>,
    triangle_count: usize,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// Validation warnings and errors seen so far on the scene's device.
    pub fn validation_messages(&self) -> Result<u32> {
        Ok(self.lock()?.device.instance.validation_messages())
    }

    fn lock(&self) -> Result<MutexGuard<'_, SceneResources>> {
        self.resources.lock().map_err(|_| {
            Error::Panic("an earlier call on this scene panicked; the scene is unusable".into())
        })
    }

    /// Nearest hits of the rays through the centres of `pixels` ((x, y), (0, 0) top left).
    pub fn cast_pixels(&self, view: &View, pixels: &[[u32; 2]], hits: &mut [Hit]) -> Result<()> {
        same_len(pixels.len(), hits.len())?;
        cast::check_view(view)?;
        cast::check_pixels(view, pixels)?;
        cast::cast(&mut *self.lock()?, Some(view), Source::Pixels(pixels), hits)
    }

    /// Nearest hits of row-major frame pixels `first_pixel .. first_pixel + hits.len()`.
    pub fn cast_frame(&self, view: &View, first_pixel: u32, hits: &mut [Hit]) -> Result<()> {
        cast::check_view(view)?;
        cast::check_frame(view, first_pixel, hits.len())?;
        cast::cast(
            &mut *self.lock()?,
            Some(view),
            Source::Frame { first: first_pixel },
            hits,
        )
    }

    /// Nearest hits of arbitrary rays.
    pub fn cast_rays(&self, rays: &[Ray], hits: &mut [Hit]) -> Result<()> {
        same_len(rays.len(), hits.len())?;
        cast::check_rays(rays)?;
        cast::cast(&mut *self.lock()?, None, Source::Rays(rays), hits)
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
