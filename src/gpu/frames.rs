//! Frames in flight without a window: the headless counterpart of `Presenter`'s frame
//! slots. Each of `FRAMES_IN_FLIGHT` slots has a command buffer and a fence; submitting a
//! frame waits only for the frame last submitted in the same slot, so the CPU records
//! frame N + 1 while the GPU runs frame N. The slot index goes to the recorder, which picks
//! its per-frame resources with it (`Renderer::record`).

use super::retire::Owned;
use super::swapchain::FRAMES_IN_FLIGHT;
use super::{Check, Cmd, Context, VkResult};
use ash::vk;

struct Slot {
    cb: Owned<vk::CommandBuffer>,
    fence: Owned<vk::Fence>,
    /// The submission serial of this slot's last frame (0: none yet).
    serial: u64,
}

pub struct FrameRing {
    slots: Vec<Slot>,
    next: usize,
    submitted: u64,
    overlapped: u64,
}

impl Context {
    /// `FRAMES_IN_FLIGHT` headless frame slots.
    pub fn frame_ring(&self) -> VkResult<FrameRing> {
        let mut slots = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            let cb = self.own(self.allocate_command_buffers(1)?[0])?;
            let info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            // SAFETY: valid device and create info.
            let fence = unsafe { self.device.create_fence(&info, None) }.check("vkCreateFence")?;
            let fence = self.own(fence)?;
            slots.push(Slot {
                cb,
                fence,
                serial: 0,
            });
        }
        Ok(FrameRing {
            slots,
            next: 0,
            submitted: 0,
            overlapped: 0,
        })
    }
}

impl FrameRing {
    /// Record and submit one frame into the next slot; `record` gets the slot index. Waits
    /// only for the frame submitted `FRAMES_IN_FLIGHT` frames ago (in this slot).
    pub fn submit(&mut self, ctx: &Context, record: impl FnOnce(&Cmd, usize)) -> VkResult<()> {
        let n = self.slots.len();
        let k = self.next;
        let prev = &self.slots[(k + n - 1) % n];
        if n > 1 && prev.serial > 0 {
            // SAFETY: our own fence; a status query has no side effects.
            if let Ok(false) = unsafe { ctx.device.get_fence_status(prev.fence.raw()) } {
                self.overlapped += 1;
            }
        }
        let slot = &mut self.slots[k];
        ctx.wait_fences(&[slot.fence.raw()], "the frame in this slot")?;
        ctx.completed(slot.serial);
        let cb = slot.cb.raw();
        // SAFETY: the fence wait above guarantees the command buffer is not pending; the
        // pool allows resetting individual buffers.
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
        // SAFETY: the fence is signalled (waited above) and waited on by no one else.
        unsafe { ctx.device.reset_fences(&[slot.fence.raw()]) }.check("vkResetFences")?;
        let cbs = [cb];
        let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
        // SAFETY: the command buffer is executable; the fence was just reset.
        let r = unsafe {
            ctx.device
                .queue_submit(ctx.queue, &submit, slot.fence.raw())
        }
        .check("vkQueueSubmit");
        if r.is_err() {
            // Nothing will signal the fence: wait for the device instead, then leave the
            // slot with a signalled fence so that later waits do not block.
            let _ = ctx.wait_idle();
            let info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            // SAFETY: valid device and create info.
            if let Ok(f) = unsafe { ctx.device.create_fence(&info, None) } {
                if let Ok(f) = ctx.own(f) {
                    slot.fence = f;
                }
            }
            return r;
        }
        self.next = (k + 1) % n;
        self.submitted += 1;
        Ok(())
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
