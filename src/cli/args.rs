//! The command line: every verb's arguments (clap), grouped so that each verb accepts
//! only the flags it uses, and their conversion to the renderer's `Settings` and scene
//! (`settings_of`, `scene_of`: the one place CLI arguments become settings).

use anyhow::{bail, Result};
use bounce::passes::composite::AoTerm;
use bounce::passes::gbuffer::AlbedoFormat;
use bounce::passes::indirect::{IndirectSettings, InterpTest, Visibility, Weights};
use bounce::passes::ssao::{Blur, SsaoSettings};
use bounce::renderer::{Settings, View};
use bounce::scene::Scene;
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "bounce",
    version = env!("VERSION_WITH_COMMIT"),
    about = "SSAO + one-bounce indirect light (Lin 2010) on Vulkan",
    after_help = bounce::env::help()
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
    Bench(bounce::eval::bench::BenchArgs),
    /// Write the scene as a Mitsuba 3 scene (XML, PLY meshes, textures) to cross-check
    /// `reference` against Mitsuba's path tracer (docs/ground-truth.md).
    ExportMitsuba(ExportMitsubaArgs),
}

#[derive(Args)]
pub(crate) struct ExportMitsubaArgs {
    /// Scene file (TOML) or `default` for the built-in three-colour room.
    pub(crate) scene: PathBuf,
    /// Root for `@assets/...` model paths in scene files.
    #[arg(long)]
    pub(crate) assets: Option<PathBuf>,
    /// Output folder (created): scene.xml, meshes/, textures/.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Film size and samples per pixel (overridable: `-D resx=`, `-D resy=`, `-D spp=`).
    #[arg(long, default_value_t = 256, allow_negative_numbers = true)]
    pub(crate) width: u32,
    #[arg(long, default_value_t = 256, allow_negative_numbers = true)]
    pub(crate) height: u32,
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true)]
    pub(crate) spp: u32,
    /// 3 = direct light + one diffuse bounce, 2 = direct light only (`-D max_depth=`).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    pub(crate) max_depth: u32,
}

#[derive(Subcommand)]
pub(crate) enum ReferenceCommand {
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
pub(crate) struct ReferenceAoArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    #[command(flatten)]
    pub(crate) size: SizeArgs,
    #[command(flatten)]
    pub(crate) out: OutputArgs,
    /// World-space radius, as SSAO's `--ssao-radius` (default: 10 % of the scene's
    /// bounding-box diagonal).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) ssao_radius: Option<f32>,
    /// Cosine-weighted rays per pixel.
    #[arg(long, default_value_t = 256)]
    pub(crate) rays: u32,
    /// Seed of the ray directions (the same seed gives the same image).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
}

#[derive(Args)]
pub(crate) struct ReferenceIndirectArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    #[command(flatten)]
    pub(crate) size: SizeArgs,
    #[command(flatten)]
    pub(crate) display: DisplayArgs,
    #[command(flatten)]
    pub(crate) technique: TechniqueArgs,
    /// The exact irradiance as OpenEXR (a .png name is written as .exr), with PNG
    /// previews of the exact and the sampled result beside it.
    #[arg(long, default_value = "out.exr")]
    pub(crate) out: PathBuf,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
    /// Pixels per tile edge (one GPU submission per tile).
    #[arg(long, default_value_t = 32)]
    pub(crate) tile: u32,
}

#[derive(Args)]
pub(crate) struct ReferenceGtArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    #[command(flatten)]
    pub(crate) size: SizeArgs,
    #[command(flatten)]
    pub(crate) display: DisplayArgs,
    /// The final radiance (OpenEXR); NAME.direct.exr, NAME.indirect.exr,
    /// NAME.irradiance.exr and a PNG preview (exposure, tone mapping) go beside it.
    #[arg(long, default_value = "out.exr")]
    pub(crate) exr: PathBuf,
    /// Samples per pixel (bounce paths; split into two halves for the noise estimate).
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true)]
    pub(crate) spp: u32,
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Camera rays through pixel centres (as the rasterized G-buffer) or spread uniformly
    /// over each pixel (an anti-aliased image, to compare with a box-filtered renderer).
    #[arg(long, value_enum, default_value = "center")]
    pub(crate) pixel_filter: bounce::eval::reference::groundtruth::PixelFilter,
}

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// The image under test.
    pub(crate) a: PathBuf,
    /// The reference.
    pub(crate) b: PathBuf,
    /// Only pixels whose mask value (red channel) is above 0.5.
    #[arg(long)]
    pub(crate) mask: Option<PathBuf>,
    /// Write the statistics as JSON (`-`: to stdout instead of the text line).
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Write |A − B| (mean over channels) as a PNG, scaled so the largest difference is white.
    #[arg(long)]
    pub(crate) diff: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct ViewArgs {
    // --width/--height: the window's initial size (the render resolution follows it).
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
    /// Present without vsync (MAILBOX, else IMMEDIATE) for profiling; default FIFO.
    #[arg(long)]
    pub(crate) no_vsync: bool,
    /// Timed commands (`frame N key I`, `frame 20 resize 320 200`, ...; see src/view/script.rs).
    #[arg(long)]
    pub(crate) script: Option<PathBuf>,
}

