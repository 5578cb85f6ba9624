//! The temporal gradient of the indirect history (beyond the thesis; `--gradient-strata S`
//! with `--accumulate` and the interpolation; shaders/indirect_gradient.comp, after
//! A-SVGF's temporal gradients): per stratum of S×S low-res samples, one sample kept from
//! the previous frame is gathered again with that frame's pattern against this frame's
//! RSM, whenever the light moved. The relative change says where the history is stale;
//! `indirect_temporal` drops that share of it. A still light gathers nothing.
//!
//! Two images under `temporal_gradient`: the kept samples (rewritten in place every
//! frame) and the change per stratum. What the previous frame's pixels saw is read from
//! the history's geometry (shaders/history_geometry.glsl).

use super::indirect::Indirect;
use super::temporal::GEOMETRY;
use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::{Bind, ComputePipelineDesc, Context, Objects, VkError, VkResult};
use crate::{shaders, shared};
use ash::vk;

/// What every gather reads, this frame's low-res samples, the history's geometry, and the
/// gradient's own images.
macro_rules! gradient_decl {
    ($lowres:ident) => {
        crate::decl!(
            "indirect_gradient", IndirectGradient;
            ComputeRead: Position, Normal, RsmPosition, RsmNormal, RsmFlux, FluxVpls;
            ComputeRead: $lowres, TemporalHistory;
            ComputeReadWrite: TemporalGradient
        )
    };
}

/// The gradient when the low-res samples are not denoised (they are the gather's own).
pub const DECL: PassDecl = gradient_decl!(IndirectLowres);
/// The gradient when `--denoise` filters them: it reads the gather's raw samples.
pub const RAW_DECL: PassDecl = gradient_decl!(IndirectLowresRaw);

/// The gradient's images (`renderer::targets`, one texel per stratum): the kept sample
/// (luminance, low-res coordinate, kept) and the light's change (|change|, max).
pub const IMAGES: [(&str, vk::Format); 2] = [
    ("temporal gradient samples", vk::Format::R32G32B32A32_SFLOAT),
    ("temporal gradient", vk::Format::R32G32B32A32_SFLOAT),
];

/// Strata per side of a `low`-sample grid: `ceil(low / s)`.
pub fn strata(low: u32, s: u32) -> u32 {
    low.div_ceil(s.max(1))
}

pub struct Gradient {
    extent: vk::Extent2D,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    _objects: Objects,
    /// The indirect passes' set that the gathers read (set 1).
    gather_set: vk::DescriptorSet,
    set: vk::DescriptorSet,
}

impl Gradient {
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        frame_layout: vk::DescriptorSetLayout,
        indirect: &Indirect,
    ) -> VkResult<Gradient> {
        let raw = indirect.denoises();
        let (decl, lowres_res) = if raw {
            (&RAW_DECL, Res::IndirectLowresRaw)
        } else {
            (&DECL, Res::IndirectLowres)
        };
        let lowres = targets.get(lowres_res)?;
        let h = targets.get_all(Res::TemporalHistory);
        let g = targets.get_all(Res::TemporalGradient);
        if h.len() != 3 || g.len() != 2 {
            return Err(VkError::Interface(format!(
                "indirect_gradient: {} history and {} gradient images allocated, 3 and 2 \
                 needed",
                h.len(),
                g.len()
            )));
        }
        let extent = g[1].extent;
        let mut o = ctx.objects();
        let shader = [shaders::for_gather(
            &shaders::INDIRECT_GRADIENT_COMP,
            indirect.several_lights,
            indirect.settings.resampled_visibility(),
        )];
        let set_layout = o.keep(ctx.create_set_layout_for(&shader, 2)?);
        let pool = o.keep(ctx.create_descriptor_pool(1)?);
        let set = ctx.allocate_set(pool, set_layout)?;
        use Bind::Storage;
        let (hist, grad) = (Res::TemporalHistory, Res::TemporalGradient);
        PassSet::new(std::slice::from_ref(&decl))
            .read(shared::BINDING_GRD_LOWRES, lowres_res, Storage(lowres))
            .read(shared::BINDING_GRD_HGEOM, hist, Storage(h[GEOMETRY]))
            .read_write(shared::BINDING_GRD_SAMPLES, grad, Storage(g[0]))
            .write(shared::BINDING_GRD_OUT, grad, Storage(g[1]))
            .commit(ctx, set_layout, set)?;
        let (gather_layout, gather_set) = indirect.gather_reads();
        let layout = o.keep(ctx.create_pipeline_layout(
            &shader,
            &[frame_layout, gather_layout, set_layout],
            0,
        )?);
        let pipeline = o.keep(ctx.create_compute_pipeline(&ComputePipelineDesc {
            name: "indirect_gradient",
            shader: shader[0],
            layout,
        })?);
        Ok(Gradient {
            extent,
            layout,
            pipeline,
            gather_set,
            set,
            _objects: o,
        })
    }

    /// The frame's dispatch, one invocation per stratum.
    pub fn record(&self, cmd: &crate::gpu::Cmd, frame_set: vk::DescriptorSet) {
        cmd.bind_compute(self.pipeline);
        cmd.bind_sets(
            vk::PipelineBindPoint::COMPUTE,
            self.layout,
            0,
            &[frame_set, self.gather_set, self.set],
        );
        let e = self.extent;
        cmd.dispatch(e.width.div_ceil(8), e.height.div_ceil(8), 1);
    }
}
