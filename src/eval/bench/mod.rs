//! `bounce bench`: frame time against image error over a sweep of the thesis' settings.
//!
//! For each scene and configuration: render `frames` timed frames after one warm-up frame
//! (median GPU time of every pass and of the frame, median CPU wall time, fallback
//! fraction), then read back the final image, the direct light, the blurred AO and the
//! indirect irradiance and measure them against the references (`reference`):
//! - the **ground truth** (`gt_*` columns): one path-traced image per scene and
//!   resolution (direct light + one diffuse bounce with visibility, fixed sample count),
//!   independent of every row's settings; the final image, the direct light, the indirect
//!   irradiance (no AO), the indirect term as composited (final − direct: albedo · E/π ·
//!   AO), and the AO against the ray-traced AO;
//! - the **exact model** (`exact_*` columns, the sampling and interpolation error): Eq. 2
//!   over every RSM texel at one fixed RSM size for all rows (`BenchOptions::exact_rsm`),
//!   and the final image composed from it as the renderer's composite does.
//!
//! Errors: RMSE, relative RMSE, PSNR, MAE and the mean NVIDIA FLIP of the tone-mapped
//! sRGB image, on all geometry pixels and (ground truth) on interior pixels — away from
//! silhouettes, creases and depth steps, where a pixel-centre rasterizer and a
//! path-traced reference legitimately differ by a pixel's worth of geometry.
//!
//! The sweep varies one axis at a time around a base configuration (`sweep`), never the
//! Cartesian product. Outputs (`report`, `plot`): `bench.csv` and `bench.json` with every
//! row, `pareto.png` (frame time against final-image FLIP per scene, the Pareto-optimal
//! configurations and the thesis' ones marked), `summary.md`, and for the thesis preset
//! `results.md` with the reproduction of the thesis' Table 5.1.

mod cli;
pub mod metrics;
pub mod plan;
pub mod plot;
mod record;
pub mod reference;
pub mod report;
pub mod speed;
pub mod sweep;

pub use cli::{run_cli, BenchArgs};
use metrics::f64_or_nan;
pub use metrics::Errors;
pub use reference::{GtRef, RefEvent, RefKind, ReferenceCache};
pub use sweep::{quick_configs, sweep, table_configs, thesis_configs, Axis, Config};

use crate::gpu::{Context, PassTiming};
use crate::renderer::{Renderer, Settings, View};
use crate::scene::Scene;
use anyhow::{Context as _, Result};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which set of rows a run measures.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
pub enum Preset {
    /// One axis at a time around the base, plus the thesis' configurations.
    Sweep,
    /// A CI smoke run: the default scene at 96×96, RSM 128, a handful of rows.
    Quick,
    /// Table 5.1 (car, windmill, bunny, Buddha at 512×512 and 1024×768) plus the sweep
    /// of those scenes at 256×256 for the Pareto plot.
    Thesis,
}

/// Table 5.1 resolution: timings at `width × height`, errors at the reduced
/// `error_width × error_height` (the exact model at full resolution is too slow here).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct TableResolution {
    pub width: u32,
    pub height: u32,
    pub error_width: u32,
    pub error_height: u32,
}

/// Which frame time the plot, the Pareto front and the tables use.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
pub enum TimeBasis {
    /// Sum of the per-pass median GPU times (timestamps; each pass runs from the previous
    /// pass's end timestamp to its own, so on lavapipe too they add up to the frame).
    Gpu,
    /// Median CPU wall time of record + submit + wait per frame.
    Wall,
}

/// The error the Pareto front and the plot rank rows by.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
pub enum ParetoMetric {
    /// FLIP of the final image against the path-traced ground truth (all geometry pixels).
    GtFlip,
    /// FLIP of the final image against the exact model (the thesis' own physics).
    ExactFlip,
}

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressMode {
    /// A progress bar when stderr is a terminal, one line per row otherwise.
    Auto,
    /// Nothing.
    Hidden,
}

