//! Ownership by `Drop`: a frame-delayed deletion queue.
//!
//! Every object made through the backend is owned by a Rust value: `Image` and `Buffer`
//! themselves, the small objects (samplers, layouts, pools, pipelines, render passes,
//! framebuffers, layer views, query pools) by an `Owned<H>` that a pass usually moves into
//! its `Objects` bag (`keep` hands back the raw handle for recording). Dropping an owner
//! does not destroy anything on the spot, since the GPU may still be executing a command
//! buffer that uses it: it *retires* the object, tagged with the serial of the last queue
//! submission made so far. The context destroys retired objects once a fence wait proves
//! that submission complete (a fence signalled by `vkQueueSubmit` covers every earlier
//! submission to the same queue, and there is one queue), in `wait_idle`, and in its own
//! `Drop`. So there is no `destroy()` per pass, and a constructor that fails half-way
//! frees what it made by unwinding its locals.
//!
//! Contract: an owner may be dropped once the commands that use it are recorded (its
//! command buffer's serial is reserved before recording). A submission made and waited on
//! *while* another command buffer is being recorded completes a later serial and so frees
//! what the recording one still uses: do not nest them. An object retired after its
//! context was dropped cannot be destroyed any more: it is logged as a leak.

use super::Locked;
use ash::vk;
use gpu_allocator::vulkan::Allocation;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// A retired object, waiting for the GPU to finish with it.
pub(super) enum Dead {
    Image {
        image: vk::Image,
        view: vk::ImageView,
        allocation: Option<Allocation>,
    },
    Buffer {
        buffer: vk::Buffer,
        allocation: Option<Allocation>,
    },
    ImageView(vk::ImageView),
    Sampler(vk::Sampler),
    SetLayout(vk::DescriptorSetLayout),
    DescriptorPool(vk::DescriptorPool),
    PipelineLayout(vk::PipelineLayout),
    Pipeline(vk::Pipeline),
    RenderPass(vk::RenderPass),
    Framebuffer(vk::Framebuffer),
    QueryPool(vk::QueryPool),
    Fence(vk::Fence),
    Semaphore(vk::Semaphore),
    /// From the context's command pool.
    CommandBuffer(vk::CommandBuffer),
}

/// The deletion queue shared by a context and every owner it made.
#[derive(Default)]
pub(super) struct RetireQueue {
    /// (serial of the last submission when retired, the object).
    pub(super) pending: Mutex<Vec<(u64, Dead)>>,
    /// Queue submissions made so far (the serial of the latest).
    pub(super) submitted: AtomicU64,
    /// The latest submission known complete.
    pub(super) completed: AtomicU64,
    /// Set when the context is gone: nothing can be destroyed any more.
    pub(super) closed: AtomicBool,
}

/// A handle on the context's deletion queue, carried by every owner.
#[derive(Clone)]
pub(super) struct Bin(pub(super) Arc<RetireQueue>);

impl Bin {
    /// The context is gone: nothing can be destroyed any more.
    pub(super) fn is_closed(&self) -> bool {
        self.0.closed.load(Ordering::SeqCst)
    }

    pub(super) fn retire(&self, dead: Dead) {
        if self.is_closed() {
            log::error!(
                "a Vulkan object was dropped after its context: it leaks (drop owners \
                 before the Context)"
            );
            return;
        }
        let serial = self.0.submitted.load(Ordering::SeqCst);
        self.0.pending.locked().push((serial, dead));
    }
}

/// The small Vulkan objects (`Owned<H>` holds one).
pub trait Handle: Copy + sealed::Sealed {
    /// What it is, for messages ("pipeline").
    const WHAT: &'static str;
    #[doc(hidden)]
    fn dead(self) -> DeadHandle;
}

/// Opaque: what `Handle::dead` returns.
pub struct DeadHandle(pub(super) Dead);

mod sealed {
    pub trait Sealed {}
}

macro_rules! handles {
    ($($ty:ty => $variant:ident, $what:literal);* $(;)?) => {$(
        impl sealed::Sealed for $ty {}
        impl Handle for $ty {
            const WHAT: &'static str = $what;
            fn dead(self) -> DeadHandle {
                DeadHandle(Dead::$variant(self))
            }
        }
    )*};
}

handles! {
    vk::ImageView => ImageView, "image view";
    vk::Sampler => Sampler, "sampler";
    vk::DescriptorSetLayout => SetLayout, "descriptor set layout";
    vk::DescriptorPool => DescriptorPool, "descriptor pool";
    vk::PipelineLayout => PipelineLayout, "pipeline layout";
    vk::Pipeline => Pipeline, "pipeline";
    vk::RenderPass => RenderPass, "render pass";
    vk::Framebuffer => Framebuffer, "framebuffer";
    vk::QueryPool => QueryPool, "query pool";
    vk::Fence => Fence, "fence";
    vk::Semaphore => Semaphore, "semaphore";
    vk::CommandBuffer => CommandBuffer, "command buffer";
}

/// One small Vulkan object, retired when dropped. `raw()` is the handle for recording.
#[must_use = "dropping an Owned retires its object at once; keep it (Objects::keep)"]
pub struct Owned<H: Handle> {
    raw: H,
    /// `None` once ownership moved into an `Objects` bag, or for an object the context
    /// owns itself (a memoized pipeline: neither retired nor kept).
    bin: Option<Bin>,
}

impl<H: Handle> Owned<H> {
    pub(super) fn new(raw: H, bin: &Bin) -> Self {
        Owned {
            raw,
            bin: Some(bin.clone()),
        }
    }

    /// A handle the context owns and destroys itself (the compute-pipeline memo).
    pub(super) fn shared(raw: H) -> Self {
        Owned { raw, bin: None }
    }

    pub fn raw(&self) -> H {
        self.raw
    }
}

impl<H: Handle + std::fmt::Debug> std::fmt::Debug for Owned<H> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Owned({:?})", self.raw)
    }
}

impl<H: Handle> Drop for Owned<H> {
    fn drop(&mut self) {
        if let Some(bin) = self.bin.take() {
            bin.retire(self.raw.dead().0);
        }
    }
}

/// A pass's small Vulkan objects, retired together (newest first) when the bag is
/// dropped.
pub struct Objects {
    pub(super) bin: Bin,
    pub(super) dead: Vec<Dead>,
}

impl Objects {
    /// Take ownership of `o`; returns its raw handle, valid while the bag lives.
    pub fn keep<H: Handle>(&mut self, mut o: Owned<H>) -> H {
        if o.bin.take().is_some() {
            self.dead.push(o.raw.dead().0);
        }
        o.raw
    }
}

impl Drop for Objects {
    fn drop(&mut self) {
        while let Some(d) = self.dead.pop() {
            self.bin.retire(d);
        }
    }
}
