//! The configurations a bench run measures: a base configuration, one-axis-at-a-time
//! variations around it (never the Cartesian product), the thesis' configurations, the
//! `--quick` preset's handful and the rows of the thesis' Table 5.1.

use crate::passes::composite::AoTerm;
use crate::passes::gbuffer::AlbedoFormat;
use crate::passes::indirect::{Fallback, IndirectSettings, InterpTest, Visibility, Weights};
use crate::passes::ssao::{AoResolution, Blur, BlurKernel, SsaoSettings};
use crate::renderer::{Settings, View, WideSpot};

/// One measured configuration: the settings the thesis varies (everything else is the
/// renderer's default).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Config {
    /// Row label: `base`, `rsm-samples=25`, `thesis-200`, `dl+ssao`, …
    pub name: String,
    /// The axis this row varies (`base`, `thesis`, `table` or an [`Axis`] name).
    pub axis: String,
    /// One of the thesis' own configurations (highlighted in the plot).
    pub thesis: bool,
    /// One-bounce indirect light on (off: the thesis' "DL + SSAO" column).
    pub indirect: bool,
    /// Eq. 3 samples per gather.
    pub rsm_samples: u32,
    /// Pixels per low-resolution indirect sample along each axis (1/scale resolution).
    pub indirect_scale: u32,
    pub interpolation: bool,
    #[serde(deserialize_with = "de_weights")]
    pub weights: Weights,
    pub ssao_samples: u32,
    #[serde(deserialize_with = "de_blur")]
    pub blur: Blur,
    /// Shadow map = RSM size (square).
    pub rsm_size: u32,
    /// A spot wider than `WIDE_SPOT_DEG`: cube faces or one map (rows from before the
    /// switch existed were single-map rows of narrow spots: the default reads them).
    #[serde(default)]
    pub wide_spot: WideSpot,
    /// Beyond the thesis (issue 13). Absent in older bench JSON: the values before them
    /// (no visibility, no rotation or denoise, the distance test, UNORM albedo, AO on all;
    /// `wide_spot` above).
    #[serde(default)]
    pub visibility: Visibility,
    #[serde(default = "default_visibility_steps")]
    pub visibility_steps: u32,
    #[serde(default)]
    pub rotate: bool,
    #[serde(default)]
    pub denoise: bool,
    #[serde(default)]
    pub interp_test: InterpTest,
    #[serde(default)]
    pub albedo: AlbedoFormat,
    #[serde(default)]
    pub ao_term: AoTerm,
    /// Pixels the interpolation cannot serve (absent in older bench.json: `gather`, what
    /// those rows ran).
    #[serde(default = "old_fallback")]
    pub fallback: Fallback,
    /// SSAO blur kernel (older bench.json: `2d`).
    #[serde(default = "old_blur_kernel")]
    pub blur_kernel: BlurKernel,
    /// SSAO resolution (older bench.json: `full`).
    #[serde(default = "old_ssao_res")]
    pub ssao_res: AoResolution,
    /// Temporal accumulation: the most frames averaged (0 = off; older bench.json: off).
    /// A row with N > 0 renders N frames before its images are captured, so its errors
    /// are those after about N frames at a static camera.
    #[serde(default)]
    pub accumulate: u32,
    /// Flux importance samples per receiver, on top of `rsm_samples` disc samples (0 = off;
    /// older bench.json: off).
    #[serde(default)]
    pub flux_samples: u32,
    /// How the flux samples combine with the disc's (older bench.json: no flux samples).
    #[serde(default)]
    pub flux_combine: crate::passes::indirect::FluxCombine,
}

fn default_visibility_steps() -> u32 {
    IndirectSettings::default().visibility_steps
}

fn old_fallback() -> Fallback {
    Fallback::Gather
}
fn old_blur_kernel() -> BlurKernel {
    BlurKernel::TwoD
}
fn old_ssao_res() -> AoResolution {
    AoResolution::Full
}

/// `Weights` as serialized ("Thesis" / "Unbiased").
fn de_weights<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Weights, D::Error> {
    use serde::Deserialize;
    match String::deserialize(d)?.as_str() {
        "Thesis" => Ok(Weights::Thesis),
        "Unbiased" => Ok(Weights::Unbiased),
        s => Err(serde::de::Error::custom(format!("unknown weights {s:?}"))),
    }
}