/// Everything a run needs besides the device and the scenes.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub preset: Preset,
    /// Resolution of the sweep rows (timings and errors).
    pub width: u32,
    pub height: u32,
    /// Timed frames per row (after one warm-up frame).
    pub frames: u32,
    /// Timing rounds: every row is timed once per round, the rounds alternating over all
    /// rows (so slow drift of the machine's load spreads over every row), and reports the
    /// median, minimum and maximum of its rounds. Errors are measured once.
    pub rounds: u32,
    /// The sweep rows (may be empty).
    pub configs: Vec<Config>,
    /// Table 5.1 part: resolutions × `table_configs` (empty: none).
    pub table: Vec<TableResolution>,
    pub table_configs: Vec<Config>,
    pub ao_rays: u32,
    pub ao_seed: u64,
    /// Samples per pixel of the ground truth (one fixed setting for every row).
    pub gt_spp: u32,
    pub gt_seed: u64,
    /// RSM size of the exact model, the same for every row.
    pub exact_rsm: u32,
    pub pareto_metric: ParetoMetric,
    /// Tile edge of the exact model's submissions.
    pub tile: u32,
    pub ambient: f32,
    pub exposure: f32,
    pub cache_dir: PathBuf,
    /// Where the CSV, JSON, plot and markdown go (None: nothing is written).
    pub out_dir: Option<PathBuf>,
    pub progress: ProgressMode,
    pub time_basis: TimeBasis,
    /// The command line recorded in the outputs.
    pub command_line: String,
}

impl BenchOptions {
    /// The defaults of a preset (`--axes` etc. then adjust `configs`).
    pub fn preset(preset: Preset) -> BenchOptions {
        let common = BenchOptions {
            preset,
            width: 512,
            height: 512,
            frames: 5,
            rounds: 3,
            configs: sweep(&Config::base(256), &Axis::ALL, true),
            table: Vec::new(),
            table_configs: Vec::new(),
            ao_rays: 256,
            ao_seed: 1,
            gt_spp: 2048,
            gt_seed: 1,
            exact_rsm: 256,
            pareto_metric: ParetoMetric::GtFlip,
            tile: 32,
            ambient: 0.0,
            exposure: 1.0,
            cache_dir: PathBuf::from("target/bounce-cache"),
            out_dir: Some(PathBuf::from("target/bounce-bench")),
            progress: ProgressMode::Auto,
            time_basis: TimeBasis::Gpu,
            command_line: String::new(),
        };
        match preset {
            Preset::Sweep => common,
            Preset::Quick => BenchOptions {
                width: 96,
                height: 96,
                frames: 3,
                rounds: 1,
                configs: quick_configs(&Config::base(128)),
                gt_spp: 128,
                exact_rsm: 128,
                ..common
            },
            Preset::Thesis => BenchOptions {
                width: 256,
                height: 256,
                table: vec![
                    TableResolution {
                        width: 512,
                        height: 512,
                        error_width: 256,
                        error_height: 256,
                    },
                    TableResolution {
                        width: 1024,
                        height: 768,
                        error_width: 256,
                        error_height: 192,
                    },
                ],
                table_configs: table_configs(256),
                ..common
            },
        }
    }

    /// Number of rows a run over `scenes` scenes measures.
    pub fn row_count(&self, scenes: usize) -> usize {
        scenes * (self.configs.len() + self.table.len() * self.table_configs.len())
    }
}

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
    /// Set the times from one or more rounds: each figure is the median over the rounds
    /// (of the per-round medians), with the basis' minimum and maximum.
    fn set_timing(&mut self, rounds: &[Timing], basis: TimeBasis) {
        let med = |f: &dyn Fn(&Timing) -> f64| {
            crate::output::median(&rounds.iter().map(f).collect::<Vec<_>>())
        };
        let of = |t: &Timing| match basis {
            TimeBasis::Gpu => t.frame_ms,
            TimeBasis::Wall => t.frame_wall_ms,
        };
        self.round_ms = rounds.iter().map(of).collect();
        self.time_ms = med(&of);
        self.time_min_ms = self.round_ms.iter().copied().fold(f64::INFINITY, f64::min);
        self.time_max_ms = self
            .round_ms
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        self.frame_ms = med(&|t| t.frame_ms);
        self.frame_wall_ms = med(&|t| t.frame_wall_ms);
        self.passes = rounds
            .first()
            .map(|first| {
                first
                    .passes
                    .iter()
                    .map(|p| PassTime {
                        name: p.name.clone(),
                        ms: med(&|t| {
                            t.passes
                                .iter()
                                .find(|q| q.name == p.name)
                                .map_or(f64::NAN, |q| q.ms)
                        }),
                    })
                    .collect()
            })
            .unwrap_or_default();
    }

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

