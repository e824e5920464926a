//! A binned SAH builder of a binary BVH (Wald 2007, "On fast Construction of SAH-based
//! Bounding Volume Hierarchies"). It sees only primitive boxes (their centres decide the
//! splits), as madmann91/bvh's builders do; the binning is bins.rs's, the GPU node format
//! layout.rs's.
//!
//! Both cores: large subtrees are built on scoped threads and the root's binning is split
//! across them. The result does not depend on the thread count (every split is decided by
//! the same arithmetic on the same primitives).
//!
//! Depth cap: with leaves of at most L primitives, n primitives need a depth of at least
//! need(n) = ceil(log2(ceil(n / L))). The builder keeps need(n) <= cap - depth at every
//! node: a SAH split that would break it is replaced by a median split, which halves the
//! count and so always keeps it. The tree depth is therefore <= cap for any input, which is
//! what lets the traversal use a fixed stack.

use super::aabb::Aabb;
use super::bins::{bin, bin_scale, Box8, PrimRef, Scratch};
use super::parallel::{join, map_indices, with_pool};

/// Build quality and limits.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildConfig {
    /// Most primitives per leaf (1..=4; the shader unrolls its leaf test for 4).
    pub max_leaf: u32,
    /// SAH bins per axis (2..=MAX_BINS); fewer is faster, more gives better trees.
    pub bins: usize,
    /// Deepest leaf allowed (root at 0).
    pub max_depth: u32,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

pub const MAX_BINS: usize = 16;

impl Default for BuildConfig {
    fn default() -> Self {
        BuildConfig {
            max_leaf: 4,
            bins: 16,
            max_depth: super::gpu::BVH_MAX_DEPTH2,
            threads: 0,
        }
    }
}

const LEAF_BIT: u32 = 0x8000_0000;

/// A binary node: internal with children `a`, `b`, or a leaf of primitives
/// `prims[a .. a + count]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node2 {
    pub bounds: Aabb,
    a: u32,
    b: u32,
}

impl Node2 {
    fn leaf(bounds: Aabb, first: u32, count: u32) -> Node2 {
        Node2 {
            bounds,
            a: first,
            b: LEAF_BIT | count,
        }
    }
    pub fn is_leaf(&self) -> bool {
        self.b & LEAF_BIT != 0
    }
    /// (first, count) of a leaf.
    pub fn prims(&self) -> (u32, u32) {
        (self.a, self.b & !LEAF_BIT)
    }
    /// (left, right) of an internal node.
    pub fn children(&self) -> (u32, u32) {
        (self.a, self.b)
    }
}

/// A binary BVH: nodes (root at 0) and the primitive ids in leaf order.
#[derive(Debug, Clone, Default)]
pub struct Bvh2 {
    pub nodes: Vec<Node2>,
    pub prims: Vec<u32>,
}

impl Bvh2 {
    /// Depth of the deepest leaf (root at 0).
    pub fn depth(&self) -> u32 {
        fn walk(nodes: &[Node2], i: u32, d: u32) -> u32 {
            let n = &nodes[i as usize];
            if n.is_leaf() {
                return d;
            }
            let (l, r) = n.children();
            walk(nodes, l, d + 1).max(walk(nodes, r, d + 1))
        }
        if self.nodes.is_empty() {
            0
        } else {
            walk(&self.nodes, 0, 0)
        }
    }
}

/// The smallest depth a tree of `n` primitives with leaves of `max_leaf` can have.
pub fn min_depth(n: usize, max_leaf: u32) -> u32 {
    let leaves = n.div_ceil(max_leaf.max(1) as usize).max(1);
    leaves.next_power_of_two().trailing_zeros()
}

/// Builds a BVH over `boxes`; primitive `i` is reported as id `i`. Empty boxes are allowed
/// (they end up in some leaf).
///
/// # Panics
/// If `boxes.len() >= 2^31` or the config is out of range (callers check both).
pub fn build(boxes: &[Aabb], cfg: &BuildConfig) -> Bvh2 {
    build_with(boxes.len(), cfg, |i| boxes[i])
}

