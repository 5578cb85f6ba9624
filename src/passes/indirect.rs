//! One-bounce indirect light from the reflective shadow map (thesis §3.3-3.4):
//! - `indirect_gather`: Eq. 1-3 at one sample per `scale`×`scale` pixels;
//! - `indirect_interpolate`: geometry-aware bilinear interpolation to full resolution,
//!   compacting the pixels it cannot interpolate into a list;
//! - `indirect_fallback`: the full gather for exactly those pixels (indirect dispatch whose
//!   group count is computed on the GPU, so it does no work when nothing failed);
//! - the exact-model reference (`bounce reference indirect`): Eq. 2 over every RSM texel.
//!
//! Shaders: `indirect_common.glsl` (Eq. 1 and the Eq. 3 gather), `indirect_gather.comp`,
//! `indirect_interpolate.comp`, `indirect_args.comp`, `indirect_fallback.comp`,
//! `indirect_exact.comp`.

use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::frame::Barrier;
use crate::gpu::{
    Access, Bind, Buffer, Chain, ChainState, Cmd, ComputePipelineDesc, Context, Image,
};
use crate::gpu::{ImageDesc, Objects, Tracked};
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

pub const GATHER_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: IndirectLowres
);
/// The gather when `--denoise` follows it: into the raw low-res image.
pub const GATHER_RAW_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: IndirectLowresRaw
);
/// Joint bilateral filter of the low-res samples (`--denoise`).
pub const DENOISE_DECL: PassDecl = crate::decl!(
    "indirect_denoise", IndirectDenoise;
    ComputeRead: IndirectLowresRaw, Position, Normal;
    ComputeWrite: IndirectLowres
);
/// The counters (and the hierarchy's block tables) are cleared, then appended to by
/// atomics.
pub const INTERPOLATE_DECL: PassDecl = crate::decl!(
    "indirect_interpolate", IndirectInterpolate;
    ComputeRead: IndirectLowres, Position, Normal;
    ComputeWrite: Indirect, FallbackList;
    TransferWrite: FallbackCounters, FallbackHier;
    ComputeReadWrite: FallbackCounters, FallbackHier
);
/// The counters are read by the argument shaders and copied for `fallback_stats`; the
/// hierarchy is rewritten level by level, its triples are the dispatch arguments, and its
/// counters are copied.
pub const FALLBACK_DECL: PassDecl = gather_decl!(
    "indirect_fallback", IndirectFallback;
    ComputeRead: FallbackList, FallbackCounters;
    ComputeReadWrite: FallbackHier;
    ComputeWrite: FallbackArgs, Indirect;
    IndirectArgs: FallbackHier, FallbackArgs;
    TransferRead: FallbackCounters, FallbackHier
);
/// The gather at full resolution (`--no-interpolation`).
pub const FULL_GATHER_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: Indirect
);

/// The exact model (`exact`, `bounce reference indirect`): Eq. 2 over every RSM texel at
/// every pixel, into `indirect`, with its guard counter among the fallback's counters;
/// both copied out at the end.
pub const EXACT_DECL: PassDecl = gather_decl!(
    "indirect_exact", IndirectExact;
    ComputeReadWrite: Indirect, FallbackCounters;
    TransferWrite: FallbackCounters;
    TransferRead: Indirect, FallbackCounters
);

pub use crate::settings::indirect::{
    Fallback, FluxCombine, IndirectSettings, InterpTest, Visibility, Weights, MAX_FALLBACK_WINDOW,
};

fn radical_inverse2(mut i: u32) -> f32 {
    i = i.reverse_bits();
    (i as f64 / 4294967296.0) as f32
}

/// The Eq. 3 pattern for an RSM of `rsm_size`² texels: (offset.x, offset.y, weight, ξ1),
/// ξ1 stratified and ξ2 a radical inverse (Hammersley), weights with the normalization
/// folded in (see `Weights`). The low-res gather's `samples`, then the fallback's own
/// `fallback_samples` where they differ (`pattern_ranges`).
pub fn pattern(s: &IndirectSettings, rsm_size: u32) -> Vec<[f32; 4]> {
    let [main, fallback] = pattern_ranges(s);
    let mut p = disc_pattern(s, main[1], rsm_size);
    if fallback[0] != 0 {
        p.extend(disc_pattern(s, fallback[1], rsm_size));
    }
    p
}

