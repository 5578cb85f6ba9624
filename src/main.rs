//! `bounce`: render, measure and compare the thesis pipeline from the command line.

use anyhow::{bail, Context as _, Result};
use bounce::gpu::{Context, ContextOptions};
use bounce::passes::composite::AoTerm;
use bounce::passes::gbuffer::AlbedoFormat;
use bounce::passes::indirect::{IndirectSettings, InterpTest, Visibility, Weights};
use bounce::passes::ssao::{Blur, SsaoSettings};
use bounce::renderer::{Settings, View};
use bounce::scene::Scene;
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bounce",
    version = env!("VERSION_WITH_COMMIT"),
    about = "SSAO + one-bounce indirect light (Lin 2010) on Vulkan",
    after_help = bounce::env::help()
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render N frames offscreen: PNG (+ EXR) of the last, per-pass GPU timing table.
    Render(RenderArgs),
    /// Ground truth for the same camera: ray-traced AO (CPU) or the exact indirect model (GPU).
    #[command(subcommand)]
    Reference(ReferenceCommand),
    /// RMSE, PSNR and mean absolute error between two images (linear EXR or sRGB PNG).
    Compare(CompareArgs),
    /// List every Vulkan device (type, driver, Vulkan version, timestamps) and which one
    /// would be picked.
    Devices(DeviceArgs),
    /// Interactive window: the same frame as `render`, presented live, with controls
    /// (H prints them), live per-pass timings and `--script` for unattended runs.
    View(ViewArgs),
    /// Frame time vs error over a sweep of settings (CSV, JSON, Pareto plot, markdown);
    /// `--preset thesis` reproduces the thesis' Table 5.1, `--quick` is a CI smoke run.
    Bench(bounce::bench::BenchArgs),
    /// Write the scene as a Mitsuba 3 scene (XML, PLY meshes, textures) to cross-check
    /// `reference` against Mitsuba's path tracer (docs/ground-truth.md).
    ExportMitsuba(ExportMitsubaArgs),
}

#[derive(Args)]
struct ExportMitsubaArgs {
    /// Scene file (TOML) or `default` for the built-in three-colour room.
    scene: PathBuf,
    /// Root for `@assets/...` model paths in scene files.
    #[arg(long)]
    assets: Option<PathBuf>,
    /// Output folder (created): scene.xml, meshes/, textures/.
    #[arg(long)]
    out: PathBuf,
    /// Film size and samples per pixel (overridable: `-D resx=`, `-D resy=`, `-D spp=`).
    #[arg(long, default_value_t = 256, allow_negative_numbers = true)]
    width: u32,
    #[arg(long, default_value_t = 256, allow_negative_numbers = true)]
    height: u32,
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true)]
    spp: u32,
    /// 3 = direct light + one diffuse bounce, 2 = direct light only (`-D max_depth=`).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    max_depth: u32,
}

#[derive(Subcommand)]
enum ReferenceCommand {
    /// Ray-traced ambient occlusion with the same radius and falloff as SSAO (CPU, BVH,
    /// all cores). Writes an EXR (or PNG) of AO per pixel.
    Ao(ReferenceAoArgs),
    /// Eq. 2 over every RSM texel at every pixel (GPU, tile by tile). Writes the exact
    /// indirect irradiance as EXR and prints the sampled + interpolated result's error.
    Indirect(ReferenceIndirectArgs),
    /// Physical ground truth (CPU path tracer, all cores): direct light and exactly one
    /// diffuse bounce, both with shadow rays. Writes the final radiance to --exr and,
    /// beside it, NAME.direct.exr, NAME.indirect.exr (radiance) and NAME.irradiance.exr
    /// (the E_indirect of `--view indirect`), and prints its own noise estimate.
    Groundtruth(ReferenceGtArgs),
}

#[derive(Args)]
struct ReferenceAoArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    out: OutputArgs,
    /// World-space radius, as SSAO's `--ssao-radius` (default: 10 % of the scene's
    /// bounding-box diagonal).
    #[arg(long, allow_negative_numbers = true)]
    ssao_radius: Option<f32>,
    /// Cosine-weighted rays per pixel.
    #[arg(long, default_value_t = 256)]
    rays: u32,
    /// Seed of the ray directions (the same seed gives the same image).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(Args)]
struct ReferenceIndirectArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    display: DisplayArgs,
    #[command(flatten)]
    technique: TechniqueArgs,
    /// The exact irradiance as OpenEXR (a .png name is written as .exr), with PNG
    /// previews of the exact and the sampled result beside it.
    #[arg(long, default_value = "out.exr")]
    out: PathBuf,
    #[command(flatten)]
    device: DeviceArgs,
    /// Pixels per tile edge (one GPU submission per tile).
    #[arg(long, default_value_t = 32)]
    tile: u32,
}

