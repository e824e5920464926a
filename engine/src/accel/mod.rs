//! Accelerations: how a scene finds the nearest triangle of the rays of a batch. Each one
//! is a module that creates its pipeline, binds its scene data next to the batch buffers
//! (batch.rs) and records its dispatches for one loaded batch, behind [`Acceleration`]:
//! brute.rs (every ray against every triangle, the oracle) and bvh.rs (a BVH built on the
//! host and traversed in the shader). A new acceleration or query kind is a new module
//! here, cast through the same batch layer.

pub mod brute;
pub mod bvh;

use std::sync::Arc;

use ash::vk;

pub use self::bvh::BvhStats;
use crate::batch::{Batch, BatchBindings, Loaded};
use crate::device::DeviceShared;
use crate::error::{Error, Result};
use crate::gpu_types::{Hit, Triangle};
use crate::pipeline::Pipeline;
use crate::pipeline_cache::{self, PipelineCache};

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

/// One acceleration's scene data on the device, cast through a [`Batch`].
pub trait Acceleration: Send {
    /// Casts the rays loaded into `batch` and writes their nearest hits to `out`
    /// (`loaded.count` of them).
    fn cast_batch(&mut self, batch: &mut Batch, loaded: &Loaded<'_>, out: &mut [Hit])
        -> Result<()>;

    /// What the scene holds; `triangles` is the count it was given.
    fn stats(&self, triangles: u64) -> SceneStats;

    /// Caps the BVH traversal loop (tests force the brute-force re-cast with it); no
    /// effect on an acceleration without one.
    fn set_max_iterations(&mut self, _n: u32) {}
}

/// The pipeline of every acceleration, made once per context.
pub struct Pipelines {
    brute: Arc<Pipeline>,
    bvh: Arc<Pipeline>,
}

impl Pipelines {
    pub fn new(device: &Arc<DeviceShared>, cache: &PipelineCache) -> Result<Pipelines> {
        Ok(Pipelines {
            brute: brute::SHADER.pipeline(device, cache)?,
            bvh: bvh::SHADER.pipeline(device, cache)?,
        })
    }

    /// A hash of every shader the pipelines compile: part of the pipeline cache's key.
    pub fn shader_hash() -> Result<u64> {
        let mut words = brute::SHADER.words()?;
        words.extend(bvh::SHADER.words()?);
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        Ok(pipeline_cache::fnv1a(&bytes))
    }

    /// Uploads `triangles` for `accel`; a staged upload submits through `batch`.
    pub fn create(
        &self,
        accel: Accel,
        batch: &mut Batch,
        triangles: &[Triangle],
    ) -> Result<Box<dyn Acceleration>> {
        triangle_count(triangles.len())?;
        Ok(match accel {
            Accel::Brute => Box::new(brute::Brute::new(&self.brute, batch, triangles)?),
            Accel::Bvh => Box::new(bvh::Bvh::new(&self.bvh, batch, triangles)?),
        })
    }
}

/// An acceleration's compute shader and the interface its pipeline is made with.
pub struct Shader {
    /// The SPIR-V file's name, for errors.
    pub name: &'static str,
    /// The embedded SPIR-V.
    pub spirv: &'static [u8],
    /// Where the batch buffers are bound.
    pub batch: BatchBindings,
    /// The acceleration's own bindings: (binding, descriptor type).
    pub data: &'static [(u32, vk::DescriptorType)],
    /// The size of its push-constant struct.
    pub push_bytes: u32,
}

impl Shader {
    /// The SPIR-V words. include_bytes! gives no alignment guarantee, so they are copied
    /// out.
    pub fn words(&self) -> Result<Vec<u32>> {
        ash::util::read_spv(&mut std::io::Cursor::new(self.spirv))
            .map_err(|e| Error::Panic(format!("the embedded {} is not SPIR-V: {e}", self.name)))
    }

    /// The compute pipeline: one descriptor set of the batch and data bindings.
    pub fn pipeline(
        &self,
        device: &Arc<DeviceShared>,
        cache: &PipelineCache,
    ) -> Result<Arc<Pipeline>> {
        let bindings = [&self.batch.layout()[..], self.data].concat();
        Pipeline::compute(device, cache, &self.words()?, &bindings, self.push_bytes)
    }
}

/// The triangle count of a new scene: at least one, and at most i32::MAX, since prim is a
/// signed 32-bit index in the shaders.
pub fn triangle_count(len: usize) -> Result<u32> {
    if len == 0 {
        return Err(Error::InvalidArgument(
            "a scene needs at least one triangle (count is 0)".to_owned(),
        ));
    }
    u32::try_from(len)
        .ok()
        .filter(|&c| c <= i32::MAX as u32)
        .ok_or_else(|| {
            Error::TooLarge(format!(
                "the mesh has {len} triangles; at most {} fit (prim is a 32-bit signed index)",
                i32::MAX
            ))
        })
}
