//! The frame's screen targets, allocated from the frame plan: one table (`target_descs`)
//! gives each screen-sized resource its format, usage and first contents, and `Targets`
//! makes those that a pass these settings run writes (a render pass needs all of its
//! attachments; a pass that runs has a consumer, else the plan pruned it). Passes look
//! their images up by `Res` (`Targets::get`); an image a running pass needs but no running
//! pass writes is an error naming the resource, not a silent stand-in.
//!
//! The plan used is the settings' plan without the view's pruning (`allocation_plan`): the
//! view can change between frames of one renderer (the bench reads the AO and indirect
//! views after the final image), so every view must find its targets.
//!
//! The light's targets (the shadow depth and the RSM: `Size::Light`, 1 or 6 layers) come
//! from the same table but are allocated apart (`Targets::light`), by the renderer, since
//! they outlive a resize; the screen's `Targets` then holds them too (`Targets::share`),
//! so that a pass finds every target it reads in one place.
//!
//! The frame's buffers come from a second table (`buffer_descs`: the fallback's list,
//! counters, hierarchy and dispatch arguments, the drawn flux texels), allocated when a
//! pass these settings run (or the exact model, with indirect light) touches them; a
//! pass whose shared set binds one that is not allocated binds a stand-in no running pass
//! uses; the host readbacks of the final images are among them. Not here: the passes'
//! private data (noise, kernels, patterns, the flux pyramid) and BOUNCE_CHECK_FINITE's
//! counters (made by the check, which only the environment turns on).

use super::{allocation_plan, PassId, PassStatus, Res, Settings};
pub use crate::frame::targets::Targets;
use crate::gpu::{Context, Image, ImageDesc, VkResult};
use crate::passes::composite::LDR_FORMAT;
use crate::passes::gbuffer::{DEPTH_FORMAT, NORMAL_FORMAT, POSITION_FORMAT, RADIANCE_FORMAT};
use crate::passes::rsm;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::rc::Rc;

/// A target's contents before its first writer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// An attachment: its render pass clears it or overwrites it, from UNDEFINED.
    Attachment,
    /// A storage image: moved to GENERAL (where it stays) and filled with the value, so
    /// that a view showing it before its pass ever ran reads a defined value.
    General([f32; 4]),
}

/// A target's size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// The render size.
    Screen,
    /// The indirect light's low-resolution grid (`IndirectSettings::lowres_scale`).
    Lowres,
    /// The light's maps: `shadow_map_size` square, one layer per cube face (1 for a
    /// spot, 6 for a point light or a wide spot: `renderer::light_layers`).
    Light,
    /// One texel per temporal-gradient stratum of the low-resolution grid
    /// (`passes::gradient::strata`).
    Strata,
}

/// One target.
#[derive(Clone, Copy, Debug)]
pub struct TargetDesc {
    pub res: Res,
    /// The image's name (in allocation reports and validation messages).
    pub name: &'static str,
    pub size: Size,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub init: Init,
}

impl TargetDesc {
    /// Bytes of texel data at `settings`' size (what `memory_estimate` adds up).
    pub fn bytes(&self, settings: &Settings) -> u64 {
        let (w, h) = self.extent(settings);
        w as u64 * h as u64 * texel_bytes(self.format)
    }

    /// Its width and height at `settings`' render size (of each layer for the light's).
    pub fn extent(&self, settings: &Settings) -> (u32, u32) {
        let scale = match self.size {
            Size::Screen => 1,
            Size::Lowres => settings.indirect.lowres_scale(),
            Size::Light => return (settings.shadow_map_size, settings.shadow_map_size),
            Size::Strata => {
                let (s, low) = (
                    settings.indirect.gradient_strata,
                    settings.indirect.lowres_scale(),
                );
                let strata = crate::passes::gradient::strata;
                return (
                    strata(settings.width.div_ceil(low), s),
                    strata(settings.height.div_ceil(low), s),
                );
            }
        };
        (
            settings.width.div_ceil(scale),
            settings.height.div_ceil(scale),
        )
    }
}

/// Bytes per texel of the targets' formats (16, the widest, for any other).
fn texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R32_SFLOAT | vk::Format::D32_SFLOAT => 4,
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB => 4,
        vk::Format::R16G16B16A16_SFLOAT | vk::Format::R16G16B16A16_UINT => 8,
        _ => 16,
    }
}

