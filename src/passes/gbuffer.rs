//! G-buffer (thesis Ch. 4, Fig. 4.1-4.2): the scene from the camera into MRT targets —
//! normal, albedo, world position, light-space position, depth. It is subpass 0 of the
//! deferred render pass; subpass 1 is `direct_light`, which reads these targets as input
//! attachments without a round trip through memory on tiled GPUs.

use super::PassDecl;
use crate::gpu::{Cmd, Context, GraphicsPipelineDesc, Image, RenderPassDesc};
use crate::gpu::{Objects, VertexLayout, VkError, VkResult};
use crate::renderer::gpu_scene::GpuScene;
use crate::renderer::targets::Targets;
use crate::shaders;
use ash::vk;

pub const DECL: PassDecl = crate::decl!(
    "gbuffer", Gbuffer;
    VertexInput: Geometry;
    FragmentRead: Textures;
    ColorAttachment: Normal, Albedo, Position, Lightpos;
    DepthAttachment: Depth
);

pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

crate::setting_enum! {
    /// The albedo target's precision (`--albedo`). Albedo is linear reflectance; 8-bit UNORM
    /// (the thesis-era default) quantizes it in linear steps of 1/255, so dark channels
    /// (ρ ≈ 0.02–0.05, the saturated walls' minor channels) are off by up to 1/510 absolute,
    /// 1–25 % relative, and every one of them rounds the same way per material. sRGB stores
    /// perceptual steps (≈ 0.0003 at ρ = 0.02); 16-bit float is exact to 2⁻¹¹ relative.
    pub enum AlbedoFormat {
        /// R8G8B8A8_UNORM: linear 8-bit.
        #[default]
        Unorm,
        /// R8G8B8A8_SRGB: 8-bit with the sRGB curve (encoded by the attachment write, decoded
        /// by every read).
        Srgb,
        /// R16G16B16A16_SFLOAT.
        F16,
    }
}

impl AlbedoFormat {
    pub fn format(self) -> vk::Format {
        match self {
            AlbedoFormat::Unorm => vk::Format::R8G8B8A8_UNORM,
            AlbedoFormat::Srgb => vk::Format::R8G8B8A8_SRGB,
            AlbedoFormat::F16 => vk::Format::R16G16B16A16_SFLOAT,
        }
    }
}
/// World positions stay 32-bit float: fp16 would quantize positions to ~1/1000 of their
/// magnitude and break SSAO/interpolation distance tests at large scene scales.
pub const POSITION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Float depth with reversed Z (near = 1, far = 0; see `renderer::camera_view_proj`): the
/// float's exponent then spends its precision where perspective depth needs it, so
/// near/far ratios up to 10⁶ reconstruct positions without banding (tests/suite/stress.rs).
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Linear radiance. 32-bit float: fp16's 65504 limit is reachable with bright lights.
pub const RADIANCE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// Attachment indices of the deferred render pass.
pub const ATT_NORMAL: u32 = 0;
pub const ATT_ALBEDO: u32 = 1;
pub const ATT_POSITION: u32 = 2;
pub const ATT_LIGHTPOS: u32 = 3;
pub const ATT_DEPTH: u32 = 4;
pub const ATT_DIRECT: u32 = 5;

/// The deferred render pass: the G-buffer (subpass 0) and the direct light (subpass 1)
/// over the frame's targets (`renderer::targets`), whose framebuffer it owns.
pub struct DeferredPass {
    pub render_pass: vk::RenderPass,
    pub framebuffer: vk::Framebuffer,
    extent: vk::Extent2D,
    _objects: Objects,
}

fn color_attachment(format: vk::Format) -> vk::AttachmentDescription {
    crate::gpu::attachment(
        format,
        vk::AttachmentLoadOp::CLEAR,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    )
}

impl DeferredPass {
    pub fn new(ctx: &Context, targets: &Targets) -> VkResult<Self> {
        // The attachments and subpasses from the declarations: what the G-buffer writes,
        // then what the direct light writes (the order of ATT_*); the direct light reads
        // the G-buffer as input attachments.
        let layout = super::render_pass_layout(&[&DECL, &super::direct_light::DECL])
            .map_err(VkError::Interface)?;
        let images = layout
            .attachments
            .iter()
            .map(|&r| targets.get(r))
            .collect::<VkResult<Vec<&Image>>>()?;
        let extent = targets.extent();
        let mut objects = ctx.objects();
        let render_pass = objects.keep(ctx.create_render_pass(&RenderPassDesc {
            attachments: images.iter().map(|i| color_attachment(i.format)).collect(),
            subpasses: layout.subpasses,
            // Last frame's readers (SSAO, the gathers, the composite) and this frame's.
            external: layout.external,
        })?);
        let views: Vec<vk::ImageView> = images.iter().map(|i| i.view).collect();
        let framebuffer = objects.keep(ctx.create_framebuffer(render_pass, &views, extent)?);
        Ok(DeferredPass {
            render_pass,
            framebuffer,
            extent,
            _objects: objects,
        })
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// Begin the deferred render pass (subpass 0 = G-buffer).
    pub fn begin(&self, cmd: &Cmd) {
        let zero = vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        };
        let clears = [
            zero,
            zero,
            zero,
            zero,
            // Reversed Z: the far plane (and the background) is depth 0.
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 0.0,
                    stencil: 0,
                },
            },
            zero,
        ];
        cmd.begin_render_pass(self.render_pass, self.framebuffer, self.extent(), &clears);
    }
}