/// (first sample, count) in the pattern buffer of the low-res gather's pattern and of the
/// fallback's (`FrameUniforms.counts.z`, `.fallback.xy`): one pattern when the counts agree.
pub fn pattern_ranges(s: &IndirectSettings) -> [[u32; 2]; 2] {
    let (n, m) = (s.samples.max(1), s.fallback_sample_count().max(1));
    [[0, n], [if m == n { 0 } else { n }, m]]
}

fn disc_pattern(s: &IndirectSettings, n: u32, rsm_size: u32) -> Vec<[f32; 4]> {
    let texels_per_uv2 = (rsm_size as f64) * (rsm_size as f64);
    let r = s.radius as f64;
    (0..n)
        .map(|i| {
            let xi1 = (i as f64 + 0.5) / n as f64;
            let xi2 = radical_inverse2(i) as f64;
            let a = 2.0 * std::f64::consts::PI * xi2;
            let w = match s.weights {
                // E[ξ1²] = 1/3 → 3πr²N²/Ns makes a constant sum exact over the disc.
                Weights::Thesis => {
                    xi1 * xi1 * 3.0 * std::f64::consts::PI * r * r * texels_per_uv2 / n as f64
                }
                // Area density of the pattern is 1/(2π r² ξ1).
                Weights::Unbiased => {
                    xi1 * 2.0 * std::f64::consts::PI * r * r * texels_per_uv2 / n as f64
                }
            };
            [
                (r * xi1 * a.sin()) as f32,
                (r * xi1 * a.cos()) as f32,
                w as f32,
                xi1 as f32,
            ]
        })
        .collect()
}

/// Fallback statistics of the last frame.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct FallbackStats {
    /// Pixels the interpolation could not serve.
    pub pixels: u32,
    /// Fallback shader invocations that did work (equals `pixels`).
    pub invocations: u32,
    /// `pixels` / all pixels.
    pub fraction: f64,
    /// Background pixels the interpolation worked on (0 unless --no-background-skip).
    pub background_worked: u32,
    /// Hierarchical fallback: gathers at the two levels' blocks (2×2, then single pixels).
    pub block_gathers: [u32; 2],
    /// Pixels that got the full gather (= `pixels` with `--fallback gather`).
    pub full_gathers: u32,
}

/// Most RSM texels one exact-model invocation sums per dispatch.
const EXACT_LOOP_BUDGET: u32 = 32768;

