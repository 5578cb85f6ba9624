//! The window overlay's painter: egui's meshes, drawn by egui-ash-renderer over a colour
//! image whose content is kept (load op LOAD), in a render pass of its own. The frame
//! records it as its `ui` pass (`renderer::Overlay`), after the composite, so the
//! timestamps, the barriers and the screenshots see it like any other pass.
//!
//! The painter lives as long as the window, not the renderer: egui sends its font atlas
//! once, so a renderer rebuilt for new settings keeps the overlay's textures. The
//! framebuffer follows the target image (a resize or a new renderer makes a new one).

use super::{Check, Cmd, Context, Image, Owned, RenderPassDesc, SubpassDesc, VkError, VkResult};
use ash::vk;
use egui_ash_renderer::{allocator::DefaultAllocator, Options, RenderMode, Renderer};
use std::mem::ManuallyDrop;

fn painter_error(call: &'static str, e: egui_ash_renderer::RendererError) -> VkError {
    match e {
        egui_ash_renderer::RendererError::Vulkan(result) => VkError::Call { call, result },
        other => VkError::Gpu(format!("{call}: {other}")),
    }
}

pub struct OverlayPainter {
    device: ash::Device,
    queue: vk::Queue,
    /// Texture uploads only (egui-ash-renderer submits them and waits for the queue).
    upload_pool: vk::CommandPool,
    render_pass: Owned<vk::RenderPass>,
    /// The framebuffer of the last target: (its view, its extent, the framebuffer).
    framebuffer: Option<(vk::ImageView, vk::Extent2D, Owned<vk::Framebuffer>)>,
    painter: ManuallyDrop<Renderer<DefaultAllocator>>,
}

impl OverlayPainter {
    /// A painter for colour images of `format` (sRGB formats get linear output from the
    /// shader; the attachment encodes it) that the frame leaves in TRANSFER_SRC_OPTIMAL
    /// (the composite's final layout) and reads after it there.
    pub fn new(ctx: &Context, format: vk::Format, frames_in_flight: usize) -> VkResult<Self> {
        let attachment = vk::AttachmentDescription::default()
            .format(format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
        use vk::AccessFlags as A;
        use vk::PipelineStageFlags as S;
        let render_pass = ctx.create_render_pass(&RenderPassDesc {
            attachments: vec![attachment],
            subpasses: vec![SubpassDesc {
                colors: vec![0],
                inputs: vec![],
                depth: None,
            }],
            external: super::External {
                // The composite's writes, which the load reads, and last frame's copies
                // out of the image, which this pass's writes follow.
                readers_before: S::COLOR_ATTACHMENT_OUTPUT | S::TRANSFER,
                readers_after: (S::TRANSFER, A::TRANSFER_READ),
                writers_before: (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE),
            },
        })?;
        // SAFETY: valid device and queue family; destroyed in Drop.
        let upload_pool = unsafe {
            ctx.device.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(ctx.queue_family)
                    .flags(vk::CommandPoolCreateFlags::TRANSIENT),
                None,
            )
        }
        .check("vkCreateCommandPool")?;
        let options = Options {
            in_flight_frames: frames_in_flight,
            enable_depth_test: false,
            enable_depth_write: false,
            srgb_framebuffer: is_srgb(format),
        };
        let painter = Renderer::with_default_allocator(
            &ctx.instance,
            ctx.physical,
            ctx.device.clone(),
            RenderMode::RenderPass(render_pass.raw()),
            options,
        )
        .map_err(|e| {
            // SAFETY: the pool is unused.
            unsafe { ctx.device.destroy_command_pool(upload_pool, None) };
            painter_error("egui-ash-renderer: creating the overlay painter", e)
        })?;
        Ok(OverlayPainter {
            device: ctx.device.clone(),
            queue: ctx.queue,
            upload_pool,
            render_pass,
            framebuffer: None,
            painter: ManuallyDrop::new(painter),
        })
    }

    /// Apply egui's texture changes (before the frame that draws with them). Uploads
    /// submit and wait for the queue; frees are applied by `free_textures`.
    pub fn set_textures(&mut self, delta: &egui::TexturesDelta) -> VkResult<()> {
        for (id, deltas) in &delta.set {
            for d in deltas {
                self.painter
                    .set_texture(self.queue, self.upload_pool, *id, d)
                    .map_err(|e| painter_error("egui-ash-renderer: uploading a texture", e))?;
            }
        }
        Ok(())
    }

    /// Free textures egui no longer uses: only once no frame in flight samples them
    /// (the caller waited for its frames).
    pub fn free_textures(&mut self, ids: &[egui::TextureId]) -> VkResult<()> {
        for id in ids {
            self.painter
                .free_texture(*id)
                .map_err(|e| painter_error("egui-ash-renderer: freeing a texture", e))?;
        }
        Ok(())
    }

    /// The framebuffer over `target` (outside the command buffer; a new target, after a
    /// resize or a rebuilt renderer, gets a new one and the old one is retired).
    pub fn prepare(&mut self, ctx: &Context, target: &Image) -> VkResult<()> {
        let stale = self
            .framebuffer
            .as_ref()
            .is_none_or(|(view, extent, _)| *view != target.view || *extent != target.extent);
        if stale {
            let fb =
                ctx.create_framebuffer(self.render_pass.raw(), &[target.view], target.extent)?;
            self.framebuffer = Some((target.view, target.extent, fb));
        }
        Ok(())
    }

    /// Record the meshes over `target` (in TRANSFER_SRC_OPTIMAL, left there; `prepare`d).
    /// The frame placed the barrier after the composite's writes
    /// (`Access::ColorAttachmentLoad`).
    pub fn record(
        &mut self,
        cmd: &Cmd,
        target: &Image,
        pixels_per_point: f32,
        primitives: &[egui::ClippedPrimitive],
    ) -> VkResult<()> {
        let Some((_, extent, fb)) = self
            .framebuffer
            .as_ref()
            .filter(|(view, _, _)| *view == target.view)
        else {
            return Err(VkError::Interface(
                "the overlay was recorded over an image it was not prepared for".into(),
            ));
        };
        cmd.begin_render_pass(self.render_pass.raw(), fb.raw(), *extent, &[]);
        let drawn = self
            .painter
            .cmd_draw(cmd.raw(), *extent, pixels_per_point, primitives)
            .map_err(|e| painter_error("egui-ash-renderer: recording the overlay", e));
        cmd.end_render_pass();
        drawn
    }
}

impl Drop for OverlayPainter {
    fn drop(&mut self) {
        // SAFETY: the caller waited for every frame that drew with the painter (the
        // window drops it after its final wait); the pool's command buffers were freed
        // after each upload.
        unsafe {
            let _ = self.device.queue_wait_idle(self.queue);
            ManuallyDrop::drop(&mut self.painter);
            self.device.destroy_command_pool(self.upload_pool, None);
        }
    }
}

fn is_srgb(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::R8G8B8A8_SRGB | vk::Format::B8G8R8A8_SRGB | vk::Format::A8B8G8R8_SRGB_PACK32
    )
}
