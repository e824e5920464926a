//! The BVH (the default): built on the host (bvh/), traversed in shaders/pick_bvh.comp
//! (the pick shader's traversal mode).
//! The scene's device data are the nodes and the leaf-ordered triangles as uniform texel
//! buffers: about 1.5x faster than storage-buffer loads on llvmpipe, and 2^27 texels =
//! 2 GiB per binding, so a 10M-triangle mesh needs no split.
//!
//! Frame pixels go to workgroups in 8x8 tiles. A ray whose traversal ran out of
//! iterations comes back as HIT_RETRY and is cast again by brute force over the
//! leaf-ordered triangles (the pipeline's brute mode), in brute.rs's chunks and
//! submissions, so a pathological ray is slow, never wrong.
//!
//! The nearest and any-hit queries of a frame may instead go through screen-tile bins of
//! the same leaf-ordered triangles (accel::tiles, chosen per view); the rays of a tile over
//! its cap come back as HIT_RETRY from there and are traversed.

use std::sync::Arc;
use std::time::Instant;

use ash::vk;

use super::brute::{self, Window};
use super::tiles::{self, TileMode, TileScene, Tiles};
use super::{texel_write, Accel, Acceleration, Pipelines, SceneStats, TexelView, PICK};
use crate::batch::{Batch, BatchCast, Loaded, Source};
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_NODES, BVH_BINDING_TRIANGLES, BVH_MAX_ITERATIONS, BVH_TILE, HIT_RETRY,
};
use crate::bvh::{build_bvh, BuildConfig, GpuBvh};
use crate::cull::{self, RayCull};
use crate::error::{Error, Result};
use crate::gpu_types::{Hit, Triangle, MODE_FRAME, WORKGROUP_SIZE};
use crate::query::Query;
use crate::vulkan::memory::Buffer;
use crate::vulkan::pipeline::{DescriptorPool, Pipeline};

/// One workgroup (a tile) casts as many rays as the batch layer's workgroup size.
const GROUP: u32 = BVH_TILE * BVH_TILE;
const _: () = assert!(GROUP == WORKGROUP_SIZE);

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
}

/// The scene's BVH on the device.
pub struct Bvh {
    stats: BvhStats,
    tri_count: u32,
    /// The scene box for answering arbitrary rays that miss it on the host (None when
    /// VKPICK_CULL=never or the scene is empty).
    cull: Option<RayCull>,
    // Field order is drop order: the sets and views go before the buffers they name.
    /// Screen-tile bins for frames (None: too many triangles to keep their boxes).
    tiles: Option<Tiles>,
    traversed: Traversed,
    _node_view: TexelView,
    _tri_view: TexelView,
    nodes: Buffer,
    tris: Buffer,
}

impl Bvh {
    /// Casts with the pick pipeline, frames through the tile pipeline's bins.
    pub fn new(pipelines: &Pipelines, batch: &mut Batch, triangles: &[Triangle]) -> Result<Bvh> {
        let start = Instant::now();
        let bvh: GpuBvh = build_bvh(triangles, &BuildConfig::default())?;
        let build_seconds = start.elapsed().as_secs_f64();
        Bvh::upload(pipelines, batch, &bvh, build_seconds)
    }

    /// The scene of a BVH built before (`build_seconds`: what building it took here, 0 for
    /// one built elsewhere and only uploaded).
    pub fn upload(
        pipelines: &Pipelines,
        batch: &mut Batch,
        bvh: &GpuBvh,
        build_seconds: f64,
    ) -> Result<Bvh> {
        let (pipeline, tile_pipeline) = (&pipelines.pick, &pipelines.tiles);
        let tile_mode = TileMode::from_env()?;
        let device = &pipeline.device;
        let texel = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let mut upload = |data: &[[u32; 4]], what| {
            let buffer = Buffer::with_data(device, data, texel, &mut batch.submitter, what)?;
            let view = TexelView::new(device, &buffer, 0, data.len() as u64, what)?;
            Ok::<_, Error>((buffer, view))
        };
        let (nodes, node_view) = upload(&bvh.nodes, "BVH node buffer")?;
        let (tris, tri_view) = upload(&bvh.triangles, "BVH triangle buffer")?;
        let descriptors = DescriptorPool::new(pipeline, 1)?;
        let set = descriptors.sets[0];
        let (nv, tv) = ([node_view.raw], [tri_view.raw]);
        batch.write_descriptors(
            set,
            &PICK.batch,
            &[
                texel_write(set, BVH_BINDING_NODES, &nv),
                texel_write(set, BVH_BINDING_TRIANGLES, &tv),
            ],
        );
        let stats = BvhStats {
            build_seconds,
            nodes: bvh.node_count() as u64,
            triangles: bvh.triangle_count() as u64,
            device_bytes: bvh.bytes(),
            max_stack: bvh.max_stack,
        };
        let tiles = if tile_mode != TileMode::Never && bvh.triangle_count() <= tiles::MAX_TRIANGLES
        {
            let host = TileScene::new(&bvh.triangles, bvh.scene_extent);
            Some(Tiles::new(tile_pipeline, host, tri_view.raw, tile_mode)?)
        } else {
            None
        };
        let scene = BvhDispatch::scene(&bvh.scene_box, bvh.scene_extent, bvh.root_amp);
        Ok(Bvh {
            stats,
            tri_count: bvh.triangle_count() as u32,
            cull: if cull::enabled_from_env()? {
                RayCull::new(&bvh.scene_box, bvh.scene_extent, bvh.root_amp)
            } else {
                None
            },
            tiles,
            traversed: Traversed::new(pipeline, descriptors, scene),
            _node_view: node_view,
            _tri_view: tri_view,
            nodes,
            tris,
        })
    }