/// `Blur` as serialized ("Box" / "Bilateral").
fn de_blur<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Blur, D::Error> {
    use serde::Deserialize;
    match String::deserialize(d)?.as_str() {
        "Box" => Ok(Blur::Box),
        "Bilateral" => Ok(Blur::Bilateral),
        s => Err(serde::de::Error::custom(format!("unknown blur {s:?}"))),
    }
}

impl Config {
    /// The bench's base: the renderer's defaults (200 samples, 1/8 resolution, SSAO 16
    /// bilateral, interpolation on, unbiased weights) with the given RSM size.
    pub fn base(rsm_size: u32) -> Config {
        let ind = IndirectSettings::default();
        let ssao = SsaoSettings::default();
        let settings = Settings::default();
        Config {
            name: "base".into(),
            axis: "base".into(),
            thesis: false,
            indirect: true,
            rsm_samples: ind.samples,
            indirect_scale: ind.scale,
            interpolation: ind.interpolation,
            weights: ind.weights,
            ssao_samples: ssao.samples,
            blur: ssao.blur,
            rsm_size,
            wide_spot: settings.wide_spot,
            visibility: ind.visibility,
            visibility_steps: ind.visibility_steps,
            rotate: ind.rotate,
            denoise: ind.denoise,
            interp_test: ind.interp_test,
            albedo: settings.albedo,
            ao_term: settings.ao_term,
            fallback: ind.fallback,
            blur_kernel: ssao.blur_kernel,
            ssao_res: ssao.resolution,
            accumulate: ind.accumulate,
            flux_samples: ind.flux_samples,
            flux_combine: ind.flux_combine,
        }
    }

    /// The renderer's defaults before issue 13 ("today" in its comparison): the base with
    /// every technique beyond the thesis off, kept in every sweep so that the new default
    /// is compared with it in the same run.
    pub fn before_13(rsm_size: u32) -> Config {
        Config {
            name: "before-13".into(),
            axis: "before-13".into(),
            ..Config::base(rsm_size).without_techniques()
        }
    }

    /// This configuration with the techniques beyond the thesis off (issue 13).
    pub fn without_techniques(&self) -> Config {
        Config {
            visibility: Visibility::Off,
            rotate: false,
            denoise: false,
            interp_test: InterpTest::Distance,
            albedo: AlbedoFormat::Unorm,
            ao_term: AoTerm::All,
            wide_spot: WideSpot::Single,
            fallback: Fallback::Gather,
            blur_kernel: BlurKernel::TwoD,
            ssao_res: AoResolution::Full,
            accumulate: 0,
            flux_samples: 0,
            ..self.clone()
        }
    }

    /// The parameters that make two rows the same measurement (name and axis excluded).
    fn key(&self) -> impl PartialEq {
        let vis = (self.visibility != Visibility::Off).then_some(self.visibility_steps);
        (
            (
                self.visibility,
                vis,
                self.rotate,
                // The denoise and the interpolation test act only with interpolation.
                self.denoise && self.interpolation,
                if self.interpolation {
                    self.interp_test
                } else {
                    InterpTest::Distance
                },
                self.albedo,
                self.ao_term,
            ),
            self.indirect,
            self.rsm_samples,
            // Without interpolation the gather runs at every pixel whatever the scale.
            if self.interpolation {
                self.indirect_scale
            } else {
                1
            },
            self.interpolation,
            self.weights,
            self.ssao_samples,
            self.blur,
            self.rsm_size,
            self.wide_spot,
            (
                // Without interpolation there is no fallback.
                if self.interpolation {
                    self.fallback
                } else {
                    Fallback::Gather
                },
                self.blur_kernel,
                self.ssao_res,
                self.accumulate,
                self.flux_samples,
                (self.flux_samples > 0).then_some(self.flux_combine),
            ),
        )
    }

    /// Same measurement as `other` (ignoring names).
    pub fn same_as(&self, other: &Config) -> bool {
        self.key() == other.key()
    }

