//! `bounce devices`: every physical device the Vulkan loader reports, with what device
//! selection looks at, and which one `Context::new` would pick.

use super::options::ContextOptions;
use super::{Check, VkError, VkResult};
use ash::vk;

/// One physical device as `bounce devices` lists it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceListing {
    pub name: String,
    pub device_type: String,
    /// The driver's name and version string (VkPhysicalDeviceDriverProperties), or the
    /// raw driverVersion for a pre-1.2 device.
    pub driver: String,
    pub api_version: String,
    /// Most timestampValidBits of a graphics+compute queue family (0: no timestamps).
    pub timestamp_valid_bits: u32,
    pub timestamp_period_ns: f32,
    /// `Context::new` with the same options would use this device.
    pub picked: bool,
    /// Why it cannot be used, when it cannot.
    pub unusable: Option<String>,
}

/// Lists every physical device (no validation layer, no device created).
pub fn list_devices(opts: &ContextOptions) -> VkResult<Vec<DeviceListing>> {
    // SAFETY: loading the system Vulkan loader; its symbols are only used through ash.
    let entry = unsafe { ash::Entry::load() }.map_err(|e| VkError::Loader(e.to_string()))?;
    let app = vk::ApplicationInfo::default()
        .application_name(c"bounce")
        .api_version(vk::API_VERSION_1_2);
    let create = vk::InstanceCreateInfo::default().application_info(&app);
    // SAFETY: `create` and `app` live until the call returns.
    let instance = unsafe { entry.create_instance(&create, None) }.check("vkCreateInstance")?;
    let result = listings(&instance, opts);
    // SAFETY: nothing created from the instance outlives this call.
    unsafe { instance.destroy_instance(None) };
    result
}

/// The driver's name and version (VkPhysicalDeviceDriverProperties, e.g. "llvmpipe Mesa
/// 22.3.6 (LLVM 15.0.6)"), or the raw driverVersion for a pre-1.2 device.
pub(super) fn driver_string(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    props: &vk::PhysicalDeviceProperties,
) -> String {
    let v = props.api_version;
    let (major, minor) = (vk::api_version_major(v), vk::api_version_minor(v));
    if major > 1 || minor >= 2 {
        let mut drv = vk::PhysicalDeviceDriverProperties::default();
        let mut p2 = vk::PhysicalDeviceProperties2::default().push_next(&mut drv);
        // SAFETY: a Vulkan 1.2 device and instance; `drv` outlives the call.
        unsafe { instance.get_physical_device_properties2(pd, &mut p2) };
        let name = drv
            .driver_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned());
        let info = drv
            .driver_info_as_c_str()
            .map(|s| s.to_string_lossy().into_owned());
        format!("{} {}", name.unwrap_or_default(), info.unwrap_or_default())
            .trim()
            .to_owned()
    } else {
        format!("driverVersion {:#x}", props.driver_version)
    }
}

fn listings(instance: &ash::Instance, opts: &ContextOptions) -> VkResult<Vec<DeviceListing>> {
    let picked = pick_device(instance, opts).ok().map(|(pd, _, _)| pd);
    // SAFETY: valid instance.
    let devices =
        unsafe { instance.enumerate_physical_devices() }.check("vkEnumeratePhysicalDevices")?;
    let mut out = Vec::new();
    for pd in devices {
        // SAFETY: `pd` was enumerated from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let v = props.api_version;
        let (major, minor) = (vk::api_version_major(v), vk::api_version_minor(v));
        let driver = driver_string(instance, pd, &props);
        // SAFETY: valid physical device.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let bits = families
            .iter()
            .filter(|f| {
                f.queue_flags
                    .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
            })
            .map(|f| f.timestamp_valid_bits)
            .max();
        let unusable = if major == 1 && minor < 2 {
            Some("needs Vulkan 1.2".to_owned())
        } else if bits.is_none() {
            Some("no graphics+compute queue".to_owned())
        } else if bits == Some(0) {
            Some("no timestamps".to_owned())
        } else {
            None
        };
        out.push(DeviceListing {
            name: props
                .device_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|_| "<unnamed>".into()),
            device_type: device_type_name(props.device_type).to_owned(),
            driver,
            api_version: format!("{major}.{minor}.{}", vk::api_version_patch(v)),
            timestamp_valid_bits: bits.unwrap_or(0),
            timestamp_period_ns: props.limits.timestamp_period,
            picked: picked == Some(pd),
            unusable,
        });
    }
    Ok(out)
}

pub(super) fn device_type_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    }
}

pub(super) fn pick_device(
    instance: &ash::Instance,
    opts: &ContextOptions,
) -> VkResult<(vk::PhysicalDevice, vk::PhysicalDeviceProperties, u32)> {
    // SAFETY: valid instance.
    let devices =
        unsafe { instance.enumerate_physical_devices() }.check("vkEnumeratePhysicalDevices")?;
    if devices.is_empty() {
        return Err(VkError::NoDevice(
            " (install mesa-vulkan-drivers for the lavapipe CPU device)".into(),
        ));
    }
    let mut candidates = Vec::new();
    let mut names = Vec::new();
    for pd in devices {
        // SAFETY: `pd` was enumerated from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let name = props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        names.push(name.clone());
        if vk::api_version_minor(props.api_version) < 2
            && vk::api_version_major(props.api_version) == 1
        {
            continue;
        }
        if let Some(f) = &opts.device_filter {
            if !name.to_lowercase().contains(&f.to_lowercase()) {
                continue;
            }
        }
        // SAFETY: valid physical device.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let family = families.iter().position(|f| {
            f.queue_flags
                .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
                && f.timestamp_valid_bits > 0
        });
        let Some(family) = family else { continue };
        let rank = match props.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        };
        candidates.push((rank, pd, props, family as u32));
    }
    candidates.sort_by_key(|c| c.0);
    match candidates.into_iter().next() {
        Some((_, pd, props, family)) => Ok((pd, props, family)),
        None => Err(VkError::NoDevice(match &opts.device_filter {
            Some(f) => format!(
                " matching --device {f:?} with Vulkan 1.2, a graphics+compute queue and timestamps; devices present: {}",
                names.join(", ")
            ),
            None => format!(
                " with Vulkan 1.2, a graphics+compute queue and timestamps; devices present: {}",
                names.join(", ")
            ),
        })),
    }
}
