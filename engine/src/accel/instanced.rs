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
//! Frames may go through screen-tile bins (accel::tiles) of the flattened soup, which the
//! engine then keeps on the device beside the meshes ([`WorldTiles`], for scenes of at most
//! tiles::MAX_TRIANGLES triangles flattened) and makes again on the host when the
//! instances move; the bins' answers are brute force's over that soup, as the traversal's
//! are. The tiles over their cap, and the views the bins do not take, are traversed.

use std::sync::Arc;
use std::time::Instant;

use ash::vk;

use super::brute::{self, Brute, Window};
use super::bvh::Traversed;
use super::tiles::{self, TileMode, TileScene, Tiles};
use super::{
    texel_write, Accel, Acceleration, BvhStats, Pipelines, SceneStats, Shader, TexelView, TEXEL,
};
use crate::batch::{Batch, BatchCast, Loaded};
use crate::bvh::gpu::{
    BvhDispatch, BVH_BINDING_INSTANCES, BVH_BINDING_NODES, BVH_BINDING_TOP, BVH_BINDING_TRIANGLES,
    INST_TEXELS,
};
use crate::bvh::layout::triangle_texels;
use crate::bvh::top::TopLevel;
use crate::bvh::{build_bvh, BuildConfig};
use crate::error::{Error, Result};
use crate::gpu_types::{Triangle, View, WORKGROUP_SIZE};
use crate::instances::{self, MeshBound, MeshInstance, Placement};
use crate::vulkan::memory::{Buffer, Location};
use crate::vulkan::pipeline::{DescriptorPool, Pipeline};

/// shaders/pick_bvh.comp compiled with INSTANCED: the two-level traversal, and brute force
/// over one instance's triangles (`brute = 1`, `instance`).
pub const INST: Shader = Shader::new(
    "pick_inst.comp.spv",
    include_bytes!(concat!(env!("VKPICK_SPIRV_DIR"), "/pick_inst.comp.spv")),
    &[
        (BVH_BINDING_NODES, TEXEL),
        (BVH_BINDING_TRIANGLES, TEXEL),
        (BVH_BINDING_INSTANCES, TEXEL),
        (BVH_BINDING_TOP, TEXEL),
    ],
);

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

/// The flattened soup's triangles with area, in order, as the tile shader reads them
/// (layout.rs's texels, the flattened index as original), and their largest |coordinate|
/// (the flat BVH's scene extent). Made per instance on the worker threads.
fn world_texels(meshes: &[Vec<Triangle>], instances: &[MeshInstance]) -> (Vec<[u32; 4]>, f32) {
    use rayon::prelude::*;
    let parts: Vec<(Vec<[u32; 4]>, f32)> = instances
        .par_iter()
        .map(|inst| {
            let mesh = &meshes[inst.mesh as usize];
            let world: Vec<Triangle> = mesh
                .iter()
                .map(|t| instances::world_triangle(&inst.world, t))
                .collect();
            let mut texels = Vec::with_capacity(3 * world.len());
            let mut extent = 0f32;
            for (j, t) in world.iter().enumerate() {
                if t.v0[3] == 0.0 {
                    continue; // no area: never hit, left out as the flat BVH leaves it out
                }
                for v in [t.v0, t.v1, t.v2] {
                    extent = extent.max(v[0].abs()).max(v[1].abs()).max(v[2].abs());
                }
                let mut tx = triangle_texels(&world, j as u32);
                tx[0][3] = inst.first_triangle + j as u32;
                texels.extend_from_slice(&tx);
            }
            (texels, extent)
        })
        .collect();
    let extent = parts.iter().map(|p| p.1).fold(0f32, f32::max);
    (parts.into_iter().flat_map(|p| p.0).collect(), extent)
}

/// The bins of an instanced scene: the flattened soup on the device (host-written) and the
/// meshes' local triangles it is made from. Nothing is made until the first frame that may
/// go through the bins, and a move only marks the soup stale, so making and moving a scene
/// cost no more than without the bins, and picks and rays never pay for the soup.
struct WorldTiles {
    mode: TileMode,
    meshes: Vec<Vec<Triangle>>,
    /// The flattened soup's size (its buffer holds that many triangles).
    total: u32,
    /// The soup and its bins, once a frame asked for them.
    made: Option<Binned>,
    /// The instances moved since the soup was made.
    stale: bool,
    /// While stale: the last view probed with the old soup, and whether the bins would
    /// take it (a frame comes in several batches).
    probe: Option<(View, bool)>,
    pipeline: Arc<Pipeline>,
}

