//! Binning on the host (accel::tiles says what the bins are and why they are exact):
//! each triangle's grown box projected through the eye onto the frame's bins, the bins
//! counted, laid out and filled nearest first, in bands of bin rows in parallel.

use rayon::prelude::*;

use crate::bvh::amplification;
use crate::bvh::gpu::{BVH_MARGIN, BVH_TILE, TILE_MAX_ENTRIES, TILE_OVERFLOW};
use crate::gpu_types::{Triangle, View};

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

    pub(super) fn size(self) -> [u32; 2] {
        [1 << self.shift_x, 1 << self.shift_y]
    }
}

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
    fn place(&self, tri: &TriBox, grow: f64, shape: BinShape) -> Option<Placed> {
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
    // Twice the traversal's margin for a ray from the eye (slab_margin in
    // shaders/shared/traverse.glsl).
    let grow = 2.0 * f64::from(BVH_MARGIN) * f64::from(scene.extent).max(origin).max(7.888609e-31);
    let [bw, bh] = shape.size();
    let pixels = f64::from(proj.size[0]) * f64::from(proj.size[1]);
    let tile_pixels = f64::from(bw * bh);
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
    let placed: Vec<Option<Placed>> = scene
        .boxes
        .par_iter()
        .map(|t| proj.place(t, grow, shape))
        .collect();
    // Entries past which the limit (or MAX_ENTRIES) is exceeded (over-full bins counted
    // whole: they are rare, and this only decides which way is faster).
    let give_up = limit_tests.map_or(MAX_ENTRIES, |limit| {
        MAX_ENTRIES.min((limit * pixels / tile_pixels) as u64)
    });
    let total: u64 = placed.par_iter().flatten().map(|p| area(&p.0)).sum();
    if total > give_up {
        return None;
    }
    let grid = Grid::new(proj.size[0].div_ceil(bw), proj.size[1].div_ceil(bh));
    let counts = grid.count(&placed);
    let tests: f64 = counts
        .iter()
        .map(|&c| f64::from(c.min(TILE_MAX_ENTRIES)) * tile_pixels)
        .sum::<f64>()
        / pixels;
    if limit_tests.is_some_and(|limit| tests > limit) {
        return None;
    }
    let (ranges, starts) = lay_out(&counts);
    let entries = grid.fill(&placed, &counts, &starts);
    Some(Bins {
        tiles_x: grid.tiles_x,
        tiles_y: grid.tiles_y,
        ranges,
        entries,
        tests_per_pixel: tests,
    })
}

/// The bins (x0, y0, x1, y1 inclusive) a triangle may be hit in, and its depth key.
type Placed = ([u32; 4], f32);

/// How many bins a placed triangle covers.
fn area(r: &[u32; 4]) -> u64 {
    u64::from(r[2] - r[0] + 1) * u64::from(r[3] - r[1] + 1)
}

/// Whether a bin of `count` entries keeps them (it is TILE_OVERFLOW otherwise).
fn kept(count: u32) -> bool {
    count <= TILE_MAX_ENTRIES
}

/// Per bin, its range (first entry and count, or TILE_OVERFLOW), and where its entries
/// start: starts[t] is the first entry of bin t or of the next kept bin, with one more at
/// the end.
fn lay_out(counts: &[u32]) -> (Vec<[u32; 2]>, Vec<u32>) {
    let mut ranges = Vec::with_capacity(counts.len());
    let mut starts = Vec::with_capacity(counts.len() + 1);
    let mut first = 0u32;
    for &c in counts {
        starts.push(first);
        if kept(c) {
            ranges.push([first, c]);
            first += c;
        } else {
            ranges.push([0, TILE_OVERFLOW]);
        }
    }
    starts.push(first);
    (ranges, starts)
}

/// A frame's bins, row-major, cut into bands of bin rows. Counting, filling and sorting go
/// by bands, in parallel: a band touches only its own counts and its own run of entries.
struct Grid {
    tiles_x: u32,
    tiles_y: u32,
    tiles: usize,
    band_rows: u32,
    band_tiles: usize,
}