/// Builds a BVH over `n` primitives whose boxes `box_of(0 .. n)` gives (computed on the
/// workers, so the caller needs no array of boxes); otherwise as `build`.
///
/// # Panics
/// As `build`.
pub fn build_with(n: usize, cfg: &BuildConfig, box_of: impl Fn(usize) -> Aabb + Sync) -> Bvh2 {
    assert!(n < (1usize << 31), "too many primitives");
    assert!((1..=4).contains(&cfg.max_leaf), "max_leaf must be 1..=4");
    assert!(
        (2..=MAX_BINS).contains(&cfg.bins),
        "bins must be 2..={MAX_BINS}"
    );
    if n == 0 {
        return Bvh2::default();
    }
    assert!(
        min_depth(n, cfg.max_leaf) <= cfg.max_depth,
        "max_depth {} is below the {} levels {n} primitives need",
        cfg.max_depth,
        min_depth(n, cfg.max_leaf),
    );
    with_pool(threads(cfg), n, |par| {
        let mut refs: Vec<PrimRef> = map_indices(par, n, |i| Box8::from_aabb(&box_of(i), i as u32));
        let (bounds, centres) = bounds_of(&refs);
        let ctx = Ctx { cfg, par };
        let mut nodes = Vec::with_capacity(n * 2 / cfg.max_leaf as usize + 1);
        ctx.node(
            &mut refs,
            0,
            bounds,
            centres,
            0,
            &mut nodes,
            &mut Scratch::new(),
        );
        Bvh2 {
            nodes,
            prims: refs.iter().map(|r| r.id()).collect(),
        }
    })
}

/// The worker threads `cfg` asks for (0: all cores).
pub fn threads(cfg: &BuildConfig) -> usize {
    if cfg.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        cfg.threads
    }
}

fn bounds_of(refs: &[PrimRef]) -> (Aabb, Aabb) {
    let mut b = Box8::EMPTY;
    let mut c = Aabb::EMPTY;
    for r in refs {
        b.grow(r);
        c.grow_point(&r.centres());
    }
    (b.aabb(), c)
}

/// Below this many primitives a subtree is not offered to the other workers.
const PARALLEL_SUBTREE: usize = 16 * 1024;
/// Above this many primitives a node's binning is split across threads (the root's, at
/// least, runs while the other core would otherwise idle).
const PARALLEL_BINNING: usize = 1 << 18;

struct Ctx<'a> {
    cfg: &'a BuildConfig,
    /// Inside a pool of workers (parallel::with_pool).
    par: bool,
}

enum Split {
    Leaf,
    /// Primitives whose centre falls in a bin below `bin` on `axis` go left.
    Binned {
        axis: usize,
        bin: usize,
        left: Aabb,
        right: Aabb,
    },
    /// Object median along the largest axis of the centres (or by position when all
    /// centres coincide).
    Median,
}