/// The soup on the device and its bins.
struct Binned {
    tiles: Tiles,
    // Drop order: the view before the buffer.
    _view: TexelView,
    tris: Buffer,
}

/// Soups of at most this many triangles (3 MiB on the device) may be kept for the bins
/// even where meshes repeat.
const WORLD_TILES_SMALL: u32 = 1 << 16;

impl WorldTiles {
    /// None when the mode is never, or where keeping the soup would cost the memory that
    /// instancing saves: meshes that repeat (a soup over twice their triangles) in a soup
    /// over WORLD_TILES_SMALL triangles, or a soup over tiles::MAX_TRIANGLES. So device
    /// memory still grows with the instances, not with the triangles they repeat.
    fn new(
        tile_pipeline: &Arc<Pipeline>,
        meshes: &[&[Triangle]],
        total: u32,
    ) -> Result<Option<WorldTiles>> {
        let mode = TileMode::from_env()?;
        let unique: u64 = meshes.iter().map(|m| m.len() as u64).sum();
        let repeats = u64::from(total) > 2 * unique;
        if mode == TileMode::Never
            || total as usize > tiles::MAX_TRIANGLES
            || (repeats && total > WORLD_TILES_SMALL)
        {
            return Ok(None);
        }
        Ok(Some(WorldTiles {
            mode,
            meshes: meshes.iter().map(|m| m.to_vec()).collect(),
            total,
            made: None,
            stale: false,
            probe: None,
            pipeline: tile_pipeline.clone(),
        }))
    }

    /// The soup for `instances`, on the device, and its bins.
    fn make(&self, instances: &[MeshInstance]) -> Result<Binned> {
        let (texels, extent) = world_texels(&self.meshes, instances);
        let device = &self.pipeline.device;
        let capacity = (u64::from(self.total) * 3).max(3);
        let mut tris = Buffer::new(
            device,
            capacity * 16,
            vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
            Location::Upload,
            "flattened triangle buffer",
        )?;
        tris.write(0, &texels)?;
        let view = TexelView::new(device, &tris, 0, capacity, "flattened triangle buffer")?;
        let scene = TileScene::new(&texels, extent);
        let tiles = Tiles::new(&self.pipeline, scene, view.raw, self.mode)?;
        Ok(Binned {
            tiles,
            _view: view,
            tris,
        })
    }

    /// Whether the batch goes through the bins: the soup made at the first frame that may,
    /// and made again first when the instances moved since.
    fn take(
        &mut self,
        batch: &mut Batch,
        loaded: &Loaded<'_>,
        instances: &[MeshInstance],
    ) -> Result<bool> {
        if !tiles::may_bin(self.mode, loaded) {
            return Ok(false);
        }
        let made = match self.made.as_mut() {
            None => {
                self.stale = false;
                self.made.insert(self.make(instances)?)
            }
            Some(made) => made,
        };
        if self.stale {
            // Whether the bins would be taken hangs on how long the tiles' lists are,
            // which the soup of the last time tells well enough (and only speed hangs on
            // it): a view they would not serve is traversed without making the soup.
            let Some(view) = loaded.view else {
                return Ok(false);
            };
            let same = |v: &View| bytemuck::bytes_of(v) == bytemuck::bytes_of(view);
            let take = match &self.probe {
                Some((v, take)) if same(v) => *take,
                _ => made.tiles.would_take(view),
            };
            self.probe = Some((*view, take));
            if !take {
                return Ok(false);
            }
            let (texels, extent) = world_texels(&self.meshes, instances);
            batch.submitter.settle()?; // nothing in flight reads the old soup
            made.tris.write(0, &texels)?;
            made.tiles.set_scene(TileScene::new(&texels, extent));
            self.stale = false;
        }
        Tiles::take(Some(&mut made.tiles), batch, loaded)
    }

    fn moved(&mut self) {
        self.stale = self.made.is_some();
        self.probe = None;
    }

    fn set_mode(&mut self, mode: TileMode) {
        self.mode = mode;
        if let Some(made) = self.made.as_mut() {
            made.tiles.set_mode(mode);
        }
    }

    fn frames(&self) -> u64 {
        self.made.as_ref().map_or(0, |m| m.tiles.frames)
    }

    fn bytes(&self) -> u64 {
        self.made.as_ref().map_or(0, |m| m.tris.size())
    }
}

/// Every mesh's bottom level, one after another as the shader binds them.
struct BottomLevels {
    node_texels: Vec<[u32; 4]>,
    tri_texels: Vec<[u32; 4]>,
    records: Vec<MeshRecord>,
    max_stack: u32,
}

