//! The path-traced ground truth (`bounce reference groundtruth`) against the GPU where the
//! two must agree (direct light away from shadow edges and silhouettes), and its CLI: the
//! four EXRs, the noise line, and bad input.

use crate::common::*;
use bounce::app::render;
use bounce::renderer::{Settings, View};
use bounce::scene::Scene;

/// Relative RMSE of the GPU's direct light against the ground truth's on pixels that are
/// interior (no silhouette or crease within 2 pixels), fully lit with fully lit
/// neighbours (no shadow edge, where PCF and a shadow ray differ) and inside the inner
/// cone's neighbourhood (direct > 0).
fn direct_error(scene: &Scene, size: u32) -> (f64, usize) {
    let ctx = gpu();
    let settings = Settings {
        width: size,
        height: size,
        view: View::Direct,
        ..Settings::default()
    };
    let gpu = render(&ctx, scene, &settings, 1)
        .expect("render")
        .images
        .hdr;
    let gt = ground_truth(scene, size);
    lit_interior_direct_error(&gpu, &gt, size)
}

#[test]
fn direct_light_matches_the_gpu_direct_pass_on_unshadowed_pixels() {
    let (rel, n) = direct_error(&Scene::default_scene(), 96);
    eprintln!("default scene: direct rel RMSE {rel:.5} over {n} unshadowed interior pixels");
    // The spot lights about a tenth of the view with no shadow edge nearby.
    assert!(n > 500, "too few pixels compared ({n})");
    // The GPU stores albedo in 8 bits (≤ 0.2 % on the room's albedos) and filters the
    // shadow map; on fully lit interior pixels the two agree within 1 %.
    assert!(rel < 0.01, "direct light rel RMSE {rel}");
}

#[test]
fn point_light_direct_light_matches_too() {
    let path = scenes_dir().join("point-light-room.toml");
    let scene = bounce::scene::load_scene_file(&path, &assets_dir()).expect("point-light-room");
    let (rel, n) = direct_error(&scene, 96);
    eprintln!("point-light-room: direct rel RMSE {rel:.5} over {n} pixels");
    assert!(n > 96 * 96 / 8, "too few pixels compared ({n})");
    assert!(rel < 0.01, "direct light rel RMSE {rel}");
}

#[test]
fn directional_light_direct_light_matches_too() {
    let path = scenes_dir().join("room-sun.toml");
    let scene = bounce::scene::load_scene_file(&path, &assets_dir()).expect("room-sun");
    let (rel, n) = direct_error(&scene, 96);
    eprintln!("room-sun: direct rel RMSE {rel:.5} over {n} pixels");
    // The sunlit floor, box fronts and red wall away from their edges: 877 pixels (9.5 %)
    // when measured.
    assert!(n > 96 * 96 / 16, "too few pixels compared ({n})");
    assert!(rel < 0.01, "direct light rel RMSE {rel}");
}

#[test]
fn a_spot_and_a_point_light_together_match_too() {
    // room-lamps: a spot and a point light at once; "fully lit" = every light that reaches
    // the pixel reaches it unshadowed (GroundTruth::light_visibility).
    let path = scenes_dir().join("room-lamps.toml");
    let scene = bounce::scene::load_scene_file(&path, &assets_dir()).expect("room-lamps");
    assert_eq!(scene.lights.len(), 2);
    let (rel, n) = direct_error(&scene, 96);
    eprintln!("room-lamps: direct rel RMSE {rel:.5} over {n} pixels");
    assert!(n > 96 * 96 / 16, "too few pixels compared ({n})");
    assert!(rel < 0.01, "direct light rel RMSE {rel}");
}

#[test]
#[ignore = "long tier: two lights' direct light at 256²"]
fn a_spot_and_a_point_light_together_match_at_256() {
    let path = scenes_dir().join("room-lamps.toml");
    let scene = bounce::scene::load_scene_file(&path, &assets_dir()).expect("room-lamps");
    let (rel, n) = direct_error(&scene, 256);
    eprintln!("room-lamps at 256²: direct rel RMSE {rel:.5} over {n} pixels");
    assert!(n > 5_000, "too few pixels compared ({n})");
    assert!(rel < 0.01, "direct light rel RMSE {rel}");
}

#[test]
#[ignore = "long tier: the sun's direct light at 256²"]
fn directional_light_direct_light_matches_at_256() {
    let room = bounce::scene::load_scene_file(&scenes_dir().join("room-sun.toml"), &assets_dir())
        .expect("room-sun");
    // Measured: room-sun 0.387 % over 18,269 pixels; sponza-sun 0.266 % over 1,358 (its
    // sunlit floor and walls away from pillar shadows and creases).
    let mut scenes = vec![("room-sun", room, 10_000)];
    // Sponza when the shared assets are there (skipped, and said so, otherwise).
    if let Some(s) = scene_with_shared_assets("sponza-sun.toml", "sponza-dabrovic") {
        scenes.push(("sponza-sun", s, 1_000));
    }
    for (name, scene, min) in scenes {
        let (rel, n) = direct_error(&scene, 256);
        eprintln!("{name} at 256²: direct rel RMSE {rel:.5} over {n} pixels");
        assert!(n > min, "{name}: too few pixels compared ({n})");
        assert!(rel < 0.01, "{name}: direct light rel RMSE {rel}");
    }
}

