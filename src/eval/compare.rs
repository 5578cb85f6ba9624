//! Image error metrics (RMSE, PSNR, MAE, relative RMSE, max abs) between a test image and a
//! reference, optionally restricted to a mask, plus the image I/O the comparison needs.
//!
//! Conventions: images are per-pixel values, row-major, `channels` (1 or 3) interleaved
//! values per pixel. `a` is the image under test, `b` the reference. All sums are in f64.

use anyhow::Result;
use std::fmt;
use std::path::Path;

/// Error of image `a` against reference `b`, over the pixels inside the mask.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    /// √(mean over all compared channel values of (a − b)²).
    pub rmse: f64,
    /// 20·log10(peak / rmse) with peak = max(1.0, largest compared value of b), so
    /// images in [0, 1] use the usual peak of 1 and HDR references their own maximum.
    /// +∞ when rmse = 0 (printed as "inf"; serialized by serde_json as null).
    pub psnr_db: f64,
    /// Mean of |a − b| over all compared channel values.
    pub mae: f64,
    /// rmse / rms(b); equals rmse when rms(b) = 0 (an all-black reference).
    pub rel_rmse: f64,
    /// Number of pixels compared (inside the mask).
    pub pixels: usize,
    /// Largest |a − b| over the compared channel values.
    pub max_abs: f64,
}

impl fmt::Display for ErrorStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let psnr = if self.psnr_db.is_infinite() {
            "inf".to_string()
        } else {
            format!("{:.2}", self.psnr_db)
        };
        write!(
            f,
            "pixels {}  RMSE {:.6}  PSNR {} dB  MAE {:.6}  rel RMSE {:.6}  max abs {:.6}",
            self.pixels, self.rmse, psnr, self.mae, self.rel_rmse, self.max_abs
        )
    }
}

/// Compare `a` (under test) against `b` (reference), `channels` values per pixel (1 or 3),
/// over the pixels where `mask` is true (all pixels when None).
///
/// Errors: channels not 1 or 3, length mismatch, lengths not a multiple of `channels`,
/// empty images, a mask whose length is not the pixel count, a mask selecting no pixel, and
/// a non-finite value in a compared pixel of either image (the message names the first such
/// pixel index; masked-out pixels are not checked).
pub fn compare(
    a: &[f32],
    b: &[f32],
    channels: usize,
    mask: Option<&[bool]>,
) -> Result<ErrorStats, String> {
    if channels != 1 && channels != 3 {
        return Err(format!("channels = {channels}: only 1 or 3 are supported"));
    }
    if a.len() != b.len() {
        return Err(format!(
            "length mismatch: image A has {} values, image B has {}",
            a.len(),
            b.len()
        ));
    }
    if a.is_empty() {
        return Err("the images are empty".to_string());
    }
    if !a.len().is_multiple_of(channels) {
        return Err(format!(
            "{} values is not a whole number of {channels}-channel pixels",
            a.len()
        ));
    }
    let pixels = a.len() / channels;
    if let Some(m) = mask {
        if m.len() != pixels {
            return Err(format!(
                "mask has {} pixels, the images have {pixels}",
                m.len()
            ));
        }
        if !m.iter().any(|&inside| inside) {
            return Err("the mask selects no pixels".to_string());
        }
    }

    let (mut sq, mut abs, mut max_abs, mut b_sq, mut b_max) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, f64::NEG_INFINITY);
    let mut count = 0usize;
    for (px, (pa, pb)) in a
        .chunks_exact(channels)
        .zip(b.chunks_exact(channels))
        .enumerate()
    {
        if mask.is_some_and(|m| !m[px]) {
            continue;
        }
        for (name, vals) in [("A", pa), ("B", pb)] {
            if let Some((c, v)) = vals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(format!(
                    "image {name}: non-finite value {v} at pixel {px} (channel {c})"
                ));
            }
        }
        count += 1;
        for (&x, &y) in pa.iter().zip(pb) {
            let (x, y) = (x as f64, y as f64);
            let d = (x - y).abs();
            sq += d * d;
            abs += d;
            max_abs = max_abs.max(d);
            b_sq += y * y;
            b_max = b_max.max(y);
        }
    }
    let n = (count * channels) as f64;
    let rmse = (sq / n).sqrt();
    let peak = b_max.max(1.0);
    let psnr_db = if rmse == 0.0 {
        f64::INFINITY
    } else {
        20.0 * (peak / rmse).log10()
    };
    let rms_b = (b_sq / n).sqrt();
    let rel_rmse = if rms_b > 0.0 { rmse / rms_b } else { rmse };
    Ok(ErrorStats {
        rmse,
        psnr_db,
        mae: abs / n,
        rel_rmse,
        pixels: count,
        max_abs,
    })
}

