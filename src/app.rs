//! The headless runner: scene + settings → N frames → final images + per-pass statistics.
//! Used by `bounce render` and by the tests.

use crate::frame::culling::ViewCull;
use crate::frame::{PassStatus, PlannedPass};
use crate::gpu::{Context, PassTiming};
use crate::output::{median, PassStat, Stats};
use crate::renderer::{FrameImages, Renderer, Settings};
use crate::scene::Scene;
use anyhow::{bail, Result};

pub struct RenderResult {
    pub images: FrameImages,
    pub stats: Stats,
    /// Every frame's raw pass timings.
    pub frames: Vec<Vec<PassTiming>>,
}

/// Render `frames` frames of `scene`; images are read back from the last one.
pub fn render(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
) -> Result<RenderResult> {
    render_observed(ctx, scene, settings, frames, |_| {})
}

/// Frames whose timings a run keeps (after the first); longer runs keep the latest ones.
pub const MAX_KEPT_FRAMES: usize = 1000;

pub mod motion;
pub use motion::MotionPath;

/// `render`, calling `after_frame(i)` after frame `i` was submitted (used by the leak check).
pub fn render_observed(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
    after_frame: impl FnMut(u32),
) -> Result<RenderResult> {
    render_path(
        ctx,
        scene,
        settings,
        frames,
        RunOptions::default(),
        after_frame,
    )
}

/// Called with every frame's images (`render --path`): frame index, images.
pub type FrameSink<'a> = &'a mut dyn FnMut(u32, &FrameImages) -> Result<()>;

/// How `render_path` runs its frames.
pub struct RunOptions<'a> {
    /// The camera's and the light's motion.
    pub path: MotionPath,
    /// The timings kept: the first frame's and the latest this many
    /// (`MAX_KEPT_FRAMES` unless a leak check needs the record full before it starts
    /// watching memory).
    pub kept_frames: usize,
    /// Each frame read back and handed to it (the frames are then waited for one by one).
    pub every_frame: Option<FrameSink<'a>>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            path: MotionPath::default(),
            kept_frames: MAX_KEPT_FRAMES,
            every_frame: None,
        }
    }
}

/// `render_observed` with the camera and the light moving along `run.path`, keeping
/// `run.kept_frames` frames' timings and handing every frame to `run.every_frame`.
pub fn render_path(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
    run: RunOptions,
    mut after_frame: impl FnMut(u32),
) -> Result<RenderResult> {
    let RunOptions {
        path,
        kept_frames,
        mut every_frame,
    } = run;
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    if !path.orbit_deg.is_finite() {
        bail!(
            "--orbit = {} must be a finite number of degrees",
            path.orbit_deg
        );
    }
    path.check(scene, frames).map_err(anyhow::Error::msg)?;
    let mut renderer = Renderer::new(ctx, scene, settings.clone())?;
    // Frames in flight (`gpu::FrameRing`, as in the window) unless a frame must be waited
    // for: --serialize-passes submits inside a frame, and BOUNCE_CHECK_FINITE reads each
    // frame's counters. In flight, a frame's timings arrive when its slot comes round again
    // (or after the last frame), and the wall time per frame is throughput: the time from
    // one frame's start to the next, including the wait for the slot.
    let mut ring = match renderer.waits_each_frame() || every_frame.is_some() {
        true => None,
        false => Some(ctx.frame_ring()?),
    };
    // The moving camera's scene (only the camera changes; cloned once).
    let mut moving = (!path.is_static()).then(|| scene.clone());
    let mut all = Vec::new();
    let mut wall = Vec::new();
    let mut result = Ok(());
    for i in 0..frames {
        let t0 = std::time::Instant::now();
        if let Some(m) = moving.as_mut() {
            path.place(scene, m, i, frames);
            if let Err(e) = renderer.update_uniforms(m) {
                result = Err(e);
                break;
            }
        }
        let readback = i + 1 == frames || every_frame.is_some();
        let r = match ring.as_mut() {
            Some(ring) => renderer
                .frame(ctx, ring, readback)
                .map(|f| f.and_then(|f| f.completed)),
            None => renderer.render_frame(ctx, readback).map(Some),
        };
        keep(&mut wall, t0.elapsed().as_secs_f64() * 1e3, kept_frames);
        match r {
            Ok(t) => t.into_iter().for_each(|t| keep(&mut all, t, kept_frames)),
            Err(e) => {
                result = Err(e);
                break;
            }
        }
        if let Some(sink) = every_frame.as_mut() {
            // Waited frames: this frame's images are in the read-back buffers now.
            let written = renderer
                .read_images()
                .map_err(anyhow::Error::from)
                .and_then(|img| sink(i, &img));
            if let Err(e) = written {
                drop(renderer);
                return Err(e);
            }
        }
        after_frame(i);
    }
    if let Some(ring) = &ring {
        // Also after an error: the renderer's resources outlive the frames using them.
        let waited = ring.wait_all(ctx);
        result = result.and(waited).and_then(|_| {
            let rest = renderer.remaining_timings(ctx)?;
            rest.into_iter()
                .for_each(|t| keep(&mut all, t, kept_frames));
            Ok(())
        });
    }
    let images = result.and_then(|_| renderer.read_images());
    let fallback = renderer.fallback_stats();
    let plan = renderer.last_plan().to_vec();
    let culling = renderer.last_culling().to_vec();
    // While the renderer's targets are live (the stats' memory report).
    let memory = ctx.memory_report();
    drop(renderer);
    let images = images?;
    let fallback = fallback?;
    let mut stats = summarize(ctx, scene, settings, &all, &plan, &culling);
    stats.frames = frames;
    stats.memory = memory;
    stats.fallback_fraction = fallback.fraction;
    stats.fallback_pixels = fallback.pixels;
    stats.fallback_block_gathers = fallback.block_gathers;
    stats.fallback_full_gathers = fallback.full_gathers;
    let timed_wall = if wall.len() > 1 {
        &wall[1..]
    } else {
        &wall[..]
    };
    stats.frame_wall_ms = median(timed_wall);
    Ok(RenderResult {
        images,
        stats,
        frames: all,
    })
}