impl Ctx<'_> {
    /// The bins a node of `n` primitives uses per axis: binning and partition must agree.
    fn bins_for(&self, n: usize) -> usize {
        self.cfg.bins.min(n.max(4))
    }

    /// Builds the subtree of `refs` (which sit at `offset` in the global order) into
    /// `nodes`, returning its root index. `centres` holds the primitives' doubled centres
    /// (their exact bounds, or twice the node's box: see `doubled`); the bins span it.
    #[allow(clippy::too_many_arguments)]
    fn node(
        &self,
        refs: &mut [PrimRef],
        offset: u32,
        bounds: Aabb,
        centres: Aabb,
        depth: u32,
        nodes: &mut Vec<Node2>,
        scratch: &mut Scratch,
    ) -> u32 {
        let n = refs.len();
        let index = nodes.len() as u32;
        let split = self.choose_split(refs, &centres, depth, scratch);
        let (mid, lb, lc, rb, rc) = match split {
            Split::Leaf => {
                nodes.push(Node2::leaf(bounds, offset, n as u32));
                return index;
            }
            Split::Binned {
                axis,
                bin,
                left,
                right,
            } => {
                let mid = self.partition(refs, axis, bin, &centres);
                (mid, left, doubled(&left), right, doubled(&right))
            }
            Split::Median => {
                let mid = n / 2;
                let axis = centres.largest_axis();
                if centres.hi[axis] > centres.lo[axis] {
                    refs.select_nth_unstable_by(mid, |x, y| {
                        x.centre2(axis).total_cmp(&y.centre2(axis))
                    });
                }
                let (l, r) = refs.split_at(mid);
                let (lb, lc) = bounds_of(l);
                let (rb, rc) = bounds_of(r);
                (mid, lb, lc, rb, rc)
            }
        };
        nodes.push(Node2 { bounds, a: 0, b: 0 });
        let (left, right) = refs.split_at_mut(mid);
        let right_offset = offset + mid as u32;
        let (l, r) = if self.par && left.len().min(right.len()) >= PARALLEL_SUBTREE {
            // Each side into its own vector, then appended with their indices shifted.
            let (ln, rn) = join(
                true,
                || self.subtree(left, offset, lb, lc, depth + 1),
                || self.subtree(right, right_offset, rb, rc, depth + 1),
            );
            let l = append_shifted(nodes, ln);
            let r = append_shifted(nodes, rn);
            (l, r)
        } else {
            let l = self.node(left, offset, lb, lc, depth + 1, nodes, scratch);
            let r = self.node(right, right_offset, rb, rc, depth + 1, nodes, scratch);
            (l, r)
        };
        nodes[index as usize].a = l;
        nodes[index as usize].b = r;
        index
    }

    fn subtree(
        &self,
        refs: &mut [PrimRef],
        offset: u32,
        b: Aabb,
        c: Aabb,
        depth: u32,
    ) -> Vec<Node2> {
        let mut nodes = Vec::with_capacity(refs.len() * 2 / self.cfg.max_leaf as usize + 1);
        self.node(refs, offset, b, c, depth, &mut nodes, &mut Scratch::new());
        nodes
    }

    fn choose_split(
        &self,
        refs: &[PrimRef],
        centres: &Aabb,
        depth: u32,
        scratch: &mut Scratch,
    ) -> Split {
        let n = refs.len();
        let max_leaf = self.cfg.max_leaf as usize;
        // Up to max_leaf primitives always make a leaf: the shader tests a leaf's four
        // triangles unrolled, so splitting them buys little, and it saves the two deepest
        // levels of the build. (The depth invariant gives n <= max_leaf at max_depth.)
        if n <= max_leaf || depth >= self.cfg.max_depth {
            debug_assert!(n <= max_leaf);
            return Split::Leaf;
        }
        // Each child may hold at most max_leaf * 2^(levels left below it) primitives.
        let levels_below = self.cfg.max_depth - depth - 1;
        let child_max = if levels_below >= 40 {
            usize::MAX
        } else {
            max_leaf << levels_below
        };
        if (0..3).all(|k| centres.hi[k] <= centres.lo[k]) {
            return Split::Median;
        }
        let bins_n = self.bins_for(n);
        if self.par && n >= PARALLEL_BINNING {
            let (a, b) = refs.split_at(n / 2);
            let (other, ()) = join(
                true,
                || {
                    let mut other = Scratch::new();
                    bin(a, centres, bins_n, &mut other);
                    other
                },
                || bin(b, centres, bins_n, scratch),
            );
            scratch.a.merge(&other.a, bins_n);
        } else {
            bin(refs, centres, bins_n, scratch);
        }
        let bins = &scratch.a;
        // Sweep each axis: the cost of splitting below bin i is A_l N_l + A_r N_r. The
        // sweep stays in Box8 form (union = one 8-lane min); half_area8 is the same
        // arithmetic as Aabb::half_area, so the costs are those of the Aabb form. Only the
        // winner's boxes are formed, after the sweep.
        let mut best: Option<(f32, usize, usize)> = None;
        for k in 0..3 {
            if centres.hi[k] <= centres.lo[k] {
                continue;
            }
            let boxes = &bins.boxes[k][..bins_n];
            let counts = &bins.counts[k][..bins_n];
            let mut right_cost = [0f32; MAX_BINS];
            let mut acc = Box8::EMPTY;
            let mut count = 0u32;
            for i in (1..bins_n).rev() {
                acc.grow(&boxes[i]);
                count += counts[i];
                right_cost[i] = acc.half_area8() * count as f32;
            }
            let mut acc = Box8::EMPTY;
            let mut count = 0usize;
            for i in 1..bins_n {
                acc.grow(&boxes[i - 1]);
                count += counts[i - 1] as usize;
                let right_count = n - count;
                let cost = acc.half_area8() * count as f32 + right_cost[i];
                let feasible = count != 0
                    && right_count != 0
                    && count <= child_max
                    && right_count <= child_max;
                if feasible && best.map_or(true, |(c, ..)| cost < c) {
                    best = Some((cost, k, i));
                }
            }
        }
        match best {
            Some((_, axis, bin)) => {
                let union = |b: &[Box8]| {
                    b.iter().fold(Box8::EMPTY, |mut acc, x| {
                        acc.grow(x);
                        acc
                    })
                };
                let boxes = &bins.boxes[axis][..bins_n];
                Split::Binned {
                    axis,
                    bin,
                    left: union(&boxes[..bin]).aabb(),
                    right: union(&boxes[bin..]).aabb(),
                }
            }
            None => Split::Median,
        }
    }

    /// Moves the primitives whose centre bins below `split` on `axis` to the front;
    /// returns their count.
    fn partition(&self, refs: &mut [PrimRef], axis: usize, split: usize, centres: &Aabb) -> usize {
        let bins_n = self.bins_for(refs.len());
        let (lo, scale) = bin_scale(centres, axis, bins_n);
        // bin_index(c) < split exactly when (c - lo) * scale < split: bin_index truncates a
        // value >= 0 clamped to bins_n - 1 >= split (a NaN centre clamps, and compares
        // false). One compare instead of a clamp and a conversion.
        let split_f = split as f32;
        partition_in_place(refs, |r| (r.centre2(axis) - lo) * scale < split_f)
    }
}

