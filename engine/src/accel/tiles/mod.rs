//! Screen-tile bins: the BVH scene's second way to cast the pixel rays of a frame
//! (shaders/pick_tiles.comp). Binning on the host puts each triangle into the
//! BVH_TILE x BVH_TILE pixel tiles whose rays it may hit, nearest first; the shader then
//! tests each tile's rays against its list. Every lane of a SIMD batch tests the same
//! triangle in the same order, where the per-ray traversal diverges at every node (Laine
//! and Karras 2011, "High-Performance Software Rasterization on GPUs", for the binning).
//!
//! The bins are conservative, so the answer is brute force's bit for bit:
//! - a triangle's box is grown by twice the BVH's margin for the eye as ray origin
//!   (bvh.h, BVH_MARGIN times its amplification): the triangle test accepts no hit outside
//!   that box, as the traversal's culling relies on;
//! - the box's part in front of the near plane (less 2^-10 of it: the clip is tested on
//!   the float t * depth_scale) is projected through the eye onto the near plane (its
//!   eight corners, or when it reaches behind the clip plane a bound from its depth and
//!   lateral ranges), in double precision;
//! - the projected box is grown by a pixel plus a bound on the rounding of the shader's
//!   ray directions, and every tile holding a pixel centre inside it gets the triangle;
//! - a tile's entries are sorted by a depth key that rounds the grown box's nearest depth
//!   down: no accepted hit of the triangle is nearer, so a ray may leave the list at the
//!   first key beyond its best hit (the shader's test leaves 2^-20 for rounding).
//!
//! Whether a frame is cast through the bins or the traversal is decided per view
//! ([`TileMode`]): `Auto` bins and takes the bins when a pixel's list is short on
//! average (AUTO_MAX_TESTS_PER_PIXEL); tiles over TILE_MAX_ENTRIES come back as HIT_RETRY
//! and are cast through the traversal.

mod binning;

use std::sync::Arc;

use ash::vk;

pub use self::binning::{bin, BinShape, Bins, TileScene};
use super::{texel_write, Shader, TEXEL};
use crate::batch::{Batch, Loaded, Source};
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_TRIANGLES, BVH_TILE, TILE_BINDING_ENTRIES, TILE_BINDING_RANGES,
};
use crate::error::Result;
use crate::gpu_types::{View, MODE_FRAME};
use crate::query::Query;
use crate::vulkan::memory::{Buffer, Location};
use crate::vulkan::pipeline::{DescriptorPool, Pipeline};

/// shaders/pick_tiles.comp: the view, the BVH's leaf-ordered triangles, the batch buffers
/// and the bins.
pub const TILES: Shader = Shader::new(
    "pick_tiles.comp.spv",
    include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick_tiles.comp.spv")),
    &[
        (BVH_BINDING_TRIANGLES, TEXEL),
        (TILE_BINDING_RANGES, vk::DescriptorType::STORAGE_BUFFER),
        (TILE_BINDING_ENTRIES, vk::DescriptorType::STORAGE_BUFFER),
    ],
);

/// Which way a BVH scene casts the pixel rays of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TileMode {
    /// Bins when they look cheaper (the default).
    #[default]
    Auto,
    /// Bins whenever the view allows them (tests).
    Always,
    /// The traversal always.
    Never,
}

impl TileMode {
    /// VKPICK_TILES=auto|always|never (unset: auto); anything else is an error naming it.
    pub fn from_env() -> Result<TileMode> {
        match std::env::var("VKPICK_TILES") {
            Err(_) => Ok(TileMode::Auto),
            Ok(v) => match v.as_str() {
                "" | "auto" => Ok(TileMode::Auto),
                "always" => Ok(TileMode::Always),
                "never" => Ok(TileMode::Never),
                _ => Err(crate::error::Error::InvalidArgument(format!(
                    "VKPICK_TILES is {v:?}; it must be auto, always or never"
                ))),
            },
        }
    }
}

