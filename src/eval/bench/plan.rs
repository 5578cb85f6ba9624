//! `bounce bench --plan`: what the frame plan saves, measured in one run — camera-only
//! motion with the cached RSM against re-rendering it every frame; the AO-off and
//! indirect-off plans against the full plan; culled against unculled on a scene with
//! off-screen geometry; background skip on and off on a scene with sky. Writes `plan.md`
//! (and prints it).

use crate::app::MotionPath;
use crate::frame::culling::ViewCull;
use crate::gpu::Context;
use crate::output::median;
use crate::renderer::{Renderer, Settings};
use crate::scene::Scene;
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One measured configuration.
#[derive(Clone)]
pub struct PlanRow {
    pub name: String,
    /// Median over the timed frames of the per-frame sum of pass GPU times.
    pub gpu_ms: f64,
    /// Median CPU wall time per frame (record + submit + wait).
    pub wall_ms: f64,
    /// Median per-frame time of the passes that draw geometry (the light pass and the
    /// G-buffer): what culling and the light cache act on, without the noise of the rest.
    pub geometry_ms: f64,
    /// Passes that ran in the last frame.
    pub passes: Vec<String>,
    pub culling: Vec<ViewCull>,
}

fn measure(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
    path: MotionPath,
    name: &str,
) -> Result<PlanRow> {
    let mut r = Renderer::new(ctx, scene, settings.clone())?;
    let out = (|| -> Result<PlanRow> {
        let mut moving = scene.clone();
        let (mut gpu, mut wall, mut geo) = (Vec::new(), Vec::new(), Vec::new());
        // Frame 0 is the warm-up.
        for i in 0..=frames {
            moving.camera = path.camera(&scene.camera, i, frames + 1);
            let t0 = Instant::now();
            r.update_uniforms(&moving)?;
            let t = r.render_frame(ctx, false)?;
            if i > 0 {
                wall.push(t0.elapsed().as_secs_f64() * 1e3);
                gpu.push(t.iter().map(|p| p.ms).sum());
                let geometry = ["rsm", "shadow_map", "gbuffer"];
                geo.push(
                    t.iter()
                        .filter(|p| geometry.contains(&p.name))
                        .map(|p| p.ms)
                        .sum(),
                );
            }
        }
        Ok(PlanRow {
            name: name.to_string(),
            gpu_ms: median(&gpu),
            wall_ms: median(&wall),
            geometry_ms: median(&geo),
            passes: r
                .last_plan()
                .iter()
                .filter(|p| p.status == crate::frame::PassStatus::Run)
                .map(|p| p.decl.name.to_string())
                .collect(),
            culling: r.last_culling().to_vec(),
        })
    })();
    drop(r);
    out
}

