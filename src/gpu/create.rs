//! Creating a `Context`: the instance (with the validation layer and its debug messenger,
//! which counts what it logs), the physical device (`devices::pick_device`), the logical
//! device and queue, the allocator and the command pool. A failure half-way destroys what
//! was made.

use super::context::{MessageCounts, ObjectCounts, VALIDATION_LAYER};
use super::devices::{device_type_name, pick_device};
use super::fault::FailAfter;
use super::options::{ContextOptions, DEFAULT_FENCE_TIMEOUT};
use super::{Check, Context, DeviceInfo, VkError, VkResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_void, CStr};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

impl Context {
    pub fn new(opts: &ContextOptions) -> VkResult<Context> {
        // SAFETY: loading the system Vulkan loader; its symbols are only used through ash.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| VkError::Loader(e.to_string()))?;

        let mut layers = Vec::new();
        if opts.validation {
            // SAFETY: plain enumeration call on a loaded entry.
            let available = unsafe { entry.enumerate_instance_layer_properties() }
                .check("vkEnumerateInstanceLayerProperties")?;
            let found = available
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
            if !found {
                return Err(VkError::Unsupported(
                    "BOUNCE_VALIDATION=1 but VK_LAYER_KHRONOS_validation is not installed \
                     (apt-get install vulkan-validationlayers)"
                        .into(),
                ));
            }
            layers.push(VALIDATION_LAYER.as_ptr());
        }
        let mut extensions = opts.surface_extensions.clone();
        if opts.validation {
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let app = vk::ApplicationInfo::default()
            .application_name(c"bounce")
            .engine_name(c"bounce")
            .api_version(vk::API_VERSION_1_2);
        let enables = [
            vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION,
            vk::ValidationFeatureEnableEXT::BEST_PRACTICES,
        ];
        // Best-practices is informational noise on lavapipe; keep only sync validation.
        let enables = &enables[..1];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(enables);
        let severity = vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
            | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING;
        let types = vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
            | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
            | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE;
        let counts = Arc::new(MessageCounts::default());
        let counts_ptr = Arc::as_ptr(&counts) as *mut c_void;
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(severity)
            .message_type(types)
            .pfn_user_callback(Some(debug_callback))
            .user_data(counts_ptr);
        let mut create = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if opts.validation {
            // Chained so that messages from vkCreateInstance/vkDestroyInstance are counted too.
            create = create
                .push_next(&mut features)
                .push_next(&mut messenger_info);
        }
        // SAFETY: every pointer in `create` refers to locals that live until the call returns.
        let instance = match unsafe { entry.create_instance(&create, None) } {
            Ok(i) => i,
            Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => {
                return Err(VkError::NoDevice(
                    ": the Vulkan loader found no driver (install mesa-vulkan-drivers for the \
                     lavapipe CPU device, or a GPU driver)"
                        .into(),
                ))
            }
            Err(e) => {
                return Err(VkError::Call {
                    call: "vkCreateInstance",
                    result: e,
                })
            }
        };

        let debug = if opts.validation {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(severity)
                .message_type(types)
                .pfn_user_callback(Some(debug_callback))
                .user_data(counts_ptr);
            // SAFETY: the instance is valid; `counts` outlives the messenger (see Drop).
            let m = unsafe { loader.create_debug_utils_messenger(&info, None) };
            match m {
                Ok(m) => Some((loader, m)),
                Err(e) => {
                    // SAFETY: nothing else was created from the instance yet.
                    unsafe { instance.destroy_instance(None) };
                    return Err(VkError::Call {
                        call: "vkCreateDebugUtilsMessengerEXT",
                        result: e,
                    });
                }
            }
        } else {
            None
        };

        let mut ctx_partial = Partial {
            instance: Some(instance),
            debug,
        };
        let instance = ctx_partial.instance.as_ref().unwrap().clone();
        let (physical, props, queue_family) = pick_device(&instance, opts)?;

        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut device_exts = Vec::new();
        if !opts.surface_extensions.is_empty() {
            device_exts.push(ash::khr::swapchain::NAME.as_ptr());
        }
        let features = vk::PhysicalDeviceFeatures::default();
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&device_exts)
            .enabled_features(&features);
        // SAFETY: the physical device came from this instance; the create info is valid.
        let device = unsafe { instance.create_device(physical, &device_info, None) }
            .check("vkCreateDevice")?;
        // SAFETY: family `queue_family` with one queue was requested above.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };

        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device.
                unsafe { device.destroy_device(None) };
                return Err(e.into());
            }
        };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create info.
        let command_pool =
            unsafe { device.create_command_pool(&pool_info, None) }.check("vkCreateCommandPool")?;

        let name = props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|_| "<unnamed>".into());
        let info = DeviceInfo {
            name,
            device_type: device_type_name(props.device_type).into(),
            api_version: format!(
                "{}.{}.{}",
                vk::api_version_major(props.api_version),
                vk::api_version_minor(props.api_version),
                vk::api_version_patch(props.api_version)
            ),
            driver_version: props.driver_version,
            driver: super::devices::driver_string(&instance, physical, &props),
            timestamp_period_ns: props.limits.timestamp_period,
            timestamp_valid_bits: 0, // filled below
            max_image_dimension_2d: props.limits.max_image_dimension2_d,
            max_color_attachments: props.limits.max_color_attachments,
        };
        // SAFETY: valid physical device.
        let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
        let mut info = info;
        info.timestamp_valid_bits = families[queue_family as usize].timestamp_valid_bits;

        let (instance, debug) = ctx_partial.take();
        Ok(Context {
            entry,
            instance,
            debug,
            counts,
            physical,
            device,
            queue,
            queue_family,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            command_pool,
            submit_slot: Mutex::new(None),
            limits: props.limits,
            objects: ObjectCounts::default(),
            set_layouts: Mutex::default(),
            pipeline_layouts: Mutex::default(),
            compute_memo: Mutex::default(),
            fail_alloc: Mutex::new(opts.fail_alloc_after.map(|n| FailAfter { from: 0, n })),
            fail_object: Mutex::new(opts.fail_object_after.map(|n| FailAfter { from: 0, n })),
            fence_timeout: opts.fence_timeout.unwrap_or(DEFAULT_FENCE_TIMEOUT),
            faults: opts.faults.clone().unwrap_or_default(),
            lost: AtomicBool::new(false),
            bin: super::retire::Bin(Default::default()),
            report_on_drop: opts.report_on_drop,
            info,
        })
    }
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data pointer for the duration of the call,
    // and `user` is the `MessageCounts` `Arc` held by the `Context`, which outlives the
    // messenger (the messenger is destroyed first in `Drop`).
    let (message, counts) = unsafe {
        let msg = if data.is_null() || (*data).p_message.is_null() {
            "<no message>".to_string()
        } else {
            CStr::from_ptr((*data).p_message)
                .to_string_lossy()
                .into_owned()
        };
        (msg, &*(user as *const MessageCounts))
    };
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        counts.errors.fetch_add(1, Ordering::SeqCst);
        log::error!("[vulkan {types:?}] {message}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        counts.warnings.fetch_add(1, Ordering::SeqCst);
        log::warn!("[vulkan {types:?}] {message}");
    } else {
        counts.infos.fetch_add(1, Ordering::Relaxed);
        log::debug!("[vulkan {types:?}] {message}");
    }
    vk::FALSE
}

/// Instance + messenger created so far; destroyed if device selection fails.
struct Partial {
    instance: Option<ash::Instance>,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl Partial {
    fn take(
        &mut self,
    ) -> (
        ash::Instance,
        Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    ) {
        (self.instance.take().unwrap(), self.debug.take())
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if let Some(instance) = self.instance.take() {
            // SAFETY: only the messenger was created from this instance; destroy it first.
            unsafe {
                if let Some((loader, m)) = self.debug.take() {
                    loader.destroy_debug_utils_messenger(m, None);
                }
                instance.destroy_instance(None);
            }
        }
    }
}
