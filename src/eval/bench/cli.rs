//! `bounce bench` command-line arguments and driver.

use super::{run, Axis, BenchOptions, Config, Preset, ProgressMode, TimeBasis};
use crate::gpu::{Context, ContextOptions};
use anyhow::{bail, Context as _, Result};
use std::path::{Path, PathBuf};

/// `bounce bench`: frame time and image error over a sweep of settings.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchArgs {
    /// Scenes, comma-separated: `default` (the built-in room), a scene file, or a name in
    /// scenes/ (car, windmill, bunny, buddha, cornell-box, sponza, sponza-sun, room-sun, room-lamps). Default: `default`;
    /// for --preset thesis: car,windmill,bunny,buddha.
    #[arg(long, value_delimiter = ',')]
    pub scenes: Option<Vec<String>>,
    /// Root for `@assets/...` model paths in scene files.
    #[arg(long)]
    pub assets: Option<PathBuf>,
    /// sweep: one axis at a time around the base; quick: a CI smoke run (default scene,
    /// 96×96, RSM 128, 9 rows); thesis: Table 5.1 + the sweep of its four scenes.
    #[arg(long, value_enum, default_value = "sweep")]
    pub preset: Preset,
    /// Same as --preset quick.
    #[arg(long)]
    pub quick: bool,
    /// Axes to sweep, comma-separated, or `all` / `none`: rsm-samples, indirect-res,
    /// ssao-samples, rsm-size, interpolation, blur, weights, wide-spot, visibility,
    /// visibility-steps, visibility-samples, reservoir-history, rotate, denoise, interp-test, albedo, ao-on,
    /// fallback, fallback-samples, fallback-window, blur-kernel, ssao-res, accumulate,
    /// gradient-strata, flux-samples.
    /// (Not for --quick.)
    #[arg(long, value_delimiter = ',')]
    pub axes: Option<Vec<String>>,
    /// Change the base configuration before the sweep, comma-separated AXIS=VALUE, each
    /// one of the axis' values as `--axes` names them (a number axis takes any number):
    /// e.g. `--base rsm-samples=150 --axes fallback-samples` sweeps the fallback's samples
    /// around 150 low-res samples. The row keeps the name `base`. (Not for --quick.)
    #[arg(long, value_delimiter = ',')]
    pub base: Vec<String>,
    /// Leave out the thesis' configurations (200 / 400 samples, ξ1² weights, box blur).
    #[arg(long)]
    pub no_thesis_configs: bool,
    /// Timed frames per configuration, after one warm-up frame (default 5; quick 3).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Timing rounds: every row is timed once per round, alternating over all rows, and
    /// reports the median, minimum and maximum (default 3; 1 with --quick).
    #[arg(long)]
    pub rounds: Option<u32>,
    /// Sweep resolution (default 512×512; quick 96×96; thesis 256×256).
    #[arg(long)]
    pub width: Option<u32>,
    /// Sweep resolution height (see --width).
    #[arg(long)]
    pub height: Option<u32>,
    /// RSM size of the base configuration (default 256; quick 128).
    #[arg(long)]
    pub rsm_size: Option<u32>,
    /// Table 5.1: width of the reduced resolution the errors are measured at (the height
    /// keeps the aspect ratio).
    #[arg(long, default_value_t = 256)]
    pub table_error_width: u32,
    /// Rays per pixel of the ray-traced AO reference.
    #[arg(long, default_value_t = 256)]
    pub ao_rays: u32,
    #[arg(long, default_value_t = 1)]
    pub ao_seed: u64,
    /// Samples per pixel of the path-traced ground truth (default 2048; 128 with
    /// --quick): one fixed reference per scene and resolution, cached under --cache.
    #[arg(long)]
    pub gt_spp: Option<u32>,
    #[arg(long, default_value_t = 1)]
    pub gt_seed: u64,
    /// What the Pareto front and the plot rank by: FLIP of the final image against the
    /// path-traced ground truth, or against the exact RSM model.
    #[arg(long, value_enum, default_value = "gt-flip")]
    pub pareto_metric: super::ParetoMetric,
    /// Pixels per tile edge of the exact indirect model (one submission per tile).
    #[arg(long, default_value_t = 32)]
    pub tile: u32,
    /// Ambient radiance added as albedo · ambient · AO.
    #[arg(long, default_value_t = 0.0)]
    pub ambient: f32,
    /// Exposure before tone mapping (FLIP compares the tone-mapped images).
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Output directory: bench.csv, bench.json, pareto.png, summary.md / results.md.
    #[arg(long, default_value = "target/bounce-bench")]
    pub out: PathBuf,
    /// Reference cache directory.
    #[arg(long, default_value = "target/bounce-cache")]
    pub cache: PathBuf,
    /// Frame time of the plot, the Pareto front and the tables: gpu (sum of the per-pass
    /// median GPU times) or wall (median CPU time of record + submit + wait).
    #[arg(long, value_enum, default_value = "gpu")]
    pub time: TimeBasis,
    /// Pick the first Vulkan device whose name contains this (case-insensitive).
    #[arg(long)]
    pub device: Option<String>,
    /// Measure the frame plan's savings instead of a sweep (camera-only motion with the
    /// cached RSM, AO-off / indirect-off plans, culling, background skip) at --width ×
    /// --height (default 512×512), --frames timed frames (default 9); writes plan.md.
    /// The culling row uses the first --scenes entry when given, else the default scene
    /// with tessellated panels behind the camera.
    #[arg(long)]
    pub plan: bool,
    /// Measure what indirect light costs instead of a sweep: the frame with indirect light
    /// against the DL+SSAO frame, the SSAO and fallback shares (per-pass split from
    /// serialized runs) and the screen-space passes against face count, at 512×512 and
    /// 1024×768 (or --width × --height), --frames timed frames (default 5), --rounds
    /// alternating rounds (default 3); --scenes default: default,bunny,car,buddha.
    /// Writes speed.md.
    #[arg(long, conflicts_with = "plan")]
    pub speed: bool,
    /// Measure error in motion instead of a sweep: every row renders the --frames frames
    /// (default 16) of this path in one renderer, with the history its settings keep, at
    /// --width × --height (default 256×256), against each frame's own ground truth
    /// (--gt-spp, default 512, cached under --cache). Reports per row: ms (median GPU
    /// frame time), indirect rel RMSE (final − direct against the truth's indirect light,
    /// the truth's own noise removed), final FLIP, flicker (the indirect light's change
    /// between frames that the truth does not have, over its mean) and lag (frames after a
    /// light-jump until the indirect error is back within 1.1× its value before). Rows:
    /// the default, --accumulate 16 (its temporal gradient and history fill on),
    /// --accumulate 16 --gradient-strata 0 --fallback-history 0 and the thesis'
    /// configurations, or --base/--axes.
    /// Writes motion.csv, motion-frames.csv, motion.json, motion.md, motion-SCENE.png
    /// (error against frame). Path syntax: as `render --path`.
    #[arg(long, value_parser = path_text, conflicts_with_all = ["plan", "speed", "quick"])]
    pub path: Option<String>,
    /// Measure nothing: redraw the plot and rewrite the CSV and markdown in --out from
    /// this bench.json (e.g. after a change to the report's layout).
    #[arg(long)]
    pub replot: Option<PathBuf>,
}