#[derive(Args)]
struct ReferenceGtArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    display: DisplayArgs,
    /// The final radiance (OpenEXR); NAME.direct.exr, NAME.indirect.exr,
    /// NAME.irradiance.exr and a PNG preview (exposure, tone mapping) go beside it.
    #[arg(long, default_value = "out.exr")]
    exr: PathBuf,
    /// Samples per pixel (bounce paths; split into two halves for the noise estimate).
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true)]
    spp: u32,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Camera rays through pixel centres (as the rasterized G-buffer) or spread uniformly
    /// over each pixel (an anti-aliased image, to compare with a box-filtered renderer).
    #[arg(long, value_enum, default_value = "center")]
    pixel_filter: bounce::reference::groundtruth::PixelFilter,
}

#[derive(Args)]
struct CompareArgs {
    /// The image under test.
    a: PathBuf,
    /// The reference.
    b: PathBuf,
    /// Only pixels whose mask value (red channel) is above 0.5.
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Write the statistics as JSON (`-`: to stdout instead of the text line).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write |A − B| (mean over channels) as a PNG, scaled so the largest difference is white.
    #[arg(long)]
    diff: Option<PathBuf>,
}

#[derive(Args)]
struct ViewArgs {
    // --width/--height: the window's initial size (the render resolution follows it).
    #[command(flatten)]
    frame: FrameArgs,
    #[command(flatten)]
    device: DeviceArgs,
    /// Present without vsync (MAILBOX, else IMMEDIATE) for profiling; default FIFO.
    #[arg(long)]
    no_vsync: bool,
    /// Timed commands (`frame N key I`, `frame 20 resize 320 200`, ...; see src/view/script.rs).
    #[arg(long)]
    script: Option<PathBuf>,
}

#[derive(Args, Clone)]
struct DeviceArgs {
    /// Pick the first Vulkan device whose name contains this (case-insensitive).
    #[arg(long)]
    device: Option<String>,
}

// The flags come in groups, and each verb flattens only the groups it uses, so that a flag
// a verb would ignore is a usage error (`bounce view --out x.png` is rejected by clap).

/// Which scene, where its models are, at what scale.
#[derive(Args, Clone)]
struct SceneArgs {
    /// `default` (the built-in three-colour room), a .toml, .gltf, .glb or .obj file, or
    /// the name of a file in scenes/ (`bunny` → scenes/bunny.toml).
    #[arg(long, default_value = "default")]
    scene: PathBuf,
    /// Root for `@assets/...` model paths in scene files.
    #[arg(long)]
    assets: Option<PathBuf>,
    /// Uniform scale of the whole scene (camera, light and geometry), for stress tests.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    scale: f32,
}

/// The image size.
#[derive(Args, Clone)]
struct SizeArgs {
    /// Image width in pixels.
    #[arg(long, default_value_t = 512, allow_negative_numbers = true)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 512, allow_negative_numbers = true)]
    height: u32,
}

/// How the display (PNG, window) image is made from the linear one.
#[derive(Args, Clone)]
struct DisplayArgs {
    /// Exposure multiplier of the display (PNG) image, before tone mapping; the HDR
    /// (EXR) image stays linear. Default: the scene file's `[display] exposure`, else 1.
    #[arg(long, allow_negative_numbers = true)]
    exposure: Option<f32>,
    /// Tone mapping of the display image: none (clamp; for measurement), reinhard or
    /// aces. Default: the scene file's `[display] tonemap`, else none.
    #[arg(long, value_enum)]
    tonemap: Option<bounce::output::Tonemap>,
}

impl DisplayArgs {
    /// The flag, else the scene file's `[display] exposure`, else 1.
    fn exposure_or(&self, display: bounce::scene::Display) -> f32 {
        self.exposure.or(display.exposure).unwrap_or(1.0)
    }
    /// The flag, else the scene file's `[display] tonemap`, else none.
    fn tonemap_or(&self, display: bounce::scene::Display) -> bounce::output::Tonemap {
        self.tonemap.or(display.tonemap).unwrap_or_default()
    }
}

