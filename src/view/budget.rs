//! `view --target-ms T`: settings for a frame budget, measured on this device and kept
//! while the frame time drifts.
//!
//! The knob is `rsm-samples`, the RSM samples gathered per pixel. On the bench's Pareto
//! front (docs/bench.json: `rsm-samples=25 … 800` on every scene) it is the setting whose
//! error falls steadily while its cost rises smoothly (bunny at 256²: 57 → 183 ms, indirect
//! rel RMSE 32 → 11 %), so the lowest error within T is the most samples that fit in T.
//!
//! The controller measures, it does not predict from a table: the median GPU frame time of
//! `WINDOW` frames (after `SKIP` frames following a change: lavapipe compiles at the first
//! dispatch), split into the `indirect_*` passes (which scale with the samples) and the
//! rest, gives the samples that would fill T; it steps there (at most ×4 or ÷4 at a time)
//! and measures again. It is *settled* once a window lands within `HOLD` of T; a settled
//! budget adapts again when a window drifts more than `DRIFT` away (a resize, a heavier
//! view, another setting changed, the machine's load).

use crate::gpu::PassTiming;

/// Frames measured per step.
pub const WINDOW: usize = 8;
/// Frames skipped after a change before measuring.
pub const SKIP: u32 = 2;
/// Settled: a window within this fraction of the target.
pub const HOLD: f64 = 0.05;
/// A settled budget adapts again past this fraction.
pub const DRIFT: f64 = 0.10;

pub struct Budget {
    pub target_ms: f64,
    /// The knob's range (the setting's own).
    min: u32,
    max: u32,
    total: Vec<f64>,
    indirect: Vec<f64>,
    skip: u32,
    frames: u64,
    /// Frame count at which the budget last settled (`None` while adapting).
    settled_at: Option<u64>,
    /// Frame count of the last change.
    changed_at: u64,
    /// The last window's median frame time, ms.
    pub last_ms: Option<f64>,
    /// The knob is at an end the budget is beyond (said once).
    stuck: bool,
}

impl Budget {
    pub fn new(target_ms: f64, (min, max): (u32, u32)) -> Budget {
        Budget {
            target_ms,
            min,
            max,
            total: Vec::new(),
            indirect: Vec::new(),
            skip: SKIP,
            frames: 0,
            settled_at: None,
            changed_at: 0,
            last_ms: None,
            stuck: false,
        }
    }

    /// The renderer was rebuilt (by this or anything else): measure afresh.
    pub fn restart(&mut self) {
        self.total.clear();
        self.indirect.clear();
        self.skip = SKIP;
    }

    pub fn settled(&self) -> bool {
        self.settled_at.is_some()
    }

    /// A completed frame's pass times, with the samples it was rendered with: the samples
    /// to switch to, when a window says so.
    pub fn add_frame(&mut self, passes: &[PassTiming], samples: u32) -> Option<u32> {
        self.frames += 1;
        if self.skip > 0 {
            self.skip -= 1;
            return None;
        }
        self.total.push(passes.iter().map(|p| p.ms).sum());
        self.indirect.push(
            passes
                .iter()
                .filter(|p| p.name.starts_with("indirect_"))
                .map(|p| p.ms)
                .sum(),
        );
        if self.total.len() < WINDOW {
            return None;
        }
        let t = crate::output::median(&std::mem::take(&mut self.total));
        let ind = crate::output::median(&std::mem::take(&mut self.indirect));
        self.last_ms = Some(t);
        let off = t / self.target_ms - 1.0;
        let tolerance = if self.settled() { DRIFT } else { HOLD };
        if off.abs() <= tolerance {
            if self.settled_at.is_none() {
                self.settled_at = Some(self.frames);
                crate::outln!(
                    "target-ms: settled at rsm-samples {samples}: median {t:.2} ms, {:+.1} % of \
                     {:.1} ms, {} frames after the last change",
                    100.0 * off,
                    self.target_ms,
                    self.frames - self.changed_at
                );
            }
            return None;
        }
        let next = self.samples_for(t, ind, samples);
        self.settled_at = None;
        if next == samples {
            // At the knob's end, or no indirect pass to turn: the budget cannot be met;
            // hold here, and say so once.
            if !self.stuck {
                self.stuck = true;
                let why = if ind <= 0.0 {
                    "no indirect pass runs, so rsm-samples cannot change it".to_string()
                } else if next == self.min {
                    format!("rsm-samples {samples} is the least of its range")
                } else {
                    format!("rsm-samples {samples} is the most of its range")
                };
                crate::outln!(
                    "target-ms: the frame takes {t:.2} ms of {:.1} and {why}",
                    self.target_ms
                );
            }
            return None;
        }
        self.stuck = false;
        crate::outln!(
            "target-ms: median {t:.2} ms (indirect {ind:.2} ms) for {:.1}: rsm-samples \
             {samples} -> {next}",
            self.target_ms
        );
        self.changed_at = self.frames;
        self.restart();
        Some(next)
    }

