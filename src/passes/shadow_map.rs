//! Shadow map from the spot light (thesis §3.2, Fig. 3.7): depth only, slope-scaled
//! rasterizer bias. Later extended to the full reflective shadow map.

use ash::vk;
use super::PassDecl;
use crate::gpu_scene::GpuScene;
use crate::shaders;
use crate::gpu::{Cmd, Context, GraphicsPipelineDesc, Image, ImageDesc, RenderPassDesc};
use crate::gpu::{SubpassDesc, VertexLayout, VkResult};

pub const DECL: PassDecl = PassDecl {
    name: "shadow_map",
    reads: &["geometry"],
    writes: &["shadow_depth"],
};

/// Rasterizer depth bias (constant, slope): the slope term removes acne on surfaces at
/// grazing angles to the light; the normal offset in `direct_light.frag` does the rest.
const DEPTH_BIAS: (f32, f32) = (1.0, 1.5);

pub struct ShadowMap {
    pub depth: Image,
    render_pass: vk::RenderPass,
    framebuffer: vk::Framebuffer,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

impl ShadowMap {
    pub fn new(ctx: &Context, size: u32, frame_layout: vk::DescriptorSetLayout) -> VkResult<Self> {
        let depth = ctx.create_image(&ImageDesc {
            name: "shadow depth",
            width: size,
            height: size,
            format: vk::Format::D32_SFLOAT,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
        })?;
        let render_pass = ctx.create_render_pass(&RenderPassDesc {
            attachments: vec![vk::AttachmentDescription::default()
                .format(vk::Format::D32_SFLOAT)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)],
            subpasses: vec![SubpassDesc {
                depth: Some(0),
                ..Default::default()
            }],
            dependencies: vec![
                // Previous frame's reads of the shadow map finish before we clear it.
                vk::SubpassDependency {
                    src_subpass: vk::SUBPASS_EXTERNAL,
                    dst_subpass: 0,
                    src_stage_mask: vk::PipelineStageFlags::FRAGMENT_SHADER,
                    dst_stage_mask: vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
                        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
                    src_access_mask: vk::AccessFlags::SHADER_READ,
                    dst_access_mask: vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
                    dependency_flags: vk::DependencyFlags::empty(),
                },
                // Depth writes are visible to the lighting pass's shadow lookups.
                vk::SubpassDependency {
                    src_subpass: 0,
                    dst_subpass: vk::SUBPASS_EXTERNAL,
                    src_stage_mask: vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
                    dst_stage_mask: vk::PipelineStageFlags::FRAGMENT_SHADER
                        | vk::PipelineStageFlags::COMPUTE_SHADER,
                    src_access_mask: vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
                    dst_access_mask: vk::AccessFlags::SHADER_READ,
                    dependency_flags: vk::DependencyFlags::empty(),
                },
            ],
        })?;
        let framebuffer = ctx.create_framebuffer(render_pass, &[depth.view], depth.extent)?;
        let layout = ctx.create_pipeline_layout(&[frame_layout], 0)?;
        let pipeline = ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
            name: "shadow_map",
            vertex_spv: shaders::SHADOW_MAP_VERT,
            fragment_spv: None,
            vertex_layout: VertexLayout::PositionOnly,
            layout,
            render_pass,
            subpass: 0,
            color_attachments: 0,
            depth_test: true,
            depth_write: true,
            depth_bias: Some(DEPTH_BIAS),
            cull_mode: vk::CullModeFlags::NONE,
        })?;
        Ok(ShadowMap {
            depth,
            render_pass,
            framebuffer,
            layout,
            pipeline,
        })
    }

    pub fn size(&self) -> u32 {
        self.depth.extent.width
    }

    pub fn record(&self, cmd: &Cmd, scene: &GpuScene, frame_set: vk::DescriptorSet) {
        let clear = [vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        }];
        cmd.begin_render_pass(self.render_pass, self.framebuffer, self.depth.extent, &clear);
        cmd.bind_graphics(self.pipeline);
        cmd.bind_sets(vk::PipelineBindPoint::GRAPHICS, self.layout, 0, &[frame_set]);
        cmd.bind_vertex_index(&scene.vertices, &scene.indices);
        for d in &scene.draws {
            cmd.draw_indexed(d.index_count, d.first_index);
        }
        cmd.end_render_pass();
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.destroy_pipeline(self.pipeline);
        ctx.destroy_pipeline_layout(self.layout);
        ctx.destroy_framebuffer(self.framebuffer);
        ctx.destroy_render_pass(self.render_pass);
        ctx.destroy_image(self.depth);
    }
}
