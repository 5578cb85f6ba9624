//! Presentation to a window: an ash-window surface, a swapchain (recreated on resize,
//! `VK_ERROR_OUT_OF_DATE_KHR` and suboptimal results), and frames in flight (per frame:
//! an acquire semaphore, a fence and a command buffer; per swapchain image: a
//! render-finished semaphore).
//!
//! The caller records its frame into the command buffer `Presenter::draw` hands it; `draw`
//! then blits a colour image (the renderer's R8G8B8A8 display image) into the acquired
//! swapchain image — the blit converts RGBA → BGRA and scales if the sizes differ — with
//! the layout transitions around it, submits and presents. Optionally the presented image
//! is also copied to a host buffer (screenshots of exactly what is shown).
//!
//! The surface holds an `Arc` of the window, so the window cannot be dropped before the
//! surface is destroyed.

use super::{Buffer, Check, Cmd, Context, Image, VkError, VkResult};
use ash::vk;
use gpu_allocator::MemoryLocation;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle, RawDisplayHandle};
use std::ffi::c_char;
use std::sync::Arc;

/// Frames the CPU may record ahead of the presentation engine (acquire semaphores,
/// fences and command buffers rotate through this many slots).
pub const FRAMES_IN_FLIGHT: usize = 2;

/// Instance extensions a surface on this display needs (for `ContextOptions`).
pub fn surface_extensions(display: RawDisplayHandle) -> VkResult<Vec<*const c_char>> {
    ash_window::enumerate_required_extensions(display)
        .map(|e| e.to_vec())
        .check("vkEnumerateInstanceExtensionProperties (surface extensions)")
}

struct FrameSync {
    image_available: vk::Semaphore,
    in_flight: vk::Fence,
    cb: vk::CommandBuffer,
    /// The submission serial of this slot's last frame (`gpu::retire`).
    serial: u64,
}

/// A swapchain image acquired for one frame.
#[derive(Debug)]
pub struct Frame {
    slot: usize,
    image_index: u32,
    /// The acquire reported `VK_SUBOPTIMAL_KHR`: present it, then recreate.
    pub suboptimal: bool,
}

impl Frame {
    /// The frame-in-flight slot (0..FRAMES_IN_FLIGHT): the acquire waited until the last
    /// frame submitted in this slot completed, so per-frame resources of this slot are
    /// free to reuse.
    pub fn slot(&self) -> usize {
        self.slot
    }
}

/// The image `Presenter::draw` blits from (in TRANSFER_SRC_OPTIMAL when the frame's
/// commands end).
#[derive(Clone, Copy, Debug)]
pub struct BlitSource {
    pub image: vk::Image,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
}

impl From<&Image> for BlitSource {
    fn from(i: &Image) -> BlitSource {
        BlitSource {
            image: i.image,
            format: i.format,
            extent: i.extent,
        }
    }
}

pub enum Acquired {
    Frame(Frame),
    /// `VK_ERROR_OUT_OF_DATE_KHR`: recreate the swapchain before the next frame.
    OutOfDate,
    /// No swapchain (the window is 0×0): skip rendering.
    Paused,
}

#[derive(Debug, PartialEq, Eq)]
pub enum Presented {
    Ok,
    /// Present reported out-of-date or suboptimal: recreate the swapchain.
    NeedsRecreate,
}

pub struct Presenter<W> {
    window: Arc<W>,
    surface_loader: ash::khr::surface::Instance,
    surface: vk::SurfaceKHR,
    loader: ash::khr::swapchain::Device,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    /// One per swapchain image (signalled by the submit, waited by the present).
    render_finished: Vec<vk::Semaphore>,
    format: vk::SurfaceFormatKHR,
    present_mode: vk::PresentModeKHR,
    extent: vk::Extent2D,
    usage: vk::ImageUsageFlags,
    frames: Vec<FrameSync>,
    slot: usize,
    /// Frames acquired while the previous frame was still executing (its fence
    /// unsignalled): the evidence that frames overlap instead of waiting for each other.
    overlapped: u64,
}

