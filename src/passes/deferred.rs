//! The deferred render pass: the G-buffer (subpass 0, `gbuffer.rs`) and the direct light
//! (subpass 1, `direct_light.rs`) over the frame's targets, its attachments and subpasses
//! generated from the two passes' declarations (`render_pass_layout`).

use crate::frame::targets::Targets;
use crate::gpu::{Cmd, Context, Objects, VkResult};
use ash::vk;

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

impl DeferredPass {
    pub fn new(ctx: &Context, targets: &Targets) -> VkResult<Self> {
        // The attachments and subpasses from the declarations: what the G-buffer writes,
        // then what the direct light writes (the order of ATT_*); the direct light reads
        // the G-buffer as input attachments.
        let mut objects = ctx.objects();
        let decls = [&super::gbuffer::DECL, &super::direct_light::DECL];
        let (render_pass, images) = super::cleared_render_pass(ctx, &mut objects, targets, &decls)?;
        let extent = targets.extent();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Res;
    use crate::gpu::SubpassDesc;

    #[test]
    fn attachment_indices_follow_the_declarations() {
        // DeferredPass takes its attachments and subpasses from the declarations.
        let layout = super::super::render_pass_layout(&[
            &super::super::gbuffer::DECL,
            &super::super::direct_light::DECL,
        ])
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
        let e = super::super::render_pass_layout(&[
            &super::super::gbuffer::DECL,
            &super::super::gbuffer::DECL,
        ])
        .expect_err("twice");
        assert!(e.contains("already an attachment"), "{e}");
    }
}
