//! `bounce`: render, measure and compare the thesis pipeline from the command line.

use anyhow::{bail, Context as _, Result};
use bounce::gpu::{Context, ContextOptions};
use bounce::passes::indirect::{IndirectSettings, Weights};
use bounce::passes::ssao::{Blur, SsaoSettings};
use bounce::renderer::{Settings, View};
use bounce::scene::Scene;
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bounce",
    version,
    about = "SSAO + one-bounce indirect light (Lin 2010) on Vulkan"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render N frames offscreen: PNG (+ EXR) of the last, per-pass GPU timing table.
    Render(RenderArgs),
    /// List the Vulkan devices and which one would be picked.
    Devices(DeviceArgs),
}

#[derive(Args)]
struct DeviceArgs {
    /// Pick the first device whose name contains this (case-insensitive).
    #[arg(long)]
    device: Option<String>,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (TOML) or `default` for the built-in three-colour room.
    #[arg(long, default_value = "default")]
    scene: String,
    /// Root for `@assets/...` model paths in scene files.
    #[arg(long)]
    assets: Option<PathBuf>,
    #[arg(long, default_value_t = 512)]
    width: u32,
    #[arg(long, default_value_t = 512)]
    height: u32,
    /// sRGB PNG of the final image.
    #[arg(long, default_value = "out.png")]
    out: PathBuf,
    /// Linear OpenEXR of the final image.
    #[arg(long)]
    exr: Option<PathBuf>,
    /// Per-pass timings and run facts as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Frames to render; timings are medians over frames after the first.
    #[arg(long, default_value_t = 10)]
    frames: u32,
    /// Pick the first Vulkan device whose name contains this (case-insensitive).
    #[arg(long)]
    device: Option<String>,
    /// Shadow map / reflective shadow map resolution (square).
    #[arg(long = "rsm-size", alias = "shadow-size", default_value_t = 512)]
    rsm_size: u32,
    /// Eq. 3 samples per indirect gather.
    #[arg(long, default_value_t = 200)]
    rsm_samples: u32,
    /// r_max of Eq. 3 in RSM texture units (fraction of the map).
    #[arg(long, default_value_t = 0.3)]
    rsm_radius: f32,
    /// Sample weights: the thesis' ξ1² or the unbiased ξ1.
    #[arg(long, value_enum, default_value = "thesis")]
    rsm_weights: Weights,
    /// Indirect resolution: 1/16, 1/8, 1/4, 1/2 or 1 (samples per pixel along each axis).
    #[arg(long, default_value = "1/8", value_parser = parse_scale)]
    indirect_scale: u32,
    #[arg(long)]
    no_indirect: bool,
    /// Gather at every pixel instead of interpolating from the low-resolution samples.
    #[arg(long)]
    no_interpolation: bool,
    /// Interpolation: largest distance to a low-res sample, in low-res spacings.
    #[arg(long, default_value_t = 2.0)]
    interp_position: f32,
    /// Interpolation: largest normal difference to a low-res sample, degrees.
    #[arg(long, default_value_t = 25.0)]
    interp_normal: f32,
    /// Multiplier of the indirect term.
    #[arg(long, default_value_t = 1.0)]
    indirect_intensity: f32,
    #[arg(long)]
    no_shadows: bool,
    /// Ambient radiance added as albedo · ambient.
    #[arg(long, default_value_t = 0.0)]
    ambient: f32,
    /// Exposure multiplier applied before clamping to the display range.
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
    /// SSAO samples per pixel (4-64).
    #[arg(long, default_value_t = 16)]
    ssao_samples: u32,
    /// SSAO world-space radius (default: 10 % of the scene's bounding-box diagonal).
    #[arg(long)]
    ssao_radius: Option<f32>,
    /// Blur removing the 4×4 noise pattern: the thesis' box or the edge-aware bilateral.
    #[arg(long, value_enum, default_value = "bilateral")]
    ssao_blur: Blur,
    #[arg(long)]
    no_ssao: bool,
    /// Write this buffer instead of the final image.
    #[arg(long, value_enum, default_value = "final")]
    view: View,
    /// Uniform scale of the whole scene (camera, light and geometry), for stress tests.
    #[arg(long, default_value_t = 1.0)]
    scale: f32,
}

