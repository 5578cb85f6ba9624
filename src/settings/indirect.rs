//! The indirect light's settings (thesis §3.3-3.4 and the techniques beyond it;
//! passes/indirect.rs, passes/flux_sampling.rs, passes/temporal.rs).

use crate::shared;

/// Largest `--fallback-window`: 17² = 289 texels summed per fallback gather, more than
/// the default 200 samples (the gain levels off by W = 6, docs/results.md, run G).
pub const MAX_FALLBACK_WINDOW: u32 = 8;

/// How the Eq. 3 samples are weighted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
pub enum Weights {
    /// The thesis (and Dachsbacher & Stamminger 2005): ξ1², normalized so a constant
    /// irradiance over the disc is summed exactly.
    Thesis,
    /// ξ1, the inverse of the pattern's density: an unbiased estimate of the disc's sum.
    Unbiased,
}

crate::setting_enum! {
    /// Visibility of the pixel lights (beyond the thesis, which has none, so
    /// light leaks through objects).
    pub enum Visibility {
        /// No visibility (the thesis, Eq. 1).
        #[default]
        Off,
        /// March the segment from the pixel light to the receiver through the RSM: a point of
        /// it that lies behind the surface the light sees there (by less than the thickness)
        /// is inside an object, and the pixel light is hidden.
        Rsm,
        /// As `Rsm`, and the point must also lie behind the surface the camera sees at its
        /// pixel (the G-buffer): air hidden from the light is mostly visible to the camera.
        RsmCamera,
    }
}