/// Scenes above this many triangles keep no host copy of their boxes and never bin.
pub const MAX_TRIANGLES: usize = 4 << 20;
/// Auto takes the bins when the tiles' lists hold at most this many entries per pixel of
/// the frame on average (each pixel tests its tile's list until its early exit). Measured
/// at 1920x1080 on lavapipe with the binning in every frame (docs/benchmarks.md): the bins
/// won or drew at 4 to 15 (the room; the bunny, the armadillo and the teapot framed far and
/// close, up to 2x framed close) and lost at 20 (builtin:spheres framed far, 0.8x).
pub const AUTO_MAX_TESTS_PER_PIXEL: f64 = 16.0;

/// Whether bins could serve the batch `loaded` in `mode`: a frame's nearest or any-hit
/// query, with the mode not never.
pub fn may_bin(mode: TileMode, loaded: &Loaded<'_>) -> bool {
    mode != TileMode::Never
        && loaded.view.is_some()
        && matches!(loaded.source, Source::Frame { .. })
        && matches!(loaded.query, Query::Nearest | Query::Any)
}

/// A BVH scene's tile pipeline, its descriptor set and the bins of the last view.
pub struct Tiles {
    pub mode: TileMode,
    shape: BinShape,
    host: TileScene,
    /// The view the loaded bins are for, and whether they are used for it.
    loaded: Option<(View, bool)>,
    /// Frames cast through the bins so far.
    pub frames: u64,
    // Drop order: the set before the buffers it names.
    descriptors: DescriptorPool,
    ranges: Option<Buffer>,
    entries: Option<Buffer>,
    tri_view: vk::BufferView,
    pipeline: Arc<Pipeline>,
}

impl Tiles {
    /// `tri_view`: the BVH's triangle texel view (it outlives this: the BVH owns both).
    pub fn new(
        pipeline: &Arc<Pipeline>,
        host: TileScene,
        tri_view: vk::BufferView,
        mode: TileMode,
    ) -> Result<Tiles> {
        Ok(Tiles {
            mode,
            shape: BinShape::TILE,
            host,
            loaded: None,
            frames: 0,
            descriptors: DescriptorPool::new(pipeline, 1)?,
            ranges: None,
            entries: None,
            tri_view,
            pipeline: pipeline.clone(),
        })
    }

    /// Changes the mode; the next view is binned again.
    pub fn set_mode(&mut self, mode: TileMode) {
        self.mode = mode;
        self.loaded = None;
    }

    /// Replaces the triangles binned (the scene moved; their texels, behind `tri_view`,
    /// were rewritten): the next view is binned again.
    pub fn set_scene(&mut self, host: TileScene) {
        self.host = host;
        self.loaded = None;
    }

    /// Whether [`Tiles::prepare`] would take the bins for `view` with the scene's current
    /// triangles (binned and dropped; nothing is uploaded).
    pub fn would_take(&self, view: &View) -> bool {
        match self.mode {
            TileMode::Never => false,
            TileMode::Always => true,
            TileMode::Auto => {
                bin(&self.host, view, self.shape, Some(AUTO_MAX_TESTS_PER_PIXEL)).is_some()
            }
        }
    }

    /// Whether bins could serve the batch `loaded` ([`may_bin`] in this mode).
    pub fn may_take(&self, loaded: &Loaded<'_>) -> bool {
        may_bin(self.mode, loaded)
    }

    /// Whether the batch `loaded` goes through the bins: [`Tiles::may_take`], binned for
    /// its view (once per view) and chosen ([`Tiles::prepare`]).
    pub fn take(tiles: Option<&mut Tiles>, batch: &mut Batch, loaded: &Loaded<'_>) -> Result<bool> {
        match (tiles, loaded.view) {
            (Some(tiles), Some(view)) if tiles.may_take(loaded) => tiles.prepare(batch, view),
            _ => Ok(false),
        }
    }

