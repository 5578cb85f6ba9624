//! GPU timestamps: a named begin/end pair around every pass.
//!
//! A pass's time is measured from the previous pass's end timestamp to its own (see
//! `results`), so the per-pass times add up to the frame.
//!
//! `timestampValidBits` is checked (0 → no timing; < 64 → the difference is masked) and
//! ticks are converted with `timestampPeriod` (ns per tick).

use super::{Check, Cmd, Context, Owned, VkError, VkResult};
use ash::vk;

#[derive(Clone, Debug, serde::Serialize)]
pub struct PassTiming {
    /// The pass's declared name (static: long runs store every frame's timings).
    pub name: &'static str,
    pub ms: f64,
    /// Serialized timing only (`--serialize-passes`): the CPU wall time of the submit +
    /// wait that ran this pass on its own, on the last pass of each submission (the
    /// G-buffer and direct-light subpasses share one render pass, so one submission: its
    /// time is on `direct_light`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_ms: Option<f64>,
}

pub struct GpuTimer {
    pool: Owned<vk::QueryPool>,
    capacity: u32,
    names: Vec<&'static str>,
    open: Option<&'static str>,
    period_ns: f64,
    mask: u64,
    /// Serialized timing: (number of passes timed when the submission ended, its CPU ms).
    segments: Vec<(usize, f64)>,
}

impl GpuTimer {
    /// A timer for up to `max_passes` passes per frame.
    pub fn new(ctx: &Context, max_passes: u32) -> VkResult<GpuTimer> {
        let bits = ctx.info.timestamp_valid_bits;
        if bits == 0 {
            return Err(VkError::Unsupported(
                "the queue reports timestampValidBits = 0: GPU timestamps are unavailable".into(),
            ));
        }
        let period = ctx.limits.timestamp_period as f64;
        if !(period.is_finite() && period > 0.0) {
            return Err(VkError::Unsupported(format!(
                "timestampPeriod = {period} is not a positive number"
            )));
        }
        let capacity = max_passes * 2;
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        // SAFETY: valid device and create info.
        let pool = ctx.own(
            unsafe { ctx.device.create_query_pool(&info, None) }.check("vkCreateQueryPool")?,
        )?;
        Ok(GpuTimer {
            pool,
            capacity,
            names: Vec::new(),
            open: None,
            period_ns: period,
            segments: Vec::new(),
            mask: if bits >= 64 {
                u64::MAX
            } else {
                (1u64 << bits) - 1
            },
        })
    }

    /// Start a frame: resets the queries (record outside any render pass).
    pub fn reset(&mut self, cmd: &Cmd) {
        self.names.clear();
        self.segments.clear();
        self.open = None;
        cmd.reset_queries(self.pool.raw(), self.capacity);
    }

    pub fn begin(&mut self, cmd: &Cmd, name: &'static str) {
        debug_assert!(
            self.open.is_none(),
            "pass {name} begun inside {:?}",
            self.open
        );
        let i = self.names.len() as u32;
        if 2 * i + 1 >= self.capacity {
            log::warn!("GPU timer full; pass {name} not timed");
            return;
        }
        cmd.write_timestamp(self.pool.raw(), 2 * i);
        self.open = Some(name);
    }

    pub fn end(&mut self, cmd: &Cmd) {
        if let Some(name) = self.open.take() {
            let i = self.names.len() as u32;
            cmd.write_timestamp(self.pool.raw(), 2 * i + 1);
            self.names.push(name);
        }
    }

    /// Serialized timing: the passes ended since the last call ran in one submission that
    /// took `cpu_ms` (CPU wall time of its submit + wait).
    pub fn end_segment(&mut self, cpu_ms: f64) {
        let n = self.names.len();
        if self.segments.last().is_none_or(|&(m, _)| m < n) {
            self.segments.push((n, cpu_ms));
        }
    }

    /// Read the results of the last submitted frame (after it completed).
    pub fn results(&self, ctx: &Context) -> VkResult<Vec<PassTiming>> {
        let n = self.names.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let mut data = vec![0u64; 2 * n];
        // SAFETY: the queries 0..2n were written by a completed submission.
        unsafe {
            ctx.device.get_query_pool_results(
                self.pool.raw(),
                0,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .check("vkGetQueryPoolResults")?;
        Ok(self
            .names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                // A pass runs from the end of the previous pass to its own end. Passes are
                // recorded back to back, so on a GPU this equals end − begin plus the barrier
                // between them; on lavapipe it is the only correct reading: llvmpipe takes a
                // timestamp when its rasterizer flushes, while compute dispatches execute
                // when they are recorded into the queue thread, so a compute pass's work
                // lands between the previous pass's end and its own begin timestamp.
                let start = if i == 0 { data[0] } else { data[2 * i - 1] };
                let ticks = data[2 * i + 1].wrapping_sub(start) & self.mask;
                PassTiming {
                    name,
                    ms: ticks as f64 * self.period_ns * 1e-6,
                    cpu_ms: self
                        .segments
                        .iter()
                        .find(|&&(m, _)| m == i + 1)
                        .map(|&(_, ms)| ms),
                }
            })
            .collect())
    }
}