/// Elements per block of the block partition.
const BLOCK: usize = 64;

/// Moves the elements for which `goes_left` holds to the front and returns their count.
///
/// A block partition (Edelkamp and Weiss 2016, "BlockQuicksort"): blocks of BLOCK
/// elements from each end are classified without branches, recording the offsets of the
/// misplaced ones, and then those are swapped in pairs. The classification's outcome is
/// as good as random for a BVH split, so a branch per element would mispredict half the
/// time. What is left between the last blocks goes through Hoare's loop.
fn partition_in_place(refs: &mut [PrimRef], goes_left: impl Fn(&PrimRef) -> bool) -> usize {
    let mut l = 0;
    let mut r = refs.len();
    let mut off_l = [0u8; BLOCK];
    let mut off_r = [0u8; BLOCK];
    let (mut start_l, mut num_l) = (0, 0);
    let (mut start_r, mut num_r) = (0, 0);
    while r - l >= 2 * BLOCK {
        if num_l == 0 {
            start_l = 0;
            for i in 0..BLOCK {
                off_l[num_l] = i as u8;
                num_l += usize::from(!goes_left(&refs[l + i]));
            }
        }
        if num_r == 0 {
            start_r = 0;
            for i in 0..BLOCK {
                off_r[num_r] = i as u8;
                num_r += usize::from(goes_left(&refs[r - 1 - i]));
            }
        }
        let m = num_l.min(num_r);
        for k in 0..m {
            refs.swap(
                l + off_l[start_l + k] as usize,
                r - 1 - off_r[start_r + k] as usize,
            );
        }
        num_l -= m;
        num_r -= m;
        start_l += m;
        start_r += m;
        if num_l == 0 {
            l += BLOCK;
        }
        if num_r == 0 {
            r -= BLOCK;
        }
    }
    // Everything below l goes left, everything from r on goes right; the rest (at most
    // three blocks, some of it already swapped into place) is classified again.
    let (mut i, mut j) = (l, r);
    loop {
        while i < j && goes_left(&refs[i]) {
            i += 1;
        }
        while i < j && !goes_left(&refs[j - 1]) {
            j -= 1;
        }
        if i >= j {
            return i;
        }
        refs.swap(i, j - 1);
    }
}

/// Twice `b`: the range a child's doubled centres (lo + hi) are binned over after a binned
/// split. It holds them, and it comes from the sweep for free, where the centres' exact
/// bounds would cost a pass over the primitives; the tree's SAH cost changes by under 0.1%
/// (engine/examples/bvh_build.rs prints it). Doubling is exact.
fn doubled(b: &Aabb) -> Aabb {
    Aabb {
        lo: b.lo.map(|x| x * 2.0),
        hi: b.hi.map(|x| x * 2.0),
    }
}

