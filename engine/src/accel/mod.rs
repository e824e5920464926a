//! Accelerations: how a scene finds the nearest triangle of the rays of a batch. Each one
//! is a module that binds its scene data next to the batch buffers (batch.rs) and records
//! its dispatches for one loaded batch, behind [`Acceleration`]: brute.rs (every ray
//! against every triangle, the oracle) and bvh.rs (a BVH built on the host and traversed
//! in the shader). Both are modes of one shader, [`PICK`] (shaders/pick_bvh.comp), which
//! reads the triangles through uniform texel buffers ([`TexelView`]). A new acceleration
//! or query kind is a new module here, cast through the same batch layer.

pub mod brute;
pub mod bvh;
pub mod instanced;
pub mod tiles;

use std::sync::{Arc, Mutex};

use ash::vk;

pub use self::bvh::BvhStats;
use crate::batch::{Batch, BatchBindings, BatchCast};
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_HITS, BVH_BINDING_NODES, BVH_BINDING_PIXELS, BVH_BINDING_RAYS,
    BVH_BINDING_TRIANGLES, BVH_BINDING_VIEW,
};
use crate::error::{Error, Result, VkCall};
use crate::gpu_types::Triangle;
use crate::vulkan::device::DeviceShared;
use crate::vulkan::memory::Buffer;
use crate::vulkan::pipeline::Pipeline;
use crate::vulkan::pipeline_cache::{self, PipelineCache};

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
    /// Frame views cast through screen-tile bins (accel::tiles) rather than the traversal.
    pub tile_frames: u64,
    /// Whether the scene data went through a staging buffer and a copy (a discrete GPU
    /// without resizable BAR, or `force_staged`) rather than a mapping.
    pub staged: bool,
    /// Whether the scene's mapped ray and hit buffers are non-coherent, so every host
    /// write is flushed and every read invalidated (set by `Scene::stats`).
    pub non_coherent: bool,
    /// Instances of an instanced scene (0 for a scene of triangles).
    pub instances: u64,
    /// Instances whose margin bound does not hold, so every ray reaching them tests all
    /// their triangles (docs/architecture.md, "Two-level BVH (instances)"); BVH only.
    pub exhaustive_instances: u64,
}

/// One acceleration's scene data on the device, cast through a [`Batch`].
pub trait Acceleration: Send {
    /// Casts the rays loaded into `cast.batch` and writes their answers to `cast.out`.
    fn cast_batch(&mut self, cast: BatchCast<'_, '_>) -> Result<()>;

    /// What the scene holds; `triangles` is the count it was given.
    fn stats(&self, triangles: u64) -> SceneStats;

    /// Caps the BVH traversal loop (tests force the brute-force re-cast with it); no
    /// effect on an acceleration without one.
    fn set_max_iterations(&mut self, _n: u32) {}

    /// Which way frames are cast (accel::tiles); no effect on an acceleration without bins.
    fn set_tile_mode(&mut self, _mode: tiles::TileMode) {}

    /// The bounds outside which an arbitrary ray hits nothing, for the host to answer such
    /// rays without a dispatch (cull.rs); None: every ray is cast (brute force, which tests
    /// every triangle, and instanced scenes).
    fn ray_cull(&self) -> Option<crate::cull::RayCull> {
        None
    }

    /// Replaces every instance's world matrix (instanced scenes only).
    fn set_instance_transforms(&mut self, _batch: &mut Batch, _worlds: &[[f64; 12]]) -> Result<()> {
        Err(Error::InvalidArgument(
            "the scene has no instances (it was made from triangles)".to_owned(),
        ))
    }
}

/// The pick and tile pipelines, made once per context and shared by every acceleration,
/// and the instanced pipeline, made with the context's pipeline cache when the first
/// instanced scene needs it (so a context that casts only triangles never compiles it).
pub struct Pipelines {
    pick: Arc<Pipeline>,
    tiles: Arc<Pipeline>,
    inst: Mutex<Option<Arc<Pipeline>>>,
    cache: PipelineCache,
}

impl Pipelines {
    /// The flat pipelines from `cache`, which is saved and kept for the instanced one.
    pub fn new(device: &Arc<DeviceShared>, cache: PipelineCache) -> Result<Pipelines> {
        let pipelines = Pipelines {
            pick: PICK.pipeline(device, &cache)?,
            tiles: tiles::TILES.pipeline(device, &cache)?,
            inst: Mutex::new(None),
            cache,
        };
        pipelines.cache.save();
        Ok(pipelines)
    }

    /// Whether the flat pipelines came from a saved cache.
    pub fn cache_warm(&self) -> bool {
        self.cache.warm
    }

    /// The instanced pipeline, made on first use (and the cache saved with it).
    fn inst(&self) -> Result<Arc<Pipeline>> {
        let mut inst = self
            .inst
            .lock()
            .map_err(|_| Error::Panic("an earlier pipeline creation panicked".into()))?;
        if let Some(p) = inst.as_ref() {
            return Ok(p.clone());
        }
        let p = instanced::INST.pipeline(&self.pick.device, &self.cache)?;
        self.cache.save_now();
        *inst = Some(p.clone());
        Ok(p)
    }

