//! A VkPipelineCache persisted between runs, so the second start does not compile the
//! shaders again (llvmpipe spends most of a cold start there).
//!
//! The file lives under `$XDG_CACHE_HOME/vkpick` (else `~/.cache/vkpick`); its name is a
//! key of the device (vendor, device id, driver version, pipelineCacheUUID) and of the
//! SPIR-V, so a driver update or a rebuilt shader starts afresh instead of feeding the
//! driver stale data. The file is our 16-byte header (magic, payload length, FNV-1a hash
//! of the payload) and the driver's data; anything that does not check out (truncated,
//! corrupt, another device's header) is ignored with a warning. Writes go to a temporary
//! file that is renamed over the old one, so a reader never sees half a file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkCall};
use crate::vulkan::device::DeviceShared;

const MAGIC: &[u8; 4] = b"VKPC";
const HEADER_BYTES: usize = 16;

/// FNV-1a, 64 bits: a content hash for keys and the corruption check (not cryptographic).
pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The cache folder: `$XDG_CACHE_HOME/vkpick` when that is an absolute path (the XDG base
/// directory rule), else `$HOME/.cache/vkpick`; none without either.
pub fn cache_dir(xdg_cache_home: Option<&str>, home: Option<&str>) -> Option<PathBuf> {
    match (xdg_cache_home, home) {
        (Some(x), _) if Path::new(x).is_absolute() => Some(Path::new(x).join("vkpick")),
        (_, Some(h)) if !h.is_empty() => Some(Path::new(h).join(".cache").join("vkpick")),
        _ => None,
    }
}

/// What identifies a device's pipeline cache data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceKey {
    pub vendor_id: u32,
    pub device_id: u32,
    pub driver_version: u32,
    pub uuid: [u8; 16],
}

/// The file name for this device and these shaders.
pub fn file_name(key: &DeviceKey, shader_hash: u64) -> String {
    let uuid: String = key.uuid.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "pipelines-{:04x}-{:04x}-{:08x}-{uuid}-{shader_hash:016x}.bin",
        key.vendor_id, key.device_id, key.driver_version
    )
}

/// Frames the driver's data with our header.
pub fn encode(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_BYTES + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(&fnv1a(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// The driver's data if the file checks out: our header, the hash, and the driver's own
/// header (VkPipelineCacheHeaderVersionOne) naming this device.
pub fn decode<'a>(file: &'a [u8], key: &DeviceKey) -> std::result::Result<&'a [u8], String> {
    if file.len() < HEADER_BYTES || &file[..4] != MAGIC {
        return Err("not a vkpick pipeline cache".to_owned());
    }
    let len = u32::from_le_bytes(file[4..8].try_into().unwrap_or_default()) as usize;
    let hash = u64::from_le_bytes(file[8..16].try_into().unwrap_or_default());
    let payload = &file[HEADER_BYTES..];
    if payload.len() != len {
        return Err(format!("truncated ({} of {len} bytes)", payload.len()));
    }
    if fnv1a(payload) != hash {
        return Err("checksum mismatch".to_owned());
    }
    // VkPipelineCacheHeaderVersionOne: length, version, vendor, device, uuid.
    if payload.len() < 32 {
        return Err("driver header missing".to_owned());
    }
    let word = |i: usize| u32::from_le_bytes(payload[i..i + 4].try_into().unwrap_or_default());
    if word(4) != 1
        || word(8) != key.vendor_id
        || word(12) != key.device_id
        || payload[16..32] != key.uuid
    {
        return Err("made by another device or driver".to_owned());
    }
    Ok(payload)
}

/// Writes `data` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, data: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    let result = (|| {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(data)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn warn(message: &str) {
    eprintln!("vkpick: warning: {message}");
}

/// A pipeline cache of one device, loaded from and saved to its file.
pub struct PipelineCache {
    device: Arc<DeviceShared>,
    pub raw: vk::PipelineCache,
    path: Option<PathBuf>,
    /// Whether usable data was loaded (the pipelines were compiled before).
    pub warm: bool,
}

