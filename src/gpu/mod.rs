//! The Vulkan backend: device, memory, render passes, pipelines, descriptors, command
//! recording, timestamps and readback. It knows nothing of SSAO, RSMs or scenes; the
//! techniques in `crate::passes` use the small safe API exported here.
//!
//! Every `unsafe` block in the crate lives under this module and carries a `// SAFETY:`
//! line saying why the call is sound.

mod chain;
mod commands;
mod context;
mod create;
mod devices;
mod fault;
mod frames;
mod injection;
mod layout;
mod memory;
mod options;
mod overlay;
mod pipeline;
mod resources;
mod retire;
mod shader;
mod submit;
mod swapchain;
mod timing;

use ash::vk;
pub use chain::{Access, Chain, ChainState, Tracked, Usage};
pub use commands::Cmd;
pub use context::{Context, DeviceInfo, ValidationCounter};
pub use devices::{list_devices, DeviceListing};
pub use fault::Faults;
pub use frames::{FrameRing, FrameTarget, WaitedFrames, FRAMES_IN_FLIGHT};
pub use layout::DescriptorBinding;
pub use memory::{MemoryReport, MemoryTarget};
pub use options::{ContextOptions, DEFAULT_FENCE_TIMEOUT};
pub use overlay::OverlayPainter;
pub use pipeline::{
    attachment, cleared_for_sampling, written_for_copy, ComputePipelineDesc, External,
    GraphicsPipelineDesc, RenderPassDesc, SubpassDesc, VertexLayout,
};
pub use resources::{Buffer, Built, Image, ImageDesc};
pub use retire::{Handle, Objects, Owned};
pub use shader::{Bind, Descriptor, Shader};
pub use swapchain::{
    pick_present_mode, surface_extensions, Acquired, BlitSource, Frame, Presented, Presenter,
    WindowFrame, WindowOutcome,
};
pub use timing::{GpuTimer, PassTiming};

/// A mutex's contents even when a thread panicked while holding it: the backend's
/// registries (allocator, layouts, pending deletions) stay usable for the teardown that
/// follows a panic, which must still free every object.
trait Locked<T> {
    fn locked(&self) -> std::sync::MutexGuard<'_, T>;
}

impl<T> Locked<T> for std::sync::Mutex<T> {
    fn locked(&self) -> std::sync::MutexGuard<'_, T> {
        self.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Errors from the backend, with the Vulkan call that failed.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    #[error(
        "Vulkan loader not found ({0}); install libvulkan1 and a driver (mesa-vulkan-drivers)"
    )]
    Loader(String),
    #[error("{call} failed: {result}")]
    Call {
        call: &'static str,
        result: vk::Result,
    },
    #[error("no Vulkan device found{0}")]
    NoDevice(String),
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A frame produced NaN/Inf (BOUNCE_CHECK_FINITE=1).
    #[error("non-finite values: {0}")]
    NonFinite(String),
    #[error("memory allocation failed: {0}")]
    Alloc(#[from] gpu_allocator::AllocationError),
    /// `BOUNCE_FAIL_ALLOC_AFTER=N` (fault injection): allocation N + 1 failed.
    #[error("memory allocation failed: out of device memory for {name} (injected by BOUNCE_FAIL_ALLOC_AFTER={n})")]
    InjectedAllocFailure { n: u64, name: String },
    /// `BOUNCE_FAIL_OBJECT_AFTER=N` (fault injection): small object N + 1 failed.
    #[error("creating a {what} failed (injected by BOUNCE_FAIL_OBJECT_AFTER={n})")]
    InjectedObjectFailure { n: u64, what: &'static str },
    /// A fence wait or an acquire ran past `BOUNCE_FENCE_TIMEOUT_S`.
    #[error("{0}")]
    Gpu(String),
    /// `VK_ERROR_DEVICE_LOST`, from the driver or injected (`BOUNCE_FAULT`).
    #[error("the Vulkan device was lost {at} (VK_ERROR_DEVICE_LOST: {cause})")]
    DeviceLost { at: String, cause: String },
    /// A pass's set layout, descriptor writes or pipeline layout disagree with what its
    /// shaders declare (`gpu::shader`): a programming error, found at construction.
    #[error("shader interface mismatch: {0}")]
    Interface(String),
    #[error("invalid SPIR-V for {name}: {source}")]
    Spirv {
        name: String,
        source: std::io::Error,
    },
}

pub type VkResult<T> = Result<T, VkError>;

/// Attach the name of the failing call to a raw `vk::Result`.
pub(crate) trait Check<T> {
    fn check(self, call: &'static str) -> VkResult<T>;
}

impl<T> Check<T> for Result<T, vk::Result> {
    fn check(self, call: &'static str) -> VkResult<T> {
        self.map_err(|result| VkError::Call { call, result })
    }
}
