//! The techniques, one file per pass (and one shader per stage, named the same):
//!
//! | pass           | reads                          | writes                               |
//! |----------------|--------------------------------|--------------------------------------|
//! | `rsm`          | scene geometry, textures       | shadow depth, RSM position/normal/flux (`shadow_map`: depth only); 1 layer for a spot, 6 cube faces for a point light |
//! | `gbuffer`      | scene geometry, textures       | normal, albedo, position, light-pos, depth |
//! | `direct_light` | G-buffer (input attachments), shadow depth | direct radiance          |
//! | `ssao`         | depth, normal                  | raw AO                               |
//! | `ssao_blur`    | raw AO, depth, normal          | AO                                   |
//! | `flux_sampling` | RSM flux                      | flux pyramid, drawn texels (`--flux-samples`) |
//! | `indirect_gather` | position, normal, RSM, drawn texels | low-res indirect irradiance    |
//! | `indirect_interpolate` | low-res indirect, position, normal | indirect, fallback list     |
//! | `indirect_fallback` | fallback list, position, normal, RSM | indirect                  |
//! | `indirect_gradient` | low-res indirect, RSM, history, gradient samples | gradient (`--gradient-strata`) |
//! | `indirect_temporal` | indirect, position, normal, history, gradient | indirect, history (`--accumulate`) |
//! | `composite`    | direct, albedo, AO, indirect   | final HDR, final sRGB                |

pub mod check_finite;
pub mod composite;
pub mod deferred;
pub mod direct_light;
pub mod flux_sampling;
pub mod gbuffer;
pub mod gradient;
pub mod indirect;
pub mod rsm;
pub mod ssao;
pub mod temporal;

use crate::frame::targets::Targets;
pub use crate::frame::{Access, PassDecl, PassId, Res};

/// A render pass's attachments and subpasses, generated from the declarations of its
/// subpasses (in order): the attachments are the resources they write as colour or depth
/// attachments, in declaration order; each subpass draws into its own, and reads as input
/// attachments (`Access::InputAttachment`) what an earlier subpass of the same render
/// pass wrote.
#[derive(Clone, Debug)]
pub struct RenderPassLayout {
    pub attachments: Vec<Res>,
    pub subpasses: Vec<crate::gpu::SubpassDesc>,
    /// Who reads the attachments outside the render pass: every other declared read of
    /// them (`ALL_DECLS`), before it (last frame's) and after it.
    pub external: crate::gpu::External,
}

/// The copy of the final images into host-visible buffers (`render_frame`'s `readback`;
/// not timed).
pub const READBACK_DECL: PassDecl = crate::decl!(
    "readback", Readback;
    TransferRead: FinalHdr, FinalLdr;
    TransferWrite: Readback
);

/// The window's overlay (egui: the profiler and settings panel), drawn over the display
/// image after the composite (`renderer::Overlay`; `bounce view` only, `--no-ui` off).
pub const UI_DECL: PassDecl = crate::decl!(
    "ui", Ui;
    ColorAttachmentLoad: FinalLdr
);

/// Every pass declaration a frame (or the exact model) can record: what the render
/// passes' external dependencies are derived from.
pub const ALL_DECLS: &[&PassDecl] = &[
    &rsm::DECL,
    &rsm::SHADOW_ONLY_DECL,
    &gbuffer::DECL,
    &direct_light::DECL,
    &ssao::DECL,
    &ssao::BLUR_DECL,
    &flux_sampling::DECL,
    &indirect::GATHER_DECL,
    &indirect::GATHER_RAW_DECL,
    &indirect::GATHER_RESERVOIRS_DECL,
    &indirect::GATHER_RAW_RESERVOIRS_DECL,
    &indirect::DENOISE_DECL,
    &indirect::INTERPOLATE_DECL,
    &indirect::INTERPOLATE_HISTORY_DECL,
    &indirect::INTERPOLATE_HISTORY_GRADIENT_DECL,
    &indirect::FALLBACK_DECL,
    &indirect::FULL_GATHER_DECL,
    &indirect::EXACT_DECL,
    &gradient::DECL,
    &gradient::RAW_DECL,
    &temporal::DECL,
    &temporal::GRADIENT_DECL,
    &composite::DECL,
    &UI_DECL,
    &check_finite::DECL,
    &READBACK_DECL,
];

