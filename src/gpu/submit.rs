//! Queue submissions and fence waits, bounded by the wait timeout, and the lost-device
//! state: a `VK_ERROR_DEVICE_LOST` from the driver or injected by `BOUNCE_FAULT` is a
//! `VkError::DeviceLost`, and every later submit, wait, acquire and present fails at once
//! instead of waiting for work that will never finish.

use super::fault::{Call, Effect, Faults};
use super::{Context, VkError, VkResult};
use ash::vk;
use std::sync::atomic::Ordering;
use std::sync::Arc;

impl Context {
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

    /// The fault `BOUNCE_FAULT` injects into this `call`, if any, with its rule's text.
    pub(super) fn injected(&self, call: Call) -> Option<(Effect, String)> {
        self.faults
            .fire(call)
            .map(|(effect, rule)| (effect, rule.to_string()))
    }

    /// Mark the device lost and describe it: `rule` is the `BOUNCE_FAULT` rule that
    /// injected the loss, `None` for a loss the driver reported.
    pub(super) fn device_lost(&self, at: &str, rule: Option<String>) -> VkError {
        self.lost.store(true, Ordering::SeqCst);
        VkError::DeviceLost {
            at: at.to_string(),
            cause: match rule {
                Some(r) => format!("injected by BOUNCE_FAULT={r}"),
                None => "a driver crash, GPU reset or hang".into(),
            },
        }
    }

    /// `VkError::DeviceLost` when the device was lost earlier in the run.
    pub(super) fn check_not_lost(&self, at: &str) -> VkResult<()> {
        if self.lost.load(Ordering::SeqCst) {
            return Err(VkError::DeviceLost {
                at: at.to_string(),
                cause: "lost earlier in this run".into(),
            });
        }
        Ok(())
    }

    /// The fault-injection rules this context runs with (`BOUNCE_FAULT`; empty: none).
    pub fn faults(&self) -> Arc<Faults> {
        Arc::clone(&self.faults)
    }
}