/// The frame's settings: the techniques and their parameters (become `Settings`).
#[derive(Args, Clone)]
struct TechniqueArgs {
    /// Shadow map / reflective shadow map resolution (square).
    #[arg(
        long = "rsm-size",
        alias = "shadow-size",
        default_value_t = 512,
        allow_negative_numbers = true
    )]
    rsm_size: u32,
    /// Eq. 3 samples per indirect gather.
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    rsm_samples: u32,
    /// r_max of Eq. 3 in RSM texture units (fraction of the map).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    rsm_radius: f32,
    /// Sample weights: the thesis' ξ1² or the unbiased ξ1 (default; 3-4× less error).
    #[arg(long, value_enum, default_value = "unbiased")]
    rsm_weights: Weights,
    /// Indirect resolution: 1/16, 1/8, 1/4, 1/2 or 1 (samples per pixel along each axis).
    #[arg(long, default_value = "1/8", value_parser = parse_scale)]
    indirect_scale: u32,
    /// No indirect light (no RSM colour targets, no indirect passes).
    #[arg(long)]
    no_indirect: bool,
    /// Gather at every pixel instead of interpolating from the low-resolution samples.
    #[arg(long)]
    no_interpolation: bool,
    /// Interpolation: largest distance to a low-res sample, in low-res spacings.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    interp_position: f32,
    /// Interpolation: largest normal difference to a low-res sample, degrees.
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
    interp_normal: f32,
    /// Multiplier of the indirect term.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    indirect_intensity: f32,
    /// Visibility of the pixel lights: off (the thesis: light leaks through objects), rsm
    /// (march each pixel light's segment to the receiver through the RSM) or rsm-camera
    /// (the default: a point hidden from the light must also be hidden from the camera).
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().visibility)]
    visibility: Visibility,
    /// Points tested along each segment with --visibility rsm or rsm-camera (1-16).
    #[arg(long, default_value_t = IndirectSettings::default().visibility_steps, allow_negative_numbers = true)]
    visibility_steps: u32,
    /// How far behind the light's visible surface a point counts as inside an object,
    /// as a fraction of the scene's bounding-box diagonal (0-1].
    #[arg(long, default_value_t = IndirectSettings::default().visibility_thickness, allow_negative_numbers = true)]
    visibility_thickness: f32,
    /// Rotate the Eq. 3 pattern per pixel (4×4 interleave), decorrelating neighbours'
    /// noise: true or false.
    #[arg(long, default_value_t = IndirectSettings::default().rotate, action = clap::ArgAction::Set)]
    rotate: bool,
    /// Joint bilateral filter (position, normal) of the low-resolution indirect samples
    /// before the interpolation: true or false.
    #[arg(long, default_value_t = IndirectSettings::default().denoise, action = clap::ArgAction::Set)]
    denoise: bool,
    /// Interpolation's position test: distance (the thesis) or plane (tangent plane; no
    /// streaks on walls seen at grazing angles).
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().interp_test)]
    interp_test: InterpTest,
    /// Precision of the G-buffer albedo: unorm (8-bit linear), srgb (8-bit sRGB) or f16.
    #[arg(long, value_enum, default_value_t = Settings::default().albedo)]
    albedo: AlbedoFormat,
    /// Which terms the AO darkens: all (indirect and ambient, the thesis) or ambient.
    #[arg(long, value_enum, default_value_t = Settings::default().ao_term)]
    ao_on: AoTerm,
    /// No shadow map test in the direct light.
    #[arg(long)]
    no_shadows: bool,
    /// A spot wider than 60° (outer half-angle; shared.h WIDE_SPOT_DEG): cube = the
    /// point light's six cube faces with the cone falloff, faces outside the cone not
    /// rendered; single = one perspective map enclosing the cone (the thesis').
    #[arg(long, value_enum, default_value = "cube")]
    wide_spot: bounce::renderer::WideSpot,
    /// Ambient radiance added as albedo · ambient.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    ambient: f32,
    /// SSAO samples per pixel (4-64).
    #[arg(long, default_value_t = 16, allow_negative_numbers = true)]
    ssao_samples: u32,
    /// SSAO world-space radius (default: 10 % of the scene's bounding-box diagonal).
    #[arg(long, allow_negative_numbers = true)]
    ssao_radius: Option<f32>,
    /// Blur removing the 4×4 noise pattern: the thesis' box or the edge-aware bilateral.
    #[arg(long, value_enum, default_value = "bilateral")]
    ssao_blur: Blur,
    /// No ambient occlusion (no SSAO passes or targets).
    #[arg(long)]
    no_ssao: bool,
    /// Re-render the shadow map and RSM every frame even when the light, the geometry and
    /// the RSM settings are unchanged.
    #[arg(long)]
    no_light_cache: bool,
    /// Draw every submesh in every view (no frustum culling).
    #[arg(long)]
    no_culling: bool,
    /// Let the screen-space passes do (and discard) their work on background pixels; for
    /// measuring what skipping them saves.
    #[arg(long)]
    no_background_skip: bool,
    /// Record and allocate every pass even when nothing consumes its outputs (AO off,
    /// indirect off, a buffer view): the reference the pruned frame must equal.
    #[arg(long)]
    no_prune: bool,
    /// Submit and wait after every pass, so that each pass's time is its own (per-pass
    /// times on lavapipe are otherwise not trustworthy; README, "Reading the timings"). Adds the
    /// CPU time of each pass's own submission to the table and the stats.
    #[arg(long)]
    serialize_passes: bool,
    /// The SSAO blur's 4×4 footprint as two separable passes of four taps (exact for
    /// `--ssao-blur box`, an approximation of the bilateral blur) or one 2D pass of 16.
    #[arg(long, value_enum, default_value_t = bounce::passes::ssao::SsaoSettings::default().blur_kernel)]
    ssao_blur_kernel: bounce::passes::ssao::BlurKernel,
    /// SSAO at every pixel (`full`, the thesis) or at one pixel per 2×2 block, blurred at
    /// that resolution and upsampled depth-aware (`half`).
    #[arg(long, value_enum, default_value_t = bounce::passes::ssao::SsaoSettings::default().resolution)]
    ssao_res: bounce::passes::ssao::AoResolution,
    /// Pixels the interpolation cannot serve: `hierarchical` interpolates them from
    /// samples gathered at 1/4, then 1/2 resolution where pixels failed, and gathers in
    /// full only what neither level serves; `gather` (the thesis) gathers at
    /// once.
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().fallback)]
    fallback: bounce::passes::indirect::Fallback,
    /// Temporal accumulation: average each pixel's indirect light over up to N frames
    /// (reprojected; history rejected where another surface was seen; the pattern turns
    /// every frame). 0 = off. With `render --frames F`, the image is frame F's.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    accumulate: u32,
    /// Flux importance sampling: per receiver, M RSM texels drawn over the whole map in
    /// proportion to their flux, added to the --rsm-samples disc samples and combined
    /// with them by multiple importance sampling (reaches texels the disc misses:
    /// receivers outside the light's frustum, far cube faces). 0 = off (the thesis).
    /// Needs --rsm-weights unbiased (the default).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    flux_samples: u32,
    /// How --flux-samples combine with the disc: `balance` (multiple importance sampling
    /// over the whole map) or `outside` (the disc keeps its disc, the flux samples
    /// estimate only the texels beyond r_max).
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().flux_combine)]
    flux_combine: bounce::passes::indirect::FluxCombine,
}

