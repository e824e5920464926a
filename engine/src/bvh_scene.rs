//! A scene cast through its BVH: the BVH pick pipeline (shaders/pick_bvh.comp), the
//! scene's device data (nodes and leaf-ordered triangles as uniform texel buffers: about
//! 1.5x faster than storage-buffer loads on llvmpipe, and 2^27 texels = 2 GiB per binding,
//! so a 10M-triangle mesh needs no split), and the casting loop.
//!
//! Casting: rays go in batches; frame pixels go to workgroups in 8x8 tiles. A ray whose
//! traversal ran out of iterations comes back as HIT_RETRY and is cast again by brute force
//! over the leaf-ordered triangles, in chunks (the same plan as the brute-force path), so a
//! pathological ray is slow, never wrong.

use std::sync::Arc;
use std::time::Instant;

use ash::vk;

use crate::buffer::Buffer;
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_HITS, BVH_BINDING_NODES, BVH_BINDING_PIXELS, BVH_BINDING_RAYS,
    BVH_BINDING_TRIANGLES, BVH_BINDING_VIEW, BVH_MAX_ITERATIONS, BVH_TILE, HIT_RETRY,
};
use crate::bvh::{build_bvh, BuildConfig, GpuBvh};
use crate::cast::{plan_batch, Limits, Source};
use crate::device::{CommandPool, DeviceShared, Fence};
use crate::device_buffer::{DeviceBuffer, TexelView, Upload};
use crate::error::{Error, Result};
use crate::gpu_types::{Hit, Ray, Triangle, View, MODE_FRAME, MODE_PIXELS, MODE_RAYS};
use crate::pipeline::{DescriptorPool, Pipeline};
use crate::pipeline_cache::PipelineCache;
use crate::scene::Window;

/// shaders/pick_bvh.comp, compiled by CMake (see build.rs).
static PICK_BVH_SPIRV: &[u8] =
    include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick_bvh.comp.spv"));

pub fn pick_bvh_spirv() -> Result<Vec<u32>> {
    ash::util::read_spv(&mut std::io::Cursor::new(PICK_BVH_SPIRV))
        .map_err(|e| Error::Panic(format!("the embedded pick_bvh.comp.spv is not SPIR-V: {e}")))
}

const GROUP: u32 = BVH_TILE * BVH_TILE;

/// The BVH pick pipeline of shaders/pick_bvh.comp: nodes and triangles are read through
/// uniform texel buffers.
pub type BvhPipeline = Pipeline;

pub fn bvh_pipeline(device: &Arc<DeviceShared>, cache: &PipelineCache) -> Result<Arc<Pipeline>> {
    let storage = vk::DescriptorType::STORAGE_BUFFER;
    let texel = vk::DescriptorType::UNIFORM_TEXEL_BUFFER;
    Pipeline::compute(
        device,
        cache,
        &pick_bvh_spirv()?,
        &[
            (BVH_BINDING_VIEW, vk::DescriptorType::UNIFORM_BUFFER),
            (BVH_BINDING_NODES, texel),
            (BVH_BINDING_TRIANGLES, texel),
            (BVH_BINDING_PIXELS, storage),
            (BVH_BINDING_RAYS, storage),
            (BVH_BINDING_HITS, storage),
        ],
        size_of::<BvhDispatch>() as u32,
    )
}

/// What building and uploading a BVH scene took.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BvhStats {
    pub build_seconds: f64,
    pub nodes: u64,
    /// Triangles in the BVH (zero-area ones are left out).
    pub triangles: u64,
    /// Device bytes of nodes and triangles.
    pub device_bytes: u64,
    pub max_stack: u32,
    /// Whether the data went through a staging buffer (discrete GPU).
    pub staged: bool,
}

