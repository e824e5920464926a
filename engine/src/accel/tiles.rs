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

use std::sync::Arc;

use ash::vk;
use rayon::prelude::*;

use super::{texel_write, Shader, BATCH};
use crate::batch::{Batch, Loaded, Source};
use crate::bvh::amplification;
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_TRIANGLES, BVH_MARGIN, BVH_TILE, TILE_BINDING_ENTRIES,
    TILE_BINDING_RANGES, TILE_MAX_ENTRIES, TILE_OVERFLOW,
};
use crate::error::Result;
use crate::gpu_types::{Triangle, View, MODE_FRAME};
use crate::query::Query;
use crate::vulkan::memory::{Buffer, Location};
use crate::vulkan::pipeline::{DescriptorPool, Pipeline};

/// shaders/pick_tiles.comp: the view, the BVH's leaf-ordered triangles, the batch buffers
/// and the bins.
pub const TILES: Shader = Shader {
    name: "pick_tiles.comp.spv",
    spirv: include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick_tiles.comp.spv")),
    batch: BATCH,
    data: &[
        (
            BVH_BINDING_TRIANGLES,
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        ),
        (TILE_BINDING_RANGES, vk::DescriptorType::STORAGE_BUFFER),
        (TILE_BINDING_ENTRIES, vk::DescriptorType::STORAGE_BUFFER),
    ],
    push_bytes: size_of::<BvhDispatch>() as u32,
};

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

/// The pixels of one bin: 2^shift_x x 2^shift_y (pick_tiles.comp reads them from the push
/// constants). The engine bins whole 8x8 tiles: bins of 4x2 pixels, one per subgroup of 8
/// lanes on llvmpipe, gave shorter lists but more binning, and frames measured up to 13%
/// slower (docs/benchmarks.md, "Screen-tile bins").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BinShape {
    pub shift_x: u32,
    pub shift_y: u32,
}

impl BinShape {
    /// The workgroup's tile, BVH_TILE x BVH_TILE.
    pub const TILE: BinShape = BinShape {
        shift_x: BVH_TILE.trailing_zeros(),
        shift_y: BVH_TILE.trailing_zeros(),
    };

