//! The frame plan (after kajiya's render graph, much smaller): every pass declares its
//! name, its kind of work and the resources it reads and writes (`PassDecl`, with typed
//! `Res` names). From the scene, the settings and what the previous frames left behind,
//! the plan decides for each pass whether it is
//! - **run**: recorded between its timestamps;
//! - **skipped**, with the reason: nobody consumes its outputs (AO off, indirect off, a
//!   view that shows another buffer), or its work is empty (the light's frusta contain no
//!   geometry);
//! - **cached**: its outputs from an earlier frame are still valid (the shadow map and
//!   RSM when only the camera moved).
//!
//! `SyncState` then derives the barriers between the passes that run from the same
//! declarations: before a pass, every resource it reads that an earlier pass wrote gets
//! a read-after-write dependency, and every resource it writes that was read or written
//! before gets a write-after-read / write-after-write dependency. The state persists
//! across frames, so last frame's readers are waited for too, and a cached resource needs
//! no barrier at all. Barriers are global memory barriers (no layout changes): compute
//! targets live in GENERAL, and render-pass attachments change layout in their render
//! pass, whose subpass dependencies are derived from its subpasses
//! (`gpu::RenderPassDesc::dependencies`). Inside a pass, `gpu::Chain` derives the
//! barriers between its commands.

use ash::vk;
use std::collections::HashMap;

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
            Res::FinalHdr => "final_hdr",
            Res::FinalLdr => "final_ldr",
            Res::Readback => "readback",
            Res::CheckCounts => "check_counts",
        }
    }
}

/// A pass as the frame sees it: a name, the kind of work it records (which decides the
/// pipeline stages of its accesses) and the named resources it reads and writes. The
/// frame plan prunes passes and places barriers from these declarations; each pass's
/// descriptor sets are checked against them (`passes::PassSet`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassDecl {
    /// Which recorder records it (the renderer dispatches on this, never on the name).
    pub id: PassId,
    /// Its name in timings, plans and logs (the light pass is `rsm`, or `shadow_map` when
    /// it renders depth only).
    pub name: &'static str,
    pub stage: Stage,
    pub reads: &'static [Res],
    pub writes: &'static [Res],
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
    IndirectTemporal,
    /// The exact model, recorded on its own (`Renderer::exact_indirect`), never in a frame.
    IndirectExact,
    Composite,
    CheckFinite,
    Readback,
}

/// The kind of work a pass records, which fixes the pipeline stages and accesses of its
/// reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Stage {
    /// A render pass: sampled reads in fragment shaders, attachment writes.
    Graphics,
    /// Compute dispatches, with the buffer fills/copies and indirect-argument reads that
    /// go with them.
    Compute,
    /// Copies (the readback of the final images).
    Transfer,
}

impl Stage {
    fn read(self) -> (vk::PipelineStageFlags, vk::AccessFlags) {
        match self {
            Stage::Graphics => (
                vk::PipelineStageFlags::FRAGMENT_SHADER,
                vk::AccessFlags::SHADER_READ | vk::AccessFlags::INPUT_ATTACHMENT_READ,
            ),
            Stage::Compute => (
                vk::PipelineStageFlags::COMPUTE_SHADER
                    | vk::PipelineStageFlags::TRANSFER
                    | vk::PipelineStageFlags::DRAW_INDIRECT,
                vk::AccessFlags::SHADER_READ
                    | vk::AccessFlags::TRANSFER_READ
                    | vk::AccessFlags::INDIRECT_COMMAND_READ,
            ),
            Stage::Transfer => (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_READ,
            ),
        }
    }

    fn write(self) -> (vk::PipelineStageFlags, vk::AccessFlags) {
        match self {
            Stage::Graphics => (
                vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
                    | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS
                    | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            Stage::Compute => (
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE,
            ),
            Stage::Transfer => (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
        }
    }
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
        let live = p.decl.writes.iter().any(|w| want.contains(w));
        if !live {
            if p.status == PassStatus::Run {
                p.status = PassStatus::Skipped(reason);
            }
            continue;
        }
        if p.status == PassStatus::Run {
            want.extend(p.decl.reads.iter().copied());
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

#[derive(Clone, Copy, Debug, Default)]
struct Resource {
    /// The stages and accesses of the last write (empty: never written by a frame).
    write: Option<Stage>,
    /// Stages the last write has been made visible to.
    visible: vk::PipelineStageFlags,
    /// Stages that read the resource since its last write.
    readers: vk::PipelineStageFlags,
}

/// Access history of the named resources, carried from pass to pass and frame to frame.
#[derive(Default)]
pub struct SyncState {
    resources: HashMap<Res, Resource>,
}

impl SyncState {
    /// The barrier a pass needs before it runs (None when nothing it touches is
    /// pending), and the state after it ran.
    pub fn before(&mut self, decl: &PassDecl) -> Option<Barrier> {
        let mut b = Barrier::default();
        let (read_stage, read_access) = decl.stage.read();
        let (write_stage, write_access) = decl.stage.write();
        for r in decl.reads {
            let res = self.resources.entry(*r).or_default();
            if let Some(w) = res.write {
                if !res.visible.contains(read_stage) {
                    let (ws, wa) = w.write();
                    b.src_stage |= ws;
                    b.src_access |= wa;
                    b.dst_stage |= read_stage;
                    b.dst_access |= read_access;
                    res.visible |= read_stage;
                }
            }
        }
        for w in decl.writes {
            let res = self.resources.entry(*w).or_default();
            if !res.readers.is_empty() {
                // Write after read: an execution dependency is enough.
                b.src_stage |= res.readers;
                b.dst_stage |= write_stage;
            }
            if let Some(prev) = res.write {
                // Write after write.
                let (ws, wa) = prev.write();
                b.src_stage |= ws;
                b.src_access |= wa;
                b.dst_stage |= write_stage;
                b.dst_access |= write_access;
            }
        }
        for r in decl.reads {
            if let Some(res) = self.resources.get_mut(r) {
                res.readers |= read_stage;
            }
        }
        for w in decl.writes {
            // A pass that reads and writes a resource (the fallback completing `indirect`)
            // is ordered internally; after it, only its write is pending.
            self.resources.insert(
                *w,
                Resource {
                    write: Some(decl.stage),
                    visible: vk::PipelineStageFlags::empty(),
                    readers: vk::PipelineStageFlags::empty(),
                },
            );
        }
        (!b.dst_stage.is_empty()).then_some(b)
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

    const A: PassDecl = PassDecl {
        name: "a",
        id: PassId::Gbuffer,
        stage: Stage::Graphics,
        reads: &[Res::Geometry],
        writes: &[Res::Position],
    };
    const B: PassDecl = PassDecl {
        name: "b",
        id: PassId::Ssao,
        stage: Stage::Compute,
        reads: &[Res::Position],
        writes: &[Res::Ao],
    };
    const C: PassDecl = PassDecl {
        name: "c",
        id: PassId::Composite,
        stage: Stage::Graphics,
        reads: &[Res::Ao],
        writes: &[Res::FinalHdr],
    };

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
