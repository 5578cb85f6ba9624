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
mod markdown;
mod measure;
pub mod metrics;
pub mod motion;
pub mod plan;
pub mod plot;
mod record;
pub mod reference;
pub mod report;
mod row;
pub mod speed;
pub mod sweep;

pub use cli::{run_cli, BenchArgs};
pub(crate) use measure::capture;
pub use measure::{mark_pareto, run};
pub use metrics::Errors;
pub use reference::{GtRef, RefEvent, RefKind, ReferenceCache};
pub use row::{gt_pair, BenchReport, FinalErrors, GtErrors, GtPair, Meta, PassTime, Row};
pub use sweep::{quick_configs, sweep, table_configs, thesis_configs, Axis, Config};

use crate::scene::Scene;
use anyhow::Result;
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
            configs: sweep(&Config::base(256), &Axis::all(), true),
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
            let pb = crate::output::progress_bar(
                total,
                "{spinner} [{bar:30}] {pos}/{len} configs, {elapsed} elapsed, ETA {eta}  {wide_msg}",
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

    /// Count one configuration done; returns how many are.
    fn done_one(&self) -> u64 {
        let done = self.done.get() + 1;
        self.done.set(done);
        if let Some(b) = &self.bar {
            b.inc(1);
        }
        done
    }

    fn row_done(&self, row: &Row) {
        let done = self.done_one();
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
