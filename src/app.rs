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

/// A camera path for `bounce render --frames N`: the camera orbits its target about its
/// up vector by `orbit_deg` over the run (frame i at orbit_deg · i / (N − 1)). Only the
/// camera moves, so the shadow map and RSM are reused (see `Settings::cache_light`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraPath {
    pub orbit_deg: f32,
}

impl CameraPath {
    pub fn is_static(&self) -> bool {
        self.orbit_deg == 0.0
    }

    /// The camera of frame `i` of `frames`.
    pub fn camera(
        &self,
        start: &crate::scene::Camera,
        i: u32,
        frames: u32,
    ) -> crate::scene::Camera {
        let t = if frames > 1 {
            i as f32 / (frames - 1) as f32
        } else {
            0.0
        };
        let axis = start.up.normalize_or(glam::Vec3::Y);
        let rot = glam::Quat::from_axis_angle(axis, (self.orbit_deg * t).to_radians());
        let mut c = start.clone();
        c.eye = start.target + rot * (start.eye - start.target);
        c
    }
}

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
        CameraPath::default(),
        after_frame,
    )
}

/// `render_observed` with the camera moving along `path`.
pub fn render_path(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
    path: CameraPath,
    mut after_frame: impl FnMut(u32),
) -> Result<RenderResult> {
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    if !path.orbit_deg.is_finite() {
        bail!(
            "--orbit = {} must be a finite number of degrees",
            path.orbit_deg
        );
    }
    let mut renderer = Renderer::new(ctx, scene, settings.clone())?;
    // Frames in flight (`gpu::FrameRing`, as in the window) unless a frame must be waited
    // for: --serialize-passes submits inside a frame, and BOUNCE_CHECK_FINITE reads each
    // frame's counters. In flight, a frame's timings arrive when its slot comes round again
    // (or after the last frame), and the wall time per frame is throughput: the time from
    // one frame's start to the next, including the wait for the slot.
    let mut ring = match renderer.waits_each_frame() {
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
            m.camera = path.camera(&scene.camera, i, frames);
            if let Err(e) = renderer.update_uniforms(m) {
                result = Err(e);
                break;
            }
        }
        let readback = i + 1 == frames;
        let r = match ring.as_mut() {
            Some(ring) => renderer
                .frame(ctx, ring, readback)
                .map(|f| f.and_then(|f| f.completed)),
            None => renderer.render_frame(ctx, readback).map(Some),
        };
        keep(&mut wall, t0.elapsed().as_secs_f64() * 1e3);
        match r {
            Ok(t) => t.into_iter().for_each(|t| keep(&mut all, t)),
            Err(e) => {
                result = Err(e);
                break;
            }
        }
        after_frame(i);
    }
    if let Some(ring) = &ring {
        // Also after an error: the renderer's resources outlive the frames using them.
        let waited = ring.wait_all(ctx);
        result = result.and(waited).and_then(|_| {
            let rest = renderer.remaining_timings(ctx)?;
            rest.into_iter().for_each(|t| keep(&mut all, t));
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

/// Long runs keep the first frame and the most recent MAX_KEPT_FRAMES (so a 10,000-frame
/// leak check holds a bounded record); medians use those.
fn keep<T>(v: &mut Vec<T>, x: T) {
    if v.len() > MAX_KEPT_FRAMES {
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

/// `bounce render --check-leaks`: after a warm-up (a tenth of the frames, 1 to 100), every
/// frame's resident memory, gpu-allocator allocations (count and bytes) and live Vulkan
/// objects (`Context::live_object_count`) are recorded. The run leaks if the
/// least-squares slope of resident memory exceeds `MAX_RSS_SLOPE` bytes per frame, or if
/// the allocations or the live objects are not the same in every frame.
pub struct LeakCheck {
    pub warm: u32,
    frames: u32,
    /// Running least-squares sums over (frame, resident bytes − the first sample): O(1)
    /// memory, so the check itself does not grow (a Vec of samples grew RSS by exactly
    /// 16 bytes per frame).
    rss: SlopeSums,
    rss_first_last: Option<(u64, u64)>,
    /// (allocations, bytes, live objects) of the first sampled frame and the frames that differ.
    first: Option<(usize, u64, i64)>,
    changed: Vec<(u32, usize, u64, i64)>,
}

/// Resident-memory growth allowed per frame (least-squares slope). 16 bytes × 10,000
/// frames = 160 KB, against the 4 KiB page granularity of the samples.
pub const MAX_RSS_SLOPE: f64 = 16.0;

impl LeakCheck {
    pub fn new(frames: u32) -> Self {
        LeakCheck {
            warm: (frames / 10).clamp(1, 100),
            frames,
            rss: SlopeSums::default(),
            rss_first_last: None,
            first: None,
            changed: Vec::new(),
        }
    }

    /// Call after frame `i` (0-based) completed.
    pub fn observe(&mut self, ctx: &Context, i: u32) {
        if i + 1 < self.warm {
            return;
        }
        if let Some(r) = resident_bytes() {
            let first = self.rss_first_last.map_or(r, |f| f.0);
            self.rss_first_last = Some((first, r));
            self.rss.add(i as f64, r as f64 - first as f64);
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

    /// Least-squares slope of resident bytes per frame over the sampled frames.
    pub fn rss_slope(&self) -> f64 {
        self.rss.slope()
    }

    /// The report line; an error when something grew.
    pub fn verdict(&self) -> Result<String> {
        let Some((n0, b0, o0)) = self.first else {
            bail!("--check-leaks needs more than {} frames", self.warm);
        };
        let Some((r0, r1)) = self.rss_first_last.map(|(a, b)| (a as f64, b as f64)) else {
            bail!("--check-leaks: resident memory is not readable (/proc/self/statm)");
        };
        let slope = self.rss_slope();
        let line = format!(
            "leak check over frames {}..{}: resident {:.1} → {:.1} MiB, least-squares slope \
             {slope:+.2} bytes/frame (limit {MAX_RSS_SLOPE}); gpu-allocator {n0} allocations, \
             {b0} bytes; {o0} live Vulkan objects{}",
            self.warm,
            self.frames,
            r0 / 1048576.0,
            r1 / 1048576.0,
            if self.changed.is_empty() {
                ", constant".to_string()
            } else {
                format!(
                    "; changed at (frame, allocations, bytes, objects): {:?}",
                    self.changed
                )
            }
        );
        if slope > MAX_RSS_SLOPE || !self.changed.is_empty() {
            bail!("{line}\nmemory or Vulkan objects grew during the run");
        }
        Ok(line)
    }
}

/// Running sums for the least-squares slope of y over x.
#[derive(Clone, Copy, Debug, Default)]
pub struct SlopeSums {
    n: f64,
    x: f64,
    y: f64,
    xy: f64,
    xx: f64,
}

impl SlopeSums {
    pub fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.x += x;
        self.y += y;
        self.xy += x * y;
        self.xx += x * x;
    }

    /// The slope (0 for fewer than two distinct x).
    pub fn slope(&self) -> f64 {
        let sxx = self.xx - self.x * self.x / self.n;
        let sxy = self.xy - self.x * self.y / self.n;
        // Guard: no points, or every x equal, has no slope.
        if self.n >= 2.0 && sxx > 0.0 {
            sxy / sxx
        } else {
            0.0
        }
    }
}

/// Slope of the least-squares line through `(x, y)` points (0 for fewer than two).
pub fn least_squares_slope(p: &[(f64, f64)]) -> f64 {
    let mut s = SlopeSums::default();
    for &(x, y) in p {
        s.add(x, y);
    }
    s.slope()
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
    use super::least_squares_slope;

    #[test]
    fn slope_of_a_line_with_page_steps() {
        // 4 KiB steps every 256 frames: 16 bytes/frame.
        let p: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, (i / 256 * 4096) as f64))
            .collect();
        assert!((least_squares_slope(&p) - 16.0).abs() < 0.5);
        let flat: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, 7.0)).collect();
        assert_eq!(least_squares_slope(&flat), 0.0);
        assert_eq!(least_squares_slope(&[(1.0, 2.0)]), 0.0);
    }
}