/// "1/8" → 8, "1" → 1.
fn parse_scale(s: &str) -> Result<u32, String> {
    let d = match s.trim().split_once('/') {
        Some((n, d)) if n.trim() == "1" => d.trim(),
        Some(_) => return Err(format!("{s:?}: expected 1/N")),
        None => s.trim(),
    };
    match d.parse::<u32>() {
        Ok(v @ (1 | 2 | 4 | 8 | 16)) => Ok(v),
        _ => Err(format!("{s:?}: expected one of 1/16, 1/8, 1/4, 1/2, 1")),
    }
}

/// `--assets` or `../shared/assets` (from the working directory, then from the source tree).
fn assets_root(arg: &Option<PathBuf>) -> PathBuf {
    if let Some(p) = arg {
        return p.clone();
    }
    let cwd = PathBuf::from("../shared/assets");
    if cwd.is_dir() {
        return cwd;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets")
}

fn load_scene(name: &str, assets: &Option<PathBuf>) -> Result<Scene> {
    if name == "default" {
        return Ok(Scene::default_scene());
    }
    Ok(bounce::scene::load_scene_file(
        Path::new(name),
        &assets_root(assets),
    )?)
}

fn context(device: Option<String>) -> Result<Context> {
    let mut opts = ContextOptions::from_env();
    opts.device_filter = device;
    Context::new(&opts).context("cannot initialise Vulkan")
}

fn render(a: RenderArgs) -> Result<()> {
    if !(a.scale.is_finite() && a.scale > 0.0) {
        bail!("--scale = {} must be a positive number", a.scale);
    }
    let mut scene = load_scene(&a.scene, &a.assets)?;
    if a.scale != 1.0 {
        scene = scene.scaled(a.scale);
    }
    let ctx = context(a.device)?;
    let settings = Settings {
        width: a.width,
        height: a.height,
        shadow_map_size: a.rsm_size,
        shadows: !a.no_shadows,
        ambient: a.ambient,
        exposure: a.exposure,
        ssao: SsaoSettings {
            enabled: !a.no_ssao,
            samples: a.ssao_samples,
            radius: a.ssao_radius.map(|r| r * a.scale),
            blur: a.ssao_blur,
            ..SsaoSettings::default()
        },
        indirect: IndirectSettings {
            enabled: !a.no_indirect,
            samples: a.rsm_samples,
            radius: a.rsm_radius,
            scale: a.indirect_scale,
            interpolation: !a.no_interpolation,
            position_threshold: a.interp_position,
            normal_threshold_deg: a.interp_normal,
            weights: a.rsm_weights,
            intensity: a.indirect_intensity,
        },
        view: a.view,
        ..Settings::default()
    };
    eprintln!(
        "rendering {} ({} triangles) at {}x{} on {}, {} frame(s)",
        scene.name,
        scene.triangle_count(),
        a.width,
        a.height,
        ctx.info.name,
        a.frames
    );
    let r = bounce::app::render(&ctx, &scene, &settings, a.frames)?;
    bounce::output::write_png(&a.out, r.images.width, r.images.height, &r.images.ldr)?;
    eprintln!("wrote {}", a.out.display());
    if let Some(exr) = &a.exr {
        bounce::output::write_exr(exr, r.images.width, r.images.height, &r.images.hdr)?;
        eprintln!("wrote {}", exr.display());
    }
    print!("{}", r.stats.table());
    if let Some(path) = &a.stats {
        r.stats.write_json(path)?;
        eprintln!("wrote {}", path.display());
    }
    if ctx.validation_enabled() {
        let n = ctx.validation_message_count();
        eprintln!("validation: {n} message(s)");
        if n > 0 {
            bail!("{n} Vulkan validation message(s) were reported (see the log above)");
        }
    }
    Ok(())
}

fn devices(a: DeviceArgs) -> Result<()> {
    let ctx = context(a.device)?;
    println!(
        "selected: {} ({}, Vulkan {}), timestampValidBits = {}, timestampPeriod = {} ns",
        ctx.info.name,
        ctx.info.device_type,
        ctx.info.api_version,
        ctx.info.timestamp_valid_bits,
        ctx.info.timestamp_period_ns
    );
    Ok(())
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render(a),
        Command::Devices(a) => devices(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
