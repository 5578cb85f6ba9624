//! The frame plan skips what a scene does not need without changing the image: every
//! pruning rule against the unpruned frame (`Settings::prune = false`), the light cache
//! against full re-renders, culling against unculled frames, the empty-light skip and the
//! background skip — each bit-exact, with zero validation messages, and with no
//! timestamps (and, for settings, no allocations) for what was skipped.

use crate::common::*;
use bounce::app::{render, RenderResult};
use bounce::renderer::frame_plan::PassStatus;
use bounce::renderer::{FrameImages, Renderer, Settings, View};
use bounce::scene::{default::*, Scene, Submesh};
use glam::Vec3;

fn settings() -> Settings {
    sized(128, 128, 128)
}

/// Names of the passes that have timestamps in any frame of the run.
fn timed(r: &bounce::app::RenderResult) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = Vec::new();
    for f in &r.frames {
        for t in f {
            if !v.contains(&t.name) {
                v.push(t.name);
            }
        }
    }
    v
}

fn status<'a>(r: &'a Renderer, name: &str) -> &'a PassStatus {
    &r.last_plan()
        .iter()
        .find(|p| p.decl.name == name)
        .unwrap_or_else(|| panic!("{name} not in the plan"))
        .status
}

/// One frame of a renderer's images (the renderer stays for the caller).
fn frame(ctx: &bounce::gpu::Context, r: &mut Renderer) -> FrameImages {
    r.render_frame(ctx, true).expect("frame");
    r.read_images().expect("images")
}

fn fresh(ctx: &bounce::gpu::Context, scene: &Scene, s: &Settings) -> FrameImages {
    render(ctx, scene, s, 1).expect("render").images
}

/// Names of the allocations a live renderer for `s` holds.
fn allocations(ctx: &bounce::gpu::Context, scene: &Scene, s: &Settings) -> Vec<String> {
    let r = Renderer::new(ctx, scene, s.clone()).unwrap();
    let names = ctx.allocation_names();
    drop(r);
    names
}

/// `frames` frames with `s` and with the same settings unpruned; asserts the images equal.
fn pruned_and_unpruned(
    ctx: &bounce::gpu::Context,
    scene: &Scene,
    s: &Settings,
    frames: u32,
    what: &str,
) -> (RenderResult, RenderResult) {
    let pruned = render(ctx, scene, s, frames).unwrap();
    let unpruned = Settings {
        prune: false,
        ..s.clone()
    };
    let full = render(ctx, scene, &unpruned, frames).unwrap();
    assert_same(&pruned.images, &full.images, what);
    // The unpruned run really ran more: no pass skipped, and every pass the pruned run
    // timed plus at least one more (else pruned would be compared with pruned); the
    // depth-only light pass `shadow_map` is the unpruned `rsm`.
    for p in &full.stats.passes {
        assert_ne!(
            p.status, "skipped",
            "{what}: unpruned run skipped {}",
            p.name
        );
    }
    let (tp, tf) = (timed(&pruned), timed(&full));
    assert!(
        tp.iter()
            .all(|&n| tf.contains(&if n == "shadow_map" { "rsm" } else { n }))
            && tf.len() > tp.len(),
        "{what}: pruned timed {tp:?}, unpruned {tf:?}"
    );
    (pruned, full)
}

#[test]
fn ao_off_skips_ssao_allocates_no_ao_targets_and_changes_nothing() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut s = settings();
    s.ssao.enabled = false;
    let (pruned, full) = pruned_and_unpruned(&ctx, &scene, &s, 2, "AO off, pruned vs unpruned");
    let t = timed(&pruned);
    assert!(!t.contains(&"ssao") && !t.contains(&"ssao_blur"), "{t:?}");
    assert!(timed(&full).contains(&"ssao"));
    let row = pruned
        .stats
        .passes
        .iter()
        .find(|p| p.name == "ssao")
        .unwrap();
    assert_eq!(
        (row.status.as_str(), row.reason.as_deref(), row.frames_run),
        ("skipped", Some("SSAO is off"), 0)
    );
    let names = allocations(&ctx, &scene, &s);
    assert!(
        !names.iter().any(|n| n == "ao" || n == "ao raw"),
        "AO targets allocated: {names:?}"
    );
    let unpruned = allocations(&ctx, &scene, &Settings { prune: false, ..s });
    assert!(unpruned.iter().any(|n| n == "ao raw"), "{unpruned:?}");
}