/// The frame's data flow as a Mermaid flowchart (docs/architecture.md): every pass of
/// `ALL_DECLS` once (its variants merged: the gathers at low and full resolution are one
/// `indirect_gather`) and each resource it reads (an arrow into it) and writes (out of it).
pub fn data_flow_mermaid() -> String {
    let mut passes: Vec<(&str, Vec<Res>, Vec<Res>)> = Vec::new();
    for d in ALL_DECLS {
        let k = match passes.iter().position(|p| p.0 == d.name) {
            Some(k) => k,
            None => {
                passes.push((d.name, Vec::new(), Vec::new()));
                passes.len() - 1
            }
        };
        for r in d.reads() {
            if !passes[k].1.contains(&r) {
                passes[k].1.push(r);
            }
        }
        for r in d.writes() {
            if !passes[k].2.contains(&r) {
                passes[k].2.push(r);
            }
        }
    }
    let mut s = String::from("```mermaid\nflowchart LR\n");
    let mut declared: Vec<Res> = Vec::new();
    for (name, reads, writes) in &passes {
        s += &format!("  pass_{name}[\"{name}\"]\n");
        for &r in reads.iter().chain(writes) {
            if !declared.contains(&r) {
                declared.push(r);
                s += &format!("  res_{0}([\"{0}\"])\n", r.name());
            }
        }
        for r in reads {
            s += &format!("  res_{} --> pass_{name}\n", r.name());
        }
        for r in writes {
            s += &format!("  pass_{name} --> res_{}\n", r.name());
        }
    }
    s += "```\n";
    s
}

pub fn render_pass_layout(decls: &[&PassDecl]) -> Result<RenderPassLayout, String> {
    let mut attachments: Vec<Res> = Vec::new();
    let mut subpasses = Vec::new();
    for d in decls {
        let mut sub = crate::gpu::SubpassDesc::default();
        for &(r, a) in d.uses {
            let index = |attachments: &mut Vec<Res>| -> Result<u32, String> {
                if attachments.contains(&r) {
                    return Err(format!(
                        "{}: `{}` is already an attachment of an earlier subpass",
                        d.name,
                        r.name()
                    ));
                }
                attachments.push(r);
                Ok(attachments.len() as u32 - 1)
            };
            match a {
                Access::ColorAttachment => sub.colors.push(index(&mut attachments)?),
                Access::DepthAttachment => {
                    if sub.depth.is_some() {
                        return Err(format!("{}: two depth attachments", d.name));
                    }
                    sub.depth = Some(index(&mut attachments)?);
                }
                Access::InputAttachment => match attachments.iter().position(|&x| x == r) {
                    Some(i) => sub.inputs.push(i as u32),
                    None => {
                        return Err(format!(
                            "{}: input attachment `{}` is written by no earlier subpass",
                            d.name,
                            r.name()
                        ))
                    }
                },
                _ => {}
            }
        }
        subpasses.push(sub);
    }
    let mut readers = crate::gpu::Usage::default();
    for d in ALL_DECLS.iter().filter(|d| !decls.contains(d)) {
        for &(r, a) in d.uses {
            if a.is_read() && attachments.contains(&r) {
                readers = readers.union(a.usage());
            }
        }
    }
    Ok(RenderPassLayout {
        attachments,
        subpasses,
        external: crate::gpu::External {
            readers_before: readers.stage,
            readers_after: (readers.stage, readers.reads),
            writers_before: Default::default(),
        },
    })
}

/// The render pass of `decls` (`render_pass_layout`) over their attachments in
/// `targets`, each cleared when it begins and left for the passes after it to sample
/// (`gpu::cleared_for_sampling`; its external dependencies are those readers, last
/// frame's and this frame's); kept in `objects`, with the attachments' images in order.
pub fn cleared_render_pass<'t>(
    ctx: &crate::gpu::Context,
    objects: &mut crate::gpu::Objects,
    targets: &'t Targets,
    decls: &[&PassDecl],
) -> crate::gpu::VkResult<(ash::vk::RenderPass, Vec<&'t crate::gpu::Image>)> {
    let layout = render_pass_layout(decls).map_err(crate::gpu::VkError::Interface)?;
    let images = layout
        .attachments
        .iter()
        .map(|&r| targets.get(r))
        .collect::<crate::gpu::VkResult<Vec<_>>>()?;
    let attachments = images
        .iter()
        .map(|i| crate::gpu::cleared_for_sampling(i.format))
        .collect();
    let render_pass = objects.keep(ctx.create_render_pass(&crate::gpu::RenderPassDesc {
        attachments,
        subpasses: layout.subpasses,
        external: layout.external,
    })?);
    Ok((render_pass, images))
}

/// A pass's descriptor set, written from what each binding is: a frame resource the
/// passes read or write (`read` / `write`, by its `Res`), data private to the pass
/// (`private`: a noise texture, a sample pattern), or a binding these passes leave alone
/// but must fill because lavapipe reads whole sets (`unused`). `commit` checks the frame
/// resources against the declarations of the passes that bind the set: a resource bound
/// but not declared would get no barrier from the frame plan, so it is refused here, at
/// construction, with the binding and the resource named. Then the set is written, and
/// `Context::write_set` checks it against the shaders' layout.
pub struct PassSet<'a> {
    decls: &'a [&'a PassDecl],
    slots: Vec<(u32, crate::gpu::Bind<'a>)>,
    error: Option<String>,
}

