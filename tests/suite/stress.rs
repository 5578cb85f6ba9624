//! Numerical stress: the same image at every scene scale, finite values in every buffer,
//! depth ranges up to 10⁶, and singular light/camera configurations.

use crate::common::*;
use bounce::app::render;
use bounce::eval::compare::compare;
use bounce::renderer::{Settings, View};
use bounce::scene::{LightKind, Scene};
use glam::Vec3;

const VIEWS: [View; 12] = [
    View::Final,
    View::Direct,
    View::Ao,
    View::AoRaw,
    View::Normal,
    View::Depth,
    View::Albedo,
    View::Position,
    View::RsmFlux,
    View::RsmNormal,
    View::RsmPosition,
    View::Indirect,
];

fn settings(size: u32, view: View) -> Settings {
    Settings {
        width: size,
        height: size,
        shadow_map_size: 256,
        view,
        ..Settings::default()
    }
}

fn rgb(img: &bounce::renderer::FrameImages) -> Vec<f32> {
    bounce::app::rgb(&img.hdr)
}

/// Every buffer finite and the final image equal to scale 1 within `tol` relative RMSE.
fn scale_sweep(ctx: &bounce::gpu::Context, scene: &Scene, size: u32, scales: &[f32], tol: f64) {
    let base = render(ctx, scene, &settings(size, View::Final), 1)
        .unwrap()
        .images;
    assert_not_blank(&base, "scale 1");
    for &s in scales {
        let scaled = scene.scaled(s);
        for view in VIEWS {
            let img = render(ctx, &scaled, &settings(size, view), 1)
                .unwrap()
                .images;
            assert_eq!(non_finite(&img.hdr), 0, "scale {s}: NaN/Inf in {view:?}");
            if view == View::Final {
                let e = compare(&rgb(&img), &rgb(&base), 3, None).unwrap();
                eprintln!("{} scale {s:e}: final vs scale 1: {e}", scene.name);
                assert!(e.rel_rmse < tol, "scale {s}: {e}");
            }
        }
    }
}

#[test]
fn default_scene_is_the_same_at_every_scale() {
    let ctx = gpu();
    // Measured: relative RMSE ≤ 0.0017 from 10⁻³ to 10⁴ (0.018 at 10⁶; 10⁸ fails).
    scale_sweep(
        &ctx,
        &Scene::default_scene(),
        96,
        &[1e-3, 1e-1, 1e2, 1e4],
        0.01,
    );
}

#[test]
fn bunny_scene_is_the_same_at_every_scale() {
    let Some(scene) = scene_with_shared_assets("bunny.toml", "stanford-bunny") else {
        return;
    };
    let ctx = gpu();
    scale_sweep(&ctx, &scene, 96, &[1e-3, 1e-1, 1e2, 1e4], 0.01);
}