#[test]
fn indirect_off_renders_a_depth_only_light_pass_and_no_indirect_targets() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut s = settings();
    s.indirect.enabled = false;
    let (pruned, _) = pruned_and_unpruned(&ctx, &scene, &s, 1, "indirect off, pruned vs unpruned");
    let t = timed(&pruned);
    assert!(t.contains(&"shadow_map") && !t.contains(&"rsm"), "{t:?}");
    assert!(!t.iter().any(|n| n.starts_with("indirect")), "{t:?}");
    let names = allocations(&ctx, &scene, &s);
    for gone in [
        "rsm position",
        "rsm normal",
        "rsm flux",
        "indirect",
        "indirect lowres",
        "fallback list",
    ] {
        assert!(
            !names.iter().any(|n| n == gone),
            "{gone} allocated: {names:?}"
        );
    }
    assert!(names.iter().any(|n| n == "shadow depth"));
}

#[test]
fn a_view_records_only_the_passes_its_buffer_needs() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let cases: [(View, &[&str]); 6] = [
        (View::Normal, &["gbuffer", "composite"]),
        (View::Ao, &["gbuffer", "ssao", "ssao_blur", "composite"]),
        (View::RsmFlux, &["rsm", "composite"]),
        (
            View::Direct,
            &["rsm", "gbuffer", "direct_light", "composite"],
        ),
        (
            View::IndirectLowres,
            // The denoise writes the low-res samples the view shows (default on).
            &[
                "rsm",
                "gbuffer",
                "indirect_gather",
                "indirect_denoise",
                "composite",
            ],
        ),
        (
            View::Indirect,
            &[
                "rsm",
                "gbuffer",
                "indirect_gather",
                "indirect_denoise",
                "indirect_interpolate",
                "indirect_fallback",
                "composite",
            ],
        ),
    ];
    for (view, expected) in cases {
        let s = Settings { view, ..settings() };
        let (pruned, _) = pruned_and_unpruned(&ctx, &scene, &s, 1, &format!("{view:?}"));
        assert_eq!(timed(&pruned), expected, "{view:?}");
        for p in &pruned.stats.passes {
            if !expected.contains(&p.name.as_str()) {
                assert_eq!(
                    (p.status.as_str(), p.reason.as_deref()),
                    ("skipped", Some("the view does not show its outputs")),
                    "{view:?}"
                );
            }
        }
    }
}

#[test]
fn camera_motion_reuses_the_rsm_and_matches_a_full_render() {
    let ctx = gpu();
    let mut scene = Scene::default_scene();
    let s = settings();
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    frame(&ctx, &mut r);
    assert_eq!(status(&r, "rsm"), &PassStatus::Run);
    scene.camera.eye = Vec3::new(0.6, 1.3, 3.5);
    scene.camera.target = Vec3::new(0.1, 0.9, 0.0);
    r.update_uniforms(&scene).unwrap();
    let moved = frame(&ctx, &mut r);
    let t = r.timings(&ctx).unwrap();
    assert!(matches!(status(&r, "rsm"), PassStatus::Cached(_)));
    assert!(!t.iter().any(|p| p.name == "rsm"), "{t:?}");
    drop(r);
    let reference = fresh(
        &ctx,
        &scene,
        &Settings {
            cache_light: false,
            ..s
        },
    );
    assert_same(&moved, &reference, "cached RSM vs full re-render");
}

/// Translate the vertices of submesh `name` by `d` (and its bounds).
fn translate(scene: &mut Scene, name: &str, d: Vec3) {
    let m = scene.submeshes.iter_mut().find(|m| m.name == name).unwrap();
    let range = m.first_index as usize..(m.first_index + m.index_count) as usize;
    m.bounds_min += d;
    m.bounds_max += d;
    let mut moved = std::collections::HashSet::new();
    for &i in &scene.indices[range] {
        if moved.insert(i) {
            let v = &mut scene.vertices[i as usize];
            v.pos = (Vec3::from(v.pos) + d).into();
        }
    }
}