#[derive(Args, Clone)]
pub(crate) struct DeviceArgs {
    /// Pick the first Vulkan device whose name contains this (case-insensitive).
    #[arg(long)]
    pub(crate) device: Option<String>,
}

// The flags come in groups, and each verb flattens only the groups it uses, so that a flag
// a verb would ignore is a usage error (`bounce view --out x.png` is rejected by clap).

/// Which scene, where its models are, at what scale.
#[derive(Args, Clone)]
pub(crate) struct SceneArgs {
    /// `default` (the built-in three-colour room), a .toml, .gltf, .glb or .obj file, or
    /// the name of a file in scenes/ (`bunny` → scenes/bunny.toml).
    #[arg(long, default_value = "default")]
    pub(crate) scene: PathBuf,
    /// Root for `@assets/...` model paths in scene files.
    #[arg(long)]
    pub(crate) assets: Option<PathBuf>,
    /// Uniform scale of the whole scene (camera, light and geometry), for stress tests.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub(crate) scale: f32,
}

/// The image size.
#[derive(Args, Clone)]
pub(crate) struct SizeArgs {
    /// Image width in pixels.
    #[arg(long, default_value_t = 512, allow_negative_numbers = true)]
    pub(crate) width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 512, allow_negative_numbers = true)]
    pub(crate) height: u32,
}

/// How the display (PNG, window) image is made from the linear one.
#[derive(Args, Clone)]
pub(crate) struct DisplayArgs {
    /// Exposure multiplier of the display (PNG) image, before tone mapping; the HDR
    /// (EXR) image stays linear. Default: the scene file's `[display] exposure`, else 1.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) exposure: Option<f32>,
    /// Tone mapping of the display image: none (clamp; for measurement), reinhard or
    /// aces. Default: the scene file's `[display] tonemap`, else none.
    #[arg(long, value_enum)]
    pub(crate) tonemap: Option<bounce::output::Tonemap>,
}

impl DisplayArgs {
    /// The flag, else the scene file's `[display] exposure`, else 1.
    pub(crate) fn exposure_or(&self, display: bounce::scene::Display) -> f32 {
        self.exposure.or(display.exposure).unwrap_or(1.0)
    }
    /// The flag, else the scene file's `[display] tonemap`, else none.
    pub(crate) fn tonemap_or(&self, display: bounce::scene::Display) -> bounce::output::Tonemap {
        self.tonemap.or(display.tonemap).unwrap_or_default()
    }
}