/// The image files written.
#[derive(Args, Clone)]
struct OutputArgs {
    /// The image; its extension picks the format: .png = the sRGB display image
    /// (exposure, tone mapping), .exr = the linear HDR image.
    #[arg(long, default_value = "out.png")]
    out: PathBuf,
    /// Also the linear HDR image as OpenEXR (must end in .exr).
    #[arg(long)]
    exr: Option<PathBuf>,
}

/// What one frame is: the groups `render` and `view` share.
#[derive(Args, Clone)]
struct FrameArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    display: DisplayArgs,
    #[command(flatten)]
    technique: TechniqueArgs,
    /// The buffer written instead of the final image (`view`: shown at start; V and
    /// Shift+V cycle through them).
    #[arg(long, value_enum, default_value = "final")]
    view: View,
}

impl FrameArgs {
    fn scene(&self) -> Result<(Scene, bounce::scene::Display)> {
        scene_of(&self.scene)
    }
    fn settings(&self, display: bounce::scene::Display) -> Settings {
        settings_of(
            &self.scene,
            &self.size,
            &self.display,
            &self.technique,
            self.view,
            display,
        )
    }
}

#[derive(Args, Clone)]
struct RenderArgs {
    #[command(flatten)]
    frame: FrameArgs,
    #[command(flatten)]
    out: OutputArgs,
    /// Per-pass timings and run facts as JSON (docs/stats-format.md); `-` writes it to
    /// stdout (the timing table then goes to stderr).
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Frames to render; timings are medians over frames after the first.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
    frames: u32,
    /// Long-run check: after a warm-up of min(100, frames/10) frames, resident memory and
    /// gpu-allocator's allocations must stay flat (≤ 16 MiB growth, same allocation count).
    #[arg(long)]
    check_leaks: bool,
    /// Camera path: orbit the camera about its target by this many degrees over the
    /// frames (camera-only motion; the shadow map and RSM are reused).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    orbit: f32,
    #[command(flatten)]
    device: DeviceArgs,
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

fn context(device: Option<String>) -> Result<Context> {
    let mut opts = ContextOptions::from_env_checked()?;
    opts.device_filter = device;
    // Every exit path, failures included, reports the validation count (printed at drop,
    // after vkDestroyDevice).
    opts.report_on_drop = true;
    let ctx = Context::new(&opts).context("cannot initialise Vulkan")?;
    let i = &ctx.info;
    log::info!(
        "device: {} ({}, Vulkan {}, driverVersion {:#x}), timestamps {} bits × {} ns, validation {}",
        i.name,
        i.device_type,
        i.api_version,
        i.driver_version,
        i.timestamp_valid_bits,
        i.timestamp_period_ns,
        if ctx.validation_enabled() { "on" } else { "off" }
    );
    Ok(ctx)
}

/// `RUST_LOG=info`: the settings and the frame plan before the first frame.
fn log_plan(settings: &Settings) {
    log::info!(
        "settings: {}x{}, RSM {}, SSAO {} ({} samples), indirect {} ({} samples, 1/{}), exposure {}, tonemap {:?}, view {:?}",
        settings.width,
        settings.height,
        settings.shadow_map_size,
        settings.ssao.enabled,
        settings.ssao.samples,
        settings.indirect.enabled,
        settings.indirect.samples,
        settings.indirect.scale,
        settings.exposure,
        settings.tonemap,
        settings.view
    );
    for p in bounce::renderer::frame_plan(settings) {
        log::info!(
            "pass plan: {:<22} {:?} reads {:?} writes {:?}",
            p.decl.name,
            p.status,
            p.decl.reads.iter().map(|r| r.name()).collect::<Vec<_>>(),
            p.decl.writes.iter().map(|r| r.name()).collect::<Vec<_>>()
        );
    }
}

/// The scene and its file's display settings (`[display]`).
fn scene_of(a: &SceneArgs) -> Result<(Scene, bounce::scene::Display)> {
    if !(a.scale.is_finite() && a.scale > 0.0) {
        bail!("--scale = {} must be a positive number", a.scale);
    }
    let loaded = bounce::scene::load(&a.scene, &assets_root(&a.assets))?;
    let display = loaded.display;
    let mut scene = loaded.scene;
    if a.scale != 1.0 {
        scene = scene.scaled(a.scale);
        // The loader bounds coordinates by MAX_COORDINATE; the scaled scene must obey too.
        let (lo, hi) = scene.bounds();
        let far = lo
            .abs()
            .max(hi.abs())
            .max_element()
            .max(scene.camera.eye.abs().max_element());
        let max = bounce::scene::MAX_COORDINATE;
        let near_ok = scene.camera.near.is_finite() && scene.camera.near > 0.0;
        if !(far.is_finite() && far as f64 <= max as f64 && near_ok) {
            bail!("--scale {} puts the scene {far:e} from the origin (the limit is {max:e}) or makes the camera's near plane vanish", a.scale);
        }
    }
    Ok((scene, display))
}

/// The settings from the flags; exposure and tone mapping fall back to the scene file's.
fn settings_of(
    scene: &SceneArgs,
    size: &SizeArgs,
    shown: &DisplayArgs,
    a: &TechniqueArgs,
    view: View,
    display: bounce::scene::Display,
) -> Settings {
    Settings {
        width: size.width,
        height: size.height,
        shadow_map_size: a.rsm_size,
        shadows: !a.no_shadows,
        wide_spot: a.wide_spot,
        ambient: a.ambient,
        exposure: shown.exposure_or(display),
        tonemap: shown.tonemap_or(display),
        ssao: SsaoSettings {
            enabled: !a.no_ssao,
            samples: a.ssao_samples,
            radius: a.ssao_radius.map(|r| r * scene.scale),
            blur: a.ssao_blur,
            blur_kernel: a.ssao_blur_kernel,
            resolution: a.ssao_res,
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
            visibility: a.visibility,
            visibility_steps: a.visibility_steps,
            visibility_thickness: a.visibility_thickness,
            rotate: a.rotate,
            denoise: a.denoise,
            interp_test: a.interp_test,
            fallback: a.fallback,
            accumulate: a.accumulate,
            flux_samples: a.flux_samples,
            flux_combine: a.flux_combine,
        },
        albedo: a.albedo,
        ao_term: a.ao_on,
        view,
        cull: !a.no_culling,
        cache_light: !a.no_light_cache,
        skip_background: !a.no_background_skip,
        prune: !a.no_prune,
        serialize_passes: a.serialize_passes,
        ..Settings::default()
    }
}

/// Destroy the context, then report the validation messages of the whole run, including
/// those the layer emits at vkDestroyDevice (leaked objects).
fn check_validation(ctx: Context) -> Result<()> {
    bounce::app::finish_validation(ctx)
}

fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} tiles, {elapsed} elapsed, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// Checks the outputs of `render`-like commands before any work: formats from the
/// extensions, writable directories, no path given twice.
fn check_render_outputs(a: &OutputArgs, stats: Option<&PathBuf>) -> Result<()> {
    bounce::output::ImageFormat::of("--out", &a.out)?;
    if let Some(exr) = &a.exr {
        if bounce::output::ImageFormat::of("--exr", exr)? != bounce::output::ImageFormat::Exr {
            bail!(
                "--exr {}: the linear HDR image must be written as .exr (use --out for a PNG)",
                exr.display()
            );
        }
    }
    let mut outputs: Vec<(&str, &Path)> = vec![("--out", a.out.as_path())];
    if let Some(p) = &a.exr {
        outputs.push(("--exr", p));
    }
    if let Some(p) = stats {
        outputs.push(("--stats", p));
    }
    bounce::output::check_outputs(&outputs)
}

