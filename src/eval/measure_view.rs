//! "Measure this view": the renderer's image of one camera and light, at a small size,
//! against the path-traced ground truth of the same view — the bench's errors (indirect
//! rel RMSE against the truth's irradiance, FLIP of the final image) for the view a
//! person is looking at, with the three images to show: the image, the truth and the
//! FLIP heat map.
//!
//! The two halves run apart: [`render_view`] needs the GPU (the caller's thread, before
//! the camera moves on), the truth ([`groundtruth::render_with`]) only the scene (a
//! background thread); [`compare`] joins them.

use crate::eval::bench::metrics;
use crate::eval::bench::GtPair;
use crate::eval::reference::groundtruth::GroundTruth;
use crate::gpu::Context;
use crate::renderer::{Renderer, Settings};
use crate::scene::Scene;
use anyhow::{bail, Result};

/// The largest side a view is measured at: the truth is a CPU path tracer (measured on
/// the default scene, 2 cores: 96×72 at 256 samples per pixel in 1.5–3 s, about 10⁶
/// paths a second), so a measurement stays seconds to minutes, not hours.
pub const MAX_SIDE: u32 = 512;

/// The renderer's images of the view, at the measurement's size.
pub struct ViewImages {
    pub width: u32,
    pub height: u32,
    /// Final linear RGB.
    pub final_rgb: Vec<f32>,
    /// Indirect irradiance RGB (zeros without indirect light).
    pub indirect: Vec<f32>,
    pub exposure: f32,
    /// Milliseconds the renderer took for these frames (build excluded).
    pub render_ms: f64,
}

/// The size a `width × height` view is measured at: its aspect, the longer side `side`
/// (at least 8 pixels on the shorter one).
pub fn measure_size(width: u32, height: u32, side: u32) -> (u32, u32) {
    let (w, h) = (width.max(1) as f64, height.max(1) as f64);
    let s = side as f64 / w.max(h);
    (
        ((w * s).round() as u32).max(8),
        ((h * s).round() as u32).max(8),
    )
}

/// Render `scene` with `settings` at `width × height` (a renderer of its own; the frames
/// `--accumulate` asks for, then the final image and the indirect view read back).
pub fn render_view(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    (width, height): (u32, u32),
) -> Result<ViewImages> {
    if width.max(height) > MAX_SIDE || width.min(height) < 8 {
        bail!("a view is measured at 8 to {MAX_SIDE} pixels a side, not {width}x{height}");
    }
    let mut s = settings.clone();
    s.width = width;
    s.height = height;
    s.view = crate::renderer::View::Final;
    let t0 = std::time::Instant::now();
    let mut r = Renderer::new(ctx, scene, s)?;
    let built = t0.elapsed();
    for _ in 0..r.settings.indirect.accumulate {
        r.render_frame(ctx, false)?;
    }
    let images = crate::eval::bench::capture(ctx, &mut r, scene)?;
    let render_ms = (t0.elapsed() - built).as_secs_f64() * 1e3;
    Ok(ViewImages {
        width,
        height,
        final_rgb: images.final_rgb,
        indirect: images.indirect,
        exposure: settings.exposure,
        render_ms,
    })
}

/// The view's errors against its truth, and the images to show (sRGB, 8-bit RGBA).
pub struct ViewMeasure {
    pub width: u32,
    pub height: u32,
    /// Indirect irradiance (the bench's `indirect` column) and the final image.
    pub indirect: GtPair,
    pub final_image: GtPair,
    /// The truth's own relative noise (indirect), from its two half-sample images.
    pub truth_noise: f64,
    pub spp: u32,
    pub truth_seconds: f64,
    pub render_ms: f64,
    pub image: Vec<u8>,
    pub truth: Vec<u8>,
    /// Per-pixel FLIP of the final image, magma-coloured (black: no difference).
    pub heat: Vec<u8>,
}

/// `images` against `gt` (same size).
pub fn compare(images: &ViewImages, gt: &GroundTruth) -> Result<ViewMeasure> {
    let (w, h) = (images.width, images.height);
    if (gt.width, gt.height) != (w, h) {
        bail!("the truth is {}x{}, the view {w}x{h}", gt.width, gt.height);
    }
    let rgb = crate::app::rgb;
    let (truth_final, truth_irr) = (rgb(&gt.final_rgba), rgb(&gt.irradiance));
    let interior = gt.interior_mask(1);
    let pair = |test: &[f32], reference: &[f32]| {
        crate::eval::bench::gt_pair(
            test,
            reference,
            3,
            (w, h),
            images.exposure,
            (&gt.mask, &interior),
        )
    };
    let rgba = |rgb: Vec<u8>| -> Vec<u8> {
        rgb.chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect()
    };
    let image8 = metrics::tone_map(&images.final_rgb, images.exposure);
    let truth8 = metrics::tone_map(&truth_final, images.exposure);
    let map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, &truth8),
        nv_flip::FlipImageRgb8::with_data(w, h, &image8),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let heat = map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    Ok(ViewMeasure {
        width: w,
        height: h,
        indirect: pair(&images.indirect, &truth_irr)?,
        final_image: pair(&images.final_rgb, &truth_final)?,
        truth_noise: gt.noise.indirect,
        spp: gt.spp,
        truth_seconds: gt.seconds,
        render_ms: images.render_ms,
        image: rgba(image8),
        truth: rgba(truth8),
        heat: rgba(heat),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_measure_size_keeps_the_aspect_and_the_longer_side() {
        assert_eq!(measure_size(1280, 720, 128), (128, 72));
        assert_eq!(measure_size(720, 1280, 128), (72, 128));
        assert_eq!(measure_size(4000, 10, 64), (64, 8));
        assert_eq!(measure_size(0, 0, 64), (64, 64));
    }
}
