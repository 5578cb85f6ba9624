//! G-buffer (thesis Ch. 4, Fig. 4.1-4.2): the scene from the camera into MRT targets —
//! normal, albedo, world position, light-space position, depth. It is subpass 0 of the
//! deferred render pass (`deferred.rs`); subpass 1 is `direct_light`, which reads these
//! targets as input attachments without a round trip through memory on tiled GPUs.

use super::PassDecl;
use crate::frame::gpu_scene::GpuScene;
use crate::gpu::{Cmd, Context, GraphicsPipelineDesc, Objects, VertexLayout, VkResult};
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

pub use crate::settings::AlbedoFormat;
/// World positions stay 32-bit float: fp16 would quantize positions to ~1/1000 of their
/// magnitude and break SSAO/interpolation distance tests at large scene scales.
pub const POSITION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Float depth with reversed Z (near = 1, far = 0; see `renderer::camera_view_proj`): the
/// float's exponent then spends its precision where perspective depth needs it, so
/// near/far ratios up to 10⁶ reconstruct positions without banding (tests/suite/stress.rs).
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Linear radiance. 32-bit float: fp16's 65504 limit is reachable with bright lights.
pub const RADIANCE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The G-buffer pipeline (subpass 0).
pub struct GBuffer {
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    _objects: Objects,
}

impl GBuffer {
    pub fn new(
        ctx: &Context,
        render_pass: vk::RenderPass,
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
            render_pass,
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
