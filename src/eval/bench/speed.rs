//! `bounce bench --speed`: what indirect light adds to the DL+SSAO frame, the
//! SSAO and fallback shares, and the screen-space passes against face count — measured in
//! one run, every row once per round in alternating order, each row the median of its
//! rounds. Writes `speed.md` (and prints it).
//!
//! Two timings per row and round, because lavapipe's timestamps attribute compute work to
//! the pass that ends after it (README, "Reading the timings"):
//! - the **frame**: the per-frame sum of the pass GPU times, passes recorded back to back
//!   as in a real frame (the number the ratios of frames use);
//! - the **per-pass split**: the same configuration with `serialize_passes` (submit and
//!   wait after every pass), each pass's own CPU time. The G-buffer and direct-light
//!   subpasses share one render pass, so one time (`gbuffer+direct_light`).

use crate::gpu::Context;
use crate::output::median;
use crate::passes::indirect::Fallback;
use crate::passes::ssao::{AoResolution, BlurKernel};
use crate::renderer::{Renderer, Settings};
use crate::scene::Scene;
use anyhow::Result;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The resolutions of the speed goals (512² and 1024×768).
pub const SIZES: [(u32, u32); 2] = [(512, 512), (1024, 768)];

/// Ambient radiance of every row: with none, the default composite (AO on the ambient
/// term only) needs no AO and the SSAO passes would be skipped; the DL+SSAO frame the
/// ratios divide by has them.
pub const AMBIENT: f32 = 0.05;

/// The measured configurations: (name, what it is, settings).
pub fn rows(width: u32, height: u32) -> Vec<(&'static str, &'static str, Settings)> {
    let base = Settings {
        width,
        height,
        cache_light: false,
        ambient: AMBIENT,
        ..Settings::default()
    };
    let with = |f: &dyn Fn(&mut Settings)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    let thesis = base.clone().without_techniques();
    vec![
        (
            "dl+ssao",
            "the default without indirect light",
            with(&|s| s.indirect.enabled = false),
        ),
        ("default", "the shipped defaults", base.clone()),
        (
            "accumulate",
            "default, `--accumulate 16` (its temporal gradient and history fill on), timed once the history is full",
            with(&|s| s.indirect.accumulate = 16),
        ),
        (
            "accumulate-150",
            "`accumulate` with `--rsm-samples 150` (the cut budget along the orbit, docs/results.md \"In motion\")",
            with(&|s| {
                s.indirect.accumulate = 16;
                s.indirect.samples = 150;
            }),
        ),
        (
            "accumulate-resampled",
            "`accumulate` with `--visibility-samples 2` (two resampled visibility tests per receiver instead of one per sample)",
            with(&|s| {
                s.indirect.accumulate = 16;
                s.indirect.visibility_samples = 2;
            }),
        ),
        (
            "gather",
            "default, `--fallback gather` (the thesis' full gather at every failed pixel)",
            with(&|s| s.indirect.fallback = Fallback::Gather),
        ),
        (
            "ssao-2d",
            "default, `--ssao-res full --ssao-blur-kernel 2d` (the SSAO before half resolution)",
            with(&|s| {
                s.ssao.resolution = AoResolution::Full;
                s.ssao.blur_kernel = BlurKernel::TwoD;
            }),
        ),
        (
            "ssao-full",
            "default, `--ssao-res full --ssao-blur-kernel separable` (the SSAO default before the half-resolution one)",
            with(&|s| {
                s.ssao.resolution = AoResolution::Full;
                s.ssao.blur_kernel = BlurKernel::Separable;
            }),
        ),
        (
            "thesis",
            "every technique beyond the thesis off (`Settings::without_techniques`)",
            thesis.clone(),
        ),
        ("thesis dl+ssao", "thesis without indirect light", {
            let mut s = thesis;
            s.indirect.enabled = false;
            s
        }),
    ]
}

/// One row's medians over its rounds.
#[derive(Clone, Debug, Default)]
pub struct SpeedRow {
    pub name: String,
    /// Median per-frame sum of pass GPU times (passes back to back).
    pub frame_ms: f64,
    /// Median CPU wall time per frame (record + submit + wait).
    pub wall_ms: f64,
    /// Serialized: median CPU time of each submission, by pass name.
    pub passes: BTreeMap<String, f64>,
    pub fallback_fraction: f64,
}

impl SpeedRow {
    fn sum(&self, names: &[&str]) -> f64 {
        names.iter().filter_map(|n| self.passes.get(*n)).sum()
    }
    /// SSAO and its blur (at half resolution the upsample is part of the blur pass).
    pub fn ssao_ms(&self) -> f64 {
        self.sum(&["ssao", "ssao_blur"])
    }
    pub fn indirect_ms(&self) -> f64 {
        self.sum(&[
            "indirect_gather",
            "indirect_gradient",
            "indirect_denoise",
            "indirect_interpolate",
            "indirect_fallback",
            "indirect_temporal",
        ])
    }
    pub fn fallback_ms(&self) -> f64 {
        self.sum(&["indirect_fallback"])
    }
    /// The passes that work per pixel only (no geometry): SSAO, indirect, composite. The
    /// direct light shares its submission with the G-buffer, so it is left out.
    pub fn screen_space_ms(&self) -> f64 {
        self.ssao_ms() + self.indirect_ms() + self.sum(&["composite"])
    }
}