impl PipelineCache {
    /// Opens the cache for `device` and shaders hashing to `shader_hash`. Problems with the
    /// file are warnings, never errors: the cache only saves time.
    pub fn open(device: &Arc<DeviceShared>, shader_hash: u64) -> Result<PipelineCache> {
        let dir = if std::env::var_os("VKPICK_NO_PIPELINE_CACHE").is_some() {
            None
        } else {
            cache_dir(
                std::env::var("XDG_CACHE_HOME").ok().as_deref(),
                std::env::var("HOME").ok().as_deref(),
            )
        };
        // SAFETY: the physical device handle belongs to the device's instance.
        let props = unsafe {
            device
                .instance
                .raw
                .get_physical_device_properties(device.physical.handle)
        };
        let key = DeviceKey {
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            driver_version: props.driver_version,
            uuid: props.pipeline_cache_uuid,
        };
        let path = dir.map(|d| d.join(file_name(&key, shader_hash)));
        let mut initial: Vec<u8> = Vec::new();
        if let Some(p) = &path {
            match std::fs::read(p) {
                Ok(file) => match decode(&file, &key) {
                    Ok(payload) => initial = payload.to_vec(),
                    Err(why) => warn(&format!(
                        "ignoring the pipeline cache {}: {why}",
                        p.display()
                    )),
                },
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => warn(&format!(
                    "cannot read the pipeline cache {}: {e}",
                    p.display()
                )),
            }
        }
        let create = |data: &[u8]| {
            let info = vk::PipelineCacheCreateInfo::default().initial_data(data);
            // SAFETY: valid create info; the driver checks the data's own header too.
            unsafe { device.raw.create_pipeline_cache(&info, None) }
        };
        let (raw, warm) = match create(&initial) {
            Ok(raw) => (raw, !initial.is_empty()),
            Err(_) if !initial.is_empty() => {
                warn("the driver refused the saved pipeline cache; starting empty");
                (create(&[]).call("vkCreatePipelineCache")?, false)
            }
            Err(e) => return Err(Error::vulkan("vkCreatePipelineCache", e)),
        };
        Ok(PipelineCache {
            device: device.clone(),
            raw,
            path,
            warm,
        })
    }

    /// Saves the cache's current data (after the pipelines were created). Failures are
    /// warnings.
    pub fn save(&self) {
        if self.warm {
            return; // nothing new was compiled
        }
        self.save_now();
    }

    /// Saves the cache's current data even when it was loaded warm (a pipeline made later
    /// than the others may be new to it).
    pub fn save_now(&self) {
        let Some(path) = &self.path else { return };
        // SAFETY: the cache belongs to this device and is not used concurrently here.
        match unsafe { self.device.raw.get_pipeline_cache_data(self.raw) } {
            Ok(data) if !data.is_empty() => {
                if let Err(e) = write_atomic(path, &encode(&data)) {
                    warn(&format!(
                        "cannot write the pipeline cache {}: {e}",
                        path.display()
                    ));
                }
            }
            Ok(_) => {}
            Err(e) => warn(&format!("cannot read back the pipeline cache: {e:?}")),
        }
    }
}

impl Drop for PipelineCache {
    fn drop(&mut self) {
        // SAFETY: pipelines created from the cache do not need it to stay alive.
        unsafe { self.device.raw.destroy_pipeline_cache(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key() -> DeviceKey {
        DeviceKey {
            vendor_id: 0x10005,
            device_id: 0,
            driver_version: 7,
            uuid: [3; 16],
        }
    }

    fn driver_payload(k: &DeviceKey) -> Vec<u8> {
        let mut p = Vec::new();
        p.extend_from_slice(&32u32.to_le_bytes());
        p.extend_from_slice(&1u32.to_le_bytes());
        p.extend_from_slice(&k.vendor_id.to_le_bytes());
        p.extend_from_slice(&k.device_id.to_le_bytes());
        p.extend_from_slice(&k.uuid);
        p.extend_from_slice(b"pipeline bytes");
        p
    }

    #[test]
    fn cache_dir_follows_xdg() {
        assert_eq!(
            cache_dir(Some("/x/cache"), Some("/home/u")),
            Some(PathBuf::from("/x/cache/vkpick"))
        );
        // A relative XDG_CACHE_HOME is invalid per the spec and ignored.
        assert_eq!(
            cache_dir(Some("rel"), Some("/home/u")),
            Some(PathBuf::from("/home/u/.cache/vkpick"))
        );
        assert_eq!(
            cache_dir(None, Some("/home/u")),
            Some(PathBuf::from("/home/u/.cache/vkpick"))
        );
        assert_eq!(cache_dir(None, None), None);
    }

    #[test]
    fn file_name_keys_device_and_shaders() {
        let a = file_name(&key(), 1);
        assert_ne!(a, file_name(&key(), 2));
        assert_ne!(
            a,
            file_name(
                &DeviceKey {
                    driver_version: 8,
                    ..key()
                },
                1
            )
        );
        assert_ne!(
            a,
            file_name(
                &DeviceKey {
                    uuid: [4; 16],
                    ..key()
                },
                1
            )
        );
    }

    #[test]
    fn round_trip_and_corruption_is_detected() {
        let k = key();
        let payload = driver_payload(&k);
        let file = encode(&payload);
        assert_eq!(decode(&file, &k).unwrap(), &payload[..]);
        let mut flipped = file.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert!(decode(&flipped, &k).unwrap_err().contains("checksum"));
        assert!(decode(&file[..file.len() - 3], &k)
            .unwrap_err()
            .contains("truncated"));
        assert!(decode(b"garbage", &k).is_err());
        let other = DeviceKey {
            device_id: 9,
            ..k.clone()
        };
        assert!(decode(&file, &other)
            .unwrap_err()
            .contains("another device"));
    }

    #[test]
    fn atomic_write_replaces_the_file() {
        let dir = std::env::temp_dir().join(format!("vkpick-cache-test-{}", std::process::id()));
        let path = dir.join("sub").join("c.bin");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        let leftovers = std::fs::read_dir(path.parent().unwrap()).unwrap().count();
        assert_eq!(leftovers, 1, "no temporary file is left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