#[test]
fn cli_writes_four_exrs_and_states_its_noise() {
    let dir = tempfile::tempdir().unwrap();
    let out = crate::common::cli::run(
        dir.path(),
        &[
            "reference",
            "groundtruth",
            "--width",
            "24",
            "--height",
            "16",
            "--spp",
            "16",
            "--exr",
            "gt.exr",
        ],
        &[],
    );
    out.ok();
    let (stderr, stdout) = (&out.stderr, &out.stdout);
    for f in [
        "gt.exr",
        "gt.direct.exr",
        "gt.indirect.exr",
        "gt.irradiance.exr",
        "gt.png",
    ] {
        assert!(
            dir.path().join(f).is_file(),
            "{f} missing; stderr:\n{stderr}"
        );
    }
    assert!(stderr.contains("Mrays/s"), "{stderr}");
    assert!(
        stdout.contains("noise") && stdout.contains("indirect"),
        "{stdout}"
    );
    // final = direct + indirect, pixel by pixel.
    let read = |f: &str| {
        bounce::output::read_linear_rgb(&dir.path().join(f))
            .unwrap()
            .2
    };
    let (fin, d, i) = (
        read("gt.exr"),
        read("gt.direct.exr"),
        read("gt.indirect.exr"),
    );
    assert_eq!(fin.len(), 24 * 16 * 3);
    for k in 0..fin.len() {
        assert!((fin[k] - d[k] - i[k]).abs() <= 1e-5 * fin[k].abs().max(1.0));
    }
    assert!(i.iter().any(|&v| v > 0.0), "some indirect light");
}

#[test]
fn cli_rejects_bad_sample_counts_and_missing_directories() {
    let dir = tempfile::tempdir().unwrap();
    for (args, expect) in [
        (vec!["--width", "8", "--spp", "0"], "--spp = 0"),
        (vec!["--width", "8", "--spp", "-3"], "--spp"),
        (
            vec!["--width", "8", "--exr", "no/such/dir/gt.exr"],
            "does not exist",
        ),
        (vec!["--width", "0"], "--width/--height"),
    ] {
        let mut all = vec!["reference", "groundtruth", "--height", "8"];
        all.extend(args.iter());
        crate::common::cli::run(dir.path(), &all, &[])
            .fails_with(&[expect])
            .before_rendering();
    }
}

/// `reference groundtruth --path … --frames N`: every frame's truth written, cached on disk
/// (a second run traces nothing), the frames follow the motion, and every frame traces
/// each pixel with the same random sequence: a camera moved by a hair changes the truth by
/// far less than its own noise (with independent sequences the change would be about
/// √2 × the noise).
#[test]
fn cli_traces_every_frame_of_a_path_once() {
    let dir = tempfile::tempdir().unwrap();
    // `reference groundtruth` at 24², 16 spp, with `extra` arguments.
    let truth = |extra: &[&str]| {
        let mut all = vec![
            "reference",
            "groundtruth",
            "--width",
            "24",
            "--height",
            "24",
            "--spp",
            "16",
        ];
        all.extend_from_slice(extra);
        crate::common::cli::run(dir.path(), &all, &[])
    };
    let run = |path: &str, exr: &str| {
        truth(&[
            "--path", path, "--frames", "3", "--cache", "cache", "--exr", exr,
        ])
    };
    let first = run("orbit:20,light-jump:2:45", "t.exr");
    first.ok().mentions_times("traced in", 3);
    run("orbit:20,light-jump:2:45", "t.exr")
        .ok()
        .mentions_times("from the cache", 3);
    let read = |f: &str| {
        bounce::output::read_linear_rgb(&dir.path().join(f))
            .unwrap()
            .2
    };
    for f in [
        "t_0002.exr",
        "t_0002.direct.exr",
        "t_0002.indirect.exr",
        "t_0002.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    assert_ne!(read("t_0000.exr"), read("t_0001.exr"), "the camera orbits");
    // The same random sequence per pixel: indirect radiance of two frames 0.0005 apart.
    run("dolly:0.001", "d.exr").ok();
    let (a, b) = (read("d_0000.indirect.exr"), read("d_0001.indirect.exr"));
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
        (s / n.max(1) as f64).sqrt()
    };
    let change = rms(&mut a.iter().zip(&b).map(|(x, y)| (*x - *y) as f64));
    let level = rms(&mut a.iter().map(|&x| x as f64));
    let noise: f64 = first
        .stderr
        .split("indirect noise ")
        .nth(1)
        .and_then(|t| t.split(':').next())
        .and_then(|t| t.trim().parse().ok())
        .expect("the noise on the frame line");
    eprintln!(
        "frame-to-frame change {:.4} of the level, noise {noise:.4}",
        change / level
    );
    assert!(
        change / level < 0.25 * noise,
        "change {:.4} of the level against the truth's noise {noise:.4}",
        change / level
    );
    // The control: the same frame with another seed differs by about √2 × the noise.
    let other = truth(&["--seed", "2", "--exr", "s.exr"]);
    other.ok();
    let c = read("s.indirect.exr");
    let reseeded = rms(&mut a.iter().zip(&c).map(|(x, y)| (*x - *y) as f64)) / level;
    eprintln!("another seed: {reseeded:.4}");
    assert!(reseeded > 0.7 * noise, "{reseeded} against {noise}");
}