/// Every target a pass can write, in allocation order.
pub fn target_descs(s: &Settings) -> Vec<TargetDesc> {
    use vk::ImageUsageFlags as U;
    // The G-buffer and the direct light: attachments of the deferred render pass, read
    // as input attachments by its lighting subpass, sampled by the later passes.
    let gbuffer = U::COLOR_ATTACHMENT | U::INPUT_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
    let color = |res, name, format| TargetDesc {
        res,
        name,
        size: Size::Screen,
        format,
        usage: gbuffer,
        init: Init::Attachment,
    };
    // SSAO's output and its blur's: storage writes, sampled reads, AO = 1 until written.
    let ao = |res, name| TargetDesc {
        res,
        name,
        size: Size::Screen,
        format: vk::Format::R32_SFLOAT,
        usage: U::STORAGE | U::SAMPLED | U::TRANSFER_DST,
        init: Init::General([1.0; 4]),
    };
    // The indirect light's images: storage writes, sampled reads, copied by the exact
    // model's readback; zero irradiance until written.
    let indirect = |res, name, size| TargetDesc {
        res,
        name,
        size,
        format: vk::Format::R32G32B32A32_SFLOAT,
        usage: U::STORAGE | U::SAMPLED | U::TRANSFER_DST | U::TRANSFER_SRC,
        init: Init::General([0.0; 4]),
    };
    // The composite's outputs: copied to the readback buffers or blitted to the window.
    let output = |res, name, format| TargetDesc {
        res,
        name,
        size: Size::Screen,
        format,
        usage: U::COLOR_ATTACHMENT | U::TRANSFER_SRC | U::SAMPLED,
        init: Init::Attachment,
    };
    // The light's maps: attachments of the light pass, sampled by the direct light, the
    // gathers, the flux pyramid and the composite's RSM views.
    let light = |res, name, format, usage| TargetDesc {
        res,
        name,
        size: Size::Light,
        format,
        usage: usage | U::SAMPLED,
        init: Init::Attachment,
    };
    let mut v = vec![
        light(
            Res::ShadowDepth,
            "shadow depth",
            vk::Format::D32_SFLOAT,
            U::DEPTH_STENCIL_ATTACHMENT,
        ),
        light(
            Res::RsmPosition,
            "rsm position",
            rsm::POSITION_FORMAT,
            U::COLOR_ATTACHMENT,
        ),
        light(
            Res::RsmNormal,
            "rsm normal",
            rsm::NORMAL_FORMAT,
            U::COLOR_ATTACHMENT,
        ),
        light(
            Res::RsmFlux,
            "rsm flux",
            rsm::FLUX_FORMAT,
            U::COLOR_ATTACHMENT,
        ),
        color(Res::Normal, "gbuffer normal", NORMAL_FORMAT),
        color(Res::Albedo, "gbuffer albedo", s.albedo.format()),
        color(Res::Position, "gbuffer position", POSITION_FORMAT),
        color(Res::Lightpos, "gbuffer lightpos", POSITION_FORMAT),
        color(Res::Direct, "direct radiance", RADIANCE_FORMAT),
        TargetDesc {
            res: Res::Depth,
            name: "gbuffer depth",
            size: Size::Screen,
            format: DEPTH_FORMAT,
            usage: U::DEPTH_STENCIL_ATTACHMENT | U::SAMPLED,
            init: Init::Attachment,
        },
        ao(Res::AoRaw, "ao raw"),
        ao(Res::Ao, "ao"),
        indirect(Res::IndirectLowres, "indirect lowres", Size::Lowres),
        indirect(Res::Indirect, "indirect", Size::Screen),
        indirect(Res::IndirectLowresRaw, "indirect lowres raw", Size::Lowres),
        output(Res::FinalHdr, "final hdr", RADIANCE_FORMAT),
        output(Res::FinalLdr, "final ldr", LDR_FORMAT),
    ];
    // Storage images several to a resource, zero until written (sampled too, by
    // BOUNCE_CHECK_FINITE's check): `--accumulate`'s history, three images (two means,
    // the pass reads one and writes the other, and the geometry; zero = no history), and
    // `--gradient-strata`'s kept samples and change per stratum (zero = none kept).
    let storage = |res, size, images: &[(&'static str, vk::Format)]| -> Vec<TargetDesc> {
        let desc = |&(name, format): &(&'static str, vk::Format)| TargetDesc {
            res,
            name,
            size,
            format,
            usage: U::STORAGE | U::SAMPLED | U::TRANSFER_DST,
            init: Init::General([0.0; 4]),
        };
        images.iter().map(desc).collect()
    };
    let history = &crate::passes::temporal::HISTORY;
    v.extend(storage(Res::TemporalHistory, Size::Screen, history));
    let gradient = &crate::passes::gradient::IMAGES;
    v.extend(storage(Res::TemporalGradient, Size::Strata, gradient));
    v
}

/// One buffer of the frame.
#[derive(Clone, Copy, Debug)]
pub struct BufferDesc {
    pub res: Res,
    pub name: &'static str,
    pub bytes: u64,
    pub usage: vk::BufferUsageFlags,
    pub memory: BufferMemory,
}

/// Where a buffer lives and what it holds before its first writer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferMemory {
    /// Device-local; its passes write it before they read it.
    Device,
    /// Read before any pass writes it (the drawn flux texels without `--flux-samples`):
    /// host-visible, zero-filled.
    Zeroed,
    /// Host-readable: a copy destination the host reads once the frame completed.
    Readback,
}

