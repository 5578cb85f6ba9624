//! `bounce bench --path P --frames N`: error in motion. Each row (a configuration on a
//! scene) renders the N frames of the path in one renderer, with whatever history its
//! settings keep, as the demo would; every frame is measured against that frame's own
//! path-traced truth (`ReferenceCache::groundtruth`, cached, the same random sequence per
//! pixel in every frame). Per frame:
//! - **indirect rel RMSE**: the indirect light as composited (final − direct, so what the
//!   AO does to it counts) against the truth's indirect radiance, with the truth's own
//!   noise removed in quadrature (`eval::motion::without_truth_noise`);
//! - **final FLIP**: the final image against the truth's (as measured: the final image's
//!   truth noise is 0.5–1.5 % at the sample counts used, far below the renderer's error);
//!
//! and per row: the medians of those, the GPU frame time (median over the frames after
//! the first), the **flicker** of the indirect light (`eval::motion::flicker`) and, for a
//! path with a light jump, the **lag** (`eval::motion::lag`: measured against the larger
//! of the error before the jump and that of a fresh renderer, with no history, at the
//! jump frame). Flicker is against the truth as it is: a perfect renderer scores about
//! √2 × the truth's noise against it where the frames' noise is independent (the report
//! prints the truth's noise beside it). Writes `motion.csv` (one
//! line per row), `motion-frames.csv` (one line per row and frame), `motion.json`,
//! `motion.md` and `motion-SCENE.png` (error against frame, one line per row).

use super::{plot, Config, Progress, ProgressMode, ReferenceCache};
use crate::app::MotionPath;
use crate::eval::motion::{flicker, lag, without_truth_noise};
use crate::gpu::Context;
use crate::renderer::{Renderer, View};
use crate::scene::Scene;
use anyhow::{Context as _, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What a motion run measures besides the device and the scenes.
#[derive(Clone, Debug)]
pub struct MotionOptions {
    pub path: MotionPath,
    /// The path's text as given (for the reports).
    pub path_text: String,
    pub frames: u32,
    pub width: u32,
    pub height: u32,
    pub configs: Vec<Config>,
    pub gt_spp: u32,
    pub gt_seed: u64,
    pub ambient: f32,
    pub exposure: f32,
    pub cache_dir: PathBuf,
    pub out_dir: Option<PathBuf>,
    pub progress: ProgressMode,
    pub command_line: String,
}

/// One frame of a row.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MotionFrame {
    pub frame: u32,
    /// Sum of the frame's pass GPU times.
    pub gpu_ms: f64,
    /// Indirect rel RMSE with the truth's noise removed.
    pub indirect_rel_rmse: f64,
    /// Indirect rel RMSE against the truth as it is (noise included).
    pub indirect_rel_rmse_measured: f64,
    /// The truth's own relative noise of its indirect light.
    pub truth_noise: f64,
    pub final_flip: f64,
}

/// One configuration on one scene along the path.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MotionRow {
    pub scene: String,
    pub config: String,
    pub width: u32,
    pub height: u32,
    pub frames: Vec<MotionFrame>,
    /// Median GPU frame time over the frames after the first.
    pub ms: f64,
    /// Median over frames of the indirect rel RMSE (truth noise removed).
    pub indirect_rel_rmse: f64,
    /// Median over frames of the final FLIP.
    pub final_flip: f64,
    /// Flicker of the indirect light (NaN for one frame).
    pub flicker: f64,
    /// Median over frames of the truth's own relative noise of its indirect light.
    pub truth_noise: f64,
    /// Frames after the light jump until the error is back within 1.1× the larger of its
    /// value before and `fresh_error_at_jump` (`None`: not within the run, or no jump on
    /// the path).
    pub lag: Option<usize>,
    /// The indirect error of a renderer without history at the jump frame.
    pub fresh_error_at_jump: Option<f64>,
}

#[derive(serde::Serialize)]
struct MotionReport<'a> {
    command_line: &'a str,
    provenance: String,
    path: &'a str,
    frames: u32,
    gt_spp: u32,
    rows: &'a [MotionRow],
}

/// Each scene's per-frame truth, then every configuration along the path.
pub fn run(ctx: &Context, scenes: &[Scene], o: &MotionOptions) -> Result<Vec<MotionRow>> {
    let mut cache = ReferenceCache::new(&o.cache_dir)?;
    let progress = Progress::new((scenes.len() * o.configs.len()) as u64, o.progress);
    let mut rows = Vec::new();
    for scene in scenes {
        o.path
            .check(scene, o.frames)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("scene {}", scene.name))?;
        let mut placed = Vec::with_capacity(o.frames as usize);
        let mut truths = Vec::with_capacity(o.frames as usize);
        for i in 0..o.frames {
            let mut s = scene.clone();
            o.path.place(scene, &mut s, i, o.frames);
            let t0 = std::time::Instant::now();
            let before = cache.events.len();
            truths.push(cache.groundtruth(
                &s,
                (o.width, o.height),
                o.gt_spp,
                o.gt_seed,
                &progress,
            )?);
            if cache.events.get(before).is_some_and(|e| e.computed) {
                progress.println(&format!(
                    "{}: truth of frame {}/{} traced in {:.1} s",
                    scene.name,
                    i + 1,
                    o.frames,
                    t0.elapsed().as_secs_f64()
                ));
            }
            placed.push(s);
        }
        cache.clear_memory();
        for config in &o.configs {
            progress.message(&format!("{}: {} along the path", scene.name, config.name));
            let row = measure_row(ctx, scene, &placed, &truths, config, o)?;
            progress.println(&row_line(&row));
            progress.done_one();
            rows.push(row);
        }
    }
    progress.finish();
    Ok(rows)
}