/// `--path`'s text once it parses (kept as given, for the reports).
fn path_text(text: &str) -> Result<String, String> {
    crate::app::MotionPath::parse(text).map(|_| text.to_string())
}

fn parse_axes(list: &[String]) -> Result<Vec<Axis>> {
    let mut v = Vec::new();
    for a in list {
        match a.trim() {
            "all" => v.extend(Axis::all()),
            "none" | "" => {}
            s => match Axis::named(s) {
                Some(x) => {
                    if !v.contains(&x) {
                        v.push(x)
                    }
                }
                None => bail!(
                    "--axes: unknown axis {s:?} (expected all, none or {})",
                    axis_names()
                ),
            },
        }
    }
    Ok(v)
}

/// Every axis's name, comma-separated.
fn axis_names() -> String {
    let names: Vec<&str> = Axis::all().iter().map(|a| a.name()).collect();
    names.join(", ")
}

/// `--base`: each AXIS=VALUE applied to `base` (its settings; the name stays `base`).
/// A value need not be one the sweep visits, only one the setting takes.
fn apply_base(base: &mut Config, list: &[String]) -> Result<()> {
    for item in list {
        let Some((name, value)) = item.split_once('=') else {
            bail!("--base: {item:?} is not AXIS=VALUE");
        };
        let axis = Axis::named(name.trim()).ok_or_else(|| {
            anyhow::anyhow!(
                "--base: unknown axis {name:?} (expected one of {})",
                axis_names()
            )
        })?;
        let v = axis.parse(value).map_err(|e| {
            anyhow::anyhow!("--base: {value:?} is not a value of {}: {e}", axis.name())
        })?;
        axis.apply(&mut base.settings, &v);
    }
    Ok(())
}