fn append_shifted(nodes: &mut Vec<Node2>, sub: Vec<Node2>) -> u32 {
    let base = nodes.len() as u32;
    nodes.extend(sub.into_iter().map(|mut n| {
        if !n.is_leaf() {
            n.a += base;
            n.b += base;
        }
        n
    }));
    base
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;

    fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut rng = Rng::new(seed);
        (0..n)
            .map(|_| {
                let c = [rng.f32() * 100.0, rng.f32() * 10.0, rng.f32()];
                let s = rng.f32() * 2.0;
                Aabb::of_points(&[c, [c[0] + s, c[1] + s * rng.f32(), c[2]]])
            })
            .collect()
    }

    /// Every primitive in exactly one leaf, every child box inside its parent's, every leaf
    /// box enclosing its primitives, leaves of at most max_leaf, depth within the cap.
    pub fn check_invariants(bvh: &Bvh2, boxes: &[Aabb], cfg: &BuildConfig) {
        let mut seen = vec![0u32; boxes.len()];
        let mut stack = vec![(0u32, 0u32)];
        let mut reached = 0;
        while let Some((i, depth)) = stack.pop() {
            reached += 1;
            let node = &bvh.nodes[i as usize];
            assert!(
                depth <= cfg.max_depth,
                "node {i} at depth {depth} > cap {}",
                cfg.max_depth
            );
            if node.is_leaf() {
                let (first, count) = node.prims();
                assert!(
                    count >= 1 && count <= cfg.max_leaf,
                    "leaf {i} holds {count}"
                );
                for &p in &bvh.prims[first as usize..(first + count) as usize] {
                    seen[p as usize] += 1;
                    assert!(
                        node.bounds.contains(&boxes[p as usize]),
                        "leaf {i} misses prim {p}"
                    );
                }
            } else {
                let (l, r) = node.children();
                for c in [l, r] {
                    let child = &bvh.nodes[c as usize];
                    assert!(
                        node.bounds.contains(&child.bounds),
                        "child {c} outside parent {i}"
                    );
                    stack.push((c, depth + 1));
                }
            }
        }
        assert_eq!(reached, bvh.nodes.len(), "every node reachable once");
        for (p, &s) in seen.iter().enumerate() {
            assert_eq!(s, 1, "primitive {p} is in {s} leaves");
        }
    }

    #[test]
    fn random_boxes_satisfy_the_invariants() {
        for (n, seed) in [(1, 1), (2, 2), (5, 3), (1000, 4), (100_000, 5)] {
            let boxes = random_boxes(n, seed);
            let cfg = BuildConfig::default();
            let bvh = build(&boxes, &cfg);
            check_invariants(&bvh, &boxes, &cfg);
            let all = boxes.iter().fold(Aabb::EMPTY, |mut a, b| {
                a.grow(b);
                a
            });
            assert_eq!(
                bvh.nodes[0].bounds, all,
                "the root box is the union of all boxes"
            );
        }
    }

    #[test]
    fn coincident_and_empty_boxes_still_split() {
        // All centres equal: no SAH split exists, the median split must take over.
        let b = Aabb::of_points(&[[0.0; 3], [1.0; 3]]);
        let mut boxes = vec![b; 1000];
        boxes.push(Aabb::EMPTY);
        let cfg = BuildConfig::default();
        let bvh = build(&boxes, &cfg);
        check_invariants(&bvh, &boxes, &cfg);
    }

    /// Exponentially spaced primitives: the SAH peels one off per level, a chain as deep
    /// as the input is long, unless the cap stops it.
    fn chain(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let x = 1.5f32.powi(i as i32);
                Aabb::of_points(&[[x, 0.0, 0.0], [x * 1.01, 1.0, 1.0]])
            })
            .collect()
    }

    #[test]
    fn depth_cap_holds_on_a_chain() {
        let boxes = chain(200);
        // Two bins halve the centre range per level: about one level per factor 2.
        let free = BuildConfig {
            max_depth: 1000,
            bins: 2,
            ..BuildConfig::default()
        };
        let deep = build(&boxes, &free);
        check_invariants(&deep, &boxes, &free);
        assert!(
            deep.depth() > 40,
            "the chain should be deep without a cap: {}",
            deep.depth()
        );
        for cap in [min_depth(200, 4), 8, 12, 40] {
            let cfg = BuildConfig {
                max_depth: cap,
                ..free.clone()
            };
            let bvh = build(&boxes, &cfg);
            check_invariants(&bvh, &boxes, &cfg);
            assert!(bvh.depth() <= cap, "depth {} > cap {cap}", bvh.depth());
        }
    }

    #[test]
    fn result_does_not_depend_on_threads() {
        let boxes = random_boxes(200_000, 9);
        let one = build(
            &boxes,
            &BuildConfig {
                threads: 1,
                ..BuildConfig::default()
            },
        );
        let two = build(
            &boxes,
            &BuildConfig {
                threads: 2,
                ..BuildConfig::default()
            },
        );
        assert_eq!(one.prims, two.prims);
        assert_eq!(one.nodes.len(), two.nodes.len());
    }

    #[test]
    fn min_depth_counts_levels() {
        assert_eq!(min_depth(1, 4), 0);
        assert_eq!(min_depth(4, 4), 0);
        assert_eq!(min_depth(5, 4), 1);
        assert_eq!(min_depth(16, 4), 2);
        assert_eq!(min_depth(17, 4), 3);
        assert!(min_depth((1 << 31) - 1, 4) <= super::super::gpu::BVH_MAX_DEPTH2);
    }
}