/// What the interpolation does for a pixel none of whose four low-res samples is usable.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
pub enum Fallback {
    /// The thesis: the full gather at that pixel.
    Gather,
    /// Interpolate from samples gathered at 1/2 resolution only where pixels failed, then
    /// gather each remaining pixel and average it with its neighbours' gathers on the same
    /// surface (`indirect_hier.glsl`); the full gather only where neither level serves.
    Hierarchical,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct IndirectSettings {
    pub enabled: bool,
    /// Eq. 3 samples per gather (1..=1024).
    pub samples: u32,
    /// r_max of Eq. 3 in RSM texture units (fraction of the map's width).
    pub radius: f32,
    /// Pixels per low-resolution sample along each axis (1, 2, 4, 8, 16).
    pub scale: u32,
    pub interpolation: bool,
    /// Interpolation: a low-res sample is near when within this many low-res spacings of
    /// the pixel (a spacing = `scale` pixel footprints at the pixel's distance).
    pub position_threshold: f32,
    /// Interpolation: largest angle between the pixel's and the sample's normals (degrees).
    pub normal_threshold_deg: f32,
    pub weights: Weights,
    /// Multiplier of the indirect term in the composite.
    pub intensity: f32,
    pub visibility: Visibility,
    /// Points tested along each pixel light's segment (`Visibility::Rsm`).
    pub visibility_steps: u32,
    /// How far behind the light's visible surface a point still counts as inside the
    /// object, as a fraction of the scene's bounding-box diagonal.
    pub visibility_thickness: f32,
    /// Visibility tests per receiver: 0 tests every sample; K > 0 tests K samples drawn
    /// from the receiver's samples in proportion to their unshadowed irradiance
    /// (resampled importance sampling, shaders/indirect_resample.glsl).
    pub visibility_samples: u32,
    /// Temporal reuse of the visibility reservoirs (`--reservoir-history H`, with
    /// `visibility_samples`, `accumulate` and the interpolation; shaders/indirect_resample.glsl):
    /// each low-res sample's reservoirs take in the reservoirs its surface point had in the
    /// previous frame, which stand for up to H − 1 frames of candidates; 0 = off (each
    /// frame's reservoirs see that frame's samples only).
    pub reservoir_history: u32,
    /// Rotate (and radially jitter within its strata) the Eq. 3 pattern per pixel from a
    /// 4×4 interleave, so neighbouring samples see different pixel lights.
    pub rotate: bool,
    /// Joint bilateral filter (position, normal) over the low-resolution samples before
    /// the interpolation (only with interpolation on).
    pub denoise: bool,
    /// Which low-res samples the interpolation accepts by position.
    pub interp_test: InterpTest,
    /// Pixels the four nearest samples cannot serve (`--fallback`).
    pub fallback: Fallback,
    /// Eq. 3 samples of every fallback gather (`--fallback-samples`; 0 = `samples`): its
    /// own pattern of this many samples, stratified like the low-res gather's, after that
    /// one in the pattern buffer.
    pub fallback_samples: u32,
    /// The fallback gathers sum the (2W + 1)² RSM texels around the receiver's projection
    /// exactly and sample only outside them (`--fallback-window W`, 0 = off; spot lights'
    /// single map only: cube faces and `--flux-samples`' MIS gathers ignore it).
    pub fallback_window: u32,
    /// Temporal accumulation (`--accumulate N`, passes/temporal.rs): the most frames
    /// averaged per pixel; 0 = off (each frame stands alone, the thesis).
    pub accumulate: u32,
    /// The history's temporal gradient (`--gradient-strata S`, passes/gradient.rs, with
    /// `accumulate` and the interpolation): one low-res sample per S×S is gathered again
    /// against each new light, and the history is dropped where its light changed; 0 = off
    /// (history rejected only where another surface is seen).
    pub gradient_strata: u32,
    /// The history fill (`--fallback-history R`, with `accumulate` and the
    /// interpolation; passes/temporal.rs): a pixel the interpolation cannot serve takes its
    /// valid history instead of a fallback gather, and gathers again every R-th frame;
    /// 0 = off (every such pixel gathers every frame).
    pub fallback_history: u32,
    /// Flux importance sampling (`--flux-samples M`, passes/flux_sampling.rs): RSM texels
    /// drawn over the whole map in proportion to their flux, per receiver, combined with
    /// the Eq. 3 disc by multiple importance sampling; 0 = off (the disc alone, the thesis).
    pub flux_samples: u32,
    /// How the flux samples and the disc's are combined (`--flux-combine`).
    pub flux_combine: FluxCombine,
}

crate::setting_enum! {
    /// How `--flux-samples` combines with the Eq. 3 disc (indirect_common.glsl,
    /// `gather_*_mis`).
    pub enum FluxCombine {
        /// Multiple importance sampling, the balance heuristic over the whole map: both
        /// techniques estimate every texel.
        #[default]
        Balance,
        /// The disc owns the texels within r_max of the receiver's projection, the flux
        /// samples the rest (a flux sample inside the disc is dropped before any work): the
        /// disc's estimate is exactly the one without flux samples, and the flux adds only
        /// what the disc cannot reach.
        Outside,
    }
}

crate::setting_enum! {
    /// The interpolation's position test (`--interp-test`).
    pub enum InterpTest {
        /// Within `position_threshold` low-res spacings (the thesis).
        #[default]
        Distance,
        /// On the pixel's tangent plane (within half that), within that widened by 1/cos of
        /// the angle to the view ray (at most 4×), and a pixel whose accepted samples carry
        /// less than half its bilinear weight goes to the fallback: walls seen at grazing
        /// angles keep all four samples instead of one column (no streaks), creases still
        /// fall back.
        Plane,
    }
}

impl Default for IndirectSettings {
    fn default() -> Self {
        IndirectSettings {
            enabled: true,
            samples: 200,
            radius: 1.0,
            scale: 8,
            interpolation: true,
            position_threshold: 2.0,
            normal_threshold_deg: 25.0,
            weights: Weights::Unbiased,
            intensity: 1.0,
            // Measured on the bench fronts (docs/results.md, "Beyond the thesis"; 256², six
            // scenes, techniques-off in the same runs). Visibility and the denoise pay for
            // themselves in error. The rotation and the plane test do not lower the RMSE at
            // 200 samples and cost 5-25 % of the frame on lavapipe, but without them the
            // indirect view shows the fixed pattern's 8×8 blocks and the distance test's
            // streaks on grazing walls again (docs/strip-default.png; no error metric asks
            // for either), and at 25-100 samples the rotated rows are 15-43 % lower. The
            // hierarchical fallback (2x2 blocks, then each pixel's gather averaged over its
            // neighbours; shared.h, HIER_BLOCK0) has 0.2-3.1 points less indirect RMSE than
            // the full gather on the six bench scenes at 256², FLIP within 0.0002, and
            // costs 0.6x its fallback time at 512² (docs/results.md, run E).
            visibility: Visibility::RsmCamera,
            visibility_steps: 8,
            visibility_thickness: 0.3,
            visibility_samples: 0,
            reservoir_history: 0,
            rotate: true,
            denoise: true,
            interp_test: InterpTest::Plane,
            fallback: Fallback::Hierarchical,
            fallback_samples: 0,
            fallback_window: 0,
            accumulate: 0,
            gradient_strata: 3,
            fallback_history: 4,
            flux_samples: 0,
            flux_combine: FluxCombine::Balance,
        }
    }
}

impl IndirectSettings {
    /// The low-resolution grid's step in pixels (1 without the interpolation: the gather
    /// runs at every pixel).
    pub fn lowres_scale(&self) -> u32 {
        if self.interpolation {
            self.scale
        } else {
            1
        }
    }

