//! Geometry-aware interpolation to full resolution (thesis §3.4, Fig. 3.10;
//! `indirect_interpolate.comp`): each pixel from its four low-res samples where they lie
//! on its surface, the rest appended to the fallback's list.

use super::{Fallback, Indirect};
use crate::frame::PassDecl;
use crate::gpu::{Access, Chain, Cmd};
use crate::shared;
use ash::vk;

/// The counters (and the hierarchy's block tables) are cleared, then appended to by
/// atomics.
pub const INTERPOLATE_DECL: PassDecl = crate::decl!(
    "indirect_interpolate", IndirectInterpolate;
    ComputeRead: IndirectLowres, Position, Normal;
    ComputeWrite: Indirect, FallbackList;
    TransferWrite: FallbackCounters, FallbackHier;
    ComputeReadWrite: FallbackCounters, FallbackHier
);

/// The interpolation whose failed pixels take their temporal history
/// (`--fallback-history`, shaders/indirect_interpolate_history.comp; its set 2 is
/// `passes::temporal`'s).
pub const INTERPOLATE_HISTORY_DECL: PassDecl = crate::decl!(
    "indirect_interpolate", IndirectInterpolate;
    ComputeRead: IndirectLowres, Position, Normal, TemporalHistory;
    ComputeWrite: Indirect, FallbackList;
    TransferWrite: FallbackCounters, FallbackHier;
    ComputeReadWrite: FallbackCounters, FallbackHier
);

/// The same with the temporal gradient (which says where the history is stale).
pub const INTERPOLATE_HISTORY_GRADIENT_DECL: PassDecl = crate::decl!(
    "indirect_interpolate", IndirectInterpolate;
    ComputeRead: IndirectLowres, Position, Normal, TemporalHistory, TemporalGradient;
    ComputeWrite: Indirect, FallbackList;
    TransferWrite: FallbackCounters, FallbackHier;
    ComputeReadWrite: FallbackCounters, FallbackHier
);

/// The history fill's pipeline and its set 2 for this frame (`passes::temporal`).
pub struct HistoryFillBinding {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set: vk::DescriptorSet,
}

impl Indirect {
    /// Geometry-aware interpolation into `indirect`, appending the pixels it cannot serve
    /// to the fallback list (the counters start at zero).
    pub fn record_interpolate(
        &self,
        cmd: &Cmd,
        frame_set: vk::DescriptorSet,
        fill: Option<HistoryFillBinding>,
    ) {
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
        let layout = match fill {
            // --fallback-history: its pipeline, with the history's set as set 2.
            Some(f) => {
                cmd.bind_compute(f.pipeline);
                let sets = [frame_set, self.sets[1], f.set];
                cmd.bind_sets(vk::PipelineBindPoint::COMPUTE, f.layout, 0, &sets);
                f.layout
            }
            None => {
                self.bind(cmd, frame_set, 1, self.interpolate);
                self.layout
            }
        };
        cmd.push_constants(layout, bytemuck::bytes_of(&self.fallback_mode()));
        cmd.dispatch(ext.width.div_ceil(8), ext.height.div_ceil(8), 1);
    }
}
