//! Which physical device and queue family to use, as pure functions over plain property
//! structs so the rules are unit-tested without a GPU (the shape of vk-bootstrap's
//! PhysicalDeviceSelector: every rejected device keeps the reason it was rejected).

use ash::vk;

/// The lowest Vulkan version the engine runs on.
pub const MIN_API_VERSION: u32 = vk::API_VERSION_1_2;

/// What selection needs to know about one physical device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Candidate {
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub has_compute_queue: bool,
    /// shaderFloat64: the triangle test recomputes edge functions that round to zero in
    /// double precision (shaders/shared/raytrace.h).
    pub has_float64: bool,
}

/// How the user constrains the choice.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum DeviceOverride {
    /// The best-ranked suitable device.
    #[default]
    Automatic,
    /// The device with this index in enumeration order.
    Index(u32),
    /// The best-ranked suitable device whose name contains this (case-insensitive).
    Name(String),
}

/// The verdict on one candidate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Verdict {
    /// Meets the engine's requirements (compute queue, Vulkan 1.2), whatever the override.
    pub suitable: bool,
    /// Why it was not chosen; `None` for the chosen device.
    pub reject_reason: Option<String>,
}

/// The outcome of [`select`]: one verdict per candidate, in candidate order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Selection {
    pub chosen: Option<usize>,
    pub verdicts: Vec<Verdict>,
    /// When nothing was chosen and the reason is not one device's (an index out of range).
    pub note: Option<String>,
}

impl Selection {
    /// Why no device was chosen, naming each device's reason, for `Error::NoDevice`.
    pub fn failure_message(&self, candidates: &[Candidate]) -> String {
        if candidates.is_empty() {
            return "the Vulkan loader reports no physical devices".to_owned();
        }
        let mut parts: Vec<String> = Vec::new();
        if let Some(note) = &self.note {
            parts.push(note.clone());
        }
        for (i, (c, v)) in candidates.iter().zip(&self.verdicts).enumerate() {
            let reason = v.reject_reason.as_deref().unwrap_or("chosen");
            parts.push(format!("device {i} \"{}\": {reason}", c.name));
        }
        parts.join("; ")
    }
}

/// Rank of a device type: higher is preferred.
pub fn type_rank(device_type: vk::PhysicalDeviceType) -> u32 {
    match device_type {
        vk::PhysicalDeviceType::DISCRETE_GPU => 4,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 1,
        _ => 0,
    }
}

/// Why a candidate cannot run the engine at all, if it cannot.
pub fn unsuitable_reason(c: &Candidate) -> Option<String> {
    let mut reasons = Vec::new();
    if !c.has_compute_queue {
        reasons.push("no compute queue family".to_owned());
    }
    if !c.has_float64 {
        reasons.push(
            "no 64-bit floats in shaders (shaderFloat64), which the exact triangle test needs"
                .to_owned(),
        );
    }
    if c.api_version < MIN_API_VERSION {
        reasons.push(format!(
            "supports Vulkan {}.{}, at least 1.2 is needed",
            vk::api_version_major(c.api_version),
            vk::api_version_minor(c.api_version)
        ));
    }
    (!reasons.is_empty()).then(|| reasons.join(" and "))
}