    /// Renderer settings for this configuration at `width × height`.
    pub fn settings(&self, width: u32, height: u32, ambient: f32, exposure: f32) -> Settings {
        Settings {
            width,
            height,
            shadow_map_size: self.rsm_size,
            wide_spot: self.wide_spot,
            ambient,
            exposure,
            ssao: SsaoSettings {
                enabled: true,
                samples: self.ssao_samples,
                blur: self.blur,
                blur_kernel: self.blur_kernel,
                resolution: self.ssao_res,
                ..SsaoSettings::default()
            },
            indirect: IndirectSettings {
                enabled: self.indirect,
                samples: self.rsm_samples,
                scale: self.indirect_scale,
                interpolation: self.interpolation,
                weights: self.weights,
                visibility: self.visibility,
                visibility_steps: self.visibility_steps,
                rotate: self.rotate,
                denoise: self.denoise,
                interp_test: self.interp_test,
                fallback: self.fallback,
                accumulate: self.accumulate,
                flux_samples: self.flux_samples,
                flux_combine: self.flux_combine,
                ..IndirectSettings::default()
            },
            albedo: self.albedo,
            ao_term: self.ao_term,
            view: View::Final,
            // The sweeps measure what every pass costs in a full frame: a static camera
            // would otherwise reuse the RSM after the warm-up frame.
            cache_light: false,
            ..Settings::default()
        }
    }

    /// This configuration with one axis set to `value` (named `axis=value`).
    pub fn with(&self, axis: Axis, value: AxisValue) -> Config {
        let mut c = self.clone();
        match (axis, value) {
            (Axis::RsmSamples, AxisValue::Number(v)) => c.rsm_samples = v,
            (Axis::IndirectRes, AxisValue::Number(v)) => c.indirect_scale = v,
            (Axis::SsaoSamples, AxisValue::Number(v)) => c.ssao_samples = v,
            (Axis::RsmSize, AxisValue::Number(v)) => c.rsm_size = v,
            (Axis::VisibilitySteps, AxisValue::Number(v)) => {
                c.visibility_steps = v;
                if c.visibility == Visibility::Off {
                    c.visibility = Visibility::RsmCamera;
                }
            }
            (Axis::Accumulate, AxisValue::Number(v)) => {
                c.accumulate = v;
                c.rotate |= v > 0;
            }
            // v of the base's RSM samples come from the flux instead of the disc (the same
            // total per receiver); MIS needs the unbiased disc weights.
            (Axis::FluxSamples, AxisValue::Number(v)) => {
                c.flux_samples = v.min(c.rsm_samples.saturating_sub(1));
                c.rsm_samples -= c.flux_samples;
                if v > 0 {
                    c.weights = Weights::Unbiased;
                }
            }
            (Axis::Interpolation, AxisValue::Flag(on)) => c.interpolation = on,
            (Axis::Rotate, AxisValue::Flag(on)) => c.rotate = on,
            (Axis::Denoise, AxisValue::Flag(on)) => c.denoise = on,
            (_, AxisValue::Blur(b)) => c.blur = b,
            (_, AxisValue::Weights(w)) => c.weights = w,
            (_, AxisValue::Visibility(v)) => c.visibility = v,
            (_, AxisValue::InterpTest(t)) => c.interp_test = t,
            (_, AxisValue::Albedo(a)) => c.albedo = a,
            (_, AxisValue::AoTerm(t)) => c.ao_term = t,
            (_, AxisValue::WideSpot(w)) => c.wide_spot = w,
            (_, AxisValue::Fallback(f)) => c.fallback = f,
            (_, AxisValue::BlurKernel(k)) => c.blur_kernel = k,
            (_, AxisValue::SsaoRes(r)) => c.ssao_res = r,
            (axis, value) => unreachable!("{value:?} is not a value of {axis:?}"),
        }
        c.axis = axis.name().into();
        c.name = format!("{}={}", axis.name(), value.label(axis));
        c.thesis = false;
        c
    }
}