/// Options for `a` (without touching the device or the scenes).
pub fn options(a: &BenchArgs) -> Result<(BenchOptions, Vec<String>)> {
    let preset = if a.quick { Preset::Quick } else { a.preset };
    if a.quick && a.preset != Preset::Sweep && a.preset != Preset::Quick {
        bail!("--quick conflicts with --preset {:?}", a.preset);
    }
    let mut o = BenchOptions::preset(preset);
    let scenes = a.scenes.clone().unwrap_or_else(|| match preset {
        Preset::Thesis => ["car", "windmill", "bunny", "buddha"]
            .map(String::from)
            .to_vec(),
        _ => vec!["default".into()],
    });
    if scenes.is_empty() {
        bail!("--scenes: no scene given");
    }
    if let Some(w) = a.width {
        o.width = w;
    }
    if let Some(h) = a.height {
        o.height = h;
    }
    if let Some(f) = a.frames {
        if f == 0 {
            bail!("--frames must be at least 1");
        }
        o.frames = f;
    }
    if let Some(r) = a.rounds {
        if !(1..=100).contains(&r) {
            bail!("--rounds = {r} must be within 1..=100");
        }
        o.rounds = r;
    }
    let rsm = a
        .rsm_size
        .unwrap_or(if preset == Preset::Quick { 128 } else { 256 });
    let mut base = Config::base(rsm);
    if preset == Preset::Thesis {
        // The thesis' configuration: one shadow map / RSM for every spot.
        base.settings.wide_spot = crate::renderer::WideSpot::Single;
    }
    apply_base(&mut base, &a.base)?;
    if preset == Preset::Quick {
        if a.axes.is_some() {
            bail!("--axes does not apply to --quick (its rows are fixed)");
        }
        if !a.base.is_empty() {
            bail!("--base does not apply to --quick (its rows are fixed)");
        }
        o.configs = super::quick_configs(&base);
        if a.no_thesis_configs {
            o.configs.retain(|c| !c.thesis);
        }
    } else {
        let axes = match &a.axes {
            Some(list) => parse_axes(list)?,
            None => Axis::all(),
        };
        o.configs = super::sweep(&base, &axes, !a.no_thesis_configs);
        if axes.is_empty() && a.axes.is_some() && preset == Preset::Thesis {
            // `--axes none` with the thesis preset: Table 5.1 only.
            o.configs.clear();
        }
    }
    if preset == Preset::Thesis {
        o.table_configs = super::table_configs(rsm);
        let ew = a.table_error_width;
        if ew == 0 {
            bail!("--table-error-width must be positive");
        }
        for t in &mut o.table {
            t.error_width = ew.min(t.width);
            t.error_height =
                ((t.height as u64 * t.error_width as u64) / t.width as u64).max(1) as u32;
        }
    }
    o.ao_rays = a.ao_rays;
    o.ao_seed = a.ao_seed;
    if let Some(spp) = a.gt_spp {
        crate::eval::reference::groundtruth::GtParams {
            spp,
            seed: a.gt_seed,
            filter: crate::eval::reference::groundtruth::PixelFilter::Center,
        }
        .validate()
        .map_err(|e| anyhow::anyhow!("{}", e.replace("--spp", "--gt-spp")))?;
        o.gt_spp = spp;
    }
    o.gt_seed = a.gt_seed;
    o.exact_rsm = rsm;
    o.pareto_metric = a.pareto_metric;
    o.tile = a.tile.max(8);
    o.ambient = a.ambient;
    o.exposure = a.exposure;
    o.cache_dir = a.cache.clone();
    o.out_dir = Some(a.out.clone());
    o.progress = ProgressMode::Auto;
    o.time_basis = a.time;
    let args: Vec<String> = std::env::args().skip(1).collect();
    o.command_line = format!("bounce {}", args.join(" "));
    Ok((o, scenes))
}

