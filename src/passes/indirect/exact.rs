//! The exact model (`bounce reference indirect`, the bench's reference): Eq. 2 over every
//! RSM texel at every pixel (`indirect_exact.comp`), in bands of rows below llvmpipe's loop
//! limit, tile by tile.

use super::{Indirect, Visibility};
use crate::frame::{Barrier, PassDecl};
use crate::gpu::VkResult;
use crate::gpu::{Access, Chain, ChainState, Context, Image};
use ash::vk;

/// The exact model (`exact`, `bounce reference indirect`): Eq. 2 over every RSM texel at
/// every pixel, into `indirect`, with its guard counter among the fallback's counters;
/// both copied out at the end.
pub const EXACT_DECL: PassDecl = gather_decl!(
    "indirect_exact", IndirectExact;
    ComputeReadWrite: Indirect, FallbackCounters;
    TransferWrite: FallbackCounters;
    TransferRead: Indirect, FallbackCounters
);

/// Most RSM texels one exact-model invocation sums per dispatch.
const EXACT_LOOP_BUDGET: u32 = 32768;

impl Indirect {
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
