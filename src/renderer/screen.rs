//! The size-dependent part of the renderer: the screen's targets and the passes built on
//! them, rebuilt by `Renderer::resize` (the scene upload, the light's targets and the frame
//! slots stay).

use super::*;

/// The size-dependent part of a renderer: the camera's targets and every pass that reads
/// or writes them (a resize rebuilds these only; the scene upload, the shadow map / RSM
/// and its cached content, the frame slots and the memoized compute pipelines stay).
pub(super) struct Screen {
    pub(super) targets: targets::Targets,
    pub(super) deferred: DeferredPass,
    pub(super) gbuffer: GBuffer,
    pub(super) direct: DirectLight,
    /// None when AO is off (no AO targets are allocated).
    pub(super) ssao: Option<Ssao>,
    pub(super) indirect: Option<Indirect>,
    /// `--accumulate`: the indirect light's history (None when off).
    pub(super) temporal: Option<Temporal>,
    /// `--gradient-strata`: the history's temporal gradient (None when it does not run).
    pub(super) gradient: Option<Gradient>,
    /// `--flux-samples`: the flux pyramid and draw (None when off).
    pub(super) flux: Option<FluxSampling>,
    pub(super) composite: Composite,
}

impl Screen {
    pub(super) fn new(
        ctx: &Context,
        scene: &Scene,
        settings: &Settings,
        light: &targets::Targets,
        frame_layout: vk::DescriptorSetLayout,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Screen> {
        // The screen targets the settings' passes write, and the light's; then the
        // passes, which bind them.
        let mut targets = targets::Targets::new(ctx, settings)?;
        targets.share(light);
        let t = &targets;
        let deferred = DeferredPass::new(ctx, t)?;
        // Indirect light exists when its targets do.
        let with_indirect = t.image(Res::Indirect).is_some();
        let (mut indirect, mut temporal, mut gradient, mut flux) = (None, None, None, None);
        if with_indirect {
            let ind = Indirect::new(
                ctx,
                t,
                frame_layout,
                &settings.indirect,
                settings.several_lights,
            )?;
            if settings.indirect.accumulate > 0 {
                temporal = Some(Temporal::new(ctx, t, frame_layout, &ind)?);
            }
            if !t.get_all(Res::TemporalGradient).is_empty() {
                gradient = Some(Gradient::new(ctx, t, frame_layout, &ind)?);
            }
            if settings.flux_pyramid_runs() {
                flux = Some(FluxSampling::new(ctx, t, &ind.flux_vpls, frame_layout)?);
            }
            indirect = Some(ind);
        }
        let gbuffer = GBuffer::new(ctx, deferred.render_pass, frame_layout, material_layout)?;
        let direct = DirectLight::new(
            ctx,
            t,
            deferred.render_pass,
            frame_layout,
            settings.several_lights,
        )?;
        // SSAO exists when its targets do (the passes these settings run write them).
        let ssao = if t.image(Res::Ao).is_some() {
            let radius = ssao_radius(scene, settings);
            Some(Ssao::new(ctx, t, frame_layout, &settings.ssao, radius)?)
        } else {
            None
        };
        let composite = Composite::new(ctx, t, frame_layout)?;
        Ok(Screen {
            targets,
            deferred,
            gbuffer,
            direct,
            ssao,
            indirect,
            temporal,
            gradient,
            flux,
            composite,
        })
    }

    /// The host copies of the final HDR and LDR images.
    pub(super) fn readbacks(&self) -> VkResult<(&Buffer, &Buffer)> {
        match self.targets.buffers(Res::Readback)[..] {
            [hdr, ldr] => Ok((hdr, ldr)),
            _ => Err(crate::gpu::VkError::Interface(
                "the final images' readbacks are not allocated".into(),
            )),
        }
    }
}
