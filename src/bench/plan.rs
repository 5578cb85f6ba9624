//! `bounce bench --plan`: what the frame plan saves, measured in one run — camera-only
//! motion with the cached RSM against re-rendering it every frame; the AO-off and
//! indirect-off plans against the full plan; culled against unculled on a scene with
//! off-screen geometry; background skip on and off on a scene with sky. Writes `plan.md`
//! (and prints it).

use crate::app::CameraPath;
use crate::culling::ViewCull;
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
    /// Passes that ran in the last frame.
    pub passes: Vec<String>,
    pub culling: Vec<ViewCull>,
}

fn measure(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    frames: u32,
    path: CameraPath,
    name: &str,
) -> Result<PlanRow> {
    let mut r = Renderer::new(ctx, scene, settings.clone())?;
    let out = (|| -> Result<PlanRow> {
        let mut moving = scene.clone();
        let (mut gpu, mut wall) = (Vec::new(), Vec::new());
        // Frame 0 is the warm-up.
        for i in 0..=frames {
            moving.camera = path.camera(&scene.camera, i, frames + 1);
            let t0 = Instant::now();
            r.update_uniforms(&moving)?;
            let t = r.render_frame(ctx, false)?;
            if i > 0 {
                wall.push(t0.elapsed().as_secs_f64() * 1e3);
                gpu.push(t.iter().map(|p| p.ms).sum());
            }
        }
        Ok(PlanRow {
            name: name.to_string(),
            gpu_ms: median(&gpu),
            wall_ms: median(&wall),
            passes: r
                .last_plan()
                .iter()
                .filter(|p| p.status == crate::frame_plan::PassStatus::Run)
                .map(|p| p.decl.name.to_string())
                .collect(),
            culling: r.last_culling().to_vec(),
        })
    })();
    r.destroy(ctx);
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
    let orbit = CameraPath { orbit_deg: 30.0 };
    let stat = CameraPath::default();
    let mut pairs: Vec<(String, PlanRow, PlanRow)> = Vec::new();
    let say = |what: &str| eprintln!("bench --plan: {what}");

    say("camera orbit, cached vs re-rendered RSM");
    let cached = measure(
        ctx,
        &scene,
        &Settings {
            cache_light: true,
            ..base.clone()
        },
        frames,
        orbit,
        "orbit, RSM cached",
    )?;
    let full = measure(ctx, &scene, &base, frames, orbit, "orbit, RSM every frame")?;
    pairs.push((
        "camera-only motion: cached RSM / re-rendered".into(),
        cached,
        full,
    ));

    say("AO-off and indirect-off plans vs the full plan");
    let full = measure(ctx, &scene, &base, frames, stat, "full plan")?;
    let mut s = base.clone();
    s.ssao.enabled = false;
    let ao_off = measure(ctx, &scene, &s, frames, stat, "AO off")?;
    let mut s = base.clone();
    s.indirect.enabled = false;
    let ind_off = measure(ctx, &scene, &s, frames, stat, "indirect off")?;
    pairs.push(("AO-off plan / full plan".into(), ao_off, full.clone()));
    pairs.push(("indirect-off plan / full plan".into(), ind_off, full));

    say("a one-buffer view, pruned vs unpruned");
    let normal = Settings {
        view: crate::renderer::View::Normal,
        ..base.clone()
    };
    let pruned = measure(ctx, &scene, &normal, frames, stat, "view normal, pruned")?;
    let unpruned = measure(
        ctx,
        &scene,
        &Settings {
            prune: false,
            ..normal
        },
        frames,
        stat,
        "view normal, unpruned",
    )?;
    pairs.push((
        "`--view normal`: pruned / unpruned".into(),
        pruned,
        unpruned,
    ));

    let (cname, cscene) = culling_scene.unwrap_or_else(|| {
        (
            "default + 20 tessellated panels behind the camera".into(),
            crate::scene::default::with_offscreen_panels(20),
        )
    });
    say(&format!("culled vs unculled ({cname})"));
    let culled = measure(ctx, &cscene, &base, frames, stat, "culled")?;
    let unculled = measure(
        ctx,
        &cscene,
        &Settings {
            cull: false,
            ..base.clone()
        },
        frames,
        stat,
        "unculled",
    )?;
    pairs.push((format!("culled / unculled ({cname})"), culled, unculled));

    say("background skip on vs off (camera pulled back: mostly sky)");
    let mut sky = Scene::default_scene();
    sky.camera.eye = glam::Vec3::new(0.0, 1.0, 9.0);
    let skip = measure(ctx, &sky, &base, frames, stat, "background skipped")?;
    let work = measure(
        ctx,
        &sky,
        &Settings {
            skip_background: false,
            ..base.clone()
        },
        frames,
        stat,
        "background computed",
    )?;
    pairs.push(("background skip / no skip (sky scene)".into(), skip, work));

    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Frame plan: what skipping saves\n\n`bounce bench --plan --out docs` on {} ({}), {width}×{height}, \
         {frames} timed frames per row after one warm-up, one run (load average {:.1}). \
         GPU = median of the per-frame sum of pass times; wall = median CPU time per frame. \
         Every row pair renders the same image (tests/frame_plan.rs checks each bit-exactly), \
         except AO-off / indirect-off, which drop a term. The baseline of the AO-off, indirect-off and view rows re-renders the RSM every frame too (`--no-light-cache`), so they measure pruning alone.\n",
        ctx.info.name,
        ctx.info.device_type,
        super::load_average()
    );
    md += "| comparison | GPU ms | GPU ms (baseline) | GPU ratio | wall ms | wall ms (baseline) | wall ratio |\n|---|---:|---:|---:|---:|---:|---:|\n";
    for (what, a, b) in &pairs {
        let _ = writeln!(
            md,
            "| {what} | {:.2} | {:.2} | {:.3} | {:.2} | {:.2} | {:.3} |",
            a.gpu_ms,
            b.gpu_ms,
            a.gpu_ms / b.gpu_ms,
            a.wall_ms,
            b.wall_ms,
            a.wall_ms / b.wall_ms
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
    eprintln!("wrote {}", path.display());
    Ok(md)
}