fn render(a: RenderArgs) -> Result<()> {
    check_render_outputs(&a.out, a.stats.as_ref())?;
    let (scene, display) = a.frame.scene()?;
    let settings = a.frame.settings(display);
    let ctx = context(a.device.device.clone())?;
    settings.validate(&ctx)?;
    eprintln!(
        "rendering {} ({} triangles) at {}x{} on {}, {} frame(s)",
        scene.name,
        scene.triangle_count(),
        settings.width,
        settings.height,
        ctx.info.name,
        a.frames
    );
    let mut leaks = bounce::app::LeakCheck::new(a.frames);
    let progress = a.frames >= 1000;
    let path = bounce::app::CameraPath { orbit_deg: a.orbit };
    log_plan(&settings);
    let r = bounce::app::render_path(&ctx, &scene, &settings, a.frames, path, |i| {
        if i == 0 && log::log_enabled!(log::Level::Info) {
            let (bytes, n) = ctx.allocation_report();
            log::info!(
                "allocations after frame 1: {n} ({:.1} MiB)",
                bytes as f64 / 1048576.0
            );
            for name in ctx.allocation_names() {
                log::debug!("allocation: {name}");
            }
        }
        if !a.check_leaks {
            return;
        }
        leaks.observe(&ctx, i);
        if progress && (i + 1) % 1000 == 0 {
            eprintln!(
                "frame {}/{}: resident {} MiB",
                i + 1,
                a.frames,
                bounce::app::resident_bytes().unwrap_or(0) >> 20
            );
        }
    })?;
    for (i, f) in r.frames.iter().enumerate() {
        let total: f64 = f.iter().map(|p| p.ms).sum();
        log::debug!(
            "frame {}: {total:.3} ms GPU: {}",
            i + 1,
            f.iter()
                .map(|p| format!("{} {:.3}", p.name, p.ms))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    log::info!(
        "timings: frame {:.3} ms (sum of pass medians), {:.3} ms CPU wall",
        r.stats.frame_ms,
        r.stats.frame_wall_ms
    );
    bounce::output::write_image(
        &a.out.out,
        r.images.width,
        r.images.height,
        &r.images.ldr,
        &r.images.hdr,
    )?;
    eprintln!("wrote {}", a.out.out.display());
    if let Some(exr) = &a.out.exr {
        bounce::output::write_exr(exr, r.images.width, r.images.height, &r.images.hdr)?;
        eprintln!("wrote {}", exr.display());
    }
    if a.stats.as_deref().is_some_and(bounce::output::is_stdout) {
        eprint!("{}", r.stats.table());
    } else {
        bounce::output::print_stdout(&r.stats.table());
    }
    if let Some(path) = &a.stats {
        r.stats.write_json(path)?;
        if !bounce::output::is_stdout(path) {
            eprintln!("wrote {}", path.display());
        }
    }
    if a.check_leaks {
        bounce::output::print_stdout(&format!("{}\n", leaks.verdict()?));
    }
    check_validation(ctx)
}

/// The CPU references allocate per pixel on the host: the same size limit as the GPU's.
fn check_reference_size(r: &SizeArgs) -> Result<()> {
    if r.width == 0 || r.height == 0 || r.width > 16384 || r.height > 16384 {
        bail!(
            "--width/--height = {}x{} must be within 1..=16384",
            r.width,
            r.height
        );
    }
    Ok(())
}

fn reference_ao(a: ReferenceAoArgs) -> Result<()> {
    let r = &a.size;
    check_render_outputs(&a.out, None)?;
    let (scene, _) = scene_of(&a.scene)?;
    let mut settings = Settings::default();
    settings.ssao.radius = a.ssao_radius.map(|v| v * a.scene.scale);
    let params = bounce::reference::ao::AoParams {
        radius: bounce::renderer::ssao_radius(&scene, &settings),
        rays_per_pixel: a.rays,
        seed: a.seed,
    };
    params.validate().map_err(anyhow::Error::msg)?;
    check_reference_size(r)?;
    eprintln!(
        "reference AO: {} ({} triangles) at {}x{}, radius {}, {} rays/pixel",
        scene.name,
        scene.triangle_count(),
        r.width,
        r.height,
        params.radius,
        params.rays_per_pixel
    );
    let t0 = std::time::Instant::now();
    let ao = bounce::reference::ao::reference_ao(&scene, r.width, r.height, &params, true);
    eprintln!("traced in {:.2} s", t0.elapsed().as_secs_f64());
    bounce::compare::write_ao_images(&a.out.out, r.width, r.height, &ao)?;
    eprintln!("wrote {}", a.out.out.display());
    if let Some(exr) = &a.out.exr {
        bounce::compare::write_ao_images(exr, r.width, r.height, &ao)?;
        eprintln!("wrote {}", exr.display());
    }
    Ok(())
}

fn reference_indirect(a: ReferenceIndirectArgs) -> Result<()> {
    let r = &a.size;
    let out = if a.out.extension().is_some_and(|e| e == "png") {
        a.out.with_extension("exr")
    } else {
        a.out.clone()
    };
    bounce::output::ImageFormat::of("--out", &out)?;
    bounce::output::check_outputs(&[("--out", out.as_path())])?;
    let (scene, display) = scene_of(&a.scene)?;
    // The sampled result is the indirect view whatever the frame's view.
    let settings = settings_of(
        &a.scene,
        r,
        &a.display,
        &a.technique,
        View::Indirect,
        display,
    );
    let ctx = context(a.device.device.clone())?;
    eprintln!(
        "exact indirect: {} at {}x{}, RSM {}² = {} pixel lights per pixel",
        scene.name,
        r.width,
        r.height,
        settings.shadow_map_size,
        settings.shadow_map_size as u64 * settings.shadow_map_size as u64
    );
    let tiles = (r.width.div_ceil(a.tile.max(8)) * r.height.div_ceil(a.tile.max(8))) as u64;
    let pb = progress_bar(tiles, "exact model");
    let t0 = std::time::Instant::now();
    let pair = bounce::app::indirect_pair(&ctx, &scene, &settings, a.tile, |done, _| {
        pb.set_position(done as u64)
    })?;
    pb.finish_and_clear();
    eprintln!("evaluated in {:.2} s", t0.elapsed().as_secs_f64());
    bounce::output::write_exr(&out, pair.width, pair.height, &pair.exact)?;
    eprintln!("wrote {}", out.display());
    // Display previews (exposure, clamp, sRGB) of the exact and the sampled result.
    for (suffix, data) in [("", &pair.exact), ("-sampled", &pair.sampled)] {
        let stem = out.file_stem().unwrap_or_default().to_string_lossy();
        let png = out.with_file_name(format!("{stem}{suffix}.png"));
        let ldr = bounce::output::to_srgb8_tonemapped(data, settings.exposure, settings.tonemap);
        bounce::output::write_png(&png, pair.width, pair.height, &ldr)?;
        eprintln!("wrote {}", png.display());
    }
    let e = bounce::compare::compare(
        &bounce::app::rgb(&pair.sampled),
        &bounce::app::rgb(&pair.exact),
        3,
        Some(&pair.mask),
    )
    .map_err(anyhow::Error::msg)?;
    let mean = |v: &[f32]| {
        let (mut sum, mut n) = (0.0f64, 0usize);
        for (p, &m) in v.chunks_exact(4).zip(&pair.mask) {
            if m {
                sum += (p[0] + p[1] + p[2]) as f64 / 3.0;
                n += 1;
            }
        }
        sum / n.max(1) as f64
    };
    bounce::output::print_stdout(&format!(
        "mean irradiance: sampled {:.5}, exact {:.5} (W/m²)\n",
        mean(&pair.sampled),
        mean(&pair.exact)
    ));
    bounce::output::print_stdout(&format!(
        "sampled ({} samples, 1/{} resolution, {:?} weights) vs exact: {e}\n",
        settings.indirect.samples,
        if settings.indirect.interpolation {
            settings.indirect.scale
        } else {
            1
        },
        settings.indirect.weights
    ));
    check_validation(ctx)
}

fn reference_groundtruth(a: ReferenceGtArgs) -> Result<()> {
    use bounce::reference::groundtruth::{self, GtParams};
    let r = &a.size;
    let (scene, display) = scene_of(&a.scene)?;
    let params = GtParams {
        spp: a.spp,
        seed: a.seed,
        filter: a.pixel_filter,
    };
    params.validate().map_err(anyhow::Error::msg)?;
    check_reference_size(r)?;
    // The final image and its parts beside it (gt.exr → gt.direct.exr, …) and a PNG
    // preview, all checked before the (long) render.
    let exr = a.exr.clone();
    if bounce::output::ImageFormat::of("--exr", &exr)? != bounce::output::ImageFormat::Exr {
        bail!(
            "--exr {}: the ground truth is written as .exr",
            exr.display()
        );
    }
    let png = exr.with_extension("png");
    let parts: Vec<PathBuf> = ["direct", "indirect", "irradiance"]
        .iter()
        .map(|w| groundtruth::GroundTruth::sibling(&exr, w))
        .collect();
    let mut outputs: Vec<(&str, &Path)> = vec![("--exr", exr.as_path()), ("preview", &png)];
    outputs.extend(parts.iter().map(|p| ("--exr (part)", p.as_path())));
    bounce::output::check_outputs(&outputs)?;
    let exposure = a.display.exposure_or(display);
    let tonemap = a.display.tonemap_or(display);
    if scene.lights.is_empty() {
        eprintln!("note: the scene has no light; the ground truth is black");
    }
    eprintln!(
        "ground truth: {} ({} triangles) at {}x{}, {} samples/pixel ({:?} pixel filter)",
        scene.name,
        scene.triangle_count(),
        r.width,
        r.height,
        params.half() * 2,
        params.filter
    );
    let gt = groundtruth::render(&scene, r.width, r.height, &params, true);
    eprintln!(
        "traced {:.3e} rays in {:.1} s ({:.2} Mrays/s)",
        gt.rays as f64,
        gt.seconds,
        gt.rays_per_second() / 1e6
    );
    for p in gt.write_exrs(&exr)? {
        eprintln!("wrote {}", p.display());
    }
    bounce::output::write_png(
        &png,
        gt.width,
        gt.height,
        &bounce::output::to_srgb8_tonemapped(&gt.final_rgba, exposure, tonemap),
    )?;
    eprintln!("wrote {}", png.display());
    println!(
        "noise (relative RMS error of the {}-sample image, from its two halves): \
         final {:.4}, direct {:.4}, indirect {:.4}, irradiance {:.4}",
        gt.spp, gt.noise.final_image, gt.noise.direct, gt.noise.indirect, gt.noise.irradiance
    );
    Ok(())
}

fn compare(a: CompareArgs) -> Result<()> {
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    if let Some(p) = &a.json {
        outputs.push(("--json", p));
    }
    if let Some(p) = &a.diff {
        if bounce::output::ImageFormat::of("--diff", p)? != bounce::output::ImageFormat::Png {
            bail!("--diff {}: the difference image is a PNG", p.display());
        }
        outputs.push(("--diff", p));
    }
    bounce::output::check_outputs(&outputs)?;
    for (flag, p) in &outputs {
        if [&a.a, &a.b].iter().any(|i| i.as_path() == *p) {
            bail!("{flag} {} would overwrite an input image", p.display());
        }
    }
    let (wa, ha, ca, va) = bounce::compare::read_image_channels(&a.a)?;
    let (wb, hb, _, vb) = bounce::compare::read_image_channels(&a.b)?;
    if (wa, ha) != (wb, hb) {
        bail!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}",
            a.a.display(),
            a.b.display()
        );
    }
    let mask = match &a.mask {
        Some(m) => Some(bounce::compare::read_mask(m, wa, ha)?),
        None => None,
    };
    let e = bounce::compare::compare(&va, &vb, ca, mask.as_deref()).map_err(anyhow::Error::msg)?;
    if !a.json.as_deref().is_some_and(bounce::output::is_stdout) {
        bounce::output::print_stdout(&format!("{e}\n"));
    }
    if let Some(d) = &a.diff {
        let diff: Vec<f32> = va
            .chunks_exact(ca)
            .zip(vb.chunks_exact(ca))
            .map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()).sum::<f32>() / ca as f32)
            .collect();
        let max = diff.iter().copied().fold(0.0f32, f32::max).max(1e-30);
        let rgba: Vec<u8> = diff
            .iter()
            .flat_map(|&v| {
                let g = (v / max * 255.0 + 0.5) as u8;
                [g, g, g, 255]
            })
            .collect();
        bounce::output::write_png(d, wa, ha, &rgba)?;
        eprintln!("wrote {} (white = {max})", d.display());
    }
    if let Some(j) = &a.json {
        bounce::output::write_text(j, &(serde_json::to_string_pretty(&e)? + "\n"))?;
    }
    Ok(())
}