/// A swept parameter (`--axes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Axis {
    /// RSM samples per gather: 25, 50, 100, 150, 200, 400, 800.
    RsmSamples,
    /// Indirect resolution: 1/16, 1/8, 1/4, 1/2, 1.
    IndirectRes,
    /// SSAO samples: 4, 8, 16, 32.
    SsaoSamples,
    /// RSM (= shadow map) size: 128, 256, 512.
    RsmSize,
    /// Screen-space interpolation on / off (off = gather at every pixel).
    Interpolation,
    /// SSAO blur: box (thesis) / bilateral.
    Blur,
    /// Eq. 3 sample weights: thesis (ξ1²) / unbiased (ξ1).
    Weights,
    /// Spots wider than 60°: cube faces / one map (the same image for narrower spots).
    WideSpot,
    /// Pixel-light visibility: off / rsm / rsm-camera (issue 13).
    Visibility,
    /// Visibility march steps: 2, 4, 8, 16 (with visibility on).
    VisibilitySteps,
    /// Per-pixel rotation of the Eq. 3 pattern: on / off.
    Rotate,
    /// Joint bilateral denoise of the low-res samples: on / off.
    Denoise,
    /// Interpolation position test: distance (thesis) / plane.
    InterpTest,
    /// G-buffer albedo precision: unorm / srgb / f16.
    Albedo,
    /// Terms the AO darkens: all (thesis) / ambient.
    AoOn,
    /// Fallback for pixels the interpolation cannot serve: gather (thesis) / hierarchical.
    Fallback,
    /// SSAO blur kernel: 2d (16 taps, thesis) / separable (4 + 4).
    BlurKernel,
    /// SSAO resolution: full (thesis) / half (depth-aware upsampling).
    SsaoRes,
    /// Temporal accumulation: 0 (off), 4, 16 frames (errors after that many frames at a
    /// static camera; times per frame).
    Accumulate,
    /// Flux importance sampling: 0 (off), 16, 32, 64 of the base's RSM samples drawn in
    /// proportion to the flux over the whole map instead of from the disc.
    FluxSamples,
}

/// One value of an axis.
#[derive(Clone, Copy, Debug)]
pub enum AxisValue {
    Number(u32),
    Flag(bool),
    Blur(Blur),
    Weights(Weights),
    WideSpot(WideSpot),
    Visibility(Visibility),
    InterpTest(InterpTest),
    Albedo(AlbedoFormat),
    AoTerm(AoTerm),
    Fallback(Fallback),
    BlurKernel(BlurKernel),
    SsaoRes(AoResolution),
}

impl AxisValue {
    fn label(self, axis: Axis) -> String {
        match self {
            AxisValue::Number(v) if axis == Axis::IndirectRes => {
                if v == 1 {
                    "1".into()
                } else {
                    format!("1/{v}")
                }
            }
            AxisValue::Number(v) => v.to_string(),
            AxisValue::Flag(on) => if on { "on" } else { "off" }.into(),
            AxisValue::Blur(Blur::Box) => "box".into(),
            AxisValue::Blur(Blur::Bilateral) => "bilateral".into(),
            AxisValue::Weights(w) => value_name(w),
            AxisValue::Visibility(v) => value_name(v),
            AxisValue::InterpTest(t) => value_name(t),
            AxisValue::Albedo(a) => value_name(a),
            AxisValue::AoTerm(t) => value_name(t),
            AxisValue::WideSpot(w) => value_name(w),
            AxisValue::Fallback(Fallback::Gather) => "gather".into(),
            AxisValue::Fallback(Fallback::Hierarchical) => "hierarchical".into(),
            AxisValue::BlurKernel(BlurKernel::TwoD) => "2d".into(),
            AxisValue::BlurKernel(BlurKernel::Separable) => "separable".into(),
            AxisValue::SsaoRes(AoResolution::Full) => "full".into(),
            AxisValue::SsaoRes(AoResolution::Half) => "half".into(),
        }
    }
}

/// A value's name on the command line (`rsm-camera`, `srgb`, …).
pub(crate) fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