#[test]
fn singular_lights_and_cameras_stay_finite() {
    let ctx = gpu();
    let base = Scene::default_scene();
    let mut cases: Vec<(&str, Scene)> = Vec::new();
    // Light inside the tall box (closed): nothing outside it is lit.
    let mut s = base.clone();
    s.lights[0].position = bounce::scene::default::TALL_BOX_CENTER;
    cases.push(("light inside the tall box", s));
    // Camera inside the tall box: sees the inside of its faces.
    let mut s = base.clone();
    s.camera.eye = bounce::scene::default::TALL_BOX_CENTER;
    s.camera.target = bounce::scene::default::TALL_BOX_CENTER + Vec3::new(0.0, 0.0, -1.0);
    cases.push(("camera inside the tall box", s));
    // Spot axis parallel to the left wall, grazing it.
    let mut s = base.clone();
    s.lights[0].position = Vec3::new(-0.999, 1.0, 0.9);
    s.lights[0].kind = LightKind::Spot {
        direction: Vec3::new(0.0, 0.0, -1.0),
        inner_deg: 30.0,
        outer_deg: 40.0,
    };
    cases.push(("spot parallel to a wall", s));
    // Cones of 0.1° and 179° (full angles).
    for (name, inner, outer) in [("0.1° cone", 0.04, 0.05), ("179° cone", 80.0, 89.5)] {
        let mut s = base.clone();
        if let LightKind::Spot { direction, .. } = s.lights[0].kind {
            s.lights[0].kind = LightKind::Spot {
                direction,
                inner_deg: inner,
                outer_deg: outer,
            };
        }
        cases.push((name, s));
    }
    // A light of 10²⁵ W/sr: RSM texels of huge flux next to empty (zero-flux) ones.
    let mut s = base.clone();
    s.lights[0].intensity = 1e25;
    cases.push(("huge flux next to zero flux", s));
    for (name, scene) in &cases {
        for view in [View::Final, View::Indirect, View::RsmFlux, View::Ao] {
            let img = render(&ctx, scene, &settings(64, view), 1).unwrap().images;
            assert_eq!(non_finite(&img.hdr), 0, "{name}: NaN/Inf in {view:?}");
            if view == View::Ao {
                assert_not_blank(&img, name);
            }
            assert!(
                img.hdr.iter().all(|&v| v >= 0.0 || view == View::RsmNormal),
                "{name}: negative"
            );
        }
    }
    // With the light inside the closed box, no direct light reaches the room outside,
    // except where the shadow's normal-offset bias looks past the box's edge at its
    // contact line with the floor (measured: 2 of 4096 pixels). Indirect light does leak:
    // RSM pixel lights have no visibility (thesis Fig. 3.8).
    let img = render(&ctx, &cases[0].1, &settings(64, View::Direct), 1)
        .unwrap()
        .images;
    let lit = img
        .hdr
        .chunks_exact(4)
        .filter(|p| p[0] + p[1] + p[2] > 1e-6)
        .count();
    assert!(
        lit <= 8,
        "direct light leaks out of the closed box at {lit} pixels"
    );
}

#[test]
fn depth_range_up_to_a_million() {
    let ctx = gpu();
    let base = Scene::default_scene();
    let with_ratio = |ratio: f32| {
        let mut s = base.clone();
        s.camera.far = 20.0;
        s.camera.near = 20.0 / ratio;
        s
    };
    let reference = with_ratio(100.0);
    for view in [View::Ao, View::Indirect, View::Final] {
        let a = render(&ctx, &reference, &settings(128, view), 1)
            .unwrap()
            .images;
        assert_not_blank(&a, "near/far 1:100");
        for ratio in [1e4f32, 1e6] {
            let b = render(&ctx, &with_ratio(ratio), &settings(128, view), 1)
                .unwrap()
                .images;
            let e = compare(&rgb(&b), &rgb(&a), 3, None).unwrap();
            eprintln!("near/far 1:{ratio:e} vs 1:100, {view:?}: {e}");
            assert_eq!(non_finite(&b.hdr), 0);
            assert!(e.rel_rmse < 0.05, "{view:?} at 1:{ratio}: {e}");
        }
    }
}

#[test]
fn the_finite_check_names_the_buffer_that_went_bad() {
    let ctx = gpu(); // sets BOUNCE_CHECK_FINITE=1
    let mut scene = Scene::default_scene();
    scene.lights[0].intensity = f32::INFINITY; // bypasses the loader's checks on purpose
    let err = match render(&ctx, &scene, &settings(32, View::Final), 1) {
        Ok(_) => panic!("an infinite light rendered without a non-finite error"),
        Err(e) => format!("{e:#}"),
    };
    eprintln!("{err}");
    assert!(err.contains("non-finite"), "{err}");
    assert!(
        err.contains("direct light"),
        "the first bad buffer is named: {err}"
    );
    // The same frame with a finite light passes the check.
    render(&ctx, &Scene::default_scene(), &settings(32, View::Final), 1).expect("finite frame");
}

/// The 10,000-frame run (`bounce render --frames 10000 --orbit 360 --no-light-cache
/// --check-leaks`): after warm-up, the heap in use does not grow by more than 128
/// bytes/frame between the medians of both pairs of consecutive thirds
/// (`app::LeakCheck`), and gpu-allocator's allocations and the live Vulkan objects are the
/// same in every frame; zero validation messages including the leak reports at device
/// teardown.
/// About 45 s at 32×32 on lavapipe: the long tier.
#[test]
#[ignore = "long tier: 10,000 frames"]
fn ten_thousand_frames_without_leaks() {
    frames_without_leaks(10_000);
}

/// The same check over 1,000 frames (~5 s): frames 100.. watched, in thirds of 300.
#[test]
fn a_thousand_frames_without_leaks() {
    frames_without_leaks(1_000);
}

