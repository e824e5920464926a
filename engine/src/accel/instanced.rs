//! Instanced scenes (docs/architecture.md, "Two-level BVH (instances)").
//!
//! [`Instanced`] (the BVH): every mesh stored once on the device with one bottom-level BVH
//! built once (nodes and leaf-ordered triangles, all meshes in one node and one triangle
//! buffer), an instance table and a top-level BVH over the instances' world boxes, cast by
//! the pick shader's INSTANCED variant ([`INST`]). Moving the instances
//! ([`Acceleration::set_instance_transforms`]) recomputes their placements, refits the top
//! level on the host and rewrites only the instance table and the top-level nodes, which
//! live in host-written memory; the meshes' data are never touched again. Rays the
//! traversal gives up on (HIT_RETRY) are cast again by brute force over each instance's
//! triangles, transformed in the shader exactly as the traversal transforms them.
//!
//! [`FlatInstances`] (`Accel::Brute`): the oracle, brute force over the flattened soup the
//! engine makes on the host (instances.rs), made again when the instances move.
//!
//! Screen-tile bins do not serve instanced scenes (frames are traversed, as TileMode::Never).

use std::sync::Arc;
use std::time::Instant;

use ash::vk;

use super::brute::{self, Brute, Window};
use super::bvh::{miss_record, recast, traversal};
use super::{texel_write, Accel, Acceleration, BvhStats, SceneStats, Shader, TexelView, BATCH};
use crate::batch::{Batch, Loaded};
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_INSTANCES, BVH_BINDING_NODES, BVH_BINDING_TOP, BVH_BINDING_TRIANGLES,
    BVH_MAX_ITERATIONS, INST_TEXELS,
};
use crate::bvh::top::TopLevel;
use crate::bvh::{build_bvh, BuildConfig};
use crate::error::{Error, Result};
use crate::gpu_types::{Hit, Triangle, WORKGROUP_SIZE};
use crate::instances::{self, MeshBound, MeshInstance, Placement};
use crate::memory::{Buffer, Location};
use crate::pipeline::{DescriptorPool, Pipeline};
use crate::query::Query;

/// shaders/pick_bvh.comp compiled with INSTANCED: the two-level traversal, and brute force
/// over one instance's triangles (`brute = 1`, `instance`).
pub const INST: Shader = Shader {
    name: "pick_inst.comp.spv",
    spirv: include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick_inst.comp.spv")),
    batch: BATCH,
    data: &[
        (BVH_BINDING_NODES, vk::DescriptorType::UNIFORM_TEXEL_BUFFER),
        (
            BVH_BINDING_TRIANGLES,
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        ),
        (
            BVH_BINDING_INSTANCES,
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        ),
        (BVH_BINDING_TOP, vk::DescriptorType::UNIFORM_TEXEL_BUFFER),
    ],
    push_bytes: size_of::<BvhDispatch>() as u32,
};

/// A mesh in the bound buffers.
#[derive(Debug, Clone, Copy)]
struct MeshRecord {
    node_base: u32,
    tri_base: u32,
    count: u32,
    bound: MeshBound,
    /// Largest |local coordinate| (E_l).
    extent: f32,
}

/// The placements of every instance for `worlds` (checked: the first bad one is refused).
fn place_all(
    meshes: &[MeshRecord],
    instances: &[MeshInstance],
    worlds: &[[f64; 12]],
) -> Result<Vec<Placement>> {
    instances
        .iter()
        .zip(worlds)
        .enumerate()
        .map(|(i, (inst, m))| instances::place(i, m, &meshes[inst.mesh as usize].bound))
        .collect()
}

fn check_worlds(instances: usize, worlds: &[[f64; 12]]) -> Result<()> {
    if worlds.len() != instances {
        return Err(Error::InvalidArgument(format!(
            "{} world matrices for {instances} instances",
            worlds.len()
        )));
    }
    Ok(())
}

fn double_texels(m: &[f64; 12]) -> [[u32; 4]; 6] {
    std::array::from_fn(|t| {
        let (a, b) = (m[2 * t].to_bits(), m[2 * t + 1].to_bits());
        [a as u32, (a >> 32) as u32, b as u32, (b >> 32) as u32]
    })
}