fn devices(a: DeviceArgs) -> Result<()> {
    let mut opts = ContextOptions::from_env();
    opts.device_filter = a.device.clone();
    let list = bounce::gpu::list_devices(&opts).context("cannot list the Vulkan devices")?;
    let mut text = String::new();
    for (i, d) in list.iter().enumerate() {
        let mark = if d.picked { "*" } else { " " };
        let ts = if d.timestamp_valid_bits > 0 {
            format!(
                "timestamps: {} bits, {} ns/tick",
                d.timestamp_valid_bits, d.timestamp_period_ns
            )
        } else {
            "timestamps: none".to_owned()
        };
        let why = d
            .unusable
            .as_deref()
            .map(|w| format!(" (unusable: {w})"))
            .unwrap_or_default();
        text += &format!(
            "{mark} {i}: {} — {}, driver {}, Vulkan {}, {ts}{why}\n",
            d.name, d.device_type, d.driver, d.api_version
        );
    }
    match list.iter().find(|d| d.picked) {
        Some(d) => text += &format!("* = picked: {}\n", d.name),
        None => text += "no device is usable with these options\n",
    }
    bounce::output::print_stdout(&text);
    if !list.iter().any(|d| d.picked) {
        // The same error `render` would give.
        context(a.device)?;
    }
    Ok(())
}