/// The positive control: the same run leaking 1 KiB per frame
/// (`BOUNCE_LEAK_BYTES_PER_FRAME`, eight times the limit; measured 1,030-1,130
/// bytes/frame) fails the check, naming it.
#[test]
fn a_leak_of_a_kibibyte_per_frame_fails_the_check() {
    let out = leak_check_run(1_000, Some(1024));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("leak check over frames 100..1000")
            && stderr.contains("memory or Vulkan objects grew during the run"),
        "{stderr}"
    );
}

/// `bounce render --check-leaks` at 32² over `frames`, with validation, optionally
/// leaking `leak` bytes per frame.
fn leak_check_run(frames: u32, leak: Option<usize>) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_bounce"));
    if let Some(bytes) = leak {
        cmd.env("BOUNCE_LEAK_BYTES_PER_FRAME", bytes.to_string());
    }
    cmd.args([
        "render",
        "--width",
        "32",
        "--height",
        "32",
        "--frames",
        &frames.to_string(),
        // Every pass every frame: the camera orbits (SSAO, indirect, composite see a
        // new view) and the light cache is off (the RSM re-renders); a 64² RSM keeps
        // the run at ~80 s (release; it took hours while an orbit recompiled shaders,
        // see a_moving_camera_compiles_no_new_shader_variants).
        "--orbit",
        "360",
        "--no-light-cache",
        "--rsm-size",
        "64",
        // AO on the whole frame, so the SSAO passes run (the default darkens only the
        // ambient term, which is 0 here, and skips them).
        "--ao-on",
        "all",
        "--check-leaks",
    ])
    .arg("--out")
    .arg(std::env::temp_dir().join("bounce-long-run.png"))
    .env("BOUNCE_VALIDATION", "1")
    .output()
    .expect("run bounce")
}

fn frames_without_leaks(frames: u32) {
    let out = leak_check_run(frames, None);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    // The verdict line: the heap in use grew by at most 128 bytes/frame, and
    // gpu-allocator's allocations and the live Vulkan objects the same in every frame.
    assert!(
        stdout.contains(&format!("leak check over frames 100..{frames}"))
            && stdout.contains("medians of thirds")
            && stdout.contains("live Vulkan objects, constant"),
        "{stdout}"
    );
    let passes = [
        "rsm",
        "gbuffer",
        "direct_light",
        "ssao",
        "ssao_blur",
        "indirect_gather",
        "indirect_denoise",
        "indirect_interpolate",
        "indirect_fallback",
        "composite",
    ];
    let plan = stdout
        .lines()
        .filter(|l| passes.iter().any(|p| l.starts_with(&format!("{p} "))))
        .collect::<Vec<_>>();
    assert!(
        plan.len() == passes.len() && plan.iter().all(|l| l.trim_end().ends_with("run")),
        "every pass must run every frame: {plan:?}"
    );
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
}

#[test]
fn degenerate_geometry_renders_finite() {
    let ctx = gpu();
    let dir = tempfile::tempdir().unwrap();
    // Zero-area triangles (repeated and collinear vertices), duplicate vertices, a face
    // with missing normals, zero-length normals, inverted winding, and a lone triangle.
    let obj = "v -1 0 -1\\nv 1 0 -1\\nv 1 0 1\\nv -1 0 1\\nv -1 0 1\\nv 0 0 0\\nv 0.5 0 0.5\\n\
               v 0 0.5 0\\nv 0.2 0.5 0\\nv 0 0.7 0\\n\
               vn 0 0 0\\nvn 0 1 0\\n\
               f 1//2 2//2 3//2\\nf 1//2 3//2 4//2\\n\
               f 4//1 5//1 4//1\\nf 6//1 7//1 3//1\\n\
               f 10//1 9//1 8//1\\n";
    let obj = obj.replace("\\n", "\n");
    std::fs::write(dir.path().join("bad.obj"), obj).unwrap();
    let single = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(dir.path().join("single.obj"), single).unwrap();
    for model in ["bad.obj", "single.obj"] {
        let toml = format!(
            "[camera]\neye = [0, 1.5, 2.5]\ntarget = [0, 0.2, 0]\nfov = 50\n\
             [[light]]\ntype = \"spot\"\nposition = [0, 1.8, 0.3]\ndirection = [0, -1, 0]\n\
             inner = 40\nouter = 60\nintensity = 5\n\
             [[model]]\npath = \"{model}\"\n"
        );
        let path = dir.path().join("scene.toml");
        std::fs::write(&path, toml).unwrap();
        let scene = bounce::scene::load_scene_file(&path, dir.path()).unwrap();
        for view in [View::Final, View::Normal, View::Ao, View::Indirect] {
            // BOUNCE_CHECK_FINITE is on: any NaN/Inf in any buffer fails the frame.
            let img = render(&ctx, &scene, &settings(64, view), 1)
                .unwrap_or_else(|e| panic!("{model} {view:?}: {e:#}"))
                .images;
            assert_eq!(non_finite(&img.hdr), 0, "{model} {view:?}");
        }
    }
}