pub struct Indirect {
    pub settings: IndirectSettings,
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

/// The hierarchical fallback's buffer for `w × h` pixels, in uints: the header, then
/// per level (HIER_BLOCK0² and HIER_BLOCK1² pixel blocks: 2×2 and 1×1) a table of 4 uints
/// per block and a block list, then two pixel lists (indirect_hier.glsl). Returns (total,
/// cleared prefix): 26 B per pixel, 20 of them cleared every frame (5 MiB at 512², 40 MiB
/// at 1920×1080).
fn hier_layout(w: u32, h: u32) -> (u64, u64) {
    let (b0, b1) = (shared::HIER_BLOCK0, shared::HIER_BLOCK1);
    let n0 = (w.div_ceil(b0) * h.div_ceil(b0)) as u64;
    let n1 = (w.div_ceil(b1) * h.div_ceil(b1)) as u64;
    let p = (w * h) as u64;
    let clear = shared::HIER_HEADER as u64 + 4 * (n0 + n1);
    (clear + n0 + n1 + 2 * p, clear)
}

/// Bytes of the fallback's hierarchy buffer at `s`' render size: only the header (whose
/// counters the stats copy reads and ignores) unless the hierarchical fallback runs
/// (8.3 MiB at 512², otherwise unused).
pub fn hier_bytes(s: &crate::settings::Settings) -> u64 {
    4 * match s.indirect.fallback {
        Fallback::Hierarchical => hier_layout(s.width, s.height).0,
        Fallback::Gather => shared::HIER_HEADER as u64,
    }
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
        let all = [
            &shaders::INDIRECT_GATHER_COMP,
            &shaders::INDIRECT_INTERPOLATE_COMP,
            &shaders::INDIRECT_ARGS_COMP,
            &shaders::INDIRECT_FALLBACK_COMP,
            &shaders::INDIRECT_BLOCK_GATHER_COMP,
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
        let decls: [&[&PassDecl]; 4] = [
            &[&GATHER_DECL],
            &[
                &FULL_GATHER_DECL,
                &INTERPOLATE_DECL,
                &FALLBACK_DECL,
                &EXACT_DECL,
            ],
            &[&GATHER_RAW_DECL],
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
            w = match k {
                0 => w
                    .write(
                        shared::BINDING_IND_OUT,
                        Res::IndirectLowres,
                        Bind::Storage(lowres),
                    )
                    .unused(shared::BINDING_IND_LOWRES, general(indirect)),
                1 => w
                    .write(
                        shared::BINDING_IND_OUT,
                        Res::Indirect,
                        Bind::Storage(indirect),
                    )
                    .read(
                        shared::BINDING_IND_LOWRES,
                        Res::IndirectLowres,
                        general(lowres),
                    ),
                2 => w
                    .write(
                        shared::BINDING_IND_OUT,
                        Res::IndirectLowresRaw,
                        Bind::Storage(lowres_raw),
                    )
                    .unused(shared::BINDING_IND_LOWRES, general(indirect)),
                _ => w
                    .write(
                        shared::BINDING_IND_OUT,
                        Res::IndirectLowres,
                        Bind::Storage(lowres),
                    )
                    .read(
                        shared::BINDING_IND_LOWRES,
                        Res::IndirectLowresRaw,
                        general(lowres_raw),
                    ),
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
            rsm_size,
            rsm_layers,
            indirect: indirect.image,
            full: indirect.extent,
            low: lowres.extent,
            _stand_in: stand_in,
            _pattern: pattern,
            list,
            counters,
            counters_host,
            args,
            hier,
            hier_clear: hier_layout(extent.width, extent.height).1 * 4,
            flux_vpls,
            sets,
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

    fn fallback_mode(&self) -> u32 {
        match self.settings.fallback {
            Fallback::Gather => shared::FALLBACK_MODE_GATHER,
            Fallback::Hierarchical => shared::FALLBACK_MODE_HIER,
        }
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

    fn bind(&self, cmd: &Cmd, frame_set: vk::DescriptorSet, set: usize, pipeline: vk::Pipeline) {
        cmd.bind_compute(pipeline);
        cmd.bind_sets(
            vk::PipelineBindPoint::COMPUTE,
            self.layout,
            0,
            &[frame_set, self.sets[set]],
        );
    }

    /// `--no-interpolation`: the gather at every pixel, into `indirect`.
    pub fn record_full_gather(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        let ext = self.full;
        self.bind(cmd, frame_set, 1, self.gather);
        cmd.dispatch(ext.width.div_ceil(8), ext.height.div_ceil(8), 1);
    }

    /// Whether the low-res samples are denoised before the interpolation.
    pub fn denoises(&self) -> bool {
        self.settings.denoise && self.settings.interpolation
    }

    /// The gather at the low-resolution samples, into `lowres` (into `lowres_raw` when
    /// the denoise follows).
    pub fn record_gather(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        self.bind(
            cmd,
            frame_set,
            if self.denoises() { 2 } else { 0 },
            self.gather,
        );
        let le = self.low;
        cmd.dispatch(le.width.div_ceil(8), le.height.div_ceil(8), 1);
    }

    /// The joint bilateral filter of the low-res samples: `lowres_raw` into `lowres`.
    pub fn record_denoise(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        self.bind(cmd, frame_set, 3, self.denoise);
        let le = self.low;
        cmd.dispatch(le.width.div_ceil(8), le.height.div_ceil(8), 1);
    }

    /// Geometry-aware interpolation into `indirect`, appending the pixels it cannot serve
    /// to the fallback list (the counters start at zero).
    pub fn record_interpolate(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        let mut chain = Chain::new(cmd);
        let hierarchical = self.settings.fallback == Fallback::Hierarchical;
        chain.touch(&[(&self.counters, Access::TransferWrite)]);
        cmd.fill_buffer(&self.counters, 0);
        if hierarchical {
            // The hierarchy's counters start at zero and its block tables unclaimed every
            // frame (indirect_hier.glsl).
            let header = 4 * shared::HIER_HEADER as u64;
            chain.touch(&[(&self.hier, Access::TransferWrite)]);
            cmd.fill_buffer_range(&self.hier, 0, header, 0);
            cmd.fill_buffer_range(
                &self.hier,
                header,
                self.hier_clear - header,
                shared::HIER_UNCLAIMED,
            );
        }
        // The shader's atomics on the cleared counters (and the hierarchy's).
        chain.touch(&[
            (&self.counters, Access::ComputeReadWrite),
            (&self.hier, Access::ComputeReadWrite),
        ]);
        let ext = self.full;
        self.bind(cmd, frame_set, 1, self.interpolate);
        cmd.push_constants(self.layout, bytemuck::bytes_of(&self.fallback_mode()));
        cmd.dispatch(ext.width.div_ceil(8), ext.height.div_ceil(8), 1);
    }

    /// The full gather for the listed pixels: an indirect dispatch whose group count a
    /// one-invocation shader computes from the list length on the GPU (zero groups when
    /// nothing failed); then the counters are copied for `fallback_stats`.
    pub fn record_fallback(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        // Every step reads and writes the fallback's working set (the list, counters,
        // hierarchy, dispatch arguments and the indirect image) and the next reads what
        // it wrote, some of it as indirect dispatch arguments.
        let mut chain = Chain::new(cmd);
        let working: [&dyn Tracked; 5] = [
            &self.list,
            &self.counters,
            &self.hier,
            &self.args,
            &self.indirect,
        ];
        let mut step = |args_from: Option<&Buffer>| {
            let mut uses: Vec<(&dyn Tracked, Access)> = working
                .iter()
                .map(|r| (*r, Access::ComputeReadWrite))
                .collect();
            if let Some(b) = args_from {
                uses.insert(0, (b, Access::IndirectArgs));
            }
            chain.touch(&uses);
        };
        let args = |step: &mut dyn FnMut(Option<&Buffer>), stage: u32| {
            step(None);
            self.bind(cmd, frame_set, 1, self.args_pipe);
            cmd.push_constants(self.layout, bytemuck::bytes_of(&stage));
            cmd.dispatch(1, 1, 1);
        };
        let at = |triple: u32| triple as u64 * 4;
        let mode = self.fallback_mode();
        if self.settings.fallback == Fallback::Hierarchical {
            for level in 0..2u32 {
                args(&mut step, 1 + level);
                let (blocks, resolve) = if level == 0 {
                    (shared::HA_BLOCKS0, shared::HA_RESOLVE0)
                } else {
                    (shared::HA_BLOCKS1, shared::HA_RESOLVE1)
                };
                step(Some(&self.hier));
                self.bind(cmd, frame_set, 1, self.block_gather);
                cmd.push_constants(self.layout, bytemuck::bytes_of(&level));
                cmd.dispatch_indirect_at(&self.hier, at(blocks));
                step(Some(&self.hier));
                self.bind(cmd, frame_set, 1, self.resolve);
                cmd.push_constants(self.layout, bytemuck::bytes_of(&level));
                cmd.dispatch_indirect_at(&self.hier, at(resolve));
            }
            args(&mut step, 3);
            step(Some(&self.hier));
            self.bind(cmd, frame_set, 1, self.fallback);
            cmd.push_constants(self.layout, bytemuck::bytes_of(&mode));
            cmd.dispatch_indirect_at(&self.hier, at(shared::HA_GATHER));
        } else {
            args(&mut step, 0);
            step(Some(&self.args));
            self.bind(cmd, frame_set, 1, self.fallback);
            cmd.push_constants(self.layout, bytemuck::bytes_of(&mode));
            cmd.dispatch_indirect(&self.args);
        }
        // The counters for `fallback_stats`.
        chain.touch(&[
            (&self.counters, Access::TransferRead),
            (&self.hier, Access::TransferRead),
            (&self.counters_host, Access::TransferWrite),
        ]);
        cmd.copy_buffer(&self.counters, &self.counters_host, 16);
        cmd.copy_buffer_region(&self.hier, 0, &self.counters_host, 16, 4 * 8);
        chain.touch(&[(&self.counters_host, Access::HostRead)]);
    }

    /// Fallback counters of the last completed frame.
    pub fn fallback_stats(&self) -> VkResult<FallbackStats> {
        if !self.settings.interpolation {
            return Ok(FallbackStats::default());
        }
        let c: Vec<u32> = bytemuck::pod_collect_to_vec(&self.counters_host.read()?[..48]);
        let hier = self.settings.fallback == Fallback::Hierarchical;
        let h = |i: u32| if hier { c[4 + i as usize] } else { 0 };
        Ok(FallbackStats {
            pixels: c[0],
            invocations: c[1],
            background_worked: c[3],
            fraction: c[0] as f64 / self.pixels.max(1) as f64,
            block_gathers: [h(shared::HC_BLOCKS0), h(shared::HC_BLOCKS1)],
            full_gathers: if hier { h(shared::HC_LIST2) } else { c[0] },
        })
    }

    /// Exact-model indirect irradiance over every RSM texel (all six cube faces for a
    /// point light), tile by tile (one submission per tile), into the `indirect` image;
    /// returns it as RGBA f32. Needs a rendered frame (G-buffer and RSM) first; `before`
    /// is the frame plan's barrier after that frame (for `EXACT_DECL`). `progress(done,
    /// total)` is called after each tile. `indirect` is the frame's `indirect` target.
    pub fn exact(
        &self,
        ctx: &Context,
        indirect: &Image,
        frame_set: vk::DescriptorSet,
        before: Option<Barrier>,
        tile: u32,
        mut progress: impl FnMut(u32, u32),
    ) -> VkResult<Vec<f32>> {
        let ext = self.full;
        let tile = tile.max(8);
        let (tx, ty) = (ext.width.div_ceil(tile), ext.height.div_ceil(tile));
        // Bands of RSM rows (the layers stacked: layers × N rows): at most
        // EXACT_LOOP_BUDGET texels per invocation and dispatch (see indirect_exact.comp
        // for why).
        // llvmpipe's limit counts more than the texel loop's own iterations: the
        // visibility march compiled into each texel's sum (vpl_irradiance) counts at
        // least once per texel even when it does not run (visibility off: the band of
        // 32768 texels lost 2.87 % of every sum at RSM 256, and the RSM 128 / 512 test
        // rose from 2.61 to 5.59 %; tests/suite/indirect.rs), and up to `visibility_steps`
        // times when it does (without that the exact model lost most of its sum above
        // RSM 128², 0.09 instead of 0.17 mean irradiance at RSM 256;
        // tests/suite/indirect_techniques.rs). The band shrinks by 1 + those iterations.
        let n = self.rsm_size;
        let total_rows = n * self.rsm_layers;
        let per_texel = 1 + match self.settings.visibility {
            Visibility::Off => 1,
            _ => self.settings.visibility_steps.max(1),
        };
        let rows = (EXACT_LOOP_BUDGET / (n * per_texel)).max(1);
        // One chain over every submission: each band accumulates into `indirect` (read
        // and write), each tile's first band follows the tile before it, and the copies
        // follow the last.
        let mut state = ChainState::default();
        for j in 0..ty {
            for i in 0..tx {
                ctx.record_and_submit(|cmd| {
                    let mut chain = Chain::resume(cmd, std::mem::take(&mut state));
                    if i == 0 && j == 0 {
                        // After the frame's accesses (the frame plan's barrier), the guard
                        // counter (slot 2) starts at zero.
                        if let Some(b) = before {
                            b.record(cmd);
                        }
                        chain.touch(&[(&self.counters, Access::TransferWrite)]);
                        cmd.fill_buffer_range(&self.counters, 8, 4, 0);
                    }
                    let mut row0 = 0;
                    while row0 < total_rows {
                        chain.touch(&[
                            (indirect, Access::ComputeReadWrite),
                            (&self.counters, Access::ComputeReadWrite),
                        ]);
                        self.bind(cmd, frame_set, 1, self.exact);
                        let pc = [
                            (i * tile) as i32,
                            (j * tile) as i32,
                            row0 as i32,
                            rows as i32,
                        ];
                        cmd.push_constants(self.layout, bytemuck::cast_slice(&pc));
                        cmd.dispatch(tile.div_ceil(8), tile.div_ceil(8), 1);
                        row0 += rows;
                    }
                    state = chain.finish();
                    Ok(())
                })?;
                progress(j * tx + i + 1, tx * ty);
            }
        }
        let readback = ctx.create_readback_buffer(indirect, 16)?;
        let r = ctx.record_and_submit(|cmd| {
            let mut chain = Chain::resume(cmd, std::mem::take(&mut state));
            // The image, and the exact model's guard counter (slot 2) for
            // `footprint_grazing_count`.
            chain.touch(&[
                (indirect, Access::TransferRead),
                (&readback, Access::TransferWrite),
                (&self.counters, Access::TransferRead),
                (&self.counters_host, Access::TransferWrite),
            ]);
            cmd.copy_image_to_buffer(indirect, &readback);
            cmd.copy_buffer_region(&self.counters, 8, &self.counters_host, 8, 4);
            chain.touch(&[
                (&readback, Access::HostRead),
                (&self.counters_host, Access::HostRead),
            ]);
            Ok(())
        });
        r.and_then(|_| readback.read().map(bytemuck::pod_collect_to_vec))
    }

    /// How many footprint corner rays the last `exact` call rejected as grazing
    /// (FOOTPRINT_MIN_COS in indirect_common.glsl): the guard reports that it ran.
    pub fn footprint_grazing_count(&self) -> VkResult<u32> {
        let c: Vec<u32> = bytemuck::pod_collect_to_vec(&self.counters_host.read()?[..16]);
        Ok(c[2])
    }
}