/// Picks a device: discrete > integrated > virtual > CPU > other, the first in
/// enumeration order among equals, restricted by the override.
pub fn select(candidates: &[Candidate], override_: &DeviceOverride) -> Selection {
    let base: Vec<Option<String>> = candidates.iter().map(unsuitable_reason).collect();
    let mut verdicts: Vec<Verdict> = base
        .iter()
        .map(|reason| Verdict {
            suitable: reason.is_none(),
            reject_reason: reason.clone(),
        })
        .collect();
    let mut note = None;

    // Candidates the override admits.
    let admitted = |i: usize| -> bool {
        match override_ {
            DeviceOverride::Automatic => true,
            DeviceOverride::Index(index) => i == *index as usize,
            DeviceOverride::Name(name) => candidates[i]
                .name
                .to_lowercase()
                .contains(&name.to_lowercase()),
        }
    };
    let override_reason = match override_ {
        DeviceOverride::Automatic => None,
        DeviceOverride::Index(index) => Some(format!("not device index {index}")),
        DeviceOverride::Name(name) => Some(format!("name does not contain \"{name}\"")),
    };
    for (i, verdict) in verdicts.iter_mut().enumerate() {
        if verdict.suitable && !admitted(i) {
            verdict.reject_reason = override_reason.clone();
        }
    }
    if let DeviceOverride::Index(index) = override_ {
        if *index as usize >= candidates.len() {
            note = Some(format!(
                "device index {index} is out of range ({} devices)",
                candidates.len()
            ));
        }
    }
    if let DeviceOverride::Name(name) = override_ {
        if !(0..candidates.len()).any(admitted) {
            note = Some(format!("no device name contains \"{name}\""));
        }
    }

    let chosen = (0..candidates.len())
        .filter(|&i| base[i].is_none() && admitted(i))
        // max_by_key returns the last maximum; reversing keeps the first in enumeration order.
        .rev()
        .max_by_key(|&i| type_rank(candidates[i].device_type));
    if let Some(c) = chosen {
        verdicts[c].reject_reason = None;
        for (i, verdict) in verdicts.iter_mut().enumerate() {
            if i != c && verdict.reject_reason.is_none() {
                verdict.reject_reason = Some(format!("ranked below \"{}\"", candidates[c].name));
            }
        }
    }
    Selection {
        chosen,
        verdicts,
        note,
    }
}

