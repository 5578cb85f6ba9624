//! `view --target-ms T`: settings for a frame budget, measured on this device and kept
//! while the frame time drifts.
//!
//! The knob is `rsm-samples`, the RSM samples gathered per pixel. On the bench's Pareto
//! front (docs/bench.json: `rsm-samples=25 … 800` on every scene) it is the setting whose
//! error falls steadily while its cost rises smoothly (bunny at 256²: 57 → 183 ms, indirect
//! rel RMSE 32 → 11 %), so the lowest error within T is the most samples that fit in T.
//!
//! The controller measures, it does not predict from a table. A *window* is at least
//! `WINDOW` frames (after `SKIP` frames following a change: lavapipe compiles at the first
//! dispatch), and grows up to `MAX_WINDOW` while its median is too uncertain to tell
//! `HOLD` apart: on lavapipe at 1280×720 single frames spread ±20–30 % around the median.
//! The window's median GPU frame time is one point of the cost line `t = a + b·samples`.
//! With one point, `b` comes from the `indirect_*` passes taken as proportional to the
//! samples; with two or more (the steps since the last outside change), `b` is their
//! least-squares slope, which also counts the indirect work that does not scale (the
//! interpolation, the fallback) in `a`. The controller steps to the samples that put the
//! line on T (at most ×4 or ÷4 at a time) and measures again. It is *settled* once a
//! window lands within `HOLD` of T, or within `DRIFT` when the next step would move the
//! knob by less than its resolution. A change from outside (a resize, another setting)
//! starts it afresh; a settled budget adapts again when two windows in a row drift more
//! than `DRIFT` away (a heavier view, the machine's load).

use crate::gpu::PassTiming;

/// Frames measured per step, at least.
pub const WINDOW: usize = 8;
/// Frames measured per step, at most (a noisy device).
pub const MAX_WINDOW: usize = 32;
/// Frames skipped after a change before measuring.
pub const SKIP: u32 = 2;
/// Settled: a window within this fraction of the target.
pub const HOLD: f64 = 0.05;
/// A settled budget adapts again past this fraction.
pub const DRIFT: f64 = 0.10;
/// A step smaller than this fraction of the samples is not taken: the knob's resolution
/// against the window's noise.
pub const RESOLUTION: f64 = 0.04;
/// Points of the cost line kept (the latest steps).
const POINTS: usize = 4;

/// A measured window: the samples it ran at, its median frame and indirect times, ms.
#[derive(Clone, Copy, Debug)]
struct Point {
    samples: f64,
    total: f64,
    indirect: f64,
}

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
    /// The cost line's points since the last change from outside.
    points: Vec<Point>,
    /// The next rebuild is the controller's own step (its points stay valid).
    own_step: bool,
    /// A settled budget's last window was past `DRIFT`.
    drifting: bool,
}

