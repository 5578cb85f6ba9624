//! What a frame is made of, below the passes that record it (docs/architecture.md): the
//! render graph's declarations, plan statuses and derived barriers (this file), the
//! frame's targets as the passes look them up (`targets`), and the scene's GPU buffers
//! they draw with their culling (`gpu_scene`, `culling`).
//!
//! The frame plan (after kajiya's render graph, much smaller): every pass declares its
//! name and each resource it touches with the kind of access (`PassDecl::uses`: typed
//! `Res` names and `gpu::Access` kinds — sampled or storage in a compute or fragment
//! shader, colour, depth or input attachment, vertex input, indirect arguments,
//! transfer). From the scene, the settings and what the previous frames left behind,
//! the plan decides for each pass whether it is
//! - **run**: recorded between its timestamps;
//! - **skipped**, with the reason: nobody consumes its outputs (AO off, indirect off, a
//!   view that shows another buffer), or its work is empty (the light's frusta contain no
//!   geometry);
//! - **cached**: its outputs from an earlier frame are still valid (the shadow map and
//!   RSM when only the camera moved).
//!
//! `SyncState` then derives the barriers between the passes that run from the same
//! declarations, per resource and for the stages of its declared access: before a pass,
//! every resource it reads that an earlier pass wrote gets a read-after-write dependency,
//! and every resource it writes that was read or written before gets a write-after-read /
//! write-after-write dependency. The state persists
//! across frames, so last frame's readers are waited for too, and a cached resource needs
//! no barrier at all. Barriers are global memory barriers (no layout changes): compute
//! targets live in GENERAL, and render-pass attachments change layout in their render
//! pass, whose attachments, subpasses and external readers are generated from the
//! declarations (`passes::render_pass_layout`) and its subpass dependencies from those
//! (`gpu::RenderPassDesc::dependencies`). Inside a pass, `gpu::Chain` derives the
//! barriers between its commands.

pub mod culling;
pub mod gpu_scene;
pub mod targets;

pub use crate::gpu::Access;
use crate::gpu::{ChainState, Usage};
use ash::vk;

/// The frame's resources: what passes declare they read and write (`PassDecl`), by a
/// typed name, so that a declaration cannot name a resource that does not exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Res {
    /// The scene's vertex and index buffers.
    Geometry,
    /// The scene's albedo textures.
    Textures,
    /// G-buffer depth.
    Depth,
    /// G-buffer normal.
    Normal,
    /// G-buffer albedo.
    Albedo,
    /// G-buffer world position.
    Position,
    /// G-buffer light-space position.
    Lightpos,
    /// Direct radiance (the lighting subpass).
    Direct,
    /// The light's depth (shadow map, 1 or 6 layers).
    ShadowDepth,
    /// RSM world position.
    RsmPosition,
    /// RSM normal.
    RsmNormal,
    /// RSM flux.
    RsmFlux,
    /// SSAO before its blur.
    AoRaw,
    /// Blurred AO.
    Ao,
    /// Texels drawn in proportion to flux (`--flux-samples`).
    FluxVpls,
    /// Low-res indirect irradiance before the denoise.
    IndirectLowresRaw,
    /// Low-res indirect irradiance.
    IndirectLowres,
    /// Full-resolution indirect irradiance.
    Indirect,
    /// Pixels whose interpolation failed.
    FallbackList,
    /// The fallback's counters.
    FallbackCounters,
    /// The hierarchical fallback's levels.
    FallbackHier,
    /// The fallback's indirect-dispatch arguments.
    FallbackArgs,
    /// `--accumulate`'s history images.
    TemporalHistory,
    /// `--gradient-strata`: the kept samples per stratum and the light's change there.
    TemporalGradient,
    /// `--reservoir-history`: the low-res gather's kept reservoirs (this frame's and the
    /// last's).
    GatherReservoirs,
    /// Composite: linear HDR.
    FinalHdr,
    /// Composite: tone-mapped sRGB.
    FinalLdr,
    /// Host-visible copies of the final images.
    Readback,
    /// BOUNCE_CHECK_FINITE's counters.
    CheckCounts,
}

