//! A compute pipeline (descriptor set layout, pipeline layout with a push-constant block,
//! pipeline from SPIR-V through the persistent pipeline cache, checked against the SPIR-V's
//! own bindings first) and the descriptor pools scenes draw from. Each acceleration
//! (accel/) makes its own pipeline with these.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkCall};
use crate::vulkan::device::DeviceShared;
use crate::vulkan::pipeline_cache::PipelineCache;
use crate::vulkan::spirv;

pub struct Pipeline {
    pub device: Arc<DeviceShared>,
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pub raw: vk::Pipeline,
    /// The descriptor type of each binding of the set layout (what a pool must hold).
    pub binding_types: Vec<vk::DescriptorType>,
}

impl Pipeline {
    /// A compute pipeline over one descriptor set of the given (binding, type) pairs and a
    /// push-constant block of `push_bytes`, through the persistent pipeline cache. The
    /// layout must be the one the SPIR-V declares (spirv::check_layout); a mismatch is
    /// refused before anything is created.
    pub fn compute(
        device: &Arc<DeviceShared>,
        cache: &PipelineCache,
        code: &[u32],
        bindings: &[(u32, vk::DescriptorType)],
        push_bytes: u32,
    ) -> Result<Arc<Pipeline>> {
        spirv::check_layout(code, bindings, push_bytes).map_err(|e| {
            Error::Panic(format!(
                "the pipeline layout does not match its SPIR-V: {e}"
            ))
        })?;
        let bindings: Vec<_> = bindings
            .iter()
            .map(|&(index, ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(index)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        // Fill the struct one handle at a time so Drop cleans up whatever was made.
        let mut pipeline = Pipeline {
            device: device.clone(),
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            raw: vk::Pipeline::null(),
            binding_types: bindings.iter().map(|b| b.descriptor_type).collect(),
        };
        let raw = &device.raw;
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create info for a live device.
        pipeline.set_layout = unsafe { raw.create_descriptor_set_layout(&info, None) }
            .call("vkCreateDescriptorSetLayout")?;

        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_bytes)];
        let set_layouts = [pipeline.set_layout];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(&ranges);
        // SAFETY: the set layout was just created.
        pipeline.layout =
            unsafe { raw.create_pipeline_layout(&info, None) }.call("vkCreatePipelineLayout")?;

        let info = vk::ShaderModuleCreateInfo::default().code(code);
        // SAFETY: code is aligned SPIR-V words checked by read_spv.
        let module =
            unsafe { raw.create_shader_module(&info, None) }.call("vkCreateShaderModule")?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let infos = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(pipeline.layout)];
        // SAFETY: module, layout and cache are live; the module may go once the pipeline
        // exists.
        let created = unsafe {
            let created = raw.create_compute_pipelines(cache.raw, &infos, None);
            raw.destroy_shader_module(module, None);
            created
        };
        pipeline.raw = created.map_err(|(_, e)| Error::vulkan("vkCreateComputePipelines", e))?[0];
        Ok(Arc::new(pipeline))
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: scenes hold an Arc to the pipeline, so no command buffer that uses it is
        // left; destroying null handles is a no-op.
        unsafe {
            self.device.raw.destroy_pipeline(self.raw, None);
            self.device.raw.destroy_pipeline_layout(self.layout, None);
            self.device
                .raw
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// A descriptor pool holding `count` sets of a pipeline's set layout.
pub struct DescriptorPool {
    device: Arc<DeviceShared>,
    raw: vk::DescriptorPool,
    pub sets: Vec<vk::DescriptorSet>,
}

impl DescriptorPool {
    pub fn new(pipeline: &Pipeline, count: u32) -> Result<DescriptorPool> {
        let device = &pipeline.device;
        // One descriptor per binding per set, pooled by type.
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for &ty in &pipeline.binding_types {
            match sizes.iter_mut().find(|s| s.ty == ty) {
                Some(s) => s.descriptor_count += count,
                None => sizes.push(
                    vk::DescriptorPoolSize::default()
                        .ty(ty)
                        .descriptor_count(count),
                ),
            }
        }
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(count)
            .pool_sizes(&sizes);
        // SAFETY: valid create info for a live device.
        let raw = unsafe { device.raw.create_descriptor_pool(&info, None) }
            .call("vkCreateDescriptorPool")?;
        let mut pool = DescriptorPool {
            device: device.clone(),
            raw,
            sets: Vec::new(),
        };
        let layouts = vec![pipeline.set_layout; count as usize];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(raw)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for exactly these sets; on error Drop destroys it.
        pool.sets = unsafe { device.raw.allocate_descriptor_sets(&alloc) }
            .call("vkAllocateDescriptorSets")?;
        Ok(pool)
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // SAFETY: owners wait for the GPU first; destroying the pool frees its sets.
        unsafe { self.device.raw.destroy_descriptor_pool(self.raw, None) };
    }
}
