//! One-bounce indirect light from the reflective shadow map (thesis §3.3-3.4):
//! - `indirect_gather`: Eq. 1-3 at one sample per `scale`×`scale` pixels;
//! - `indirect_interpolate`: geometry-aware bilinear interpolation to full resolution,
//!   compacting the pixels it cannot interpolate into a list;
//! - `indirect_fallback`: the full gather for exactly those pixels (indirect dispatch whose
//!   group count is computed on the GPU, so it does no work when nothing failed);
//! - the exact-model reference (`bounce reference indirect`): Eq. 2 over every RSM texel.
//!
//! One technique per file: `gather.rs` (and the Eq. 3 pattern), `denoise.rs`,
//! `interpolate.rs`, `fallback.rs`, `exact.rs`; flux sampling is its own pass
//! (`passes/flux_sampling.rs`), temporal accumulation too (`passes/temporal.rs`). This file
//! owns what they share: one set layout and four descriptor sets, the pipelines, the
//! pattern and the fallback's buffers. Shaders: `indirect_common.glsl` (Eq. 1, the Eq. 3
//! gather, the flux-sampling MIS), `indirect_visibility.glsl` (the pixel lights'
//! visibility), one `.comp` per pass.

use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::{Bind, Buffer, Cmd, ComputePipelineDesc, Context, Image};
use crate::gpu::{ImageDesc, Objects};
use crate::gpu::{VkError, VkResult};
use crate::shaders;
use crate::shared;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::rc::Rc;

/// A gather's declaration: what every gather reads (the receiver's G-buffer and the RSM),
/// and the rest of its uses (in `decl!`'s form). (`flux_vpls`: the texels drawn by
/// `flux_sampling`, read when `--flux-samples` is on; zero otherwise.)
macro_rules! gather_decl {
    ($name:literal, $id:ident; $($more:tt)*) => {
        crate::decl!(
            $name, $id;
            ComputeRead: Position, Normal, RsmPosition, RsmNormal, RsmFlux, FluxVpls;
            $($more)*
        )
    };
}

mod denoise;
mod exact;
mod fallback;
mod gather;
mod interpolate;

pub use crate::settings::indirect::{
    Fallback, FluxCombine, IndirectSettings, InterpTest, Visibility, Weights, MAX_FALLBACK_WINDOW,
};
pub use denoise::DENOISE_DECL;
pub use exact::EXACT_DECL;
pub use fallback::{hier_bytes, FallbackStats, FALLBACK_DECL};
pub use gather::{
    lowres_gather_decl, pattern, pattern_ranges, reservoir_bytes, FULL_GATHER_DECL, GATHER_DECL,
    GATHER_RAW_DECL, GATHER_RAW_RESERVOIRS_DECL, GATHER_RESERVOIRS_DECL,
};
pub use interpolate::{
    HistoryFillBinding, INTERPOLATE_DECL, INTERPOLATE_HISTORY_DECL,
    INTERPOLATE_HISTORY_GRADIENT_DECL,
};

pub struct Indirect {
    pub settings: IndirectSettings,
    /// The scene has several lights: the gathers are the stages that serve them all
    /// (`shaders::for_lights`).
    pub several_lights: bool,
    rsm_size: u32,
    /// RSM layers: 1 (spot light) or 6 cube faces (point light).
    rsm_layers: u32,
    /// The frame's `indirect` target (tracked by the fallback's chain) and the extents of
    /// it and `indirect_lowres` (the images are the frame's: `renderer::targets`).
    indirect: vk::Image,
    full: vk::Extent2D,
    low: vk::Extent2D,
    /// A 1×1 stand-in for `indirect_lowres` / `indirect_lowres_raw` when the passes
    /// writing them do not run.
    _stand_in: Option<Image>,
    /// Stand-ins for the kept reservoirs and the history's geometry without
    /// `--reservoir-history` (bound, never read).
    _no_reservoirs: Rc<Buffer>,
    _no_geometry: Image,
    _pattern: Buffer,
    /// The frame's buffers (`renderer::targets`), or stand-ins where not allocated.
    list: Rc<Buffer>,
    counters: Rc<Buffer>,
    counters_host: Buffer,
    args: Rc<Buffer>,
    /// The hierarchical fallback's storage (indirect_hier.glsl).
    hier: Rc<Buffer>,
    /// Bytes of `hier` cleared every frame: the header and both block tables.
    hier_clear: u64,
    /// `--flux-samples`: the texels `flux_sampling` draws per frame (its header only, all
    /// zero, when off).
    pub flux_vpls: Rc<Buffer>,
    /// [0]: output = lowres (gather); [1]: output = indirect (the rest); [2]: output =
    /// lowres_raw (gather before the denoise); [3]: lowres_raw -> lowres (denoise).
    sets: [vk::DescriptorSet; 4],
    /// The layout of `sets` (set 1 of every gather's pipeline, the gradient's too).
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    gather: vk::Pipeline,
    interpolate: vk::Pipeline,
    args_pipe: vk::Pipeline,
    fallback: vk::Pipeline,
    block_gather: vk::Pipeline,
    resolve: vk::Pipeline,
    exact: vk::Pipeline,
    denoise: vk::Pipeline,
    pixels: u32,
    /// The sampler, set layout, pool, pipeline layout and pipelines.
    _objects: Objects,
}

