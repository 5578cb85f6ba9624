//! Reflective shadow map from the light (thesis §3.2, Fig. 3.5-3.7): MRT world
//! position, normal and reflected flux, with the depth attachment serving as the shadow
//! map. When indirect light is off only the depth is rendered (a plain shadow map).
//! Shaders: `rsm.vert`/`rsm.frag`, depth-only `shadow_map.vert`.
//!
//! Every target is a 2D-array image of all the scene's lights' layers, each light's
//! consecutive: one layer for a spot or directional light; for a point light six layers,
//! the cube faces +X −X +Y −Y +Z −Z (`renderer::CUBE_FACE_AXES`), each N×N with a 90°
//! square frustum. The faces are rendered in six passes over the geometry, one
//! framebuffer of per-layer views each, the face index in a push constant selecting
//! `face_view_proj[face]`. (Lavapipe offers multiview with 6 views, which would draw all
//! faces in one pass, but with Mesa 22.3's lavapipe a multiview cube pass lost and
//! garbled triangles that the same face's matrix renders correctly without multiview, so
//! the faces are separate passes.)

use super::{PassDecl, Res};
use crate::frame::gpu_scene::GpuScene;
use crate::frame::targets::Targets;
use crate::gpu::{Cmd, Context, GraphicsPipelineDesc};
use crate::gpu::{Objects, Shader, VertexLayout, VkError, VkResult};
use crate::shaders;
use crate::shared;
use ash::vk;

pub const DECL: PassDecl = crate::decl!(
    "rsm", Light;
    VertexInput: Geometry;
    FragmentRead: Textures;
    DepthAttachment: ShadowDepth;
    ColorAttachment: RsmPosition, RsmNormal, RsmFlux
);

pub const SHADOW_ONLY_DECL: PassDecl = crate::decl!(
    "shadow_map", Light;
    VertexInput: Geometry;
    DepthAttachment: ShadowDepth
);

/// Rasterizer depth bias (constant, slope). The texel-footprint normal offset in
/// `direct_light.frag` removes the acne of a receiver's own slope, and vanishes on
/// surfaces facing the map's axis (constant depth); there the stored and the looked-up
/// depth of the same plane differ only by rounding, which the constant term covers: 4
/// units of the D32 float depth's resolution (2^(e−23), e the exponent of the largest
/// depth: ~4 ulps near depth 1, where the light's far geometry lies). Measured: with 1
/// unit, rows of the cornell-box short box's top (facing the −Y axis) came out shadowed.
/// The slope term adds a margin for the first-order approximation of the offset.
pub const DEPTH_BIAS: (f32, f32) = (4.0, 1.5);

pub const POSITION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Flux stays 32-bit: texel fluxes are tiny (solid angle ~ 1/N²) and their patch areas
/// (alpha) span many orders of magnitude across scene scales — beyond fp16's range.
pub const FLUX_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The light pass over the light's targets (`renderer::targets::Targets::light`, owned
/// by the renderer): its render pass, one framebuffer per layer and the pipeline.
pub struct Rsm {
    /// Texels per side of each layer.
    extent: vk::Extent2D,
    /// All lights' layers (1 ..= `shared::MAX_LIGHT_LAYERS`).
    layers: u32,
    /// The RSM's colour targets are rendered (else the shadow depth only).
    with_flux: bool,
    render_pass: vk::RenderPass,
    /// One framebuffer per layer (cube face), on views of that layer.
    framebuffers: Vec<vk::Framebuffer>,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// Bit k: layer k holds the clear values (no occluder, no flux) — after creation no
    /// layer does (its contents are undefined).
    clear_layers: u64,
    /// Layers the last `record` rendered the geometry into.
    last_rendered: u64,
    /// The render pass, layer views, framebuffers, pipeline layout and pipeline.
    _objects: Objects,
}

/// Push constants of the RSM / shadow-map pipelines: the material albedo (vec4, RSM only)
/// at 0, the face index (int) at `FACE_OFFSET`.
const PUSH_BYTES: u32 = 32;
const FACE_OFFSET: u32 = 16;