impl Res {
    /// The resource's name in logs and plans (snake case).
    pub fn name(self) -> &'static str {
        match self {
            Res::Geometry => "geometry",
            Res::Textures => "textures",
            Res::Depth => "depth",
            Res::Normal => "normal",
            Res::Albedo => "albedo",
            Res::Position => "position",
            Res::Lightpos => "lightpos",
            Res::Direct => "direct",
            Res::ShadowDepth => "shadow_depth",
            Res::RsmPosition => "rsm_position",
            Res::RsmNormal => "rsm_normal",
            Res::RsmFlux => "rsm_flux",
            Res::AoRaw => "ao_raw",
            Res::Ao => "ao",
            Res::FluxVpls => "flux_vpls",
            Res::IndirectLowresRaw => "indirect_lowres_raw",
            Res::IndirectLowres => "indirect_lowres",
            Res::Indirect => "indirect",
            Res::FallbackList => "fallback_list",
            Res::FallbackCounters => "fallback_counters",
            Res::FallbackHier => "fallback_hier",
            Res::FallbackArgs => "fallback_args",
            Res::TemporalHistory => "temporal_history",
            Res::TemporalGradient => "temporal_gradient",
            Res::GatherReservoirs => "gather_reservoirs",
            Res::FinalHdr => "final_hdr",
            Res::FinalLdr => "final_ldr",
            Res::Readback => "readback",
            Res::CheckCounts => "check_counts",
        }
    }
}

/// A pass's uses (`PassDecl::uses`), grouped by access kind:
/// `uses![ComputeRead: Position, Normal; ComputeWrite: Ao]` lists `(Res::Position,
/// Access::ComputeRead)`, `(Res::Normal, Access::ComputeRead)`, `(Res::Ao,
/// Access::ComputeWrite)`, in that order (a render pass's attachments follow it).
#[macro_export]
macro_rules! uses {
    ($($access:ident: $($res:ident),+);* $(;)?) => {
        &[$($(
            ($crate::frame::Res::$res, $crate::gpu::Access::$access)
        ),+),*]
    };
}

/// A pass declaration: its name, its `PassId` and its uses in `uses!`'s form:
/// `decl!("ssao", Ssao; ComputeRead: Depth, Normal; ComputeWrite: AoRaw)`.
#[macro_export]
macro_rules! decl {
    ($name:literal, $id:ident; $($uses:tt)*) => {
        $crate::frame::PassDecl::new(
            $name,
            $crate::frame::PassId::$id,
            $crate::uses![$($uses)*],
        )
    };
}

/// A pass as the frame sees it: a name, and every resource it touches with how it
/// touches it (`uses`: sampled or storage in a compute or fragment shader, colour, depth
/// or input attachment, vertex input, indirect arguments, transfer). The frame plan
/// prunes passes and places barriers from these declarations, the targets are allocated
/// for what they write (`renderer::targets`), the render passes take their attachments
/// and subpasses from them (`passes::render_pass_layout`), and each pass's descriptor
/// sets are checked against them (`passes::PassSet`: a binding must match a declared
/// use, of a kind that fits the binding).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassDecl {
    /// Which recorder records it (the renderer dispatches on this, never on the name).
    pub id: PassId,
    /// Its name in timings, plans and logs (the light pass is `rsm`, or `shadow_map` when
    /// it renders depth only).
    pub name: &'static str,
    /// The resources it touches and how. A resource touched several ways (cleared by a
    /// fill, updated by atomics, read as dispatch arguments, copied) is listed once per
    /// way; the barrier before the pass covers all of them, and the commands inside the
    /// pass are ordered by its `gpu::Chain`.
    pub uses: &'static [(Res, Access)],
}

