//! What a `Context` is created with: validation, the device to pick, surface extensions,
//! fault injection and the wait timeout, from the code or the environment.

use super::fault::Faults;
use super::{VkError, VkResult};
use std::sync::Arc;
use std::time::Duration;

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
