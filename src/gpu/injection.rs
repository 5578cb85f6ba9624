//! Fault injection on the context's side: the creation counters that fail the N-th
//! allocation or object (`BOUNCE_FAIL_ALLOC_AFTER`, `BOUNCE_FAIL_OBJECT_AFTER`, or set on a
//! live context for sweeps), and the validation layer's positive controls. The rules of
//! `BOUNCE_FAULT` are `fault.rs`; a lost device is `submit.rs`.

use super::fault::FailAfter;
use super::Locked;
use super::{Check, Context, VkError, VkResult};
use ash::vk;
use std::sync::atomic::Ordering;

impl Context {
    /// The fault-injection hook, called before every memory allocation: an error once
    /// `BOUNCE_FAIL_ALLOC_AFTER` allocations were made.
    pub(super) fn injected_alloc_failure(&self, name: &str) -> VkResult<()> {
        let made = self.objects.allocations_made.fetch_add(1, Ordering::SeqCst);
        match FailAfter::fails(&self.fail_alloc, made) {
            Some(n) => Err(VkError::InjectedAllocFailure {
                n,
                name: name.to_string(),
            }),
            None => Ok(()),
        }
    }

    /// Fault injection from now on, as `BOUNCE_FAIL_ALLOC_AFTER=n` does from the start:
    /// the next `n` image/buffer allocations succeed, every later one fails (`None`: none
    /// fails). A sweep over `n` can so reuse one context.
    #[doc(hidden)]
    pub fn fail_allocations_after(&self, n: Option<u64>) {
        let from = self.objects.allocations_made.load(Ordering::SeqCst);
        *self.fail_alloc.locked() = n.map(|n| FailAfter { from, n });
    }

    /// As `fail_allocations_after`, for the small objects (`BOUNCE_FAIL_OBJECT_AFTER`).
    /// A compute pipeline found in the memo counts as the two objects (shader module and
    /// pipeline) a fresh context would create there, so that the N-th object of a
    /// renderer's creation is the same object on a fresh context and on a reused one
    /// (after `forget_submission_slot`).
    #[doc(hidden)]
    pub fn fail_objects_after(&self, n: Option<u64>) {
        let from = self.objects.objects_made.load(Ordering::SeqCst);
        *self.fail_object.locked() = n.map(|n| FailAfter { from, n });
    }

    /// Drop the submission slot `record_and_submit` keeps, so that the next submission
    /// creates its command buffer and fence as on a fresh context (for fault-injection
    /// sweeps that reuse one context). Waits for the device first.
    #[doc(hidden)]
    pub fn forget_submission_slot(&self) -> VkResult<()> {
        self.wait_idle()?;
        let slot = self.submit_slot.locked().take();
        if let Some((cb, fence)) = slot {
            // SAFETY: the device is idle; the slot belongs to no submission in flight.
            unsafe {
                self.device.destroy_fence(fence, None);
                self.device.free_command_buffers(self.command_pool, &[cb]);
            }
        }
        Ok(())
    }

    /// The fault-injection hook after every small object's creation: an error once
    /// `BOUNCE_FAIL_OBJECT_AFTER` objects were made.
    pub(super) fn injected_object_failure(&self, what: &'static str) -> VkResult<()> {
        let made = self.objects.objects_made.fetch_add(1, Ordering::SeqCst);
        match FailAfter::fails(&self.fail_object, made) {
            Some(n) => Err(VkError::InjectedObjectFailure { n, what }),
            None => Ok(()),
        }
    }

    /// A compute pipeline came from the memo: count the shader module and pipeline a
    /// fresh context would have created (see `fail_objects_after`); they cannot fail.
    pub(super) fn count_memoized_pipeline(&self) {
        self.objects.objects_made.fetch_add(2, Ordering::SeqCst);
    }

    /// Positive control for the validation counter: one deliberately invalid call (a
    /// sampler with anisotropy enabled although the `samplerAnisotropy` feature was not
    /// enabled, VUID-VkSamplerCreateInfo-anisotropyEnable-01070). Harmless to the driver;
    /// the sampler is destroyed again. Test-only.
    #[doc(hidden)]
    pub fn provoke_invalid_call(&self) -> VkResult<()> {
        let info = vk::SamplerCreateInfo::default()
            .anisotropy_enable(true)
            .max_anisotropy(2.0)
            .max_lod(0.0);
        // SAFETY: a valid create info apart from the feature it needs (the point of the
        // call); lavapipe supports anisotropy, so the driver creates the sampler.
        let s = unsafe { self.device.create_sampler(&info, None) }.check("vkCreateSampler")?;
        // SAFETY: the sampler was never used.
        unsafe { self.device.destroy_sampler(s, None) };
        Ok(())
    }

    /// Positive control for synchronization validation: two transfer writes to the same
    /// buffer with no barrier between them (SYNC-HAZARD-WRITE-AFTER-WRITE). Test-only.
    #[doc(hidden)]
    pub fn provoke_write_after_write(&self) -> VkResult<()> {
        let b = self.create_buffer(
            "waw control",
            256,
            vk::BufferUsageFlags::TRANSFER_DST,
            gpu_allocator::MemoryLocation::GpuOnly,
        )?;
        let r = self.record_and_submit(|cmd| {
            cmd.fill_buffer(&b, 1);
            cmd.fill_buffer(&b, 2);
            Ok(())
        });
        drop(b);
        r
    }
}