#[test]
fn moving_the_light_changing_geometry_or_the_rsm_size_invalidate_the_cache() {
    let ctx = gpu();
    let mut scene = Scene::default_scene();
    let s = settings();
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    frame(&ctx, &mut r);
    frame(&ctx, &mut r);
    assert!(matches!(status(&r, "rsm"), PassStatus::Cached(_)));
    // The light moves.
    scene.lights[0].position += Vec3::new(0.2, -0.1, 0.0);
    r.update_uniforms(&scene).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(status(&r, "rsm"), &PassStatus::Run, "after a light move");
    assert_same(&img, &fresh(&ctx, &scene, &s), "moved light");
    // The light's intensity changes (the flux changes, the depth does not).
    scene.lights[0].intensity *= 2.0;
    r.update_uniforms(&scene).unwrap();
    frame(&ctx, &mut r);
    assert_eq!(
        status(&r, "rsm"),
        &PassStatus::Run,
        "after an intensity change"
    );
    // An object moves.
    translate(&mut scene, "short_box", Vec3::new(-0.15, 0.0, 0.1));
    r.update_geometry(&ctx, &scene).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(
        status(&r, "rsm"),
        &PassStatus::Run,
        "after a geometry change"
    );
    assert_same(&img, &fresh(&ctx, &scene, &s), "moved box");
    frame(&ctx, &mut r);
    assert!(matches!(status(&r, "rsm"), PassStatus::Cached(_)));
    drop(r);
    // The RSM size is fixed per renderer: a new size is a new renderer, whose first
    // frame renders the RSM.
    let mut r = Renderer::new(
        &ctx,
        &scene,
        Settings {
            shadow_map_size: 64,
            ..s
        },
    )
    .unwrap();
    frame(&ctx, &mut r);
    assert_eq!(status(&r, "rsm"), &PassStatus::Run);
}

/// The default scene plus a copy of the short box 3 m behind the camera.
fn scene_with_box_behind_the_camera() -> Scene {
    let mut scene = Scene::default_scene();
    let src = scene
        .submeshes
        .iter()
        .find(|m| m.name == "short_box")
        .unwrap()
        .clone();
    let d = Vec3::new(0.0, 0.0, CAMERA_EYE.z + 3.0 - SHORT_BOX_CENTER.z);
    let first_index = scene.indices.len() as u32;
    for k in 0..src.index_count {
        let mut v = scene.vertices[scene.indices[(src.first_index + k) as usize] as usize];
        v.pos = (Vec3::from(v.pos) + d).into();
        scene.indices.push(scene.vertices.len() as u32);
        scene.vertices.push(v);
    }
    scene.submeshes.push(Submesh {
        name: "box_behind".into(),
        first_index,
        index_count: src.index_count,
        material: src.material,
        bounds_min: src.bounds_min + d,
        bounds_max: src.bounds_max + d,
    });
    scene
}

#[test]
fn culling_a_model_behind_the_camera_draws_fewer_triangles_and_changes_nothing() {
    let ctx = gpu();
    let scene = scene_with_box_behind_the_camera();
    let s = settings();
    let culled = render(&ctx, &scene, &s, 1).unwrap();
    let all = render(&ctx, &scene, &Settings { cull: false, ..s }, 1).unwrap();
    let cam = |r: &bounce::app::RenderResult| {
        r.stats
            .culling
            .iter()
            .find(|c| c.view == "camera")
            .cloned()
            .unwrap()
    };
    let (c, a) = (cam(&culled), cam(&all));
    eprintln!(
        "culled: {:?}\nunculled: {:?}",
        culled.stats.culling, all.stats.culling
    );
    let total = (DEFAULT_SCENE_TRIANGLES + BOX_TRIANGLES) as u64;
    assert_eq!((a.drawn_triangles, a.culled_triangles), (total, 0));
    assert!(c.culled_triangles >= BOX_TRIANGLES as u64, "{c:?}");
    assert_eq!(c.drawn_triangles + c.culled_triangles, total);
    // The box is outside the spot light's frustum as well.
    let light = culled
        .stats
        .culling
        .iter()
        .find(|c| c.view == "light")
        .unwrap();
    assert!(light.culled_triangles >= BOX_TRIANGLES as u64, "{light:?}");
    assert_same(&culled.images, &all.images, "culled vs unculled");
}