/// Run `bounce bench` (`assets`: the root for `@assets/` paths).
pub fn run_cli(a: BenchArgs, assets: &Path) -> Result<()> {
    if let Some(json) = &a.replot {
        let mut report = super::report::read_json(json)?;
        super::mark_pareto(&mut report.rows, report.meta.pareto_metric);
        for p in super::report::write_all(&report, &a.out)? {
            crate::errln!("wrote {}", p.display());
        }
        return Ok(());
    }
    if a.plan {
        return run_plan(&a, assets);
    }
    if a.speed {
        return run_speed(&a, assets);
    }
    if let Some(text) = &a.path {
        let path = crate::app::MotionPath::parse(text).map_err(anyhow::Error::msg)?;
        return run_motion(&a, path, text, assets);
    }
    let (opts, names) = options(&a)?;
    let needs_assets = names.iter().any(|n| n != "default");
    if needs_assets && !assets.is_dir() {
        bail!(
            "the assets directory {} does not exist (pass --assets DIR)",
            assets.display()
        );
    }
    let mut scenes = Vec::new();
    for n in &names {
        let t0 = std::time::Instant::now();
        let s = super::load_scene(n, assets).with_context(|| format!("scene {n}"))?;
        crate::errln!(
            "loaded {} ({} triangles) in {:.1} s",
            s.name,
            s.triangle_count(),
            t0.elapsed().as_secs_f64()
        );
        scenes.push(s);
    }
    let ctx = open_device(&a)?;
    crate::errln!(
        "bench ({:?}): {} scene(s) × {} row(s) = {} rows on {}, {} timed frame(s) each; cache {}",
        opts.preset,
        scenes.len(),
        opts.row_count(1),
        opts.row_count(scenes.len()),
        ctx.info.name,
        opts.frames,
        opts.cache_dir.display()
    );
    let report = run(&ctx, &scenes, &opts)?;
    for r in &report.rows {
        crate::outln!(
            "{:<10} {:<6} {:<22} {:>5}x{:<4} frame {:>9.2} ms  fallback {:>6.2} %  vs ground truth: AO {:.4}  indirect {:.4}  final {:.4}  FLIP {:.4}{}",
            r.scene,
            r.group,
            r.config.name,
            r.width,
            r.height,
            r.time_ms,
            100.0 * r.fallback_fraction,
            r.gt.ao.all.errors.rel_rmse,
            r.gt.indirect.all.errors.rel_rmse,
            r.gt.final_image.all.errors.rel_rmse,
            r.gt.final_image.all.flip,
            if r.pareto { "  pareto" } else { "" }
        );
    }
    crate::errln!(
        "{} rows in {:.1} s; references: {} computed, {} read from the cache",
        report.rows.len(),
        report.meta.seconds,
        report.references_computed(),
        report.references.len() - report.references_computed()
    );
    for p in &report.outputs {
        crate::errln!("wrote {}", p.display());
    }
    // Counted after the device is destroyed, so leaked objects count too.
    crate::app::finish_validation(ctx)
}

/// The named scenes (`load_scene`), after checking that the assets directory exists when
/// one of them is not the built-in one.
fn load_scenes(names: &[String], assets: &Path) -> Result<Vec<crate::scene::Scene>> {
    if names.iter().any(|n| n != "default") && !assets.is_dir() {
        bail!(
            "the assets directory {} does not exist (pass --assets DIR)",
            assets.display()
        );
    }
    names
        .iter()
        .map(|n| super::load_scene(n, assets).with_context(|| format!("scene {n}")))
        .collect()
}

/// The Vulkan device for `a` (`--device`, the `BOUNCE_*` switches), reporting what is
/// left alive when it is dropped.
fn open_device(a: &BenchArgs) -> Result<Context> {
    let mut copts = ContextOptions::from_env_checked()?;
    copts.device_filter = a.device.clone();
    copts.report_on_drop = true;
    Context::new(&copts).context("cannot initialise Vulkan")
}

/// `bounce bench --plan`.
fn run_plan(a: &BenchArgs, assets: &Path) -> Result<()> {
    let culling_scene = match a.scenes.as_ref().and_then(|v| v.first()) {
        Some(n) if n != "default" => {
            if !assets.is_dir() {
                bail!(
                    "the assets directory {} does not exist (pass --assets DIR)",
                    assets.display()
                );
            }
            let s = super::load_scene(n, assets).with_context(|| format!("scene {n}"))?;
            Some((s.name.clone(), s))
        }
        _ => None,
    };
    let frames = a.frames.unwrap_or(9);
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    let ctx = open_device(a)?;
    let md = super::plan::run(
        &ctx,
        a.width.unwrap_or(512),
        a.height.unwrap_or(512),
        frames,
        culling_scene,
        &a.out,
    )?;
    crate::out!("{md}");
    crate::app::finish_validation(ctx)
}

