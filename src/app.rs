//! The headless runner: scene + settings → N frames → final images + per-pass statistics.
//! Used by `bounce render` and by the tests.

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

/// `render`, calling `after_frame(i)` after frame `i` completed (used by the leak check).
pub fn render_observed(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
    mut after_frame: impl FnMut(u32),
) -> Result<RenderResult> {
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut renderer = Renderer::new(ctx, scene, settings.clone())?;
    let mut all = Vec::new();
    let mut wall = Vec::new();
    let mut result = Ok(());
    for i in 0..frames {
        let t0 = std::time::Instant::now();
        let r = renderer.render_frame(ctx, i + 1 == frames);
        wall.push(t0.elapsed().as_secs_f64() * 1e3);
        match r {
            Ok(t) => {
                // Long runs keep the first frame and the most recent MAX_KEPT_FRAMES (so a
                // 10,000-frame leak check holds a bounded record); medians use those.
                if all.len() > MAX_KEPT_FRAMES {
                    all.remove(1);
                    wall.remove(1);
                }
                all.push(t)
            }
            Err(e) => {
                result = Err(e);
                break;
            }
        }
        after_frame(i);
    }
    let images = result.and_then(|_| renderer.read_images());
    let fallback = renderer.fallback_stats();
    renderer.destroy(ctx);
    let images = images?;
    let fallback = fallback?;
    let mut stats = summarize(ctx, scene, settings, &all);
    stats.frames = frames;
    stats.fallback_fraction = fallback.fraction;
    stats.fallback_pixels = fallback.pixels;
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

/// Medians over frames after the first (the first is 2-5× slower on lavapipe).
pub fn summarize(ctx: &Context, scene: &Scene, s: &Settings, frames: &[Vec<PassTiming>]) -> Stats {
    let timed: &[Vec<PassTiming>] = if frames.len() > 1 {
        &frames[1..]
    } else {
        frames
    };
    let mut passes = Vec::new();
    if let Some(first) = timed.first() {
        for (i, p) in first.iter().enumerate() {
            let v: Vec<f64> = timed
                .iter()
                .filter_map(|f| f.get(i).filter(|q| q.name == p.name).map(|q| q.ms))
                .collect();
            passes.push(PassStat {
                name: p.name.to_string(),
                median_ms: median(&v),
                min_ms: v.iter().copied().fold(f64::INFINITY, f64::min),
                max_ms: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            });
        }
    }
    let mut map = serde_json::Map::new();
    for p in &passes {
        map.insert(p.name.clone(), serde_json::json!(p.median_ms));
    }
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
        frame_ms: passes.iter().map(|p| p.median_ms).sum(),
        passes_ms: map,
        passes,
        validation_messages: ctx.validation_message_count(),
        fallback_fraction: 0.0,
        fallback_pixels: 0,
        frame_wall_ms: f64::NAN,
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
        .and_then(|img| Ok((img, renderer.exact_indirect(ctx, tile, progress)?)));
    renderer.destroy(ctx);
    let (img, exact) = r?;
    let mask = exact.chunks_exact(4).map(|p| p[3] > 0.5).collect();
    Ok(IndirectPair {
        width: img.width,
        height: img.height,
        sampled: img.hdr,
        exact,
        mask,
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