#[test]
fn a_light_with_zero_irradiance_skips_its_pass() {
    // A sun of irradiance 0 sends no light: its shadow map and RSM are not rendered (the
    // plan says why) and the image is black. Turned up, the pass runs.
    let ctx = gpu();
    let mut scene =
        bounce::scene::load_scene_file(&scenes_dir().join("room-sun.toml"), &assets_dir())
            .expect("room-sun");
    scene.lights[0].intensity = 0.0;
    let mut r = Renderer::new(&ctx, &scene, settings()).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(
        status(&r, "rsm"),
        &PassStatus::Skipped(
            "the scene has no light, or its light has zero intensity or irradiance"
        )
    );
    assert!(
        img.hdr.chunks_exact(4).all(|p| p[..3] == [0.0; 3]),
        "a zero light leaves the image black"
    );
    scene.lights[0].intensity = 2.5;
    r.update_uniforms(&scene).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(status(&r, "rsm"), &PassStatus::Run);
    assert_not_blank(&img, "the sun turned up");
}

#[test]
fn a_light_whose_frustum_holds_no_geometry_skips_its_pass() {
    let ctx = gpu();
    let scene = default_scene_with_the_light_aimed_away();
    let s = settings();
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(
        status(&r, "rsm"),
        &PassStatus::Skipped("the light's frusta contain no geometry")
    );
    assert!(!r.timings(&ctx).unwrap().iter().any(|p| p.name == "rsm"));
    // The same frame drawing everything into the (empty) light frustum: asserted to have
    // run the pass (else skipped would be compared with skipped).
    let full = render(
        &ctx,
        &scene,
        &Settings {
            cull: false,
            ..s.clone()
        },
        1,
    )
    .unwrap();
    assert!(timed(&full).contains(&"rsm"), "{:?}", timed(&full));
    let all = full.images;
    assert_same(&img, &all, "skipped vs rendered empty light pass");
    // Aimed back into the room, the pass runs again and the image is the full render's.
    let mut back = scene.clone();
    back.lights = Scene::default_scene().lights;
    r.update_uniforms(&back).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(status(&r, "rsm"), &PassStatus::Run);
    assert_same(&img, &fresh(&ctx, &back, &s), "light back in the room");
    // And away again: the stale RSM is cleared, not reused.
    r.update_uniforms(&scene).unwrap();
    let img = frame(&ctx, &mut r);
    assert_eq!(
        status(&r, "rsm"),
        &PassStatus::Skipped("the light's frusta contain no geometry")
    );
    assert_same(&img, &all, "light away again");
}

#[test]
fn skipping_background_pixels_changes_nothing() {
    let ctx = gpu();
    let mut scene = Scene::default_scene();
    // Far back: most of the image is sky.
    scene.camera.eye = Vec3::new(0.0, 1.0, 9.0);
    let s = settings();
    let skip = render(&ctx, &scene, &s, 1).unwrap();
    let work_settings = Settings {
        skip_background: false,
        ..s.clone()
    };
    let work = render(&ctx, &scene, &work_settings, 1).unwrap();
    assert_same(&skip.images, &work.images, "background skip on vs off");
    assert_eq!(skip.stats.fallback_pixels, work.stats.fallback_pixels);
    // The interpolation counts the background pixels it worked on: none with the skip,
    // every one without (else skip would be compared with skip).
    let worked = |s: &Settings| {
        let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
        frame(&ctx, &mut r);
        let n = r.fallback_stats().unwrap().background_worked;
        drop(r);
        n
    };
    let (on, off) = (worked(&s), worked(&work_settings));
    let sky = skip
        .images
        .hdr
        .chunks_exact(4)
        .filter(|p| p[..3] == [0.0; 3])
        .count();
    assert!(sky > 128 * 128 / 2, "only {sky} background pixels");
    assert_eq!(
        (on, off as usize),
        (0, sky),
        "background pixels interpolated"
    );
}