/// Read an image as linear RGB: (width, height, channels = 3, values). EXR is taken as
/// linear, PNG (and other 8-bit formats) is decoded from sRGB to linear
/// (`output::read_linear_rgb`).
pub fn read_image_channels(path: &Path) -> Result<(u32, u32, usize, Vec<f32>)> {
    let (w, h, rgb) = crate::output::read_linear_rgb(path)?;
    Ok((w, h, 3, rgb))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::{read_mask, write_ao_images};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * (1.0 + b.abs())
    }

    #[test]
    fn compare_known_values_one_channel() {
        let b = [0.0f32, 0.5, 1.0, 0.5];
        let a = [0.0f32, 0.75, 0.5, 0.5];
        let s = compare(&a, &b, 1, None).unwrap();
        // Differences 0, 0.25, 0.5, 0 → MSE = (0.0625 + 0.25)/4.
        let rmse = (0.3125f64 / 4.0).sqrt();
        assert!(close(s.rmse, rmse), "{s:?}");
        assert!(close(s.mae, 0.75 / 4.0));
        assert!(close(s.max_abs, 0.5));
        assert!(close(s.psnr_db, 20.0 * (1.0 / rmse).log10()));
        let rms_b = (1.5f64 / 4.0).sqrt();
        assert!(close(s.rel_rmse, rmse / rms_b));
        assert_eq!(s.pixels, 4);
    }

    #[test]
    fn compare_three_channels_and_hdr_peak() {
        // Two RGB pixels; reference peak 4 > 1 so PSNR uses 4.
        let b = [4.0f32, 0.0, 0.0, 1.0, 1.0, 1.0];
        let a = [3.0f32, 0.0, 0.0, 1.0, 1.0, 1.0];
        let s = compare(&a, &b, 3, None).unwrap();
        let rmse = (1.0f64 / 6.0).sqrt();
        assert!(close(s.rmse, rmse));
        assert!(close(s.psnr_db, 20.0 * (4.0 / rmse).log10()));
        assert!(close(s.mae, 1.0 / 6.0));
        assert_eq!(s.pixels, 2);
    }

    #[test]
    fn compare_identical_and_black_reference() {
        let x = [0.2f32, 0.4, 0.6];
        let s = compare(&x, &x, 1, None).unwrap();
        assert_eq!(s.rmse, 0.0);
        assert_eq!(s.psnr_db, f64::INFINITY);
        assert_eq!(s.rel_rmse, 0.0);
        assert!(s.to_string().contains("PSNR inf dB"), "{s}");
        // All-black reference: rel_rmse falls back to rmse (no NaN).
        let zero = [0.0f32; 3];
        let s = compare(&x, &zero, 1, None).unwrap();
        assert!(s.rel_rmse.is_finite());
        assert_eq!(s.rel_rmse, s.rmse);
        // Both black: everything zero, PSNR inf, no NaN.
        let s = compare(&zero, &zero, 1, None).unwrap();
        assert_eq!((s.rmse, s.rel_rmse, s.psnr_db), (0.0, 0.0, f64::INFINITY));
    }

    #[test]
    fn compare_with_mask() {
        let b = [0.0f32, 0.0, 0.0, 0.0];
        let a = [1.0f32, 0.5, f32::NAN, 0.0];
        // The NaN pixel and the big error are masked out.
        let mask = [false, true, false, true];
        let s = compare(&a, &b, 1, Some(&mask)).unwrap();
        assert_eq!(s.pixels, 2);
        assert!(close(s.rmse, (0.25f64 / 2.0).sqrt()));
        assert!(close(s.mae, 0.25));
        assert!(close(s.max_abs, 0.5));
        // RGB with a per-pixel mask.
        let b3 = [0.0f32; 6];
        let a3 = [1.0f32, 1.0, 1.0, 0.1, 0.2, 0.3];
        let s = compare(&a3, &b3, 3, Some(&[false, true])).unwrap();
        assert_eq!(s.pixels, 1);
        assert!(close(s.max_abs, 0.3f32 as f64));
    }

    #[test]
    fn compare_error_messages() {
        let e = compare(&[0.0; 4], &[0.0; 3], 1, None).unwrap_err();
        assert!(
            e.contains("length mismatch") && e.contains('4') && e.contains('3'),
            "{e}"
        );
        let e = compare(&[], &[], 1, None).unwrap_err();
        assert!(e.contains("empty"), "{e}");
        let e = compare(&[0.0; 4], &[0.0; 4], 2, None).unwrap_err();
        assert!(e.contains("channels"), "{e}");
        let e = compare(&[0.0; 4], &[0.0; 4], 3, None).unwrap_err();
        assert!(e.contains("whole number"), "{e}");
        let e = compare(&[0.0; 4], &[0.0; 4], 1, Some(&[true; 3])).unwrap_err();
        assert!(e.contains("mask has 3 pixels") && e.contains('4'), "{e}");
        let e = compare(&[0.0; 4], &[0.0; 4], 1, Some(&[false; 4])).unwrap_err();
        assert!(e.contains("selects no pixels"), "{e}");
        let e = compare(&[0.0, 0.0, f32::INFINITY, f32::NAN], &[0.0; 4], 1, None).unwrap_err();
        assert!(e.contains("image A") && e.contains("pixel 2"), "{e}");
        let b = [0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN];
        let e = compare(&[0.0; 6], &b, 3, None).unwrap_err();
        assert!(
            e.contains("image B") && e.contains("pixel 1") && e.contains("channel 2"),
            "{e}"
        );
    }

    #[test]
    fn compare_ao_image_roundtrip_and_mask() {
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (4u32, 3u32);
        let ao: Vec<f32> = (0..w * h).map(|k| k as f32 / 11.0).collect();

        // EXR: linear, exact.
        let exr = dir.path().join("ao.EXR");
        write_ao_images(&exr, w, h, &ao).unwrap();
        let (rw, rh, ch, rgb) = read_image_channels(&exr).unwrap();
        assert_eq!((rw, rh, ch), (w, h, 3));
        for (k, p) in rgb.chunks_exact(3).enumerate() {
            assert_eq!(p, [ao[k]; 3]);
        }

        // PNG: 8-bit grey, linear encoding (value·255), not sRGB.
        let png = dir.path().join("ao.png");
        write_ao_images(&png, w, h, &ao).unwrap();
        let img = image::open(&png).unwrap().into_luma8();
        for (k, p) in img.pixels().enumerate() {
            assert_eq!(p.0[0], (ao[k] * 255.0).round() as u8);
        }
        assert!(write_ao_images(&png, w, h + 1, &ao).is_err());

        // The PNG used as a mask: inside where AO > 0.5.
        let mask = read_mask(&png, w, h).unwrap();
        for (k, &m) in mask.iter().enumerate() {
            assert_eq!(m, (ao[k] * 255.0).round() / 255.0 > 0.5, "pixel {k}");
        }
        let e = read_mask(&png, w + 1, h).unwrap_err().to_string();
        assert!(e.contains("4x3") && e.contains("5x3"), "{e}");
        assert!(read_mask(&dir.path().join("missing.png"), w, h).is_err());
    }
}