    fn size(self) -> [u32; 2] {
        [1 << self.shift_x, 1 << self.shift_y]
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
/// More entries than this in all are never binned (the traversal casts the frame).
const MAX_ENTRIES: u64 = 1 << 25;
/// Under a limit, scenes of at least SAMPLE_MIN triangles are first sampled, one triangle
/// in SAMPLE.
const SAMPLE: usize = 16;
const SAMPLE_MIN: usize = 16 * 1024;

/// One triangle's data for binning, in the BVH's leaf order: its box and amplification.
#[derive(Debug, Clone, Copy)]
pub struct TriBox {
    pub lo: [f32; 3],
    pub hi: [f32; 3],
    pub amp: f32,
}

/// The host side of binning: the boxes of the BVH's leaf-ordered triangles.
pub struct TileScene {
    pub boxes: Vec<TriBox>,
    /// The BVH's scene extent (max |coordinate|).
    pub extent: f32,
}

impl TileScene {
    /// `leaf_triangles`: the BVH's triangle texels (3 per triangle, leaf order).
    pub fn new(leaf_triangles: &[[u32; 4]], extent: f32) -> TileScene {
        let boxes = leaf_triangles
            .par_chunks_exact(3)
            .map(|t| {
                let v = |k: usize| [0, 1, 2].map(|c| f32::from_bits(t[k][c]));
                let (a, b, c) = (v(0), v(1), v(2));
                let tri = Triangle {
                    v0: [a[0], a[1], a[2], 1.0],
                    v1: [b[0], b[1], b[2], 0.0],
                    v2: [c[0], c[1], c[2], 0.0],
                };
                TriBox {
                    lo: [0, 1, 2].map(|i| a[i].min(b[i]).min(c[i])),
                    hi: [0, 1, 2].map(|i| a[i].max(b[i]).max(c[i])),
                    amp: amplification(&tri),
                }
            })
            .collect();
        TileScene { boxes, extent }
    }
}

/// A frame's bins: per bin (row-major, `tiles_x` a row) the first entry and the count
/// (TILE_OVERFLOW for a bin over TILE_MAX_ENTRIES, whose entries are not kept); entries
/// are (leaf-order triangle, depth key bits), sorted by key within a bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    pub tiles_x: u32,
    pub tiles_y: u32,
    pub ranges: Vec<[u32; 2]>,
    pub entries: Vec<[u32; 2]>,
    /// Entries per pixel of the frame (overflowing tiles count TILE_MAX_ENTRIES).
    pub tests_per_pixel: f64,
}

/// The largest f32 not above `x`.
fn f32_at_most(x: f64) -> f32 {
    let k = x as f32;
    if f64::from(k) <= x {
        return k;
    }
    if k == 0.0 {
        return -f32::from_bits(1);
    }
    let bits = k.to_bits();
    f32::from_bits(if k > 0.0 { bits - 1 } else { bits + 1 })
}

type Vec3 = [f64; 3];

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn xyz(v: [f32; 4]) -> Vec3 {
    [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]
}

/// What binning needs of a view, or None when the view is not one the bins can serve
/// (near plane not positive, an empty frustum, a non-finite value): the traversal casts
/// it.
struct Projection {
    eye: Vec3,
    axes: [Vec3; 3], // x, y, and -z (depth)
    n: f64,
    clip_near: f64,
    clip_far: f64,
    /// Pixel-centre coordinate = scale * (near-plane coordinate) + offset, per axis.
    scale: [f64; 2],
    offset: [f64; 2],
    /// Pixels each projected box is grown by.
    margin: [f64; 2],
    size: [u32; 2],
}

impl Projection {
    fn new(view: &View) -> Option<Projection> {
        let [l, r, b, t] = view.frustum.map(f64::from);
        let (n, f) = (f64::from(view.depth[0]), f64::from(view.depth[1]));
        let (w, h) = (f64::from(view.size[0]), f64::from(view.size[1]));
        let finite = [l, r, b, t, n, f].iter().all(|v| v.is_finite())
            && [view.eye, view.x, view.y, view.z]
                .iter()
                .all(|v| v[..3].iter().all(|c| c.is_finite()));
        if !finite || n <= 0.0 || f < n || r == l || t == b {
            return None;
        }
        // xp + 0.5 = (xn - l) / (r - l) * w;  yp + 0.5 = (t - yn) / (t - b) * h.
        let scale = [w / (r - l), -h / (t - b)];
        let offset = [-l * scale[0] - 0.5, t * h / (t - b) - 0.5];
        // The shader's direction is xn x + yn y - n z in float, normalized; its projection
        // back to the near plane is off by a few ulps of |d|^2 / n (and the view axes are
        // orthonormal to float precision): 2^-18 |d|^2 / n bounds both, far above them.
        let d2 = l.abs().max(r.abs()).powi(2) + b.abs().max(t.abs()).powi(2) + n * n;
        let slack = 3.814697265625e-6 * d2 / n; // 2^-18
        let margin = [1.0 + slack * scale[0].abs(), 1.0 + slack * scale[1].abs()];
        let z = xyz(view.z);
        Some(Projection {
            eye: xyz(view.eye),
            axes: [xyz(view.x), xyz(view.y), [-z[0], -z[1], -z[2]]],
            n,
            clip_near: n * (1.0 - 1.0 / 1024.0),
            clip_far: f * (1.0 + 1.0 / 1024.0),
            scale,
            offset,
            margin,
            size: [view.size[0], view.size[1]],
        })
    }

