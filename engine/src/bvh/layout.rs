//! The GPU form of a BVH (format in shaders/shared/bvh.h): the binary tree collapsed into
//! 4-wide nodes, each node's four child boxes side by side as vec4 planes, and the
//! triangles in leaf order with their original indices. A separate step from the builder,
//! so the builder never knows the node format (STYLE.md).
//!
//! Collapse: a 4-wide node takes the grandchildren of a binary node (a child that is a
//! binary leaf stays a leaf). 4-wide internal nodes therefore sit at even binary depths,
//! and a binary depth cap of D gives 4-wide internal depth <= (D - 1) / 2: the traversal
//! stack bound in bvh.h.

use super::builder::Bvh2;
use super::gpu::{
    BVH_EMPTY, BVH_LEAF_BIT, BVH_LEAF_COUNT_SHIFT, BVH_LEAF_FIRST_MASK, BVH_MAX_LEAF,
    BVH_NODE_TEXELS, BVH_STACK_SIZE, BVH_TRI_TEXELS, BVH_WIDTH,
};
use super::parallel::join;
use super::Aabb;
use crate::error::{Error, Result};
use crate::gpu_types::Triangle;

/// The texel arrays the shader reads, and what the traversal needs to know about them.
#[derive(Debug, Clone, Default)]
pub struct GpuBvh {
    /// BVH_NODE_TEXELS texels per node; node 0 is the root.
    pub nodes: Vec<[u32; 4]>,
    /// BVH_TRI_TEXELS texels per triangle, in leaf order.
    pub triangles: Vec<[u32; 4]>,
    /// Deepest 4-wide internal node (root at 0).
    pub max_internal_depth: u32,
    /// The most stack entries a traversal can hold: 3 per internal level plus 3.
    pub max_stack: u32,
    /// Largest |coordinate| of any vertex in the BVH (the shader's box margin scale).
    pub scene_extent: f32,
    /// The box of every triangle in the BVH (empty when it holds none) and their largest
    /// amplification: the shader's scene-box test, which every root child's test implies.
    pub scene_box: Aabb,
    pub root_amp: f32,
}

impl GpuBvh {
    pub fn node_count(&self) -> usize {
        self.nodes.len() / BVH_NODE_TEXELS as usize
    }
    pub fn triangle_count(&self) -> usize {
        self.triangles.len() / BVH_TRI_TEXELS as usize
    }
    pub fn bytes(&self) -> u64 {
        16 * (self.nodes.len() + self.triangles.len()) as u64
    }
}

/// A decoded child reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Child {
    Empty,
    Node(u32),
    Leaf { first: u32, count: u32 },
}

pub fn decode(r: u32) -> Child {
    if r == BVH_EMPTY {
        Child::Empty
    } else if r & BVH_LEAF_BIT != 0 {
        Child::Leaf {
            first: r & BVH_LEAF_FIRST_MASK,
            count: ((r & !BVH_LEAF_BIT) >> BVH_LEAF_COUNT_SHIFT) + 1,
        }
    } else {
        Child::Node(r)
    }
}

fn encode_leaf(first: u32, count: u32) -> u32 {
    debug_assert!((1..=BVH_MAX_LEAF).contains(&count) && first < BVH_LEAF_FIRST_MASK);
    BVH_LEAF_BIT | ((count - 1) << BVH_LEAF_COUNT_SHIFT) | first
}

/// The box of child slot `slot` of node `node`.
pub fn child_box(nodes: &[[u32; 4]], node: u32, slot: usize) -> Aabb {
    let base = (node * BVH_NODE_TEXELS) as usize;
    let f = |t: usize| f32::from_bits(nodes[base + t][slot]);
    Aabb {
        lo: [f(0), f(2), f(4)],
        hi: [f(1), f(3), f(5)],
    }
}

pub fn child_refs(nodes: &[[u32; 4]], node: u32) -> [u32; 4] {
    nodes[(node * BVH_NODE_TEXELS) as usize + 6]
}

/// A build primitive: one to four triangles (their indices first, the unused entries
/// NO_TRIANGLE).
pub type Group = [u32; 4];

/// An unused entry of a Group.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// The triangles in a group.
pub fn group_size(g: &Group) -> usize {
    g.iter().filter(|&&t| t != NO_TRIANGLE).count()
}

