//! The joint bilateral denoise of the low-res samples (beyond the thesis; `--denoise`,
//! `indirect_denoise.comp`), between the gather and the interpolation.

use super::Indirect;
use crate::frame::PassDecl;
use crate::gpu::Cmd;
use ash::vk;

/// Joint bilateral filter of the low-res samples (`--denoise`).
pub const DENOISE_DECL: PassDecl = crate::decl!(
    "indirect_denoise", IndirectDenoise;
    ComputeRead: IndirectLowresRaw, Position, Normal;
    ComputeWrite: IndirectLowres
);

impl Indirect {
    /// Whether the low-res samples are denoised before the interpolation.
    pub fn denoises(&self) -> bool {
        self.settings.denoise && self.settings.interpolation
    }

    /// The joint bilateral filter of the low-res samples: `lowres_raw` into `lowres`.
    pub fn record_denoise(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        self.bind(cmd, frame_set, 3, self.denoise);
        let le = self.low;
        cmd.dispatch(le.width.div_ceil(8), le.height.div_ceil(8), 1);
    }
}