/// `bounce bench --path`.
fn run_motion(
    a: &BenchArgs,
    path: crate::app::MotionPath,
    path_text: &str,
    assets: &Path,
) -> Result<()> {
    if a.preset != Preset::Sweep {
        bail!("--path measures its own rows: drop --preset");
    }
    let frames = a.frames.unwrap_or(16);
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    let (mut sweep_opts, names) = options(a)?;
    if a.axes.is_none() {
        let rsm = a.rsm_size.unwrap_or(256);
        let mut base = Config::base(rsm);
        apply_base(&mut base, &a.base)?;
        sweep_opts.configs = super::sweep::motion_configs(&base, !a.no_thesis_configs);
    }
    let gt_spp = a.gt_spp.unwrap_or(512);
    let o = super::motion::MotionOptions {
        path,
        path_text: path_text.to_string(),
        frames,
        width: a.width.or(a.height).unwrap_or(256),
        height: a.height.or(a.width).unwrap_or(256),
        configs: sweep_opts.configs,
        gt_spp,
        gt_seed: a.gt_seed,
        ambient: a.ambient,
        exposure: a.exposure,
        cache_dir: a.cache.clone(),
        out_dir: Some(a.out.clone()),
        progress: ProgressMode::Auto,
        command_line: sweep_opts.command_line,
    };
    let scenes = load_scenes(&names, assets)?;
    // Before the device: a path a scene cannot follow fails at once.
    for s in &scenes {
        path.check(s, frames)
            .map_err(|e| anyhow::anyhow!("scene {}: {e}", s.name))?;
    }
    let ctx = open_device(a)?;
    crate::errln!(
        "bench --path: {} scene(s) × {} row(s), {} frames each at {}x{}; truth {} samples/pixel, cache {}",
        scenes.len(),
        o.configs.len(),
        o.frames,
        o.width,
        o.height,
        o.gt_spp,
        o.cache_dir.display()
    );
    let rows = super::motion::run(&ctx, &scenes, &o)?;
    let provenance = super::provenance(&ctx);
    crate::out!("{}", super::motion::markdown(&rows, &o, &provenance));
    for p in super::motion::write_all(&rows, &o, &provenance, &a.out)? {
        crate::errln!("wrote {}", p.display());
    }
    crate::app::finish_validation(ctx)
}

/// `bounce bench --speed`.
fn run_speed(a: &BenchArgs, assets: &Path) -> Result<()> {
    let names: Vec<String> = match &a.scenes {
        Some(v) => v.clone(),
        None => ["default", "bunny", "car", "buddha"]
            .map(String::from)
            .to_vec(),
    };
    let sizes: Vec<(u32, u32)> = match (a.width, a.height) {
        (None, None) => super::speed::SIZES.to_vec(),
        (w, h) => {
            let w = w.or(h).unwrap_or(512);
            vec![(w, h.unwrap_or(w))]
        }
    };
    let frames = a.frames.unwrap_or(5);
    let rounds = a.rounds.unwrap_or(3);
    if frames == 0 || rounds == 0 {
        bail!("--frames and --rounds must be at least 1");
    }
    let scenes = load_scenes(&names, assets)?;
    let ctx = open_device(a)?;
    let md = super::speed::run(&ctx, &scenes, &sizes, frames, rounds, &a.out)?;
    crate::out!("{md}");
    crate::app::finish_validation(ctx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        bench: BenchArgs,
    }

    fn configs(args: &[&str]) -> Result<Vec<Config>> {
        let cli = Cli::try_parse_from(std::iter::once("bench").chain(args.iter().copied()))?;
        Ok(options(&cli.bench)?.0.configs)
    }

    #[test]
    fn base_changes_the_sweeps_centre() {
        let v = configs(&[
            "--base",
            "rsm-samples=150,fallback=gather",
            "--axes",
            "fallback-samples",
            "--no-thesis-configs",
        ])
        .unwrap();
        let base = v.iter().find(|c| c.name == "base").unwrap();
        let i = &base.settings.indirect;
        assert_eq!(
            (i.samples, i.fallback_sample_count(), i.fallback),
            (150, 150, crate::passes::indirect::Fallback::Gather)
        );
        let f = v.iter().find(|c| c.name == "fallback-samples=400").unwrap();
        let i = &f.settings.indirect;
        assert_eq!((i.samples, i.fallback_sample_count()), (150, 400));
        // A number axis takes any number.
        let v = configs(&["--base", "rsm-samples=300", "--axes", "none"]).unwrap();
        assert_eq!(v[0].settings.indirect.samples, 300);
    }

    #[test]
    fn base_errors_name_the_problem() {
        let err = |args: &[&str]| configs(args).unwrap_err().to_string();
        assert!(err(&["--base", "rsm-samples"]).contains("is not AXIS=VALUE"));
        assert!(err(&["--base", "nonsense=1"]).contains("unknown axis \"nonsense\""));
        let e = err(&["--base", "fallback=sometimes"]);
        assert!(
            e.contains("\"sometimes\" is not a value of fallback") && e.contains("hierarchical"),
            "{e}"
        );
        assert!(err(&["--quick", "--base", "rsm-samples=100"]).contains("does not apply"));
    }
}
