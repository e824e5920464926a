//! The top level of a two-level BVH: a tree over the instances' world boxes in the node
//! format of shaders/shared/bvh.h, one instance a leaf. Built once by the SAH builder and
//! afterwards REFIT when the instances move: the same tree, its boxes and amplifications
//! recomputed bottom-up from the new instance boxes, which costs a pass over the nodes
//! (the engine's `instances` bench prints both).

use super::builder::{self, BuildConfig};
use super::gpu::{BVH_NODE_TEXELS, BVH_WIDTH};
use super::layout::{self, decode, Child, NO_TRIANGLE};
use super::Aabb;
use crate::error::Result;
use crate::gpu_types::Triangle;

/// The top-level tree: nodes, and which instance each leaf slot stands for.
#[derive(Debug, Clone)]
pub struct TopLevel {
    pub nodes: Vec<[u32; 4]>,
    /// Leaf order: slot k of the instance table holds instance `order[k]`.
    pub order: Vec<u32>,
    /// The box of every instance and their largest amplification (the scene-box test).
    pub scene_box: Aabb,
    pub root_amp: f32,
    /// Largest |coordinate| of `scene_box`.
    pub extent: f32,
}

impl TopLevel {
    /// Builds the tree over instance boxes `boxes` with amplifications `amps`.
    pub fn build(boxes: &[Aabb], amps: &[f32]) -> Result<TopLevel> {
        let cfg = BuildConfig {
            max_leaf: 1,
            threads: 1,
            ..BuildConfig::default()
        };
        let bvh = builder::build_with(boxes.len(), &cfg, |i| boxes[i]);
        let groups: Vec<layout::Group> = (0..boxes.len() as u32)
            .map(|i| [i, NO_TRIANGLE, NO_TRIANGLE, NO_TRIANGLE])
            .collect();
        // The layout writes leaf-ordered "triangles" with their original index: a box's
        // two corners stand in for each, so the leaf order comes back from them.
        let stand_ins: Vec<Triangle> = boxes
            .iter()
            .map(|b| Triangle {
                v0: [b.lo[0], b.lo[1], b.lo[2], 1.0],
                v1: [b.hi[0], b.hi[1], b.hi[2], 0.0],
                v2: [b.lo[0], b.lo[1], b.lo[2], 0.0],
            })
            .collect();
        let gpu = layout::layout(&bvh, &groups, amps, &stand_ins, false)?;
        let order = gpu.triangles.chunks_exact(3).map(|t| t[0][3]).collect();
        let mut top = TopLevel {
            nodes: gpu.nodes,
            order,
            scene_box: Aabb::EMPTY,
            root_amp: 0.0,
            extent: 0.0,
        };
        top.refit(boxes, amps);
        Ok(top)
    }

    /// Recomputes every child box and amplification from new instance boxes and
    /// amplifications (indexed by instance), keeping the tree.
    pub fn refit(&mut self, boxes: &[Aabb], amps: &[f32]) {
        let count = self.nodes.len() / BVH_NODE_TEXELS as usize;
        // What each node holds: children come after their parent (pre-order), so a
        // reverse sweep sees them first.
        let mut held = vec![(Aabb::EMPTY, 0f32); count];
        for n in (0..count).rev() {
            let base = n * BVH_NODE_TEXELS as usize;
            let refs = self.nodes[base + 6];
            let mut all = (Aabb::EMPTY, 0f32);
            for (s, &r) in refs.iter().enumerate().take(BVH_WIDTH) {
                let (b, a) = match decode(r) {
                    Child::Empty => continue,
                    Child::Node(c) => held[c as usize],
                    Child::Leaf { first, count } => {
                        let mut b = Aabb::EMPTY;
                        let mut a = 0f32;
                        for k in first..first + count {
                            let i = self.order[k as usize] as usize;
                            b.grow(&boxes[i]);
                            a = a.max(amps[i]);
                        }
                        (b, a)
                    }
                };
                let planes = [b.lo[0], b.hi[0], b.lo[1], b.hi[1], b.lo[2], b.hi[2]];
                for (t, v) in planes.iter().enumerate() {
                    self.nodes[base + t][s] = v.to_bits();
                }
                self.nodes[base + 7][s] = a.to_bits();
                all.0.grow(&b);
                all.1 = all.1.max(a);
            }
            held[n] = all;
        }
        let (scene_box, root_amp) = held.first().copied().unwrap_or((Aabb::EMPTY, 0.0));
        self.scene_box = scene_box;
        self.root_amp = root_amp;
        self.extent = (0..3).fold(0f32, |e, k| {
            e.max(scene_box.lo[k].abs()).max(scene_box.hi[k].abs())
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::layout::{child_box, child_refs};

    fn boxes(n: usize, shift: f32) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let x = (i as f32 * 7.3).sin() * 50.0 + shift;
                let y = (i as f32 * 1.7).cos() * 50.0;
                Aabb {
                    lo: [x, y, i as f32],
                    hi: [x + 1.0, y + 2.0, i as f32 + 0.5],
                }
            })
            .collect()
    }

    /// Every slot's box is the union of the instance boxes below it.
    fn check(top: &TopLevel, boxes: &[Aabb]) {
        fn below(top: &TopLevel, boxes: &[Aabb], r: u32) -> Aabb {
            match decode(r) {
                Child::Empty => Aabb::EMPTY,
                Child::Leaf { first, count } => {
                    let mut b = Aabb::EMPTY;
                    for k in first..first + count {
                        b.grow(&boxes[top.order[k as usize] as usize]);
                    }
                    b
                }
                Child::Node(c) => {
                    let mut b = Aabb::EMPTY;
                    for r in child_refs(&top.nodes, c) {
                        b.grow(&below(top, boxes, r));
                    }
                    b
                }
            }
        }
        let count = top.nodes.len() / BVH_NODE_TEXELS as usize;
        for n in 0..count as u32 {
            for (s, r) in child_refs(&top.nodes, n).into_iter().enumerate() {
                if r != crate::bvh::gpu::BVH_EMPTY {
                    assert_eq!(child_box(&top.nodes, n, s), below(top, boxes, r));
                }
            }
        }
        let mut sorted = top.order.clone();
        sorted.sort();
        assert_eq!(sorted, (0..boxes.len() as u32).collect::<Vec<_>>());
    }

    #[test]
    fn a_refit_tree_bounds_the_moved_boxes() {
        for n in [1, 2, 5, 1000] {
            let a = boxes(n, 0.0);
            let amps = vec![2.0; n];
            let mut top = TopLevel::build(&a, &amps).unwrap();
            check(&top, &a);
            let b = boxes(n, 300.0);
            top.refit(&b, &amps);
            check(&top, &b);
            assert_eq!(
                top.scene_box.hi[0],
                b.iter().map(|x| x.hi[0]).fold(f32::MIN, f32::max)
            );
        }
    }
}