    /// Whether the history's temporal gradient runs: with accumulation and the
    /// interpolation (it re-gathers low-res samples), `gradient_strata` > 0.
    pub fn gradient_runs(&self) -> bool {
        self.accumulate > 0 && self.interpolation && self.gradient_strata > 0
    }

    /// Whether failed pixels take their history (`fallback_history` > 0, with
    /// accumulation and the interpolation).
    pub fn history_fill_runs(&self) -> bool {
        self.accumulate > 0 && self.interpolation && self.fallback_history > 0
    }

    /// Eq. 3 samples per fallback gather (`fallback_samples`, or `samples` when 0).
    pub fn fallback_sample_count(&self) -> u32 {
        match self.fallback_samples {
            0 => self.samples,
            n => n,
        }
    }

    /// `--visibility-samples` acts: the gathers resample their visibility tests
    /// (shaders/indirect_resample.glsl; its lane is 0 without visibility).
    pub fn resampled_visibility(&self) -> bool {
        self.visibility_samples > 0 && self.visibility != Visibility::Off
    }

    /// `--reservoir-history` acts: the low-res gather's reservoirs are kept from frame to
    /// frame (resampled visibility, with accumulation's history geometry and the
    /// interpolation's low-res grid).
    pub fn temporal_reservoirs(&self) -> bool {
        self.reservoir_history > 0 && self.reservoirs_can_persist()
    }

    /// What `--reservoir-history` needs to act: resampled visibility, accumulation (the
    /// history's geometry and the previous camera) and the interpolation (the low-res grid).
    pub fn reservoirs_can_persist(&self) -> bool {
        self.resampled_visibility() && self.accumulate > 0 && self.interpolation
    }