/// The row of `config` along the frames `placed` with truths `truths`.
fn measure_row(
    ctx: &Context,
    scene: &Scene,
    placed: &[Scene],
    truths: &[std::sync::Arc<super::GtRef>],
    config: &Config,
    o: &MotionOptions,
) -> Result<MotionRow> {
    let settings = config.settings(o.width, o.height, o.ambient, o.exposure);
    // The direct light has no history: a second renderer showing only it gives each
    // frame's direct image without rendering the measured renderer's frame twice (which
    // would feed its history twice).
    let mut direct_settings = settings.clone();
    direct_settings.view = View::Direct;
    let mut r = Renderer::new(ctx, scene, settings.clone())?;
    let mut d = Renderer::new(ctx, scene, direct_settings)?;
    let (mut frames, mut indirect, mut truth_indirect) = (Vec::new(), Vec::new(), Vec::new());
    let jump = o.path.light_jump.map(|(k, _)| k as usize);
    // The error of a renderer without history at the jump frame (the lag's reference
    // when the new light is harder for the technique itself).
    let mut fresh = 0.0;
    for (i, (s, g)) in placed.iter().zip(truths).enumerate() {
        r.update_uniforms(s)?;
        let t = r.render_frame(ctx, true)?;
        let final_rgb = crate::app::rgb(&r.read_images()?.hdr);
        d.update_uniforms(s)?;
        d.render_frame(ctx, true)?;
        let direct = crate::app::rgb(&d.read_images()?.hdr);
        let term: Vec<f32> = final_rgb.iter().zip(&direct).map(|(f, d)| f - d).collect();
        let error = |term: &[f32]| -> Result<f64> {
            Ok(super::metrics::errors(term, &g.indirect, 3, &g.mask)
                .context("indirect error")?
                .rel_rmse)
        };
        let measured = error(&term)?;
        if jump == Some(i) && i > 0 {
            let mut f = Renderer::new(ctx, s, settings.clone())?;
            f.update_uniforms(s)?;
            f.render_frame(ctx, true)?;
            let first = crate::app::rgb(&f.read_images()?.hdr);
            drop(f);
            let term: Vec<f32> = first.iter().zip(&direct).map(|(f, d)| f - d).collect();
            fresh = without_truth_noise(error(&term)?, g.noise.indirect);
        }
        let flip = super::metrics::flip_mean(
            &final_rgb,
            &g.final_rgb,
            o.width,
            o.height,
            settings.exposure,
            &g.mask,
        );
        frames.push(MotionFrame {
            frame: i as u32,
            gpu_ms: t.iter().map(|p| p.ms).sum(),
            indirect_rel_rmse: without_truth_noise(measured, g.noise.indirect),
            indirect_rel_rmse_measured: measured,
            truth_noise: g.noise.indirect,
            final_flip: flip,
        });
        indirect.push(term);
        truth_indirect.push(g.indirect.clone());
    }
    drop(d);
    drop(r);
    // Flicker over the pixels that are geometry in every frame.
    let mask: Vec<bool> = (0..(o.width * o.height) as usize)
        .map(|p| truths.iter().all(|g| g.mask[p]))
        .collect();
    let median = |f: &dyn Fn(&MotionFrame) -> f64| {
        crate::output::median(&frames.iter().map(f).collect::<Vec<_>>())
    };
    let errors: Vec<f64> = frames.iter().map(|f| f.indirect_rel_rmse).collect();
    let timed: Vec<f64> = frames.iter().skip(1).map(|f| f.gpu_ms).collect();
    Ok(MotionRow {
        scene: scene.name.clone(),
        config: config.name.clone(),
        width: o.width,
        height: o.height,
        ms: if timed.is_empty() {
            frames[0].gpu_ms
        } else {
            crate::output::median(&timed)
        },
        indirect_rel_rmse: median(&|f| f.indirect_rel_rmse),
        final_flip: median(&|f| f.final_flip),
        truth_noise: median(&|f| f.truth_noise),
        flicker: flicker(&indirect, &truth_indirect, 3, &mask),
        lag: jump.and_then(|k| lag(&errors, k, fresh)),
        fresh_error_at_jump: jump.map(|_| fresh),
        frames,
    })
}