/// An instanced scene's two-level BVH on the device.
pub struct Instanced {
    meshes: Vec<MeshRecord>,
    instances: Vec<MeshInstance>,
    top: TopLevel,
    /// The scene fields of every dispatch's push constants (the top level's box).
    scene: BvhDispatch,
    max_iterations: u32,
    retried: u64,
    stats: BvhStats,
    exhaustive: u64,
    // Field order is drop order: the sets and views go before the buffers they name.
    descriptors: DescriptorPool,
    _views: [TexelView; 4],
    table: Buffer,
    top_nodes: Buffer,
    nodes: Buffer,
    tris: Buffer,
    pipeline: Arc<Pipeline>,
}

impl Instanced {
    pub fn new(
        pipeline: &Arc<Pipeline>,
        batch: &mut Batch,
        meshes: &[&[Triangle]],
        instances: &[MeshInstance],
    ) -> Result<Instanced> {
        instances::check(meshes, instances)?;
        let device = &pipeline.device;
        let start = Instant::now();
        // Each mesh's bottom level over ALL its triangles: one without area locally may
        // have area once placed (the zero-area rule is the shader's, on world vertices).
        let mut node_texels: Vec<[u32; 4]> = Vec::new();
        let mut tri_texels: Vec<[u32; 4]> = Vec::new();
        let mut records = Vec::with_capacity(meshes.len());
        let mut max_stack = 0;
        for mesh in meshes {
            let all: Vec<Triangle> = mesh
                .iter()
                .map(|t| Triangle {
                    v0: [t.v0[0], t.v0[1], t.v0[2], 1.0],
                    ..*t
                })
                .collect();
            let bvh = build_bvh(&all, &BuildConfig::default())?;
            max_stack = max_stack.max(bvh.max_stack);
            records.push(MeshRecord {
                node_base: (node_texels.len() / 8) as u32,
                tri_base: (tri_texels.len() / 3) as u32,
                count: mesh.len() as u32,
                bound: MeshBound::of(mesh),
                extent: bvh.scene_extent,
            });
            node_texels.extend_from_slice(&bvh.nodes);
            tri_texels.extend_from_slice(&bvh.triangles);
        }
        let worlds: Vec<[f64; 12]> = instances.iter().map(|i| i.world).collect();
        let placements = place_all(&records, instances, &worlds)?;
        let boxes: Vec<_> = placements.iter().map(|p| p.world_box).collect();
        let amps: Vec<_> = placements.iter().map(|p| p.amp).collect();
        let top = TopLevel::build(&boxes, &amps)?;
        let build_seconds = start.elapsed().as_secs_f64();

        let texel = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let nodes = Buffer::with_data(
            device,
            &node_texels,
            texel,
            &mut batch.submitter,
            "mesh node buffer",
        )?;
        let tris = Buffer::with_data(
            device,
            &tri_texels,
            texel,
            &mut batch.submitter,
            "mesh triangle buffer",
        )?;
        let table_texels = instances.len() as u64 * u64::from(INST_TEXELS);
        let table = Buffer::new(
            device,
            table_texels * 16,
            texel,
            Location::Upload,
            "instance table",
        )?;
        let top_nodes = Buffer::new(
            device,
            top.nodes.len() as u64 * 16,
            texel,
            Location::Upload,
            "top-level node buffer",
        )?;
        let views = [
            TexelView::new(
                device,
                &nodes,
                0,
                node_texels.len() as u64,
                "mesh node buffer",
            )?,
            TexelView::new(
                device,
                &tris,
                0,
                tri_texels.len() as u64,
                "mesh triangle buffer",
            )?,
            TexelView::new(device, &table, 0, table_texels, "instance table")?,
            TexelView::new(
                device,
                &top_nodes,
                0,
                top.nodes.len() as u64,
                "top-level node buffer",
            )?,
        ];
        let descriptors = DescriptorPool::new(pipeline, 1)?;
        let set = descriptors.sets[0];
        let raw = views.each_ref().map(|v| [v.raw]);
        batch.write_descriptors(
            set,
            &INST.batch,
            &[
                texel_write(set, BVH_BINDING_NODES, &raw[0]),
                texel_write(set, BVH_BINDING_TRIANGLES, &raw[1]),
                texel_write(set, BVH_BINDING_INSTANCES, &raw[2]),
                texel_write(set, BVH_BINDING_TOP, &raw[3]),
            ],
        );
        let static_bytes = 16 * (node_texels.len() + tri_texels.len()) as u64;
        let stats = BvhStats {
            build_seconds,
            nodes: (node_texels.len() / 8 + top.nodes.len() / 8) as u64,
            triangles: (tri_texels.len() / 3) as u64,
            device_bytes: static_bytes + table.size() + top_nodes.size(),
            max_stack,
        };
        let mut scene = Instanced {
            meshes: records,
            instances: instances.to_vec(),
            top,
            scene: BvhDispatch::default(),
            max_iterations: BVH_MAX_ITERATIONS,
            retried: 0,
            stats,
            exhaustive: 0,
            descriptors,
            _views: views,
            table,
            top_nodes,
            nodes,
            tris,
            pipeline: pipeline.clone(),
        };
        scene.write(&placements)?;
        Ok(scene)
    }