    /// The bins (x0, y0, x1, y1 inclusive) a triangle may be hit in, and its depth key;
    /// None when no ray of the frame can accept it.
    fn place(&self, tri: &TriBox, grow: f64, shape: BinShape) -> Option<([u32; 4], f32)> {
        let g = grow * f64::from(tri.amp);
        let lo: Vec3 = [0, 1, 2].map(|i| f64::from(tri.lo[i]) - g - self.eye[i]);
        let hi: Vec3 = [0, 1, 2].map(|i| f64::from(tri.hi[i]) + g - self.eye[i]);
        // Ranges of the eye-relative coordinates over the box (each is linear).
        let range = |a: Vec3| {
            let mut r = (0.0, 0.0);
            for i in 0..3 {
                let (p, q) = (lo[i] * a[i], hi[i] * a[i]);
                r.0 += p.min(q);
                r.1 += p.max(q);
            }
            r
        };
        let (dmin, dmax) = range(self.axes[2]);
        if dmin.is_nan() || dmax.is_nan() {
            // An overflow (inf - inf): every tile, first in each list.
            let last = [
                (self.size[0] - 1) >> shape.shift_x,
                (self.size[1] - 1) >> shape.shift_y,
            ];
            return Some(([0, 0, last[0], last[1]], f32::NEG_INFINITY));
        }
        if dmax < self.clip_near || dmin > self.clip_far {
            return None; // wholly before the near plane or past the far plane
        }
        let mut u = [(f64::INFINITY, f64::NEG_INFINITY); 2];
        if dmin >= self.clip_near {
            // In front of the eye: the projection of the box is the hull of its corners'.
            for c in 0..8 {
                let p = [0, 1, 2].map(|i| if c >> i & 1 == 0 { lo[i] } else { hi[i] });
                let z = dot(p, self.axes[2]);
                for (k, uk) in u.iter_mut().enumerate() {
                    let v = dot(p, self.axes[k]) / z;
                    uk.0 = uk.0.min(v);
                    uk.1 = uk.1.max(v);
                }
            }
        } else {
            // The part past the clip plane: lateral range over depth in [clip, dmax].
            let (c, d) = (self.clip_near, dmax.min(self.clip_far));
            for (k, uk) in u.iter_mut().enumerate() {
                let (a, b) = range(self.axes[k]);
                *uk = ((a / c).min(a / d), (b / c).max(b / d));
            }
        }
        let mut rect = [0u32; 4];
        for k in 0..2 {
            let (p, q) = (
                (self.scale[k] * self.n * u[k].0 + self.offset[k]),
                (self.scale[k] * self.n * u[k].1 + self.offset[k]),
            );
            let lo_px = (p.min(q) - self.margin[k]).ceil();
            let hi_px = (p.max(q) + self.margin[k]).floor();
            let last = f64::from(self.size[k] - 1);
            // NaN (an overflow to inf - inf) takes the whole frame.
            let lo_px = if lo_px.is_nan() { 0.0 } else { lo_px.max(0.0) };
            let hi_px = if hi_px.is_nan() {
                last
            } else {
                hi_px.min(last)
            };
            if lo_px > hi_px {
                return None;
            }
            let shift = [shape.shift_x, shape.shift_y][k];
            rect[k] = lo_px as u32 >> shift;
            rect[k + 2] = hi_px as u32 >> shift;
        }
        Some((rect, f32_at_most(dmin)))
    }
}

/// Bins `scene` for `view`; None when the view cannot be binned or the bins would exceed
/// MAX_ENTRIES. `limit_tests`: give up (None) once the entries per pixel exceed it.
pub fn bin(
    scene: &TileScene,
    view: &View,
    shape: BinShape,
    limit_tests: Option<f64>,
) -> Option<Bins> {
    let proj = Projection::new(view)?;
    let origin = proj.eye.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    // Twice the traversal's margin for a ray from the eye (pick_bvh.comp's delta).
    let grow = 2.0 * f64::from(BVH_MARGIN) * f64::from(scene.extent).max(origin).max(7.888609e-31);
    let [bw, bh] = shape.size();
    let pixels = f64::from(proj.size[0]) * f64::from(proj.size[1]);
    let tile_pixels = f64::from(bw * bh);
    let area = |r: &[u32; 4]| u64::from(r[2] - r[0] + 1) * u64::from(r[3] - r[1] + 1);
    // Under a limit, every SAMPLE-th triangle first: a frame whose lists are too long by the
    // estimate is given up for the price of a sixteenth of the binning.
    if let Some(limit) = limit_tests {
        if scene.boxes.len() >= SAMPLE_MIN {
            let sampled: u64 = scene
                .boxes
                .par_iter()
                .step_by(SAMPLE)
                .filter_map(|t| proj.place(t, grow, shape).map(|p| area(&p.0)))
                .sum();
            if (sampled * SAMPLE as u64) as f64 * tile_pixels / pixels > limit {
                return None;
            }
        }
    }
    let placed: Vec<Option<([u32; 4], f32)>> = scene
        .boxes
        .par_iter()
        .map(|t| proj.place(t, grow, shape))
        .collect();
    let tiles_x = proj.size[0].div_ceil(bw);
    let tiles_y = proj.size[1].div_ceil(bh);
    let tiles = tiles_x as usize * tiles_y as usize;
    // Entries past which the limit (or MAX_ENTRIES) is exceeded (over-full bins counted
    // whole: they are rare, and this only decides which way is faster).
    let give_up = limit_tests.map_or(MAX_ENTRIES, |limit| {
        MAX_ENTRIES.min((limit * pixels / tile_pixels) as u64)
    });
    let total: u64 = placed.par_iter().flatten().map(|p| area(&p.0)).sum();
    if total > give_up {
        return None;
    }
    // Counting, filling and sorting go by bands of bin rows, in parallel: a band touches
    // only its own counts and its own run of entries.
    let band_rows = tiles_y
        .div_ceil(4 * rayon::current_num_threads().max(1) as u32)
        .max(1);
    let band_tiles = (band_rows * tiles_x) as usize;
    let rows_of = |band: usize| {
        let y0 = band as u32 * band_rows;
        (y0, (y0 + band_rows).min(tiles_y) - 1)
    };
    let mut counts = vec![0u32; tiles];
    counts
        .par_chunks_mut(band_tiles)
        .enumerate()
        .for_each(|(band, chunk)| {
            let (y0, y1) = rows_of(band);
            for r in placed.iter().flatten().map(|p| p.0) {
                for ty in r[1].max(y0)..=r[3].min(y1) {
                    let row = &mut chunk[((ty - y0) * tiles_x) as usize..];
                    for c in &mut row[r[0] as usize..=r[2] as usize] {
                        *c = c.saturating_add(1);
                    }
                }
            }
        });
    let kept = |c: u32| c <= TILE_MAX_ENTRIES;
    let tests: f64 = counts
        .iter()
        .map(|&c| f64::from(c.min(TILE_MAX_ENTRIES)) * tile_pixels)
        .sum::<f64>()
        / pixels;
    if limit_tests.is_some_and(|limit| tests > limit) {
        return None;
    }
    let mut ranges = Vec::with_capacity(tiles);
    // starts[t]: the first entry of bin t or of the next kept bin; one more at the end.
    let mut starts = Vec::with_capacity(tiles + 1);
    let mut first = 0u32;
    for &c in &counts {
        starts.push(first);
        if kept(c) {
            ranges.push([first, c]);
            first += c;
        } else {
            ranges.push([0, TILE_OVERFLOW]);
        }
    }
    starts.push(first);
    let mut entries = vec![[0u32; 2]; first as usize];
    let mut bands = Vec::new();
    let mut rest: &mut [[u32; 2]] = &mut entries;
    for band in 0..tiles.div_ceil(band_tiles) {
        let (t0, t1) = (band * band_tiles, ((band + 1) * band_tiles).min(tiles));
        let len = (starts[t1] - starts[t0]) as usize;
        let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
        bands.push((band, t0, mine));
        rest = tail;
    }
    bands.into_par_iter().for_each(|(band, t0, mine)| {
        let (y0, y1) = rows_of(band);
        let base = starts[t0];
        let mut fill: Vec<u32> = (t0..t0 + band_tiles.min(tiles - t0))
            .map(|t| starts[t] - base)
            .collect();
        for (j, p) in placed.iter().enumerate() {
            let Some((r, key)) = p else { continue };
            for ty in r[1].max(y0)..=r[3].min(y1) {
                for tx in r[0]..=r[2] {
                    let tile = (ty * tiles_x + tx) as usize;
                    if kept(counts[tile]) {
                        let at = &mut fill[tile - t0];
                        mine[*at as usize] = [j as u32, key.to_bits()];
                        *at += 1;
                    }
                }
            }
        }
        // Each bin's list nearest first (key, then triangle: a fixed order).
        for t in t0..t0 + band_tiles.min(tiles - t0) {
            let list = &mut mine[(starts[t] - base) as usize..(starts[t + 1] - base) as usize];
            list.sort_unstable_by(|a, b| {
                f32::from_bits(a[1])
                    .total_cmp(&f32::from_bits(b[1]))
                    .then(a[0].cmp(&b[0]))
            });
        }
    });
    Some(Bins {
        tiles_x,
        tiles_y,
        ranges,
        entries,
        tests_per_pixel: tests,
    })
}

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