/// Converts `bvh`, built over groups of triangles (build id i stands for the triangles of
/// `groups[i]`, which a leaf keeps together, in order), to the GPU format. `amps[i]` is
/// build id i's margin amplification; a child slot gets its subtree's largest.
/// `parallel` (inside parallel::with_pool): write the triangles on the workers while the
/// nodes are made.
pub fn layout(
    bvh: &Bvh2,
    groups: &[Group],
    amps: &[f32],
    triangles: &[Triangle],
    parallel: bool,
) -> Result<GpuBvh> {
    let size = |p: &u32| group_size(&groups[*p as usize]) as u32;
    // starts[k]: where the triangles of the k-th primitive in leaf order begin.
    let mut starts = Vec::with_capacity(bvh.prims.len() + 1);
    let mut count = 0u64;
    for p in &bvh.prims {
        starts.push(count as u32);
        count += u64::from(size(p));
    }
    // A leaf at first = BVH_LEAF_FIRST_MASK holding 4 would encode as BVH_EMPTY.
    if count > u64::from(BVH_LEAF_FIRST_MASK) {
        return Err(Error::TooLarge(format!(
            "{count} triangles with area; a BVH holds at most {}",
            BVH_LEAF_FIRST_MASK
        )));
    }
    starts.push(count as u32);
    let mut out = GpuBvh::default();
    let ((tris, extent), nodes) = join(
        parallel,
        || leaf_ordered_triangles(bvh, groups, &starts, triangles, parallel),
        || make_nodes(bvh, &starts, amps, &mut out),
    );
    out.triangles = tris;
    out.scene_extent = extent;
    out.nodes = nodes?;
    if out.max_stack > BVH_STACK_SIZE {
        // The builder's depth cap makes this unreachable; refuse rather than overflow.
        return Err(Error::TooLarge(format!(
            "the BVH needs a traversal stack of {} entries; the shader has {BVH_STACK_SIZE}",
            out.max_stack
        )));
    }
    Ok(out)
}

/// The BVH_TRI_TEXELS texels of triangle `original` of `triangles` (bvh.h): the vertices'
/// float bits, with the original index in v0's w.
pub fn triangle_texels(triangles: &[Triangle], original: u32) -> [[u32; 4]; 3] {
    let t = &triangles[original as usize];
    [
        [
            t.v0[0].to_bits(),
            t.v0[1].to_bits(),
            t.v0[2].to_bits(),
            original,
        ],
        [t.v1[0].to_bits(), t.v1[1].to_bits(), t.v1[2].to_bits(), 0],
        [t.v2[0].to_bits(), t.v2[1].to_bits(), t.v2[2].to_bits(), 0],
    ]
}

/// The triangles as texels in leaf order, and the largest |coordinate| among them (read
/// off the root box, which is the exact union of the triangles' boxes).
fn leaf_ordered_triangles(
    bvh: &Bvh2,
    groups: &[Group],
    starts: &[u32],
    triangles: &[Triangle],
    parallel: bool,
) -> (Vec<[u32; 4]>, f32) {
    let extent = bvh.nodes.first().map_or(0.0, |root| {
        (0..3).fold(0f32, |e, k| {
            e.max(root.bounds.lo[k].abs()).max(root.bounds.hi[k].abs())
        })
    });
    let texels = |original: u32| triangle_texels(triangles, original);
    // Writes the texels of the primitives prims[k0 ..] (their triangles, in order) to dst.
    let fill = |k0: usize, dst: &mut [[u32; 4]]| {
        let mut at = 0;
        for &p in &bvh.prims[k0..] {
            if at == dst.len() {
                break;
            }
            for t in groups[p as usize] {
                if t != NO_TRIANGLE {
                    dst[at..at + 3].copy_from_slice(&texels(t));
                    at += 3;
                }
            }
        }
    };
    let total = *starts.last().unwrap_or(&0) as usize;
    let mut out = vec![[0u32; 4]; total * BVH_TRI_TEXELS as usize];
    if parallel {
        // Chunks of primitives write disjoint, contiguous ranges: starts gives each's.
        use rayon::prelude::*;
        const CHUNK: usize = 1 << 14;
        let mut parts = Vec::new();
        let mut rest = out.as_mut_slice();
        for k0 in (0..bvh.prims.len()).step_by(CHUNK) {
            let k1 = (k0 + CHUNK).min(bvh.prims.len());
            let len = (starts[k1] - starts[k0]) as usize * BVH_TRI_TEXELS as usize;
            let (head, tail) = rest.split_at_mut(len);
            parts.push((k0, head));
            rest = tail;
        }
        parts.into_par_iter().for_each(|(k0, dst)| fill(k0, dst));
    } else {
        fill(0, &mut out);
    }
    (out, extent)
}