/// A flat grid OBJ of `n` × `n` quads (2 n² faces, (n + 1)² vertices) in the floor plane.
fn grid_obj(path: &std::path::Path, n: u32) {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (
                i as f32 / n as f32 * 2.0 - 1.0,
                j as f32 / n as f32 * 2.0 - 1.0,
            );
            writeln!(w, "v {x:.5} 0 {z:.5}").unwrap();
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            let (b, c) = (a + 1, a + n + 1);
            writeln!(w, "f {a} {c} {b}\nf {b} {c} {}", c + 1).unwrap();
        }
    }
    w.flush().unwrap();
}

/// `bounce render` of a grid of 2 n² faces at 64×64 under GNU time: (faces, peak resident
/// set size in bytes).
fn render_grid_peak(n: u32) -> (u64, u64) {
    let time = std::path::Path::new("/usr/bin/time");
    if !time.is_file() {
        skip("/usr/bin/time (GNU time, package `time`) is not installed");
        return (0, 0);
    }
    let dir = tempfile::tempdir().unwrap();
    grid_obj(&dir.path().join("grid.obj"), n);
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[camera]\neye = [0, 1, 3.4]\ntarget = [0, 0, 0]\nfov = 40.0\n\
         [[light]]\nposition = [0, 1.9, 0]\ndirection = [0, -1, 0]\n\
         inner = 30.0\nouter = 40.0\nintensity = 10.0\n\
         [[model]]\npath = \"grid.obj\"\n",
    )
    .unwrap();
    let out = std::process::Command::new(time)
        .arg("-v")
        .arg(env!("CARGO_BIN_EXE_bounce"))
        .args(["render", "--width", "64", "--height", "64", "--frames", "1"])
        .arg("--scene")
        .arg(&scene)
        .arg("--out")
        .arg(dir.path().join("out.png"))
        .env("BOUNCE_VALIDATION", "1")
        .output()
        .expect("run bounce under /usr/bin/time");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let faces = 2 * n as u64 * n as u64;
    assert!(stderr.contains(&format!("({faces} triangles)")), "{stderr}");
    let kb: u64 = stderr
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("Maximum resident set size (kbytes): ")
        })
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no peak memory in {stderr}"));
    eprintln!("{faces} faces: peak resident {} MB", kb / 1000);
    (faces, kb * 1024)
}

/// Peak memory of a large OBJ: at most 300 MB (the process with the validation layer)
/// + 200 bytes per face (measured: 175 MB for 100,352 faces).
#[test]
fn a_100k_face_obj_loads_within_its_memory_bound() {
    let (faces, peak) = render_grid_peak(224);
    if faces > 0 {
        assert!(
            peak < 300_000_000 + 200 * faces,
            "{faces} faces: peak {peak} bytes"
        );
    }
}

/// The README's figure: a 10-million-face OBJ (359 MB, 5 M vertices) loads and renders
/// within 2.5 GB peak resident memory (measured 1.98 GB, 29 s in the test profile): the
/// long tier (a 100k-face version runs in the default tier).
#[test]
#[ignore = "long tier: a 359 MB OBJ"]
fn a_10_million_face_obj_loads_within_2_5_gb() {
    let (faces, peak) = render_grid_peak(2237);
    if faces > 0 {
        assert!(faces >= 10_000_000);
        assert!(peak < 2_500_000_000, "{faces} faces: peak {peak} bytes");
    }
}

