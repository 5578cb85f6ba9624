//! Direct light (thesis §3.2 shadow mapping, Fig. 3.7): Lambertian reflection of the spot
//! light with cone falloff and a PCF shadow test. Subpass 1 of the deferred render pass:
//! reads the G-buffer as input attachments and the shadow map as a compare sampler.

use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::VkResult;
use crate::gpu::{Bind, Cmd, Context, GraphicsPipelineDesc, Objects};
use crate::shaders;
use crate::shared;
use ash::vk;

pub const DECL: PassDecl = crate::decl!(
    "direct_light", DirectLight;
    InputAttachment: Normal, Albedo, Position, Lightpos;
    FragmentRead: ShadowDepth;
    ColorAttachment: Direct
);

pub struct DirectLight {
    set: vk::DescriptorSet,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    _objects: Objects,
}

impl DirectLight {
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        render_pass: vk::RenderPass,
        frame_layout: vk::DescriptorSetLayout,
        several_lights: bool,
    ) -> VkResult<Self> {
        let shaders = [
            &shaders::FULLSCREEN_VERT,
            shaders::for_lights(&shaders::DIRECT_LIGHT_FRAG, several_lights),
        ];
        let mut objects = ctx.objects();
        let set_layout = objects.keep(ctx.create_set_layout_for(&shaders, 1)?);
        let pool = objects.keep(ctx.create_descriptor_pool(1)?);
        let set = ctx.allocate_set(pool, set_layout)?;
        let shadow_sampler = objects.keep(ctx.create_sampler(true, true, false)?);
        PassSet::new(&[&DECL])
            .read_target(shared::BINDING_IN_NORMAL, Res::Normal, targets, Bind::Input)
            .read_target(shared::BINDING_IN_ALBEDO, Res::Albedo, targets, Bind::Input)
            .read_target(
                shared::BINDING_IN_POSITION,
                Res::Position,
                targets,
                Bind::Input,
            )
            .read_target(
                shared::BINDING_IN_LIGHTPOS,
                Res::Lightpos,
                targets,
                Bind::Input,
            )
            .read_target(shared::BINDING_SHADOW_MAP, Res::ShadowDepth, targets, |i| {
                Bind::Sampled(i, shadow_sampler)
            })
            .commit(ctx, set_layout, set)?;
        let layout =
            objects.keep(ctx.create_pipeline_layout(&shaders, &[frame_layout, set_layout], 0)?);
        let pipeline = objects.keep(ctx.create_graphics_pipeline(
            &GraphicsPipelineDesc::fullscreen(
                "direct_light",
                shaders[1],
                layout,
                (render_pass, 1),
                1,
            ),
        )?);
        Ok(DirectLight {
            set,
            layout,
            pipeline,
            _objects: objects,
        })
    }

    /// Record subpass 1 (call after `Cmd::next_subpass`).
    pub fn record(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        cmd.draw_fullscreen(self.pipeline, self.layout, &[frame_set, self.set]);
    }
}