/// The queue family to use: a compute-only family (no graphics, often an async compute
/// engine) when there is one, else any family with compute.
pub fn choose_queue_family(families: &[vk::QueueFlags]) -> Option<u32> {
    let compute_only = families
        .iter()
        .position(|f| f.contains(vk::QueueFlags::COMPUTE) && !f.contains(vk::QueueFlags::GRAPHICS));
    compute_only
        .or_else(|| {
            families
                .iter()
                .position(|f| f.contains(vk::QueueFlags::COMPUTE))
        })
        .map(|i| i as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(name: &str, device_type: vk::PhysicalDeviceType) -> Candidate {
        Candidate {
            name: name.to_owned(),
            device_type,
            api_version: vk::API_VERSION_1_3,
            has_compute_queue: true,
            has_float64: true,
        }
    }

    fn devices() -> Vec<Candidate> {
        vec![
            cand("llvmpipe (LLVM 15)", vk::PhysicalDeviceType::CPU),
            cand("Intel UHD 770", vk::PhysicalDeviceType::INTEGRATED_GPU),
            cand("NVIDIA RTX 4090", vk::PhysicalDeviceType::DISCRETE_GPU),
            cand("virtio-gpu", vk::PhysicalDeviceType::VIRTUAL_GPU),
            cand("mystery", vk::PhysicalDeviceType::OTHER),
        ]
    }

    #[test]
    fn ranking_prefers_discrete_then_integrated_virtual_cpu_other() {
        let mut d = devices();
        assert_eq!(select(&d, &DeviceOverride::Automatic).chosen, Some(2));
        d.remove(2);
        assert_eq!(select(&d, &DeviceOverride::Automatic).chosen, Some(1));
        d.remove(1);
        assert_eq!(select(&d, &DeviceOverride::Automatic).chosen, Some(1));
        d.remove(1);
        assert_eq!(select(&d, &DeviceOverride::Automatic).chosen, Some(0));
        d.remove(0);
        assert_eq!(select(&d, &DeviceOverride::Automatic).chosen, Some(0));
    }

    #[test]
    fn equal_rank_keeps_enumeration_order() {
        let d = vec![
            cand("gpu a", vk::PhysicalDeviceType::DISCRETE_GPU),
            cand("gpu b", vk::PhysicalDeviceType::DISCRETE_GPU),
        ];
        let s = select(&d, &DeviceOverride::Automatic);
        assert_eq!(s.chosen, Some(0));
        assert_eq!(
            s.verdicts[1].reject_reason.as_deref(),
            Some("ranked below \"gpu a\"")
        );
        assert!(s.verdicts[1].suitable);
    }

    #[test]
    fn unsuitable_devices_are_skipped_with_reasons() {
        let mut d = devices();
        d[2].has_compute_queue = false;
        d[1].api_version = vk::API_VERSION_1_1;
        let s = select(&d, &DeviceOverride::Automatic);
        assert_eq!(s.chosen, Some(3));
        assert!(!s.verdicts[2].suitable);
        assert_eq!(
            s.verdicts[2].reject_reason.as_deref(),
            Some("no compute queue family")
        );
        assert_eq!(
            s.verdicts[1].reject_reason.as_deref(),
            Some("supports Vulkan 1.1, at least 1.2 is needed")
        );
        assert_eq!(s.verdicts[3].reject_reason, None);
    }

    #[test]
    fn both_reasons_are_reported() {
        let mut c = cand("old", vk::PhysicalDeviceType::DISCRETE_GPU);
        c.has_compute_queue = false;
        c.api_version = vk::API_VERSION_1_0;
        assert_eq!(
            unsuitable_reason(&c).as_deref(),
            Some("no compute queue family and supports Vulkan 1.0, at least 1.2 is needed")
        );
        let s = select(&[c.clone()], &DeviceOverride::Automatic);
        assert_eq!(s.chosen, None);
        assert!(s
            .failure_message(&[c])
            .contains("device 0 \"old\": no compute queue"));
        let mut c = cand("no fp64", vk::PhysicalDeviceType::DISCRETE_GPU);
        c.has_float64 = false;
        assert_eq!(
            unsuitable_reason(&c).as_deref(),
            Some(
                "no 64-bit floats in shaders (shaderFloat64), which the exact triangle test needs"
            )
        );
    }

    #[test]
    fn index_override_takes_that_device() {
        let d = devices();
        let s = select(&d, &DeviceOverride::Index(0));
        assert_eq!(s.chosen, Some(0));
        assert_eq!(
            s.verdicts[2].reject_reason.as_deref(),
            Some("not device index 0")
        );
    }

    #[test]
    fn index_override_out_of_range_or_unsuitable_chooses_nothing() {
        let mut d = devices();
        let s = select(&d, &DeviceOverride::Index(7));
        assert_eq!(s.chosen, None);
        assert!(s
            .failure_message(&d)
            .starts_with("device index 7 is out of range (5 devices)"));
        d[0].has_compute_queue = false;
        let s = select(&d, &DeviceOverride::Index(0));
        assert_eq!(s.chosen, None);
        assert_eq!(
            s.verdicts[0].reject_reason.as_deref(),
            Some("no compute queue family")
        );
    }

    #[test]
    fn name_override_is_a_case_insensitive_substring() {
        let d = devices();
        assert_eq!(
            select(&d, &DeviceOverride::Name("LLVMPIPE".into())).chosen,
            Some(0)
        );
        assert_eq!(
            select(&d, &DeviceOverride::Name("uhd".into())).chosen,
            Some(1)
        );
        let s = select(&d, &DeviceOverride::Name("radeon".into()));
        assert_eq!(s.chosen, None);
        assert_eq!(
            s.verdicts[0].reject_reason.as_deref(),
            Some("name does not contain \"radeon\"")
        );
        assert!(s
            .failure_message(&d)
            .starts_with("no device name contains \"radeon\""));
    }

    #[test]
    fn name_override_ranks_among_matches() {
        let d = vec![
            cand("Vendor CPU", vk::PhysicalDeviceType::CPU),
            cand("Vendor GPU", vk::PhysicalDeviceType::DISCRETE_GPU),
            cand("Other GPU", vk::PhysicalDeviceType::DISCRETE_GPU),
        ];
        assert_eq!(
            select(&d, &DeviceOverride::Name("vendor".into())).chosen,
            Some(1)
        );
    }

    #[test]
    fn no_devices() {
        let s = select(&[], &DeviceOverride::Automatic);
        assert_eq!(s.chosen, None);
        assert_eq!(
            s.failure_message(&[]),
            "the Vulkan loader reports no physical devices"
        );
    }

    #[test]
    fn queue_family_prefers_compute_only() {
        use vk::QueueFlags as Q;
        assert_eq!(
            choose_queue_family(&[
                Q::GRAPHICS | Q::COMPUTE | Q::TRANSFER,
                Q::TRANSFER,
                Q::COMPUTE | Q::TRANSFER
            ]),
            Some(2)
        );
        assert_eq!(
            choose_queue_family(&[Q::TRANSFER, Q::GRAPHICS | Q::COMPUTE]),
            Some(1)
        );
        assert_eq!(choose_queue_family(&[Q::GRAPHICS, Q::TRANSFER]), None);
        assert_eq!(choose_queue_family(&[]), None);
    }
}