/// Long runs keep the first frame and the most recent `limit` (so a 10,000-frame run
/// holds a bounded record); medians use those.
fn keep<T>(v: &mut Vec<T>, x: T, limit: usize) {
    if v.len() > limit.max(1) {
        v.remove(1);
    }
    v.push(x)
}

/// Medians over frames after the first (the first is 2-5× slower on lavapipe). `plan` is
/// the last frame's plan (every pass with its status); a pass's times are medians over
/// the timed frames in which it ran, and the frame time is the median of the per-frame
/// sums (so a pass that ran in only some frames — a light that moved now and then — counts
/// as often as it ran).
pub fn summarize(
    ctx: &Context,
    scene: &Scene,
    s: &Settings,
    frames: &[Vec<PassTiming>],
    plan: &[PlannedPass],
    culling: &[ViewCull],
) -> Stats {
    let timed: &[Vec<PassTiming>] = if frames.len() > 1 {
        &frames[1..]
    } else {
        frames
    };
    // Every planned pass, plus any timed pass the plan does not list.
    let mut rows: Vec<(&'static str, Option<&PassStatus>)> = plan
        .iter()
        .map(|p| (p.decl.name, Some(&p.status)))
        .collect();
    for f in timed {
        for t in f {
            if !rows.iter().any(|(n, _)| *n == t.name) {
                rows.push((t.name, None));
            }
        }
    }
    let mut passes = Vec::new();
    for (name, status) in rows {
        let v: Vec<f64> = timed
            .iter()
            .filter_map(|f| f.iter().find(|q| q.name == name).map(|q| q.ms))
            .collect();
        let (median_ms, min_ms, max_ms) = if v.is_empty() {
            (f64::NAN, f64::NAN, f64::NAN)
        } else {
            (
                median(&v),
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        let first_frame_ms = (frames.len() > 1)
            .then(|| frames[0].iter().find(|q| q.name == name).map(|q| q.ms))
            .flatten();
        let cpu: Vec<f64> = timed
            .iter()
            .filter_map(|f| f.iter().find(|q| q.name == name).and_then(|q| q.cpu_ms))
            .collect();
        passes.push(PassStat {
            serial_cpu_ms: (!cpu.is_empty()).then(|| median(&cpu)),
            name: name.to_string(),
            first_frame_ms,
            status: status.map_or("run", |s| s.label()).to_string(),
            reason: status.and_then(|s| s.reason()).map(str::to_string),
            frames_run: v.len() as u32,
            median_ms,
            min_ms,
            max_ms,
        });
    }
    let mut map = serde_json::Map::new();
    for p in passes.iter().filter(|p| p.frames_run > 0) {
        map.insert(p.name.clone(), serde_json::json!(p.median_ms));
    }
    let sums: Vec<f64> = timed.iter().map(|f| f.iter().map(|t| t.ms).sum()).collect();
    Stats {
        scene: scene.name.clone(),
        device: ctx.info.name.clone(),
        device_type: ctx.info.device_type.clone(),
        width: s.width,
        height: s.height,
        triangles: scene.triangle_count(),
        frames: frames.len() as u32,
        timed_frames: timed.len() as u32,
        timestamp_valid_bits: ctx.info.timestamp_valid_bits,
        timestamp_period_ns: ctx.info.timestamp_period_ns,
        frame_ms: if sums.is_empty() { 0.0 } else { median(&sums) },
        passes_ms: map,
        passes,
        culling: culling.to_vec(),
        validation_messages: ctx.validation_message_count(),
        fallback_fraction: 0.0,
        fallback_pixels: 0,
        fallback_block_gathers: [0; 2],
        fallback_full_gathers: 0,
        frame_wall_ms: f64::NAN,
        serialized: s.serialize_passes,
        memory: ctx.memory_report(),
        settings: crate::settings::table::SETTINGS
            .iter()
            .map(|v| (v.name.to_string(), v.show(&v.get(s)).into()))
            .collect(),
    }
}

/// The sampled + interpolated indirect irradiance of one frame (RGBA per pixel, the
/// `indirect` view) and the exact-model irradiance for the same G-buffer and RSM.
pub struct IndirectPair {
    pub width: u32,
    pub height: u32,
    pub sampled: Vec<f32>,
    pub exact: Vec<f32>,
    /// Geometry mask (true where a surface is visible).
    pub mask: Vec<bool>,
    /// Footprint corner rays the exact model rejected as grazing (FOOTPRINT_MIN_COS).
    pub footprint_grazing: u32,
}

/// Render one frame and evaluate the exact model (`progress(done, total)` per tile).
pub fn indirect_pair(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    tile: u32,
    progress: impl FnMut(u32, u32),
) -> Result<IndirectPair> {
    let mut s = settings.clone();
    s.view = crate::renderer::View::Indirect;
    if !s.indirect.enabled {
        bail!("the indirect reference needs indirect light (remove --no-indirect)");
    }
    let mut renderer = Renderer::new(ctx, scene, s)?;
    let r = renderer
        .render_frame(ctx, true)
        .and_then(|_| renderer.read_images())
        .and_then(|img| Ok((img, renderer.exact_indirect(ctx, tile, progress)?)))
        .and_then(|(img, exact)| Ok((img, exact, renderer.footprint_grazing_count()?)));
    drop(renderer);
    let (img, exact, footprint_grazing) = r?;
    let mask = exact.chunks_exact(4).map(|p| p[3] > 0.5).collect();
    Ok(IndirectPair {
        width: img.width,
        height: img.height,
        sampled: img.hdr,
        exact,
        mask,
        footprint_grazing,
    })
}

/// RGB of an RGBA buffer.
pub fn rgb(rgba: &[f32]) -> Vec<f32> {
    rgba.chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// Resident set size of this process in bytes (Linux `/proc/self/statm`), if available.
pub fn resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Bytes of heap memory the process's `malloc` has handed out and not taken back (glibc
/// `mallinfo2`: `uordblks` in the arenas plus `hblkhd` in mmap'd chunks), if this is a
/// glibc build. Everything that calls `malloc` counts: Rust, the Vulkan loader, the
/// driver and the validation layer.
pub fn heap_bytes_in_use() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallinfo2 only reads the allocator's counters (it takes the arenas'
        // locks); it has no preconditions.
        let m = unsafe { libc::mallinfo2() };
        Some((m.uordblks + m.hblkhd) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        None
    }
}

/// `bounce render --check-leaks`: after a warm-up (a tenth of the frames, 1 to 100), every
/// frame's heap bytes in use (`heap_bytes_in_use`), resident memory, gpu-allocator
/// allocations (count and bytes) and live Vulkan objects (`Context::live_object_count`)
/// are recorded. The watched frames are cut into thirds; memory leaks if the median of the
/// heap bytes in use grows by more than `MAX_HEAP_GROWTH` bytes per frame from the first
/// third to the second *and* from the second to the third. The allocations and the live
/// objects must be the same in every frame.
///
/// Guards, all measured at 32² with validation on:
/// - Resident memory is reported, not judged. It moves in 4 KiB pages, grows once when an
///   arena touches new pages (in CI: ~100 KiB at one point of a 1,000-frame run, a
///   least-squares slope of +62.6 bytes/frame, no leak) and hides a leak that malloc
///   serves from pages already resident (a 4 KiB/frame leak, 3.6 MB over 900 frames,
///   moved it by nothing). The heap in use counts a leak of N bytes per frame as N bytes
///   per frame plus malloc's header.
/// - The heap in use is bimodal frame to frame (lavapipe holds a ~310 KiB buffer in some
///   frames and not others) and the validation layer's own records drift by ~40
///   bytes/frame and are trimmed now and then. Medians of thirds step over the modes; a
///   one-off growth or a flip of the median between modes shows in one step only, a leak
///   in both. Clean runs: the smaller of the two steps at most 50 bytes/frame (6 runs);
///   the positive control (`BOUNCE_LEAK_BYTES_PER_FRAME=1024`) 1,040-1,180.
/// - The run's own record of pass timings (~400 bytes a frame) must be full before the
///   watch starts, or it reads as a leak (+400-500 bytes/frame over a 1,000-frame run that
///   kept every frame): the run keeps `kept_frames()` frames, half the warm-up. The
///   samples' own storage is reserved up front.
///
/// Where `mallinfo2` is missing (not glibc), resident memory is judged instead, by the
/// same rule.
pub struct LeakCheck {
    pub warm: u32,
    frames: u32,
    /// The judged bytes of every watched frame (reserved for all of them up front).
    samples: Vec<u64>,
    judged_name: &'static str,
    resident_first_last: Option<(u64, u64)>,
    /// (allocations, bytes, live objects) of the first sampled frame and the frames that differ.
    first: Option<(usize, u64, i64)>,
    changed: Vec<(u32, usize, u64, i64)>,
}

/// Growth of the heap in use allowed per frame between the medians of consecutive thirds
/// of the watched frames (in both steps; see the guards on `LeakCheck`): above the
/// validation layer's drift and the clean runs' 50, below the positive control's 1,024.
pub const MAX_HEAP_GROWTH: f64 = 128.0;

impl LeakCheck {
    pub fn new(frames: u32) -> Self {
        let warm = (frames / 10).clamp(1, 100);
        LeakCheck {
            warm,
            frames,
            samples: Vec::with_capacity((frames + 1 - warm) as usize),
            judged_name: "heap in use",
            resident_first_last: None,
            first: None,
            changed: Vec::with_capacity(10),
        }
    }

    /// How many frames' timings the run may keep (`render_path`'s `kept_frames`): the
    /// record is full, so constant, before the first frame watched.
    pub fn kept_frames(&self) -> usize {
        (self.warm as usize / 2).max(1)
    }

    /// Call after frame `i` (0-based) completed.
    pub fn observe(&mut self, ctx: &Context, i: u32) {
        if i + 1 < self.warm {
            return;
        }
        let resident = resident_bytes();
        if let Some(r) = resident {
            let first = self.resident_first_last.map_or(r, |f| f.0);
            self.resident_first_last = Some((first, r));
        }
        match heap_bytes_in_use() {
            Some(h) => self.observe_bytes(h),
            None => {
                self.judged_name = "resident";
                if let Some(r) = resident {
                    self.observe_bytes(r);
                }
            }
        }
        let (bytes, n) = ctx.allocation_report();
        let now = (n, bytes, ctx.live_object_count());
        match self.first {
            None => self.first = Some(now),
            Some(f) if f != now && self.changed.len() < 10 => {
                self.changed.push((i, now.0, now.1, now.2))
            }
            Some(_) => {}
        }
    }

    /// Record the next watched frame's judged bytes.
    pub fn observe_bytes(&mut self, b: u64) {
        self.samples.push(b);
    }

    /// The growth per frame from the first third's median to the second's, and from the
    /// second's to the third's (zeros for fewer than three samples).
    pub fn growth(&self) -> [f64; 2] {
        let t = self.samples.len() / 3;
        if t == 0 {
            return [0.0; 2];
        }
        let m: Vec<f64> = self
            .samples
            .chunks_exact(t)
            .take(3)
            .map(|c| {
                let mut c = c.to_vec();
                c.sort_unstable();
                c[c.len() / 2] as f64
            })
            .collect();
        [(m[1] - m[0]) / t as f64, (m[2] - m[1]) / t as f64]
    }

    /// Whether memory grew by more than `MAX_HEAP_GROWTH` bytes per frame in both steps
    /// (see the guards on `LeakCheck`).
    pub fn memory_leaks(&self) -> bool {
        self.growth().iter().all(|&g| g > MAX_HEAP_GROWTH)
    }

    /// The report line; an error when something grew.
    pub fn verdict(&self) -> Result<String> {
        let Some((n0, b0, o0)) = self.first else {
            bail!("--check-leaks needs more than {} frames", self.warm);
        };
        let (Some(j0), Some(j1)) = (self.samples.first(), self.samples.last()) else {
            bail!(
                "--check-leaks: neither the heap in use (mallinfo2) nor resident memory \
                 (/proc/self/statm) is readable"
            );
        };
        let mib = |b: u64| b as f64 / 1048576.0;
        let [g0, g1] = self.growth();
        let resident = match self.resident_first_last {
            Some((r0, r1)) => format!("; resident {:.1} → {:.1} MiB", mib(r0), mib(r1)),
            None => String::new(),
        };
        let line = format!(
            "leak check over frames {}..{}: {} {:.2} → {:.2} MiB, growth between the \
             medians of thirds {g0:+.1}, {g1:+.1} bytes/frame (limit {MAX_HEAP_GROWTH} in \
             both){resident}; gpu-allocator {n0} allocations, {b0} bytes; {o0} live Vulkan \
             objects{}",
            self.warm,
            self.frames,
            self.judged_name,
            mib(*j0),
            mib(*j1),
            if self.changed.is_empty() {
                ", constant".to_string()
            } else {
                format!(
                    "; changed at (frame, allocations, bytes, objects): {:?}",
                    self.changed
                )
            }
        );
        if self.memory_leaks() || !self.changed.is_empty() {
            bail!("{line}\nmemory or Vulkan objects grew during the run");
        }
        Ok(line)
    }
}

/// Destroy the context, then fail if the validation layer reported anything during the
/// whole run, including at `vkDestroyDevice` (leaked objects). A context created with
/// `report_on_drop` prints `validation: N message(s)` as it drops.
pub fn finish_validation(ctx: crate::gpu::Context) -> Result<()> {
    let enabled = ctx.validation_enabled();
    let counter = ctx.validation_counter();
    drop(ctx);
    if enabled {
        let n = counter.count();
        if n > 0 {
            anyhow::bail!("{n} Vulkan validation message(s) were reported (see the log above)");
        }
    }
    Ok(())
}

#[cfg(test)]
mod leak_tests {
    use super::{LeakCheck, MAX_HEAP_GROWTH};

    /// The heap of a run as measured: a 138 MiB base, a ~310 KiB buffer held in every
    /// third frame, growth of `per_frame` bytes per frame and a one-off `step` at `at`.
    fn run(frames: u32, per_frame: f64, step: (u32, u64)) -> LeakCheck {
        let mut c = LeakCheck::new(frames);
        for i in c.warm - 1..frames {
            let bimodal = if i % 3 == 0 { 310 << 10 } else { 0 };
            let grown = (per_frame * i as f64) as u64;
            let stepped = if i >= step.0 { step.1 } else { 0 };
            c.observe_bytes((138 << 20) + bimodal + grown + stepped);
        }
        c
    }

    #[test]
    fn a_one_off_growth_is_not_a_leak_but_steady_growth_is() {
        // The CI measurement: ~100 KiB once in a 1,000-frame run. Anywhere in the run, it
        // shows in one step only.
        for at in [150, 400, 399, 400, 401, 700, 990] {
            let c = run(1000, 0.0, (at, 100 << 10));
            assert!(!c.memory_leaks(), "at {at}: growth {:?}", c.growth());
        }
        // A steady leak at twice the limit shows in both steps, with or without the step,
        // over 1,000 frames and over 10,000; so does the positive control's 1 KiB.
        for frames in [1000, 10_000] {
            for step in [(0, 0), (500, 100 << 10)] {
                for leak in [2.0 * MAX_HEAP_GROWTH, 1024.0] {
                    let c = run(frames, leak, step);
                    assert!(c.memory_leaks(), "{frames}: growth {:?}", c.growth());
                    let g = c.growth();
                    assert!(g.iter().any(|g| (g - leak).abs() < 0.05 * leak), "{g:?}");
                }
            }
        }
        // Flat memory: no leak, and no growth measured.
        let flat = run(1000, 0.0, (0, 0));
        assert!(!flat.memory_leaks());
        assert_eq!(flat.growth(), [0.0, 0.0]);
        // Too few samples: no growth rather than a panic.
        assert_eq!(LeakCheck::new(2).growth(), [0.0, 0.0]);
    }
}