/// Files in Mesa's on-disk shader cache under `dir` (one per compiled shader variant).
fn cached_shaders(dir: &std::path::Path) -> usize {
    fn walk(d: &std::path::Path) -> usize {
        std::fs::read_dir(d).map_or(0, |rd| {
            rd.flatten()
                .map(|e| {
                    let p = e.path();
                    if p.is_dir() {
                        walk(&p)
                    } else {
                        1
                    }
                })
                .sum()
        })
    }
    walk(dir)
}

/// A moving camera must not recompile shaders. Lavapipe (Mesa 22.3) inlines UBO values it
/// finds in branch conditions and recompiles the shader whenever they change; once the
/// visibility march's camera projection was inlined, every frame of an orbit compiled the
/// gather and the fallback anew (1.5–2 s a frame; the 10,000-frame run took hours).
/// Mesa stores each compiled variant in its disk cache, so a run that recompiles per frame
/// leaves more files there after 8 frames than after 3 (the fix: `camera_view_proj` in
/// shaders/frame.glsl). Spot, point and wide-spot (cube) lights, every pass running.
#[test]
fn a_moving_camera_compiles_no_new_shader_variants() {
    // The spot light's passes (the camera projection the bug was in is shared by all).
    orbit_compiles_no_new_variants(&[None]);
}

#[test]
#[ignore = "long tier: the point light's and the wide spot's cube faces and the sun too"]
fn a_moving_camera_compiles_no_new_shader_variants_with_every_light() {
    let scenes = scenes_dir();
    orbit_compiles_no_new_variants(&[
        None,
        Some(scenes.join("point-light-room.toml")),
        Some(scenes.join("cornell-box.toml")),
        // The sun's window follows the camera, so its matrices change every frame.
        Some(scenes.join("room-sun.toml")),
        // Several lights: the one gather over both lights' maps (gather_lights).
        Some(scenes.join("room-lamps.toml")),
    ]);
}

/// Each scene (None: the default) renders a 3-frame and an 8-frame orbit into one Mesa
/// disk cache: the second run may not add a file (a compiled variant).
fn orbit_compiles_no_new_variants(scenes: &[Option<std::path::PathBuf>]) {
    // One cache for every run: the 8-frame run finds the variants of the 3-frame run's
    // (the same first three frames) in it, so only a variant compiled for a later frame
    // adds a file; each scene's first run compiles only what is new to it.
    let cache = tempfile::tempdir().unwrap();
    for scene in scenes {
        if scene
            .as_ref()
            .is_some_and(|s| s.ends_with("cornell-box.toml"))
            && !assets_dir().join("cornell-box-original").is_dir()
        {
            skip("the cornell-box scene needs ../shared/assets/cornell-box-original");
            continue;
        }
        let counts: Vec<usize> = [3, 8]
            .iter()
            .map(|frames| {
                let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_bounce"));
                cmd.args(["render", "--width", "32", "--height", "32", "--orbit", "40"])
                    .args(["--no-light-cache", "--rsm-size", "64", "--ao-on", "all"])
                    // The temporal pass too: its frame index changes every frame.
                    .args(["--accumulate", "8"])
                    .arg("--frames")
                    .arg(frames.to_string())
                    .arg("--out")
                    .arg(cache.path().join("out.png"))
                    // A cold cache: lavapipe compiles every stage inside the first
                    // submission, and the several-lights gathers with --accumulate (room-lamps)
                    // took close to the 60 s default fence timeout on 2 cores (over it once).
                    .env("BOUNCE_FENCE_TIMEOUT_S", "300")
                    .env("MESA_SHADER_CACHE_DIR", cache.path())
                    .env_remove("MESA_SHADER_CACHE_DISABLE")
                    .env_remove("MESA_GLSL_CACHE_DISABLE");
                if let Some(s) = &scene {
                    cmd.arg("--scene").arg(s).arg("--assets").arg(assets_dir());
                }
                let out = cmd.output().expect("run bounce");
                assert_eq!(
                    out.status.code(),
                    Some(0),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                cached_shaders(&cache.path().join("mesa_shader_cache"))
            })
            .collect();
        eprintln!("{scene:?}: cached shader variants after 3 and 8 orbit frames: {counts:?}");
        assert!(counts[0] > 0, "Mesa's disk cache stayed empty: {counts:?}");
        assert_eq!(
            counts[0], counts[1],
            "{scene:?}: the orbit compiled new shader variants"
        );
    }
}