    /// Writes the instance table (in the top level's leaf order) and the top-level nodes
    /// for `placements`, and the push constants' scene box.
    fn write(&mut self, placements: &[Placement]) -> Result<()> {
        let mut table: Vec<[u32; 4]> =
            Vec::with_capacity(self.instances.len() * INST_TEXELS as usize);
        for &i in &self.top.order {
            let (inst, p) = (&self.instances[i as usize], &placements[i as usize]);
            let mesh = &self.meshes[inst.mesh as usize];
            table.extend_from_slice(&double_texels(&inst.world));
            table.extend_from_slice(&double_texels(&p.inverse));
            table.push([
                mesh.node_base,
                mesh.tri_base,
                inst.first_triangle,
                mesh.count,
            ]);
            table.push([mesh.extent, p.c0, p.c1, p.extent].map(f32::to_bits));
        }
        self.table.write(0, &table)?;
        self.top_nodes.write(0, &self.top.nodes)?;
        let b = &self.top.scene_box;
        self.scene = BvhDispatch {
            scene_extent: self.top.extent,
            root_amp: self.top.root_amp,
            scene_lo_x: b.lo[0],
            scene_lo_y: b.lo[1],
            scene_lo_z: b.lo[2],
            scene_hi_x: b.hi[0],
            scene_hi_y: b.hi[1],
            scene_hi_z: b.hi[2],
            ..BvhDispatch::default()
        };
        self.exhaustive = placements.iter().filter(|p| p.exhaustive()).count() as u64;
        Ok(())
    }

    /// Casts the HIT_RETRY rays of a batch again by brute force over every instance's
    /// triangles (one instance per dispatch, in brute.rs's chunks and submissions).
    fn retry(&mut self, batch: &mut Batch, loaded: &Loaded<'_>, out: &mut [Hit]) -> Result<()> {
        // Window k: the triangles of table slot k, numbered one instance after another.
        let mut windows = Vec::with_capacity(self.top.order.len());
        let mut base = 0u32;
        for &i in &self.top.order {
            let count = self.meshes[self.instances[i as usize].mesh as usize].count;
            windows.push(Window { base, count });
            base += count;
        }
        let set = self.descriptors.sets[0];
        let (pipeline, meshes, instances, order) = (
            &self.pipeline,
            &self.meshes,
            &self.instances,
            &self.top.order,
        );
        let retried = recast(&self.scene, batch, loaded, out, |batch, push, results| {
            let plan = brute::plan_batch(
                push.count,
                &windows,
                brute::chunk_for(batch.limits.chunk_triangles, push.query, push.slots),
                batch.limits.tests_per_submission,
            );
            let groups = [push.count.div_ceil(WORKGROUP_SIZE), 1];
            for submission in &plan {
                batch.submitter.submit_and_wait(|rec| {
                    rec.bind(pipeline, set);
                    for chunk in submission {
                        let k = chunk.window;
                        let mesh = &meshes[instances[order[k] as usize].mesh as usize];
                        let local = chunk.tri_begin - windows[k].base;
                        let push = BvhDispatch {
                            brute: 1,
                            tri_begin: mesh.tri_base + local,
                            tri_end: mesh.tri_base + local + (chunk.tri_end - chunk.tri_begin),
                            init: u32::from(chunk.init),
                            tri_base: 0,
                            instance: k as u32,
                            ..push
                        };
                        rec.dispatch(&push, groups);
                    }
                    Ok(())
                })?;
            }
            batch.read_hits(results)
        })?;
        self.retried += retried as u64;
        Ok(())
    }
}

