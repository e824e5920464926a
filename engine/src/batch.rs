//! The batch layer every acceleration casts through: the per-scene view, pixel, ray and
//! hit buffers, their capacity, the [`Submitter`] that records, submits and waits, and the
//! loop that splits a cast into batches of at most `capacity` rays. An acceleration
//! (accel/) only binds its data next to these buffers and records its dispatches for one
//! loaded batch.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_types::{
    Hit, Ray, View, MODE_FRAME, MODE_PIXELS, MODE_RAYS, QUERY_MAX_SLOTS, WORKGROUP_SIZE,
};
use crate::limits::Limits;
use crate::query::Query;
use crate::vulkan::device::DeviceShared;
use crate::vulkan::memory::{Buffer, Location};
use crate::vulkan::submit::Submitter;

/// Bytes per ray of the batch buffers: a pixel, a ray and a hit.
const PIXEL_BYTES: u64 = size_of::<[u32; 2]>() as u64;
const RAY_BYTES: u64 = size_of::<Ray>() as u64;
const HIT_BYTES: u64 = size_of::<Hit>() as u64;

/// What a cast reads its rays from.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    Pixels(&'a [[u32; 2]]),
    Frame { first: u32 },
    Rays(&'a [Ray]),
}

/// One loaded batch being cast, as [`Batch::cast`] hands it over: the batch's buffers,
/// the rays they hold, and where their answers go (`loaded.query.slots()` hits per ray).
pub struct BatchCast<'a, 'l> {
    pub batch: &'a mut Batch,
    pub loaded: &'a Loaded<'l>,
    pub out: &'a mut [Hit],
}

impl<'l> BatchCast<'_, 'l> {
    /// The same cast, borrowed for one step of several.
    pub fn reborrow(&mut self) -> BatchCast<'_, 'l> {
        BatchCast {
            batch: &mut *self.batch,
            loaded: self.loaded,
            out: &mut *self.out,
        }
    }
}

/// The rays of one batch, loaded into the batch buffers: `source`'s rays
/// `start .. start + count`, each answering `query` in `query.slots()` hits.
#[derive(Debug, Clone, Copy)]
pub struct Loaded<'a> {
    pub source: Source<'a>,
    pub start: usize,
    pub count: u32,
    /// The view's width (1 without a view): frame pixel k is (k % width, k / width).
    pub width: u32,
    /// The view of pixel rays (None for arbitrary rays).
    pub view: Option<&'a View>,
    pub query: Query,
}

impl Loaded<'_> {
    /// The shader mode (MODE_*) that reads these rays.
    pub fn mode(&self) -> u32 {
        match self.source {
            Source::Pixels(_) => MODE_PIXELS,
            Source::Frame { .. } => MODE_FRAME,
            Source::Rays(_) => MODE_RAYS,
        }
    }

    /// MODE_FRAME: the row-major index of the batch's first pixel (below 2^32, which
    /// check_frame ensures); 0 otherwise.
    pub fn first_pixel(&self) -> u32 {
        match self.source {
            Source::Frame { first } => first.wrapping_add(self.start as u32),
            _ => 0,
        }
    }
}

/// The descriptor bindings of the batch buffers in an acceleration's pipeline.
pub struct BatchBindings {
    pub view: u32,
    pub pixels: u32,
    pub rays: u32,
    pub hits: u32,
}

impl BatchBindings {
    /// The set-layout entries of the batch buffers, (binding, type): the view is a uniform
    /// buffer, the others storage buffers, as `Batch::write_descriptors` writes them.
    pub fn layout(&self) -> [(u32, vk::DescriptorType); 4] {
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        [
            (self.view, vk::DescriptorType::UNIFORM_BUFFER),
            (self.pixels, storage),
            (self.rays, storage),
            (self.hits, storage),
        ]
    }
}

pub struct Batch {
    /// Declared first so it drops first: it waits for a submission still running.
    pub submitter: Submitter,
    view: Buffer,
    pixels: Buffer,
    rays: Buffer,
    hits: Buffer,
    /// Rays per batch.
    pub capacity: u32,
    /// Hits the hit buffer holds: `capacity`, and at least one ray's QUERY_MAX_SLOTS.
    hit_capacity: u32,
    pub limits: Limits,
    device: Arc<DeviceShared>,
}

impl Batch {
    pub fn new(device: &Arc<DeviceShared>, limits: &Limits) -> Result<Batch> {
        let lim = &device.physical.limits;
        let capacity = [
            u64::from(limits.batch_rays),
            u64::from(lim.max_storage_buffer_range) / RAY_BYTES,
            u64::from(lim.max_compute_work_group_count[0]) * u64::from(WORKGROUP_SIZE),
        ]
        .into_iter()
        .min()
        .unwrap_or(1)
        .max(1) as u32;
        let cap = u64::from(capacity);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let upload = |size, usage, what| Buffer::new(device, size, usage, Location::Upload, what);
        let view = upload(
            size_of::<View>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            "view uniform buffer",
        )?;
        let pixels = upload(cap * PIXEL_BYTES, storage, "pixel buffer")?;
        let rays = upload(cap * RAY_BYTES, storage, "ray buffer")?;
        let hit_capacity = capacity.max(QUERY_MAX_SLOTS);
        let hits = Buffer::new(
            device,
            u64::from(hit_capacity) * HIT_BYTES,
            storage,
            Location::Readback,
            "hit buffer",
        )?;
        Ok(Batch {
            submitter: Submitter::new(device, limits.fence_timeout)?,
            view,
            pixels,
            rays,
            hits,
            capacity,
            hit_capacity,
            limits: limits.clone(),
            device: device.clone(),
        })
    }