impl BottomLevels {
    /// Each mesh's bottom level over ALL its triangles: one without area locally may have
    /// area once placed (the zero-area rule is the shader's, on world vertices).
    fn build(meshes: &[&[Triangle]]) -> Result<BottomLevels> {
        let mut out = BottomLevels {
            node_texels: Vec::new(),
            tri_texels: Vec::new(),
            records: Vec::with_capacity(meshes.len()),
            max_stack: 0,
        };
        for mesh in meshes {
            let all: Vec<Triangle> = mesh
                .iter()
                .map(|t| Triangle {
                    v0: [t.v0[0], t.v0[1], t.v0[2], 1.0],
                    ..*t
                })
                .collect();
            let bvh = build_bvh(&all, &BuildConfig::default())?;
            out.max_stack = out.max_stack.max(bvh.max_stack);
            out.records.push(MeshRecord {
                node_base: (out.node_texels.len() / 8) as u32,
                tri_base: (out.tri_texels.len() / 3) as u32,
                count: mesh.len() as u32,
                bound: MeshBound::of(mesh),
                extent: bvh.scene_extent,
            });
            out.node_texels.extend_from_slice(&bvh.nodes);
            out.tri_texels.extend_from_slice(&bvh.triangles);
        }
        Ok(out)
    }
}

/// An instanced scene's device buffers and the texel views the shader reads them through.
/// Field order is drop order: the views go before the buffers they name.
struct Uploaded {
    /// In binding order: nodes, triangles, instance table, top level.
    views: [TexelView; 4],
    table: Buffer,
    top_nodes: Buffer,
    nodes: Buffer,
    tris: Buffer,
}

impl Uploaded {
    /// Uploads the bottom levels; the instance table (for `instances`) and the top level's
    /// nodes are allocated, written by [`Instanced::write`].
    fn new(
        pipeline: &Pipeline,
        batch: &mut Batch,
        bottom: &BottomLevels,
        instances: usize,
        top: &TopLevel,
    ) -> Result<Uploaded> {
        let device = &pipeline.device;
        let texel = vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let (node_texels, tri_texels) = (&bottom.node_texels, &bottom.tri_texels);
        let nodes = Buffer::with_data(
            device,
            node_texels,
            texel,
            &mut batch.submitter,
            "mesh node buffer",
        )?;
        let tris = Buffer::with_data(
            device,
            tri_texels,
            texel,
            &mut batch.submitter,
            "mesh triangle buffer",
        )?;
        let table_texels = instances as u64 * u64::from(INST_TEXELS);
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
        Ok(Uploaded {
            views,
            table,
            top_nodes,
            nodes,
            tris,
        })
    }

    /// Points `set` at the views.
    fn write_set(&self, batch: &mut Batch, set: vk::DescriptorSet) {
        let raw = self.views.each_ref().map(|v| [v.raw]);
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
    }
}

/// An instanced scene's two-level BVH on the device.
pub struct Instanced {
    meshes: Vec<MeshRecord>,
    instances: Vec<MeshInstance>,
    top: TopLevel,
    stats: BvhStats,
    exhaustive: u64,
    // Field order is drop order: the sets and views go before the buffers they name.
    world: Option<WorldTiles>,
    /// The traversal's push constants carry the top level's box.
    traversed: Traversed,
    _views: [TexelView; 4],
    table: Buffer,
    top_nodes: Buffer,
    nodes: Buffer,
    tris: Buffer,
}

