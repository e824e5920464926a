//! The Vulkan loader and instance, with optional validation: VK_LAYER_KHRONOS_validation,
//! a VK_EXT_debug_utils messenger that prints and counts warnings and errors, and
//! synchronization validation through VK_EXT_validation_features when it is available.
//! Every message is also counted process-wide ([`messages_total`]), so those reported
//! while a device or an instance is destroyed, after its owner could be asked, are seen.

use std::ffi::{c_char, c_void, CStr};
use std::io::Write;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkCall};
use crate::vulkan::device_select::MIN_API_VERSION;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Validation warnings and errors reported to any instance of this process so far.
static TOTAL: AtomicU32 = AtomicU32::new(0);

/// Validation warnings and errors reported to any instance of this process so far,
/// including those of instances and devices already destroyed.
pub fn messages_total() -> u32 {
    TOTAL.load(Ordering::Relaxed)
}

pub struct VulkanInstance {
    /// Keeps libvulkan loaded; dropped after the instance (fields drop after Drop::drop).
    _entry: ash::Entry,
    pub raw: ash::Instance,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    /// Validation warnings and errors seen so far; the messenger's user data points here.
    messages: Arc<AtomicU32>,
}

impl VulkanInstance {
    pub fn new(validation: bool) -> Result<Arc<VulkanInstance>> {
        let entry = load_entry()?;
        let messages = Arc::new(AtomicU32::new(0));
        let wanted = if validation {
            validation_layer(&entry)?
        } else {
            Wanted::default()
        };
        let app = vk::ApplicationInfo::default()
            .application_name(c"vkpick")
            .engine_name(c"vkpick-engine")
            .api_version(MIN_API_VERSION);
        let mut messenger_info = messenger_create_info(&messages);
        let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);
        let mut create_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&wanted.layers)
            .enabled_extension_names(&wanted.extensions);
        if validation {
            // Chained as well as created below, so instance creation and destruction are
            // validated too.
            create_info = create_info.push_next(&mut messenger_info);
            if wanted.sync_validation {
                create_info = create_info.push_next(&mut features);
            }
        }
        // SAFETY: every pointer in create_info refers to locals that outlive this call;
        // the messenger's user data is the AtomicU32 kept alive by `messages`.
        let raw = match unsafe { entry.create_instance(&create_info, None) } {
            Ok(raw) => raw,
            // The loader found no Vulkan driver (ICD) at all: there is no device to use.
            Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => {
                return Err(Error::NoDevice(
                    "the Vulkan loader found no driver (no ICD is installed or \
                     VK_ICD_FILENAMES/VK_DRIVER_FILES point nowhere)"
                        .into(),
                ))
            }
            Err(e) => return Err(Error::vulkan("vkCreateInstance", e)),
        };
        let messenger = if validation {
            Some(create_messenger(&entry, &raw, &messages)?)
        } else {
            None
        };
        Ok(Arc::new(VulkanInstance {
            _entry: entry,
            raw,
            messenger,
            messages,
        }))
    }

    /// Validation warnings and errors reported so far (0 without validation).
    pub fn validation_messages(&self) -> u32 {
        self.messages.load(Ordering::Relaxed)
    }

    /// Whether the instance was made with the validation layer and its messenger.
    pub fn validation_enabled(&self) -> bool {
        self.messenger.is_some()
    }
}