pub struct BvhResources {
    pub stats: BvhStats,
    /// The scene fields of every dispatch's push constants.
    scene: BvhDispatch,
    tri_count: u32,
    batch_capacity: u32,
    pub limits: Limits,
    pub max_iterations: u32,
    /// Rays cast again by brute force so far (traversal ran out of iterations).
    pub retried: u64,
    pending: bool,
    // Field order is drop order: the set and views go before the buffers they name.
    descriptors: DescriptorPool,
    commands: CommandPool,
    fence: Fence,
    _node_view: TexelView,
    _tri_view: TexelView,
    view: Buffer,
    pixels: Buffer,
    rays: Buffer,
    hits: Buffer,
    _nodes: DeviceBuffer,
    _tris: DeviceBuffer,
    pipeline: Arc<BvhPipeline>,
    device: Arc<DeviceShared>,
}

const PIXEL_BYTES: u64 = 8;
const RAY_BYTES: u64 = size_of::<Ray>() as u64;
const HIT_BYTES: u64 = size_of::<Hit>() as u64;

impl BvhResources {
    pub fn new(
        device: &Arc<DeviceShared>,
        pipeline: &Arc<BvhPipeline>,
        triangles: &[Triangle],
        limits: &Limits,
    ) -> Result<BvhResources> {
        crate::scene::triangle_count(triangles.len())?;
        let start = Instant::now();
        let bvh: GpuBvh = build_bvh(triangles, &BuildConfig::default())?;
        let build_seconds = start.elapsed().as_secs_f64();
        let texel = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let nodes = DeviceBuffer::new(device, &bvh.nodes, texel, "BVH node buffer")?;
        let tris = DeviceBuffer::new(device, &bvh.triangles, texel, "BVH triangle buffer")?;
        let node_view = TexelView::new(&nodes, bvh.nodes.len() as u64, "BVH node buffer")?;
        let tri_view = TexelView::new(&tris, bvh.triangles.len() as u64, "BVH triangle buffer")?;
        let lim = &device.physical.limits;
        let max_range = u64::from(lim.max_storage_buffer_range);
        let batch_capacity = [
            u64::from(limits.batch_rays),
            max_range / RAY_BYTES,
            u64::from(lim.max_compute_work_group_count[0]) * u64::from(GROUP),
        ]
        .into_iter()
        .min()
        .unwrap_or(1)
        .max(1) as u32;
        let cap = u64::from(batch_capacity);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let view = Buffer::new(
            device,
            size_of::<View>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            "view uniform buffer",
        )?;
        let pixels = Buffer::new(device, cap * PIXEL_BYTES, storage, "pixel buffer")?;
        let rays = Buffer::new(device, cap * RAY_BYTES, storage, "ray buffer")?;
        let hits = Buffer::new(device, cap * HIT_BYTES, storage, "hit buffer")?;
        let descriptors = DescriptorPool::new(pipeline, 1)?;
        let buf = |b: &Buffer| {
            [vk::DescriptorBufferInfo::default()
                .buffer(b.raw)
                .offset(0)
                .range(b.size())]
        };
        let (vi, pi, ri, hi) = (buf(&view), buf(&pixels), buf(&rays), buf(&hits));
        let nv = [node_view.raw];
        let tv = [tri_view.raw];
        let set = descriptors.sets[0];
        let w = |binding: u32, ty: vk::DescriptorType| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding)
                .descriptor_type(ty)
        };
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let writes = [
            w(BVH_BINDING_VIEW, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&vi),
            w(BVH_BINDING_NODES, vk::DescriptorType::UNIFORM_TEXEL_BUFFER).texel_buffer_view(&nv),
            w(
                BVH_BINDING_TRIANGLES,
                vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
            )
            .texel_buffer_view(&tv),
            w(BVH_BINDING_PIXELS, sb).buffer_info(&pi),
            w(BVH_BINDING_RAYS, sb).buffer_info(&ri),
            w(BVH_BINDING_HITS, sb).buffer_info(&hi),
        ];
        // SAFETY: the set, buffers and views are live and unused by the GPU.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        let stats = BvhStats {
            build_seconds,
            nodes: bvh.node_count() as u64,
            triangles: bvh.triangle_count() as u64,
            device_bytes: bvh.bytes(),
            max_stack: bvh.max_stack,
            staged: nodes.upload == Upload::Staged,
        };
        Ok(BvhResources {
            stats,
            scene: BvhDispatch {
                scene_extent: bvh.scene_extent,
                root_amp: bvh.root_amp,
                scene_lo_x: bvh.scene_box.lo[0],
                scene_lo_y: bvh.scene_box.lo[1],
                scene_lo_z: bvh.scene_box.lo[2],
                scene_hi_x: bvh.scene_box.hi[0],
                scene_hi_y: bvh.scene_box.hi[1],
                scene_hi_z: bvh.scene_box.hi[2],
                ..BvhDispatch::default()
            },
            tri_count: bvh.triangle_count() as u32,
            batch_capacity,
            limits: limits.clone(),
            max_iterations: BVH_MAX_ITERATIONS,
            retried: 0,
            pending: false,
            descriptors,
            commands: CommandPool::new(device)?,
            fence: Fence::new(device)?,
            _node_view: node_view,
            _tri_view: tri_view,
            view,
            pixels,
            rays,
            hits,
            _nodes: nodes,
            _tris: tris,
            pipeline: pipeline.clone(),
            device: device.clone(),
        })
    }

    pub fn validation_messages(&self) -> u32 {
        self.device.instance.validation_messages()
    }

    fn submit(&mut self, record: impl FnOnce(&ash::Device, vk::CommandBuffer)) -> Result<()> {
        let d = &self.device.raw;
        let cb = self.commands.buffer;
        // SAFETY: the command buffer is idle (every submission's fence is waited for); the
        // handles recorded belong to this scene's device and are alive.
        unsafe {
            self.commands.begin()?;
            d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, self.pipeline.raw);
            d.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::COMPUTE,
                self.pipeline.layout,
                0,
                &[self.descriptors.sets[0]],
                &[],
            );
            record(d, cb);
            self.commands.end(true)?;
        }
        self.device.submit(cb, self.fence.raw)?;
        self.pending = true;
        self.fence.wait_and_reset(self.limits.fence_timeout)?;
        self.pending = false;
        Ok(())
    }

    /// Casts every ray of `source` (hits.len() of them). Arguments must have been checked.
    pub fn cast(
        &mut self,
        view: Option<&View>,
        source: Source<'_>,
        hits: &mut [Hit],
    ) -> Result<()> {
        if self.pending {
            self.fence.wait_and_reset(self.limits.fence_timeout)?;
            self.pending = false;
        }
        if hits.is_empty() {
            return Ok(());
        }
        if let Some(v) = view {
            self.view.write(0, std::slice::from_ref(v))?;
        }
        let width = view.map_or(1, |v| v.size[0]);
        let capacity = self.batch_capacity as usize;
        let mut start = 0usize;
        while start < hits.len() {
            let n = capacity.min(hits.len() - start);
            let base = BvhDispatch {
                count: n as u32,
                max_iterations: self.max_iterations,
                ..self.scene
            };
            let (push, groups) = match source {
                Source::Pixels(pixels) => {
                    self.pixels.write(0, &pixels[start..start + n])?;
                    (
                        BvhDispatch {
                            mode: MODE_PIXELS,
                            ..base
                        },
                        [(n as u32).div_ceil(GROUP), 1],
                    )
                }
                Source::Rays(rays) => {
                    self.rays.write(0, &rays[start..start + n])?;
                    (
                        BvhDispatch {
                            mode: MODE_RAYS,
                            ..base
                        },
                        [(n as u32).div_ceil(GROUP), 1],
                    )
                }
                Source::Frame { first } => {
                    // check_frame keeps first + start + n <= 2^32.
                    let k0 = u64::from(first) + start as u64;
                    let k1 = k0 + n as u64 - 1;
                    let (r0, r1) = (k0 / u64::from(width), k1 / u64::from(width));
                    let push = BvhDispatch {
                        mode: MODE_FRAME,
                        first: k0 as u32,
                        first_row: r0 as u32,
                        tiles_x: width.div_ceil(BVH_TILE),
                        ..base
                    };
                    (
                        push,
                        [
                            width.div_ceil(BVH_TILE),
                            ((r1 - r0 + 1) as u32).div_ceil(BVH_TILE),
                        ],
                    )
                }
            };
            let layout = self.pipeline.layout;
            self.submit(|d, cb| {
                push_constants(d, cb, layout, &push);
                // SAFETY: recording into cb with the pipeline and set bound.
                unsafe { d.cmd_dispatch(cb, groups[0], groups[1], 1) };
            })?;
            let out = &mut hits[start..start + n];
            // A traversal miss writes only its prim (bvh.h); the rest of the record is the
            // engine's to fill in.
            self.hits.read_map(out, |h| {
                if h.prim == Hit::MISS.prim {
                    Hit::MISS
                } else {
                    h
                }
            })?;
            self.retry(view, source, start, out)?;
            start += n;
        }
        Ok(())
    }

    /// Casts the HIT_RETRY rays of a batch again by brute force.
    fn retry(
        &mut self,
        view: Option<&View>,
        source: Source<'_>,
        start: usize,
        out: &mut [Hit],
    ) -> Result<()> {
        let failed: Vec<usize> = (0..out.len())
            .filter(|&i| out[i].prim == HIT_RETRY)
            .collect();
        if failed.is_empty() {
            return Ok(());
        }
        self.retried += failed.len() as u64;
        let mode = match source {
            Source::Rays(rays) => {
                let list: Vec<Ray> = failed.iter().map(|&i| rays[start + i]).collect();
                self.rays.write(0, &list)?;
                MODE_RAYS
            }
            Source::Pixels(pixels) => {
                let list: Vec<[u32; 2]> = failed.iter().map(|&i| pixels[start + i]).collect();
                self.pixels.write(0, &list)?;
                MODE_PIXELS
            }
            Source::Frame { first } => {
                let w = u64::from(view.map_or(1, |v| v.size[0]));
                let list: Vec<[u32; 2]> = failed
                    .iter()
                    .map(|&i| {
                        let k = u64::from(first) + (start + i) as u64;
                        [(k % w) as u32, (k / w) as u32]
                    })
                    .collect();
                self.pixels.write(0, &list)?;
                MODE_PIXELS
            }
        };
        let count = failed.len() as u32;
        let windows = [Window {
            base: 0,
            count: self.tri_count,
        }];
        let mut results = vec![Hit::MISS; failed.len()];
        if self.tri_count > 0 {
            let plan = plan_batch(
                count,
                &windows,
                self.limits.chunk_triangles,
                self.limits.tests_per_submission,
            );
            for submission in &plan {
                let pushes: Vec<BvhDispatch> = submission
                    .iter()
                    .map(|p| BvhDispatch {
                        mode,
                        count,
                        brute: 1,
                        tri_begin: p.tri_begin,
                        tri_end: p.tri_end,
                        init: u32::from(p.init),
                        max_iterations: self.max_iterations,
                        ..self.scene
                    })
                    .collect();
                let chunk_barrier = [vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                    .dst_access_mask(vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE)];
                let layout = self.pipeline.layout;
                self.submit(|d, cb| {
                    for p in &pushes {
                        // SAFETY: recording into cb; the barrier orders the chunks' hit
                        // buffer read-modify-writes.
                        unsafe {
                            d.cmd_pipeline_barrier(
                                cb,
                                vk::PipelineStageFlags::COMPUTE_SHADER,
                                vk::PipelineStageFlags::COMPUTE_SHADER,
                                vk::DependencyFlags::empty(),
                                &chunk_barrier,
                                &[],
                                &[],
                            );
                        }
                        push_constants(d, cb, layout, p);
                        // SAFETY: as above.
                        unsafe { d.cmd_dispatch(cb, count.div_ceil(GROUP), 1, 1) };
                    }
                })?;
            }
            self.hits.read(&mut results)?;
        }
        for (&i, h) in failed.iter().zip(results) {
            out[i] = h;
        }
        Ok(())
    }
}

impl Drop for BvhResources {
    fn drop(&mut self) {
        if self.pending {
            let _ = self.device.wait_idle();
        }
    }
}

fn push_constants(
    d: &ash::Device,
    cb: vk::CommandBuffer,
    layout: vk::PipelineLayout,
    p: &BvhDispatch,
) {
    // SAFETY: cb is being recorded (see submit); the range matches the pipeline layout.
    unsafe {
        d.cmd_push_constants(
            cb,
            layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            bytemuck::bytes_of(p),
        )
    };
}
