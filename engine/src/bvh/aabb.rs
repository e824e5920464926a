//! Axis-aligned boxes: what the builder sees of a primitive.

// Plain compare-and-select (one minss/maxss): f32::min's NaN handling costs several
// instructions, and coordinates are never NaN (the host rejects such meshes).
#[inline]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline]
fn fmax(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// A box `lo ..= hi`; the empty box has lo = +inf, hi = -inf, so growing it by any box
/// gives that box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub lo: [f32; 3],
    pub hi: [f32; 3],
}

impl Default for Aabb {
    fn default() -> Aabb {
        Aabb::EMPTY
    }
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        lo: [f32::INFINITY; 3],
        hi: [f32::NEG_INFINITY; 3],
    };

    /// The smallest box holding the points (exact: min and max do not round).
    pub fn of_points(points: &[[f32; 3]]) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.grow_point(p);
        }
        b
    }

    #[inline]
    #[allow(clippy::needless_range_loop)] // k indexes three arrays in step
    pub fn grow_point(&mut self, p: &[f32; 3]) {
        for k in 0..3 {
            self.lo[k] = fmin(self.lo[k], p[k]);
            self.hi[k] = fmax(self.hi[k], p[k]);
        }
    }

    #[inline]
    pub fn grow(&mut self, b: &Aabb) {
        for k in 0..3 {
            self.lo[k] = fmin(self.lo[k], b.lo[k]);
            self.hi[k] = fmax(self.hi[k], b.hi[k]);
        }
    }

    pub fn is_empty(&self) -> bool {
        (0..3).any(|k| self.lo[k] > self.hi[k])
    }

    /// Half the surface area (what the SAH compares); 0 for an empty box.
    #[inline]
    pub fn half_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ];
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }

    pub fn contains(&self, b: &Aabb) -> bool {
        b.is_empty() || (0..3).all(|k| self.lo[k] <= b.lo[k] && b.hi[k] <= self.hi[k])
    }

    pub fn largest_axis(&self) -> usize {
        let d = [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ];
        if d[0] >= d[1] && d[0] >= d[2] {
            0
        } else if d[1] >= d[2] {
            1
        } else {
            2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_box_is_the_identity_of_grow() {
        let b = Aabb::of_points(&[[1.0, 2.0, 3.0], [-1.0, 5.0, 0.0]]);
        let mut e = Aabb::EMPTY;
        e.grow(&b);
        assert_eq!(e, b);
        assert!(Aabb::EMPTY.is_empty());
        assert_eq!(Aabb::EMPTY.half_area(), 0.0);
        assert!(b.contains(&Aabb::EMPTY));
        assert_eq!(b.half_area(), 2.0 * 3.0 + 3.0 * 3.0 + 3.0 * 2.0);
        assert_eq!(b.largest_axis(), 1);
    }
}
