//! Frames in flight without a window: the headless counterpart of `Presenter`'s frame
//! slots. Each of `FRAMES_IN_FLIGHT` slots has a command buffer and a fence; submitting a
//! frame waits only for the frame last submitted in the same slot, so the CPU records
//! frame N + 1 while the GPU runs frame N. The slot index goes to the recorder, which picks
//! its per-frame resources with it (`Renderer::record`).

use super::retire::Owned;
use super::{Check, Cmd, Context, VkResult};
use ash::vk;

/// Frames the CPU may record ahead of the presentation engine (acquire semaphores,
/// fences and command buffers rotate through this many slots).
pub const FRAMES_IN_FLIGHT: usize = 2;

struct Slot {
    cb: Owned<vk::CommandBuffer>,
    fence: Owned<vk::Fence>,
    /// The submission serial of this slot's last frame (0: none yet).
    serial: u64,
}

pub struct FrameRing {
    slots: Vec<Slot>,
    next: usize,
    /// `begin` waited for the next slot and no `end` followed yet.
    begun: bool,
    submitted: u64,
    overlapped: u64,
}

impl Context {
    /// `FRAMES_IN_FLIGHT` frame slots.
    pub fn frame_ring(&self) -> VkResult<FrameRing> {
        let mut slots = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            let cb = self.own(self.allocate_command_buffers(1)?[0])?;
            let fence = self.create_fence(true)?;
            slots.push(Slot {
                cb,
                fence,
                serial: 0,
            });
        }
        Ok(FrameRing {
            slots,
            next: 0,
            begun: false,
            submitted: 0,
            overlapped: 0,
        })
    }

    /// A fence, signalled at creation when `signalled`.
    pub fn create_fence(&self, signalled: bool) -> VkResult<Owned<vk::Fence>> {
        let flags = if signalled {
            vk::FenceCreateFlags::SIGNALED
        } else {
            vk::FenceCreateFlags::empty()
        };
        let info = vk::FenceCreateInfo::default().flags(flags);
        // SAFETY: valid device and create info.
        let fence = unsafe { self.device.create_fence(&info, None) }.check("vkCreateFence")?;
        self.own(fence)
    }

    /// A binary semaphore.
    pub fn create_semaphore(&self) -> VkResult<Owned<vk::Semaphore>> {
        let info = vk::SemaphoreCreateInfo::default();
        // SAFETY: valid device and create info.
        let s = unsafe { self.device.create_semaphore(&info, None) }.check("vkCreateSemaphore")?;
        self.own(s)
    }
}

impl FrameRing {
    /// Wait until the next slot is free (its frame, submitted `FRAMES_IN_FLIGHT` frames
    /// ago, completed) and return it: that slot's per-frame resources may be reused.
    pub fn begin(&mut self, ctx: &Context) -> VkResult<usize> {
        let n = self.slots.len();
        let k = self.next;
        let prev = &self.slots[(k + n - 1) % n];
        if !self.begun && n > 1 && prev.serial > 0 {
            // SAFETY: our own fence; a status query has no side effects.
            if let Ok(false) = unsafe { ctx.device.get_fence_status(prev.fence.raw()) } {
                self.overlapped += 1;
            }
        }
        let slot = &self.slots[k];
        ctx.wait_fences(&[slot.fence.raw()], "the frame in this slot")?;
        ctx.completed(slot.serial);
        self.begun = true;
        Ok(k)
    }

