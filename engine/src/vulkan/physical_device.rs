//! What the engine learns about each physical device: the properties shown to the user
//! ([`DeviceInfo`]), the facts device selection ranks on, and the limits it sizes by.

use ash::vk;

use crate::error::{Result, VkCall};
use crate::vulkan::device_select::{self, Candidate, DeviceOverride, Selection};
use crate::vulkan::vulkan_instance::VulkanInstance;

/// A physical device as the user sees it in a device listing.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DeviceInfo {
    pub name: String,
    pub driver_name: String,
    pub driver_info: String,
    /// A VkPhysicalDeviceType value.
    pub device_type: u32,
    pub api_version: u32,
    pub vendor_id: u32,
    pub device_id: u32,
    pub max_storage_buffer_range: u64,
    pub max_memory_allocation_size: u64,
    /// Total size of the DEVICE_LOCAL memory heaps.
    pub device_local_heap_bytes: u64,
    pub max_compute_workgroup_invocations: u32,
    /// The device has DEVICE_LOCAL memory the host can map (unified memory, as on lavapipe
    /// and integrated GPUs, or a discrete GPU's resizable BAR): scene data is written in
    /// place rather than staged through a copy (unless VKPICK_FORCE_STAGED).
    pub device_local_mappable: bool,
    /// The device that selection picks.
    pub chosen: bool,
    /// Meets the engine's requirements (compute queue, Vulkan 1.2).
    pub suitable: bool,
    /// Why it was not chosen; empty for the chosen device.
    pub reject_reason: String,
}

/// Everything queried from one physical device.
#[derive(Clone)]
pub struct PhysicalDevice {
    pub handle: vk::PhysicalDevice,
    pub info: DeviceInfo,
    pub candidate: Candidate,
    pub queue_family: Option<u32>,
    pub limits: vk::PhysicalDeviceLimits,
    pub memory: vk::PhysicalDeviceMemoryProperties,
    pub max_memory_allocation_size: u64,
}

/// Queries every physical device and applies the selection rules to them.
pub fn enumerate(
    instance: &VulkanInstance,
    override_: &DeviceOverride,
) -> Result<(Vec<PhysicalDevice>, Selection)> {
    // SAFETY: plain query on a live instance.
    let handles =
        unsafe { instance.raw.enumerate_physical_devices() }.call("vkEnumeratePhysicalDevices")?;
    let mut devices: Vec<PhysicalDevice> = handles.iter().map(|&h| query(instance, h)).collect();
    let candidates: Vec<Candidate> = devices.iter().map(|d| d.candidate.clone()).collect();
    let selection = device_select::select(&candidates, override_);
    for (i, (device, verdict)) in devices.iter_mut().zip(&selection.verdicts).enumerate() {
        device.info.chosen = selection.chosen == Some(i);
        device.info.suitable = verdict.suitable;
        device.info.reject_reason = verdict.reject_reason.clone().unwrap_or_default();
    }
    Ok((devices, selection))
}

fn query(instance: &VulkanInstance, handle: vk::PhysicalDevice) -> PhysicalDevice {
    let raw = &instance.raw;
    // SAFETY: handle was enumerated from this instance.
    let basic = unsafe { raw.get_physical_device_properties(handle) };
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut maintenance3 = vk::PhysicalDeviceMaintenance3Properties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default();
    // Structs a device does not know may not be chained: driver properties are core in 1.2,
    // maintenance3 in 1.1 (the instance is 1.2, so properties2 itself is always there).
    if basic.api_version >= vk::API_VERSION_1_1 {
        props2 = props2.push_next(&mut maintenance3);
    }
    if basic.api_version >= vk::API_VERSION_1_2 {
        props2 = props2.push_next(&mut driver);
    }
    // SAFETY: props2 chains only structs this device's version supports.
    unsafe { raw.get_physical_device_properties2(handle, &mut props2) };
    let props = props2.properties;
    let text = |c: std::result::Result<&std::ffi::CStr, _>| {
        c.map(|s: &std::ffi::CStr| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let name = text(props.device_name_as_c_str());
    let driver_name = text(driver.driver_name_as_c_str());
    let driver_info = text(driver.driver_info_as_c_str());
    let max_memory_allocation_size = maintenance3.max_memory_allocation_size;

    // SAFETY: handle was enumerated from this instance.
    let families = unsafe { raw.get_physical_device_queue_family_properties(handle) };
    let flags: Vec<vk::QueueFlags> = families
        .iter()
        .filter(|f| f.queue_count > 0)
        .map(|f| f.queue_flags)
        .collect();
    // Map back to the real family index (families with no queues were filtered out).
    let real_index: Vec<u32> = (0..families.len() as u32)
        .filter(|&i| families[i as usize].queue_count > 0)
        .collect();
    let queue_family = device_select::choose_queue_family(&flags).map(|i| real_index[i as usize]);

    // SAFETY: handle was enumerated from this instance.
    let features = unsafe { raw.get_physical_device_features(handle) };
    // SAFETY: handle was enumerated from this instance.
    let memory = unsafe { raw.get_physical_device_memory_properties(handle) };
    let device_local_heap_bytes = memory.memory_heaps[..memory.memory_heap_count as usize]
        .iter()
        .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
        .map(|h| h.size)
        .sum();
    let device_local_mappable = memory.memory_types[..memory.memory_type_count as usize]
        .iter()
        .any(|t| {
            t.property_flags.contains(
                vk::MemoryPropertyFlags::DEVICE_LOCAL | vk::MemoryPropertyFlags::HOST_VISIBLE,
            )
        });

    let info = DeviceInfo {
        name: name.clone(),
        driver_name,
        driver_info,
        device_type: props.device_type.as_raw() as u32,
        api_version: props.api_version,
        vendor_id: props.vendor_id,
        device_id: props.device_id,
        max_storage_buffer_range: u64::from(props.limits.max_storage_buffer_range),
        max_memory_allocation_size,
        device_local_heap_bytes,
        max_compute_workgroup_invocations: props.limits.max_compute_work_group_invocations,
        device_local_mappable,
        chosen: false,
        suitable: false,
        reject_reason: String::new(),
    };
    PhysicalDevice {
        handle,
        candidate: Candidate {
            name,
            device_type: props.device_type,
            api_version: props.api_version,
            has_compute_queue: queue_family.is_some(),
            has_float64: features.shader_float64 == vk::TRUE,
        },
        info,
        queue_family,
        limits: props.limits,
        memory,
        max_memory_allocation_size,
    }
}