fn lag_text(r: &MotionRow, path: &MotionPath) -> String {
    match (path.light_jump, r.lag) {
        (None, _) => "–".into(),
        (Some(_), Some(n)) => n.to_string(),
        (Some((k, _)), None) => format!("> {}", r.frames.len().saturating_sub(k as usize + 1)),
    }
}

/// The measured columns as printed: scene, configuration, ms, indirect error, final FLIP,
/// flicker.
fn cells(r: &MotionRow) -> [String; 6] {
    [
        r.scene.clone(),
        r.config.clone(),
        format!("{:.2}", r.ms),
        format!("{:.4}", r.indirect_rel_rmse),
        format!("{:.4}", r.final_flip),
        format!("{:.4}", r.flicker),
    ]
}

fn row_line(r: &MotionRow) -> String {
    let [scene, config, ms, error, flip, flicker] = cells(r);
    let lag = r.lag.map(|l| format!(", lag {l}")).unwrap_or_default();
    format!(
        "{scene} {config}: {ms} ms, indirect rel RMSE {error}, final FLIP {flip}, \
         flicker {flicker}{lag}"
    )
}

/// The markdown table of the rows.
pub fn markdown(rows: &[MotionRow], o: &MotionOptions, provenance: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# In motion: `--path {}`, {} frames at {}×{}\n\nMeasured with `{}` ({provenance}). \
         Per-frame truth: {} samples/pixel. Errors are medians over the frames; the \
         indirect error has the truth's noise removed; flicker is the indirect light's \
         change between frames that the truth does not have, relative to its mean; lag is \
         the frames after the light jump until the indirect error is back within 1.1× the \
         larger of its value before and a fresh renderer's (no history) at the jump; ms is \
         the median of the frames' summed pass GPU times with every frame read back \
         (`bench --speed` is the place for timings).\n",
        o.path_text, o.frames, o.width, o.height, o.command_line, o.gt_spp
    );
    s += "| scene | configuration | ms | indirect rel RMSE | final FLIP | flicker | lag (frames) | truth noise |\n";
    s += "|---|---|---:|---:|---:|---:|---:|---:|\n";
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} |",
            cells(r).join(" | "),
            lag_text(r, &o.path),
            r.truth_noise
        );
    }
    s
}

/// Write the CSVs, the JSON, the markdown and one plot per scene to `dir`.
pub fn write_all(
    rows: &[MotionRow],
    o: &MotionOptions,
    provenance: &str,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut written = Vec::new();
    let mut write = |name: &str, text: String| -> Result<()> {
        let p = dir.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
        written.push(p);
        Ok(())
    };
    let mut csv = String::from(
        "scene,config,width,height,frames,path,ms,indirect_rel_rmse,final_flip,flicker,lag_frames,fresh_error_at_jump,truth_noise\n",
    );
    let mut per_frame = String::from(
        "scene,config,frame,gpu_ms,indirect_rel_rmse,indirect_rel_rmse_measured,truth_noise,final_flip\n",
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},\"{}\",{:.4},{:.6},{:.6},{:.6},{},{},{:.6}",
            r.scene,
            r.config,
            r.width,
            r.height,
            r.frames.len(),
            o.path_text,
            r.ms,
            r.indirect_rel_rmse,
            r.final_flip,
            r.flicker,
            r.lag.map(|l| l.to_string()).unwrap_or_default(),
            r.fresh_error_at_jump
                .map(|e| format!("{e:.6}"))
                .unwrap_or_default(),
            r.truth_noise
        );
        for f in &r.frames {
            let _ = writeln!(
                per_frame,
                "{},{},{},{:.4},{:.6},{:.6},{:.6},{:.6}",
                r.scene,
                r.config,
                f.frame,
                f.gpu_ms,
                f.indirect_rel_rmse,
                f.indirect_rel_rmse_measured,
                f.truth_noise,
                f.final_flip
            );
        }
    }
    write("motion.csv", csv)?;
    write("motion-frames.csv", per_frame)?;
    let report = MotionReport {
        command_line: &o.command_line,
        provenance: provenance.to_string(),
        path: &o.path_text,
        frames: o.frames,
        gt_spp: o.gt_spp,
        rows,
    };
    write("motion.json", serde_json::to_string_pretty(&report)?)?;
    write("motion.md", markdown(rows, o, provenance))?;
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for scene in scenes {
        let series: Vec<(String, Vec<f64>)> = rows
            .iter()
            .filter(|r| r.scene == scene)
            .map(|r| {
                let e = r.frames.iter().map(|f| f.indirect_rel_rmse).collect();
                (r.config.clone(), e)
            })
            .collect();
        let p = dir.join(format!("motion-{}.png", super::reference::sanitize(scene)));
        let title = format!("{scene}: --path {}", o.path_text);
        plot::series_plot(&p, &title, "frame", "indirect rel RMSE", &series)?;
        written.push(p);
    }
    Ok(written)
}
