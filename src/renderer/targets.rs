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
//! Not here yet: the temporal history, the fallback's buffers and the RSM (their passes
//! still make them; the RSM outlives a resize), and the readback buffers.

use super::{allocation_plan, PassStatus, Res, Settings};
use crate::gpu::{Context, Image, ImageDesc, VkError, VkResult};
use crate::passes::composite::LDR_FORMAT;
use crate::passes::gbuffer::{DEPTH_FORMAT, NORMAL_FORMAT, POSITION_FORMAT, RADIANCE_FORMAT};
use ash::vk;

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
}

/// One screen-sized target.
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

    /// Its width and height at `settings`' render size.
    pub fn extent(&self, settings: &Settings) -> (u32, u32) {
        let scale = match self.size {
            Size::Screen => 1,
            Size::Lowres => settings.indirect.lowres_scale(),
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
        vk::Format::R16G16B16A16_SFLOAT => 8,
        _ => 16,
    }
}

/// Every screen-sized target a pass can write, in allocation order.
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
    vec![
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
    ]
}

/// The targets these settings allocate: those a pass they run writes, whatever the view.
pub fn planned_targets(s: &Settings) -> Vec<TargetDesc> {
    let plan = allocation_plan(s);
    let written = |r: Res| {
        plan.iter()
            .any(|p| p.status == PassStatus::Run && p.decl.writes_res(r))
    };
    target_descs(s)
        .into_iter()
        .filter(|d| written(d.res))
        .collect()
}

/// The screen targets these settings' passes write, owned here (freed on drop, also when
/// a later allocation failed).
pub struct Targets {
    extent: vk::Extent2D,
    images: Vec<(Res, Image)>,
}

impl Targets {
    pub fn new(ctx: &Context, settings: &Settings) -> VkResult<Targets> {
        let extent = vk::Extent2D {
            width: settings.width,
            height: settings.height,
        };
        let mut targets = Targets {
            extent,
            images: Vec::new(),
        };
        let mut general: Vec<([f32; 4], usize)> = Vec::new();
        for d in planned_targets(settings) {
            let (width, height) = d.extent(settings);
            let image = ctx.create_image(&ImageDesc {
                name: d.name,
                width,
                height,
                format: d.format,
                usage: d.usage,
            })?;
            if let Init::General(v) = d.init {
                general.push((v, targets.images.len()));
            }
            targets.images.push((d.res, image));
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
                .map(|g| &targets.images[g.1].1)
                .collect();
            ctx.init_general_images(&imgs, v)?;
        }
        Ok(targets)
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The target of `res`, if these settings allocate it.
    pub fn image(&self, res: Res) -> Option<&Image> {
        self.images.iter().find(|(r, _)| *r == res).map(|(_, i)| i)
    }

    /// The target of `res`; an error naming it when no pass these settings run writes it.
    pub fn get(&self, res: Res) -> VkResult<&Image> {
        self.image(res).ok_or_else(|| {
            VkError::Interface(format!(
                "`{}` is not allocated: no pass these settings run writes it",
                res.name()
            ))
        })
    }

    /// The resources allocated, in allocation order.
    pub fn allocated(&self) -> impl Iterator<Item = Res> + '_ {
        self.images.iter().map(|(r, _)| *r)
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
    fn a_missing_target_is_an_error_naming_it() {
        let t = Targets {
            extent: vk::Extent2D {
                width: 1,
                height: 1,
            },
            images: Vec::new(),
        };
        let e = t.get(Res::Ao).err().expect("no targets").to_string();
        assert!(e.contains("`ao` is not allocated"), "{e}");
    }
}
