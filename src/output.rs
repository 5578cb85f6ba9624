//! Image I/O and timing reports: sRGB PNG, linear EXR, grey AO images and masks (read
//! and written here only), the per-pass timing table and the
//! stats JSON (docs/stats-format.md); the display transform (exposure, tone mapping);
//! output paths checked before any work and written atomically; stdout that tolerates a
//! closed pipe.

use anyhow::{bail, Context as _, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};

pub use crate::settings::Tonemap;

/// What an output path holds, from its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// sRGB 8-bit PNG: the display image (exposure, tone mapping, clamp).
    Png,
    /// Linear RGB float OpenEXR: the HDR image.
    Exr,
}

impl ImageFormat {
    /// `.png` or `.exr` (case-insensitive); anything else is an error naming the flag.
    pub fn of(flag: &str, path: &Path) -> Result<ImageFormat> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            _ => bail!(
                "{flag} {}: unsupported image format (the extension picks it: .png for the \
                 sRGB display image, .exr for the linear HDR image)",
                path.display()
            ),
        }
    }
}

/// Where `--stats -`-style outputs go.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Checks every output before any work is done: each (flag, path) must be writable (its
/// directory exists and accepts a new file; the path is not a directory), and no two
/// outputs may name the same file. `-` (stdout) may be given once.
pub fn check_outputs(outputs: &[(&str, &Path)]) -> Result<()> {
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for &(flag, path) in outputs {
        let key = if is_stdout(path) {
            PathBuf::from("-")
        } else {
            check_writable(flag, path)?;
            normalized(path)
        };
        if let Some((other, _)) = seen.iter().find(|(_, k)| *k == key) {
            bail!(
                "{other} and {flag} both name {}: give each output its own path",
                path.display()
            );
        }
        seen.push((flag, key));
    }
    Ok(())
}

/// The path with its directory made absolute and canonical (the file need not exist).
fn normalized(path: &Path) -> PathBuf {
    let dir = parent_dir(path);
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    match path.file_name() {
        Some(f) => dir.join(f),
        None => dir,
    }
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// A clear error unless a file can be created at `path` (probed with a temporary file
/// in its directory, removed at once).
fn check_writable(flag: &str, path: &Path) -> Result<()> {
    let dir = parent_dir(path);
    if path.file_name().is_none() || path.is_dir() {
        bail!("{flag} {}: is a directory, not a file name", path.display());
    }
    if !dir.is_dir() {
        bail!(
            "{flag} {}: directory {} does not exist",
            path.display(),
            dir.display()
        );
    }
    let probe = temp_name(path);
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!(
            "{flag} {}: cannot write to directory {}: {e}",
            path.display(),
            dir.display()
        ),
    }
}

/// `dir/.NAME.PID.tmp`: the temporary file an atomic write renames onto `path`.
fn temp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, then a
/// rename, so a reader never sees a partial file and a failed write leaves the old one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_name(path);
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        bail!("cannot write {}: {e}", path.display());
    }
    Ok(())
}

/// Writes text to stdout (`-`) or atomically to a file.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    if is_stdout(path) {
        print_stdout(text);
        Ok(())
    } else {
        write_atomic(path, text.as_bytes())
    }
}

/// Prints to stdout; a closed pipe (`bounce devices | head -1`) silently drops the rest,
/// so the command finishes its work and exits with its usual status. (`println!` would
/// panic there.) The `outln!` macro formats into this.
pub fn print_stdout(text: &str) {
    use std::sync::atomic::{AtomicBool, Ordering};
    static CLOSED: AtomicBool = AtomicBool::new(false);
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CLOSED.store(true, Ordering::Relaxed);
        } else {
            print_stderr(&format!("warning: cannot write to stdout: {e}\n"));
        }
    }
}