/// The G-buffer pipeline (subpass 0).
pub struct GBuffer {
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    _objects: Objects,
}

impl GBuffer {
    pub fn new(
        ctx: &Context,
        deferred: &DeferredPass,
        frame_layout: vk::DescriptorSetLayout,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Self> {
        let shaders = [&shaders::GBUFFER_VERT, &shaders::GBUFFER_FRAG];
        let mut objects = ctx.objects();
        let layout = objects.keep(ctx.create_pipeline_layout(
            &shaders,
            &[frame_layout, material_layout],
            16,
        )?);
        let pipeline = objects.keep(ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
            name: "gbuffer",
            vertex: shaders[0],
            fragment: Some(shaders[1]),
            vertex_layout: VertexLayout::Full,
            layout,
            render_pass: deferred.render_pass,
            subpass: 0,
            color_attachments: 4,
            depth_test: true,
            depth_write: true,
            reversed_z: true,
            depth_bias: None,
            cull_mode: vk::CullModeFlags::NONE,
        })?);
        Ok(GBuffer {
            layout,
            pipeline,
            _objects: objects,
        })
    }

    /// Record subpass 0 (the render pass must have been begun with `DeferredPass::begin`).
    /// Only the draws that `visible` marks (frustum culling) are recorded.
    pub fn record(
        &self,
        cmd: &Cmd,
        scene: &GpuScene,
        frame_set: vk::DescriptorSet,
        visible: &[bool],
    ) {
        cmd.bind_graphics(self.pipeline);
        cmd.bind_sets(
            vk::PipelineBindPoint::GRAPHICS,
            self.layout,
            0,
            &[frame_set],
        );
        cmd.bind_vertex_index(&scene.vertices, &scene.indices);
        for (d, _) in scene.draws.iter().zip(visible).filter(|(_, &v)| v) {
            cmd.bind_sets(vk::PipelineBindPoint::GRAPHICS, self.layout, 1, &[d.set]);
            cmd.push_constants(self.layout, bytemuck::bytes_of(&d.albedo));
            cmd.draw_indexed(d.index_count, d.first_index);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::SubpassDesc;
    use crate::renderer::frame_plan::Res;

    #[test]
    fn attachment_indices_follow_the_declarations() {
        // DeferredPass takes its attachments and subpasses from the declarations.
        let layout = super::super::render_pass_layout(&[&DECL, &super::super::direct_light::DECL])
            .expect("the deferred pass's declarations make a render pass");
        let expected = [
            (ATT_NORMAL, Res::Normal),
            (ATT_ALBEDO, Res::Albedo),
            (ATT_POSITION, Res::Position),
            (ATT_LIGHTPOS, Res::Lightpos),
            (ATT_DEPTH, Res::Depth),
            (ATT_DIRECT, Res::Direct),
        ];
        assert_eq!(layout.attachments.len(), expected.len());
        for (att, res) in expected {
            assert_eq!(layout.attachments[att as usize], res, "attachment {att}");
        }
        let gbuffer = [ATT_NORMAL, ATT_ALBEDO, ATT_POSITION, ATT_LIGHTPOS];
        assert_eq!(
            layout.subpasses,
            vec![
                SubpassDesc {
                    colors: gbuffer.to_vec(),
                    inputs: vec![],
                    depth: Some(ATT_DEPTH),
                },
                SubpassDesc {
                    colors: vec![ATT_DIRECT],
                    inputs: gbuffer.to_vec(),
                    depth: None,
                },
            ]
        );
    }

    #[test]
    fn a_render_pass_layout_refuses_inputs_no_earlier_subpass_wrote() {
        // The direct light alone: its G-buffer inputs have no writer in the render pass.
        let e = super::super::render_pass_layout(&[&super::super::direct_light::DECL])
            .expect_err("inputs without a writer");
        assert!(
            e.contains("input attachment `normal` is written by no earlier subpass"),
            "{e}"
        );
        // The G-buffer twice: its attachments would be written by two subpasses.
        let e = super::super::render_pass_layout(&[&DECL, &DECL]).expect_err("twice");
        assert!(e.contains("already an attachment"), "{e}");
    }
}