/// The 4-wide nodes; sets `out`'s depth and stack figures.
/// `starts[k]` is where the triangles of the k-th primitive in leaf order begin (one past
/// the last primitive: the triangle count), which turns the builder's leaves into ranges
/// of triangles.
fn make_nodes(bvh: &Bvh2, starts: &[u32], amps: &[f32], out: &mut GpuBvh) -> Result<Vec<[u32; 4]>> {
    let mut nodes = Vec::with_capacity(bvh.nodes.len() / 3 * BVH_NODE_TEXELS as usize + 8);
    let amp = subtree_amplification(bvh, amps);
    out.scene_box = bvh.nodes.first().map_or(Aabb::EMPTY, |root| root.bounds);
    out.root_amp = amp.first().copied().unwrap_or(1.0);
    if bvh.nodes.is_empty() {
        // No triangle can be hit: a root without children.
        push_node(&mut nodes, &[]);
    } else if bvh.nodes[0].is_leaf() {
        let (first, n) = bvh.nodes[0].prims();
        push_node(
            &mut nodes,
            &[(bvh.nodes[0].bounds, leaf_ref(starts, first, n), amp[0])],
        );
    } else {
        let mut max_depth = 0;
        emit(bvh, starts, &amp, 0, 0, &mut nodes, &mut max_depth)?;
        out.max_internal_depth = max_depth;
    }
    out.max_stack = 3 * (out.max_internal_depth + 1);
    Ok(nodes)
}

/// The largest amplification in each binary node's subtree.
fn subtree_amplification(bvh: &Bvh2, amps: &[f32]) -> Vec<f32> {
    let mut out = vec![0f32; bvh.nodes.len()];
    // Children come after their parent in the node array (pre-order), so a reverse sweep
    // sees every child first.
    for i in (0..bvh.nodes.len()).rev() {
        let n = &bvh.nodes[i];
        out[i] = if n.is_leaf() {
            let (first, count) = n.prims();
            bvh.prims[first as usize..(first + count) as usize]
                .iter()
                .map(|&p| amps[p as usize])
                .fold(0.0, f32::max)
        } else {
            let (l, r) = n.children();
            out[l as usize].max(out[r as usize])
        };
    }
    out
}

/// Writes the 4-wide node for binary internal node `n` (pre-order, so the root is 0);
/// returns its index.
fn emit(
    bvh: &Bvh2,
    starts: &[u32],
    amp: &[f32],
    n: u32,
    depth: u32,
    nodes: &mut Vec<[u32; 4]>,
    max_depth: &mut u32,
) -> Result<u32> {
    *max_depth = (*max_depth).max(depth);
    let index = (nodes.len() / BVH_NODE_TEXELS as usize) as u32;
    if index >= BVH_LEAF_BIT {
        return Err(Error::TooLarge("more than 2^31 BVH nodes".to_owned()));
    }
    let mut kids = [0u32; BVH_WIDTH];
    let mut k = 0;
    let (l, r) = bvh.nodes[n as usize].children();
    for c in [l, r] {
        let node = &bvh.nodes[c as usize];
        if node.is_leaf() {
            kids[k] = c;
            k += 1;
        } else {
            let (a, b) = node.children();
            kids[k] = a;
            kids[k + 1] = b;
            k += 2;
        }
    }
    // Reserve the node, then fill its children (internal ones get their own indices).
    nodes.resize(nodes.len() + BVH_NODE_TEXELS as usize, [0u32; 4]);
    let mut slots = [(Aabb::EMPTY, BVH_EMPTY, 1.0f32); BVH_WIDTH];
    for (slot, &c) in slots.iter_mut().zip(&kids[..k]) {
        let node = &bvh.nodes[c as usize];
        let r = if node.is_leaf() {
            let (first, count) = node.prims();
            leaf_ref(starts, first, count)
        } else {
            emit(bvh, starts, amp, c, depth + 1, nodes, max_depth)?
        };
        *slot = (node.bounds, r, amp[c as usize]);
    }
    write_node(nodes, index, &slots[..k]);
    Ok(index)
}

