//! `bounce`: render, measure and compare the thesis pipeline from the command line.

use anyhow::{bail, Context as _, Result};
use bounce::gpu::{Context, ContextOptions};
use bounce::renderer::{Settings, View};
use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod args;
use args::*;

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
            p.decl.reads().iter().map(|r| r.name()).collect::<Vec<_>>(),
            p.decl.writes().iter().map(|r| r.name()).collect::<Vec<_>>()
        );
    }
}

/// Destroy the context, then report the validation messages of the whole run, including
/// those the layer emits at vkDestroyDevice (leaked objects).
fn check_validation(ctx: Context) -> Result<()> {
    bounce::app::finish_validation(ctx)
}

fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let pb = bounce::output::progress_bar(
        len,
        "{msg} [{bar:40}] {pos}/{len} tiles, {elapsed} elapsed, ETA {eta}",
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

/// `BOUNCE_LEAK_BYTES_PER_FRAME` (0 when unset): the leak check's positive control.
fn leak_bytes_per_frame() -> Result<usize> {
    match std::env::var("BOUNCE_LEAK_BYTES_PER_FRAME") {
        Err(_) => Ok(0),
        Ok(v) => v.trim().parse().map_err(|_| {
            anyhow::anyhow!("BOUNCE_LEAK_BYTES_PER_FRAME={v:?} is not a whole number of bytes")
        }),
    }
}

/// Frame `i`'s file of `--out`/`--exr` with `--path`: `{frame}` in the name replaced by
/// the 4-digit frame number, else `_NNNN` before the extension.
fn frame_file(out: &std::path::Path, i: u32) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let named = if name.contains("{frame}") {
        name.replace("{frame}", &format!("{i:04}"))
    } else {
        match name.rsplit_once('.') {
            Some((stem, ext)) => format!("{stem}_{i:04}.{ext}"),
            None => format!("{name}_{i:04}"),
        }
    };
    out.with_file_name(named)
}

