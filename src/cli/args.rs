//! The command line: every verb's arguments (clap), grouped so that each verb accepts
//! only the flags it uses, and their conversion to the renderer's `Settings` and scene
//! (`settings_of`, `scene_of`: the one place CLI arguments become settings).

use anyhow::{bail, Result};
use bounce::renderer::{Settings, View};
use bounce::scene::Scene;
use bounce::settings::table;
use bounce::settings::vocabulary::{Kind, Setting, Value};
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
    /// Physical ground truth (CPU path tracer, all cores): direct light from every light
    /// and exactly one diffuse bounce, both with shadow rays (one per light). Writes the final radiance to --exr and,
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
    /// The truth of every frame of a motion (`render --path`'s syntax, `keys`: the scene
    /// file's keyframes), with --frames: NAME_NNNN.exr (and its parts and preview) per
    /// frame, each cached on disk (--cache) under a key of everything that changes it,
    /// so a second run costs nothing. Every
    /// frame traces each pixel with the same random sequence (the seed and the pixel),
    /// so the truth's own noise does not show as change between frames.
    #[arg(long, value_parser = bounce::app::MotionPath::parse)]
    pub(crate) path: Option<bounce::app::MotionPath>,
    /// Frames of --path.
    #[arg(
        long,
        default_value_t = 1,
        requires = "path",
        allow_negative_numbers = true
    )]
    pub(crate) frames: u32,
    /// The per-frame truths' cache (the bench's, by default).
    #[arg(long, default_value = "target/bounce-cache", requires = "path")]
    pub(crate) cache: PathBuf,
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
    /// Start without the overlay: the panel (top left) with "Measure this view" (this
    /// view's errors against its path-traced truth), the profiler (per-pass GPU times,
    /// their median and p95, frame and CPU time, memory, the frame plan) and every render
    /// setting. U shows and hides it; screenshots include it unless it is hidden.
    #[arg(long)]
    pub(crate) no_ui: bool,
    /// A frame budget in milliseconds: the window picks the RSM samples per pixel that
    /// fill it on this device (the lowest error within T along the bench's Pareto front),
    /// measured from the frames' GPU times, and adapts again when the frame time drifts
    /// more than 10 % (a resize, another setting). The panel shows the choice.
    #[arg(long, value_name = "T", value_parser = parse_target_ms)]
    pub(crate) target_ms: Option<f64>,
    /// Timed commands (`frame N key I`, `frame 20 resize 320 200`, ...; see src/view/script.rs).
    #[arg(long)]
    pub(crate) script: Option<PathBuf>,
    /// Play a motion of the camera and the first light (`render --path`'s syntax, `keys`:
    /// the scene file's keyframes) over --frames frames, then again from the start; it
    /// overrides the keys that move them.
    #[arg(long, value_parser = bounce::app::MotionPath::parse)]
    pub(crate) path: Option<bounce::app::MotionPath>,
    /// Frames of --path.
    #[arg(
        long,
        default_value_t = 120,
        requires = "path",
        allow_negative_numbers = true
    )]
    pub(crate) frames: u32,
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
    pub(crate) fn exposure_or(&self, display: &bounce::scene::Display) -> f32 {
        self.exposure.or(display.exposure).unwrap_or(1.0)
    }
    /// The flag, else the scene file's `[display] tonemap`, else none.
    pub(crate) fn tonemap_or(&self, display: &bounce::scene::Display) -> bounce::output::Tonemap {
        self.tonemap.or(display.tonemap).unwrap_or_default()
    }
}

/// The frame's settings: one flag per entry of the settings vocabulary
/// (`bounce::settings::vocabulary`), with its range, unit and default in the help; only
/// the flags given are kept, and they override the scene file's `[settings]`.
#[derive(Clone, Debug, Default)]
pub(crate) struct TechniqueArgs {
    pub(crate) given: Vec<(&'static Setting, Value)>,
}

impl clap::FromArgMatches for TechniqueArgs {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let mut t = TechniqueArgs::default();
        t.update_from_arg_matches(m)?;
        Ok(t)
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        for s in table::SETTINGS.iter() {
            let v = match s.kind {
                Kind::Switch => m.get_flag(s.name).then_some(Value::Bool(false)),
                Kind::Flag => m.get_flag(s.name).then_some(Value::Bool(true)),
                _ => m.get_one::<Value>(s.name).cloned(),
            };
            if let Some(v) = v {
                self.given.retain(|(g, _)| g.name != s.name);
                self.given.push((s, v));
            }
        }
        Ok(())
    }
}