impl Drop for VulkanInstance {
    fn drop(&mut self) {
        // SAFETY: every child object holds an Arc to this instance, so none is left; the
        // messenger goes before the instance that created it.
        unsafe {
            if let Some((loader, messenger)) = self.messenger.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}

/// Loads libvulkan and checks that its loader supports [`MIN_API_VERSION`].
fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading libvulkan runs its initialisers; the Vulkan loader is designed to
    // be dlopened, and the Entry keeps the library loaded for as long as it lives.
    let entry = unsafe { ash::Entry::load() }
        .map_err(|e| Error::NoDevice(format!("Vulkan loader libvulkan.so.1 not found: {e}")))?;
    // SAFETY: plain query through a loaded entry.
    let loader_version = unsafe { entry.try_enumerate_instance_version() }
        .call("vkEnumerateInstanceVersion")?
        .unwrap_or(vk::API_VERSION_1_0);
    if loader_version < MIN_API_VERSION {
        return Err(Error::NoDevice(format!(
            "the Vulkan loader supports only Vulkan {}.{}, at least 1.2 is needed",
            vk::api_version_major(loader_version),
            vk::api_version_minor(loader_version)
        )));
    }
    Ok(entry)
}

/// The layers and extensions an instance enables (static names), and whether
/// synchronization validation is among them.
#[derive(Default)]
struct Wanted {
    layers: Vec<*const c_char>,
    extensions: Vec<*const c_char>,
    sync_validation: bool,
}

/// What validation needs: the Khronos layer and VK_EXT_debug_utils (an error naming the
/// missing one), and VK_EXT_validation_features for synchronization validation when the
/// layer or the loader offers it.
fn validation_layer(entry: &ash::Entry) -> Result<Wanted> {
    // SAFETY: plain query through a loaded entry.
    let available = unsafe { entry.enumerate_instance_layer_properties() }
        .call("vkEnumerateInstanceLayerProperties")?;
    if !available
        .iter()
        .any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER))
    {
        return Err(Error::ValidationUnavailable(
            "validation was requested but VK_LAYER_KHRONOS_validation is not \
             installed (Debian: apt install vulkan-validationlayers)"
                .to_owned(),
        ));
    }
    let has = |name: &CStr| -> Result<bool> {
        // SAFETY: plain queries through a loaded entry.
        let global = unsafe { entry.enumerate_instance_extension_properties(None) }
            .call("vkEnumerateInstanceExtensionProperties")?;
        // SAFETY: as above; the layer name is NUL-terminated.
        let layer =
            unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
                .call("vkEnumerateInstanceExtensionProperties")?;
        Ok(global
            .iter()
            .chain(&layer)
            .any(|e| e.extension_name_as_c_str() == Ok(name)))
    };
    if !has(ash::ext::debug_utils::NAME)? {
        return Err(Error::ValidationUnavailable(
            "validation was requested but VK_EXT_debug_utils is not available, so \
             its messages could not be reported"
                .to_owned(),
        ));
    }
    let mut wanted = Wanted {
        layers: vec![VALIDATION_LAYER.as_ptr()],
        extensions: vec![ash::ext::debug_utils::NAME.as_ptr()],
        sync_validation: false,
    };
    if has(ash::ext::validation_features::NAME)? {
        wanted
            .extensions
            .push(ash::ext::validation_features::NAME.as_ptr());
        wanted.sync_validation = true;
    }
    Ok(wanted)
}

/// The messenger of an instance made with VK_EXT_debug_utils, counting into `messages`;
/// on a failure the instance is destroyed.
fn create_messenger(
    entry: &ash::Entry,
    raw: &ash::Instance,
    messages: &Arc<AtomicU32>,
) -> Result<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)> {
    let loader = ash::ext::debug_utils::Instance::new(entry, raw);
    let info = messenger_create_info(messages);
    // SAFETY: the instance was created with VK_EXT_debug_utils enabled.
    match unsafe { loader.create_debug_utils_messenger(&info, None) } {
        Ok(m) => Ok((loader, m)),
        Err(e) => {
            // SAFETY: nothing else was created from this instance yet.
            unsafe { raw.destroy_instance(None) };
            Err(Error::vulkan("vkCreateDebugUtilsMessengerEXT", e))
        }
    }
}

fn messenger_create_info(
    counter: &Arc<AtomicU32>,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_message))
        .user_data(Arc::as_ptr(counter) as *mut c_void)
}

/// Prints a validation message to stderr and counts it. Runs on whatever thread made the
/// Vulkan call, so it only touches the atomic counter; it must not unwind into C.
unsafe extern "system" fn on_message(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: user_data is the AtomicU32 that the VulkanInstance keeps alive for as long as the
    // messenger exists (set in messenger_create_info).
    if let Some(counter) = unsafe { (user_data as *const AtomicU32).as_ref() } {
        counter.fetch_add(1, Ordering::Relaxed);
    }
    TOTAL.fetch_add(1, Ordering::Relaxed);
    // SAFETY: the layer passes valid callback data (or null) for the duration of the call.
    let data = unsafe { data.as_ref() };
    let message = data
        .filter(|d| !d.p_message.is_null())
        // SAFETY: a non-null p_message is a NUL-terminated string owned by the caller.
        .map(|d| unsafe { CStr::from_ptr(d.p_message) }.to_string_lossy())
        .unwrap_or_default();
    // eprintln! would panic if stderr were closed; a lost message is better than an abort.
    let _ = writeln!(std::io::stderr(), "vkpick: validation: {message}");
    vk::FALSE
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messenger_counts_warnings_and_errors() {
        let instance = VulkanInstance::new(true).unwrap();
        assert!(instance.validation_enabled());
        let total = messages_total();
        let (loader, _) = instance.messenger.as_ref().unwrap();
        let data = vk::DebugUtilsMessengerCallbackDataEXT::default()
            .message(c"(expected: the engine's own test of its message counter)");
        let general = vk::DebugUtilsMessageTypeFlagsEXT::GENERAL;
        for severity in [
            vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        ] {
            // SAFETY: valid callback data for a live instance with debug utils enabled.
            unsafe { loader.submit_debug_utils_message(severity, general, &data) };
        }
        assert_eq!(instance.validation_messages(), 2);
        assert!(messages_total() >= total + 2);
    }

    #[test]
    fn no_messenger_without_validation() {
        let instance = VulkanInstance::new(false).unwrap();
        assert!(instance.messenger.is_none());
        assert!(!instance.validation_enabled());
        assert_eq!(instance.validation_messages(), 0);
    }
}