    /// Whether [`Tiles::prepare`] would take the bins for `view` with the triangles binned
    /// now (binned and dropped; nothing is uploaded).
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

#[cfg(test)]
mod tests {
    use super::*;

    const TILE8: BinShape = BinShape::TILE;

    fn view(w: u32, h: u32) -> View {
        View {
            eye: [0.0, 0.0, 5.0, 0.0],
            x: [1.0, 0.0, 0.0, 0.0],
            y: [0.0, 1.0, 0.0, 0.0],
            z: [0.0, 0.0, 1.0, 0.0],
            frustum: [-1.0, 1.0, -0.75, 0.75],
            depth: [1.0, 100.0, 0.0, 0.0],
            size: [w, h, 0, 0],
        }
    }

    fn scene(tris: &[[[f32; 3]; 3]]) -> TileScene {
        let texels: Vec<[u32; 4]> = tris
            .iter()
            .enumerate()
            .flat_map(|(i, t)| {
                t.iter().enumerate().map(move |(k, v)| {
                    let w = if k == 0 { i as u32 } else { 0 };
                    [v[0].to_bits(), v[1].to_bits(), v[2].to_bits(), w]
                })
            })
            .collect();
        TileScene::new(&texels, 10.0)
    }

    /// The bins whose list is one entry long, in order.
    fn holding_one(bins: &Bins) -> Vec<usize> {
        (0..bins.ranges.len())
            .filter(|&t| bins.ranges[t][1] == 1)
            .collect()
    }

