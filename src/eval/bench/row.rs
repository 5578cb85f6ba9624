//! What a bench run measured: one `Row` per scene and configuration (times, errors against
//! the references), the run's `Meta` and the `BenchReport` that holds them; written by
//! `report` (CSV, JSON), `markdown` and `plot`, read back by `--replot`.

use super::metrics::f64_or_nan;
use super::{Config, Errors, ParetoMetric, Preset, RefEvent, TableResolution, TimeBasis};
use crate::passes::indirect::Weights;
use crate::passes::ssao::Blur;
use std::path::PathBuf;

/// Median GPU time of one pass.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct PassTime {
    pub name: String,
    #[serde(deserialize_with = "f64_or_nan")]
    pub ms: f64,
}

/// The final image's errors: the RMSE family and FLIP.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FinalErrors {
    #[serde(flatten)]
    pub errors: Errors,
    /// Mean FLIP over the geometry pixels of the tone-mapped sRGB image.
    #[serde(deserialize_with = "f64_or_nan")]
    pub flip: f64,
}

/// Errors of one image against the ground truth, on every geometry pixel and on the
/// interior pixels only.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct GtPair {
    pub all: FinalErrors,
    pub interior: FinalErrors,
}

/// A row's errors against the ground truth.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct GtErrors {
    #[serde(rename = "final")]
    pub final_image: GtPair,
    /// Direct light (the shadow-map error).
    pub direct: GtPair,
    /// Indirect irradiance E (`--view indirect`) against the path-traced E: no AO.
    pub indirect: GtPair,
    /// The indirect term as composited, final − direct = albedo · (E/π + ambient) · AO,
    /// against the path-traced indirect radiance.
    pub indirect_ao: GtPair,
    /// AO against the ray-traced AO.
    pub ao: GtPair,
}

impl GtErrors {
    /// (column name, pair) of every image, in column order.
    pub fn images(&self) -> [(&'static str, &GtPair); 5] {
        [
            ("final", &self.final_image),
            ("direct", &self.direct),
            ("indirect", &self.indirect),
            ("indirect_ao", &self.indirect_ao),
            ("ao", &self.ao),
        ]
    }
}

/// One measured configuration of one scene.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Row {
    pub scene: String,
    /// Triangles of the scene.
    pub faces: usize,
    /// `sweep` or `table` (Table 5.1).
    pub group: String,
    pub config: Config,
    /// Timing resolution.
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    /// The frame time the plot, Pareto front and tables use (`Meta::time_basis`): the
    /// median over the rounds of each round's median frame.
    #[serde(deserialize_with = "f64_or_nan")]
    pub time_ms: f64,
    /// The fastest and the slowest round, and every round's time (same basis).
    #[serde(deserialize_with = "f64_or_nan", default = "nan")]
    pub time_min_ms: f64,
    #[serde(deserialize_with = "f64_or_nan", default = "nan")]
    pub time_max_ms: f64,
    #[serde(default)]
    pub round_ms: Vec<f64>,
    /// Sum of the per-pass median GPU times.
    #[serde(deserialize_with = "f64_or_nan")]
    pub frame_ms: f64,
    /// Median CPU wall time of record + submit + wait.
    #[serde(deserialize_with = "f64_or_nan")]
    pub frame_wall_ms: f64,
    /// Median GPU time per pass, in frame order.
    pub passes: Vec<PassTime>,
    /// Fraction of pixels the interpolation could not serve (timing resolution).
    #[serde(deserialize_with = "f64_or_nan")]
    pub fallback_fraction: f64,
    /// Resolution the errors were measured at.
    pub error_width: u32,
    pub error_height: u32,
    /// Against the path-traced ground truth.
    pub gt: GtErrors,
    /// The ground truth's own noise (relative RMS error, from its two halves).
    pub gt_noise: crate::eval::reference::groundtruth::GtNoise,
    /// Indirect irradiance against the exact model: the sampling and interpolation error,
    /// plus, for a row with pixel-light visibility, the leaks its visibility removes.
    pub exact_indirect: Errors,
    /// The final image against the one composed from the exact model.
    pub exact_final: FinalErrors,
    /// Model bias: the exact model's irradiance (the RSM sum without visibility) against
    /// the ground truth's — the floor of the thesis' gather (a row with pixel-light
    /// visibility can lie below it).
    pub model_bias: GtPair,
    /// Mean indirect irradiance over the geometry pixels, relative to the ground truth's:
    /// this row's, and the exact model's (1 = the right amount of bounced light).
    #[serde(deserialize_with = "f64_or_nan")]
    pub indirect_ratio: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub model_ratio: f64,
    /// On the Pareto front of its scene's sweep (frame time, `Meta::pareto_metric`).
    pub pareto: bool,
}