/// The median's relative standard error (σ from the median absolute deviation, × √(π/2)
/// for the median of n normal samples).
fn median_uncertainty(xs: &[f64]) -> f64 {
    let m = crate::output::median(xs);
    if m <= 0.0 || xs.len() < 2 {
        return 0.0;
    }
    let dev: Vec<f64> = xs.iter().map(|x| (x - m).abs()).collect();
    let sigma = 1.4826 * crate::output::median(&dev);
    1.2533 * sigma / (xs.len() as f64).sqrt() / m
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
            points: Vec::new(),
            own_step: false,
            drifting: false,
        }
    }

    /// The renderer was rebuilt: measure afresh. After a change from outside (a resize,
    /// another setting) the cost line is measured afresh too, and the budget is no longer
    /// settled: its next window settles it again (and says so) or steps, as at the start.
    /// Waiting for two drifting windows instead would keep a frame that the change moved
    /// by less than `DRIFT` (often, on a noisy machine) off by up to 10 % for good.
    pub fn restart(&mut self) {
        self.new_window();
        if !std::mem::take(&mut self.own_step) {
            self.points.clear();
            self.settled_at = None;
            self.drifting = false;
            self.stuck = false;
            self.changed_at = self.frames;
        }
    }

    fn new_window(&mut self) {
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
        let n = self.total.len();
        if n < WINDOW || (n < MAX_WINDOW && median_uncertainty(&self.total) > HOLD / 3.0) {
            return None;
        }
        let t = crate::output::median(&std::mem::take(&mut self.total));
        let ind = crate::output::median(&std::mem::take(&mut self.indirect));
        self.last_ms = Some(t);
        self.points.push(Point {
            samples: samples as f64,
            total: t,
            indirect: ind,
        });
        if self.points.len() > POINTS {
            self.points.remove(0);
        }
        let off = t / self.target_ms - 1.0;
        if self.settled() {
            // A settled budget moves on two windows in a row past `DRIFT` (one is noise
            // as often as not at 1280×720), then measures its cost line afresh from here.
            if off.abs() <= DRIFT {
                self.drifting = false;
                return None;
            }
            if !std::mem::replace(&mut self.drifting, true) {
                return None;
            }
            self.drifting = false;
            self.points.drain(..self.points.len() - 1);
        }
        let next = self.samples_for(samples);
        let small_step = (next as f64 - samples as f64).abs() < RESOLUTION * samples as f64;
        let tolerance = if small_step { DRIFT } else { HOLD };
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
        // The rebuild this step causes keeps the cost line's points: they were measured
        // at other samples of the same frame.
        self.new_window();
        self.own_step = true;
        Some(next)
    }

    /// The samples that put the cost line on the target, from the points measured, at
    /// most a factor 4 away from `samples` and within the setting's range.
    fn samples_for(&self, samples: u32) -> u32 {
        let Some(last) = self.points.last().copied() else {
            return samples;
        };
        if last.indirect <= 0.0 {
            // No indirect pass ran (indirect light off): the knob moves nothing.
            return samples;
        }
        // The slope from the indirect passes, proportional to the samples: an upper bound
        // on the true slope (part of the indirect work does not scale with the samples).
        let proportional = (last.indirect / last.samples.max(1.0)).max(1e-6);
        // Through the points' mean where they give a slope (it averages their noise),
        // else through the last point.
        let want = match self.fitted_line() {
            Some((ms, mt, b)) => ms + (self.target_ms - mt) / b,
            None => last.samples + (self.target_ms - last.total) / proportional,
        };
        let s = samples as f64;
        let want = want.clamp(s / 4.0, s * 4.0).round().max(0.0) as u32;
        want.clamp(self.min, self.max)
    }

    /// The least-squares line of frame time over samples through the points, as their
    /// mean samples, mean time and slope, when they span at least two sample counts and
    /// the slope is positive (noise can make it otherwise; then the last point and the
    /// proportional slope stand).
    fn fitted_line(&self) -> Option<(f64, f64, f64)> {
        let n = self.points.len() as f64;
        if self.points.len() < 2 {
            return None;
        }
        let ms = self.points.iter().map(|p| p.samples).sum::<f64>() / n;
        let mt = self.points.iter().map(|p| p.total).sum::<f64>() / n;
        let sxx: f64 = self.points.iter().map(|p| (p.samples - ms).powi(2)).sum();
        let sxy: f64 = self
            .points
            .iter()
            .map(|p| (p.samples - ms) * (p.total - mt))
            .sum();
        // Sample counts within the knob's resolution of each other say nothing of the slope.
        if sxx < (RESOLUTION * ms).powi(2) {
            return None;
        }
        let b = sxy / sxx;
        (b > 0.0).then_some((ms, mt, b))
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
                // The view rebuilds the renderer with the new samples.
                b.restart();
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

    /// Frames as lavapipe gives them at 1280×720: each frame up to ±20 % off its mean
    /// (deterministic), and indirect passes of which a fixed part (the interpolation and
    /// the fallback) does not scale with the samples, so the proportional slope is too
    /// steep. The budget still settles, and the mean frame at the settled samples is
    /// within 10 % of the target.
    #[test]
    fn it_lands_within_ten_percent_on_noisy_frames_whose_indirect_part_does_not_all_scale() {
        let mut seed = 0x2545_f491_u32;
        let mut noise = move || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            1.0 + 0.4 * ((seed >> 8) as f64 / (1u32 << 24) as f64 - 0.5)
        };
        // 500 ms of other passes, 250 ms of indirect that does not scale, 3 ms per sample.
        let mean = |samples: u32| 500.0 + 250.0 + 3.0 * samples as f64;
        for target in [900.0, 1100.0, 1600.0] {
            let mut b = Budget::new(target, (1, 4096));
            let mut samples = 200;
            for _ in 0..300 {
                let k = noise();
                let passes = vec![
                    PassTiming {
                        name: "gbuffer",
                        ms: 500.0 * k,
                        cpu_ms: None,
                    },
                    PassTiming {
                        name: "indirect_gather",
                        ms: (250.0 + 3.0 * samples as f64) * k,
                        cpu_ms: None,
                    },
                ];
                if let Some(n) = b.add_frame(&passes, samples) {
                    samples = n;
                    b.restart();
                }
            }
            let t = mean(samples);
            assert!(b.settled(), "{target} ms: not settled at {samples}");
            assert!(
                (t / target - 1.0).abs() <= DRIFT,
                "{target} ms: {t} ms at {samples}"
            );
        }
    }

    /// The controller's own steps keep the cost line's points: with indirect work that
    /// does not scale (20 ms here), the proportional slope (0.3 ms per sample at 200)
    /// steps to 167 (63.4 ms, 5.7 % off), and the line through both points (0.2 ms per
    /// sample) lands on 150, exactly 60 ms. From the last point alone it would be 156.
    #[test]
    fn the_second_step_follows_the_line_through_the_measured_points() {
        let mut b = Budget::new(60.0, (1, 4096));
        let mut samples = 200;
        for _ in 0..200 {
            let passes = vec![
                PassTiming {
                    name: "gbuffer",
                    ms: 10.0,
                    cpu_ms: None,
                },
                PassTiming {
                    name: "indirect_gather",
                    ms: 20.0 + 0.2 * samples as f64,
                    cpu_ms: None,
                },
            ];
            if let Some(n) = b.add_frame(&passes, samples) {
                samples = n;
                b.restart();
            }
        }
        assert!(b.settled());
        assert_eq!(samples, 150);
    }

    /// A resize that moves the frame by less than `DRIFT` still measures afresh: the
    /// budget is adapting until a window settles it again, which it says.
    #[test]
    fn a_change_from_outside_settles_afresh_even_within_the_drift() {
        let mut b = Budget::new(40.0, (1, 4096));
        let samples = run(&mut b, 200, (10.0, 0.2), 200);
        assert!(b.settled(), "not settled at {samples}");
        // The fixed part grows by 3 ms: 7.5 % off, within DRIFT.
        b.restart();
        assert!(!b.settled());
        let after = run(&mut b, samples, (13.0, 0.2), 200);
        let t = 13.0 + 0.2 * after as f64;
        assert!(
            b.settled() && (t / 40.0 - 1.0).abs() <= HOLD,
            "{t} ms at {after}"
        );
        assert!(after < samples, "{after} samples, {samples} before");
    }

    #[test]
    fn the_median_uncertainty_grows_with_the_spread_and_falls_with_the_frames() {
        let tight = [100.0, 101.0, 99.0, 100.5, 99.5, 100.0, 100.2, 99.8];
        let wide = [70.0, 130.0, 90.0, 110.0, 80.0, 120.0, 100.0, 95.0];
        assert!(median_uncertainty(&tight) < 0.005);
        assert!(median_uncertainty(&wide) > HOLD / 3.0);
        let wider: Vec<f64> = wide.iter().cycle().take(32).copied().collect();
        assert!(median_uncertainty(&wider) < median_uncertainty(&wide) / 1.9);
    }
}