/// Every buffer a pass can touch, at `s`' render size.
pub fn buffer_descs(s: &Settings) -> Vec<BufferDesc> {
    use vk::BufferUsageFlags as U;
    let pixels = s.width as u64 * s.height as u64;
    let gpu = |res, name, bytes, usage| BufferDesc {
        res,
        name,
        bytes,
        usage,
        memory: BufferMemory::Device,
    };
    let readback = |name, bytes_per_pixel| BufferDesc {
        res: Res::Readback,
        name,
        bytes: pixels * bytes_per_pixel,
        usage: U::TRANSFER_DST,
        memory: BufferMemory::Readback,
    };
    vec![
        gpu(
            Res::FallbackList,
            "fallback list",
            pixels * 4,
            U::STORAGE_BUFFER,
        ),
        // Cleared by fills, copied out for the statistics.
        gpu(
            Res::FallbackCounters,
            "fallback counters",
            16,
            U::STORAGE_BUFFER | U::TRANSFER_DST | U::TRANSFER_SRC,
        ),
        gpu(
            Res::FallbackArgs,
            "fallback dispatch args",
            16,
            U::STORAGE_BUFFER | U::INDIRECT_BUFFER,
        ),
        gpu(
            Res::FallbackHier,
            "fallback hierarchy",
            crate::passes::indirect::hier_bytes(s),
            U::STORAGE_BUFFER | U::INDIRECT_BUFFER | U::TRANSFER_DST | U::TRANSFER_SRC,
        ),
        // Zero: no reservoir kept (M = 0) until the gather's first frame.
        BufferDesc {
            res: Res::GatherReservoirs,
            name: "gather reservoirs",
            bytes: crate::passes::indirect::reservoir_bytes(s),
            usage: U::STORAGE_BUFFER,
            memory: BufferMemory::Zeroed,
        },
        // Zero: no flux (total 0) until flux_sampling's first draw.
        BufferDesc {
            res: Res::FluxVpls,
            name: "flux vpls",
            bytes: crate::passes::flux_sampling::vpl_bytes(s.flux_pyramid_runs()),
            usage: U::STORAGE_BUFFER,
            memory: BufferMemory::Zeroed,
        },
        // The final images' copies (RGBA32F, RGBA8), for `Renderer::read_images`.
        readback("readback hdr", 16),
        readback("readback ldr", 4),
    ]
}

/// The buffers these settings allocate: those a pass they run touches (reads or writes:
/// the drawn flux texels are read by every gather, written only with `--flux-samples`),
/// the exact model's (`Renderer::exact_indirect`) when indirect light is on, and the
/// readbacks (any frame may be read back).
pub fn planned_buffers(s: &Settings) -> Vec<BufferDesc> {
    let mut plan: Vec<_> = allocation_plan(s)
        .into_iter()
        .filter(|p| p.status == PassStatus::Run)
        .map(|p| p.decl)
        .collect();
    if s.indirect.enabled {
        plan.push(crate::passes::indirect::EXACT_DECL);
    }
    plan.push(crate::passes::READBACK_DECL);
    buffer_descs(s)
        .into_iter()
        .filter(|d| plan.iter().any(|p| p.uses.iter().any(|u| u.0 == d.res)))
        .collect()
}

