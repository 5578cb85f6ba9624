//! Presentation to a window: an ash-window surface, a swapchain (recreated on resize,
//! `VK_ERROR_OUT_OF_DATE_KHR` and suboptimal results), and frames in flight: the headless
//! `FrameRing`'s slots (a fence and a command buffer each) with an acquire semaphore per
//! slot, and a render-finished semaphore per swapchain image. A window is the ring plus
//! a surface: both drive `Renderer::frame` through `FrameTarget`.
//!
//! The caller records its frame into the command buffer `Presenter::draw` hands it; `draw`
//! then blits a colour image (the renderer's R8G8B8A8 display image) into the acquired
//! swapchain image — the blit converts RGBA → BGRA and scales if the sizes differ — with
//! the layout transitions around it, submits and presents. Optionally the presented image
//! is also copied to a host buffer (screenshots of exactly what is shown).
//!
//! The surface holds an `Arc` of the window, so the window cannot be dropped before the
//! surface is destroyed.

use super::fault::{Call, Effect};
use super::frames::FRAMES_IN_FLIGHT;
use super::retire::Owned;
use super::{Buffer, Check, Cmd, Context, FrameRing, Image, VkError, VkResult};
use ash::vk;
use ash::vk::{AccessFlags as Access, ImageLayout as Layout, PipelineStageFlags as Stage};
use gpu_allocator::MemoryLocation;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle, RawDisplayHandle};
use std::ffi::c_char;
use std::sync::Arc;

