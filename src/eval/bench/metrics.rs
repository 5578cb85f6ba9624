//! Error of a bench row against its references: RMSE, relative RMSE, PSNR and MAE
//! (`compare::compare`, over the geometry mask) and NVIDIA FLIP (the `nv-flip` crate) of
//! the tone-mapped sRGB final image.

use anyhow::Result;

/// RMSE-family errors of one image against its reference.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Errors {
    #[serde(deserialize_with = "f64_or_nan")]
    pub rmse: f64,
    /// RMSE / RMS of the reference.
    #[serde(deserialize_with = "f64_or_nan")]
    pub rel_rmse: f64,
    /// 20·log10(peak / RMSE), peak = max(1, largest reference value); +∞ (JSON null)
    /// for identical images.
    #[serde(deserialize_with = "f64_or_nan")]
    pub psnr_db: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub mae: f64,
}

/// JSON has no NaN or ∞: serde_json writes them as null, read back as NaN.
pub fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// `channels` values per pixel (1 or 3), over the pixels where `mask` is true.
pub fn errors(test: &[f32], reference: &[f32], channels: usize, mask: &[bool]) -> Result<Errors> {
    let e = crate::eval::compare::compare(test, reference, channels, Some(mask))
        .map_err(anyhow::Error::msg)?;
    Ok(Errors {
        rmse: e.rmse,
        rel_rmse: e.rel_rmse,
        psnr_db: e.psnr_db,
        mae: e.mae,
    })
}

/// Linear RGB → sRGB 8-bit RGB with `exposure` and clamping, as the renderer's display
/// image (`output::to_srgb8`).
pub fn tone_map(rgb: &[f32], exposure: f32) -> Vec<u8> {
    let rgba: Vec<f32> = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 1.0])
        .collect();
    crate::output::to_srgb8(&rgba, exposure)
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// Mean FLIP error (0 = identical, 1 = maximal) of the tone-mapped `test` against the
/// tone-mapped `reference` (both linear RGB, `width × height`), averaged over the pixels
/// inside `mask` (FLIP itself sees the whole image, so edges against the background
/// count). Viewing condition: FLIP's default 67 pixels per degree.
pub fn flip_mean(
    test: &[f32],
    reference: &[f32],
    width: u32,
    height: u32,
    exposure: f32,
    mask: &[bool],
) -> f64 {
    flip_means(test, reference, width, height, exposure, &[mask])[0]
}

/// `flip_mean` over several masks from one FLIP map.
pub fn flip_means(
    test: &[f32],
    reference: &[f32],
    width: u32,
    height: u32,
    exposure: f32,
    masks: &[&[bool]],
) -> Vec<f64> {
    let t = nv_flip::FlipImageRgb8::with_data(width, height, &tone_map(test, exposure));
    let r = nv_flip::FlipImageRgb8::with_data(width, height, &tone_map(reference, exposure));
    let map = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    masks
        .iter()
        .map(|mask| {
            let (mut sum, mut n) = (0.0f64, 0usize);
            for (&e, &m) in map.iter().zip(mask.iter()) {
                if m {
                    sum += e as f64;
                    n += 1;
                }
            }
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_is_zero_for_identical_images_and_grows_with_the_difference() {
        let (w, h) = (32u32, 24u32);
        let img: Vec<f32> = (0..w * h)
            .flat_map(|i| {
                let x = (i % w) as f32 / w as f32;
                [x, 0.5 * x, 0.25]
            })
            .collect();
        let mask = vec![true; (w * h) as usize];
        assert_eq!(flip_mean(&img, &img, w, h, 1.0, &mask), 0.0);
        let small: Vec<f32> = img.iter().map(|v| v * 0.95).collect();
        let big: Vec<f32> = img.iter().map(|v| v * 0.5).collect();
        let (a, b) = (
            flip_mean(&small, &img, w, h, 1.0, &mask),
            flip_mean(&big, &img, w, h, 1.0, &mask),
        );
        assert!(a > 0.0 && b > a && b <= 1.0, "{a} {b}");
        let e = errors(&big, &img, 3, &mask).unwrap();
        assert!(e.rel_rmse > 0.4 && e.rel_rmse < 0.6, "{e:?}");
    }
}