impl<'a> PassSet<'a> {
    pub fn new(decls: &'a [&'a PassDecl]) -> Self {
        PassSet {
            decls,
            slots: Vec::new(),
            error: None,
        }
    }

    fn names(&self) -> String {
        let mut v: Vec<&str> = self.decls.iter().map(|d| d.name).collect();
        v.dedup();
        v.join("/")
    }

    /// Record the first error: no declaration uses `res` in a way that fits the
    /// binding `bind` at `binding` (`writes`: written through it, else read).
    fn require(&mut self, binding: u32, res: Res, writes: bool, bind: &crate::gpu::Bind) {
        use crate::gpu::Bind;
        // The access kinds a binding of this type can be.
        let fits = |a: Access| match bind {
            Bind::Input(_) => a == Access::InputAttachment && !writes,
            Bind::Storage(_) | Bind::StorageBuffer(_) if writes => {
                matches!(a, Access::ComputeWrite | Access::ComputeReadWrite)
            }
            _ => {
                !writes
                    && matches!(
                        a,
                        Access::ComputeRead | Access::ComputeReadWrite | Access::FragmentRead
                    )
            }
        };
        let uses: Vec<Access> = self
            .decls
            .iter()
            .flat_map(|d| d.uses.iter())
            .filter(|(r, _)| *r == res)
            .map(|&(_, a)| a)
            .collect();
        if uses.iter().any(|&a| fits(a)) || self.error.is_some() {
            return;
        }
        let verb = if writes { "write" } else { "read" };
        let direction = |a: &Access| if writes { a.is_write() } else { a.is_read() };
        self.error = Some(if !uses.iter().any(direction) {
            format!(
                "{}: binding {binding} {verb}s `{}`, which its declaration does not {verb} \
                 (it would get no barrier)",
                self.names(),
                res.name()
            )
        } else {
            format!(
                "{}: binding {binding} {verb}s `{}` through a {:?} binding, but its \
                 declaration uses it as {uses:?} (its barriers would be for other stages)",
                self.names(),
                res.name(),
                bind.ty()
            )
        });
    }

    /// A frame resource the passes read (any kind of binding).
    pub fn read(mut self, binding: u32, res: Res, bind: crate::gpu::Bind<'a>) -> Self {
        self.require(binding, res, false, &bind);
        self.slots.push((binding, bind));
        self
    }

    /// A frame resource the passes write: a storage image or buffer.
    pub fn write(mut self, binding: u32, res: Res, bind: crate::gpu::Bind<'a>) -> Self {
        use crate::gpu::Bind;
        if !matches!(bind, Bind::Storage(_) | Bind::StorageBuffer(_)) && self.error.is_none() {
            self.error = Some(format!(
                "{}: binding {binding} writes `{}` through a read-only {:?} binding",
                self.names(),
                res.name(),
                bind.ty()
            ));
        }
        self.require(binding, res, true, &bind);
        self.slots.push((binding, bind));
        self
    }

    /// A frame resource the passes read and write in place (a storage binding).
    pub fn read_write(mut self, binding: u32, res: Res, bind: crate::gpu::Bind<'a>) -> Self {
        self.require(binding, res, false, &bind);
        self.write(binding, res, bind)
    }

    /// A frame target the passes read, bound from the frame's `Targets` (an error naming
    /// it when these settings allocate no such target).
    pub fn read_target(
        self,
        binding: u32,
        res: Res,
        targets: &'a Targets,
        bind: impl FnOnce(&'a crate::gpu::Image) -> crate::gpu::Bind<'a>,
    ) -> Self {
        match targets.get(res) {
            Ok(image) => self.read(binding, res, bind(image)),
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// A frame target the passes read when these settings allocate it, or a stand-in
    /// that no pass writes (a 1×1 dummy) when they do not.
    pub fn read_target_or(
        self,
        binding: u32,
        res: Res,
        targets: &'a Targets,
        bind: impl FnOnce(&'a crate::gpu::Image) -> crate::gpu::Bind<'a>,
        stand_in: crate::gpu::Bind<'a>,
    ) -> Self {
        self.read_or(
            binding,
            targets.image(res).map(|i| (res, bind(i))),
            stand_in,
        )
    }

    fn fail(mut self, e: String) -> Self {
        if self.error.is_none() {
            self.error = Some(format!("{}: {e}", self.names()));
        }
        self
    }

    /// A frame resource the passes read when these settings allocate it (`Some`), or a
    /// stand-in that no pass writes (a 1×1 dummy) when they do not.
    pub fn read_or(
        self,
        binding: u32,
        res: Option<(Res, crate::gpu::Bind<'a>)>,
        stand_in: crate::gpu::Bind<'a>,
    ) -> Self {
        match res {
            Some((r, b)) => self.read(binding, r, b),
            None => self.private(binding, stand_in),
        }
    }

    /// Data only this pass touches (uploaded once: no barrier).
    pub fn private(mut self, binding: u32, bind: crate::gpu::Bind<'a>) -> Self {
        self.slots.push((binding, bind));
        self
    }

    /// A binding the shaders declare but these passes do not access.
    pub fn unused(self, binding: u32, bind: crate::gpu::Bind<'a>) -> Self {
        self.private(binding, bind)
    }

    /// Check and write the set.
    pub fn commit(
        self,
        ctx: &crate::gpu::Context,
        layout: ash::vk::DescriptorSetLayout,
        set: ash::vk::DescriptorSet,
    ) -> crate::gpu::VkResult<()> {
        if let Some(e) = self.error {
            return Err(crate::gpu::VkError::Interface(e));
        }
        ctx.write_set(&self.names(), layout, set, &self.slots)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The render passes' external readers come from `ALL_DECLS`: a pass missing there
    /// would read an attachment with no dependency on its render pass. Every recorder has a
    /// declaration in it (the match is exhaustive, so a new `PassId` must be listed here).
    #[test]
    fn the_architecture_doc_shows_the_declared_data_flow() {
        // docs/architecture.md's diagram is generated from the declarations; with
        // UPDATE_DOCS=1 this rewrites it, else it fails when the two differ.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md");
        let doc = std::fs::read_to_string(&path).unwrap();
        let (begin, end) = ("<!-- data-flow begin -->\n", "<!-- data-flow end -->");
        let a = doc.find(begin).expect("data-flow begin marker") + begin.len();
        let b = doc.find(end).expect("data-flow end marker");
        let want = data_flow_mermaid();
        if doc[a..b] != want {
            if std::env::var_os("UPDATE_DOCS").is_some() {
                std::fs::write(&path, format!("{}{want}{}", &doc[..a], &doc[b..])).unwrap();
            } else {
                panic!("docs/architecture.md's data flow is stale: run with UPDATE_DOCS=1");
            }
        }
        assert!(
            want.contains("pass_indirect_gather --> res_indirect_lowres"),
            "{want}"
        );
    }

    #[test]
    fn every_pass_id_has_a_declaration_in_all_decls() {
        let ids = [
            PassId::Light,
            PassId::Gbuffer,
            PassId::DirectLight,
            PassId::Ssao,
            PassId::SsaoBlur,
            PassId::FluxSampling,
            PassId::IndirectGather,
            PassId::IndirectDenoise,
            PassId::IndirectInterpolate,
            PassId::IndirectFallback,
            PassId::IndirectGradient,
            PassId::IndirectTemporal,
            PassId::IndirectExact,
            PassId::Composite,
            PassId::Ui,
            PassId::CheckFinite,
            PassId::Readback,
        ];
        for id in ids {
            // Exhaustive: a new variant fails to compile until it is added above.
            match id {
                PassId::Light
                | PassId::Gbuffer
                | PassId::DirectLight
                | PassId::Ssao
                | PassId::SsaoBlur
                | PassId::FluxSampling
                | PassId::IndirectGather
                | PassId::IndirectDenoise
                | PassId::IndirectInterpolate
                | PassId::IndirectFallback
                | PassId::IndirectGradient
                | PassId::IndirectTemporal
                | PassId::IndirectExact
                | PassId::Composite
                | PassId::Ui
                | PassId::CheckFinite
                | PassId::Readback => {}
            }
            assert!(
                ALL_DECLS.iter().any(|d| d.id == id),
                "{id:?} has no declaration in ALL_DECLS"
            );
        }
        // The G-buffer's readers outside the deferred pass: SSAO, the gathers and the
        // check in compute, the composite in fragment shaders; sampled reads only.
        let l = render_pass_layout(&[&gbuffer::DECL, &direct_light::DECL]).unwrap();
        let s = ash::vk::PipelineStageFlags::FRAGMENT_SHADER
            | ash::vk::PipelineStageFlags::COMPUTE_SHADER;
        assert_eq!(l.external.readers_before, s);
        assert_eq!(
            l.external.readers_after,
            (s, ash::vk::AccessFlags::SHADER_READ)
        );
        // The composite's: the readback copy and the overlay, which loads the final image.
        let l = render_pass_layout(&[&composite::DECL]).unwrap();
        assert_eq!(
            l.external.readers_after,
            (
                ash::vk::PipelineStageFlags::TRANSFER
                    | ash::vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                ash::vk::AccessFlags::TRANSFER_READ | ash::vk::AccessFlags::COLOR_ATTACHMENT_READ
            )
        );
    }
}
