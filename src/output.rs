//! Images and timing reports: sRGB PNG, linear EXR, the per-pass timing table and the
//! stats JSON.

use anyhow::{Context as _, Result};
use std::path::Path;

/// Median of a non-empty list (mean of the middle two for even lengths).
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Write RGBA8 (sRGB) as an RGB PNG.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    image::save_buffer(path, &rgb, width, height, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write PNG {}", path.display()))
}

/// Write linear RGBA32F as an RGB OpenEXR file.
pub fn write_exr(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<()> {
    let rgb: Vec<f32> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let img = image::Rgb32FImage::from_raw(width, height, rgb)
        .context("image buffer has the wrong size")?;
    img.save_with_format(path, image::ImageFormat::OpenExr)
        .with_context(|| format!("cannot write EXR {}", path.display()))
}

/// Read a linear EXR (or an sRGB PNG, decoded to linear) as RGB f32.
pub fn read_linear_rgb(path: &Path) -> Result<(u32, u32, Vec<f32>)> {
    let img = image::open(path).with_context(|| format!("cannot read image {}", path.display()))?;
    let is_exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let (w, h) = (img.width(), img.height());
    if is_exr {
        Ok((w, h, img.into_rgb32f().into_raw()))
    } else {
        let rgb8 = img.into_rgb8();
        Ok((
            w,
            h,
            rgb8.into_raw().into_iter().map(srgb_to_linear).collect(),
        ))
    }
}

/// Linear RGBA f32 → sRGB RGBA8 (exposure, clamp, sRGB transfer function).
pub fn to_srgb8(rgba: &[f32], exposure: f32) -> Vec<u8> {
    let enc = |c: f32| {
        let c = (c * exposure).clamp(0.0, 1.0);
        let s = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0 + 0.5) as u8
    };
    rgba.chunks_exact(4)
        .flat_map(|p| [enc(p[0]), enc(p[1]), enc(p[2]), 255])
        .collect()
}

pub fn srgb_to_linear(v: u8) -> f32 {
    let c = v as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Per-pass timing: the median over the timed frames.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PassStat {
    pub name: String,
    /// "run", "skipped" or "cached" in the last frame.
    pub status: String,
    /// Why it was skipped or cached.
    pub reason: Option<String>,
    /// Timed frames in which it ran (its times are medians over those; NaN → null when 0).
    pub frames_run: u32,
    /// Its time in the first (untimed, warm-up) frame, when it ran there: a pass cached
    /// for the rest of the run (the RSM under a static light) was timed only there.
    pub first_frame_ms: Option<f64>,
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Stats {
    pub scene: String,
    pub device: String,
    pub device_type: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// Frames rendered; timings are medians over frames 2..=N (all when N = 1).
    pub frames: u32,
    pub timed_frames: u32,
    pub timestamp_valid_bits: u32,
    pub timestamp_period_ns: f32,
    /// Pass name → median milliseconds, in frame order.
    pub passes_ms: serde_json::Map<String, serde_json::Value>,
    pub passes: Vec<PassStat>,
    /// Drawn and culled triangles per view in the last frame.
    pub culling: Vec<crate::culling::ViewCull>,
    /// Sum of the per-pass medians.
    pub frame_ms: f64,
    pub validation_messages: u64,
    /// Fraction of pixels the indirect interpolation could not serve (last frame).
    pub fallback_fraction: f64,
    pub fallback_pixels: u32,
    /// Median CPU wall time of record + submit + wait per frame (includes readback on the
    /// last frame when it is the only one).
    pub frame_wall_ms: f64,
}

impl Stats {
    pub fn table(&self) -> String {
        let mut s = format!(
            "{} at {}x{} on {} ({}), {} triangles; median of {} frame(s)\n",
            self.scene,
            self.width,
            self.height,
            self.device,
            self.device_type,
            self.triangles,
            self.timed_frames
        );
        s += &format!(
            "{:<22} {:>10} {:>10} {:>10}  {}\n",
            "pass", "median ms", "min ms", "max ms", "status"
        );
        for p in &self.passes {
            let status = match &p.reason {
                Some(r) => format!("{} ({r})", p.status),
                None => p.status.clone(),
            };
            if p.frames_run == 0 {
                let first = match p.first_frame_ms {
                    Some(ms) => format!("; ran in frame 1: {ms:.3} ms"),
                    None => String::new(),
                };
                s += &format!(
                    "{:<22} {:>10} {:>10} {:>10}  {status}{first}\n",
                    p.name, "-", "-", "-"
                );
            } else {
                s += &format!(
                    "{:<22} {:>10.3} {:>10.3} {:>10.3}  {status}\n",
                    p.name, p.median_ms, p.min_ms, p.max_ms
                );
            }
        }
        s += &format!("{:<22} {:>10.3}\n", "frame (sum)", self.frame_ms);
        s += &format!("{:<22} {:>10.3}\n", "frame (CPU wall)", self.frame_wall_ms);
        s += &format!(
            "indirect fallback: {} pixels ({:.2} %)\n",
            self.fallback_pixels,
            100.0 * self.fallback_fraction
        );
        for c in &self.culling {
            s += &format!(
                "culling {:<12} drawn {:>9} triangles, culled {:>9}\n",
                c.view, c.drawn_triangles, c.culled_triangles
            );
        }
        s
    }

    pub fn write_json(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(path, text + "\n")
            .with_context(|| format!("cannot write stats {}", path.display()))
    }
}