    /// The thesis' gather, interpolation and fallback: every technique beyond it off.
    pub fn without_techniques(self) -> IndirectSettings {
        IndirectSettings {
            visibility: Visibility::Off,
            rotate: false,
            denoise: false,
            interp_test: InterpTest::Distance,
            fallback: Fallback::Gather,
            fallback_samples: 0,
            fallback_window: 0,
            accumulate: 0,
            gradient_strata: 0,
            fallback_history: 0,
            flux_samples: 0,
            visibility_samples: 0,
            reservoir_history: 0,
            ..self
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if !(1..=shared::MAX_RSM_SAMPLES).contains(&self.samples) {
            return Err(format!(
                "RSM samples = {} is outside 1..={}",
                self.samples,
                shared::MAX_RSM_SAMPLES
            ));
        }
        if self.fallback_samples > shared::MAX_RSM_SAMPLES {
            return Err(format!(
                "fallback samples = {} is outside 1..={} (0 = the RSM samples)",
                self.fallback_samples,
                shared::MAX_RSM_SAMPLES
            ));
        }
        if self.fallback_window > MAX_FALLBACK_WINDOW {
            return Err(format!(
                "fallback window = {} is outside 0..={MAX_FALLBACK_WINDOW} (texels each side)",
                self.fallback_window
            ));
        }
        if !(self.radius.is_finite() && self.radius > 0.0 && self.radius <= 1.5) {
            return Err(format!(
                "RSM radius = {} must be in (0, 1.5] (RSM texture units)",
                self.radius
            ));
        }
        if ![1, 2, 4, 8, 16].contains(&self.scale) {
            return Err(format!(
                "indirect scale 1/{} must be one of 1, 1/2, 1/4, 1/8, 1/16",
                self.scale
            ));
        }
        if !(self.position_threshold.is_finite() && self.position_threshold > 0.0) {
            return Err(format!(
                "position threshold = {} must be positive",
                self.position_threshold
            ));
        }
        if !(self.normal_threshold_deg.is_finite()
            && (0.0..=180.0).contains(&self.normal_threshold_deg))
        {
            return Err(format!(
                "normal threshold = {}° must be in [0, 180]",
                self.normal_threshold_deg
            ));
        }
        if !(1..=shared::MAX_VISIBILITY_STEPS).contains(&self.visibility_steps) {
            return Err(format!(
                "visibility steps = {} is outside 1..={}",
                self.visibility_steps,
                shared::MAX_VISIBILITY_STEPS
            ));
        }
        if !(self.visibility_thickness.is_finite()
            && self.visibility_thickness > 0.0
            && self.visibility_thickness <= 1.0)
        {
            return Err(format!(
                "visibility thickness = {} must be in (0, 1] (fraction of the scene diagonal)",
                self.visibility_thickness
            ));
        }
        if self.visibility_samples > shared::MAX_VISIBILITY_SAMPLES {
            return Err(format!(
                "visibility samples = {} is outside 0..={}",
                self.visibility_samples,
                shared::MAX_VISIBILITY_SAMPLES
            ));
        }
        if self.reservoir_history > shared::MAX_RESERVOIR_HISTORY {
            return Err(format!(
                "reservoir history = {} is outside 0..={} frames",
                self.reservoir_history,
                shared::MAX_RESERVOIR_HISTORY
            ));
        }
        validate_accumulate(self.accumulate, self.rotate)?;
        validate_flux_samples(self.flux_samples, self.weights)?;
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(format!(
                "indirect intensity = {} must be >= 0",
                self.intensity
            ));
        }
        Ok(())
    }
}

/// `--accumulate N`: 0 (off) or 1..=MAX_ACCUMULATE frames.
pub fn validate_accumulate(frames: u32, rotate: bool) -> Result<(), String> {
    if frames > shared::MAX_ACCUMULATE {
        return Err(format!(
            "--accumulate {frames}: at most {} frames are averaged",
            shared::MAX_ACCUMULATE
        ));
    }
    if frames > 0 && !rotate {
        return Err(format!(
            "--accumulate {frames} needs --rotate true: the pattern must change from frame \
             to frame for the average to converge"
        ));
    }
    Ok(())
}

/// `--flux-samples M`: 0 (off) or 1..=MAX_RSM_SAMPLES, with the unbiased disc weights
/// (the MIS weights replace the pattern's; the thesis' ξ1² has no density to combine).
pub fn validate_flux_samples(samples: u32, weights: Weights) -> Result<(), String> {
    if samples > shared::MAX_RSM_SAMPLES {
        return Err(format!(
            "--flux-samples {samples}: at most {} per receiver",
            shared::MAX_RSM_SAMPLES
        ));
    }
    if samples > 0 && weights != Weights::Unbiased {
        return Err(format!(
            "--flux-samples {samples} needs --rsm-weights unbiased: multiple importance sampling \
             combines sample densities, and the thesis' xi1^2 weights are not one"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_flux_sample_settings_are_refused() {
        assert!(validate_flux_samples(0, Weights::Thesis).is_ok());
        assert!(validate_flux_samples(64, Weights::Unbiased).is_ok());
        let e = validate_flux_samples(2000, Weights::Unbiased).unwrap_err();
        assert!(e.contains("at most 1024"), "{e}");
        let e = validate_flux_samples(64, Weights::Thesis).unwrap_err();
        assert!(e.contains("needs --rsm-weights unbiased"), "{e}");
    }
}