fn general_image(ctx: &Context, name: &'static str, w: u32, h: u32) -> VkResult<Image> {
    ctx.create_image(&ImageDesc {
        name,
        width: w,
        height: h,
        format: vk::Format::R32G32B32A32_SFLOAT,
        usage: vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_DST
            | vk::ImageUsageFlags::TRANSFER_SRC,
    })
}

impl Indirect {
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        frame_layout: vk::DescriptorSetLayout,
        settings: &IndirectSettings,
        several_lights: bool,
    ) -> VkResult<Self> {
        settings.validate().map_err(VkError::Unsupported)?;
        // The light's targets (shared into the screen's): the RSM, whose size and layers
        // the pattern and the exact model's bands follow.
        let shadow = targets.get(Res::ShadowDepth)?;
        let (rsm_size, rsm_layers) = (shadow.extent.width, shadow.layers);
        let rsm_t = [Res::RsmPosition, Res::RsmNormal, Res::RsmFlux]
            .map(|r| targets.get(r))
            .into_iter()
            .collect::<VkResult<Vec<&Image>>>()?;
        let extent = targets.extent();
        let indirect = targets.get(Res::Indirect)?;
        // The low-res samples exist with the interpolation, the raw ones with the denoise
        // too; the sets' bindings of a missing one get a 1×1 stand-in no running pass uses.
        let (low_target, raw_target) = (
            targets.image(Res::IndirectLowres),
            targets.image(Res::IndirectLowresRaw),
        );
        let missing = low_target.is_none() || raw_target.is_none();
        let (pixels, mut built) = ctx.build(|b| {
            if missing {
                let unused = b.image(general_image(ctx, "indirect lowres (unused)", 1, 1)?);
                ctx.init_general_images(&[&b.images[unused]], [0.0; 4])?;
            }
            let pat = pattern(settings, rsm_size);
            b.buffer(ctx.create_buffer_with_data(
                "rsm pattern",
                bytemuck::cast_slice(&pat),
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )?);
            let pixels = extent.width * extent.height;
            b.buffer(ctx.create_buffer(
                "fallback counters readback",
                16 + 4 * 8,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?);
            Ok(pixels)
        })?;
        let stand_in = missing.then(|| built.images.remove(0));
        let (Some(lowres), Some(lowres_raw)) = (
            low_target.or(stand_in.as_ref()),
            raw_target.or(stand_in.as_ref()),
        ) else {
            return Err(VkError::Interface("indirect: no low-res stand-in".into()));
        };
        let [pattern, counters_host] = built.take_buffers();
        // The frame's buffers (`renderer::targets::buffer_descs`); those these settings
        // do not allocate (the fallback's without the interpolation) are bound to a
        // stand-in that no running pass uses.
        let buffer = |r: Res| -> VkResult<Rc<Buffer>> {
            match targets.buffer(r) {
                Some(b) => Ok(b),
                None => Ok(Rc::new(ctx.create_counter_buffer("indirect (unused)", 16)?)),
            }
        };
        let list = buffer(Res::FallbackList)?;
        let counters = buffer(Res::FallbackCounters)?;
        let args = buffer(Res::FallbackArgs)?;
        let hier = buffer(Res::FallbackHier)?;
        let flux_vpls = targets
            .buffer(Res::FluxVpls)
            .ok_or_else(|| VkError::Interface("indirect: `flux_vpls` is not allocated".into()))?;
        let mut objects = ctx.objects();
        let sampler = objects.keep(ctx.create_sampler(false, false, false)?);
        // One set layout for every indirect pipeline (the union of their declarations).
        let resampled = settings.resampled_visibility();
        let lights = |s| shaders::for_gather(s, several_lights, resampled);
        let all = [
            shaders::for_lowres_gather(
                &shaders::INDIRECT_GATHER_COMP,
                several_lights,
                resampled,
                settings.temporal_reservoirs(),
            ),
            &shaders::INDIRECT_INTERPOLATE_COMP,
            &shaders::INDIRECT_ARGS_COMP,
            lights(&shaders::INDIRECT_FALLBACK_COMP),
            lights(&shaders::INDIRECT_BLOCK_GATHER_COMP),
            &shaders::INDIRECT_RESOLVE_COMP,
            &shaders::INDIRECT_EXACT_COMP,
            &shaders::INDIRECT_DENOISE_COMP,
        ];
        let set_layout = objects.keep(ctx.create_set_layout_for(&all, 1)?);
        let pool = objects.keep(ctx.create_descriptor_pool(4)?);
        let sets = [
            ctx.allocate_set(pool, set_layout)?,
            ctx.allocate_set(pool, set_layout)?,
            ctx.allocate_set(pool, set_layout)?,
            ctx.allocate_set(pool, set_layout)?,
        ];
        // Set 0: the gather into `lowres`; 1: the full-resolution gather, the
        // interpolation and the fallback (and the exact model) into `indirect`; 2: the
        // gather into `lowres_raw` when the denoise follows; 3: the denoise. Every binding
        // is written in every set (lavapipe reads the whole set at bind time): what a
        // set's passes leave alone is `unused`.
        let sampled = |image| Bind::Sampled(image, sampler);
        let general = |image| Bind::SampledGeneral(image, sampler);
        use Bind::StorageBuffer as Ssbo;
        // --reservoir-history: the low-res gathers keep their reservoirs and find the last
        // frame's through the history's geometry; the gather declares both bindings in
        // every variant, bound to stand-ins when the reuse is off.
        let reuse = settings.temporal_reservoirs();
        let (gather_decl, gather_raw_decl) = if reuse {
            (&GATHER_RESERVOIRS_DECL, &GATHER_RAW_RESERVOIRS_DECL)
        } else {
            (&GATHER_DECL, &GATHER_RAW_DECL)
        };
        let reservoirs = match targets.buffer(Res::GatherReservoirs) {
            Some(b) if reuse => Some(b),
            _ => None,
        };
        // The history's geometry: its one RGBA16UI image (passes::temporal::HISTORY; not
        // imported, the temporal pass builds on this one).
        let history_geometry = targets
            .get_all(Res::TemporalHistory)
            .into_iter()
            .find(|i| i.format == vk::Format::R16G16B16A16_UINT);
        if reuse && (reservoirs.is_none() || history_geometry.is_none()) {
            return Err(VkError::Interface(
                "indirect: --reservoir-history without its reservoirs or the history".into(),
            ));
        }
        let no_reservoirs = Rc::new(ctx.create_counter_buffer("gather reservoirs (unused)", 16)?);
        let no_geometry = ctx.create_image(&ImageDesc {
            name: "history geometry (unused)",
            width: 1,
            height: 1,
            format: vk::Format::R16G16B16A16_UINT,
            usage: vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST,
        })?;
        ctx.init_general_images(&[&no_geometry], [0.0; 4])?;
        let decls: [&[&PassDecl]; 4] = [
            &[gather_decl],
            &[
                &FULL_GATHER_DECL,
                &INTERPOLATE_DECL,
                &FALLBACK_DECL,
                &EXACT_DECL,
            ],
            &[gather_raw_decl],
            &[&DENOISE_DECL],
        ];
        for (k, &set) in sets.iter().enumerate() {
            let gathers = k != 3;
            let w = PassSet::new(decls[k])
                .read_target(shared::BINDING_IND_GPOS, Res::Position, targets, sampled)
                .read_target(shared::BINDING_IND_GNORMAL, Res::Normal, targets, sampled);
            let rsm_reads = [
                (shared::BINDING_IND_RSM_POS, Res::RsmPosition, rsm_t[0]),
                (shared::BINDING_IND_RSM_NORMAL, Res::RsmNormal, rsm_t[1]),
                (shared::BINDING_IND_RSM_FLUX, Res::RsmFlux, rsm_t[2]),
            ];
            let mut w = rsm_reads.into_iter().fold(w, |w, (b, r, img)| {
                if gathers {
                    w.read(b, r, sampled(img))
                } else {
                    w.unused(b, sampled(img))
                }
            });
            w = if gathers {
                w.private(shared::BINDING_IND_PATTERN, Ssbo(&pattern)).read(
                    shared::BINDING_IND_FLUX_VPLS,
                    Res::FluxVpls,
                    Ssbo(&flux_vpls),
                )
            } else {
                w.unused(shared::BINDING_IND_PATTERN, Ssbo(&pattern))
                    .unused(shared::BINDING_IND_FLUX_VPLS, Ssbo(&flux_vpls))
            };
            // What each set writes, and the low-resolution samples it reads (None:
            // nothing, bound unused).
            let (out, lowres_in) = match k {
                0 => ((Res::IndirectLowres, lowres), None),
                1 => (
                    (Res::Indirect, indirect),
                    Some((Res::IndirectLowres, lowres)),
                ),
                2 => ((Res::IndirectLowresRaw, lowres_raw), None),
                _ => (
                    (Res::IndirectLowres, lowres),
                    Some((Res::IndirectLowresRaw, lowres_raw)),
                ),
            };
            w = w.write(shared::BINDING_IND_OUT, out.0, Bind::Storage(out.1));
            w = match lowres_in {
                Some((r, img)) => w.read(shared::BINDING_IND_LOWRES, r, general(img)),
                None => w.unused(shared::BINDING_IND_LOWRES, general(indirect)),
            };
            // The fallback's list, counters, hierarchy and dispatch arguments: written by
            // the interpolation, read (and the hierarchy rewritten) by the fallback.
            let fallback = [
                (shared::BINDING_IND_LIST, Res::FallbackList, &list),
                (
                    shared::BINDING_IND_COUNTERS,
                    Res::FallbackCounters,
                    &counters,
                ),
                (shared::BINDING_IND_HIER, Res::FallbackHier, &hier),
            ];
            w = fallback.into_iter().fold(w, |w, (b, r, buf)| {
                if k == 1 {
                    w.read_write(b, r, Ssbo(buf))
                } else {
                    w.unused(b, Ssbo(buf))
                }
            });
            w = if k == 1 {
                w.write(shared::BINDING_IND_ARGS, Res::FallbackArgs, Ssbo(&args))
            } else {
                w.unused(shared::BINDING_IND_ARGS, Ssbo(&args))
            };
            {
                let (b, g) = (shared::BINDING_IND_RESERVOIRS, shared::BINDING_IND_HGEOM);
                w = match (&reservoirs, history_geometry) {
                    (Some(r), Some(h)) if k == 0 || k == 2 => w
                        .read_write(b, Res::GatherReservoirs, Ssbo(r))
                        .read(g, Res::TemporalHistory, Bind::Storage(h)),
                    _ => w
                        .unused(b, Ssbo(&no_reservoirs))
                        .unused(g, Bind::Storage(&no_geometry)),
                };
            }
            w.commit(ctx, set_layout, set)?;
        }
        // Push constants: the exact model's tile (4 ints).
        let layout =
            objects.keep(ctx.create_pipeline_layout(&all, &[frame_layout, set_layout], 32)?);
        let mut pipe = |name, shader| {
            let desc = ComputePipelineDesc {
                name,
                shader,
                layout,
            };
            Ok::<_, VkError>(objects.keep(ctx.create_compute_pipeline(&desc)?))
        };
        let gather = pipe("indirect_gather", all[0])?;
        let interpolate = pipe("indirect_interpolate", all[1])?;
        let args_pipe = pipe("indirect_args", all[2])?;
        let fallback = pipe("indirect_fallback", all[3])?;
        let block_gather = pipe("indirect_block_gather", all[4])?;
        let resolve = pipe("indirect_resolve", all[5])?;
        let exact = pipe("indirect_exact", all[6])?;
        let denoise = pipe("indirect_denoise", all[7])?;
        Ok(Indirect {
            settings: settings.clone(),
            several_lights,
            rsm_size,
            rsm_layers,
            indirect: indirect.image,
            full: indirect.extent,
            low: lowres.extent,
            _stand_in: stand_in,
            _no_reservoirs: no_reservoirs,
            _no_geometry: no_geometry,
            _pattern: pattern,
            list,
            counters,
            counters_host,
            args,
            hier,
            hier_clear: fallback::hier_layout(extent.width, extent.height).1 * 4,
            flux_vpls,
            sets,
            set_layout,
            layout,
            gather,
            interpolate,
            args_pipe,
            fallback,
            block_gather,
            resolve,
            exact,
            denoise,
            pixels,
            _objects: objects,
        })
    }

    /// Whether the low-resolution gather + interpolation + fallback path is used.
    pub fn interpolates(&self) -> bool {
        self.settings.interpolation
    }

    /// Pixels per low-res sample actually used (1 without interpolation).
    pub fn scale(&self) -> u32 {
        if self.settings.interpolation {
            self.settings.scale
        } else {
            1
        }
    }

    /// What a gather outside these passes binds as its set 1 (`passes::gradient`): the
    /// layout and the low-res gather's set (its G-buffer, RSM, pattern and drawn flux
    /// texels; the output binding that set also holds is not the other pass's to touch).
    pub fn gather_reads(&self) -> (vk::DescriptorSetLayout, vk::DescriptorSet) {
        (self.set_layout, self.sets[0])
    }

    /// The indirect passes' set layout (set 1 of their pipelines; the history fill's
    /// interpolation pipeline shares it, `passes::temporal`).
    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout
    }

    fn bind(&self, cmd: &Cmd, frame_set: vk::DescriptorSet, set: usize, pipeline: vk::Pipeline) {
        cmd.bind_compute(pipeline);
        cmd.bind_sets(
            vk::PipelineBindPoint::COMPUTE,
            self.layout,
            0,
            &[frame_set, self.sets[set]],
        );
    }
}