impl Axis {
    pub const ALL: [Axis; 20] = [
        Axis::RsmSamples,
        Axis::IndirectRes,
        Axis::SsaoSamples,
        Axis::RsmSize,
        Axis::Interpolation,
        Axis::Blur,
        Axis::Weights,
        Axis::WideSpot,
        Axis::Visibility,
        Axis::VisibilitySteps,
        Axis::Rotate,
        Axis::Denoise,
        Axis::InterpTest,
        Axis::Albedo,
        Axis::AoOn,
        Axis::Fallback,
        Axis::BlurKernel,
        Axis::SsaoRes,
        Axis::Accumulate,
        Axis::FluxSamples,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Axis::RsmSamples => "rsm-samples",
            Axis::IndirectRes => "indirect-res",
            Axis::SsaoSamples => "ssao-samples",
            Axis::RsmSize => "rsm-size",
            Axis::Interpolation => "interpolation",
            Axis::Blur => "blur",
            Axis::Weights => "weights",
            Axis::WideSpot => "wide-spot",
            Axis::Visibility => "visibility",
            Axis::VisibilitySteps => "visibility-steps",
            Axis::Rotate => "rotate",
            Axis::Denoise => "denoise",
            Axis::InterpTest => "interp-test",
            Axis::Albedo => "albedo",
            Axis::AoOn => "ao-on",
            Axis::Fallback => "fallback",
            Axis::BlurKernel => "blur-kernel",
            Axis::SsaoRes => "ssao-res",
            Axis::Accumulate => "accumulate",
            Axis::FluxSamples => "flux-samples",
        }
    }

    /// The values the sweep visits, in order.
    pub fn values(self) -> Vec<AxisValue> {
        let numbers = |v: &[u32]| v.iter().map(|&n| AxisValue::Number(n)).collect();
        match self {
            Axis::RsmSamples => numbers(&[25, 50, 100, 150, 200, 400, 800]),
            Axis::IndirectRes => numbers(&[16, 8, 4, 2, 1]),
            Axis::SsaoSamples => numbers(&[4, 8, 16, 32]),
            Axis::RsmSize => numbers(&[128, 256, 512]),
            Axis::Interpolation => vec![AxisValue::Flag(true), AxisValue::Flag(false)],
            Axis::Blur => vec![AxisValue::Blur(Blur::Box), AxisValue::Blur(Blur::Bilateral)],
            Axis::Weights => vec![
                AxisValue::Weights(Weights::Thesis),
                AxisValue::Weights(Weights::Unbiased),
            ],
            Axis::WideSpot => vec![
                AxisValue::WideSpot(WideSpot::Cube),
                AxisValue::WideSpot(WideSpot::Single),
            ],
            Axis::Visibility => [Visibility::Off, Visibility::Rsm, Visibility::RsmCamera]
                .map(AxisValue::Visibility)
                .into(),
            Axis::VisibilitySteps => numbers(&[2, 4, 8, 16]),
            Axis::Rotate | Axis::Denoise => vec![AxisValue::Flag(true), AxisValue::Flag(false)],
            Axis::InterpTest => [InterpTest::Distance, InterpTest::Plane]
                .map(AxisValue::InterpTest)
                .into(),
            Axis::Albedo => [AlbedoFormat::Unorm, AlbedoFormat::Srgb, AlbedoFormat::F16]
                .map(AxisValue::Albedo)
                .into(),
            Axis::AoOn => [AoTerm::All, AoTerm::Ambient].map(AxisValue::AoTerm).into(),
            Axis::Fallback => vec![
                AxisValue::Fallback(Fallback::Gather),
                AxisValue::Fallback(Fallback::Hierarchical),
            ],
            Axis::BlurKernel => vec![
                AxisValue::BlurKernel(BlurKernel::TwoD),
                AxisValue::BlurKernel(BlurKernel::Separable),
            ],
            Axis::SsaoRes => vec![
                AxisValue::SsaoRes(AoResolution::Full),
                AxisValue::SsaoRes(AoResolution::Half),
            ],
            Axis::Accumulate => numbers(&[0, 4, 16]),
            // Powers of two: a receiver's block of the Sobol-ordered draw is then a
            // (0, m, 2)-net (flux_draw.comp).
            Axis::FluxSamples => numbers(&[0, 16, 32, 64]),
        }
    }
}