    /// Whether the mapped batch buffers are non-coherent (flushed after host writes,
    /// invalidated before host reads).
    pub fn non_coherent(&self) -> bool {
        [&self.view, &self.pixels, &self.rays, &self.hits]
            .iter()
            .any(|b| b.non_coherent())
    }

    /// Device bytes of the batch buffers.
    pub fn bytes(&self) -> u64 {
        u64::from(self.capacity) * (PIXEL_BYTES + RAY_BYTES)
            + u64::from(self.hit_capacity) * HIT_BYTES
    }

    /// Rays per batch of a query: as many as the hit buffer has room for (at least one).
    pub fn rays_per_batch(&self, query: Query) -> u32 {
        (self.hit_capacity / query.slots()).clamp(1, self.capacity)
    }

    /// Writes descriptor set `set`: the batch buffers at `bindings`, plus `extra` (the
    /// acceleration's own data). The set must not be in use by the GPU.
    pub fn write_descriptors(
        &self,
        set: vk::DescriptorSet,
        bindings: &BatchBindings,
        extra: &[vk::WriteDescriptorSet<'_>],
    ) {
        let info = |b: &Buffer| {
            [vk::DescriptorBufferInfo::default()
                .buffer(b.raw)
                .offset(0)
                .range(b.size())]
        };
        let (view, pixels, rays, hits) = (
            info(&self.view),
            info(&self.pixels),
            info(&self.rays),
            info(&self.hits),
        );
        let mut writes: Vec<_> = bindings
            .layout()
            .iter()
            .zip([&view, &pixels, &rays, &hits])
            .map(|(&(binding, ty), buffer)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(ty)
                    .buffer_info(buffer)
            })
            .collect();
        writes.extend_from_slice(extra);
        // SAFETY: the set and buffers are live and the set is unused by the GPU (the
        // caller's promise); every range lies within its buffer.
        unsafe { self.device.raw.update_descriptor_sets(&writes, &[]) };
    }

    /// Casts every ray of `source` (hits.len() / query.slots() of them), as many at a
    /// time as the buffers hold: loads each batch's rays and has `cast_batch` write their
    /// answers, `query.slots()` hits per ray. Arguments must have been checked (checks.rs).
    pub fn cast<'a>(
        &mut self,
        view: Option<&'a View>,
        source: Source<'a>,
        query: Query,
        hits: &mut [Hit],
        mut cast_batch: impl FnMut(BatchCast<'_, '_>) -> Result<()>,
    ) -> Result<()> {
        // An earlier wait may have timed out; the GPU may still use the buffers.
        self.submitter.settle()?;
        if hits.is_empty() {
            return Ok(());
        }
        if let Some(view) = view {
            self.view.write(0, std::slice::from_ref(view))?;
        }
        let width = view.map_or(1, |v| v.size[0]);
        let slots = query.slots() as usize;
        let rays = hits.len() / slots;
        let per_batch = self.rays_per_batch(query) as usize;
        let mut start = 0usize;
        while start < rays {
            let n = per_batch.min(rays - start);
            match source {
                Source::Pixels(pixels) => self.pixels.write(0, &pixels[start..start + n])?,
                Source::Rays(rays) => self.rays.write(0, &rays[start..start + n])?,
                Source::Frame { .. } => {}
            }
            let loaded = Loaded {
                source,
                start,
                count: n as u32,
                width,
                view,
                query,
            };
            cast_batch(BatchCast {
                batch: &mut *self,
                loaded: &loaded,
                out: &mut hits[start * slots..(start + n) * slots],
            })?;
            start += n;
        }
        Ok(())
    }

    /// Loads the rays `selected` (indices into `loaded`) as a new batch, frame pixels as
    /// listed pixels, and returns the mode that reads them.
    pub fn load_selected(&mut self, loaded: &Loaded<'_>, selected: &[usize]) -> Result<u32> {
        self.submitter.settle()?;
        let start = loaded.start;
        match loaded.source {
            Source::Rays(rays) => {
                let list: Vec<Ray> = selected.iter().map(|&i| rays[start + i]).collect();
                self.rays.write(0, &list)?;
                Ok(MODE_RAYS)
            }
            Source::Pixels(pixels) => {
                let list: Vec<[u32; 2]> = selected.iter().map(|&i| pixels[start + i]).collect();
                self.pixels.write(0, &list)?;
                Ok(MODE_PIXELS)
            }
            Source::Frame { first } => {
                let w = u64::from(loaded.width);
                let list: Vec<[u32; 2]> = selected
                    .iter()
                    .map(|&i| {
                        let k = u64::from(first) + (start + i) as u64;
                        [(k % w) as u32, (k / w) as u32]
                    })
                    .collect();
                self.pixels.write(0, &list)?;
                Ok(MODE_PIXELS)
            }
        }
    }

    /// Copies the first `out.len()` hits of the last submission into `out`.
    pub fn read_hits(&self, out: &mut [Hit]) -> Result<()> {
        self.hits.read(out)
    }

    /// Like `read_hits`, passing each hit through `f` on the way.
    pub fn read_hits_map(&self, out: &mut [Hit], f: impl Fn(Hit) -> Hit) -> Result<()> {
        self.hits.read_map(out, f)
    }
}
