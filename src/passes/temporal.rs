//! Temporal accumulation of the indirect irradiance (beyond the thesis;
//! `--accumulate N`, shaders/indirect_temporal.comp): after the fallback, every pixel's
//! irradiance becomes the running mean of up to N frames at the surface point it shows,
//! found by reprojection with the previous frame's camera and rejected where that pixel
//! saw another surface (shared.h, `TEMPORAL_*`). The Eq. 3 pattern turns every frame
//! (`pattern_rotation`), so the frames' sampling errors average out.
//!
//! The history is two ping-pong means (irradiance + frame count, fp16; frame k reads mean
//! k mod 2 and writes the other) and one image of what each pixel saw
//! (shaders/history_geometry.glsl): 24 bytes per pixel. The pass's second dispatch
//! (shaders/temporal_geometry.comp) rewrites the geometry once the accumulation has read
//! it.

use super::indirect::{HistoryFillBinding, Indirect};
use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::VkResult;
use crate::gpu::{Bind, ComputePipelineDesc, Context, Objects};
use crate::{shaders, shared};
use ash::vk;

/// `indirect` is blended in place; of the history one half is read, the other written
/// (they swap every frame).
pub const DECL: PassDecl = crate::decl!(
    "indirect_temporal", IndirectTemporal;
    ComputeReadWrite: Indirect;
    ComputeRead: Position, Normal;
    ComputeReadWrite: TemporalHistory
);

/// With `--gradient-strata`: the light's change per stratum too (`passes::gradient`).
pub const GRADIENT_DECL: PassDecl = crate::decl!(
    "indirect_temporal", IndirectTemporal;
    ComputeReadWrite: Indirect;
    ComputeRead: Position, Normal, TemporalGradient;
    ComputeReadWrite: TemporalHistory
);

/// The history's images (`renderer::targets`): the means (irradiance and frame count) A
/// and B, then the geometry.
pub const HISTORY: [(&str, vk::Format); 3] = [
    ("temporal history mean A", vk::Format::R16G16B16A16_SFLOAT),
    ("temporal history mean B", vk::Format::R16G16B16A16_SFLOAT),
    ("temporal history geometry", vk::Format::R16G16B16A16_UINT),
];

/// The geometry's index in `HISTORY`.
pub const GEOMETRY: usize = 2;

pub struct Temporal {
    /// The history's size (the screen's).
    extent: vk::Extent2D,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// The second dispatch: the geometry from this frame's G-buffer.
    geometry_pipeline: vk::Pipeline,
    _objects: Objects,
    /// A 1×1 zero stand-in for the gradient without `--gradient-strata`.
    _no_gradient: Option<crate::gpu::Image>,
    /// [0]: reads A, writes B; [1]: reads B, writes A.
    sets: [vk::DescriptorSet; 2],
    /// `--fallback-history`: the interpolation whose failed pixels take their history.
    fill: Option<HistoryFill>,
}

/// The history fill (`--fallback-history`, shaders/indirect_interpolate_history.comp): the
/// interpolation's pipeline with the history's read half (and the gradient) as set 2.
struct HistoryFill {
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// [0]: mean A; [1]: mean B (as `Temporal::sets` read them).
    sets: [vk::DescriptorSet; 2],
}