impl Row {
    /// The error the Pareto front ranks by.
    pub fn pareto_error(&self, m: ParetoMetric) -> f64 {
        match m {
            ParetoMetric::GtFlip => self.gt.final_image.all.flip,
            ParetoMetric::ExactFlip => self.exact_final.flip,
        }
    }

    /// Median time of a pass, if the frame has it.
    pub fn pass_ms(&self, name: &str) -> Option<f64> {
        self.passes.iter().find(|p| p.name == name).map(|p| p.ms)
    }
}

/// Facts about a run recorded in every output.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Meta {
    pub command: String,
    /// `bounce --version`: the package version and the commit it was built from.
    #[serde(default)]
    pub version: String,
    pub preset: Preset,
    pub device: String,
    pub device_type: String,
    /// The driver's name and version.
    #[serde(default)]
    pub driver: String,
    pub date_utc: String,
    /// What `Row::time_ms` is.
    pub time_basis: TimeBasis,
    pub frames: u32,
    /// Timing rounds per row (`BenchOptions::rounds`).
    #[serde(default)]
    pub rounds: u32,
    pub ao_rays: u32,
    pub ao_seed: u64,
    #[serde(default)]
    pub gt_spp: u32,
    #[serde(default)]
    pub exact_rsm: u32,
    #[serde(default = "default_metric")]
    pub pareto_metric: ParetoMetric,
    pub ambient: f32,
    pub exposure: f32,
    pub sweep_width: u32,
    pub sweep_height: u32,
    pub table: Vec<TableResolution>,
    #[serde(deserialize_with = "f64_or_nan")]
    pub seconds: f64,
    pub validation_messages: u64,
    /// Logical CPUs of the machine.
    #[serde(default)]
    pub cpus: usize,
    /// 1-minute load average (/proc/loadavg) at the start and the end of the run: other
    /// work on the machine inflates lavapipe's times.
    #[serde(deserialize_with = "f64x2_or_nan", default = "nan2")]
    pub load_average: [f64; 2],
}

/// What a run measured and wrote.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BenchReport {
    pub meta: Meta,
    pub rows: Vec<Row>,
    /// Every reference lookup (computed or read from the cache).
    pub references: Vec<RefEvent>,
    /// Files written.
    pub outputs: Vec<PathBuf>,
}

impl BenchReport {
    /// References computed in this run (not read from the cache).
    pub fn references_computed(&self) -> usize {
        self.references.iter().filter(|e| e.computed).count()
    }
}

fn nan() -> f64 {
    f64::NAN
}

fn default_metric() -> ParetoMetric {
    ParetoMetric::GtFlip
}

fn nan2() -> [f64; 2] {
    [f64::NAN; 2]
}

fn f64x2_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    use serde::Deserialize;
    let v = <[Option<f64>; 2]>::deserialize(d)?;
    Ok(v.map(|x| x.unwrap_or(f64::NAN)))
}

/// Pass names in first-seen frame order over all rows.
pub fn pass_names(rows: &[Row]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for (i, p) in r.passes.iter().enumerate() {
            if !names.contains(&p.name) {
                // Keep frame order: insert after the previous pass of this row.
                let at = if i == 0 {
                    0
                } else {
                    names
                        .iter()
                        .position(|n| *n == r.passes[i - 1].name)
                        .map_or(names.len(), |k| k + 1)
                };
                names.insert(at, p.name.clone());
            }
        }
    }
    names
}

pub(super) fn weights_name(w: Weights) -> &'static str {
    match w {
        Weights::Thesis => "thesis",
        Weights::Unbiased => "unbiased",
    }
}

pub(super) fn blur_name(b: Blur) -> &'static str {
    match b {
        Blur::Box => "box",
        Blur::Bilateral => "bilateral",
    }
}

/// Errors of `test` against `reference` on every pixel of `mask` and on those of
/// `interior`, FLIP included (a 1-channel image is compared as grey RGB).
pub fn gt_pair(
    test: &[f32],
    reference: &[f32],
    channels: usize,
    (width, height): (u32, u32),
    exposure: f32,
    (mask, interior): (&[bool], &[bool]),
) -> anyhow::Result<GtPair> {
    let grey = |v: &[f32]| -> Vec<f32> { v.iter().flat_map(|&x| [x, x, x]).collect() };
    let (t3, r3) = if channels == 1 {
        (grey(test), grey(reference))
    } else {
        (test.to_vec(), reference.to_vec())
    };
    let flips = super::metrics::flip_means(&t3, &r3, width, height, exposure, &[mask, interior]);
    Ok(GtPair {
        all: FinalErrors {
            errors: super::metrics::errors(test, reference, channels, mask)?,
            flip: flips[0],
        },
        interior: FinalErrors {
            errors: super::metrics::errors(test, reference, channels, interior)?,
            flip: flips[1],
        },
    })
}