/// The thesis' configurations (Table 5.1 and Fig. 5.1-5.4): 200 and 400 RSM samples at
/// 1/8 resolution with interpolation and the full-gather fallback, the thesis' ξ1²
/// weights, SSAO 16 at full resolution with the thesis' 2D box blur, one shadow map / RSM
/// for every spot.
pub fn thesis_configs(rsm_size: u32) -> Vec<Config> {
    [200, 400]
        .into_iter()
        .map(|n| Config {
            name: format!("thesis-{n}"),
            axis: "thesis".into(),
            thesis: true,
            rsm_samples: n,
            indirect_scale: 8,
            interpolation: true,
            weights: Weights::Thesis,
            ssao_samples: 16,
            blur: Blur::Box,
            ..Config::base(rsm_size).without_techniques()
        })
        .collect()
}

/// The renderer before issue 13 and its RSM-sample variations: the front the new default
/// must lie below (named `before-13`, `before-13 rsm-samples=N`).
pub fn before_13_configs(rsm_size: u32) -> Vec<Config> {
    let b = Config::before_13(rsm_size);
    let mut v = vec![b.clone()];
    for value in Axis::RsmSamples.values() {
        let mut c = b.with(Axis::RsmSamples, value);
        c.name = format!("before-13 {}", c.name);
        c.axis = "before-13".into();
        push_unique(&mut v, c);
    }
    v
}

/// The thesis' "DL + SSAO" column: direct light with SSAO 16 (box blur), no indirect.
pub fn dl_ssao_config(rsm_size: u32) -> Config {
    Config {
        name: "dl+ssao".into(),
        axis: "table".into(),
        indirect: false,
        ..thesis_configs(rsm_size).remove(0)
    }
}

/// Push `c` unless an identical measurement is already listed.
fn push_unique(v: &mut Vec<Config>, c: Config) {
    if !v.iter().any(|o| o.same_as(&c)) {
        v.push(c);
    }
}

/// The base, then each axis in `axes` varied on its own around the base (the base itself
/// is measured once), then (with `compare`) the thesis' configurations and the renderer
/// before issue 13 with its RSM-sample variations (`before_13_configs`).
pub fn sweep(base: &Config, axes: &[Axis], compare: bool) -> Vec<Config> {
    let mut v = vec![base.clone()];
    for &axis in axes {
        for value in axis.values() {
            push_unique(&mut v, base.with(axis, value));
        }
    }
    if compare {
        for c in thesis_configs(base.rsm_size)
            .into_iter()
            .chain(before_13_configs(base.rsm_size))
        {
            push_unique(&mut v, c);
        }
    }
    v
}

/// The `--quick` preset's rows: the base, the sample-count extremes, one other
/// resolution, interpolation off, the cheapest SSAO, the box blur and the thesis' two.
pub fn quick_configs(base: &Config) -> Vec<Config> {
    let mut v = vec![base.clone()];
    for (axis, value) in [
        (Axis::RsmSamples, AxisValue::Number(25)),
        (Axis::RsmSamples, AxisValue::Number(800)),
        (Axis::IndirectRes, AxisValue::Number(2)),
        (Axis::Interpolation, AxisValue::Flag(false)),
        (Axis::SsaoSamples, AxisValue::Number(4)),
        (Axis::Blur, AxisValue::Blur(Blur::Box)),
    ] {
        push_unique(&mut v, base.with(axis, value));
    }
    for c in thesis_configs(base.rsm_size) {
        push_unique(&mut v, c);
    }
    push_unique(&mut v, Config::before_13(base.rsm_size));
    v
}