impl Instanced {
    /// Casts with the instanced pipeline, frames through the tile pipeline's bins.
    pub fn new(
        pipelines: &Pipelines,
        batch: &mut Batch,
        meshes: &[&[Triangle]],
        instances: &[MeshInstance],
    ) -> Result<Instanced> {
        let (pipeline, tile_pipeline) = (&pipelines.inst()?, &pipelines.tiles);
        let total = instances::check(meshes, instances)?;
        let start = Instant::now();
        let bottom = BottomLevels::build(meshes)?;
        let worlds: Vec<[f64; 12]> = instances.iter().map(|i| i.world).collect();
        let placements = place_all(&bottom.records, instances, &worlds)?;
        let boxes: Vec<_> = placements.iter().map(|p| p.world_box).collect();
        let amps: Vec<_> = placements.iter().map(|p| p.amp).collect();
        let top = TopLevel::build(&boxes, &amps)?;
        let build_seconds = start.elapsed().as_secs_f64();

        let up = Uploaded::new(pipeline, batch, &bottom, instances.len(), &top)?;
        let descriptors = DescriptorPool::new(pipeline, 1)?;
        up.write_set(batch, descriptors.sets[0]);
        // After the placements: the same refusals come first.
        let world = WorldTiles::new(tile_pipeline, meshes, total)?;
        let (node_texels, tri_texels) = (bottom.node_texels.len(), bottom.tri_texels.len());
        let stats = BvhStats {
            build_seconds,
            nodes: (node_texels / 8 + top.nodes.len() / 8) as u64,
            triangles: (tri_texels / 3) as u64,
            device_bytes: 16 * (node_texels + tri_texels) as u64
                + up.table.size()
                + up.top_nodes.size(),
            max_stack: bottom.max_stack,
        };
        let mut scene = Instanced {
            meshes: bottom.records,
            instances: instances.to_vec(),
            top,
            stats,
            exhaustive: 0,
            world,
            traversed: Traversed::new(pipeline, descriptors, BvhDispatch::default()),
            _views: up.views,
            table: up.table,
            top_nodes: up.top_nodes,
            nodes: up.nodes,
            tris: up.tris,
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
        self.traversed.scene =
            BvhDispatch::scene(&self.top.scene_box, self.top.extent, self.top.root_amp);
        self.exhaustive = placements.iter().filter(|p| p.exhaustive()).count() as u64;
        Ok(())
    }

    /// Casts the HIT_RETRY rays of a batch again by brute force over every instance's
    /// triangles (one instance per dispatch, in brute.rs's chunks and submissions).
    fn retry(&mut self, cast: BatchCast<'_, '_>) -> Result<()> {
        // Window k: the triangles of table slot k, numbered one instance after another.
        let mut windows = Vec::with_capacity(self.top.order.len());
        let mut base = 0u32;
        for &i in &self.top.order {
            let count = self.meshes[self.instances[i as usize].mesh as usize].count;
            windows.push(Window { base, count });
            base += count;
        }
        let (meshes, instances, order) = (&self.meshes, &self.instances, &self.top.order);
        self.traversed
            .retry(cast, |traversed, batch, push, results| {
                let plan = brute::plan_batch(
                    push.count,
                    &windows,
                    brute::chunk_for(batch.limits.chunk_triangles, push.query, push.slots),
                    batch.limits.tests_per_submission,
                );
                let groups = [push.count.div_ceil(WORKGROUP_SIZE), 1];
                for submission in &plan {
                    batch.submitter.submit_and_wait(|rec| {
                        rec.bind(&traversed.pipeline, traversed.set());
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
            })
    }
}

impl Acceleration for Instanced {
    fn cast_batch(&mut self, mut cast: BatchCast<'_, '_>) -> Result<()> {
        let binned = match self.world.as_mut() {
            Some(w) => w.take(cast.batch, cast.loaded, &self.instances)?,
            None => false,
        };
        let bins = self
            .world
            .as_ref()
            .filter(|_| binned)
            .map(|w| &w.made.as_ref().expect("the soup was made").tiles);
        self.traversed.cast(bins, cast.reborrow())?;
        self.retry(cast)
    }

    fn stats(&self, triangles: u64) -> SceneStats {
        // The soup for the bins, once a frame made it.
        let soup = self.world.as_ref().map_or(0, WorldTiles::bytes);
        let stats = BvhStats {
            device_bytes: self.stats.device_bytes + soup,
            ..self.stats.clone()
        };
        SceneStats {
            accel: Accel::Bvh,
            triangles,
            device_bytes: stats.device_bytes,
            bvh: Some(stats),
            retried_rays: self.traversed.retried,
            tile_frames: self.world.as_ref().map_or(0, WorldTiles::frames),
            staged: self.nodes.staged() || self.tris.staged(),
            non_coherent: false,
            instances: self.instances.len() as u64,
            exhaustive_instances: self.exhaustive,
        }
    }

    fn set_max_iterations(&mut self, n: u32) {
        self.traversed.set_max_iterations(n);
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
        self.write(&placements)?;
        if let Some(w) = self.world.as_mut() {
            w.moved();
        }
        Ok(())
    }

    fn set_tile_mode(&mut self, mode: TileMode) {
        if let Some(w) = self.world.as_mut() {
            w.set_mode(mode);
        }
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
    fn cast_batch(&mut self, cast: BatchCast<'_, '_>) -> Result<()> {
        self.brute.cast_batch(cast)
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