/// Progress over the rows of a run: an indicatif bar with ETA on a terminal, one line
/// per row otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    total: u64,
    done: std::cell::Cell<u64>,
    start: Instant,
}

impl Progress {
    pub fn new(total: u64, mode: ProgressMode) -> Progress {
        let tty = std::io::stderr().is_terminal();
        let bar = (mode == ProgressMode::Auto && tty).then(|| {
            let pb = indicatif::ProgressBar::new(total);
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{bar:30}] {pos}/{len} configs, {elapsed} elapsed, ETA {eta}  {wide_msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            pb.enable_steady_tick(std::time::Duration::from_millis(250));
            pb
        });
        Progress {
            bar,
            lines: mode == ProgressMode::Auto && !tty,
            total,
            done: std::cell::Cell::new(0),
            start: Instant::now(),
        }
    }

    fn message(&self, msg: &str) {
        if let Some(b) = &self.bar {
            b.set_message(msg.to_string());
        }
    }

    fn println(&self, line: &str) {
        if let Some(b) = &self.bar {
            b.println(line);
        } else if self.lines {
            crate::errln!("{line}");
        }
    }

    fn row_done(&self, row: &Row) {
        let done = self.done.get() + 1;
        self.done.set(done);
        if let Some(b) = &self.bar {
            b.inc(1);
        }
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = elapsed / done as f64 * (self.total - done) as f64;
        self.println(&format!(
            "[{done}/{}] {} {} {}x{}: frame {:.2} ms (GPU {:.2} ms), fallback {:.2} %, GT FLIP {:.4}, GT indirect rel RMSE {:.4} ({:.0} s elapsed, ETA {:.0} s)",
            self.total,
            row.scene,
            row.config.name,
            row.width,
            row.height,
            row.time_ms,
            row.frame_ms,
            100.0 * row.fallback_fraction,
            row.gt.final_image.all.flip,
            row.gt.indirect.all.errors.rel_rmse,
            elapsed,
            eta
        ));
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl reference::RefProgress for Progress {
    fn reference_started(&self, what: &str) {
        self.message(what);
        if self.lines {
            crate::errln!("computing reference: {what}");
        }
    }
    fn reference_tiles(&self, done: u32, total: u32) {
        if let Some(b) = &self.bar {
            b.set_message(format!("exact model: tile {done}/{total}"));
        }
    }
}

/// The images a row is measured by (at the error resolution).
struct RowImages {
    /// Final linear RGB.
    final_rgb: Vec<f32>,
    /// Direct light RGB.
    direct: Vec<f32>,
    /// Blurred AO, one value per pixel.
    ao: Vec<f32>,
    /// Indirect irradiance RGB (zeros without indirect light).
    indirect: Vec<f32>,
}

/// Read back the final image, then the AO and indirect views, from `r` (left on the
/// last view).
fn capture(ctx: &Context, r: &mut Renderer, scene: &Scene) -> Result<RowImages> {
    let indirect_on = r.settings.indirect.enabled;
    let mut view = |v: View| -> Result<Vec<f32>> {
        r.settings.view = v;
        r.update_uniforms(scene)?;
        r.render_frame(ctx, true)?;
        Ok(r.read_images()?.hdr)
    };
    let final_rgb = crate::app::rgb(&view(View::Final)?);
    let direct = crate::app::rgb(&view(View::Direct)?);
    let ao = view(View::Ao)?.chunks_exact(4).map(|p| p[0]).collect();
    let indirect = if indirect_on {
        crate::app::rgb(&view(View::Indirect)?)
    } else {
        vec![0.0; final_rgb.len()]
    };
    Ok(RowImages {
        final_rgb,
        direct,
        ao,
        indirect,
    })
}

/// Timed frames of one configuration.
#[derive(Clone)]
struct Timing {
    passes: Vec<PassTime>,
    frame_ms: f64,
    frame_wall_ms: f64,
    fallback_fraction: f64,
}

fn time_frames(
    ctx: &Context,
    scene: &Scene,
    r: &mut Renderer,
    settings: &Settings,
    frames: u32,
) -> Result<Timing> {
    let mut all: Vec<Vec<PassTiming>> = Vec::new();
    let mut wall = Vec::new();
    // Frame 0 is the warm-up (2-5× slower on lavapipe); `summarize` skips it.
    for _ in 0..=frames {
        let t0 = Instant::now();
        all.push(r.render_frame(ctx, false)?);
        wall.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let fallback = r.fallback_stats()?;
    let stats = crate::app::summarize(ctx, scene, settings, &all, r.last_plan(), r.last_culling());
    Ok(Timing {
        passes: stats
            .passes
            .iter()
            .filter(|p| p.frames_run > 0)
            .map(|p| PassTime {
                name: p.name.clone(),
                ms: p.median_ms,
            })
            .collect(),
        frame_ms: stats.frame_ms,
        frame_wall_ms: crate::output::median(&wall[1..]),
        fallback_fraction: fallback.fraction,
    })
}

/// Render `f` with a renderer for `settings`, destroying it afterwards either way.
fn with_renderer<T>(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    f: impl FnOnce(&mut Renderer) -> Result<T>,
) -> Result<T> {
    let mut r = Renderer::new(ctx, scene, settings.clone())?;
    let out = f(&mut r);
    drop(r);
    out
}

/// One row (see the module doc).
#[allow(clippy::too_many_arguments)]
fn measure(
    ctx: &Context,
    scene: &Scene,
    config: &Config,
    group: &str,
    (width, height): (u32, u32),
    (ew, eh): (u32, u32),
    opts: &BenchOptions,
    cache: &mut ReferenceCache,
    progress: &Progress,
) -> Result<(Row, Timing)> {
    let ts = config.settings(width, height, opts.ambient, opts.exposure);
    let es = config.settings(ew, eh, opts.ambient, opts.exposure);
    let ao_ref = cache.ao(scene, &es, opts.ao_rays, opts.ao_seed, progress)?;
    // One exact model for every row: the row's own RSM size would make each row's
    // reference a different one (and an RSM-size row look error-free against itself).
    let mut exact_settings = es.clone();
    exact_settings.shadow_map_size = opts.exact_rsm;
    let ind_ref = cache.indirect(ctx, scene, &exact_settings, opts.tile, progress)?;
    let gt_ref = cache.groundtruth(scene, (ew, eh), opts.gt_spp, opts.gt_seed, progress)?;
    progress.message(&format!("{}: {}", scene.name, config.name));
    let same = (width, height) == (ew, eh);
    // --accumulate N: the images after N frames (the timed ones included), not after the
    // few the timing needs.
    let converge = |r: &mut Renderer, done: u32| -> Result<()> {
        for _ in done..ts.indirect.accumulate {
            r.render_frame(ctx, false)?;
        }
        Ok(())
    };
    let (timing, images) = with_renderer(ctx, scene, &ts, |r| {
        let t = time_frames(ctx, scene, r, &ts, opts.frames)?;
        let images = if same {
            converge(r, opts.frames + 1)?;
            Some(capture(ctx, r, scene)?)
        } else {
            None
        };
        Ok((t, images))
    })?;
    let images = match images {
        Some(i) => i,
        None => with_renderer(ctx, scene, &es, |r| {
            converge(r, 0)?;
            capture(ctx, r, scene)
        })?,
    };
    let mask = &ind_ref.mask;
    let exact_indirect =
        metrics::errors(&images.indirect, &ind_ref.exact, 3, mask).context("indirect error")?;
    let reference = ind_ref.compose(&ao_ref.ao, es.indirect.intensity, es.ambient);
    let final_errors =
        metrics::errors(&images.final_rgb, &reference, 3, mask).context("final error")?;
    let flip = metrics::flip_mean(&images.final_rgb, &reference, ew, eh, es.exposure, mask);
    let pair = |what: &str, test: &[f32], reference: &[f32], channels: usize| {
        metrics::gt_pair(
            test,
            reference,
            channels,
            (ew, eh),
            es.exposure,
            (&gt_ref.mask, &gt_ref.interior),
        )
        .with_context(|| format!("ground-truth {what} error"))
    };
    let indirect_term: Vec<f32> = images
        .final_rgb
        .iter()
        .zip(&images.direct)
        .map(|(f, d)| f - d)
        .collect();
    let mean = |v: &[f32]| {
        let (mut sum, mut n) = (0.0f64, 0usize);
        for (p, &m) in v.chunks_exact(3).zip(&gt_ref.mask) {
            if m {
                sum += (p[0] + p[1] + p[2]) as f64;
                n += 1;
            }
        }
        sum / n.max(1) as f64
    };
    let truth = mean(&gt_ref.irradiance);
    let (indirect_ratio, model_ratio) = if truth > 0.0 {
        (mean(&images.indirect) / truth, mean(&ind_ref.exact) / truth)
    } else {
        (f64::NAN, f64::NAN)
    };
    let model_bias = pair("model bias", &ind_ref.exact, &gt_ref.irradiance, 3)?;
    let gt = GtErrors {
        final_image: pair("final", &images.final_rgb, &gt_ref.final_rgb, 3)?,
        direct: pair("direct", &images.direct, &gt_ref.direct, 3)?,
        indirect: pair("indirect", &images.indirect, &gt_ref.irradiance, 3)?,
        indirect_ao: pair("indirect (AO)", &indirect_term, &gt_ref.indirect, 3)?,
        ao: pair("AO", &images.ao, &ao_ref.ao, 1)?,
    };
    let mut row = Row {
        scene: scene.name.clone(),
        faces: scene.triangle_count(),
        group: group.into(),
        config: config.clone(),
        width,
        height,
        frames: opts.frames,
        time_ms: f64::NAN,
        time_min_ms: f64::NAN,
        time_max_ms: f64::NAN,
        round_ms: Vec::new(),
        frame_ms: f64::NAN,
        frame_wall_ms: f64::NAN,
        passes: Vec::new(),
        fallback_fraction: timing.fallback_fraction,
        error_width: ew,
        error_height: eh,
        gt,
        gt_noise: gt_ref.noise,
        exact_indirect,
        exact_final: FinalErrors {
            errors: final_errors,
            flip,
        },
        model_bias,
        indirect_ratio,
        model_ratio,
        pareto: false,
    };
    row.set_timing(std::slice::from_ref(&timing), opts.time_basis);
    Ok((row, timing))
}

/// Mark the rows on the Pareto front (lower `time_ms`, lower error by `metric`) of each
/// scene's sweep group.
pub fn mark_pareto(rows: &mut [Row], metric: ParetoMetric) {
    /// (time, error, group key) of a row.
    type Point = (f64, f64, (String, String, u32, u32));
    let snapshot: Vec<Point> = rows
        .iter()
        .map(|r| {
            let key = (r.scene.clone(), r.group.clone(), r.width, r.height);
            (r.time_ms, r.pareto_error(metric), key)
        })
        .collect();
    for (i, r) in rows.iter_mut().enumerate() {
        let (t, e, k) = &snapshot[i];
        r.pareto = r.group == "sweep"
            && t.is_finite()
            && e.is_finite()
            && !snapshot.iter().enumerate().any(|(j, (t2, e2, k2))| {
                j != i && k2 == k && t2 <= t && e2 <= e && (t2 < t || e2 < e)
            });
    }
}

/// A row to measure: (scene index, configuration, group, timing size, error size).
type PlannedRow<'a> = (usize, &'a Config, &'static str, (u32, u32), (u32, u32));

/// Measure every row of `opts` for `scenes` on `ctx`, then write the outputs (when
/// `opts.out_dir` is set).
pub fn run(ctx: &Context, scenes: &[Scene], opts: &BenchOptions) -> Result<BenchReport> {
    let t0 = Instant::now();
    let load0 = load_average();
    let mut cache = ReferenceCache::new(&opts.cache_dir)?;
    let progress = Progress::new(opts.row_count(scenes.len()) as u64, opts.progress);
    let mut plan: Vec<PlannedRow> = Vec::new();
    for (k, _) in scenes.iter().enumerate() {
        let size = (opts.width, opts.height);
        for c in &opts.configs {
            plan.push((k, c, "sweep", size, size));
        }
        for t in &opts.table {
            for c in &opts.table_configs {
                let e = (t.error_width, t.error_height);
                plan.push((k, c, "table", (t.width, t.height), e));
            }
        }
    }
    let mut rows = Vec::new();
    let mut timings: Vec<Vec<Timing>> = Vec::new();
    for (i, &(k, c, group, size, esize)) in plan.iter().enumerate() {
        let scene = &scenes[k];
        let (row, timing) = measure(
            ctx, scene, c, group, size, esize, opts, &mut cache, &progress,
        )
        .with_context(|| format!("{}: {} at {}x{}", scene.name, c.name, size.0, size.1))?;
        progress.row_done(&row);
        rows.push(row);
        timings.push(vec![timing]);
        if plan.get(i + 1).is_none_or(|next| next.0 != k) {
            cache.clear_memory();
        }
    }
    // Rounds 2..: time every row again, in the same order.
    for round in 2..=opts.rounds {
        progress.message(&format!("timing round {round}/{}", opts.rounds));
        for (i, &(k, c, _, (w, h), _)) in plan.iter().enumerate() {
            let scene = &scenes[k];
            let ts = c.settings(w, h, opts.ambient, opts.exposure);
            let t = with_renderer(ctx, scene, &ts, |r| {
                time_frames(ctx, scene, r, &ts, opts.frames)
            })
            .with_context(|| format!("{}: {} round {round}", scene.name, c.name))?;
            timings[i].push(t);
        }
    }
    for (row, t) in rows.iter_mut().zip(&timings) {
        row.set_timing(t, opts.time_basis);
    }
    progress.finish();
    mark_pareto(&mut rows, opts.pareto_metric);
    let mut report = BenchReport {
        meta: Meta {
            command: opts.command_line.clone(),
            version: env!("VERSION_WITH_COMMIT").to_string(),
            preset: opts.preset,
            device: ctx.info.name.clone(),
            device_type: ctx.info.device_type.clone(),
            driver: ctx.info.driver.clone(),
            date_utc: utc_date(),
            time_basis: opts.time_basis,
            frames: opts.frames,
            rounds: opts.rounds,
            ao_rays: opts.ao_rays,
            ao_seed: opts.ao_seed,
            gt_spp: opts.gt_spp,
            exact_rsm: opts.exact_rsm,
            pareto_metric: opts.pareto_metric,
            ambient: opts.ambient,
            exposure: opts.exposure,
            sweep_width: opts.width,
            sweep_height: opts.height,
            table: opts.table.clone(),
            seconds: t0.elapsed().as_secs_f64(),
            validation_messages: ctx.validation_message_count(),
            cpus: std::thread::available_parallelism().map_or(0, |n| n.get()),
            load_average: [load0, load_average()],
        },
        rows,
        references: cache.events.clone(),
        outputs: Vec::new(),
    };
    if let Some(dir) = &opts.out_dir {
        report.outputs = report::write_all(&report, dir)?;
    }
    Ok(report)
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

/// Where a measurement comes from, for the reports' first line: "bounce VERSION, DATE) on
/// DEVICE (TYPE, driver DRIVER), load average L" (the caller opens the parenthesis).
pub fn provenance(ctx: &crate::gpu::Context) -> String {
    format!(
        "bounce {}, {}) on {} ({}, driver {}), load average {:.1}",
        env!("VERSION_WITH_COMMIT"),
        utc_date(),
        ctx.info.name,
        ctx.info.device_type,
        ctx.info.driver,
        load_average()
    )
}

/// The 1-minute load average (NaN where /proc/loadavg is unavailable).
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

/// Today's date (UTC) as YYYY-MM-DD.
pub fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Days since 1970-01-01 → (year, month, day) (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    (y, m, d)
}

/// Resolve a `--scenes` entry: the one resolver of `--scene` (`crate::scene::scene_path`).
pub fn scene_path(name: &str) -> Option<PathBuf> {
    crate::scene::scene_path(name)
}

/// Load a `--scenes` entry (see `crate::scene::load`).
pub fn load_scene(name: &str, assets: &Path) -> Result<Scene> {
    Ok(crate::scene::load(name, assets)?.scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }

    #[test]
    fn presets_and_scene_paths() {
        let q = BenchOptions::preset(Preset::Quick);
        assert!(q.configs.len() >= 5 && q.configs.len() <= 10);
        assert_eq!((q.width, q.height), (96, 96));
        assert!(q.table.is_empty());
        let t = BenchOptions::preset(Preset::Thesis);
        assert_eq!(t.table.len(), 2);
        assert_eq!(t.row_count(4), 4 * (t.configs.len() + 6));
        assert_eq!(scene_path("default"), None);
        assert!(scene_path("car").unwrap().ends_with("scenes/car.toml"));
        assert_eq!(scene_path("x/y.toml").unwrap(), PathBuf::from("x/y.toml"));
    }
}