/// The screen targets these settings allocate: those a pass they run writes, whatever the
/// view.
pub fn planned_targets(s: &Settings) -> Vec<TargetDesc> {
    let plan = allocation_plan(s);
    let written = |r: Res| {
        plan.iter()
            .any(|p| p.status == PassStatus::Run && p.decl.writes_res(r))
    };
    target_descs(s)
        .into_iter()
        .filter(|d| d.size != Size::Light && written(d.res))
        .collect()
}

/// The light's targets these settings allocate: what their light pass writes (the shadow
/// depth; the RSM too with indirect light), also when the plan skips the pass (its
/// targets are sampled all the same, cleared: no occluder, no flux).
pub fn planned_light_targets(s: &Settings) -> Vec<TargetDesc> {
    let plan = allocation_plan(s);
    let written = |r: Res| {
        plan.iter()
            .any(|p| p.decl.id == PassId::Light && p.decl.writes_res(r))
    };
    target_descs(s)
        .into_iter()
        .filter(|d| d.size == Size::Light && written(d.res))
        .collect()
}

impl Targets {
    /// The screen targets.
    pub fn new(ctx: &Context, settings: &Settings) -> VkResult<Targets> {
        let extent = vk::Extent2D {
            width: settings.width,
            height: settings.height,
        };
        let mut t = Self::allocate(ctx, settings, extent, 1, planned_targets(settings))?;
        for d in planned_buffers(settings) {
            let buffer = match d.memory {
                BufferMemory::Zeroed => {
                    ctx.create_buffer_with_data(d.name, &vec![0u8; d.bytes as usize], d.usage)?
                }
                BufferMemory::Device => {
                    ctx.create_buffer(d.name, d.bytes, d.usage, MemoryLocation::GpuOnly)?
                }
                BufferMemory::Readback => {
                    ctx.create_buffer(d.name, d.bytes, d.usage, MemoryLocation::GpuToCpu)?
                }
            };
            t.buffers.push((d.res, Rc::new(buffer)));
        }
        Ok(t)
    }

    /// The light's targets, `layers` layers each.
    pub fn light(ctx: &Context, settings: &Settings, layers: u32) -> VkResult<Targets> {
        let n = settings.shadow_map_size;
        let extent = vk::Extent2D {
            width: n,
            height: n,
        };
        Self::allocate(
            ctx,
            settings,
            extent,
            layers,
            planned_light_targets(settings),
        )
    }

