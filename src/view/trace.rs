//! Per-pass timings of the window loop: a ring of the last frames (written as a Chrome
//! trace on T), and the once-a-second per-pass table.
//!
//! Trace layout (Trace Event Format, JSON object form): one process; thread 1 "CPU frame"
//! carries an `X` (complete) event per frame, from the start of the loop tick to the
//! return of the present; thread 2 "GPU passes" carries an `X` event per pass, `dur` the
//! GPU timestamp difference of that pass. `ts`/`dur` are microseconds since the demo
//! started. The renderer reports pass durations, not absolute GPU times, so a frame's
//! passes are laid end to end from the frame's submit time (gaps between passes — barriers
//! and untimed work — are not shown).

use crate::gpu::PassTiming;
use serde_json::{json, Value};
use std::collections::VecDeque;

/// Frames the trace keeps.
pub const TRACE_FRAMES: usize = 120;

#[derive(Clone, Debug)]
pub struct FrameRecord {
    /// Presented-frame number (0-based).
    pub index: u64,
    pub width: u32,
    pub height: u32,
    /// CPU: start of the loop tick and its length up to the present returning (µs).
    pub cpu_start_us: f64,
    pub cpu_dur_us: f64,
    /// When the frame's command buffer was submitted (µs).
    pub submit_us: f64,
    pub passes: Vec<PassTiming>,
}

impl FrameRecord {
    pub fn gpu_ms(&self) -> f64 {
        self.passes.iter().map(|p| p.ms).sum()
    }
}

#[derive(Default)]
pub struct TraceRing {
    frames: VecDeque<FrameRecord>,
}

impl TraceRing {
    pub fn push(&mut self, f: FrameRecord) {
        if self.frames.len() == TRACE_FRAMES {
            self.frames.pop_front();
        }
        self.frames.push_back(f);
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    pub fn frames(&self) -> impl Iterator<Item = &FrameRecord> {
        self.frames.iter()
    }

    /// The Chrome trace (`{"traceEvents": [...]}`) of the frames held.
    pub fn chrome_trace(&self, device: &str) -> Value {
        let mut events = vec![
            json!({"name": "process_name", "ph": "M", "pid": 1, "tid": 0,
                   "args": {"name": format!("bounce view ({device})")}}),
            json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": 1,
                   "args": {"name": "CPU frame"}}),
            json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": 2,
                   "args": {"name": "GPU passes"}}),
        ];
        for f in &self.frames {
            events.push(json!({
                "name": format!("frame {}", f.index),
                "cat": "cpu",
                "ph": "X",
                "pid": 1,
                "tid": 1,
                "ts": f.cpu_start_us,
                "dur": f.cpu_dur_us,
                "args": {"frame": f.index, "width": f.width, "height": f.height,
                         "gpu_ms": f.gpu_ms()},
            }));
            let mut ts = f.submit_us;
            for p in &f.passes {
                let dur = p.ms * 1e3;
                events.push(json!({
                    "name": p.name,
                    "cat": "gpu",
                    "ph": "X",
                    "pid": 1,
                    "tid": 2,
                    "ts": ts,
                    "dur": dur,
                    "args": {"frame": f.index, "ms": p.ms},
                }));
                ts += dur;
            }
        }
        json!({"traceEvents": events, "displayTimeUnit": "ms"})
    }
}

/// Per-pass sums over a reporting window (one second).
#[derive(Default)]
pub struct PassTable {
    /// (pass, sum of ms, frames) in first-seen order.
    rows: Vec<(String, f64, u32)>,
    frames: u32,
    gpu_sum: f64,
}

impl PassTable {
    pub fn add(&mut self, passes: &[PassTiming]) {
        self.frames += 1;
        for p in passes {
            self.gpu_sum += p.ms;
            match self.rows.iter_mut().find(|r| r.0 == p.name) {
                Some(r) => {
                    r.1 += p.ms;
                    r.2 += 1;
                }
                None => self.rows.push((p.name.to_string(), p.ms, 1)),
            }
        }
    }

    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Mean GPU ms per frame (sum of passes).
    pub fn gpu_ms(&self) -> f64 {
        self.gpu_sum / self.frames.max(1) as f64
    }

    /// The table (mean ms of every pass over the frames it ran in), then clear.
    pub fn take_table(&mut self, header: &str) -> String {
        let mut s = format!("{header}\n");
        for (name, sum, n) in &self.rows {
            s += &format!("  {name:<22} {:>8.3} ms", sum / (*n).max(1) as f64);
            if *n < self.frames {
                s += &format!("  (ran in {n} of {} frames)", self.frames);
            }
            s += "\n";
        }
        s += &format!("  {:<22} {:>8.3} ms\n", "GPU total", self.gpu_ms());
        *self = PassTable::default();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(i: u64) -> FrameRecord {
        FrameRecord {
            index: i,
            width: 64,
            height: 32,
            cpu_start_us: 1000.0 * i as f64,
            cpu_dur_us: 900.0,
            submit_us: 1000.0 * i as f64 + 100.0,
            passes: vec![
                PassTiming {
                    name: "rsm",
                    ms: 0.25,
                    cpu_ms: None,
                },
                PassTiming {
                    name: "gbuffer",
                    ms: 0.5,
                    cpu_ms: None,
                },
            ],
        }
    }

    #[test]
    fn ring_keeps_the_last_frames() {
        let mut r = TraceRing::default();
        for i in 0..(TRACE_FRAMES as u64 + 30) {
            r.push(rec(i));
        }
        assert_eq!(r.len(), TRACE_FRAMES);
        assert_eq!(r.frames().next().unwrap().index, 30);
    }

    #[test]
    fn chrome_trace_has_complete_events_in_microseconds() {
        let mut r = TraceRing::default();
        r.push(rec(3));
        let v = r.chrome_trace("test");
        let ev = v["traceEvents"].as_array().unwrap();
        let x: Vec<&Value> = ev.iter().filter(|e| e["ph"] == "X").collect();
        assert_eq!(x.len(), 3);
        let gpu: Vec<&&Value> = x.iter().filter(|e| e["tid"] == 2).collect();
        assert_eq!(gpu[0]["name"], "rsm");
        assert_eq!(gpu[0]["ts"].as_f64().unwrap(), 3100.0);
        assert_eq!(gpu[0]["dur"].as_f64().unwrap(), 250.0);
        assert_eq!(gpu[1]["ts"].as_f64().unwrap(), 3350.0);
        assert_eq!(gpu[1]["dur"].as_f64().unwrap(), 500.0);
    }

    #[test]
    fn table_means_per_pass() {
        let mut t = PassTable::default();
        t.add(&rec(0).passes);
        t.add(&rec(1).passes);
        assert_eq!(t.frames(), 2);
        assert!((t.gpu_ms() - 0.75).abs() < 1e-12);
        let s = t.take_table("hdr");
        assert!(s.contains("rsm") && s.contains("0.250 ms") && s.contains("0.750 ms"));
        assert_eq!(t.frames(), 0);
    }
}