    #[test]
    fn a_small_triangle_lands_in_the_tiles_around_its_projection() {
        // The view maps x in [-1, 1] at depth 1 (z = 4) to 64 pixels: 32 px per unit.
        let s = scene(&[[[0.0, 0.0, 4.0], [0.1, 0.0, 4.0], [0.0, 0.1, 4.0]]]);
        let bins = bin(&s, &view(64, 48), TILE8, None).unwrap();
        assert_eq!((bins.tiles_x, bins.tiles_y), (8, 6));
        // x from 0 to 0.1 is pixel centres 31.5 .. 34.7, grown by a pixel: columns 31 .. 35,
        // tiles 3 and 4; y from 0.1 to 0 is rows 20.3 .. 23.5 -> 20 .. 24: tile rows 2, 3.
        let holding = holding_one(&bins);
        assert_eq!(holding, vec![2 * 8 + 3, 2 * 8 + 4, 3 * 8 + 3, 3 * 8 + 4]);
        assert!(bins
            .entries
            .iter()
            .all(|e| e[0] == 0 && f32::from_bits(e[1]) <= 1.0));
    }

    #[test]
    fn bins_of_four_by_two_pixels() {
        let shape = BinShape {
            shift_x: 2,
            shift_y: 1,
        };
        assert_eq!(BinShape::TILE.size(), [8, 8]);
        // Columns 31 .. 35 and rows 20 .. 24 (as above): bins x 7 .. 8, y 10 .. 12.
        let s = scene(&[[[0.0, 0.0, 4.0], [0.1, 0.0, 4.0], [0.0, 0.1, 4.0]]]);
        let bins = bin(&s, &view(64, 48), shape, None).unwrap();
        assert_eq!((bins.tiles_x, bins.tiles_y), (16, 24));
        let holding = holding_one(&bins);
        let expected: Vec<usize> = (10..=12)
            .flat_map(|y| (7..=8).map(move |x| y * 16 + x))
            .collect();
        assert_eq!(holding, expected);
        assert_eq!(bins.tests_per_pixel, 6.0 * 8.0 / (64.0 * 48.0));
    }