    fn allocate(
        ctx: &Context,
        settings: &Settings,
        extent: vk::Extent2D,
        layers: u32,
        descs: Vec<TargetDesc>,
    ) -> VkResult<Targets> {
        let mut targets = Targets {
            extent,
            images: Vec::new(),
            buffers: Vec::new(),
        };
        let mut general: Vec<([f32; 4], usize)> = Vec::new();
        for d in descs {
            let (width, height) = d.extent(settings);
            let desc = ImageDesc {
                name: d.name,
                width,
                height,
                format: d.format,
                usage: d.usage,
            };
            let image = if d.size == Size::Light {
                ctx.create_array_image(&desc, layers)?
            } else {
                ctx.create_image(&desc)?
            };
            if let Init::General(v) = d.init {
                general.push((v, targets.images.len()));
            }
            targets.images.push((d.res, Rc::new(image)));
        }
        // One submission per fill value.
        let mut values: Vec<[f32; 4]> = Vec::new();
        for (v, _) in &general {
            if !values.contains(v) {
                values.push(*v);
            }
        }
        for v in values {
            let imgs: Vec<&Image> = general
                .iter()
                .filter(|g| g.0 == v)
                .map(|g| &*targets.images[g.1].1)
                .collect();
            ctx.init_general_images(&imgs, v)?;
        }
        Ok(targets)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::renderer::View;

    fn allocated(s: &Settings) -> Vec<Res> {
        planned_targets(s).iter().map(|d| d.res).collect()
    }

    #[test]
    fn ao_targets_exist_only_when_ssao_runs_whatever_the_view() {
        // Today's default darkens only the ambient term, which is 0: AO is never read.
        let default = allocated(&Settings::default());
        assert!(!default.contains(&Res::Ao), "{default:?}");
        let s = Settings {
            ao_term: crate::passes::composite::AoTerm::All,
            ..Settings::default()
        };
        let all = allocated(&s);
        for r in [
            Res::Normal,
            Res::Depth,
            Res::Direct,
            Res::Ao,
            Res::AoRaw,
            Res::FinalLdr,
        ] {
            assert!(all.contains(&r), "{r:?} missing from {all:?}");
        }
        // A view that does not show AO still allocates it (the view may change).
        let normal_view = Settings {
            view: View::Normal,
            ..s.clone()
        };
        assert_eq!(allocated(&normal_view), all);
        let mut off = s.clone();
        off.ssao.enabled = false;
        let without = allocated(&off);
        assert!(!without.contains(&Res::Ao) && !without.contains(&Res::AoRaw));
        assert!(without.contains(&Res::Normal) && without.contains(&Res::FinalHdr));
        // Indirect light: its images; the raw low-res samples only with the denoise.
        let mut ind = s.clone();
        ind.indirect.enabled = true;
        ind.indirect.denoise = false;
        let with = allocated(&ind);
        assert!(with.contains(&Res::Indirect) && with.contains(&Res::IndirectLowres));
        assert!(!with.contains(&Res::IndirectLowresRaw), "{with:?}");
        ind.indirect.denoise = true;
        assert!(allocated(&ind).contains(&Res::IndirectLowresRaw));
        ind.indirect.enabled = false;
        assert!(!allocated(&ind).contains(&Res::Indirect));
        // Without pruning every pass runs, so every target exists.
        off.prune = false;
        assert_eq!(allocated(&off), all);
    }

    #[test]
    fn the_light_targets_are_the_shadow_depth_and_the_rsm_with_indirect_light() {
        let light = |s: &Settings| planned_light_targets(s).iter().map(|d| d.res).collect();
        let light: fn(&Settings) -> Vec<Res> = light;
        let mut s = Settings::default();
        s.indirect.enabled = true;
        let rsm = [
            Res::ShadowDepth,
            Res::RsmPosition,
            Res::RsmNormal,
            Res::RsmFlux,
        ];
        assert_eq!(light(&s), rsm);
        // The screen's targets never include them (they outlive a resize).
        assert!(allocated(&s).iter().all(|r| !rsm.contains(r)));
        // Indirect light off: the shadow map only, also with shadows off (the light pass
        // is skipped, but the direct light samples its cleared depth).
        s.indirect.enabled = false;
        assert_eq!(light(&s), [Res::ShadowDepth]);
        s.shadows = false;
        assert_eq!(light(&s), [Res::ShadowDepth]);
        // Without pruning the RSM is rendered whatever the settings.
        s.prune = false;
        assert_eq!(light(&s), rsm);
        let d = planned_light_targets(&s);
        assert!(d
            .iter()
            .all(|d| d.extent(&s) == (s.shadow_map_size, s.shadow_map_size)));
    }

    #[test]
    fn the_temporal_history_is_three_images_allocated_only_with_accumulation() {
        let history = |s: &Settings| {
            planned_targets(s)
                .iter()
                .filter(|d| d.res == Res::TemporalHistory)
                .count()
        };
        let mut s = Settings::default();
        s.indirect.enabled = true;
        assert_eq!(history(&s), 0, "--accumulate 0");
        s.indirect.accumulate = 4;
        assert_eq!(history(&s), 3);
        let bytes = |s: &Settings| -> u64 {
            planned_targets(s)
                .iter()
                .filter(|d| d.res == Res::TemporalHistory)
                .map(|d| d.bytes(s))
                .sum()
        };
        // 2 × RGBA16F mean + RGBA16UI geometry per pixel: 24 bytes.
        assert_eq!(bytes(&s), (8 + 8 + 8) * (s.width * s.height) as u64);
        // The goal at 1920×1080: at most 48 MiB (47.5).
        (s.width, s.height) = (1920, 1080);
        let mib = bytes(&s) as f64 / f64::from(1 << 20);
        assert!(mib <= 48.0, "{mib:.1} MiB");
        s.indirect.enabled = false;
        assert_eq!(history(&s), 0, "no indirect light to accumulate");
    }

    #[test]
    fn the_kept_reservoirs_are_allocated_only_with_their_reuse_and_fit_the_history_budget() {
        let reservoirs = |s: &Settings| -> Option<u64> {
            planned_buffers(s)
                .iter()
                .find(|d| d.res == Res::GatherReservoirs)
                .map(|d| d.bytes)
        };
        let history = |s: &Settings| -> u64 {
            planned_targets(s)
                .iter()
                .filter(|d| d.res == Res::TemporalHistory)
                .map(|d| d.bytes(s))
                .sum()
        };
        let mut s = Settings {
            width: 1920,
            height: 1080,
            ..Settings::default()
        };
        s.indirect.accumulate = 16;
        s.indirect.visibility_samples = 1;
        assert_eq!(reservoirs(&s), None, "--reservoir-history 0");
        s.indirect.reservoir_history = 8;
        // 1/8: 240 × 135 low-res samples, one 8-byte record per reservoir, two frames'.
        assert_eq!(reservoirs(&s), Some(2 * 240 * 135 * 8));
        // The goal at 1920×1080: history plus reservoirs at most 48 MiB (47.95 with one
        // reservoir; each more adds 0.49).
        let mib = (history(&s) + reservoirs(&s).unwrap()) as f64 / f64::from(1 << 20);
        assert!(mib <= 48.0, "{mib:.2} MiB");
        s.indirect.visibility_samples = 2;
        assert_eq!(reservoirs(&s), Some(2 * 2 * 240 * 135 * 8));
        s.indirect.accumulate = 0;
        assert_eq!(
            reservoirs(&s),
            None,
            "no history geometry to find the last frame's"
        );
    }

    #[test]
    fn the_temporal_gradient_is_two_images_per_stratum_only_when_it_runs() {
        let gradient = |s: &Settings| -> Vec<(u32, u32)> {
            planned_targets(s)
                .iter()
                .filter(|d| d.res == Res::TemporalGradient)
                .map(|d| d.extent(s))
                .collect()
        };
        let mut s = Settings {
            width: 1920,
            height: 1080,
            ..Settings::default()
        };
        assert!(gradient(&s).is_empty(), "--accumulate 0");
        s.indirect.accumulate = 16;
        // 1/8: 240 × 135 low-res samples; strata of 3 × 3: 80 × 45.
        assert_eq!(gradient(&s), vec![(80, 45); 2]);
        s.indirect.gradient_strata = 4;
        assert_eq!(gradient(&s), vec![(60, 34); 2]);
        s.indirect.gradient_strata = 0;
        assert!(gradient(&s).is_empty(), "--gradient-strata 0");
        s.indirect.gradient_strata = 3;
        s.indirect.interpolation = false;
        assert!(
            gradient(&s).is_empty(),
            "no low-res samples to gather again"
        );
    }

    #[test]
    fn buffers_exist_for_the_passes_that_touch_them() {
        let mut s = Settings::default();
        s.indirect.enabled = true;
        s.indirect.interpolation = true;
        let buffers =
            |s: &Settings| -> Vec<Res> { planned_buffers(s).iter().map(|d| d.res).collect() };
        let all = [
            Res::FallbackList,
            Res::FallbackCounters,
            Res::FallbackArgs,
            Res::FallbackHier,
            Res::FluxVpls,
        ];
        assert_eq!(buffers(&s)[..5], all);
        assert_eq!(buffers(&s)[5..], [Res::Readback, Res::Readback]);
        // The full gather: no fallback, but the exact model's guard counter, and the
        // drawn texels every gather reads (zero without --flux-samples).
        s.indirect.interpolation = false;
        assert_eq!(
            buffers(&s),
            [
                Res::FallbackCounters,
                Res::FluxVpls,
                Res::Readback,
                Res::Readback
            ]
        );
        let vpls = planned_buffers(&s)[1];
        assert_eq!(vpls.memory, BufferMemory::Zeroed);
        s.indirect.enabled = false;
        assert_eq!(buffers(&s), [Res::Readback, Res::Readback]);
    }

    #[test]
    fn a_missing_target_is_an_error_naming_it() {
        let t = Targets {
            extent: vk::Extent2D {
                width: 1,
                height: 1,
            },
            images: Vec::new(),
            buffers: Vec::new(),
        };
        let e = t.get(Res::Ao).err().expect("no targets").to_string();
        assert!(e.contains("`ao` is not allocated"), "{e}");
    }
}