/// Prints to stderr; a closed stderr (`bounce bench 2>&1 | head -1`) drops the message
/// instead of panicking as `eprintln!` would. The `errln!` macro formats into this.
pub fn print_stderr(text: &str) {
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// `println!` that never panics (`output::print_stdout`).
#[macro_export]
macro_rules! outln {
    () => {
        $crate::output::print_stdout("\n")
    };
    ($($arg:tt)*) => {
        $crate::output::print_stdout(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` that never panics (`output::print_stdout`).
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::print_stdout(&format!($($arg)*))
    };
}

/// `eprintln!` that never panics (`output::print_stderr`).
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::output::print_stderr(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// Writes an image in the format `path`'s extension names: the sRGB `ldr` (RGBA8) to a
/// PNG, the linear `hdr` (RGBA32F) to an EXR.
pub fn write_image(path: &Path, width: u32, height: u32, ldr: &[u8], hdr: &[f32]) -> Result<()> {
    match ImageFormat::of("output", path)? {
        ImageFormat::Png => write_png(path, width, height, ldr),
        ImageFormat::Exr => write_exr(path, width, height, hdr),
    }
}

/// Encodes an image buffer with `format` and writes it atomically.
pub fn save_atomic(
    path: &Path,
    pixels: &[u8],
    width: u32,
    height: u32,
    color: image::ExtendedColorType,
    format: image::ImageFormat,
    what: &str,
) -> Result<()> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    image::write_buffer_with_format(&mut bytes, pixels, width, height, color, format)
        .with_context(|| format!("cannot encode {what} {}", path.display()))?;
    write_atomic(path, bytes.get_ref())
}

/// Median of a non-empty list (mean of the middle two for even lengths).
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Write RGBA8 (sRGB) as an RGB PNG.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    save_png(path, &rgb, width, height, image::ExtendedColorType::Rgb8)
}

/// Encodes 8-bit pixels of `color` as PNG and writes them atomically.
fn save_png(
    path: &Path,
    pixels: &[u8],
    width: u32,
    height: u32,
    color: image::ExtendedColorType,
) -> Result<()> {
    let png = image::ImageFormat::Png;
    save_atomic(path, pixels, width, height, color, png, "PNG")
}

/// Write linear RGBA32F as an RGB OpenEXR file.
pub fn write_exr(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<()> {
    let rgb: Vec<f32> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    if rgb.len() != 3 * width as usize * height as usize {
        bail!("image buffer has the wrong size for {width}x{height}");
    }
    save_atomic(
        path,
        bytemuck::cast_slice(&rgb),
        width,
        height,
        image::ExtendedColorType::Rgb32F,
        image::ImageFormat::OpenExr,
        "EXR",
    )
}

/// Read a mask image of `width × height` (any format the `image` crate reads: PNG, EXR…):
/// a pixel is inside when its red channel, as stored (8-bit value / 255, not linearized;
/// float value for EXR), is > 0.5. A size mismatch is an error.
pub fn read_mask(path: &Path, width: u32, height: u32) -> Result<Vec<bool>> {
    let img = image::open(path).with_context(|| format!("cannot read mask {}", path.display()))?;
    if (img.width(), img.height()) != (width, height) {
        bail!(
            "mask {} is {}x{}, the images are {width}x{height}",
            path.display(),
            img.width(),
            img.height()
        );
    }
    let rgb = img.into_rgb32f();
    Ok(rgb.pixels().map(|p| p.0[0] > 0.5).collect())
}

/// Write a grey AO image, one value per pixel (row-major, top row first). `.exr` (any case)
/// → linear float EXR with R = G = B = AO. Anything else → 8-bit greyscale PNG with the AO
/// value encoded LINEARLY as round(clamp(AO, 0, 1)·255), not sRGB: AO is a multiplicative
/// factor, not a colour. (Reading such a PNG back with `read_image_channels` applies the
/// sRGB decode; compare AO images as EXR to avoid that.)
pub fn write_ao_images(path: &Path, width: u32, height: u32, ao: &[f32]) -> Result<()> {
    let n = width as usize * height as usize;
    if ao.len() != n {
        bail!(
            "AO buffer has {} values, {width}x{height} needs {n}",
            ao.len()
        );
    }
    let is_exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if is_exr {
        let rgba: Vec<f32> = ao.iter().flat_map(|&v| [v, v, v, 1.0]).collect();
        write_exr(path, width, height, &rgba)
    } else {
        let grey: Vec<u8> = ao
            .iter()
            .map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect();
        save_png(path, &grey, width, height, image::ExtendedColorType::L8)
    }
}

/// Read a linear EXR (or an sRGB PNG, decoded to linear) as RGB f32.
pub fn read_linear_rgb(path: &Path) -> Result<(u32, u32, Vec<f32>)> {
    let img = image::open(path).with_context(|| format!("cannot read image {}", path.display()))?;
    let is_exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let (w, h) = (img.width(), img.height());
    if is_exr {
        Ok((w, h, img.into_rgb32f().into_raw()))
    } else {
        let rgb8 = img.into_rgb8();
        Ok((
            w,
            h,
            rgb8.into_raw().into_iter().map(srgb_to_linear).collect(),
        ))
    }
}

/// Linear RGBA f32 → sRGB RGBA8 (exposure, clamp, sRGB transfer function).
pub fn to_srgb8(rgba: &[f32], exposure: f32) -> Vec<u8> {
    to_srgb8_tonemapped(rgba, exposure, Tonemap::None)
}

/// Linear RGBA f32 → sRGB RGBA8: exposure, tone mapping, clamp, sRGB transfer function
/// (the host copy of the composite's display transform).
pub fn to_srgb8_tonemapped(rgba: &[f32], exposure: f32, tonemap: Tonemap) -> Vec<u8> {
    let enc = |c: f32| {
        let c = tonemap.apply(c * exposure);
        let s = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0 + 0.5) as u8
    };
    rgba.chunks_exact(4)
        .flat_map(|p| [enc(p[0]), enc(p[1]), enc(p[2]), 255])
        .collect()
}

pub fn srgb_to_linear(v: u8) -> f32 {
    let c = v as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Per-pass timing: the median over the timed frames.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PassStat {
    pub name: String,
    /// "run", "skipped" or "cached" in the last frame.
    pub status: String,
    /// Why it was skipped or cached.
    pub reason: Option<String>,
    /// Timed frames in which it ran (its times are medians over those; NaN → null when 0).
    pub frames_run: u32,
    /// Its time in the first (untimed, warm-up) frame, when it ran there: a pass cached
    /// for the rest of the run (the RSM under a static light) was timed only there.
    pub first_frame_ms: Option<f64>,
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    /// `--serialize-passes`: median CPU wall time of the submission that ran this pass on
    /// its own (null for `gbuffer`, whose render pass it shares with `direct_light`, which
    /// carries the two subpasses' time, and without the flag).
    pub serial_cpu_ms: Option<f64>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Stats {
    pub scene: String,
    pub device: String,
    pub device_type: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// Frames rendered; timings are medians over frames 2..=N (all when N = 1).
    pub frames: u32,
    pub timed_frames: u32,
    pub timestamp_valid_bits: u32,
    pub timestamp_period_ns: f32,
    /// Pass name → median milliseconds, in frame order.
    pub passes_ms: serde_json::Map<String, serde_json::Value>,
    pub passes: Vec<PassStat>,
    /// Drawn and culled triangles per view in the last frame.
    pub culling: Vec<crate::frame::culling::ViewCull>,
    /// Sum of the per-pass medians.
    pub frame_ms: f64,
    pub validation_messages: u64,
    /// Fraction of pixels the indirect interpolation could not serve (last frame).
    pub fallback_fraction: f64,
    pub fallback_pixels: u32,
    /// `--fallback hierarchical`: gathers at the 2×2 blocks and at single pixels (last frame).
    pub fallback_block_gathers: [u32; 2],
    /// Pixels that got the full gather (last frame).
    pub fallback_full_gathers: u32,
    /// Median CPU wall time per frame: with frames in flight (`bounce render`), from one
    /// frame's start to the next (wait for its slot + record + submit: throughput); with
    /// frames waited one by one, record + submit + wait. Includes readback on the last
    /// frame when it is the only one.
    pub frame_wall_ms: f64,
    /// `--serialize-passes` was on: a submit + wait after every pass.
    pub serialized: bool,
    /// GPU memory (gpu-allocator's report at the end of the run).
    pub memory: crate::gpu::MemoryReport,
    /// Every setting of the vocabulary (`settings::vocabulary`) as the command line writes
    /// it: flag name → value.
    pub settings: serde_json::Map<String, serde_json::Value>,
}

impl Stats {
    pub fn table(&self) -> String {
        let mut s = format!(
            "{} at {}x{} on {} ({}), {} triangles; median of {} frame(s)\n",
            self.scene,
            self.width,
            self.height,
            self.device,
            self.device_type,
            self.triangles,
            self.timed_frames
        );
        let serial = |p: &PassStat| match (self.serialized, p.serial_cpu_ms) {
            (false, _) => String::new(),
            (true, Some(ms)) => format!(" {ms:>10.3}"),
            (true, None) => format!(" {:>10}", "-"),
        };
        s += &format!(
            "{:<22} {:>10} {:>10} {:>10}{}  {}\n",
            "pass",
            "median ms",
            "min ms",
            "max ms",
            if self.serialized { " serial CPU" } else { "" },
            "status"
        );
        for p in &self.passes {
            let status = match &p.reason {
                Some(r) => format!("{} ({r})", p.status),
                None => p.status.clone(),
            };
            if p.frames_run == 0 {
                let first = match p.first_frame_ms {
                    Some(ms) => format!("; ran in frame 1: {ms:.3} ms"),
                    None => String::new(),
                };
                s += &format!(
                    "{:<22} {:>10} {:>10} {:>10}{}  {status}{first}\n",
                    p.name,
                    "-",
                    "-",
                    "-",
                    serial(p)
                );
            } else {
                s += &format!(
                    "{:<22} {:>10.3} {:>10.3} {:>10.3}{}  {status}\n",
                    p.name,
                    p.median_ms,
                    p.min_ms,
                    p.max_ms,
                    serial(p)
                );
            }
        }
        s += &format!("{:<22} {:>10.3}\n", "frame (sum)", self.frame_ms);
        s += &format!("{:<22} {:>10.3}\n", "frame (CPU wall)", self.frame_wall_ms);
        s += &format!(
            "indirect fallback: {} pixels ({:.2} %); gathers: {} + {} blocks (2×2, 1×1), {} full\n",
            self.fallback_pixels,
            100.0 * self.fallback_fraction,
            self.fallback_block_gathers[0],
            self.fallback_block_gathers[1],
            self.fallback_full_gathers
        );
        s += &self.memory.table();
        for c in &self.culling {
            s += &format!(
                "culling {:<12} drawn {:>9} triangles, culled {:>9}\n",
                c.view, c.drawn_triangles, c.culled_triangles
            );
        }
        s
    }

    /// Writes the JSON to `path`, or to stdout when `path` is `-`.
    pub fn write_json(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)?;
        write_text(path, &(text + "\n"))
            .with_context(|| format!("cannot write stats {}", path.display()))
    }
}

/// A progress bar on stderr with `template` (indicatif's; the plain bar if it does not
/// parse) and `=> ` for its bar.
pub fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb
}