impl PassDecl {
    pub const fn new(name: &'static str, id: PassId, uses: &'static [(Res, Access)]) -> Self {
        PassDecl { name, id, uses }
    }

    /// The resources it reads, each once, in declaration order (a depth test reads).
    pub fn reads(&self) -> Vec<Res> {
        self.filtered(Access::is_read)
    }

    /// The resources it writes, each once, in declaration order.
    pub fn writes(&self) -> Vec<Res> {
        self.filtered(Access::is_write)
    }

    pub fn writes_res(&self, r: Res) -> bool {
        self.uses.iter().any(|&(u, a)| u == r && a.is_write())
    }

    fn filtered(&self, keep: impl Fn(Access) -> bool) -> Vec<Res> {
        let mut v: Vec<Res> = Vec::new();
        for &(r, a) in self.uses {
            if keep(a) && !v.contains(&r) {
                v.push(r);
            }
        }
        v
    }

    /// The union of its accesses of each resource it touches, in declaration order.
    pub fn usages(&self) -> Vec<(Res, Usage)> {
        let mut v: Vec<(Res, Usage)> = Vec::new();
        for &(r, a) in self.uses {
            match v.iter_mut().find(|(u, _)| *u == r) {
                Some((_, u)) => *u = u.union(a.usage()),
                None => v.push((r, a.usage())),
            }
        }
        v
    }
}

/// The passes a frame can record (one recorder each; several declarations may share one,
/// such as the light pass's `rsm` and `shadow_map` or the gather's three forms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum PassId {
    Light,
    Gbuffer,
    DirectLight,
    Ssao,
    SsaoBlur,
    FluxSampling,
    IndirectGather,
    IndirectDenoise,
    IndirectInterpolate,
    IndirectFallback,
    IndirectGradient,
    IndirectTemporal,
    /// The exact model, recorded on its own (`Renderer::exact_indirect`), never in a frame.
    IndirectExact,
    Composite,
    /// The window's overlay over the final image (`renderer::Overlay`); only in `bounce
    /// view`, after the composite.
    Ui,
    CheckFinite,
    Readback,
}