    /// Whether this batch is cast through the bins: binned (once per view) and chosen.
    pub fn prepare(&mut self, batch: &mut Batch, view: &View) -> Result<bool> {
        if self.mode == TileMode::Never {
            return Ok(false);
        }
        if let Some((v, use_bins)) = &self.loaded {
            if bytemuck::bytes_of(v) == bytemuck::bytes_of(view) {
                return Ok(*use_bins);
            }
        }
        let limit = (self.mode == TileMode::Auto).then_some(AUTO_MAX_TESTS_PER_PIXEL);
        let bins = bin(&self.host, view, self.shape, limit);
        let use_bins = bins.is_some();
        if let Some(bins) = bins {
            self.upload(batch, &bins)?;
            self.frames += 1;
        }
        self.loaded = Some((*view, use_bins));
        Ok(use_bins)
    }

    fn upload(&mut self, batch: &mut Batch, bins: &Bins) -> Result<()> {
        batch.submitter.settle()?;
        let device = &self.pipeline.device;
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut rewrite = false;
        let mut fit = |slot: &mut Option<Buffer>, len: usize, what: &str| -> Result<()> {
            let bytes = (len.max(1) * size_of::<[u32; 2]>()) as u64;
            if slot.as_ref().map_or(true, |b| b.size() < bytes) {
                *slot = Some(Buffer::new(
                    device,
                    bytes + bytes / 2,
                    storage,
                    Location::Upload,
                    what,
                )?);
                rewrite = true;
            }
            Ok(())
        };
        fit(&mut self.ranges, bins.ranges.len(), "tile range buffer")?;
        fit(&mut self.entries, bins.entries.len(), "tile entry buffer")?;
        let (ranges, entries) = (
            self.ranges.as_mut().unwrap(),
            self.entries.as_mut().unwrap(),
        );
        ranges.write(0, &bins.ranges)?;
        if !bins.entries.is_empty() {
            entries.write(0, &bins.entries)?;
        }
        if rewrite {
            let set = self.descriptors.sets[0];
            let info = |b: &Buffer| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(b.raw)
                    .offset(0)
                    .range(b.size())]
            };
            let (ri, ei, tv) = (info(ranges), info(entries), [self.tri_view]);
            let storage_write = |binding, info| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(info)
            };
            batch.write_descriptors(
                set,
                &TILES.batch,
                &[
                    texel_write(set, BVH_BINDING_TRIANGLES, &tv),
                    storage_write(TILE_BINDING_RANGES, &ri),
                    storage_write(TILE_BINDING_ENTRIES, &ei),
                ],
            );
        }
        Ok(())
    }

    /// Casts the frame batch `loaded` (bins prepared for its view) into the hit buffer.
    pub fn cast(&self, batch: &mut Batch, loaded: &Loaded<'_>, scene: &BvhDispatch) -> Result<()> {
        let width = loaded.width;
        let k0 = u64::from(loaded.first_pixel());
        let k1 = k0 + u64::from(loaded.count) - 1;
        // The grid starts at a tile row, so each workgroup is one tile of the bins.
        let r0 = (k0 / u64::from(width)) as u32 / BVH_TILE * BVH_TILE;
        let r1 = (k1 / u64::from(width)) as u32;
        let push = BvhDispatch {
            mode: MODE_FRAME,
            count: loaded.count,
            first: k0 as u32,
            first_row: r0,
            tiles_x: width.div_ceil(1 << self.shape.shift_x),
            bin_shift_x: self.shape.shift_x,
            bin_shift_y: self.shape.shift_y,
            query: loaded.query.kind(),
            slots: 1,
            ..*scene
        };
        let groups = [width.div_ceil(BVH_TILE), (r1 - r0 + 1).div_ceil(BVH_TILE)];
        let set = self.descriptors.sets[0];
        batch
            .submitter
            .submit_dispatch(&self.pipeline, set, &push, groups)
    }
}