/// The reference to the triangles of the builder's leaf of primitives first .. first +
/// count (`starts` as in make_nodes).
fn leaf_ref(starts: &[u32], first: u32, count: u32) -> u32 {
    let (a, b) = (starts[first as usize], starts[(first + count) as usize]);
    encode_leaf(a, b - a)
}

fn push_node(nodes: &mut Vec<[u32; 4]>, slots: &[(Aabb, u32, f32)]) {
    let index = (nodes.len() / BVH_NODE_TEXELS as usize) as u32;
    nodes.resize(nodes.len() + BVH_NODE_TEXELS as usize, [0u32; 4]);
    write_node(nodes, index, slots);
}

fn write_node(nodes: &mut [[u32; 4]], index: u32, slots: &[(Aabb, u32, f32)]) {
    let base = (index * BVH_NODE_TEXELS) as usize;
    #[allow(clippy::needless_range_loop)] // s indexes the lane of seven texels at once
    for s in 0..BVH_WIDTH {
        let (b, r, a) = slots
            .get(s)
            .copied()
            .unwrap_or((Aabb::EMPTY, BVH_EMPTY, 1.0));
        nodes[base][s] = b.lo[0].to_bits();
        nodes[base + 1][s] = b.hi[0].to_bits();
        nodes[base + 2][s] = b.lo[1].to_bits();
        nodes[base + 3][s] = b.hi[1].to_bits();
        nodes[base + 4][s] = b.lo[2].to_bits();
        nodes[base + 5][s] = b.hi[2].to_bits();
        nodes[base + 6][s] = r;
        nodes[base + 7][s] = a.to_bits();
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::{build_bvh, triangle_box, BuildConfig};
    use super::*;
    use crate::test_rng::Rng;

    fn soup(n: usize, seed: u64) -> Vec<Triangle> {
        let mut rng = Rng::new(seed);
        (0..n)
            .map(|i| {
                let c = [rng.f32() * 10.0, rng.f32() * 10.0, rng.f32() * 10.0];
                let mut v = |k: f32| {
                    [
                        c[0] + rng.f32() * k,
                        c[1] + rng.f32() * k,
                        c[2] + rng.f32() * k,
                        1.0,
                    ]
                };
                let mut t = Triangle {
                    v0: v(1.0),
                    v1: v(1.0),
                    v2: v(1.0),
                };
                if i % 17 == 0 {
                    t.v0[3] = 0.0; // zero-area: left out of the BVH
                }
                t
            })
            .collect()
    }

    /// Walks the 4-wide tree: every hittable triangle in exactly one leaf, leaves name their
    /// original triangle, child boxes inside the parent slot's box, leaf boxes enclosing
    /// their triangles, the stack bound honest.
    fn check(g: &GpuBvh, tris: &[Triangle]) {
        let mut seen = vec![0u32; tris.len()];
        let mut stack = vec![(
            0u32,
            Aabb {
                lo: [f32::NEG_INFINITY; 3],
                hi: [f32::INFINITY; 3],
            },
            0u32,
        )];
        let mut deepest = 0;
        let mut visited = 0;
        while let Some((n, parent, depth)) = stack.pop() {
            visited += 1;
            deepest = deepest.max(depth);
            let refs = child_refs(&g.nodes, n);
            for (s, &r) in refs.iter().enumerate() {
                let b = child_box(&g.nodes, n, s);
                match decode(r) {
                    Child::Empty => assert!(b.is_empty()),
                    Child::Node(c) => {
                        assert!(parent.contains(&b), "node {c} outside its parent");
                        let a = f32::from_bits(g.nodes[(n * BVH_NODE_TEXELS) as usize + 7][s]);
                        for (k, &child_amp) in g.nodes[(c * BVH_NODE_TEXELS) as usize + 7]
                            .iter()
                            .enumerate()
                        {
                            if child_refs(&g.nodes, c)[k] != BVH_EMPTY {
                                assert!(
                                    f32::from_bits(child_amp) <= a,
                                    "amplification grows downwards"
                                );
                            }
                        }
                        stack.push((c, b, depth + 1));
                    }
                    Child::Leaf { first, count } => {
                        assert!(parent.contains(&b));
                        assert!((1..=BVH_MAX_LEAF).contains(&count));
                        for j in first..first + count {
                            let t = &g.triangles[(j * BVH_TRI_TEXELS) as usize..][..3];
                            let original = t[0][3] as usize;
                            seen[original] += 1;
                            let src = &tris[original];
                            assert_eq!(t[1][0], src.v1[0].to_bits());
                            assert!(
                                b.contains(&triangle_box(src)),
                                "leaf box misses triangle {original}"
                            );
                            let a = f32::from_bits(g.nodes[(n * BVH_NODE_TEXELS) as usize + 7][s]);
                            assert!(
                                a >= crate::bvh::amplification(src),
                                "leaf amplification too small"
                            );
                        }
                    }
                }
            }
        }
        assert_eq!(visited, g.node_count());
        assert_eq!(deepest, g.max_internal_depth);
        assert!(3 * (deepest + 1) <= BVH_STACK_SIZE);
        for (i, t) in tris.iter().enumerate() {
            assert_eq!(
                seen[i],
                u32::from(t.v0[3] != 0.0),
                "triangle {i} in {} leaves",
                seen[i]
            );
        }
    }

    #[test]
    fn four_wide_layout_keeps_the_invariants() {
        for (n, seed) in [
            (1, 1),
            (3, 2),
            (4, 3),
            (5, 4),
            (17, 5),
            (2000, 6),
            (50_000, 7),
        ] {
            let tris = soup(n, seed);
            let g = build_bvh(&tris, &BuildConfig::default()).unwrap();
            check(&g, &tris);
        }
    }

    /// A w x h grid of unit quads, each as two triangles next to each other in the order
    /// (the order meshes from modelling tools have), some of them zero-area.
    pub(crate) fn quad_grid(w: usize, h: usize) -> Vec<Triangle> {
        let mut out = Vec::with_capacity(2 * w * h);
        for j in 0..h {
            for i in 0..w {
                let p = |x: usize, y: usize| [x as f32, y as f32, (x * y % 7) as f32 * 0.1, 1.0];
                let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
                out.push(Triangle {
                    v0: a,
                    v1: b,
                    v2: c,
                });
                let mut t = Triangle {
                    v0: a,
                    v1: c,
                    v2: d,
                };
                if (i + j) % 29 == 0 {
                    t.v2 = t.v1; // zero-area, left out: its neighbour stays alone
                    t.v0[3] = 0.0;
                }
                out.push(t);
            }
        }
        out
    }

    #[test]
    fn grouped_triangles_keep_the_invariants() {
        // Neighbouring quad halves pair up and neighbouring pairs make groups of four: the
        // builder sees about a quarter of the primitives, and the 4-wide tree must still
        // hold every triangle once with at most 4 per leaf.
        for (w, h) in [(1, 1), (3, 2), (40, 30), (300, 200)] {
            let tris = quad_grid(w, h);
            let g = build_bvh(&tris, &BuildConfig::default()).unwrap();
            check(&g, &tris);
            let singles = BuildConfig {
                max_leaf: 1,
                ..BuildConfig::default()
            };
            let one = build_bvh(&tris, &singles).unwrap();
            check(&one, &tris);
            assert_eq!(one.triangle_count(), g.triangle_count());
        }
        // Below QUADS_MIN triangles the build is over pairs: every pair (and each half of a
        // group of four) one run of one leaf. From QUADS_MIN on it is over groups of four.
        let small = quad_grid(300, 200);
        let (groups, _) = crate::bvh::group_up(&small, false);
        let pairs: Vec<Group> = groups
            .iter()
            .flat_map(|g| match group_size(g) {
                4 => vec![
                    [g[0], g[1], NO_TRIANGLE, NO_TRIANGLE],
                    [g[2], g[3], NO_TRIANGLE, NO_TRIANGLE],
                ],
                _ => vec![*g],
            })
            .collect();
        assert!(small.len() < crate::bvh::QUADS_MIN);
        assert_groups_stay_together(&small, &pairs);
        let big = quad_grid(640, 420);
        assert!(big.len() >= crate::bvh::QUADS_MIN);
        let (groups, _) = crate::bvh::group_up(&big, false);
        let fours = groups.iter().filter(|g| group_size(g) == 4).count();
        assert!(fours * 4 * 2 > big.len(), "{fours} groups of four");
        assert_groups_stay_together(&big, &groups);
    }

    /// Builds `tris` and checks that each of `groups` is one run of one leaf, in order.
    fn assert_groups_stay_together(tris: &[Triangle], groups: &[Group]) {
        let g = build_bvh(tris, &BuildConfig::default()).unwrap();
        check(&g, tris);
        // leaf_of[j]: the leaf (first triangle) triangle j of the leaf order belongs to.
        let mut leaf_of = vec![u32::MAX; g.triangle_count()];
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            for r in child_refs(&g.nodes, n) {
                match decode(r) {
                    Child::Node(c) => stack.push(c),
                    Child::Leaf { first, count } => {
                        leaf_of[first as usize..(first + count) as usize].fill(first)
                    }
                    Child::Empty => {}
                }
            }
        }
        let mut pos = vec![usize::MAX; tris.len()];
        for j in 0..g.triangle_count() {
            pos[g.triangles[j * BVH_TRI_TEXELS as usize][3] as usize] = j;
        }
        let mut together = 0;
        for q in groups.iter().filter(|g| group_size(g) > 1) {
            let p: Vec<usize> = q[..group_size(q)]
                .iter()
                .map(|&t| pos[t as usize])
                .collect();
            assert_eq!(
                p,
                (p[0]..p[0] + p.len()).collect::<Vec<_>>(),
                "{q:?} not in order"
            );
            assert!(
                p.iter().all(|&j| leaf_of[j] == leaf_of[p[0]]),
                "{q:?} split"
            );
            together += 1;
        }
        assert!(
            together * 4 > groups.len(),
            "{together} groups of {}",
            groups.len()
        );
    }

    #[test]
    fn far_apart_neighbours_stay_alone() {
        // A soup's consecutive triangles are far apart: no pairs, so no grouped build.
        let tris = soup(2000, 8);
        let (groups, _) = crate::bvh::group_up(&tris, false);
        let hittable = tris.iter().filter(|t| t.v0[3] != 0.0).count();
        assert!(groups.len() * 4 > hittable * 3, "{} groups", groups.len());
    }

    #[test]
    fn no_hittable_triangle_gives_an_empty_root() {
        let mut tris = soup(3, 1);
        for t in &mut tris {
            t.v0[3] = 0.0;
        }
        let g = build_bvh(&tris, &BuildConfig::default()).unwrap();
        assert_eq!(g.node_count(), 1);
        assert_eq!(g.triangle_count(), 0);
        assert!(child_refs(&g.nodes, 0).iter().all(|&r| r == BVH_EMPTY));
    }

    #[test]
    fn deepest_tree_fits_the_stack() {
        // A chain built with the full cap: the 4-wide depth and the stack stay in bounds.
        let tris: Vec<Triangle> = (0..3000)
            .map(|i| {
                let x = 1.02f32.powi(i);
                Triangle {
                    v0: [x, 0.0, 0.0, 1.0],
                    v1: [x * 1.001, 1.0, 0.0, 1.0],
                    v2: [x, 0.0, 1.0, 1.0],
                }
            })
            .collect();
        let g = build_bvh(&tris, &BuildConfig::default()).unwrap();
        check(&g, &tris);
        assert!(g.max_stack <= BVH_STACK_SIZE);
    }

    #[test]
    fn leaf_references_round_trip() {
        assert_eq!(
            decode(encode_leaf(12345, 3)),
            Child::Leaf {
                first: 12345,
                count: 3
            }
        );
        assert_eq!(
            decode(encode_leaf(BVH_LEAF_FIRST_MASK - 1, 4)),
            Child::Leaf {
                first: BVH_LEAF_FIRST_MASK - 1,
                count: 4
            }
        );
        assert_eq!(decode(7), Child::Node(7));
        assert_eq!(decode(BVH_EMPTY), Child::Empty);
    }
}
