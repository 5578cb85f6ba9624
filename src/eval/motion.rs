//! Error in motion: the figures of a run of frames against the per-frame truth
//! (`reference groundtruth --path`), for what keeps history across frames.
//!
//! - **Error without the truth's noise.** A path-traced truth at S samples has its own
//!   variance σ², estimated from its two halves (`GtNoise`). E[(I − G)²] = (I − T)² + σ²
//!   for a renderer I, a truth estimate G and the true image T, so the renderer's own
//!   relative RMSE is √(max(0, e² − σ²)) with e and σ relative to the same RMS of G.
//! - **Flicker.** RMS over pixels of ((I_k − I_{k−1}) − (G_k − G_{k−1})) / mean(G),
//!   averaged over k ≥ 1: the change between frames that the truth does not have. The
//!   truth against itself is 0; a renderer that does not move while the truth does scores
//!   the truth's own change.
//! - **Lag.** After a light jump at frame k, the frames until the error is back within
//!   1.1× its value before the jump (`None`: never within the run) — or within 1.1× the
//!   error of a renderer with no history at frame k, when that is larger: the new light
//!   can be harder (or easier) for the technique itself, and a renderer without history
//!   must not read as lagging because its error in the new light is 15 % higher.

/// Relative RMSE with the truth's relative noise `noise` (its relative RMS error, as
/// `GtNoise` gives it) removed in quadrature; `rel_rmse` as measured against the noisy
/// truth. Guard: a measured error below the noise (the renderer better than the truth can
/// tell) is 0, not the square root of a negative number.
pub fn without_truth_noise(rel_rmse: f64, noise: f64) -> f64 {
    (rel_rmse * rel_rmse - noise * noise).max(0.0).sqrt()
}

/// Flicker of `test` against `truth`, both a frame sequence of images with `channels`
/// values per pixel, over the pixels of `mask` (length = pixels). NaN for fewer than two
/// frames or an empty mask.
pub fn flicker(test: &[Vec<f32>], truth: &[Vec<f32>], channels: usize, mask: &[bool]) -> f64 {
    assert_eq!(test.len(), truth.len(), "one truth per frame");
    if test.len() < 2 {
        return f64::NAN;
    }
    let mut sum = 0.0;
    for k in 1..test.len() {
        let (i0, i1, g0, g1) = (&test[k - 1], &test[k], &truth[k - 1], &truth[k]);
        let (mut sq, mut level, mut n) = (0.0f64, 0.0f64, 0usize);
        for (p, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
            for c in 0..channels {
                let j = p * channels + c;
                let d = (i1[j] - i0[j]) as f64 - (g1[j] - g0[j]) as f64;
                sq += d * d;
                level += 0.5 * (g0[j] + g1[j]) as f64;
                n += 1;
            }
        }
        // Guard: a black truth (no light anywhere in the mask) has no relative flicker.
        if n == 0 || level <= 0.0 {
            return f64::NAN;
        }
        sum += (sq / n as f64).sqrt() / (level / n as f64);
    }
    sum / (test.len() - 1) as f64
}

/// Frames after the jump at `jump` until `errors[i]` is within 1.1× the larger of the
/// error of the frame before it and `fresh`, the error at frame `jump` of a renderer
/// without history (0 to compare with the frame before only); `None` when it never is
/// within the run (or there is no frame before).
pub fn lag(errors: &[f64], jump: usize, fresh: f64) -> Option<usize> {
    let before = *errors.get(jump.checked_sub(1)?)?;
    let settled = before.max(fresh);
    errors[jump..].iter().position(|&e| e <= 1.1 * settled)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame of `n` pixels, grey, with value `v(p)`.
    fn frame(n: usize, v: impl Fn(usize) -> f32) -> Vec<f32> {
        (0..n).map(v).collect()
    }

    #[test]
    fn the_truth_does_not_flicker_against_itself_and_a_still_image_does() {
        let n = 64;
        let mask = vec![true; n];
        // A truth that moves: a ramp sliding by one pixel a frame.
        let truth: Vec<Vec<f32>> = (0..6)
            .map(|k| frame(n, |p| 1.0 + ((p + k) % n) as f32 / n as f32))
            .collect();
        assert_eq!(flicker(&truth, &truth, 1, &mask), 0.0);
        // A renderer that shows the first frame throughout: its flicker is the truth's own
        // change between frames.
        let still: Vec<Vec<f32>> = (0..6).map(|_| truth[0].clone()).collect();
        let f = flicker(&still, &truth, 1, &mask);
        assert!(f > 0.05, "{f}");
        // A renderer that tracks the truth with a constant bias does not flicker.
        let biased: Vec<Vec<f32>> = truth
            .iter()
            .map(|t| t.iter().map(|x| x * 1.2).collect())
            .collect();
        let b = flicker(&biased, &truth, 1, &mask);
        assert!(b < f && b < 0.3 * f, "{b} against {f}");
        // Noise that changes every frame flickers.
        let noisy: Vec<Vec<f32>> = truth
            .iter()
            .enumerate()
            .map(|(k, t)| {
                t.iter()
                    .enumerate()
                    .map(|(p, x)| x + if (p + k) % 2 == 0 { 0.1 } else { -0.1 })
                    .collect()
            })
            .collect();
        assert!(flicker(&noisy, &truth, 1, &mask) > 0.1);
        // Guards: one frame, an empty mask, a black truth.
        assert!(flicker(&truth[..1], &truth[..1], 1, &mask).is_nan());
        assert!(flicker(&truth, &truth, 1, &vec![false; n]).is_nan());
        let black = vec![vec![0.0; n]; 2];
        assert!(flicker(&black, &black, 1, &mask).is_nan());
    }

    #[test]
    fn lag_counts_the_frames_until_the_error_recovers() {
        // Error 0.1 before the jump at frame 3, 0.5 at it, halving each frame.
        let e = [0.1, 0.1, 0.1, 0.5, 0.25, 0.125, 0.105, 0.1];
        assert_eq!(lag(&e, 3, 0.0), Some(3));
        // History that never lets go of the old light: never back.
        let frozen = [0.1, 0.1, 0.5, 0.5, 0.5, 0.5];
        assert_eq!(lag(&frozen, 2, 0.0), None);
        assert_eq!(lag(&frozen, 2, 0.12), None);
        // An error that does not rise: no lag.
        assert_eq!(lag(&[0.1, 0.1, 0.1], 1, 0.0), Some(0));
        // A light the technique itself handles worse: a renderer without history (its
        // error at the jump is the fresh one) has no lag; one whose history recovers
        // towards it has the frames it takes.
        let harder = [0.1, 0.1, 0.13, 0.13, 0.13];
        assert_eq!(lag(&harder, 2, 0.0), None);
        assert_eq!(lag(&harder, 2, 0.13), Some(0));
        assert_eq!(lag(&[0.1, 0.1, 0.4, 0.2, 0.14], 2, 0.13), Some(2));
        // No frame before the jump.
        assert_eq!(lag(&[0.3, 0.1], 0, 0.0), None);
    }

    #[test]
    fn the_truths_noise_comes_off_in_quadrature() {
        assert!((without_truth_noise(0.05, 0.03) - 0.04).abs() < 1e-12);
        assert_eq!(without_truth_noise(0.02, 0.03), 0.0, "below the noise");
        assert_eq!(without_truth_noise(0.1, 0.0), 0.1);
    }
}