/// One timing of `frames` frames after the warm-up (one frame; with `--accumulate N`,
/// 2N + 1, so that the history is full and the history fill serves the fallback's
/// pixels): (frame GPU sums, wall times, per-pass CPU times of the serialized
/// submissions, fallback fraction).
type Timing = (Vec<f64>, Vec<f64>, BTreeMap<String, Vec<f64>>, f64);

fn time_row(ctx: &Context, scene: &Scene, settings: &Settings, frames: u32) -> Result<Timing> {
    let mut r = Renderer::new(ctx, scene, settings.clone())?;
    let out = (|| -> Result<Timing> {
        r.update_uniforms(scene)?;
        let (mut gpu, mut wall, mut passes) = (Vec::new(), Vec::new(), BTreeMap::new());
        let warm_up = 1 + 2 * settings.indirect.accumulate;
        for i in 0..warm_up + frames {
            let t0 = std::time::Instant::now();
            let t = r.render_frame(ctx, false)?;
            if i < warm_up {
                continue;
            }
            wall.push(t0.elapsed().as_secs_f64() * 1e3);
            gpu.push(t.iter().map(|p| p.ms).sum());
            for p in &t {
                if let Some(cpu) = p.cpu_ms {
                    let name = if p.name == "direct_light" {
                        "gbuffer+direct_light"
                    } else {
                        p.name
                    };
                    passes
                        .entry(name.to_string())
                        .or_insert_with(Vec::new)
                        .push(cpu);
                }
            }
        }
        let fraction = r.fallback_stats()?.fraction;
        Ok((gpu, wall, passes, fraction))
    })();
    drop(r);
    out
}

/// A scene at one size: every row of `rows`, `rounds` rounds.
pub fn measure(
    ctx: &Context,
    scene: &Scene,
    width: u32,
    height: u32,
    frames: u32,
    rounds: u32,
) -> Result<Vec<SpeedRow>> {
    let specs = rows(width, height);
    // Per row: the rounds' medians (frame, wall, per pass) and the fallback fraction.
    let mut acc: Vec<Timing> = vec![Default::default(); specs.len()];
    for round in 0..rounds {
        for (k, (name, _, s)) in specs.iter().enumerate() {
            crate::errln!(
                "bench --speed: {} {width}×{height} round {}/{rounds}: {name}",
                scene.name,
                round + 1
            );
            let (gpu, wall, _, fraction) = time_row(ctx, scene, s, frames)?;
            let serial = Settings {
                serialize_passes: true,
                ..s.clone()
            };
            let (_, _, passes, _) = time_row(ctx, scene, &serial, frames)?;
            let a = &mut acc[k];
            a.0.push(median(&gpu));
            a.1.push(median(&wall));
            for (p, v) in passes {
                a.2.entry(p).or_default().push(median(&v));
            }
            a.3 = fraction;
        }
    }
    Ok(specs
        .iter()
        .zip(acc)
        .map(|((name, _, _), (gpu, wall, passes, fraction))| SpeedRow {
            name: name.to_string(),
            frame_ms: median(&gpu),
            wall_ms: median(&wall),
            passes: passes.into_iter().map(|(k, v)| (k, median(&v))).collect(),
            fallback_fraction: fraction,
        })
        .collect())
}

/// Measured rows of one scene at one size.
pub struct SceneSpeed {
    pub scene: String,
    pub triangles: usize,
    pub width: u32,
    pub height: u32,
    pub rows: Vec<SpeedRow>,
}

impl SceneSpeed {
    pub fn row(&self, name: &str) -> Option<&SpeedRow> {
        self.rows.iter().find(|r| r.name == name)
    }
}

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.2}", a / b),
        _ => "–".into(),
    }
}

