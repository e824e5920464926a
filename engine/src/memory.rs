//! Memory type choice: the preferred property flags first, then the required ones
//! (gpu-allocator's MemoryLocation idea), as a pure function.

use ash::vk;

/// Host-visible memory the GPU reads fast: device-local where the device has such memory
/// that the host can map (integrated GPUs, lavapipe, resizable BAR).
pub const PREFERRED: vk::MemoryPropertyFlags = vk::MemoryPropertyFlags::from_raw(
    vk::MemoryPropertyFlags::DEVICE_LOCAL.as_raw()
        | vk::MemoryPropertyFlags::HOST_VISIBLE.as_raw()
        | vk::MemoryPropertyFlags::HOST_COHERENT.as_raw(),
);

/// What every engine buffer needs: the host writes inputs and reads hits through a mapping.
pub const REQUIRED: vk::MemoryPropertyFlags = vk::MemoryPropertyFlags::from_raw(
    vk::MemoryPropertyFlags::HOST_VISIBLE.as_raw()
        | vk::MemoryPropertyFlags::HOST_COHERENT.as_raw(),
);

/// The property flags of each memory type of a device, in type index order.
pub fn type_flags(props: &vk::PhysicalDeviceMemoryProperties) -> Vec<vk::MemoryPropertyFlags> {
    props.memory_types[..props.memory_type_count as usize]
        .iter()
        .map(|t| t.property_flags)
        .collect()
}

/// The lowest memory type index allowed by `type_bits` (VkMemoryRequirements) that has all
/// of `preferred`, else the lowest that has all of `required`.
pub fn choose_memory_type(
    types: &[vk::MemoryPropertyFlags],
    type_bits: u32,
    preferred: vk::MemoryPropertyFlags,
    required: vk::MemoryPropertyFlags,
) -> Option<u32> {
    let find = |wanted: vk::MemoryPropertyFlags| {
        types
            .iter()
            .enumerate()
            .take(32)
            .find(|(i, flags)| type_bits & (1u32 << i) != 0 && flags.contains(wanted))
            .map(|(i, _)| i as u32)
    };
    find(preferred | required).or_else(|| find(required))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::MemoryPropertyFlags as M;

    #[test]
    fn preferred_flags_win_over_lower_index() {
        // A discrete GPU with resizable BAR: plain device-local, host memory, BAR memory.
        let types = [
            M::DEVICE_LOCAL,
            M::HOST_VISIBLE | M::HOST_COHERENT,
            PREFERRED,
        ];
        assert_eq!(
            choose_memory_type(&types, 0b111, PREFERRED, REQUIRED),
            Some(2)
        );
    }

    #[test]
    fn falls_back_to_required() {
        let types = [
            M::DEVICE_LOCAL,
            M::HOST_VISIBLE | M::HOST_COHERENT | M::HOST_CACHED,
        ];
        assert_eq!(
            choose_memory_type(&types, 0b11, PREFERRED, REQUIRED),
            Some(1)
        );
    }

    #[test]
    fn respects_type_bits() {
        let types = [PREFERRED, M::HOST_VISIBLE | M::HOST_COHERENT];
        assert_eq!(
            choose_memory_type(&types, 0b10, PREFERRED, REQUIRED),
            Some(1)
        );
        assert_eq!(choose_memory_type(&types, 0b00, PREFERRED, REQUIRED), None);
    }

    #[test]
    fn non_coherent_memory_is_not_chosen_when_coherence_is_required() {
        let types = [M::DEVICE_LOCAL | M::HOST_VISIBLE, M::DEVICE_LOCAL];
        assert_eq!(choose_memory_type(&types, 0b11, PREFERRED, REQUIRED), None);
        // A caller that accepts non-coherent memory gets it (and must flush/invalidate).
        assert_eq!(
            choose_memory_type(&types, 0b11, PREFERRED, M::HOST_VISIBLE),
            Some(0)
        );
    }

    #[test]
    fn lavapipe_single_type() {
        let types = [M::DEVICE_LOCAL | M::HOST_VISIBLE | M::HOST_COHERENT | M::HOST_CACHED];
        assert_eq!(
            choose_memory_type(&types, 0b1, PREFERRED, REQUIRED),
            Some(0)
        );
    }

    #[test]
    fn lowest_index_among_equals() {
        let types = [
            M::HOST_VISIBLE | M::HOST_COHERENT,
            M::HOST_VISIBLE | M::HOST_COHERENT,
        ];
        assert_eq!(
            choose_memory_type(&types, 0b11, PREFERRED, REQUIRED),
            Some(0)
        );
    }
}