    /// Casts the HIT_RETRY rays of a batch (the traversal gave up on them) again by brute
    /// force.
    fn retry(&mut self, cast: BatchCast<'_, '_>) -> Result<()> {
        let windows = [Window {
            base: 0,
            count: self.tri_count,
        }];
        let tri_count = self.tri_count;
        self.traversed
            .retry(cast, |traversed, batch, push, results| {
                if tri_count == 0 {
                    return Ok(());
                }
                brute::cast_chunks(
                    batch,
                    &traversed.pipeline,
                    &windows,
                    &traversed.descriptors.sets,
                    push,
                )?;
                batch.read_hits(results)
            })
    }
}

/// What a traversed scene (a BVH scene or an instanced scene) casts with: the scene fields
/// of its push constants, its iteration cap, its pipeline and descriptor set; and how many
/// rays it cast again by brute force.
pub(super) struct Traversed {
    /// The scene fields of every dispatch's push constants.
    pub scene: BvhDispatch,
    pub max_iterations: u32,
    /// Rays cast again by brute force so far (traversal ran out of iterations).
    pub retried: u64,
    // Field order is drop order: the sets go before the pipeline whose layout they follow.
    pub descriptors: DescriptorPool,
    pub pipeline: Arc<Pipeline>,
}

impl Traversed {
    /// `descriptors`: one set, written with the scene's bindings.
    pub fn new(
        pipeline: &Arc<Pipeline>,
        descriptors: DescriptorPool,
        scene: BvhDispatch,
    ) -> Traversed {
        Traversed {
            scene,
            max_iterations: BVH_MAX_ITERATIONS,
            retried: 0,
            descriptors,
            pipeline: pipeline.clone(),
        }
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.descriptors.sets[0]
    }

    pub fn set_max_iterations(&mut self, n: u32) {
        self.max_iterations = n.clamp(1, BVH_MAX_ITERATIONS);
    }

    /// Casts a batch into `cast.out` through the bins when `bins` is given (prepared for
    /// the batch; see [`Traversed::cast_through_bins`]), else through the traversal alone.
    /// Rays the traversal gives up on are left as HIT_RETRY, for the scene's own retry.
    pub fn cast(&self, bins: Option<&Tiles>, cast: BatchCast<'_, '_>) -> Result<()> {
        if let Some(tiles) = bins {
            return self.cast_through_bins(tiles, cast);
        }
        let BatchCast { batch, loaded, out } = cast;
        let (push, groups) = traversal(&self.scene, self.max_iterations, loaded);
        batch
            .submitter
            .submit_dispatch(&self.pipeline, self.set(), &push, groups)?;
        // (A hits query writes whole records.)
        if matches!(loaded.query, Query::Hits(_)) {
            batch.read_hits(out)
        } else {
            batch.read_hits_map(out, miss_record)
        }
    }

    /// Casts a batch through the bins `tiles` (prepared for it) into `cast.out`, and the
    /// rays of tiles over their cap (HIT_RETRY from there) through the traversal. Rays the
    /// traversal then gives up on are left as HIT_RETRY.
    fn cast_through_bins(&self, tiles: &Tiles, cast: BatchCast<'_, '_>) -> Result<()> {
        tiles.cast(cast.batch, cast.loaded, &self.scene)?;
        cast.batch.read_hits_map(cast.out, miss_record)?;
        recast(&self.scene, cast, |batch, push, results| {
            let push = BvhDispatch {
                max_iterations: self.max_iterations,
                ..push
            };
            let groups = [push.count.div_ceil(GROUP), 1];
            batch
                .submitter
                .submit_dispatch(&self.pipeline, self.set(), &push, groups)?;
            batch.read_hits_map(results, miss_record)
        })?;
        Ok(())
    }