    /// Record the slot `begin` returned (`record` gets its index) and submit it, waiting
    /// on `waits` (semaphore, stage) and signalling `signals`.
    pub fn end(
        &mut self,
        ctx: &Context,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
        record: impl FnOnce(&Cmd, usize),
    ) -> VkResult<()> {
        if !self.begun {
            self.begin(ctx)?;
        }
        self.begun = false;
        let n = self.slots.len();
        let k = self.next;
        let slot = &mut self.slots[k];
        let cb = slot.cb.raw();
        // SAFETY: the fence wait in `begin` guarantees the command buffer is not pending;
        // the pool allows resetting individual buffers.
        unsafe {
            ctx.device
                .reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
        }
        .check("vkResetCommandBuffer")?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the command buffer is in the initial state.
        unsafe { ctx.device.begin_command_buffer(cb, &begin) }.check("vkBeginCommandBuffer")?;
        // Reserved before recording: an owner dropped meanwhile outlives this frame.
        slot.serial = ctx.next_submission();
        let cmd = Cmd {
            device: &ctx.device,
            cb,
            split: None,
        };
        record(&cmd, k);
        // SAFETY: recording state.
        unsafe { ctx.device.end_command_buffer(cb) }.check("vkEndCommandBuffer")?;
        // SAFETY: the fence is signalled (waited in `begin`) and waited on by no one else.
        unsafe { ctx.device.reset_fences(&[slot.fence.raw()]) }.check("vkResetFences")?;
        let cbs = [cb];
        let (wait_sems, wait_stages): (Vec<_>, Vec<_>) = waits.iter().copied().unzip();
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&wait_sems)
            .wait_dst_stage_mask(&wait_stages)
            .command_buffers(&cbs)
            .signal_semaphores(signals)];
        // SAFETY: the command buffer is executable; the fence was just reset; the caller's
        // semaphores are signalled by earlier operations (waits) and unsignalled (signals).
        let r = unsafe { ctx.queue_submit(&submit, slot.fence.raw()) };
        if r.is_err() {
            // The fence may never signal (nothing was submitted, or the device is lost):
            // wait for the device instead, then leave the slot with a signalled fence so
            // that later waits do not block.
            let _ = ctx.wait_idle();
            if let Ok(f) = ctx.create_fence(true) {
                slot.fence = f;
            }
            return r;
        }
        self.next = (k + 1) % n;
        self.submitted += 1;
        Ok(())
    }

    /// `begin` and `end` with no semaphores: one headless frame.
    pub fn submit(&mut self, ctx: &Context, record: impl FnOnce(&Cmd, usize)) -> VkResult<()> {
        self.begin(ctx)?;
        self.end(ctx, &[], &[], record)
    }

    /// Wait until every submitted frame completed.
    pub fn wait_all(&self, ctx: &Context) -> VkResult<()> {
        let fences: Vec<vk::Fence> = self.slots.iter().map(|s| s.fence.raw()).collect();
        ctx.wait_fences(&fences, "the frames in flight")?;
        ctx.completed(self.slots.iter().map(|s| s.serial).max().unwrap_or(0));
        Ok(())
    }

    /// Frames submitted while the frame before them was still executing on the GPU.
    pub fn overlapped_frames(&self) -> u64 {
        self.overlapped
    }

    /// Frames submitted so far.
    pub fn submitted(&self) -> u64 {
        self.submitted
    }
}

/// Where a frame's commands go. One frame loop (`Renderer::frame`) drives every target:
/// - a window (`WindowFrame`: the presenter's ring, then the blit into the acquired
///   swapchain image and the present);
/// - headless frames in flight (`FrameRing`: a presenter without a surface);
/// - headless frames each waited for (`WaitedFrames`: per-frame latency, and the only
///   target where a frame may be split into one submission per pass).
pub trait FrameTarget {
    /// Wait until the next frame slot is free (its previous frame completed) and return
    /// it; `None` when no frame can be made now (a window out of date or minimised).
    fn begin_frame(&mut self, ctx: &Context) -> VkResult<Option<usize>>;
    /// Record the frame begun (`record`, then what the target adds) and submit it.
    fn end_frame(
        &mut self,
        ctx: &Context,
        record: &mut dyn FnMut(&Cmd) -> VkResult<()>,
    ) -> VkResult<()>;
}

impl FrameTarget for FrameRing {
    fn begin_frame(&mut self, ctx: &Context) -> VkResult<Option<usize>> {
        self.begin(ctx).map(Some)
    }

    fn end_frame(
        &mut self,
        ctx: &Context,
        record: &mut dyn FnMut(&Cmd) -> VkResult<()>,
    ) -> VkResult<()> {
        let mut recorded = Ok(());
        self.end(ctx, &[], &[], |cmd, _| recorded = record(cmd))?;
        recorded
    }
}

/// Headless frames submitted one at a time and waited for (`Context::record_and_submit`),
/// the slots alternating as in the window: a frame's timings are ready when it returns.
pub struct WaitedFrames {
    next: usize,
}

impl WaitedFrames {
    /// The next frame goes into the slot after `slot`.
    pub fn after(slot: usize) -> WaitedFrames {
        WaitedFrames {
            next: (slot + 1) % FRAMES_IN_FLIGHT,
        }
    }
}

impl FrameTarget for WaitedFrames {
    fn begin_frame(&mut self, _ctx: &Context) -> VkResult<Option<usize>> {
        Ok(Some(self.next))
    }

    fn end_frame(
        &mut self,
        ctx: &Context,
        record: &mut dyn FnMut(&Cmd) -> VkResult<()>,
    ) -> VkResult<()> {
        ctx.record_and_submit(|cmd| record(cmd))?;
        self.next = (self.next + 1) % FRAMES_IN_FLIGHT;
        Ok(())
    }
}
