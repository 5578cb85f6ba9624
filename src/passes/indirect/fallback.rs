//! The fallback (thesis §3.4): the pixels the interpolation could not serve, gathered by
//! an indirect dispatch whose group count the GPU computes (`indirect_args.comp`,
//! `indirect_fallback.comp`), or hierarchically (beyond the thesis; 2×2 blocks, then each
//! pixel averaged over its neighbours: `indirect_block_gather.comp`,
//! `indirect_resolve.comp`, `indirect_hier.glsl`).

use super::{Fallback, Indirect};
use crate::frame::PassDecl;
use crate::gpu::VkResult;
use crate::gpu::{Access, Buffer, Chain, Cmd, Tracked};
use crate::shared;
use ash::vk;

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

/// The hierarchical fallback's buffer for `w × h` pixels, in uints: the header, then
/// per level (HIER_BLOCK0² and HIER_BLOCK1² pixel blocks: 2×2 and 1×1) a table of 4 uints
/// per block and a block list, then two pixel lists (indirect_hier.glsl). Returns (total,
/// cleared prefix): 26 B per pixel, 20 of them cleared every frame (5 MiB at 512², 40 MiB
/// at 1920×1080).
pub(super) fn hier_layout(w: u32, h: u32) -> (u64, u64) {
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

impl Indirect {
    pub(super) fn fallback_mode(&self) -> u32 {
        match self.settings.fallback {
            Fallback::Gather => shared::FALLBACK_MODE_GATHER,
            Fallback::Hierarchical => shared::FALLBACK_MODE_HIER,
        }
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
}
