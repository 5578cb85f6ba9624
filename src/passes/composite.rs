//! Composite (thesis §1.2): final = direct + albedo · ambient · AO, written as linear HDR
//! and as an sRGB display image (exposure, clamp, sRGB encode by the attachment format).
//! Also writes the buffer views of `bounce render --view`.

use super::gbuffer::RADIANCE_FORMAT;
use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::{Bind, Cmd, Context, GraphicsPipelineDesc, Image, ImageDesc};
use crate::gpu::{Objects, RenderPassDesc, VkError, VkResult};
use crate::shaders;
use crate::shared;
use ash::vk;

/// Everything it samples (which of them a view shows: `renderer::view_reads`), and its
/// two colour attachments.
pub const DECL: PassDecl = crate::decl!(
    "composite", Composite;
    FragmentRead: Direct, Albedo, Normal, Position, Ao, AoRaw, Indirect, IndirectLowres,
        RsmPosition, RsmNormal, RsmFlux;
    ColorAttachment: FinalHdr, FinalLdr
);

pub const LDR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

pub use crate::settings::AoTerm;

pub struct Composite {
    /// 1×1 stand-in for inputs this frame does not produce.
    _dummy: Image,
    /// 1×1, one-layer 2D-array stand-in for the RSM (`sampler2DArray`) inputs.
    _dummy_array: Image,
    extent: vk::Extent2D,
    render_pass: vk::RenderPass,
    framebuffer: vk::Framebuffer,
    set: vk::DescriptorSet,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    _objects: Objects,
}

impl Composite {
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        frame_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Self> {
        let extent = targets.extent();
        let (hdr, ldr) = (targets.get(Res::FinalHdr)?, targets.get(Res::FinalLdr)?);
        let ((), mut built) = ctx.build(|b| {
            // Inputs that this frame does not produce are bound to a 1×1 zero image.
            let one = |name| ImageDesc {
                name,
                width: 1,
                height: 1,
                format: RADIANCE_FORMAT,
                usage: vk::ImageUsageFlags::SAMPLED,
            };
            let zero = [0u8; 16];
            b.image(ctx.create_image_with_data(&one("composite dummy"), &zero)?);
            b.image(ctx.create_array_image_with_data(&one("composite dummy array"), 1, &zero)?);
            Ok(())
        })?;
        let [dummy, dummy_array] = built.take_images();
        let mut objects = ctx.objects();
        // Its two colour attachments, and who reads them after it: the readback copy (and
        // the presentation blit, also a transfer read), last frame's and this one's.
        let layout = super::render_pass_layout(&[&DECL]).map_err(VkError::Interface)?;
        debug_assert_eq!(layout.attachments, [Res::FinalHdr, Res::FinalLdr]);
        let render_pass = objects.keep(ctx.create_render_pass(&RenderPassDesc {
            attachments: vec![
                crate::gpu::written_for_copy(hdr.format),
                crate::gpu::written_for_copy(ldr.format),
            ],
            subpasses: layout.subpasses,
            external: layout.external,
        })?);
        let framebuffer =
            objects.keep(ctx.create_framebuffer(render_pass, &[hdr.view, ldr.view], extent)?);
        let shaders = [&shaders::FULLSCREEN_VERT, &shaders::COMPOSITE_FRAG];
        let set_layout = objects.keep(ctx.create_set_layout_for(&shaders, 1)?);
        let pool = objects.keep(ctx.create_descriptor_pool(1)?);
        let set = ctx.allocate_set(pool, set_layout)?;
        let sampler = objects.keep(ctx.create_sampler(false, false, false)?);
        let sampled = |image| Bind::Sampled(image, sampler);
        let general = |image| Bind::SampledGeneral(image, sampler);
        // AO off: no AO targets exist; the shader uses AO = 1 (frame.switches.y = 0).
        // Likewise the indirect images without indirect light, the RSM's without flux.
        let none = sampled(&dummy);
        let none_array = sampled(&dummy_array);
        let t = targets;
        PassSet::new(&[&DECL])
            .read_target(shared::BINDING_DIRECT, Res::Direct, t, sampled)
            .read_target(shared::BINDING_COMPOSITE_ALBEDO, Res::Albedo, t, sampled)
            .read_target_or(shared::BINDING_COMPOSITE_AO, Res::Ao, t, general, none)
            .read_target_or(
                shared::BINDING_COMPOSITE_AO_RAW,
                Res::AoRaw,
                t,
                general,
                none,
            )
            .read_target(shared::BINDING_COMPOSITE_NORMAL, Res::Normal, t, sampled)
            .read_target(
                shared::BINDING_COMPOSITE_POSITION,
                Res::Position,
                t,
                sampled,
            )
            .read_target_or(
                shared::BINDING_COMPOSITE_INDIRECT,
                Res::Indirect,
                t,
                general,
                none,
            )
            .read_target_or(
                shared::BINDING_COMPOSITE_LOWRES,
                Res::IndirectLowres,
                t,
                general,
                none,
            )
            .read_target_or(
                shared::BINDING_COMPOSITE_RSM_POS,
                Res::RsmPosition,
                t,
                sampled,
                none_array,
            )
            .read_target_or(
                shared::BINDING_COMPOSITE_RSM_NORMAL,
                Res::RsmNormal,
                t,
                sampled,
                none_array,
            )
            .read_target_or(
                shared::BINDING_COMPOSITE_RSM_FLUX,
                Res::RsmFlux,
                t,
                sampled,
                none_array,
            )
            .commit(ctx, set_layout, set)?;
        let layout =
            objects.keep(ctx.create_pipeline_layout(&shaders, &[frame_layout, set_layout], 0)?);
        let pipeline = objects.keep(ctx.create_graphics_pipeline(
            &GraphicsPipelineDesc::fullscreen("composite", shaders[1], layout, (render_pass, 0), 2),
        )?);
        Ok(Composite {
            _dummy: dummy,
            _dummy_array: dummy_array,
            extent,
            render_pass,
            framebuffer,
            set,
            layout,
            pipeline,
            _objects: objects,
        })
    }

    pub fn record(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        cmd.begin_render_pass(self.render_pass, self.framebuffer, self.extent, &[]);
        cmd.draw_fullscreen(self.pipeline, self.layout, &[frame_set, self.set]);
        cmd.end_render_pass();
    }
}