/// Table 5.1's rows for one resolution: DL + SSAO, then 200 and 400 RSM samples.
pub fn table_configs(rsm_size: u32) -> Vec<Config> {
    let mut v = vec![dl_ssao_config(rsm_size)];
    for mut c in thesis_configs(rsm_size) {
        c.axis = "table".into();
        v.push(c);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_varies_one_axis_at_a_time_and_measures_the_base_once() {
        let base = Config::base(256);
        let v = sweep(&base, &Axis::ALL, true);
        // 58 values on 20 axes (7 + 5 + 4 + 3 + 2 + 2 + 2 + 2 + 3 + 4 + 2 + 2 + 2 + 3 + 2 +
        // 2 + 2 + 2 + 3 + 4), each axis contains the base once → minus 20, plus the base,
        // plus 2 thesis configurations, plus before-13 and its 6 other RSM sample counts.
        assert_eq!(v.len(), 58 - 20 + 1 + 2 + 7, "{:#?}", v);
        assert_eq!(v.iter().filter(|c| c.same_as(&base)).count(), 1);
        for (i, a) in v.iter().enumerate() {
            for b in &v[i + 1..] {
                assert!(!a.same_as(b), "{} and {} are the same", a.name, b.name);
            }
        }
        let names: Vec<&str> = v.iter().map(|c| c.name.as_str()).collect();
        for n in [
            "base",
            "rsm-samples=25",
            "indirect-res=1/16",
            "indirect-res=1",
        ] {
            assert!(names.contains(&n), "{names:?}");
        }
        assert!(names.contains(&"interpolation=off") && names.contains(&"thesis-400"));
        assert!(names.contains(&"wide-spot=single"), "{names:?}");
        let single = v.iter().find(|c| c.name == "wide-spot=single").unwrap();
        assert_eq!(single.settings(8, 8, 0.0, 1.0).wide_spot, WideSpot::Single);
        assert_eq!(base.settings(8, 8, 0.0, 1.0).wide_spot, WideSpot::Cube);
        assert!(thesis_configs(256)
            .iter()
            .all(|c| c.wide_spot == WideSpot::Single));
        for n in ["fallback=hierarchical", "blur-kernel=2d", "ssao-res=half"] {
            assert!(names.contains(&n), "{names:?}");
        }
        let g = v
            .iter()
            .find(|c| c.name == "fallback=hierarchical")
            .unwrap();
        let s = g.settings(64, 64, 0.0, 1.0);
        assert_eq!(s.indirect.fallback, Fallback::Hierarchical);
        let t = v.iter().find(|c| c.name == "thesis-200").unwrap();
        let s = t.settings(64, 64, 0.0, 1.0);
        assert_eq!(
            (s.indirect.fallback, s.ssao.blur_kernel, s.ssao.resolution),
            (Fallback::Gather, BlurKernel::TwoD, AoResolution::Full),
            "the thesis preset keeps the thesis' passes"
        );
        let only = sweep(&base, &[Axis::RsmSamples], false);
        assert_eq!(only.len(), 7);
        assert!(only
            .iter()
            .all(|c| c.blur == base.blur && c.rsm_size == 256));
    }

    #[test]
    fn settings_follow_the_config() {
        let c = Config::base(128).with(Axis::IndirectRes, AxisValue::Number(2));
        let s = c.settings(96, 64, 0.1, 1.5);
        assert_eq!((s.width, s.height, s.shadow_map_size), (96, 64, 128));
        assert_eq!(s.indirect.scale, 2);
        assert_eq!((s.ambient, s.exposure), (0.1, 1.5));
        // The accumulate axis: N frames averaged, the rotation on (it must turn per frame).
        let a = Config::base(128)
            .with(Axis::Rotate, AxisValue::Flag(false))
            .with(Axis::Accumulate, AxisValue::Number(16));
        assert_eq!(a.name, "accumulate=16");
        let s = a.settings(32, 32, 0.0, 1.0);
        assert_eq!((s.indirect.accumulate, s.indirect.rotate), (16, true));
        assert!(!a.same_as(&Config::base(128).with(Axis::Accumulate, AxisValue::Number(4))));
        assert_eq!(
            Config::base(128)
                .settings(8, 8, 0.0, 1.0)
                .indirect
                .accumulate,
            0
        );
        // The flux-samples axis: the total per receiver stays the base's.
        let f = Config::base(128).with(Axis::FluxSamples, AxisValue::Number(32));
        assert_eq!(f.name, "flux-samples=32");
        let s = f.settings(32, 32, 0.0, 1.0);
        assert_eq!((s.indirect.samples, s.indirect.flux_samples), (168, 32));
        assert_eq!(s.indirect.weights, Weights::Unbiased);
        assert!(s.indirect.validate().is_ok());
        assert!(!f.same_as(&Config::base(128)));
        let t = table_configs(256);
        assert_eq!(t.len(), 3);
        assert!(!t[0].indirect && t[1].rsm_samples == 200 && t[2].rsm_samples == 400);
        assert!(t
            .iter()
            .all(|c| c.blur == Blur::Box && c.ssao_samples == 16));
    }
}