/// The frame's settings: the techniques and their parameters (become `Settings`).
#[derive(Args, Clone)]
pub(crate) struct TechniqueArgs {
    /// Shadow map / reflective shadow map resolution (square).
    #[arg(
        long = "rsm-size",
        alias = "shadow-size",
        default_value_t = 512,
        allow_negative_numbers = true
    )]
    pub(crate) rsm_size: u32,
    /// Eq. 3 samples per indirect gather.
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub(crate) rsm_samples: u32,
    /// r_max of Eq. 3 in RSM texture units (fraction of the map).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub(crate) rsm_radius: f32,
    /// Sample weights: the thesis' ξ1² or the unbiased ξ1 (default; 3-4× less error).
    #[arg(long, value_enum, default_value = "unbiased")]
    pub(crate) rsm_weights: Weights,
    /// Indirect resolution: 1/16, 1/8, 1/4, 1/2 or 1 (samples per pixel along each axis).
    #[arg(long, default_value = "1/8", value_parser = parse_scale)]
    pub(crate) indirect_scale: u32,
    /// No indirect light (no RSM colour targets, no indirect passes).
    #[arg(long)]
    pub(crate) no_indirect: bool,
    /// Gather at every pixel instead of interpolating from the low-resolution samples.
    #[arg(long)]
    pub(crate) no_interpolation: bool,
    /// Interpolation: largest distance to a low-res sample, in low-res spacings.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub(crate) interp_position: f32,
    /// Interpolation: largest normal difference to a low-res sample, degrees.
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
    pub(crate) interp_normal: f32,
    /// Multiplier of the indirect term.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub(crate) indirect_intensity: f32,
    /// Visibility of the pixel lights: off (the thesis: light leaks through objects), rsm
    /// (march each pixel light's segment to the receiver through the RSM) or rsm-camera
    /// (the default: a point hidden from the light must also be hidden from the camera).
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().visibility)]
    pub(crate) visibility: Visibility,
    /// Points tested along each segment with --visibility rsm or rsm-camera (1-16).
    #[arg(long, default_value_t = IndirectSettings::default().visibility_steps, allow_negative_numbers = true)]
    pub(crate) visibility_steps: u32,
    /// How far behind the light's visible surface a point counts as inside an object,
    /// as a fraction of the scene's bounding-box diagonal (0-1].
    #[arg(long, default_value_t = IndirectSettings::default().visibility_thickness, allow_negative_numbers = true)]
    pub(crate) visibility_thickness: f32,
    /// Rotate the Eq. 3 pattern per pixel (4×4 interleave), decorrelating neighbours'
    /// noise: true or false.
    #[arg(long, default_value_t = IndirectSettings::default().rotate, action = clap::ArgAction::Set)]
    pub(crate) rotate: bool,
    /// Joint bilateral filter (position, normal) of the low-resolution indirect samples
    /// before the interpolation: true or false.
    #[arg(long, default_value_t = IndirectSettings::default().denoise, action = clap::ArgAction::Set)]
    pub(crate) denoise: bool,
    /// Interpolation's position test: distance (the thesis) or plane (tangent plane; no
    /// streaks on walls seen at grazing angles).
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().interp_test)]
    pub(crate) interp_test: InterpTest,
    /// Precision of the G-buffer albedo: unorm (8-bit linear), srgb (8-bit sRGB) or f16.
    #[arg(long, value_enum, default_value_t = Settings::default().albedo)]
    pub(crate) albedo: AlbedoFormat,
    /// Which terms the AO darkens: all (indirect and ambient, the thesis) or ambient.
    #[arg(long, value_enum, default_value_t = Settings::default().ao_term)]
    pub(crate) ao_on: AoTerm,
    /// No shadow map test in the direct light.
    #[arg(long)]
    pub(crate) no_shadows: bool,
    /// A spot wider than 60° (outer half-angle; shared.h WIDE_SPOT_DEG): cube = the
    /// point light's six cube faces with the cone falloff, faces outside the cone not
    /// rendered; single = one perspective map enclosing the cone (the thesis').
    #[arg(long, value_enum, default_value = "cube")]
    pub(crate) wide_spot: bounce::renderer::WideSpot,
    /// Ambient radiance added as albedo · ambient.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) ambient: f32,
    /// SSAO samples per pixel (4-64).
    #[arg(long, default_value_t = 16, allow_negative_numbers = true)]
    pub(crate) ssao_samples: u32,
    /// SSAO world-space radius (default: 10 % of the scene's bounding-box diagonal).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) ssao_radius: Option<f32>,
    /// Blur removing the 4×4 noise pattern: the thesis' box or the edge-aware bilateral.
    #[arg(long, value_enum, default_value = "bilateral")]
    pub(crate) ssao_blur: Blur,
    /// No ambient occlusion (no SSAO passes or targets).
    #[arg(long)]
    pub(crate) no_ssao: bool,
    /// Re-render the shadow map and RSM every frame even when the light, the geometry and
    /// the RSM settings are unchanged.
    #[arg(long)]
    pub(crate) no_light_cache: bool,
    /// Draw every submesh in every view (no frustum culling).
    #[arg(long)]
    pub(crate) no_culling: bool,
    /// Let the screen-space passes do (and discard) their work on background pixels; for
    /// measuring what skipping them saves.
    #[arg(long)]
    pub(crate) no_background_skip: bool,
    /// Record and allocate every pass even when nothing consumes its outputs (AO off,
    /// indirect off, a buffer view): the reference the pruned frame must equal.
    #[arg(long)]
    pub(crate) no_prune: bool,
    /// Submit and wait after every pass, so that each pass's time is its own (per-pass
    /// times on lavapipe are otherwise not trustworthy; README, "Reading the timings"). Adds the
    /// CPU time of each pass's own submission to the table and the stats.
    #[arg(long)]
    pub(crate) serialize_passes: bool,
    /// The SSAO blur's 4×4 footprint as two separable passes of four taps (exact for
    /// `--ssao-blur box`, an approximation of the bilateral blur) or one 2D pass of 16.
    #[arg(long, value_enum, default_value_t = bounce::passes::ssao::SsaoSettings::default().blur_kernel)]
    pub(crate) ssao_blur_kernel: bounce::passes::ssao::BlurKernel,
    /// SSAO at every pixel (`full`, the thesis) or at one pixel per 2×2 block, blurred at
    /// that resolution and upsampled depth-aware (`half`).
    #[arg(long, value_enum, default_value_t = bounce::passes::ssao::SsaoSettings::default().resolution)]
    pub(crate) ssao_res: bounce::passes::ssao::AoResolution,
    /// Pixels the interpolation cannot serve: `hierarchical` (the default) interpolates
    /// them from samples gathered at 1/2 resolution where pixels failed, then gathers each
    /// remaining pixel and averages it with its neighbours' gathers on the same surface;
    /// `gather` (the thesis) gathers at every failed pixel at once.
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().fallback)]
    pub(crate) fallback: bounce::passes::indirect::Fallback,
    /// Eq. 3 samples of each fallback gather (1-1024; 0, the default, = --rsm-samples). The
    /// fallback's pixels sit at creases and silhouettes; the hierarchical fallback averages
    /// each gather with its neighbours', so fewer samples there cost less error than in
    /// the low-res gather.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) fallback_samples: u32,
    /// The fallback gathers sum the (2W+1)² RSM texels around the receiver's projection
    /// exactly and sample only outside them (0-8; 0, the default, = off). Spot lights' single
    /// map only: point lights, wide spots' cube faces and --flux-samples ignore it.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) fallback_window: u32,
    /// Temporal accumulation: average each pixel's indirect light over up to N frames
    /// (reprojected; history rejected where another surface was seen; the pattern turns
    /// every frame). 0 = off. With `render --frames F`, the image is frame F's.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) accumulate: u32,
    /// Flux importance sampling: per receiver, M RSM texels drawn over the whole map in
    /// proportion to their flux, added to the --rsm-samples disc samples and combined
    /// with them by multiple importance sampling (reaches texels the disc misses:
    /// receivers outside the light's frustum, far cube faces). 0 = off (the thesis).
    /// Needs --rsm-weights unbiased (the default).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) flux_samples: u32,
    /// How --flux-samples combine with the disc: `balance` (multiple importance sampling
    /// over the whole map) or `outside` (the disc keeps its disc, the flux samples
    /// estimate only the texels beyond r_max).
    #[arg(long, value_enum, default_value_t = IndirectSettings::default().flux_combine)]
    pub(crate) flux_combine: bounce::passes::indirect::FluxCombine,
}