fn view(a: ViewArgs) -> Result<()> {
    let (scene, display) = a.frame.scene()?;
    let settings = a.frame.settings(display);
    let script = a
        .script
        .as_deref()
        .map(bounce::view::Script::load)
        .transpose()?;
    let mut context = ContextOptions::from_env_checked()?;
    context.device_filter = a.device.device.clone();
    bounce::view::run(bounce::view::ViewOptions {
        scene,
        settings,
        vsync: !a.no_vsync,
        script,
        context,
    })?;
    Ok(())
}

fn export_mitsuba(a: ExportMitsubaArgs) -> Result<()> {
    let scene = bounce::scene::load(&a.scene, &assets_root(&a.assets))?.scene;
    let opts = bounce::mitsuba::ExportOptions {
        width: a.width,
        height: a.height,
        spp: a.spp,
        max_depth: a.max_depth,
    };
    let s = bounce::mitsuba::export(&scene, &a.out, &opts)?;
    for w in &s.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "wrote {}: {} meshes ({} vertices, {} triangles), {} textures",
        a.out.join(&s.xml).display(),
        s.meshes.len(),
        s.vertices,
        s.triangles,
        s.textures.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    if let Err(e) = bounce::env::check() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Render(a) => render(a),
        Command::Reference(ReferenceCommand::Ao(a)) => reference_ao(a),
        Command::Reference(ReferenceCommand::Indirect(a)) => reference_indirect(a),
        Command::Reference(ReferenceCommand::Groundtruth(a)) => reference_groundtruth(a),
        Command::Compare(a) => compare(a),
        Command::Devices(a) => devices(a),
        Command::View(a) => view(a),
        Command::ExportMitsuba(a) => export_mitsuba(a),
        Command::Bench(a) => {
            let assets = assets_root(&a.assets);
            bounce::bench::run_cli(a, &assets)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
