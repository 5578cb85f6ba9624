//! The measurement: each configuration rendered on each scene, timed over its frames
//! (every round in alternating order), its images read back and compared with the
//! references (`reference`): one `Row` each. `mark_pareto` then marks the rows no other
//! row of the scene beats on both time and error.

use super::*;
use crate::gpu::{Context, PassTiming};
use crate::renderer::{Renderer, Settings, View};
use crate::scene::Scene;
use anyhow::{Context as _, Result};
use std::time::Instant;

/// The images a row is measured by (at the error resolution).
pub(crate) struct RowImages {
    /// Final linear RGB.
    pub(crate) final_rgb: Vec<f32>,
    /// Direct light RGB.
    pub(crate) direct: Vec<f32>,
    /// Blurred AO, one value per pixel.
    pub(crate) ao: Vec<f32>,
    /// Indirect irradiance RGB (zeros without indirect light).
    pub(crate) indirect: Vec<f32>,
}

/// Read back the final image, then the AO and indirect views, from `r` (left on the
/// last view).
pub(crate) fn capture(ctx: &Context, r: &mut Renderer, scene: &Scene) -> Result<RowImages> {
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
        row::gt_pair(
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
}