/// The image files written.
#[derive(Args, Clone)]
pub(crate) struct OutputArgs {
    /// The image; its extension picks the format: .png = the sRGB display image
    /// (exposure, tone mapping), .exr = the linear HDR image.
    #[arg(long, default_value = "out.png")]
    pub(crate) out: PathBuf,
    /// Also the linear HDR image as OpenEXR (must end in .exr).
    #[arg(long)]
    pub(crate) exr: Option<PathBuf>,
}

/// What one frame is: the groups `render` and `view` share.
#[derive(Args, Clone)]
pub(crate) struct FrameArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    #[command(flatten)]
    pub(crate) size: SizeArgs,
    #[command(flatten)]
    pub(crate) display: DisplayArgs,
    #[command(flatten)]
    pub(crate) technique: TechniqueArgs,
    /// The buffer written instead of the final image (`view`: shown at start; V and
    /// Shift+V cycle through them).
    #[arg(long, value_enum, default_value = "final")]
    pub(crate) view: View,
}

impl FrameArgs {
    pub(crate) fn scene(&self) -> Result<(Scene, bounce::scene::Display)> {
        scene_of(&self.scene)
    }
    pub(crate) fn settings(&self, display: bounce::scene::Display) -> Settings {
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
pub(crate) struct RenderArgs {
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
    #[command(flatten)]
    pub(crate) out: OutputArgs,
    /// Per-pass timings and run facts as JSON (docs/stats-format.md); `-` writes it to
    /// stdout (the timing table then goes to stderr).
    #[arg(long)]
    pub(crate) stats: Option<PathBuf>,
    /// Frames to render; timings are medians over frames after the first.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
    pub(crate) frames: u32,
    /// Long-run check: after a warm-up of min(100, frames/10) frames, the heap in use must
    /// not grow by more than 128 bytes/frame (between the medians of both pairs of
    /// consecutive thirds), and gpu-allocator's allocations and the live Vulkan objects
    /// must stay the same in every frame.
    #[arg(long)]
    pub(crate) check_leaks: bool,
    /// Camera path: orbit the camera about its target by this many degrees over the
    /// frames (camera-only motion; the shadow map and RSM are reused).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) orbit: f32,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

/// "1/8" → 8, "1" → 1.
pub(crate) fn parse_scale(s: &str) -> Result<u32, String> {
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
pub(crate) fn assets_root(arg: &Option<PathBuf>) -> PathBuf {
    if let Some(p) = arg {
        return p.clone();
    }
    let cwd = PathBuf::from("../shared/assets");
    if cwd.is_dir() {
        return cwd;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets")
}

/// The scene and its file's display settings (`[display]`).
pub(crate) fn scene_of(a: &SceneArgs) -> Result<(Scene, bounce::scene::Display)> {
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
pub(crate) fn settings_of(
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
            fallback_samples: a.fallback_samples,
            fallback_window: a.fallback_window,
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