impl Temporal {
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        frame_layout: vk::DescriptorSetLayout,
        ind: &Indirect,
    ) -> VkResult<Temporal> {
        let indirect = targets.get(Res::Indirect)?;
        // The history's three images, from the targets (`renderer::targets`: means A and
        // B, the geometry; zero = no history).
        let h = targets.get_all(Res::TemporalHistory);
        if h.len() != HISTORY.len() {
            return Err(crate::gpu::VkError::Interface(format!(
                "indirect_temporal: {} history images allocated, 3 needed",
                h.len()
            )));
        }
        let extent = h[0].extent;
        // The light's change per stratum (its second image), or zeros without gradients.
        let gradient = targets.get_all(Res::TemporalGradient).get(1).copied();
        let no_gradient = match gradient {
            Some(_) => None,
            None => {
                let i = ctx.create_image(&crate::gpu::ImageDesc {
                    name: "temporal gradient (none)",
                    width: 1,
                    height: 1,
                    format: vk::Format::R32G32B32A32_SFLOAT,
                    usage: vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST,
                })?;
                ctx.init_general_images(&[&i], [0.0; 4])?;
                Some(i)
            }
        };
        let decl = if gradient.is_some() {
            &GRADIENT_DECL
        } else {
            &DECL
        };
        let mut o = ctx.objects();
        let sampler = o.keep(ctx.create_sampler(false, false, false)?);
        let sampled = |image| Bind::Sampled(image, sampler);
        let shader = [
            &shaders::INDIRECT_TEMPORAL_COMP,
            &shaders::TEMPORAL_GEOMETRY_COMP,
        ];
        let set_layout = o.keep(ctx.create_set_layout_for(&shader, 1)?);
        let pool = o.keep(ctx.create_descriptor_pool(2)?);
        let mut sets = [vk::DescriptorSet::null(); 2];
        for (k, set) in sets.iter_mut().enumerate() {
            *set = ctx.allocate_set(pool, set_layout)?;
            // Set 0 reads mean A (image 0) and writes B (1); set 1 the reverse.
            let (r, w) = if k == 0 { (0, 1) } else { (1, 0) };
            use Bind::Storage;
            let hist = Res::TemporalHistory;
            PassSet::new(std::slice::from_ref(&decl))
                .read_write(
                    shared::BINDING_TMP_INDIRECT,
                    Res::Indirect,
                    Storage(indirect),
                )
                .read_target(shared::BINDING_TMP_GPOS, Res::Position, targets, sampled)
                .read_target(shared::BINDING_TMP_GNORMAL, Res::Normal, targets, sampled)
                .read(shared::BINDING_TMP_HIST_IN, hist, Storage(h[r]))
                .write(shared::BINDING_TMP_HIST_OUT, hist, Storage(h[w]))
                .read_write(shared::BINDING_TMP_HGEOM, hist, Storage(h[GEOMETRY]))
                .read_or(
                    shared::BINDING_TMP_GRADIENT,
                    gradient.map(|g| (Res::TemporalGradient, Storage(g))),
                    Storage(no_gradient.as_ref().unwrap_or(h[0])),
                )
                .commit(ctx, set_layout, *set)?;
        }
        let fill = if ind.settings.history_fill_runs() {
            let stand_in = no_gradient.as_ref().unwrap_or(h[0]);
            let fill_images = (&h[..], gradient, stand_in);
            Some(history_fill(ctx, &mut o, frame_layout, ind, fill_images)?)
        } else {
            None
        };
        let layout = o.keep(ctx.create_pipeline_layout(&shader, &[frame_layout, set_layout], 0)?);
        let pipeline = o.keep(ctx.create_compute_pipeline(&ComputePipelineDesc {
            name: "indirect_temporal",
            shader: shader[0],
            layout,
        })?);
        let geometry_pipeline = o.keep(ctx.create_compute_pipeline(&ComputePipelineDesc {
            name: "temporal_geometry",
            shader: shader[1],
            layout,
        })?);
        Ok(Temporal {
            extent,
            layout,
            pipeline,
            geometry_pipeline,
            sets,
            _no_gradient: no_gradient,
            fill,
            _objects: o,
        })
    }

    /// Frame `frame`'s history fill for the interpolation (None without
    /// `--fallback-history`).
    pub fn fill_binding(&self, frame: u64) -> Option<HistoryFillBinding> {
        self.fill.as_ref().map(|f| HistoryFillBinding {
            pipeline: f.pipeline,
            layout: f.layout,
            set: f.sets[(frame & 1) as usize],
        })
    }

    /// Frame `frame`'s dispatches (the set alternates: reads one mean, writes the other):
    /// the accumulation, then, once every invocation has read the geometry at its
    /// reprojected pixel, the geometry's rewrite.
    pub fn record(&self, cmd: &crate::gpu::Cmd, frame_set: vk::DescriptorSet, frame: u64) {
        cmd.bind_compute(self.pipeline);
        cmd.bind_sets(
            vk::PipelineBindPoint::COMPUTE,
            self.layout,
            0,
            &[frame_set, self.sets[(frame & 1) as usize]],
        );
        let e = self.extent;
        let groups = (e.width.div_ceil(8), e.height.div_ceil(8));
        cmd.dispatch(groups.0, groups.1, 1);
        // The accumulation's reads of the geometry before its rewrite (write after read).
        let compute = vk::PipelineStageFlags::COMPUTE_SHADER;
        let rw = vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE;
        cmd.memory_barrier(compute, rw, compute, rw);
        cmd.bind_compute(self.geometry_pipeline);
        cmd.dispatch(groups.0, groups.1, 1);
    }
}

/// The history fill's pipeline and sets: the interpolation's shader variant, set 1 the
/// indirect passes' (their layout), set 2 the history's read half (mean), its geometry and
/// the gradient (`stand_in` without it).
fn history_fill(
    ctx: &Context,
    o: &mut Objects,
    frame_layout: vk::DescriptorSetLayout,
    indirect: &Indirect,
    (h, gradient, stand_in): (
        &[&crate::gpu::Image],
        Option<&crate::gpu::Image>,
        &crate::gpu::Image,
    ),
) -> VkResult<HistoryFill> {
    use crate::passes::indirect::{INTERPOLATE_HISTORY_DECL, INTERPOLATE_HISTORY_GRADIENT_DECL};
    let shader = [&shaders::INDIRECT_INTERPOLATE_HISTORY_COMP];
    let set_layout = o.keep(ctx.create_set_layout_for(&shader, 2)?);
    let pool = o.keep(ctx.create_descriptor_pool(2)?);
    let decl = if gradient.is_some() {
        &INTERPOLATE_HISTORY_GRADIENT_DECL
    } else {
        &INTERPOLATE_HISTORY_DECL
    };
    let mut sets = [vk::DescriptorSet::null(); 2];
    for (k, set) in sets.iter_mut().enumerate() {
        *set = ctx.allocate_set(pool, set_layout)?;
        let hist = Res::TemporalHistory;
        use Bind::Storage;
        PassSet::new(std::slice::from_ref(&decl))
            .read(shared::BINDING_FILL_HIST_IN, hist, Storage(h[k]))
            .read(shared::BINDING_FILL_HGEOM, hist, Storage(h[GEOMETRY]))
            .read_or(
                shared::BINDING_FILL_GRADIENT,
                gradient.map(|g| (Res::TemporalGradient, Storage(g))),
                Storage(stand_in),
            )
            .commit(ctx, set_layout, *set)?;
    }
    // The interpolation's push constant (the fallback mode) in the indirect passes' range.
    let layout = o.keep(ctx.create_pipeline_layout(
        &shader,
        &[frame_layout, indirect.set_layout(), set_layout],
        32,
    )?);
    let pipeline = o.keep(ctx.create_compute_pipeline(&ComputePipelineDesc {
        name: "indirect_interpolate",
        shader: shader[0],
        layout,
    })?);
    Ok(HistoryFill {
        layout,
        pipeline,
        sets,
    })
}