/// What the plan decided for a pass this frame.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "status", content = "reason", rename_all = "lowercase")]
pub enum PassStatus {
    Run,
    Skipped(&'static str),
    /// Outputs reused from an earlier frame.
    Cached(&'static str),
}

impl PassStatus {
    pub fn label(&self) -> &'static str {
        match self {
            PassStatus::Run => "run",
            PassStatus::Skipped(_) => "skipped",
            PassStatus::Cached(_) => "cached",
        }
    }

    pub fn reason(&self) -> Option<&'static str> {
        match self {
            PassStatus::Run => None,
            PassStatus::Skipped(r) | PassStatus::Cached(r) => Some(r),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannedPass {
    pub decl: PassDecl,
    pub status: PassStatus,
}

/// Mark every pass whose outputs nobody consumes as skipped: walking backwards from the
/// resources the frame's output reads (`wanted`), a pass is live when it writes one of the
/// wanted resources, and then what it reads is wanted too. Passes already skipped or
/// cached keep their status (a cached pass's reads are not wanted this frame).
pub fn prune(passes: &mut [PlannedPass], wanted: &[Res], reason: &'static str) {
    let mut want: Vec<Res> = wanted.to_vec();
    for p in passes.iter_mut().rev() {
        let live = p.decl.writes().iter().any(|w| want.contains(w));
        if !live {
            if p.status == PassStatus::Run {
                p.status = PassStatus::Skipped(reason);
            }
            continue;
        }
        if p.status == PassStatus::Run {
            want.extend(p.decl.reads());
        }
    }
}

/// One global memory barrier.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Barrier {
    pub src_stage: vk::PipelineStageFlags,
    pub src_access: vk::AccessFlags,
    pub dst_stage: vk::PipelineStageFlags,
    pub dst_access: vk::AccessFlags,
}

impl Barrier {
    pub fn record(&self, cmd: &crate::gpu::Cmd) {
        cmd.memory_barrier(
            self.src_stage,
            self.src_access,
            self.dst_stage,
            self.dst_access,
        );
    }
}

/// Access history of the named resources, carried from pass to pass and frame to frame:
/// the bookkeeping of `gpu::Chain` (read after write, write after write, write after
/// read), keyed by `Res`, over each pass's declared uses. The state persists across
/// frames, so last frame's readers are waited for too, and a cached pass's resources need
/// no barrier at all. Layouts are not tracked here: compute targets stay in GENERAL, and
/// render passes change their attachments' layouts themselves.
#[derive(Default)]
pub struct SyncState {
    state: ChainState,
}

impl SyncState {
    /// The barrier a pass needs before it runs (None when nothing it touches is
    /// pending), and the state after it ran. A pass that reads and writes a resource (the
    /// fallback completing `indirect`) is ordered internally; after it, only its write is
    /// pending.
    pub fn before(&mut self, decl: &PassDecl) -> Option<Barrier> {
        let uses: Vec<(u64, Usage, Option<vk::ImageLayout>)> = decl
            .usages()
            .into_iter()
            .map(|(r, u)| (r as u64, u, None))
            .collect();
        let (d, _) = self.state.touch_usage(&uses);
        d.map(|(src_stage, src_access, dst_stage, dst_access)| Barrier {
            src_stage,
            src_access,
            dst_stage,
            dst_access,
        })
    }

    /// Barriers for passes recorded together (a render pass's subpasses): one barrier
    /// before the render pass covering all of them.
    pub fn before_all(&mut self, decls: &[&PassDecl]) -> Option<Barrier> {
        let mut out: Option<Barrier> = None;
        for d in decls {
            if let Some(b) = self.before(d) {
                let o = out.get_or_insert_with(Barrier::default);
                o.src_stage |= b.src_stage;
                o.src_access |= b.src_access;
                o.dst_stage |= b.dst_stage;
                o.dst_access |= b.dst_access;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A declaration for the barrier tests (which recorder is beside the point).
    const fn decl(name: &'static str, uses: &'static [(Res, Access)]) -> PassDecl {
        PassDecl {
            name,
            id: PassId::Composite,
            uses,
        }
    }

    const A: PassDecl = decl("a", uses![VertexInput: Geometry; ColorAttachment: Position]);
    const B: PassDecl = decl("b", uses![ComputeRead: Position; ComputeWrite: Ao]);
    const C: PassDecl = decl("c", uses![FragmentRead: Ao; ColorAttachment: FinalHdr]);

    #[test]
    fn read_after_write_gets_a_barrier_from_the_writer_to_the_reader() {
        let mut s = SyncState::default();
        assert_eq!(s.before(&A), None, "nothing written yet");
        let b = s.before(&B).expect("position was written by a");
        assert!(b
            .src_stage
            .contains(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT));
        assert!(b.dst_stage.contains(vk::PipelineStageFlags::COMPUTE_SHADER));
        assert!(b
            .src_access
            .contains(vk::AccessFlags::COLOR_ATTACHMENT_WRITE));
        assert!(b.dst_access.contains(vk::AccessFlags::SHADER_READ));
    }

    #[test]
    fn next_frame_waits_for_last_frames_readers_and_cached_outputs_need_nothing() {
        let mut s = SyncState::default();
        for d in [&A, &B, &C] {
            s.before(d);
        }
        // Frame 2 with `a` cached: b reads `position` again, which is already visible to
        // compute reads; but b overwrites `ao`, which c read last frame (write after read).
        let b = s.before(&B).expect("write after read on ao");
        assert!(b
            .src_stage
            .contains(vk::PipelineStageFlags::FRAGMENT_SHADER));
        assert!(b.dst_stage.contains(vk::PipelineStageFlags::COMPUTE_SHADER));
        assert!(
            !b.src_stage
                .contains(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT),
            "position is not written again, so no dependency on a: {b:?}"
        );
    }

    /// Each resource's barrier is for the stages its pass declares for it: a compute pass
    /// that samples waits in the compute stage only (not in transfer or indirect); a
    /// resource cleared by a fill and updated by atomics is waited for in both stages by
    /// the pass that reads it as dispatch arguments, and that reader is waited for by the
    /// next frame's fill.
    #[test]
    fn barriers_follow_each_resources_declared_access() {
        use vk::AccessFlags as Af;
        use vk::PipelineStageFlags as S;
        let mut s = SyncState::default();
        s.before(&A);
        let b = s.before(&B).expect("position was written by a");
        assert_eq!(
            b,
            Barrier {
                src_stage: S::COLOR_ATTACHMENT_OUTPUT,
                src_access: Af::COLOR_ATTACHMENT_WRITE,
                dst_stage: S::COMPUTE_SHADER,
                dst_access: Af::SHADER_READ,
            }
        );
        const FILL: PassDecl = decl(
            "fill",
            uses![TransferWrite: FallbackCounters; ComputeReadWrite: FallbackCounters],
        );
        const ARGS: PassDecl = decl(
            "args",
            uses![IndirectArgs: FallbackCounters; ComputeWrite: Indirect],
        );
        assert_eq!(s.before(&FILL), None, "the counters' first use");
        let b = s.before(&ARGS).expect("the fill's and the atomics' writes");
        assert_eq!(
            b,
            Barrier {
                src_stage: S::TRANSFER | S::COMPUTE_SHADER,
                src_access: Af::TRANSFER_WRITE | Af::SHADER_WRITE,
                dst_stage: S::DRAW_INDIRECT,
                dst_access: Af::INDIRECT_COMMAND_READ,
            }
        );
        // Next frame: the fill overwrites what the dispatch read (write after read, an
        // execution dependency) and what the atomics wrote (write after write).
        let b = s.before(&FILL).expect("write after read and after write");
        assert!(b.src_stage.contains(S::DRAW_INDIRECT), "{b:?}");
        assert_eq!(b.dst_stage, S::TRANSFER | S::COMPUTE_SHADER);
        assert!(!b.src_stage.contains(S::FRAGMENT_SHADER), "{b:?}");
    }

    /// Every declaration the frame can record reads and writes through kinds that fit it:
    /// a render pass's passes touch no resource in a compute stage, a compute pass none
    /// as an attachment or vertex input.
    #[test]
    fn every_declaration_keeps_to_one_kind_of_work() {
        let graphics = [
            Access::VertexInput,
            Access::FragmentRead,
            Access::InputAttachment,
            Access::ColorAttachment,
            Access::ColorAttachmentLoad,
            Access::DepthAttachment,
        ];
        for d in crate::passes::ALL_DECLS {
            let in_render_pass = d.uses.iter().any(|(_, a)| {
                matches!(
                    a,
                    Access::ColorAttachment | Access::ColorAttachmentLoad | Access::DepthAttachment
                )
            });
            for &(r, a) in d.uses {
                assert_eq!(
                    graphics.contains(&a),
                    in_render_pass,
                    "{}: `{}` as {a:?}",
                    d.name,
                    r.name()
                );
            }
        }
    }

    #[test]
    fn pruning_skips_passes_whose_outputs_nobody_reads() {
        let mut v: Vec<PlannedPass> = [A, B, C]
            .into_iter()
            .map(|decl| PlannedPass {
                decl,
                status: PassStatus::Run,
            })
            .collect();
        prune(&mut v, &[Res::Position], "unused");
        assert_eq!(v[0].status, PassStatus::Run);
        assert_eq!(v[1].status, PassStatus::Skipped("unused"));
        assert_eq!(v[2].status, PassStatus::Skipped("unused"));
    }
}