fn culling_text(c: &[ViewCull]) -> String {
    c.iter()
        .map(|v| {
            format!(
                "{}: {} drawn / {} culled",
                v.view, v.drawn_triangles, v.culled_triangles
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Run the comparisons at `width × height` with `frames` timed frames each. `culling_scene`
/// is a scene with off-screen geometry (Sponza when the assets are present).
pub fn run(
    ctx: &Context,
    width: u32,
    height: u32,
    frames: u32,
    culling_scene: Option<(String, Scene)>,
    out: &Path,
) -> Result<String> {
    let base = Settings {
        width,
        height,
        cache_light: false,
        ..Settings::default()
    };
    let scene = Scene::default_scene();
    let orbit = MotionPath::orbit(30.0);
    let stat = MotionPath::default();
    let (cname, cscene) = culling_scene.unwrap_or_else(|| {
        (
            "default + 20 tessellated panels behind the camera".into(),
            crate::scene::default::with_offscreen_panels(20),
        )
    });
    let mut sky = Scene::default_scene();
    sky.camera.eye = glam::Vec3::new(0.0, 1.0, 9.0);
    let with = |f: &dyn Fn(&mut Settings)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    // (comparison, (row name, scene, settings, camera path) for the measured row and its
    // baseline).
    type Spec<'a> = (&'a str, &'a Scene, Settings, MotionPath);
    let full = ("full plan", &scene, base.clone(), stat);
    let pairs: Vec<(String, Spec, Spec)> = vec![
        (
            "camera-only motion (default scene): cached RSM / re-rendered".into(),
            (
                "orbit, RSM cached",
                &scene,
                with(&|s| s.cache_light = true),
                orbit,
            ),
            ("orbit, RSM every frame", &scene, base.clone(), orbit),
        ),
        (
            format!("camera-only motion ({cname}): cached RSM / re-rendered"),
            (
                "orbit, RSM cached",
                &cscene,
                with(&|s| s.cache_light = true),
                orbit,
            ),
            ("orbit, RSM every frame", &cscene, base.clone(), orbit),
        ),
        (
            "AO-off plan / full plan".into(),
            ("AO off", &scene, with(&|s| s.ssao.enabled = false), stat),
            full.clone(),
        ),
        (
            "indirect-off plan / full plan".into(),
            (
                "indirect off",
                &scene,
                with(&|s| s.indirect.enabled = false),
                stat,
            ),
            full.clone(),
        ),
        (
            "`--view normal`: pruned / unpruned".into(),
            (
                "view normal, pruned",
                &scene,
                with(&|s| s.view = crate::renderer::View::Normal),
                stat,
            ),
            (
                "view normal, unpruned",
                &scene,
                with(&|s| {
                    s.view = crate::renderer::View::Normal;
                    s.prune = false
                }),
                stat,
            ),
        ),
        (
            format!("culled / unculled ({cname})"),
            ("culled", &cscene, base.clone(), stat),
            ("unculled", &cscene, with(&|s| s.cull = false), stat),
        ),
        (
            "background skip / no skip (sky scene)".into(),
            ("background skipped", &sky, base.clone(), stat),
            (
                "background computed",
                &sky,
                with(&|s| s.skip_background = false),
                stat,
            ),
        ),
    ];
    // Rows alternate (measured, baseline) over ROUNDS rounds and each keeps the median of
    // its rounds, so slow drift of a noisy machine (and the process's first-use costs)
    // falls on both rows of a pair alike.
    const ROUNDS: usize = 5;
    let mut rows: Vec<(String, PlanRow, PlanRow)> = Vec::new();
    for (what, a, b) in &pairs {
        crate::errln!("bench --plan: {what}");
        let mut ra: Vec<PlanRow> = Vec::new();
        let mut rb: Vec<PlanRow> = Vec::new();
        for _ in 0..ROUNDS {
            for (spec, acc) in [(a, &mut ra), (b, &mut rb)] {
                acc.push(measure(ctx, spec.1, &spec.2, frames, spec.3, spec.0)?);
            }
        }
        let pick = |v: Vec<PlanRow>| {
            let gpu: Vec<f64> = v.iter().map(|r| r.gpu_ms).collect();
            let wall: Vec<f64> = v.iter().map(|r| r.wall_ms).collect();
            let geo: Vec<f64> = v.iter().map(|r| r.geometry_ms).collect();
            let mut r = v.into_iter().next_back().expect("ROUNDS > 0");
            r.gpu_ms = median(&gpu);
            r.wall_ms = median(&wall);
            r.geometry_ms = median(&geo);
            r
        };
        rows.push((what.clone(), pick(ra), pick(rb)));
    }
    let pairs = rows;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Frame plan: what skipping saves\n\n`bounce bench --plan --out docs` ({}, {width}×{height}, \
         {frames} timed frames per row after one warm-up, each row the median of 5 rounds that alternate with its baseline's, one run. \
         GPU = median of the per-frame sum of pass times; wall = median CPU time per frame; geometry passes = the light pass (`rsm` / `shadow_map`) plus `gbuffer`, the passes culling and the light cache act on (the full frame carries ±20 % noise from the fallback pass on this machine). \
         Every row pair renders the same image (tests/suite/frame_plan.rs checks each bit-exactly), \
         except AO-off / indirect-off, which drop a term. The baseline of the AO-off, indirect-off and view rows re-renders the RSM every frame too (`--no-light-cache`), so they measure pruning alone.\n",
        super::provenance(ctx)
    );
    md += "| comparison | GPU ms | GPU ms (baseline) | GPU ratio | wall ms | wall ms (baseline) | wall ratio | geometry passes ms | (baseline) | geometry ratio |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (what, a, b) in &pairs {
        let _ = writeln!(
            md,
            "| {what} | {:.2} | {:.2} | {:.3} | {:.2} | {:.2} | {:.3} | {:.2} | {:.2} | {:.3} |",
            a.gpu_ms,
            b.gpu_ms,
            a.gpu_ms / b.gpu_ms,
            a.wall_ms,
            b.wall_ms,
            a.wall_ms / b.wall_ms,
            a.geometry_ms,
            b.geometry_ms,
            a.geometry_ms / b.geometry_ms.max(1e-9)
        );
    }
    md += "\nPasses that ran and culling counts (last frame of each row):\n\n";
    for (_, a, b) in &pairs {
        for r in [a, b] {
            let _ = writeln!(
                md,
                "- **{}**: {}; {}",
                r.name,
                r.passes.join(", "),
                culling_text(&r.culling)
            );
        }
    }
    std::fs::create_dir_all(out)?;
    let path = out.join("plan.md");
    std::fs::write(&path, &md)?;
    crate::errln!("wrote {}", path.display());
    Ok(md)
}