/// Instance extensions a surface on this display needs (for `ContextOptions`).
pub fn surface_extensions(display: RawDisplayHandle) -> VkResult<Vec<*const c_char>> {
    ash_window::enumerate_required_extensions(display)
        .map(|e| e.to_vec())
        .check("vkEnumerateInstanceExtensionProperties (surface extensions)")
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

/// A window's surface, swapchain and frame slots, freed by `Drop` (which waits for the
/// device first); drop it before the window's `Context`.
pub struct Presenter<W> {
    /// For `Drop`: the device the swapchain belongs to, and the context's deletion queue
    /// (closed once the context is gone).
    device: ash::Device,
    bin: super::retire::Bin,
    window: Arc<W>,
    surface_loader: ash::khr::surface::Instance,
    surface: vk::SurfaceKHR,
    loader: ash::khr::swapchain::Device,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    /// One per swapchain image (signalled by the submit, waited by the present).
    render_finished: Vec<Owned<vk::Semaphore>>,
    format: vk::SurfaceFormatKHR,
    present_mode: vk::PresentModeKHR,
    extent: vk::Extent2D,
    usage: vk::ImageUsageFlags,
    /// The frame slots (command buffer and fence each).
    ring: FrameRing,
    /// One per slot: signalled by the acquire, waited by the slot's submit.
    image_available: Vec<Owned<vk::Semaphore>>,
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
        // The frame slots first: they free themselves if anything after them fails.
        let ring = ctx.frame_ring()?;
        let image_available = (0..FRAMES_IN_FLIGHT)
            .map(|_| ctx.create_semaphore())
            .collect::<VkResult<Vec<_>>>()?;
        // SAFETY: the handles are valid for the window, and the `Arc` stored in the
        // presenter keeps the window alive until the surface is destroyed in `destroy`.
        let surface =
            unsafe { ash_window::create_surface(&ctx.entry, &ctx.instance, display, handle, None) }
                .check("vkCreateSurfaceKHR")?;
        let surface_loader = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        let loader = ash::khr::swapchain::Device::new(&ctx.instance, &ctx.device);
        let mut p = Presenter {
            device: ctx.device.clone(),
            bin: ctx.bin.clone(),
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
            ring,
            image_available,
        };
        // On failure, dropping `p` frees the surface.
        p.init(ctx, vsync)?;
        Ok(p)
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
        self.ring.overlapped_frames()
    }

    /// Wait until every submitted frame completed (before touching resources they use).
    pub fn wait_frames(&self, ctx: &Context) -> VkResult<()> {
        self.ring.wait_all(ctx)
    }

    /// (Re)create the swapchain for a window of `size` (used where the surface leaves the
    /// extent to the application). Returns false, with no swapchain left, when the surface
    /// or `size` is 0×0 (minimised): rendering pauses until the next successful call.
    pub fn recreate(&mut self, ctx: &Context, size: vk::Extent2D) -> VkResult<bool> {
        self.wait_frames(ctx)?;
        ctx.wait_idle()?;
        if size.width == 0 || size.height == 0 {
            self.drop_swapchain();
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
            self.drop_swapchain();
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
        self.drop_swapchain();
        self.swapchain = swapchain?;
        // SAFETY: the swapchain was just created.
        self.images = unsafe { self.loader.get_swapchain_images(self.swapchain) }
            .check("vkGetSwapchainImagesKHR")?;
        for _ in 0..self.images.len() {
            self.render_finished.push(ctx.create_semaphore()?);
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

    /// Wait for this slot's previous frame, then acquire the next swapchain image.
    pub fn acquire(&mut self, ctx: &Context) -> VkResult<Acquired> {
        if !self.is_active() {
            return Ok(Acquired::Paused);
        }
        // The frame submitted FRAMES_IN_FLIGHT frames ago in this slot has completed.
        let slot = self.ring.begin(ctx)?;
        const AT: &str = "at vkAcquireNextImageKHR";
        ctx.check_not_lost(AT)?;
        let mut injected_suboptimal = false;
        match ctx.injected(Call::Acquire) {
            Some((Effect::DeviceLost, rule)) => return Err(ctx.device_lost(AT, Some(rule))),
            Some((Effect::NoImage, rule)) => {
                // What a window system that never releases an image looks like: the
                // bounded wait runs out.
                std::thread::sleep(ctx.fence_timeout);
                return Err(no_image(
                    ctx,
                    &format!(" (injected by BOUNCE_FAULT={rule})"),
                ));
            }
            Some((Effect::OutOfDate, _)) => return Ok(Acquired::OutOfDate),
            Some((Effect::Suboptimal, _)) => injected_suboptimal = true,
            None => {}
        }
        // Bounded like a fence wait: a swapchain that never hands out an image is an
        // error, not a hung window.
        let timeout = u64::try_from(ctx.fence_timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: valid swapchain; the semaphore is unsignalled (its last acquire was
        // waited on by the submit this fence guards, or the acquire failed).
        let r = unsafe {
            self.loader.acquire_next_image(
                self.swapchain,
                timeout,
                self.image_available[slot].raw(),
                vk::Fence::null(),
            )
        };
        match r {
            Ok((image_index, suboptimal)) => Ok(Acquired::Frame(Frame {
                slot,
                image_index,
                suboptimal: suboptimal || injected_suboptimal,
            })),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => Err(no_image(ctx, "")),
            Err(vk::Result::ERROR_DEVICE_LOST) => Err(ctx.device_lost(AT, None)),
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
        let image = self.images[frame.image_index as usize];
        let signal = self.render_finished[frame.image_index as usize].raw();
        let extent = self.extent;
        let capture = capture.filter(|b| b.size >= extent.width as u64 * extent.height as u64 * 4);
        // The blit waits for the acquire; the present waits for the submit.
        let waits = [(self.image_available[frame.slot].raw(), Stage::TRANSFER)];
        self.ring.end(ctx, &waits, &[signal], |cmd, _| {
            record(cmd);
            record_blit(cmd, src, image, extent, filter, capture);
        })?;

        let signals = [signal];
        let swapchains = [self.swapchain];
        let indices = [frame.image_index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signals)
            .swapchains(&swapchains)
            .image_indices(&indices);
        const AT: &str = "at vkQueuePresentKHR";
        ctx.check_not_lost(AT)?;
        // SAFETY: the image was acquired and transitioned to PRESENT_SRC_KHR by the submit
        // that signals the waited semaphore.
        let r = unsafe { self.loader.queue_present(ctx.queue, &present) };
        // Injected after the real present, which releases the image either way.
        let injected = ctx.injected(Call::Present);
        match (r, injected) {
            (Err(vk::Result::ERROR_DEVICE_LOST), _) => Err(ctx.device_lost(AT, None)),
            (_, Some((Effect::DeviceLost, rule))) => Err(ctx.device_lost(AT, Some(rule))),
            (Ok(false), None) if !frame.suboptimal => Ok(Presented::Ok),
            (Ok(_) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR), _) => Ok(Presented::NeedsRecreate),
            (Err(result), _) => Err(VkError::Call {
                call: "vkQueuePresentKHR",
                result,
            }),
        }
    }
}

/// The error of an acquire that got no image within the wait timeout.
fn no_image(ctx: &Context, injected: &str) -> VkError {
    VkError::Gpu(format!(
        "the swapchain handed out no image within {:?} (BOUNCE_FENCE_TIMEOUT_S); the window \
         system or the device may be hung{injected}",
        ctx.fence_timeout
    ))
}

impl<W> Presenter<W> {
    /// Destroy the swapchain and its per-image semaphores (the device must be idle).
    fn drop_swapchain(&mut self) {
        // Retired: destroyed once the submissions so far completed.
        self.render_finished.clear();
        if self.swapchain != vk::SwapchainKHR::null() {
            // SAFETY: the device is idle; no image of this swapchain is in use.
            unsafe { self.loader.destroy_swapchain(self.swapchain, None) };
        }
        self.swapchain = vk::SwapchainKHR::null();
        self.images.clear();
        self.extent = vk::Extent2D::default();
    }
}

impl<W> Drop for Presenter<W> {
    /// Wait for the GPU, destroy the swapchain, its semaphores and the surface (the slots
    /// and the acquire semaphores are retired by their owners); the window may be dropped
    /// afterwards.
    fn drop(&mut self) {
        if self.bin.is_closed() {
            log::error!(
                "a presenter was dropped after its context: its swapchain and surface leak \
                 (drop the presenter before the Context)"
            );
            return;
        }
        // SAFETY: the device is alive (its context is not closed); waiting for idle covers
        // every submission and present that uses the swapchain.
        let _ = unsafe { self.device.device_wait_idle() };
        self.drop_swapchain();
        // SAFETY: the swapchain made from the surface is destroyed; the window (kept alive
        // by `self.window`) still exists.
        unsafe { self.surface_loader.destroy_surface(self.surface, None) };
    }
}

/// One window frame as a `FrameTarget`: `begin_frame` acquires a swapchain image, and
/// `end_frame` records the renderer's commands, then the blit of `src` into that image (and
/// the copy into `capture`), submits and presents. `outcome` says what happened.
pub struct WindowFrame<'a, W> {
    presenter: &'a mut Presenter<W>,
    src: BlitSource,
    capture: Option<&'a Buffer>,
    frame: Option<Frame>,
    outcome: WindowOutcome,
}

#[derive(Debug, PartialEq, Eq)]
pub enum WindowOutcome {
    /// `begin_frame` was not called, or no frame was submitted.
    None,
    /// The acquire reported `VK_ERROR_OUT_OF_DATE_KHR`: recreate the swapchain.
    OutOfDate,
    /// No swapchain (the window is 0×0).
    Paused,
    Presented(Presented),
}

impl<'a, W> WindowFrame<'a, W> {
    pub fn new(
        presenter: &'a mut Presenter<W>,
        src: BlitSource,
        capture: Option<&'a Buffer>,
    ) -> Self {
        WindowFrame {
            presenter,
            src,
            capture,
            frame: None,
            outcome: WindowOutcome::None,
        }
    }

    /// What the frame did (after `Renderer::frame`).
    pub fn into_outcome(self) -> WindowOutcome {
        self.outcome
    }
}

impl<W: HasDisplayHandle + HasWindowHandle> super::FrameTarget for WindowFrame<'_, W> {
    fn begin_frame(&mut self, ctx: &Context) -> VkResult<Option<usize>> {
        match self.presenter.acquire(ctx)? {
            Acquired::Frame(f) => {
                let slot = f.slot();
                self.frame = Some(f);
                Ok(Some(slot))
            }
            Acquired::OutOfDate => {
                self.outcome = WindowOutcome::OutOfDate;
                Ok(None)
            }
            Acquired::Paused => {
                self.outcome = WindowOutcome::Paused;
                Ok(None)
            }
        }
    }

    fn end_frame(
        &mut self,
        ctx: &Context,
        record: &mut dyn FnMut(&Cmd) -> VkResult<()>,
    ) -> VkResult<()> {
        let frame = self
            .frame
            .take()
            .ok_or_else(|| VkError::Unsupported("a window frame ended before it began".into()))?;
        let mut recorded = Ok(());
        let presented = self
            .presenter
            .draw(ctx, frame, self.src, self.capture, |cmd| {
                recorded = record(cmd)
            })?;
        self.outcome = WindowOutcome::Presented(presented);
        recorded
    }
}

/// A barrier on a swapchain image's colour: `layouts` is (old, new); `src` and `dst` are
/// (stage, access).
fn swapchain_barrier(
    cmd: &Cmd,
    image: vk::Image,
    layouts: (vk::ImageLayout, vk::ImageLayout),
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let color = super::resources::layers(vk::ImageAspectFlags::COLOR, 0, 1);
    cmd.raw_image_barrier(image, color, layouts, src, dst);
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
        (Layout::UNDEFINED, Layout::TRANSFER_DST_OPTIMAL),
        (Stage::TRANSFER, Access::empty()),
        (Stage::TRANSFER, Access::TRANSFER_WRITE),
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
            Layout::TRANSFER_SRC_OPTIMAL,
            image,
            Layout::TRANSFER_DST_OPTIMAL,
            &region,
            filter,
        )
    };
    let Some(buffer) = capture else {
        swapchain_barrier(
            cmd,
            image,
            (Layout::TRANSFER_DST_OPTIMAL, Layout::PRESENT_SRC_KHR),
            (Stage::TRANSFER, Access::TRANSFER_WRITE),
            (Stage::BOTTOM_OF_PIPE, Access::empty()),
        );
        return;
    };
    swapchain_barrier(
        cmd,
        image,
        (Layout::TRANSFER_DST_OPTIMAL, Layout::TRANSFER_SRC_OPTIMAL),
        (Stage::TRANSFER, Access::TRANSFER_WRITE),
        (Stage::TRANSFER, Access::TRANSFER_READ),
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
            Layout::TRANSFER_SRC_OPTIMAL,
            buffer.buffer,
            &copy,
        )
    };
    swapchain_barrier(
        cmd,
        image,
        (Layout::TRANSFER_SRC_OPTIMAL, Layout::PRESENT_SRC_KHR),
        (Stage::TRANSFER, Access::empty()),
        (Stage::BOTTOM_OF_PIPE, Access::empty()),
    );
    cmd.memory_barrier(
        Stage::TRANSFER,
        Access::TRANSFER_WRITE,
        Stage::HOST,
        Access::HOST_READ,
    );
}
