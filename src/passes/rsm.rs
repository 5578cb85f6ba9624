//! Reflective shadow map from the spot light (thesis §3.2, Fig. 3.5-3.7): MRT world
//! position, normal and reflected flux, with the depth attachment serving as the shadow
//! map. When indirect light is off only the depth is rendered (a plain shadow map).
//! Shaders: `rsm.vert`/`rsm.frag`, depth-only `shadow_map.vert`.

use super::PassDecl;
use crate::gpu::{Cmd, Context, GraphicsPipelineDesc, Image, ImageDesc, RenderPassDesc};
use crate::gpu::{SubpassDesc, VertexLayout, VkResult};
use crate::gpu_scene::GpuScene;
use crate::shaders;
use ash::vk;

pub const DECL: PassDecl = PassDecl {
    name: "rsm",
    reads: &["geometry", "textures"],
    writes: &["shadow_depth", "rsm_position", "rsm_normal", "rsm_flux"],
};

pub const SHADOW_ONLY_DECL: PassDecl = PassDecl {
    name: "shadow_map",
    reads: &["geometry"],
    writes: &["shadow_depth"],
};

/// Rasterizer depth bias (constant, slope): the slope term removes acne on surfaces at
/// grazing angles to the light; the normal offset in `direct_light.frag` does the rest.
const DEPTH_BIAS: (f32, f32) = (1.0, 1.5);

pub const POSITION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Flux stays 32-bit: texel fluxes are tiny (solid angle ~ 1/N²) and their patch areas
/// (alpha) span many orders of magnitude across scene scales — beyond fp16's range.
pub const FLUX_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The RSM's colour targets (absent in shadow-only mode).
pub struct RsmTargets {
    pub position: Image,
    pub normal: Image,
    pub flux: Image,
}

pub struct Rsm {
    pub depth: Image,
    pub targets: Option<RsmTargets>,
    render_pass: vk::RenderPass,
    framebuffer: vk::Framebuffer,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

fn attachment(format: vk::Format) -> vk::AttachmentDescription {
    crate::gpu::attachment(
        format,
        vk::AttachmentLoadOp::CLEAR,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    )
}

impl Rsm {
    pub fn new(
        ctx: &Context,
        size: u32,
        with_flux: bool,
        frame_layout: vk::DescriptorSetLayout,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Self> {
        let depth = ctx.create_image(&ImageDesc {
            name: "shadow depth",
            width: size,
            height: size,
            format: vk::Format::D32_SFLOAT,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
        })?;
        let color = |name, format| {
            ctx.create_image(&ImageDesc {
                name,
                width: size,
                height: size,
                format,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            })
        };
        let targets = if with_flux {
            Some(RsmTargets {
                position: color("rsm position", POSITION_FORMAT)?,
                normal: color("rsm normal", NORMAL_FORMAT)?,
                flux: color("rsm flux", FLUX_FORMAT)?,
            })
        } else {
            None
        };
        let mut attachments = vec![attachment(vk::Format::D32_SFLOAT)];
        let mut colors = Vec::new();
        let mut views = vec![depth.view];
        if let Some(t) = &targets {
            for (i, img) in [&t.position, &t.normal, &t.flux].into_iter().enumerate() {
                attachments.push(attachment(img.format));
                colors.push(i as u32 + 1);
                views.push(img.view);
            }
        }
        let stages = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS
            | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
        let readers =
            vk::PipelineStageFlags::FRAGMENT_SHADER | vk::PipelineStageFlags::COMPUTE_SHADER;
        let render_pass = ctx.create_render_pass(&RenderPassDesc {
            attachments,
            subpasses: vec![SubpassDesc {
                colors,
                inputs: vec![],
                depth: Some(0),
            }],
            dependencies: vec![
                // Previous frame's reads finish before we clear.
                vk::SubpassDependency {
                    src_subpass: vk::SUBPASS_EXTERNAL,
                    dst_subpass: 0,
                    src_stage_mask: readers,
                    dst_stage_mask: stages,
                    src_access_mask: vk::AccessFlags::empty(),
                    dst_access_mask: vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                        | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                    dependency_flags: vk::DependencyFlags::empty(),
                },
                // Writes are visible to the shadow lookups and the indirect gathers.
                vk::SubpassDependency {
                    src_subpass: 0,
                    dst_subpass: vk::SUBPASS_EXTERNAL,
                    src_stage_mask: stages,
                    dst_stage_mask: readers,
                    src_access_mask: vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                        | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                    dst_access_mask: vk::AccessFlags::SHADER_READ,
                    dependency_flags: vk::DependencyFlags::empty(),
                },
            ],
        })?;
        let extent = depth.extent;
        let framebuffer = ctx.create_framebuffer(render_pass, &views, extent)?;
        let (layout, pipeline) = if with_flux {
            let layout = ctx.create_pipeline_layout(&[frame_layout, material_layout], 16)?;
            let pipeline = ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
                name: "rsm",
                vertex_spv: shaders::RSM_VERT,
                fragment_spv: Some(shaders::RSM_FRAG),
                vertex_layout: VertexLayout::Full,
                layout,
                render_pass,
                subpass: 0,
                color_attachments: 3,
                depth_test: true,
                depth_write: true,
                reversed_z: false,
                depth_bias: Some(DEPTH_BIAS),
                cull_mode: vk::CullModeFlags::NONE,
            })?;
            (layout, pipeline)
        } else {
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
                reversed_z: false,
                depth_bias: Some(DEPTH_BIAS),
                cull_mode: vk::CullModeFlags::NONE,
            })?;
            (layout, pipeline)
        };
        Ok(Rsm {
            depth,
            targets,
            render_pass,
            framebuffer,
            layout,
            pipeline,
        })
    }

    pub fn decl(&self) -> PassDecl {
        if self.targets.is_some() {
            DECL
        } else {
            SHADOW_ONLY_DECL
        }
    }

    pub fn size(&self) -> u32 {
        self.depth.extent.width
    }

    pub fn record(&self, cmd: &Cmd, scene: &GpuScene, frame_set: vk::DescriptorSet) {
        let mut clears = vec![vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        }];
        if self.targets.is_some() {
            let zero = vk::ClearValue {
                color: vk::ClearColorValue { float32: [0.0; 4] },
            };
            clears.extend([zero; 3]);
        }
        cmd.begin_render_pass(
            self.render_pass,
            self.framebuffer,
            self.depth.extent,
            &clears,
        );
        cmd.bind_graphics(self.pipeline);
        cmd.bind_sets(
            vk::PipelineBindPoint::GRAPHICS,
            self.layout,
            0,
            &[frame_set],
        );
        cmd.bind_vertex_index(&scene.vertices, &scene.indices);
        let with_flux = self.targets.is_some();
        for d in &scene.draws {
            if with_flux {
                cmd.bind_sets(vk::PipelineBindPoint::GRAPHICS, self.layout, 1, &[d.set]);
                cmd.push_constants(self.layout, bytemuck::bytes_of(&d.albedo));
            }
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
        if let Some(t) = self.targets {
            ctx.destroy_image(t.position);
            ctx.destroy_image(t.normal);
            ctx.destroy_image(t.flux);
        }
    }
}