fn pick_format(formats: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    let srgb = [vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB];
    srgb.iter()
        .find_map(|f| {
            formats
                .iter()
                .find(|s| s.format == *f && s.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
        })
        .or_else(|| {
            formats.iter().find(|s| {
                matches!(
                    s.format,
                    vk::Format::B8G8R8A8_UNORM | vk::Format::R8G8B8A8_UNORM
                )
            })
        })
        .or(formats.first())
        .copied()
}

/// FIFO (vsync, always available) or, without vsync, MAILBOX, then IMMEDIATE.
pub fn pick_present_mode(modes: &[vk::PresentModeKHR], vsync: bool) -> vk::PresentModeKHR {
    if !vsync {
        for m in [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE] {
            if modes.contains(&m) {
                return m;
            }
        }
    }
    vk::PresentModeKHR::FIFO
}

impl<W: HasWindowHandle + HasDisplayHandle> Presenter<W> {
    /// A surface for `window` and the per-frame synchronisation objects. The swapchain
    /// itself is made by `recreate` (call it with the window's size before the first frame).
    pub fn new(ctx: &Context, window: Arc<W>, vsync: bool) -> VkResult<Presenter<W>> {
        let display = window
            .display_handle()
            .map_err(|e| VkError::Unsupported(format!("no display handle: {e}")))?
            .as_raw();
        let handle = window
            .window_handle()
            .map_err(|e| VkError::Unsupported(format!("no window handle: {e}")))?
            .as_raw();
        // SAFETY: the handles are valid for the window, and the `Arc` stored in the
        // presenter keeps the window alive until the surface is destroyed in `destroy`.
        let surface =
            unsafe { ash_window::create_surface(&ctx.entry, &ctx.instance, display, handle, None) }
                .check("vkCreateSurfaceKHR")?;
        let surface_loader = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        let loader = ash::khr::swapchain::Device::new(&ctx.instance, &ctx.device);
        let mut p = Presenter {
            window,
            surface_loader,
            surface,
            loader,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            render_finished: Vec::new(),
            format: vk::SurfaceFormatKHR::default(),
            present_mode: vk::PresentModeKHR::FIFO,
            extent: vk::Extent2D::default(),
            usage: vk::ImageUsageFlags::empty(),
            frames: Vec::new(),
            slot: 0,
            overlapped: 0,
        };
        match p.init(ctx, vsync) {
            Ok(()) => Ok(p),
            Err(e) => {
                p.destroy(ctx);
                Err(e)
            }
        }
    }

    fn init(&mut self, ctx: &Context, vsync: bool) -> VkResult<()> {
        // SAFETY: valid physical device, queue family index and surface.
        let supported = unsafe {
            self.surface_loader.get_physical_device_surface_support(
                ctx.physical,
                ctx.queue_family,
                self.surface,
            )
        }
        .check("vkGetPhysicalDeviceSurfaceSupportKHR")?;
        if !supported {
            return Err(VkError::Unsupported(format!(
                "queue family {} of {} cannot present to this window",
                ctx.queue_family, ctx.info.name
            )));
        }
        // SAFETY: valid physical device and surface.
        let formats = unsafe {
            self.surface_loader
                .get_physical_device_surface_formats(ctx.physical, self.surface)
        }
        .check("vkGetPhysicalDeviceSurfaceFormatsKHR")?;
        self.format = pick_format(&formats)
            .ok_or_else(|| VkError::Unsupported("the surface reports no formats".into()))?;
        if !matches!(
            self.format.format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB
        ) {
            log::warn!(
                "no sRGB swapchain format; presenting {:?} (colours will look too dark)",
                self.format.format
            );
        }
        // SAFETY: valid physical device.
        let props = unsafe {
            ctx.instance
                .get_physical_device_format_properties(ctx.physical, self.format.format)
        };
        if !props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::BLIT_DST)
        {
            return Err(VkError::Unsupported(format!(
                "swapchain format {:?} cannot be a blit destination",
                self.format.format
            )));
        }
        // SAFETY: valid physical device and surface.
        let modes = unsafe {
            self.surface_loader
                .get_physical_device_surface_present_modes(ctx.physical, self.surface)
        }
        .check("vkGetPhysicalDeviceSurfacePresentModesKHR")?;
        self.present_mode = pick_present_mode(&modes, vsync);

        let cbs = ctx.allocate_command_buffers(FRAMES_IN_FLIGHT as u32)?;
        for cb in cbs {
            let mut f = FrameSync {
                image_available: vk::Semaphore::null(),
                in_flight: vk::Fence::null(),
                serial: 0,
                cb,
            };
            let made = (|| -> VkResult<()> {
                f.image_available = create_semaphore(ctx)?;
                let info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
                // SAFETY: valid device and create info.
                f.in_flight =
                    unsafe { ctx.device.create_fence(&info, None) }.check("vkCreateFence")?;
                Ok(())
            })();
            // Pushed even when half made: `destroy` skips null handles.
            self.frames.push(f);
            made?;
        }
        Ok(())
    }

    pub fn window(&self) -> &Arc<W> {
        &self.window
    }

    /// The swapchain's size (0×0 while paused).
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    pub fn format(&self) -> vk::Format {
        self.format.format
    }

    pub fn present_mode(&self) -> vk::PresentModeKHR {
        self.present_mode
    }

    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    /// Is there a swapchain to render into?
    pub fn is_active(&self) -> bool {
        self.swapchain != vk::SwapchainKHR::null()
    }

    /// Frames acquired while the frame before them was still executing on the GPU.
    pub fn overlapped_frames(&self) -> u64 {
        self.overlapped
    }

    /// Wait until every submitted frame completed (before touching resources they use).
    pub fn wait_frames(&self, ctx: &Context) -> VkResult<()> {
        let fences: Vec<vk::Fence> = self
            .frames
            .iter()
            .map(|f| f.in_flight)
            .filter(|f| *f != vk::Fence::null())
            .collect();
        if fences.is_empty() {
            return Ok(());
        }
        // Our own fences; each is signalled or pending on a submitted batch.
        ctx.wait_fences(&fences, "the frames in flight")?;
        ctx.completed(self.frames.iter().map(|f| f.serial).max().unwrap_or(0));
        Ok(())
    }

    /// (Re)create the swapchain for a window of `size` (used where the surface leaves the
    /// extent to the application). Returns false, with no swapchain left, when the surface
    /// or `size` is 0×0 (minimised): rendering pauses until the next successful call.
    pub fn recreate(&mut self, ctx: &Context, size: vk::Extent2D) -> VkResult<bool> {
        self.wait_frames(ctx)?;
        ctx.wait_idle()?;
        if size.width == 0 || size.height == 0 {
            self.drop_swapchain(ctx);
            return Ok(false);
        }
        // SAFETY: valid physical device and surface.
        let caps = unsafe {
            self.surface_loader
                .get_physical_device_surface_capabilities(ctx.physical, self.surface)
        }
        .check("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: size
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            self.drop_swapchain(ctx);
            return Ok(false);
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let mut usage = vk::ImageUsageFlags::TRANSFER_DST;
        if !caps.supported_usage_flags.contains(usage) {
            return Err(VkError::Unsupported(
                "swapchain images cannot be transfer destinations".into(),
            ));
        }
        // For screenshots of the presented image.
        if caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_SRC)
        {
            usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let old = self.swapchain;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(self.format.format)
            .image_color_space(self.format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(self.present_mode)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: valid surface; `old` (if any) is retired by this call and destroyed below
        // once no frame uses it (the device is idle).
        let swapchain =
            unsafe { self.loader.create_swapchain(&info, None) }.check("vkCreateSwapchainKHR");
        // The old swapchain is retired either way.
        self.drop_swapchain(ctx);
        self.swapchain = swapchain?;
        // SAFETY: the swapchain was just created.
        self.images = unsafe { self.loader.get_swapchain_images(self.swapchain) }
            .check("vkGetSwapchainImagesKHR")?;
        for _ in 0..self.images.len() {
            let s = create_semaphore(ctx)?;
            self.render_finished.push(s);
        }
        self.extent = extent;
        self.usage = usage;
        log::info!(
            "swapchain {}x{} {:?} {:?}, {} images",
            extent.width,
            extent.height,
            self.format.format,
            self.present_mode,
            self.images.len()
        );
        Ok(true)
    }

    /// Destroy the swapchain and its per-image semaphores (the device must be idle).
    fn drop_swapchain(&mut self, ctx: &Context) {
        for s in self.render_finished.drain(..) {
            // SAFETY: the device is idle: no submission or present waits on it any more.
            unsafe { ctx.device.destroy_semaphore(s, None) };
        }
        if self.swapchain != vk::SwapchainKHR::null() {
            // SAFETY: the device is idle; no image of this swapchain is in use.
            unsafe { self.loader.destroy_swapchain(self.swapchain, None) };
        }
        self.swapchain = vk::SwapchainKHR::null();
        self.images.clear();
        self.extent = vk::Extent2D::default();
    }

    /// Wait for this slot's previous frame, then acquire the next swapchain image.
    pub fn acquire(&mut self, ctx: &Context) -> VkResult<Acquired> {
        if !self.is_active() {
            return Ok(Acquired::Paused);
        }
        let n = self.frames.len();
        let prev = &self.frames[(self.slot + n - 1) % n];
        if n > 1 && prev.serial > 0 && prev.in_flight != vk::Fence::null() {
            // SAFETY: our own fence, valid; a status query has no side effects.
            if let Ok(false) = unsafe { ctx.device.get_fence_status(prev.in_flight) } {
                self.overlapped += 1;
            }
        }
        let f = &self.frames[self.slot];
        // Our own fence (signalled at creation or by this slot's last submit): the frame
        // submitted FRAMES_IN_FLIGHT frames ago.
        ctx.wait_fences(&[f.in_flight], "the previous frame")?;
        ctx.completed(f.serial);
        // SAFETY: valid swapchain; the semaphore is unsignalled (its last acquire was
        // waited on by the submit this fence guards, or the acquire failed).
        let r = unsafe {
            self.loader.acquire_next_image(
                self.swapchain,
                u64::MAX,
                f.image_available,
                vk::Fence::null(),
            )
        };
        match r {
            Ok((image_index, suboptimal)) => Ok(Acquired::Frame(Frame {
                slot: self.slot,
                image_index,
                suboptimal,
            })),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(result) => Err(VkError::Call {
                call: "vkAcquireNextImageKHR",
                result,
            }),
        }
    }

    /// A host buffer a frame can be copied into by `draw` (None when the swapchain images
    /// cannot be transfer sources).
    pub fn create_capture_buffer(&self, ctx: &Context) -> VkResult<Option<Buffer>> {
        if !self.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC) || !self.is_active() {
            return Ok(None);
        }
        let size = self.extent.width as u64 * self.extent.height as u64 * 4;
        ctx.create_buffer(
            "screenshot",
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )
        .map(Some)
    }

    /// RGBA8 (top row first) of a buffer filled by `draw` (after `wait_frames`).
    pub fn capture_rgba(&self, buffer: &Buffer) -> VkResult<Vec<u8>> {
        let mut data = buffer.read()?.to_vec();
        if matches!(
            self.format.format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
        ) {
            for p in data.chunks_exact_mut(4) {
                p.swap(0, 2);
            }
        }
        Ok(data)
    }

    /// Record the frame (`record`, then the blit of `src` — in TRANSFER_SRC_OPTIMAL — into
    /// the acquired image, and a copy into `capture` if given), submit and present.
    pub fn draw(
        &mut self,
        ctx: &Context,
        frame: Frame,
        src: BlitSource,
        capture: Option<&Buffer>,
        record: impl FnOnce(&Cmd),
    ) -> VkResult<Presented> {
        // SAFETY: valid physical device; a plain property query.
        let src_props = unsafe {
            ctx.instance
                .get_physical_device_format_properties(ctx.physical, src.format)
        };
        if !src_props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::BLIT_SRC)
        {
            return Err(VkError::Unsupported(format!(
                "{:?} cannot be a blit source",
                src.format
            )));
        }
        // Scaling blits filter linearly where the format allows it.
        let filter = if src.extent == self.extent
            || !src_props
                .optimal_tiling_features
                .contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR)
        {
            vk::Filter::NEAREST
        } else {
            vk::Filter::LINEAR
        };
        // Reserved before recording (an owner dropped meanwhile outlives this frame).
        self.frames[frame.slot].serial = ctx.next_submission();
        let f = &self.frames[frame.slot];
        let image = self.images[frame.image_index as usize];
        let signal = self.render_finished[frame.image_index as usize];
        // SAFETY: the fence wait in `acquire` guarantees the command buffer is not pending;
        // the pool has RESET_COMMAND_BUFFER.
        unsafe {
            ctx.device
                .reset_command_buffer(f.cb, vk::CommandBufferResetFlags::empty())
        }
        .check("vkResetCommandBuffer")?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the command buffer is in the initial state.
        unsafe { ctx.device.begin_command_buffer(f.cb, &begin) }.check("vkBeginCommandBuffer")?;
        let cmd = Cmd {
            device: &ctx.device,
            cb: f.cb,
            split: None,
        };
        record(&cmd);
        let capture =
            capture.filter(|b| b.size >= self.extent.width as u64 * self.extent.height as u64 * 4);
        record_blit(&cmd, src, image, self.extent, filter, capture);
        // SAFETY: recording state.
        unsafe { ctx.device.end_command_buffer(f.cb) }.check("vkEndCommandBuffer")?;

        let waits = [f.image_available];
        let stages = [vk::PipelineStageFlags::TRANSFER];
        let cbs = [f.cb];
        let signals = [signal];
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cbs)
            .signal_semaphores(&signals)];
        // SAFETY: the fence is signalled and not waited on by anyone else.
        unsafe { ctx.device.reset_fences(&[f.in_flight]) }.check("vkResetFences")?;
        // SAFETY: the command buffer is executable; the acquire semaphore will be signalled
        // by the acquire; the render-finished semaphore of this image is unsignalled (its
        // last present consumed it); the fence was just reset.
        let submitted = unsafe { ctx.device.queue_submit(ctx.queue, &submit, f.in_flight) }
            .check("vkQueueSubmit");
        if let Err(e) = submitted {
            // Nothing will signal the reset fence: replace it by a signalled one so later
            // waits (teardown) do not block forever.
            let info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            // SAFETY: the failed submit left the fence unused; valid device and create info.
            unsafe {
                ctx.device.destroy_fence(f.in_flight, None);
                self.frames[frame.slot].in_flight =
                    ctx.device.create_fence(&info, None).unwrap_or_default();
            }
            return Err(e);
        }
        self.slot = (self.slot + 1) % self.frames.len();

        let swapchains = [self.swapchain];
        let indices = [frame.image_index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signals)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired and transitioned to PRESENT_SRC_KHR by the submit
        // that signals the waited semaphore.
        let r = unsafe { self.loader.queue_present(ctx.queue, &present) };
        match r {
            Ok(false) if !frame.suboptimal => Ok(Presented::Ok),
            Ok(_) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Presented::NeedsRecreate),
            Err(result) => Err(VkError::Call {
                call: "vkQueuePresentKHR",
                result,
            }),
        }
    }

    /// Wait for the GPU, destroy the swapchain, the synchronisation objects and the
    /// surface; the window may be dropped afterwards.
    pub fn destroy(mut self, ctx: &Context) {
        let _ = self.wait_frames(ctx);
        let _ = ctx.wait_idle();
        self.drop_swapchain(ctx);
        for f in self.frames.drain(..) {
            // SAFETY: the device is idle; these objects are ours and unused.
            unsafe {
                if f.image_available != vk::Semaphore::null() {
                    ctx.device.destroy_semaphore(f.image_available, None);
                }
                if f.in_flight != vk::Fence::null() {
                    ctx.device.destroy_fence(f.in_flight, None);
                }
                ctx.device.free_command_buffers(ctx.command_pool, &[f.cb]);
            }
        }
        // SAFETY: the swapchain made from the surface is destroyed; the window (kept alive
        // by `self.window`) still exists.
        unsafe { self.surface_loader.destroy_surface(self.surface, None) };
    }
}