impl Rsm {
    /// The pass over `targets`, the light's: with the RSM's colour targets when they are
    /// allocated (indirect light), else the shadow depth only.
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        frame_layout: vk::DescriptorSetLayout,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Self> {
        let depth = targets.get(Res::ShadowDepth)?;
        let layers = depth.layers;
        if !(1..=shared::MAX_LIGHT_LAYERS).contains(&layers) {
            return Err(VkError::Unsupported(format!(
                "RSM layers = {layers}: must be 1 ..= {} (every light's)",
                shared::MAX_LIGHT_LAYERS
            )));
        }
        let with_flux = targets.image(Res::RsmFlux).is_some();
        // The attachments and the subpass from the declaration: the depth, then the
        // three colour targets with flux.
        let decl = if with_flux { DECL } else { SHADOW_ONLY_DECL };
        let mut objects = ctx.objects();
        let (render_pass, images) =
            super::cleared_render_pass(ctx, &mut objects, targets, &[&decl])?;
        let extent = depth.extent;
        let mut framebuffers = Vec::new();
        for layer in 0..layers {
            let mut views = Vec::new();
            for img in &images {
                views.push(objects.keep(ctx.create_layer_view(img, layer)?));
            }
            framebuffers.push(objects.keep(ctx.create_framebuffer(render_pass, &views, extent)?));
        }
        // With flux: the RSM's three colour targets; without: depth only.
        let (name, shaders, sets, colors): (_, &[&Shader], &[_], _) = if with_flux {
            (
                "rsm",
                &[&shaders::RSM_VERT, &shaders::RSM_FRAG],
                &[frame_layout, material_layout],
                3,
            )
        } else {
            (
                "shadow_map",
                &[&shaders::SHADOW_MAP_VERT],
                &[frame_layout],
                0,
            )
        };
        let layout = objects.keep(ctx.create_pipeline_layout(shaders, sets, PUSH_BYTES)?);
        let pipeline = objects.keep(ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
            name,
            vertex: shaders[0],
            fragment: shaders.get(1).copied(),
            vertex_layout: if with_flux {
                VertexLayout::Full
            } else {
                VertexLayout::PositionOnly
            },
            layout,
            render_pass,
            subpass: 0,
            color_attachments: colors,
            depth_test: true,
            depth_write: true,
            reversed_z: false,
            depth_bias: Some(DEPTH_BIAS),
            cull_mode: vk::CullModeFlags::NONE,
        })?);
        Ok(Rsm {
            extent,
            layers,
            with_flux,
            render_pass,
            framebuffers,
            layout,
            pipeline,
            clear_layers: 0,
            last_rendered: 0,
            _objects: objects,
        })
    }

    pub fn decl(&self) -> PassDecl {
        if self.with_flux {
            DECL
        } else {
            SHADOW_ONLY_DECL
        }
    }

    /// Texels per side (of each cube face for a point light).
    pub fn size(&self) -> u32 {
        self.extent.width
    }

    /// All lights' layers (1 for a spot light, `shared::CUBE_FACES` for a point light).
    pub fn layers(&self) -> u32 {
        self.layers
    }

    /// Layers (bit k: layer k) the last `record` rendered the geometry into.
    pub fn last_rendered(&self) -> u64 {
        self.last_rendered
    }

    /// Record the pass: per layer (cube face) in `layers` (bit k: layer k), the draws that
    /// `visible[layer]` marks (frustum culling); an empty list only clears that layer.
    /// Layers not in `layers` (a wide spot's cube faces outside its cone) are not
    /// rendered: they are cleared (no occluder, no flux) unless they already are, so the
    /// shadow lookups and the indirect sums read nothing from them.
    pub fn record(
        &mut self,
        cmd: &Cmd,
        scene: &GpuScene,
        frame_set: vk::DescriptorSet,
        visible: &[Vec<bool>],
        layers: u64,
    ) {
        let mut clears = vec![vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        }];
        if self.with_flux {
            let zero = vk::ClearValue {
                color: vk::ClearColorValue { float32: [0.0; 4] },
            };
            clears.extend([zero; 3]);
        }
        // One pass per layer (every light's; a point light's six cube faces), each over all
        // geometry.
        self.last_rendered = 0;
        for (face, &framebuffer) in self.framebuffers.iter().enumerate() {
            let bit = 1u64 << face;
            let render = layers & bit != 0;
            if !render && self.clear_layers & bit != 0 {
                continue; // skipped and already clear
            }
            cmd.begin_render_pass(self.render_pass, framebuffer, self.extent, &clears);
            if !render {
                // Skipped: the render pass's clear only.
                cmd.end_render_pass();
                self.clear_layers |= bit;
                continue;
            }
            cmd.bind_graphics(self.pipeline);
            cmd.bind_sets(
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &[frame_set],
            );
            cmd.push_constants_at(self.layout, FACE_OFFSET, bytemuck::bytes_of(&(face as i32)));
            cmd.bind_vertex_index(&scene.vertices, &scene.indices);
            let with_flux = self.with_flux;
            let keep = visible.get(face);
            let mut drew = false;
            for (i, d) in scene.draws.iter().enumerate() {
                if keep.and_then(|k| k.get(i)) == Some(&false) {
                    continue;
                }
                drew = true;
                if with_flux {
                    cmd.bind_sets(vk::PipelineBindPoint::GRAPHICS, self.layout, 1, &[d.set]);
                    cmd.push_constants(self.layout, bytemuck::bytes_of(&d.albedo));
                }
                cmd.draw_indexed(d.index_count, d.first_index);
            }
            cmd.end_render_pass();
            if drew {
                self.clear_layers &= !bit;
                self.last_rendered |= bit;
            } else {
                self.clear_layers |= bit;
            }
        }
    }
}