    /// A hash of the shaders the pipelines compile: part of the pipeline cache's key.
    pub fn shader_hash() -> Result<u64> {
        let mut bytes: Vec<u8> = Vec::new();
        for shader in [&PICK, &tiles::TILES, &instanced::INST] {
            bytes.extend(shader.words()?.iter().flat_map(|w| w.to_le_bytes()));
        }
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
            Accel::Brute => Box::new(brute::Brute::new(&self.pick, batch, triangles)?),
            Accel::Bvh => Box::new(bvh::Bvh::new(self, batch, triangles)?),
        })
    }

    /// Uploads a BVH built before: the BVH scene, with nothing built here.
    pub fn create_from_bvh(
        &self,
        batch: &mut Batch,
        bvh: &crate::bvh::GpuBvh,
    ) -> Result<Box<dyn Acceleration>> {
        Ok(Box::new(bvh::Bvh::upload(self, batch, bvh, 0.0)?))
    }

    /// Uploads an instanced scene for `accel` (instances.rs checks it).
    pub fn create_instanced(
        &self,
        accel: Accel,
        batch: &mut Batch,
        meshes: &[&[Triangle]],
        instances: &[crate::instances::MeshInstance],
    ) -> Result<Box<dyn Acceleration>> {
        Ok(match accel {
            Accel::Brute => Box::new(instanced::FlatInstances::new(
                &self.pick, batch, meshes, instances,
            )?),
            Accel::Bvh => Box::new(instanced::Instanced::new(self, batch, meshes, instances)?),
        })
    }
}

/// Where the shaders bind the batch buffers (shared/bvh.h).
const BATCH: BatchBindings = BatchBindings {
    view: BVH_BINDING_VIEW,
    pixels: BVH_BINDING_PIXELS,
    rays: BVH_BINDING_RAYS,
    hits: BVH_BINDING_HITS,
};

/// shaders/pick_bvh.comp (compiled by CMake, see build.rs), the one pick shader: BVH
/// traversal, or brute force over a triangle window (`brute = 1`). Nodes and triangles are
/// uniform texel buffers.
pub const PICK: Shader = Shader::new(
    "pick_bvh.comp.spv",
    include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick_bvh.comp.spv")),
    &[(BVH_BINDING_NODES, TEXEL), (BVH_BINDING_TRIANGLES, TEXEL)],
);

/// The descriptor type of the scene's nodes, triangles and instances.
pub(crate) const TEXEL: vk::DescriptorType = vk::DescriptorType::UNIFORM_TEXEL_BUFFER;

/// A compute shader and the interface its pipeline is made with.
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
    /// A shader of this module (the pick shader's builds and the tile shader): each binds
    /// the batch buffers at BATCH and takes a BvhDispatch as its push constants.
    pub(crate) const fn new(
        name: &'static str,
        spirv: &'static [u8],
        data: &'static [(u32, vk::DescriptorType)],
    ) -> Shader {
        Shader {
            name,
            spirv,
            batch: BATCH,
            data,
            push_bytes: size_of::<BvhDispatch>() as u32,
        }
    }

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

/// A uniform texel buffer view (RGBA32UI) over texels `first .. first + texels` of a
/// buffer.
pub struct TexelView {
    device: Arc<DeviceShared>,
    pub raw: vk::BufferView,
}

impl TexelView {
    /// `first * 16` must be a multiple of minTexelBufferOffsetAlignment.
    pub fn new(
        device: &Arc<DeviceShared>,
        buffer: &Buffer,
        first: u64,
        texels: u64,
        what: &str,
    ) -> Result<TexelView> {
        assert!(
            (first + texels.max(1)) * 16 <= buffer.size(),
            "texel view beyond its buffer"
        );
        let max = u64::from(device.physical.limits.max_texel_buffer_elements);
        if texels > max {
            return Err(Error::TooLarge(format!(
                "the {what} has {texels} texels; the device binds at most {max} \
                 (maxTexelBufferElements)"
            )));
        }
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.raw)
            .format(vk::Format::R32G32B32A32_UINT)
            .offset(first * 16)
            .range(texels.max(1) * 16);
        // SAFETY: the buffer has UNIFORM_TEXEL_BUFFER usage (its owner made it so) and the
        // range lies inside it.
        let raw =
            unsafe { device.raw.create_buffer_view(&info, None) }.call("vkCreateBufferView")?;
        Ok(TexelView {
            device: device.clone(),
            raw,
        })
    }
}

impl Drop for TexelView {
    fn drop(&mut self) {
        // SAFETY: owners wait for the GPU before dropping.
        unsafe { self.device.raw.destroy_buffer_view(self.raw, None) };
    }
}

/// The descriptor write of a texel buffer `view` at `binding` of `set`.
pub fn texel_write(
    set: vk::DescriptorSet,
    binding: u32,
    view: &[vk::BufferView],
) -> vk::WriteDescriptorSet<'_> {
    vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(binding)
        .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
        .texel_buffer_view(view)
}