impl Grid {
    fn new(tiles_x: u32, tiles_y: u32) -> Grid {
        let band_rows = tiles_y
            .div_ceil(4 * rayon::current_num_threads().max(1) as u32)
            .max(1);
        Grid {
            tiles_x,
            tiles_y,
            tiles: tiles_x as usize * tiles_y as usize,
            band_rows,
            band_tiles: (band_rows * tiles_x) as usize,
        }
    }

    /// The first and the last bin row of `band`.
    fn rows_of(&self, band: usize) -> (u32, u32) {
        let y0 = band as u32 * self.band_rows;
        (y0, (y0 + self.band_rows).min(self.tiles_y) - 1)
    }

    /// The bins of band `band`: from its first bin, as many as it has.
    fn band(&self, band: usize) -> std::ops::Range<usize> {
        let t0 = band * self.band_tiles;
        t0..t0 + self.band_tiles.min(self.tiles - t0)
    }

    /// Each bin's number of entries (saturating).
    fn count(&self, placed: &[Option<Placed>]) -> Vec<u32> {
        let mut counts = vec![0u32; self.tiles];
        counts
            .par_chunks_mut(self.band_tiles)
            .enumerate()
            .for_each(|(band, chunk)| {
                let (y0, y1) = self.rows_of(band);
                for r in placed.iter().flatten().map(|p| p.0) {
                    for ty in r[1].max(y0)..=r[3].min(y1) {
                        let row = &mut chunk[((ty - y0) * self.tiles_x) as usize..];
                        for c in &mut row[r[0] as usize..=r[2] as usize] {
                            *c = c.saturating_add(1);
                        }
                    }
                }
            });
        counts
    }

    /// The entries of the kept bins, where lay_out's `starts` put them: (leaf-order
    /// triangle, depth key bits), each bin's list nearest first (key, then triangle: a
    /// fixed order).
    fn fill(&self, placed: &[Option<Placed>], counts: &[u32], starts: &[u32]) -> Vec<[u32; 2]> {
        let mut entries = vec![[0u32; 2]; starts[self.tiles] as usize];
        let mut bands = Vec::new();
        let mut rest: &mut [[u32; 2]] = &mut entries;
        for band in 0..self.tiles.div_ceil(self.band_tiles) {
            let bins = self.band(band);
            let len = (starts[bins.end] - starts[bins.start]) as usize;
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
            bands.push((band, bins, mine));
            rest = tail;
        }
        bands.into_par_iter().for_each(|(band, bins, mine)| {
            let (y0, y1) = self.rows_of(band);
            let (t0, base) = (bins.start, starts[bins.start]);
            let mut fill: Vec<u32> = bins.clone().map(|t| starts[t] - base).collect();
            for (j, p) in placed.iter().enumerate() {
                let Some((r, key)) = p else { continue };
                for ty in r[1].max(y0)..=r[3].min(y1) {
                    for tx in r[0]..=r[2] {
                        let tile = (ty * self.tiles_x + tx) as usize;
                        if kept(counts[tile]) {
                            let at = &mut fill[tile - t0];
                            mine[*at as usize] = [j as u32, key.to_bits()];
                            *at += 1;
                        }
                    }
                }
            }
            for t in bins {
                let list = &mut mine[(starts[t] - base) as usize..(starts[t + 1] - base) as usize];
                list.sort_unstable_by(|a, b| {
                    f32::from_bits(a[1])
                        .total_cmp(&f32::from_bits(b[1]))
                        .then(a[0].cmp(&b[0]))
                });
            }
        });
        entries
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TILE8: BinShape = BinShape::TILE;

    fn view(w: u32, h: u32) -> View {
        crate::test_view::axis_view([0.0, 0.0, 5.0], [-1.0, 1.0, -0.75, 0.75], w, h)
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