    #[test]
    fn triangles_behind_the_near_plane_or_beyond_the_far_plane_are_left_out() {
        let s = scene(&[
            [[0.0, 0.0, 6.0], [0.1, 0.0, 6.0], [0.0, 0.1, 6.0]], // behind the eye
            [[0.0, 0.0, 4.5], [0.1, 0.0, 4.5], [0.0, 0.1, 4.5]], // before the near plane
            [[0.0, 0.0, -200.0], [0.1, 0.0, -200.0], [0.0, 0.1, -200.0]], // past the far plane
        ]);
        let bins = bin(&s, &view(64, 48), TILE8, None).unwrap();
        assert!(bins.entries.is_empty());
    }

    #[test]
    fn a_triangle_through_the_eye_plane_is_binned_from_its_part_in_front() {
        // From behind the eye to far in front: x in [0, 0.5] and |y| <= 0.5 at every depth,
        // so past the near plane (depth 1) it projects inside x in [0, 0.5 / 0.999]
        // (columns 31 .. 48, tiles 3 .. 6) and |y| <= 0.5005 (rows 7 .. 40, tiles 0 .. 5).
        let s = scene(&[[[0.0, -0.5, 10.0], [0.5, -0.5, -10.0], [0.0, 0.5, -10.0]]]);
        let bins = bin(&s, &view(64, 48), TILE8, None).unwrap();
        let has = |tx: u32, ty: u32| bins.ranges[(ty * bins.tiles_x + tx) as usize][1] == 1;
        assert!(has(3, 3) && has(6, 0) && has(6, 5));
        assert!(
            !has(2, 3) && !has(7, 3),
            "outside the part in front of the eye"
        );
        assert!(bins.entries.iter().all(|e| f32::from_bits(e[1]) < 0.0));
    }

    #[test]
    fn lists_are_sorted_nearest_first() {
        let s = scene(&[
            [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
            [[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [0.0, 1.0, 2.0]],
            [[-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [0.0, 1.0, 1.0]],
        ]);
        let bins = bin(&s, &view(64, 48), TILE8, None).unwrap();
        let centre = bins.ranges[(3 * bins.tiles_x + 4) as usize];
        let list: Vec<u32> = bins.entries[centre[0] as usize..][..centre[1] as usize]
            .iter()
            .map(|e| e[0])
            .collect();
        assert_eq!(list, vec![1, 2, 0]);
    }

    #[test]
    fn an_auto_limit_gives_up_and_a_view_the_bins_cannot_serve_is_refused() {
        let s = scene(&[[[-9.0, -9.0, 0.0], [9.0, -9.0, 0.0], [0.0, 9.0, 0.0]]]);
        assert!(bin(&s, &view(64, 48), TILE8, Some(0.5)).is_none());
        assert!(bin(&s, &view(64, 48), TILE8, Some(2.0)).is_some());
        let mut v = view(64, 48);
        v.depth[0] = 0.0;
        assert!(bin(&s, &v, TILE8, None).is_none());
    }

    #[test]
    fn f32_at_most_rounds_down() {
        for x in [1.0 / 3.0, -1.0 / 3.0, 0.0, 1e-50, -1e-50, 1e30] {
            let k = f32_at_most(x);
            assert!(f64::from(k) <= x, "{x}");
            assert!(f64::from(k) > x - x.abs() * 1e-6 - 1e-44, "{x}");
        }
    }
}