fn render(a: RenderArgs) -> Result<()> {
    check_render_outputs(&a.out, a.stats.as_ref())?;
    let (scene, display) = a.frame.scene()?;
    let settings = a.frame.settings(&display);
    let ctx = context(a.device.device.clone())?;
    settings.validate(&ctx)?;
    bounce::errln!(
        "rendering {} ({} triangles) at {}x{} on {}, {} frame(s)",
        scene.name,
        scene.triangle_count(),
        settings.width,
        settings.height,
        ctx.info.name,
        a.frames
    );
    let mut leaks = bounce::app::LeakCheck::new(a.frames);
    let leak_per_frame = leak_bytes_per_frame()?;
    let progress = a.frames >= 1000;
    let path = a
        .path
        .unwrap_or_else(|| bounce::app::MotionPath::orbit(a.orbit));
    let mut write_frame = |i: u32, img: &bounce::renderer::FrameImages| -> Result<()> {
        let out = frame_file(&a.out.out, i);
        bounce::output::write_image(&out, img.width, img.height, &img.ldr, &img.hdr)?;
        if let Some(exr) = &a.out.exr {
            bounce::output::write_exr(&frame_file(exr, i), img.width, img.height, &img.hdr)?;
        }
        Ok(())
    };
    let every_frame: Option<bounce::app::FrameSink> = match a.path {
        Some(_) => Some(&mut write_frame),
        None => None,
    };
    log_plan(&settings);
    let kept = match a.check_leaks {
        true => leaks.kept_frames(),
        false => bounce::app::MAX_KEPT_FRAMES,
    };
    let run = bounce::app::RunOptions {
        path,
        kept_frames: kept,
        every_frame,
    };
    let r = bounce::app::render_path(&ctx, &scene, &settings, a.frames, run, |i| {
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
        if leak_per_frame > 0 {
            // The positive control: memory written (so resident) and never freed.
            std::hint::black_box(vec![1u8; leak_per_frame].leak());
        }
        leaks.observe(&ctx, i);
        if progress && (i + 1) % 1000 == 0 {
            bounce::errln!(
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
    if a.path.is_some() {
        for out in std::iter::once(&a.out.out).chain(&a.out.exr) {
            bounce::errln!(
                "wrote {} frames: {} … {}",
                a.frames,
                frame_file(out, 0).display(),
                frame_file(out, a.frames - 1).display()
            );
        }
    } else {
        bounce::output::write_image(
            &a.out.out,
            r.images.width,
            r.images.height,
            &r.images.ldr,
            &r.images.hdr,
        )?;
        bounce::errln!("wrote {}", a.out.out.display());
        if let Some(exr) = &a.out.exr {
            bounce::output::write_exr(exr, r.images.width, r.images.height, &r.images.hdr)?;
            bounce::errln!("wrote {}", exr.display());
        }
    }
    if a.stats.as_deref().is_some_and(bounce::output::is_stdout) {
        eprint!("{}", r.stats.table());
    } else {
        bounce::output::print_stdout(&r.stats.table());
    }
    if let Some(path) = &a.stats {
        r.stats.write_json(path)?;
        if !bounce::output::is_stdout(path) {
            bounce::errln!("wrote {}", path.display());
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
    let params = bounce::eval::reference::ao::AoParams {
        radius: bounce::renderer::ssao_radius(&scene, &settings),
        rays_per_pixel: a.rays,
        seed: a.seed,
    };
    params.validate().map_err(anyhow::Error::msg)?;
    check_reference_size(r)?;
    bounce::errln!(
        "reference AO: {} ({} triangles) at {}x{}, radius {}, {} rays/pixel",
        scene.name,
        scene.triangle_count(),
        r.width,
        r.height,
        params.radius,
        params.rays_per_pixel
    );
    let t0 = std::time::Instant::now();
    let ao = bounce::eval::reference::ao::reference_ao(&scene, r.width, r.height, &params, true);
    bounce::errln!("traced in {:.2} s", t0.elapsed().as_secs_f64());
    bounce::output::write_ao_images(&a.out.out, r.width, r.height, &ao)?;
    bounce::errln!("wrote {}", a.out.out.display());
    if let Some(exr) = &a.out.exr {
        bounce::output::write_ao_images(exr, r.width, r.height, &ao)?;
        bounce::errln!("wrote {}", exr.display());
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
        &display,
    );
    let ctx = context(a.device.device.clone())?;
    bounce::errln!(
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
    bounce::errln!("evaluated in {:.2} s", t0.elapsed().as_secs_f64());
    bounce::output::write_exr(&out, pair.width, pair.height, &pair.exact)?;
    bounce::errln!("wrote {}", out.display());
    // Display previews (exposure, clamp, sRGB) of the exact and the sampled result.
    for (suffix, data) in [("", &pair.exact), ("-sampled", &pair.sampled)] {
        let stem = out.file_stem().unwrap_or_default().to_string_lossy();
        let png = out.with_file_name(format!("{stem}{suffix}.png"));
        let ldr = bounce::output::to_srgb8_tonemapped(data, settings.exposure, settings.tonemap);
        bounce::output::write_png(&png, pair.width, pair.height, &ldr)?;
        bounce::errln!("wrote {}", png.display());
    }
    let e = bounce::eval::compare::compare(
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

/// The truth's progress on stderr.
struct TruthProgress;

impl bounce::eval::bench::reference::RefProgress for TruthProgress {
    fn reference_started(&self, what: &str) {
        bounce::errln!("tracing {what}");
    }
    fn reference_tiles(&self, _done: u32, _total: u32) {}
}

/// `reference groundtruth --path P --frames N`: each frame's truth from the cache or
/// traced into it, written as NAME_NNNN.exr with its parts and a preview.
fn groundtruth_frames(
    a: &ReferenceGtArgs,
    scene: &bounce::scene::Scene,
    path: bounce::app::MotionPath,
    (exposure, tonemap): (f32, bounce::output::Tonemap),
) -> Result<()> {
    use bounce::eval::reference::groundtruth::{GroundTruth, PixelFilter};
    if a.pixel_filter != PixelFilter::Center {
        bail!("--path traces through pixel centres (the cache's filter): drop --pixel-filter");
    }
    if a.frames == 0 {
        bail!("--frames must be at least 1");
    }
    path.check(scene, a.frames).map_err(anyhow::Error::msg)?;
    let mut cache = bounce::eval::bench::ReferenceCache::new(&a.cache)?;
    let (w, h) = (a.size.width, a.size.height);
    let rgba = |rgb: &[f32]| -> Vec<f32> {
        rgb.chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 1.0])
            .collect()
    };
    let mut moving = scene.clone();
    for i in 0..a.frames {
        path.place(scene, &mut moving, i, a.frames);
        let t0 = std::time::Instant::now();
        let before = cache.events.len();
        let gt = cache.groundtruth(&moving, (w, h), a.spp, a.seed, &TruthProgress)?;
        let how = match cache.events.get(before) {
            Some(e) if e.computed => "traced",
            Some(_) => "from the cache",
            None => "the same as an earlier frame",
        };
        let exr = frame_file(&a.exr, i);
        bounce::output::write_exr(&exr, w, h, &rgba(&gt.final_rgb))?;
        for (what, data) in [
            ("direct", &gt.direct),
            ("indirect", &gt.indirect),
            ("irradiance", &gt.irradiance),
        ] {
            bounce::output::write_exr(&GroundTruth::sibling(&exr, what), w, h, &rgba(data))?;
        }
        let png = exr.with_extension("png");
        let ldr = bounce::output::to_srgb8_tonemapped(&rgba(&gt.final_rgb), exposure, tonemap);
        bounce::output::write_png(&png, w, h, &ldr)?;
        bounce::errln!(
            "frame {}/{}: {} in {:.1} s, indirect noise {:.4}: wrote {} (+ parts, {})",
            i + 1,
            a.frames,
            how,
            t0.elapsed().as_secs_f64(),
            gt.noise.indirect,
            exr.display(),
            png.display()
        );
    }
    bounce::errln!("cache: {}", a.cache.display());
    Ok(())
}

fn reference_groundtruth(a: ReferenceGtArgs) -> Result<()> {
    use bounce::eval::reference::groundtruth::{self, GtParams};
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
    let exposure = a.display.exposure_or(&display);
    let tonemap = a.display.tonemap_or(&display);
    if let Some(path) = a.path {
        return groundtruth_frames(&a, &scene, path, (exposure, tonemap));
    }
    if scene.lights.is_empty() {
        bounce::errln!("note: the scene has no light; the ground truth is black");
    }
    bounce::errln!(
        "ground truth: {} ({} triangles) at {}x{}, {} samples/pixel ({:?} pixel filter)",
        scene.name,
        scene.triangle_count(),
        r.width,
        r.height,
        params.half() * 2,
        params.filter
    );
    let gt = groundtruth::render(&scene, r.width, r.height, &params, true);
    bounce::errln!(
        "traced {:.3e} rays in {:.1} s ({:.2} Mrays/s)",
        gt.rays as f64,
        gt.seconds,
        gt.rays_per_second() / 1e6
    );
    for p in gt.write_exrs(&exr)? {
        bounce::errln!("wrote {}", p.display());
    }
    bounce::output::write_png(
        &png,
        gt.width,
        gt.height,
        &bounce::output::to_srgb8_tonemapped(&gt.final_rgba, exposure, tonemap),
    )?;
    bounce::errln!("wrote {}", png.display());
    bounce::outln!(
        "noise (relative RMS error of the {}-sample image, from its two halves): \
         final {:.4}, direct {:.4}, indirect {:.4}, irradiance {:.4}",
        gt.spp,
        gt.noise.final_image,
        gt.noise.direct,
        gt.noise.indirect,
        gt.noise.irradiance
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
    let (wa, ha, ca, va) = bounce::eval::compare::read_image_channels(&a.a)?;
    let (wb, hb, _, vb) = bounce::eval::compare::read_image_channels(&a.b)?;
    if (wa, ha) != (wb, hb) {
        bail!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}",
            a.a.display(),
            a.b.display()
        );
    }
    let mask = match &a.mask {
        Some(m) => Some(bounce::output::read_mask(m, wa, ha)?),
        None => None,
    };
    let e = bounce::eval::compare::compare(&va, &vb, ca, mask.as_deref())
        .map_err(anyhow::Error::msg)?;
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
        bounce::errln!("wrote {} (white = {max})", d.display());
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
    let settings = a.frame.settings(&display);
    let script = a
        .script
        .as_deref()
        .map(bounce::view::Script::load)
        .transpose()?;
    if let Some(p) = &a.path {
        p.check(&scene, a.frames).map_err(anyhow::Error::msg)?;
    }
    let mut context = ContextOptions::from_env_checked()?;
    context.device_filter = a.device.device.clone();
    bounce::view::run(bounce::view::ViewOptions {
        scene,
        settings,
        vsync: !a.no_vsync,
        ui: !a.no_ui,
        target_ms: a.target_ms,
        scene_name: a.frame.scene.scene.to_string_lossy().into_owned(),
        assets: assets_root(&a.frame.scene.assets),
        script,
        context,
        path: a.path.map(|p| (p, a.frames)),
    })?;
    Ok(())
}

fn export_mitsuba(a: ExportMitsubaArgs) -> Result<()> {
    let scene = bounce::scene::load(&a.scene, &assets_root(&a.assets))?.scene;
    let opts = bounce::eval::mitsuba::ExportOptions {
        width: a.width,
        height: a.height,
        spp: a.spp,
        max_depth: a.max_depth,
    };
    let s = bounce::eval::mitsuba::export(&scene, &a.out, &opts)?;
    for w in &s.warnings {
        bounce::errln!("warning: {w}");
    }
    bounce::outln!(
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
        bounce::errln!("error: {e}");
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
            bounce::eval::bench::run_cli(a, &assets)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            bounce::errln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
