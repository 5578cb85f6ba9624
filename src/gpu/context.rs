//! Instance, physical-device selection, logical device, queue, allocator and the
//! validation-layer debug messenger (which counts the messages it logs).

use super::fault::{Call, Effect, FailAfter, Faults};
use super::{Check, VkError, VkResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_void, CStr};
use std::io::Write as _;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation.
    pub validation: bool,
    /// Pick the first device whose name contains this (case-insensitive).
    pub device_filter: Option<String>,
    /// Instance extensions needed by a window surface (empty when offscreen).
    pub surface_extensions: Vec<*const std::ffi::c_char>,
    /// Fault injection (`BOUNCE_FAIL_ALLOC_AFTER=N`): the first N image/buffer memory
    /// allocations succeed, every later one fails as if the device were out of memory.
    pub fail_alloc_after: Option<u64>,
    /// Fault injection (`BOUNCE_FAIL_OBJECT_AFTER=N`): the first N small objects (every
    /// object that is not an image or buffer allocation: pipelines, shader modules,
    /// layouts, render passes, framebuffers, image views, samplers, descriptor pools and
    /// sets, semaphores, fences, command buffers, query pools) are created, every later one
    /// fails right after creation (it is destroyed again), so constructors are seen
    /// failing between allocations too.
    pub fail_object_after: Option<u64>,
    /// How long a fence wait or a swapchain acquire may take before it is an error
    /// (`BOUNCE_FENCE_TIMEOUT_S`; `None`: `DEFAULT_FENCE_TIMEOUT`).
    pub fence_timeout: Option<Duration>,
    /// Fault injection (`BOUNCE_FAULT`, `gpu::fault`): a lost device, a swapchain that
    /// hands out no image, out-of-date / suboptimal results. Shared, so that a test can
    /// read when the first fault fired after the context is gone.
    pub faults: Option<Arc<Faults>>,
    /// Print `validation: N message(s)` to stderr when the context is dropped (after the
    /// device and instance are destroyed), on every exit path of the CLI.
    pub report_on_drop: bool,
}

/// Fence waits give up after this long by default: a GPU hang (or a lost device) is an
/// error instead of a hung process. Generous: the longest single submission in the suite
/// (an exact-model tile on lavapipe) takes a few seconds.
pub const DEFAULT_FENCE_TIMEOUT: Duration = Duration::from_secs(60);

impl ContextOptions {
    /// Options from the environment: `BOUNCE_VALIDATION` (a boolean, `crate::env`)
    /// turns validation on.
    pub fn from_env() -> Self {
        ContextOptions {
            validation: crate::env::flag("BOUNCE_VALIDATION"),
            ..Default::default()
        }
    }