fn create_semaphore(ctx: &Context) -> VkResult<vk::Semaphore> {
    // SAFETY: valid device and create info.
    unsafe {
        ctx.device
            .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
    }
    .check("vkCreateSemaphore")
}

#[allow(clippy::too_many_arguments)]
fn swapchain_barrier(
    cmd: &Cmd,
    image: vk::Image,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
    src_stage: vk::PipelineStageFlags,
    src_access: vk::AccessFlags,
    dst_stage: vk::PipelineStageFlags,
    dst_access: vk::AccessFlags,
) {
    let color = super::commands::layers(vk::ImageAspectFlags::COLOR, 0, 1);
    cmd.raw_image_barrier(
        image,
        color,
        (old, new),
        (src_stage, src_access),
        (dst_stage, dst_access),
    );
}

/// UNDEFINED → TRANSFER_DST, blit `src` over the whole image, (→ TRANSFER_SRC, copy to
/// `capture`,) → PRESENT_SRC. The first barrier's source stage is TRANSFER, the stage the
/// submit waits for the acquire semaphore at, so the transition follows the acquire.
fn record_blit(
    cmd: &Cmd,
    src: BlitSource,
    image: vk::Image,
    extent: vk::Extent2D,
    filter: vk::Filter,
    capture: Option<&Buffer>,
) {
    swapchain_barrier(
        cmd,
        image,
        vk::ImageLayout::UNDEFINED,
        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::empty(),
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
    );
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let corner = |e: vk::Extent2D| vk::Offset3D {
        x: e.width as i32,
        y: e.height as i32,
        z: 1,
    };
    let region = [vk::ImageBlit {
        src_subresource: layers,
        src_offsets: [vk::Offset3D::default(), corner(src.extent)],
        dst_subresource: layers,
        dst_offsets: [vk::Offset3D::default(), corner(extent)],
    }];
    // SAFETY: recording state; `src` is in TRANSFER_SRC_OPTIMAL (the renderer's contract)
    // with its writes made visible to transfer by the composite pass's dependency; the
    // swapchain image was just transitioned to TRANSFER_DST_OPTIMAL; both formats support
    // blits and the filter (checked in `init` and `draw`).
    unsafe {
        cmd.device.cmd_blit_image(
            cmd.cb,
            src.image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &region,
            filter,
        )
    };
    let Some(buffer) = capture else {
        swapchain_barrier(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::PRESENT_SRC_KHR,
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::BOTTOM_OF_PIPE,
            vk::AccessFlags::empty(),
        );
        return;
    };
    swapchain_barrier(
        cmd,
        image,
        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_READ,
    );
    let copy = [vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: layers,
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        },
    }];
    // SAFETY: recording state; the image is in TRANSFER_SRC_OPTIMAL and the buffer holds
    // width × height × 4 bytes (checked by the caller).
    unsafe {
        cmd.device.cmd_copy_image_to_buffer(
            cmd.cb,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer.buffer,
            &copy,
        )
    };
    swapchain_barrier(
        cmd,
        image,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        vk::ImageLayout::PRESENT_SRC_KHR,
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::empty(),
        vk::PipelineStageFlags::BOTTOM_OF_PIPE,
        vk::AccessFlags::empty(),
    );
    cmd.memory_barrier(
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
        vk::PipelineStageFlags::HOST,
        vk::AccessFlags::HOST_READ,
    );
}