/// The markdown report: the goals, then one table per scene and size.
pub fn report(ctx: &Context, all: &[SceneSpeed], frames: u32, rounds: u32) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Speed\n\n`bounce bench --speed` ({}. \
         Every row: RSM re-rendered every frame (`--no-light-cache`), ambient {AMBIENT} so the SSAO passes run, \
         {frames} timed frames after a warm-up, once per round in alternating order, median of {rounds} rounds. \
         *frame* = per-frame sum of the pass GPU times with the passes back to back; the per-pass columns come from \
         the same row run with `--serialize-passes` (each submission's CPU time; on lavapipe the only per-pass split \
         to trust). Ratios of frames use *frame*; shares of passes use the serialized split.\n",
        super::provenance(ctx)
    );
    md += "### Goals\n\n| scene | size | indirect: default / dl+ssao (≤ 1.25) | accumulate / dl+ssao | accumulate-150 / dl+ssao | accumulate-resampled / dl+ssao | thesis / thesis dl+ssao | SSAO+blur: default / ssao-2d (≤ 0.50) | ssao-full / ssao-2d | fallback / indirect: default (≤ 0.25) | accumulate | gather |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for s in all {
        let f = |n: &str| s.row(n).map(|r| r.frame_ms);
        let ssao = |n: &str| s.row(n).map(|r| r.ssao_ms());
        let share = |n: &str| {
            s.row(n)
                .map(|r| r.fallback_ms() / r.indirect_ms().max(1e-9))
        };
        let _ = writeln!(
            md,
            "| {} | {}×{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.scene,
            s.width,
            s.height,
            ratio(f("default"), f("dl+ssao")),
            ratio(f("accumulate"), f("dl+ssao")),
            ratio(f("accumulate-150"), f("dl+ssao")),
            ratio(f("accumulate-resampled"), f("dl+ssao")),
            ratio(f("thesis"), f("thesis dl+ssao")),
            ratio(ssao("default"), ssao("ssao-2d")),
            ratio(ssao("ssao-full"), ssao("ssao-2d")),
            share("default").map_or("–".into(), |v| format!("{v:.2}")),
            share("accumulate").map_or("–".into(), |v| format!("{v:.2}")),
            share("gather").map_or("–".into(), |v| format!("{v:.2}")),
        );
    }
    // Flatness in face count: the same size, the scenes with the fewest and the most
    // triangles.
    for &(w, h) in &SIZES {
        let at: Vec<&SceneSpeed> = all
            .iter()
            .filter(|s| (s.width, s.height) == (w, h) && s.scene != "default")
            .collect();
        let (Some(lo), Some(hi)) = (
            at.iter().min_by_key(|s| s.triangles),
            at.iter().max_by_key(|s| s.triangles),
        ) else {
            continue;
        };
        if lo.triangles == hi.triangles {
            continue;
        }
        for row in ["default", "gather"] {
            let ss = |s: &SceneSpeed| s.row(row).map(|r| r.screen_space_ms());
            let _ = writeln!(
                md,
                "\nScreen-space passes (SSAO, indirect, composite), `{row}`, {w}×{h}: {} ({} triangles) / {} ({} triangles) = {} (goal ≤ 1.10).",
                hi.scene,
                hi.triangles,
                lo.scene,
                lo.triangles,
                ratio(ss(hi), ss(lo))
            );
        }
    }
    md += "\nRows: ";
    let specs = rows(64, 64);
    md += &specs
        .iter()
        .map(|(n, what, _)| format!("`{n}`: {what}"))
        .collect::<Vec<_>>()
        .join("; ");
    md += ".\n";
    for s in all {
        let names: Vec<String> = {
            let mut v: Vec<String> = Vec::new();
            for r in &s.rows {
                for k in r.passes.keys() {
                    if !v.contains(k) {
                        v.push(k.clone());
                    }
                }
            }
            // In the frame's order (the unpruned plan of an accumulating frame has every
            // pass).
            let mut every = Settings {
                prune: false,
                ..Settings::default()
            };
            every.indirect.accumulate = 16;
            let order: Vec<&str> = crate::renderer::frame_plan(&every)
                .iter()
                .map(|p| p.decl.name)
                .collect();
            let at = |n: &str| {
                // (The light pass is `rsm` with indirect light, else `shadow_map`.)
                let n = match n {
                    "gbuffer+direct_light" => "direct_light",
                    "shadow_map" => "rsm",
                    n => n,
                };
                order.iter().position(|o| *o == n).unwrap_or(order.len())
            };
            v.sort_by_key(|n| at(n));
            v
        };
        let _ = writeln!(
            md,
            "\n### {} ({} triangles), {}×{}\n",
            s.scene, s.triangles, s.width, s.height
        );
        md += "| row | frame ms | wall ms | fallback px % |";
        for n in &names {
            let _ = write!(md, " {n} |");
        }
        md += "\n|---|---:|---:|---:|";
        md += &"---:|".repeat(names.len());
        md += "\n";
        for r in &s.rows {
            let _ = write!(
                md,
                "| {} | {:.1} | {:.1} | {:.2} |",
                r.name,
                r.frame_ms,
                r.wall_ms,
                100.0 * r.fallback_fraction
            );
            for n in &names {
                match r.passes.get(n) {
                    Some(v) => {
                        let _ = write!(md, " {v:.1} |");
                    }
                    None => md += " – |",
                }
            }
            md += "\n";
        }
    }
    md
}

/// Measure every scene at every size and write `speed.md` into `out`.
pub fn run(
    ctx: &Context,
    scenes: &[Scene],
    sizes: &[(u32, u32)],
    frames: u32,
    rounds: u32,
    out: &Path,
) -> Result<String> {
    let mut all = Vec::new();
    for scene in scenes {
        for &(w, h) in sizes {
            all.push(SceneSpeed {
                scene: scene.name.clone(),
                triangles: scene.triangle_count(),
                width: w,
                height: h,
                rows: measure(ctx, scene, w, h, frames, rounds)?,
            });
        }
    }
    let md = report(ctx, &all, frames, rounds);
    std::fs::create_dir_all(out)?;
    let path = out.join("speed.md");
    std::fs::write(&path, &md)?;
    crate::errln!("wrote {}", path.display());
    Ok(md)
}
