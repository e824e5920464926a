//! The binning of the SAH builder (builder.rs): primitive boxes as eight lanes, so that
//! growing one is a single vectorised minimum; per-axis bins of boxes and counts; the
//! per-thread scratch of two banks; and the binning of a node's primitives, whose bin index
//! the partition shares so that the two always agree.

use super::aabb::Aabb;
use super::builder::MAX_BINS;

/// A box as eight lanes (lo.x, lo.y, lo.z, -, -hi.x, -hi.y, -hi.z, -): growing it is one
/// 8-lane minimum, which the compiler vectorises; binning spends most of the build there.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
pub(super) struct Box8([f32; 8]);

impl Box8 {
    pub(super) const EMPTY: Box8 = Box8([f32::INFINITY; 8]);

    pub(super) fn from_aabb(b: &Aabb, tag: u32) -> Box8 {
        Box8([
            b.lo[0],
            b.lo[1],
            b.lo[2],
            f32::from_bits(tag),
            -b.hi[0],
            -b.hi[1],
            -b.hi[2],
            0.0,
        ])
    }

    pub(super) fn aabb(&self) -> Aabb {
        let v = &self.0;
        Aabb {
            lo: [v[0], v[1], v[2]],
            hi: [-v[4], -v[5], -v[6]],
        }
    }

    #[inline]
    pub(super) fn grow(&mut self, b: &Box8) {
        for k in 0..8 {
            self.0[k] = if b.0[k] < self.0[k] {
                b.0[k]
            } else {
                self.0[k]
            };
        }
    }

    /// Aabb::half_area of this box: hi - lo is -v[k + 4] - v[k], the same rounding.
    #[inline]
    pub(super) fn half_area8(&self) -> f32 {
        let v = &self.0;
        if v[0] > -v[4] || v[1] > -v[5] || v[2] > -v[6] {
            return 0.0;
        }
        let d = [-v[4] - v[0], -v[5] - v[1], -v[6] - v[2]];
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }

    #[inline]
    pub(super) fn centre2(&self, axis: usize) -> f32 {
        self.0[axis] - self.0[axis + 4]
    }

    #[inline]
    pub(super) fn centres(&self) -> [f32; 3] {
        [self.centre2(0), self.centre2(1), self.centre2(2)]
    }

    pub(super) fn id(&self) -> u32 {
        self.0[3].to_bits()
    }
}

/// A primitive: its box, with its id in lane 3.
pub(super) type PrimRef = Box8;

/// Per axis and bin: the box of the primitives whose centre falls there, and their count.
pub(super) struct Bins {
    pub(super) boxes: [[Box8; MAX_BINS]; 3],
    pub(super) counts: [[u32; MAX_BINS]; 3],
}

impl Bins {
    fn new() -> Bins {
        Bins {
            boxes: [[Box8::EMPTY; MAX_BINS]; 3],
            counts: [[0; MAX_BINS]; 3],
        }
    }

    /// Empties the first `bins_n` bins of each axis (the only ones a node uses).
    fn clear(&mut self, bins_n: usize) {
        for k in 0..3 {
            self.boxes[k][..bins_n].fill(Box8::EMPTY);
            self.counts[k][..bins_n].fill(0);
        }
    }

    /// Adds `other`'s first `bins_n` bins to these.
    pub(super) fn merge(&mut self, other: &Bins, bins_n: usize) {
        for k in 0..3 {
            for i in 0..bins_n {
                self.boxes[k][i].grow(&other.boxes[k][i]);
                self.counts[k][i] += other.counts[k][i];
            }
        }
    }
}

/// A thread's reusable binning space: two banks, so that consecutive primitives landing
/// in the same bin do not wait on each other's stores (min and + are exact, so the merged
/// bins equal one bank's).
pub(super) struct Scratch {
    pub(super) a: Bins,
    pub(super) b: Bins,
}

impl Scratch {
    pub(super) fn new() -> Box<Scratch> {
        Box::new(Scratch {
            a: Bins::new(),
            b: Bins::new(),
        })
    }
}

pub(super) fn bin_scale(centres: &Aabb, axis: usize, bins: usize) -> (f32, f32) {
    let extent = centres.hi[axis] - centres.lo[axis];
    let scale = if extent > 0.0 {
        bins as f32 / extent
    } else {
        0.0
    };
    (centres.lo[axis], scale)
}

#[inline]
pub(super) fn bin_index(c: f32, lo: f32, scale: f32, bins: usize) -> usize {
    // Truncation toward zero, clamped: the largest centre lands in the last bin. The
    // partition uses this same function, so binning and partition always agree.
    let f = (c - lo) * scale;
    let last = (bins - 1) as f32;
    (if f < last { f } else { last }) as u32 as usize
}

/// Bins `refs` into `scratch.a` (its first `bins_n` bins per axis; the rest are left as
/// they are).
pub(super) fn bin(refs: &[PrimRef], centres: &Aabb, bins_n: usize, scratch: &mut Scratch) {
    let scales = [
        bin_scale(centres, 0, bins_n),
        bin_scale(centres, 1, bins_n),
        bin_scale(centres, 2, bins_n),
    ];
    #[inline(always)]
    fn one(r: &PrimRef, bins: &mut Bins, scales: &[(f32, f32); 3], bins_n: usize) {
        for (k, &(lo, scale)) in scales.iter().enumerate() {
            let i = bin_index(r.centre2(k), lo, scale, bins_n);
            bins.boxes[k][i].grow(r);
            bins.counts[k][i] += 1;
        }
    }
    scratch.a.clear(bins_n);
    if refs.len() < TWO_BANKS {
        for r in refs {
            one(r, &mut scratch.a, &scales, bins_n);
        }
        return;
    }
    scratch.b.clear(bins_n);
    let mut pairs = refs.chunks_exact(2);
    for p in &mut pairs {
        one(&p[0], &mut scratch.a, &scales, bins_n);
        one(&p[1], &mut scratch.b, &scales, bins_n);
    }
    for r in pairs.remainder() {
        one(r, &mut scratch.a, &scales, bins_n);
    }
    let Scratch { a, b } = scratch;
    a.merge(b, bins_n);
}

/// From this many primitives on, binning alternates between two banks.
const TWO_BANKS: usize = 64;