impl Acceleration for Instanced {
    fn cast_batch(
        &mut self,
        batch: &mut Batch,
        loaded: &Loaded<'_>,
        out: &mut [Hit],
    ) -> Result<()> {
        let (push, groups) = traversal(&self.scene, self.max_iterations, loaded);
        let set = self.descriptors.sets[0];
        batch
            .submitter
            .submit_dispatch(&self.pipeline, set, &push, groups)?;
        if matches!(loaded.query, Query::Hits(_)) {
            batch.read_hits(out)?;
        } else {
            batch.read_hits_map(out, miss_record)?;
        }
        self.retry(batch, loaded, out)
    }

    fn stats(&self, triangles: u64) -> SceneStats {
        SceneStats {
            accel: Accel::Bvh,
            triangles,
            device_bytes: self.stats.device_bytes,
            bvh: Some(self.stats.clone()),
            retried_rays: self.retried,
            tile_frames: 0,
            staged: self.nodes.staged() || self.tris.staged(),
            non_coherent: false,
            instances: self.instances.len() as u64,
            exhaustive_instances: self.exhaustive,
        }
    }

    fn set_max_iterations(&mut self, n: u32) {
        self.max_iterations = n.clamp(1, BVH_MAX_ITERATIONS);
    }

    fn set_instance_transforms(&mut self, _batch: &mut Batch, worlds: &[[f64; 12]]) -> Result<()> {
        check_worlds(self.instances.len(), worlds)?;
        let placements = place_all(&self.meshes, &self.instances, worlds)?;
        for (inst, m) in self.instances.iter_mut().zip(worlds) {
            inst.world = *m;
        }
        let boxes: Vec<_> = placements.iter().map(|p| p.world_box).collect();
        let amps: Vec<_> = placements.iter().map(|p| p.amp).collect();
        self.top.refit(&boxes, &amps);
        self.write(&placements)
    }
}

/// `Accel::Brute` on an instanced scene: brute force over the flattened soup.
pub struct FlatInstances {
    meshes: Vec<Vec<Triangle>>,
    bounds: Vec<MeshBound>,
    instances: Vec<MeshInstance>,
    total: u32,
    brute: Brute,
    pipeline: Arc<Pipeline>,
}

impl FlatInstances {
    pub fn new(
        pipeline: &Arc<Pipeline>,
        batch: &mut Batch,
        meshes: &[&[Triangle]],
        instances: &[MeshInstance],
    ) -> Result<FlatInstances> {
        let total = instances::check(meshes, instances)?;
        let bounds: Vec<MeshBound> = meshes.iter().map(|m| MeshBound::of(m)).collect();
        // The same refusals as the BVH's, so both accelerations take the same scenes.
        for (i, inst) in instances.iter().enumerate() {
            instances::place(i, &inst.world, &bounds[inst.mesh as usize])?;
        }
        let soup = instances::flatten(meshes, instances, total);
        Ok(FlatInstances {
            meshes: meshes.iter().map(|m| m.to_vec()).collect(),
            bounds,
            instances: instances.to_vec(),
            total,
            brute: Brute::new(pipeline, batch, &soup)?,
            pipeline: pipeline.clone(),
        })
    }
}

impl Acceleration for FlatInstances {
    fn cast_batch(
        &mut self,
        batch: &mut Batch,
        loaded: &Loaded<'_>,
        out: &mut [Hit],
    ) -> Result<()> {
        self.brute.cast_batch(batch, loaded, out)
    }

    fn stats(&self, triangles: u64) -> SceneStats {
        SceneStats {
            instances: self.instances.len() as u64,
            ..self.brute.stats(triangles)
        }
    }

    fn set_instance_transforms(&mut self, batch: &mut Batch, worlds: &[[f64; 12]]) -> Result<()> {
        check_worlds(self.instances.len(), worlds)?;
        let mut moved = self.instances.clone();
        for (i, (inst, m)) in moved.iter_mut().zip(worlds).enumerate() {
            instances::place(i, m, &self.bounds[inst.mesh as usize])?;
            inst.world = *m;
        }
        let meshes: Vec<&[Triangle]> = self.meshes.iter().map(Vec::as_slice).collect();
        let soup = instances::flatten(&meshes, &moved, self.total);
        self.brute = Brute::new(&self.pipeline, batch, &soup)?;
        self.instances = moved;
        Ok(())
    }
}