impl clap::Args for TechniqueArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        table::SETTINGS.iter().fold(cmd, |cmd, s| {
            let unit = match s.unit {
                "" => String::new(),
                u => format!(", {u}"),
            };
            let range = match s.kind {
                Kind::Switch => "on unless this flag is given".to_string(),
                Kind::Flag => "off unless this flag is given".to_string(),
                _ => format!("{}{unit}; default {}", s.accepts(), s.default_text()),
            };
            let arg = clap::Arg::new(s.name).help(format!("{} [{range}]", s.help));
            let arg = match s.kind {
                Kind::Switch => arg.long(leak(s.flag())).action(clap::ArgAction::SetTrue),
                Kind::Flag => arg.long(s.name).action(clap::ArgAction::SetTrue),
                _ => arg
                    .long(s.name)
                    .aliases(s.aliases.iter().copied())
                    .value_name("V")
                    .allow_negative_numbers(true)
                    .value_parser(clap::builder::ValueParser::new(
                        move |text: &str| -> Result<Value, String> { s.parse(text) },
                    )),
            };
            cmd.arg(arg)
        })
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

/// A switch's `no-NAME` flag, made once per setting for clap's `&'static str`.
fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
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
    pub(crate) fn settings(&self, display: &bounce::scene::Display) -> Settings {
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
    /// frames (camera-only motion; the shadow map and RSM are reused). Writes the last
    /// frame only; `--path orbit:DEG` writes every frame.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) orbit: f32,
    /// The camera's and the first light's motion over the --frames, comma-separated:
    /// orbit:DEG, dolly:D (scene units towards the target), light-sweep:DEG (about the
    /// vertical through the scene's centre), light-jump:K:DEG (at once at frame K), keys
    /// (the scene file's [[path.camera]] / [[path.light]] keyframes; docs/scene-format.md;
    /// not with a motion of the same camera or light). Every
    /// frame is written: --out NAME.png becomes NAME_0000.png, NAME_0001.png, … (or put
    /// {frame} in the name where the number goes); --exr likewise.
    #[arg(long, value_parser = bounce::app::MotionPath::parse, conflicts_with = "orbit")]
    pub(crate) path: Option<bounce::app::MotionPath>,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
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

/// The settings: the defaults, then the scene file's `[settings]`, then the flags;
/// exposure and tone mapping fall back to the scene file's `[display]`. An SSAO radius is
/// in the scene's units, so `--scale` scales it.
pub(crate) fn settings_of(
    scene: &SceneArgs,
    size: &SizeArgs,
    shown: &DisplayArgs,
    a: &TechniqueArgs,
    view: View,
    display: &bounce::scene::Display,
) -> Settings {
    let mut s = Settings {
        width: size.width,
        height: size.height,
        exposure: shown.exposure_or(display),
        tonemap: shown.tonemap_or(display),
        view,
        ..Settings::default()
    };
    table::apply(&mut s, &display.settings);
    table::apply(&mut s, &a.given);
    s.ssao.radius = s.ssao.radius.map(|r| r * scene.scale);
    s
}

/// `--target-ms`: a finite budget of 0.1 ms to one minute.
fn parse_target_ms(s: &str) -> Result<f64, String> {
    let t: f64 = s.parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !(0.1..=60_000.0).contains(&t) {
        return Err(format!("{t} ms is not a frame budget (0.1 to 60000 ms)"));
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// clap's own consistency checks (unique ids and flags, valid defaults, `requires` and
    /// `conflicts_with` that name real arguments) over every verb, the settings
    /// vocabulary's generated flags included; release builds skip them at run time.
    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }
}