    /// `from_env` plus the fault-injection and timeout variables, which are errors when
    /// malformed: `BOUNCE_FAIL_ALLOC_AFTER` (a count) and `BOUNCE_FENCE_TIMEOUT_S`
    /// (positive seconds).
    pub fn from_env_checked() -> VkResult<Self> {
        let mut o = Self::from_env();
        if let Ok(v) = std::env::var("BOUNCE_FAIL_ALLOC_AFTER") {
            o.fail_alloc_after = Some(v.trim().parse().map_err(|_| {
                VkError::Unsupported(format!(
                    "BOUNCE_FAIL_ALLOC_AFTER = {v:?} is not a count of allocations"
                ))
            })?);
        }
        if let Ok(v) = std::env::var("BOUNCE_FAIL_OBJECT_AFTER") {
            o.fail_object_after = Some(v.trim().parse().map_err(|_| {
                VkError::Unsupported(format!(
                    "BOUNCE_FAIL_OBJECT_AFTER = {v:?} is not a count of objects"
                ))
            })?);
        }
        if let Ok(v) = std::env::var("BOUNCE_FAULT") {
            o.faults = Some(Arc::new(Faults::parse(&v).map_err(VkError::Unsupported)?));
        }
        if let Ok(v) = std::env::var("BOUNCE_FENCE_TIMEOUT_S") {
            let s: f64 = v.trim().parse().unwrap_or(f64::NAN);
            // Guard: a positive, finite number of seconds that Duration can hold.
            if !(s > 0.0 && s < 1e9) {
                return Err(VkError::Unsupported(format!(
                    "BOUNCE_FENCE_TIMEOUT_S = {v:?} must be a positive number of seconds"
                )));
            }
            o.fence_timeout = Some(Duration::from_secs_f64(s));
        }
        Ok(o)
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: String,
    pub api_version: String,
    pub driver_version: u32,
    /// The driver's name and version string (`bounce devices` shows the same).
    pub driver: String,
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub max_image_dimension_2d: u32,
    pub max_color_attachments: u32,
}

/// Counters shared with the debug messenger callback.
#[derive(Default)]
struct MessageCounts {
    errors: AtomicU64,
    warnings: AtomicU64,
    infos: AtomicU64,
}

/// Counters of the backend's own bookkeeping: live Vulkan objects created through this
/// API (every `create_*` adds one per handle, every `destroy_*` removes it; the context's
/// internal command pool and submission slot are not counted) and memory allocations
/// made so far (for `BOUNCE_FAIL_ALLOC_AFTER`).
#[derive(Default)]
pub(super) struct ObjectCounts {
    pub(super) live: AtomicI64,
    pub(super) allocations_made: AtomicU64,
    pub(super) objects_made: AtomicU64,
}

/// A handle on the validation counters that outlives the `Context`: messages the layer
/// reports while the device and instance are destroyed (leaked objects are reported at
/// `vkDestroyDevice`) are counted too, and can be read after the context was dropped.
#[derive(Clone)]
pub struct ValidationCounter(Arc<MessageCounts>);

impl ValidationCounter {
    /// Validation errors + warnings reported so far.
    pub fn count(&self) -> u64 {
        self.0.errors.load(Ordering::SeqCst) + self.0.warnings.load(Ordering::SeqCst)
    }
}

pub struct Context {
    pub(super) entry: ash::Entry,
    pub(super) instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    counts: Arc<MessageCounts>,
    pub(super) physical: vk::PhysicalDevice,
    pub(super) device: ash::Device,
    pub(super) queue: vk::Queue,
    pub(super) queue_family: u32,
    pub(super) allocator: ManuallyDrop<Mutex<Allocator>>,
    pub(super) command_pool: vk::CommandPool,
    /// The command buffer and fence `record_and_submit` reuses.
    pub(super) submit_slot: Mutex<Option<(vk::CommandBuffer, vk::Fence)>>,
    pub(super) limits: vk::PhysicalDeviceLimits,
    pub(super) objects: ObjectCounts,
    /// The bindings of every live descriptor set layout (descriptor writes and pipeline
    /// layouts are checked against them, `gpu::shader`).
    pub(super) set_layouts:
        Mutex<std::collections::HashMap<vk::DescriptorSetLayout, Vec<super::DescriptorBinding>>>,
    /// What every live pipeline layout is made of (`pipeline::LayoutSignature`).
    pub(super) pipeline_layouts:
        Mutex<std::collections::HashMap<vk::PipelineLayout, super::pipeline::LayoutSignature>>,
    /// Compute pipelines made so far, by shader and layout signature: a pass rebuilt with
    /// the same shader and an identically defined layout (a resize, the next renderer of a
    /// bench sweep) reuses the pipeline instead of compiling it again. Owned by the
    /// context (not in `live_object_count`), destroyed with it.
    pub(super) compute_memo:
        Mutex<std::collections::HashMap<super::pipeline::MemoKey, vk::Pipeline>>,
    /// `BOUNCE_FAIL_ALLOC_AFTER` / `fail_allocations_after`.
    pub(super) fail_alloc: Mutex<Option<FailAfter>>,
    /// `BOUNCE_FAIL_OBJECT_AFTER` / `fail_objects_after`.
    pub(super) fail_object: Mutex<Option<FailAfter>>,
    pub(super) fence_timeout: Duration,
    pub(super) faults: Arc<Faults>,
    /// The device was lost (for real or injected): every later submit, wait, acquire and
    /// present fails at once instead of waiting for work that will never finish.
    pub(super) lost: AtomicBool,
    /// The deletion queue every owner retires into (`gpu::retire`).
    pub(super) bin: super::retire::Bin,
    report_on_drop: bool,
    pub info: DeviceInfo,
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

pub(super) fn device_type_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    }
}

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

    /// Validation errors + warnings reported so far (0 when validation is off).
    pub fn validation_message_count(&self) -> u64 {
        self.counts.errors.load(Ordering::SeqCst) + self.counts.warnings.load(Ordering::SeqCst)
    }

    /// The counters behind `validation_message_count`, readable after the context is gone.
    pub fn validation_counter(&self) -> ValidationCounter {
        ValidationCounter(Arc::clone(&self.counts))
    }

    pub fn validation_enabled(&self) -> bool {
        self.debug.is_some()
    }

    /// Vulkan objects created through this API and not yet destroyed (images and their
    /// views, buffers, samplers, render passes, framebuffers, layouts, pools, pipelines,
    /// query pools; not the presenter's swapchain objects), retired ones waiting for the
    /// GPU included. Zero once every owner was dropped and `wait_idle` ran.
    pub fn live_object_count(&self) -> i64 {
        self.objects.live.load(Ordering::SeqCst)
    }

    /// Wait for `fences`, at most the fence timeout (`BOUNCE_FENCE_TIMEOUT_S`, default
    /// `DEFAULT_FENCE_TIMEOUT`): a hung GPU or a lost device is a clear error, not a hang.
    pub(super) fn wait_fences(&self, fences: &[vk::Fence], what: &str) -> VkResult<()> {
        let at = || format!("while waiting for {what}");
        self.check_not_lost(&at())?;
        let ns = u64::try_from(self.fence_timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the caller's own fences, each signalled or pending on a submitted batch.
        match unsafe { self.device.wait_for_fences(fences, true, ns) } {
            Ok(()) => {}
            Err(vk::Result::TIMEOUT) => {
                return Err(VkError::Gpu(format!(
                    "the GPU did not finish {what} within {:?} (BOUNCE_FENCE_TIMEOUT_S); the \
                     device may be hung",
                    self.fence_timeout
                )))
            }
            Err(vk::Result::ERROR_DEVICE_LOST) => return Err(self.device_lost(&at(), None)),
            Err(result) => {
                return Err(VkError::Call {
                    call: "vkWaitForFences",
                    result,
                })
            }
        }
        match self.injected(Call::Wait) {
            Some((Effect::DeviceLost, rule)) => Err(self.device_lost(&at(), Some(rule))),
            _ => Ok(()),
        }
    }

    /// `vkQueueSubmit` on the context's queue: a lost device (reported by the driver,
    /// injected, or lost before) is `VkError::DeviceLost`. An injected loss comes after
    /// the real submission, so its fence still signals and teardown waits for nothing
    /// that never runs.
    ///
    /// # Safety
    /// As `vkQueueSubmit`: the command buffers are executable, `fence` is unsignalled and
    /// not pending, the semaphores are in the states the submission expects.
    pub(super) unsafe fn queue_submit(
        &self,
        submits: &[vk::SubmitInfo],
        fence: vk::Fence,
    ) -> VkResult<()> {
        self.check_not_lost("at vkQueueSubmit")?;
        // SAFETY: the caller's contract.
        match unsafe { self.device.queue_submit(self.queue, submits, fence) } {
            Ok(()) => {}
            Err(vk::Result::ERROR_DEVICE_LOST) => {
                return Err(self.device_lost("at vkQueueSubmit", None))
            }
            Err(result) => {
                return Err(VkError::Call {
                    call: "vkQueueSubmit",
                    result,
                })
            }
        }
        match self.injected(Call::Submit) {
            Some((Effect::DeviceLost, rule)) => {
                Err(self.device_lost("at vkQueueSubmit", Some(rule)))
            }
            _ => Ok(()),
        }
    }

    /// Count `n` objects created (negative: destroyed).
    pub(super) fn count_objects(&self, n: i64) {
        self.objects.live.fetch_add(n, Ordering::SeqCst);
    }

    /// Compute pipelines held by the memo (compiled once per shader and layout signature).
    pub fn memoized_pipelines(&self) -> usize {
        self.compute_memo
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .len()
    }

    /// Small objects (see `ContextOptions::fail_object_after`) created so far; a compute
    /// pipeline found in the memo counts as the two it stands for.
    pub fn small_objects_made(&self) -> u64 {
        self.objects.objects_made.load(Ordering::SeqCst)
    }

    /// The largest DEVICE_LOCAL memory heap, in bytes (what `Renderer::new` checks its
    /// memory estimate against).
    pub fn device_local_heap_bytes(&self) -> u64 {
        // SAFETY: valid physical device of this instance.
        let mem = unsafe {
            self.instance
                .get_physical_device_memory_properties(self.physical)
        };
        mem.memory_heaps_as_slice()
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0)
    }

    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.limits
    }

    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// Wait until the device is idle; then every retired object is destroyed.
    pub fn wait_idle(&self) -> VkResult<()> {
        // SAFETY: valid device; no queue is used from another thread.
        unsafe { self.device.device_wait_idle() }.check("vkDeviceWaitIdle")?;
        self.all_completed();
        Ok(())
    }

    /// gpu-allocator's current totals: (allocated bytes, number of allocations).
    pub fn allocation_report(&self) -> (u64, usize) {
        let alloc = self.allocator.lock().unwrap_or_else(|p| p.into_inner());
        let report = alloc.generate_report();
        (report.total_allocated_bytes, report.allocations.len())
    }

    /// Names of gpu-allocator's live allocations (images and buffers, named at creation).
    pub fn allocation_names(&self) -> Vec<String> {
        let alloc = self.allocator.lock().unwrap_or_else(|p| p.into_inner());
        let report = alloc.generate_report();
        report.allocations.into_iter().map(|a| a.name).collect()
    }

    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical
    }
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }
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

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: owners are dropped before the context (their objects wait in the deletion
        // queue, destroyed here once the device is idle); then destroy in reverse creation
        // order. The allocator must go before the device (gpu-allocator frees its memory
        // blocks in Drop).
        let validated = self.debug.is_some();
        // SAFETY: valid device.
        let _ = unsafe { self.device.device_wait_idle() };
        self.close_bin();
        let memo = std::mem::take(
            self.compute_memo
                .get_mut()
                .unwrap_or_else(|p| p.into_inner()),
        );
        unsafe {
            for (_, p) in memo {
                self.device.destroy_pipeline(p, None);
            }
            if let Some((cb, fence)) = self
                .submit_slot
                .get_mut()
                .unwrap_or_else(|p| p.into_inner())
                .take()
            {
                self.device.destroy_fence(fence, None);
                self.device.free_command_buffers(self.command_pool, &[cb]);
            }
            self.device.destroy_command_pool(self.command_pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some((loader, m)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(m, None);
            }
            self.instance.destroy_instance(None);
        }
        if self.report_on_drop && validated {
            // Not `eprintln!`, which panics when stderr is a closed pipe.
            let _ = writeln!(
                std::io::stderr(),
                "validation: {} message(s)",
                self.counts.errors.load(Ordering::SeqCst)
                    + self.counts.warnings.load(Ordering::SeqCst)
            );
        }
    }
}