    /// [`recast`]s the HIT_RETRY rays of a batch through `cast_again` (given this
    /// traversal, for its pipeline and set) and counts them in `retried`.
    pub fn retry(
        &mut self,
        cast: BatchCast<'_, '_>,
        cast_again: impl FnOnce(&Traversed, &mut Batch, BvhDispatch, &mut [Hit]) -> Result<()>,
    ) -> Result<()> {
        let this = &*self;
        let retried = recast(&this.scene, cast, |batch, push, results| {
            cast_again(this, batch, push, results)
        })?;
        self.retried += retried as u64;
        Ok(())
    }
}

/// The traversal's push constants and workgroup grid for a loaded batch.
/// (`scene`: the scene fields of the push constants.)
pub(super) fn traversal(
    scene: &BvhDispatch,
    max_iterations: u32,
    loaded: &Loaded<'_>,
) -> (BvhDispatch, [u32; 2]) {
    let n = loaded.count;
    let base = BvhDispatch {
        mode: loaded.mode(),
        count: n,
        max_iterations,
        query: loaded.query.kind(),
        slots: loaded.query.slots(),
        ..*scene
    };
    match loaded.source {
        Source::Pixels(_) | Source::Rays(_) => (base, [n.div_ceil(GROUP), 1]),
        Source::Frame { .. } => {
            // Tiles cover the rows from the batch's first pixel to its last.
            let width = loaded.width;
            let k0 = u64::from(loaded.first_pixel());
            let k1 = k0 + u64::from(n) - 1;
            let (r0, r1) = (k0 / u64::from(width), k1 / u64::from(width));
            let push = BvhDispatch {
                mode: MODE_FRAME,
                first: k0 as u32,
                first_row: r0 as u32,
                tiles_x: width.div_ceil(BVH_TILE),
                ..base
            };
            let tiles = [
                width.div_ceil(BVH_TILE),
                ((r1 - r0 + 1) as u32).div_ceil(BVH_TILE),
            ];
            (push, tiles)
        }
    }
}

/// Loads the rays of a batch whose first slot says HIT_RETRY as a batch of their own,
/// has `cast_again` answer them (the batch holds them; the push constants name their
/// mode, count and query; `cast_again` fills their slots) and puts the answers back in
/// `cast.out`. Returns how many there were.
pub(super) fn recast(
    scene: &BvhDispatch,
    cast: BatchCast<'_, '_>,
    cast_again: impl FnOnce(&mut Batch, BvhDispatch, &mut [Hit]) -> Result<()>,
) -> Result<usize> {
    let BatchCast { batch, loaded, out } = cast;
    let slots = loaded.query.slots() as usize;
    let failed: Vec<usize> = (0..loaded.count as usize)
        .filter(|&i| out[i * slots].prim == HIT_RETRY)
        .collect();
    if failed.is_empty() {
        return Ok(0);
    }
    let mode = batch.load_selected(loaded, &failed)?;
    let push = BvhDispatch {
        mode,
        count: failed.len() as u32,
        query: loaded.query.kind(),
        slots: loaded.query.slots(),
        ..*scene
    };
    let mut results = vec![Hit::MISS; failed.len() * slots];
    cast_again(batch, push, &mut results)?;
    for (&i, h) in failed.iter().zip(results.chunks_exact(slots)) {
        out[i * slots..(i + 1) * slots].copy_from_slice(h);
    }
    Ok(failed.len())
}

/// A traversal or tile miss writes only its prim (bvh.h); the rest of the record is the
/// engine's to fill in.
pub(super) fn miss_record(h: Hit) -> Hit {
    if h.prim == Hit::MISS.prim {
        Hit::MISS
    } else {
        h
    }
}

impl Acceleration for Bvh {
    fn cast_batch(&mut self, mut cast: BatchCast<'_, '_>) -> Result<()> {
        let binned = Tiles::take(self.tiles.as_mut(), cast.batch, cast.loaded)?;
        let bins = self.tiles.as_ref().filter(|_| binned);
        self.traversed.cast(bins, cast.reborrow())?;
        self.retry(cast)
    }

    fn stats(&self, triangles: u64) -> SceneStats {
        SceneStats {
            accel: Accel::Bvh,
            triangles,
            device_bytes: self.stats.device_bytes,
            bvh: Some(self.stats.clone()),
            retried_rays: self.traversed.retried,
            tile_frames: self.tiles.as_ref().map_or(0, |t| t.frames),
            staged: self.nodes.staged() || self.tris.staged(),
            non_coherent: false,
            instances: 0,
            exhaustive_instances: 0,
        }
    }

    fn set_max_iterations(&mut self, n: u32) {
        self.traversed.set_max_iterations(n);
    }

    fn set_tile_mode(&mut self, mode: TileMode) {
        if let Some(t) = self.tiles.as_mut() {
            t.set_mode(mode);
        }
    }

    fn ray_cull(&self) -> Option<RayCull> {
        self.cull
    }
}
