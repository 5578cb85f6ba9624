//! Instance, physical-device selection, logical device, queue, allocator and the
//! validation-layer debug messenger (which counts the messages it logs).

use super::fault::{FailAfter, Faults};
use super::retire::{Dead, Handle, Objects, Owned};
use super::Locked;
use super::{Check, VkResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, Allocator};
use std::ffi::CStr;
use std::io::Write as _;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub(super) const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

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
pub(super) struct MessageCounts {
    pub(super) errors: AtomicU64,
    pub(super) warnings: AtomicU64,
    pub(super) infos: AtomicU64,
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
    pub(super) debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(super) counts: Arc<MessageCounts>,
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
    pub(super) set_layouts: Mutex<
        std::collections::HashMap<vk::DescriptorSetLayout, Vec<super::layout::DescriptorBinding>>,
    >,
    /// What every live pipeline layout is made of (`pipeline::LayoutSignature`).
    pub(super) pipeline_layouts:
        Mutex<std::collections::HashMap<vk::PipelineLayout, super::layout::LayoutSignature>>,
    /// Compute pipelines made so far, by shader and layout signature: a pass rebuilt with
    /// the same shader and an identically defined layout (a resize, the next renderer of a
    /// bench sweep) reuses the pipeline instead of compiling it again. Owned by the
    /// context (not in `live_object_count`), destroyed with it.
    pub(super) compute_memo: Mutex<std::collections::HashMap<super::layout::MemoKey, vk::Pipeline>>,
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
    pub(super) report_on_drop: bool,
    pub info: DeviceInfo,
}

impl Context {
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

    /// Count `n` objects created (negative: destroyed).
    pub(super) fn count_objects(&self, n: i64) {
        self.objects.live.fetch_add(n, Ordering::SeqCst);
    }

    /// Compute pipelines held by the memo (compiled once per shader and layout signature).
    pub fn memoized_pipelines(&self) -> usize {
        self.compute_memo.locked().len()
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
        let alloc = self.allocator.locked();
        let report = alloc.generate_report();
        (report.total_allocated_bytes, report.allocations.len())
    }

    /// Names of gpu-allocator's live allocations (images and buffers, named at creation).
    pub fn allocation_names(&self) -> Vec<String> {
        let alloc = self.allocator.locked();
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

/// The deletion queue (`gpu::retire`): owners retire into it, the context destroys.
impl Context {
    /// An empty bag for a pass's small objects.
    pub fn objects(&self) -> Objects {
        Objects {
            bin: self.bin.clone(),
            dead: Vec::new(),
        }
    }

    /// Wrap a freshly created handle (counted as live). Under `BOUNCE_FAIL_OBJECT_AFTER`
    /// this is where creation fails: the handle is retired again and an error returned.
    pub(super) fn own<H: Handle>(&self, raw: H) -> super::VkResult<Owned<H>> {
        self.count_objects(1);
        let o = Owned::new(raw, &self.bin);
        self.injected_object_failure(H::WHAT)?;
        Ok(o)
    }

    /// The serial of a submission about to be made (`vkQueueSubmit` follows).
    pub(super) fn next_submission(&self) -> u64 {
        self.bin.0.submitted.fetch_add(1, Ordering::SeqCst) + 1
    }

    /// Submission `serial` has completed (its fence was waited on): destroy every object
    /// retired while it or an earlier one was the latest submission.
    pub(super) fn completed(&self, serial: u64) {
        let serial = serial.min(self.bin.0.submitted.load(Ordering::SeqCst));
        self.bin.0.completed.fetch_max(serial, Ordering::SeqCst);
        let done: Vec<Dead> = {
            let mut pending = self.bin.0.pending.locked();
            let (done, keep): (Vec<_>, Vec<_>) = pending.drain(..).partition(|(s, _)| *s <= serial);
            *pending = keep;
            done.into_iter().map(|(_, d)| d).collect()
        };
        for d in done {
            self.destroy_now(d);
        }
    }

    /// Destroy what was retired since the last completed submission was waited on
    /// (called before every allocation, so memory a dropped owner held is reused at once
    /// when nothing was submitted since).
    pub(super) fn collect(&self) {
        self.completed(self.bin.0.completed.load(Ordering::SeqCst));
    }

    /// Everything submitted so far has completed (after `vkDeviceWaitIdle`).
    pub(super) fn all_completed(&self) {
        self.completed(u64::MAX);
    }

    /// Objects retired and not yet destroyed.
    pub fn retired_pending(&self) -> usize {
        self.bin.0.pending.locked().len()
    }

    /// The context is going away: destroy what is pending, refuse later retirements.
    pub(super) fn close_bin(&self) {
        self.all_completed();
        self.bin.0.closed.store(true, Ordering::SeqCst);
    }

    fn destroy_now(&self, d: Dead) {
        let free = |a: Option<Allocation>| {
            if let Some(a) = a {
                let _ = self.allocator.locked().free(a);
            }
        };
        let n = match d {
            Dead::Image { .. } => 2,
            _ => 1,
        };
        self.count_objects(-n);
        let dev = &self.device;
        // SAFETY: every submission that could use the object has completed (`completed`'s
        // contract: the caller waited for its fence, or for the idle device), and its owner
        // is gone, so nothing refers to it any more.
        unsafe {
            match d {
                Dead::Image {
                    image,
                    view,
                    allocation,
                } => {
                    dev.destroy_image_view(view, None);
                    dev.destroy_image(image, None);
                    free(allocation);
                }
                Dead::Buffer { buffer, allocation } => {
                    dev.destroy_buffer(buffer, None);
                    free(allocation);
                }
                Dead::ImageView(v) => dev.destroy_image_view(v, None),
                Dead::Sampler(s) => dev.destroy_sampler(s, None),
                Dead::SetLayout(l) => {
                    self.set_layouts.locked().remove(&l);
                    dev.destroy_descriptor_set_layout(l, None)
                }
                // Frees its sets too.
                Dead::DescriptorPool(p) => dev.destroy_descriptor_pool(p, None),
                Dead::PipelineLayout(l) => {
                    self.pipeline_layouts.locked().remove(&l);
                    dev.destroy_pipeline_layout(l, None)
                }
                Dead::Pipeline(p) => dev.destroy_pipeline(p, None),
                Dead::RenderPass(r) => dev.destroy_render_pass(r, None),
                Dead::Framebuffer(f) => dev.destroy_framebuffer(f, None),
                Dead::QueryPool(q) => dev.destroy_query_pool(q, None),
                Dead::Fence(f) => dev.destroy_fence(f, None),
                Dead::Semaphore(s) => dev.destroy_semaphore(s, None),
                Dead::CommandBuffer(cb) => dev.free_command_buffers(self.command_pool, &[cb]),
            }
        }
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
