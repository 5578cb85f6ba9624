//! The gather (thesis §3.3, Eq. 1-3): one pattern of `samples` RSM texels per low-res
//! sample (`indirect_gather.comp`, the Eq. 3 pattern built here), or at every pixel without
//! the interpolation. The pattern buffer also holds the fallback's own pattern where
//! `--fallback-samples` differs.

use super::{Indirect, IndirectSettings, Weights};
use crate::frame::PassDecl;
use crate::gpu::Cmd;
use ash::vk;

pub const GATHER_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: IndirectLowres
);

/// The gather when `--denoise` follows it: into the raw low-res image.
pub const GATHER_RAW_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: IndirectLowresRaw
);

/// The gather with `--reservoir-history`: its reservoirs kept from frame to frame
/// (shaders/indirect_reservoirs.glsl), found through the history's geometry.
pub const GATHER_RESERVOIRS_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: IndirectLowres;
    ComputeRead: TemporalHistory;
    ComputeReadWrite: GatherReservoirs
);

/// The same when `--denoise` follows it.
pub const GATHER_RAW_RESERVOIRS_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: IndirectLowresRaw;
    ComputeRead: TemporalHistory;
    ComputeReadWrite: GatherReservoirs
);

/// The low-res gather's declaration for these settings.
pub fn lowres_gather_decl(s: &IndirectSettings) -> PassDecl {
    match (s.denoise, s.temporal_reservoirs()) {
        (false, false) => GATHER_DECL,
        (true, false) => GATHER_RAW_DECL,
        (false, true) => GATHER_RESERVOIRS_DECL,
        (true, true) => GATHER_RAW_RESERVOIRS_DECL,
    }
}

/// Bytes of the kept reservoirs (`Res::GatherReservoirs`): per low-res sample one record
/// of 8 bytes per reservoir (`--visibility-samples`), two frames'
/// (shaders/indirect_reservoirs.glsl); 16 without the reuse (a buffer no pass reads).
pub fn reservoir_bytes(s: &crate::settings::Settings) -> u64 {
    if !s.indirect.temporal_reservoirs() {
        return 16;
    }
    let scale = s.indirect.lowres_scale();
    let cells = s.width.div_ceil(scale) as u64 * s.height.div_ceil(scale) as u64;
    2 * cells * s.indirect.visibility_samples as u64 * 8
}

/// The gather at full resolution (`--no-interpolation`).
pub const FULL_GATHER_DECL: PassDecl = gather_decl!(
    "indirect_gather", IndirectGather;
    ComputeWrite: Indirect
);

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

impl Indirect {
    /// `--no-interpolation`: the gather at every pixel, into `indirect`.
    pub fn record_full_gather(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        let ext = self.full;
        self.bind(cmd, frame_set, 1, self.gather);
        cmd.dispatch(ext.width.div_ceil(8), ext.height.div_ceil(8), 1);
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
}