    /// The samples that fill the target, from a window's frame time `t` and its indirect
    /// share `ind` at `samples` (the indirect share taken as proportional to them), at
    /// most a factor 4 away and within the setting's range.
    fn samples_for(&self, t: f64, ind: f64, samples: u32) -> u32 {
        if ind <= 0.0 {
            // No indirect pass ran (indirect light off): the knob moves nothing.
            return samples;
        }
        let per = (ind / samples.max(1) as f64).max(1e-6);
        let fixed = (t - ind).max(0.0);
        let want = ((self.target_ms - fixed) / per).max(0.0);
        let s = samples as f64;
        let want = want.clamp(s / 4.0, s * 4.0).round() as u32;
        want.clamp(self.min, self.max)
    }

    /// The panel's line.
    pub fn describe(&self, samples: u32) -> String {
        let measured = match self.last_ms {
            Some(t) => format!("median {t:.2} ms"),
            None => "measuring".into(),
        };
        let state = if self.settled() {
            "settled"
        } else {
            "adapting"
        };
        format!(
            "frame budget {:.1} ms: rsm-samples {samples}, {measured} ({state})",
            self.target_ms
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame of `fixed` ms plus `per` ms per sample in the indirect passes.
    fn frame(fixed: f64, per: f64, samples: u32) -> Vec<PassTiming> {
        vec![
            PassTiming {
                name: "gbuffer",
                ms: fixed,
                cpu_ms: None,
            },
            PassTiming {
                name: "indirect_gather",
                ms: per * samples as f64,
                cpu_ms: None,
            },
        ]
    }

    /// Run the controller on frames of `fixed` + `per` × samples ms for `frames` frames.
    fn run(b: &mut Budget, mut samples: u32, (fixed, per): (f64, f64), frames: u32) -> u32 {
        for _ in 0..frames {
            if let Some(n) = b.add_frame(&frame(fixed, per, samples), samples) {
                samples = n;
            }
        }
        samples
    }

    #[test]
    fn it_lands_within_the_hold_and_adapts_after_a_drift() {
        let mut b = Budget::new(40.0, (1, 4096));
        // 10 ms fixed + 0.2 ms per sample: 50 ms at 200, 40 ms at 150.
        let samples = run(&mut b, 200, (10.0, 0.2), 200);
        assert!(b.settled(), "not settled at {samples}");
        let t = 10.0 + 0.2 * samples as f64;
        assert!((t / 40.0 - 1.0).abs() <= HOLD, "{t} ms at {samples}");
        // The fixed part doubles (a bigger window): the budget drifts 25 % off, adapts.
        let samples = run(&mut b, samples, (20.0, 0.2), 200);
        let t = 20.0 + 0.2 * samples as f64;
        assert!(
            b.settled() && (t / 40.0 - 1.0).abs() <= HOLD,
            "{t} ms at {samples}"
        );
        // An unreachable budget holds the least samples.
        let mut b = Budget::new(5.0, (8, 4096));
        assert_eq!(run(&mut b, 200, (10.0, 0.2), 200), 8);
        // Without indirect passes (indirect light off) the knob moves nothing: it stays.
        let mut b = Budget::new(5.0, (8, 4096));
        assert_eq!(run(&mut b, 200, (30.0, 0.0), 200), 200);
    }
}
