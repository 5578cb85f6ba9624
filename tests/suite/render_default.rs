//! The built-in scene renders correctly on lavapipe with validation on: zero validation
//! messages, finite output, the expected colours, shadows and spot cone, deterministic
//! images and a positive time for every pass.

use crate::common::*;
use bounce::app::render;
use bounce::renderer::{frame_plan, project_to_pixel, Renderer, Settings};
use bounce::scene::default::*;
use bounce::scene::Scene;
use glam::Vec3;

fn settings(w: u32, h: u32) -> Settings {
    sized(w, h, Settings::default().shadow_map_size)
}

#[test]
fn default_scene_renders_with_zero_validation_messages_and_finite_output() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let r = render(&ctx, &scene, &settings(256, 256), 3).expect("render");
    assert_eq!(r.images.hdr.len(), 256 * 256 * 4);
    assert_eq!(non_finite(&r.images.hdr), 0, "NaN/Inf in the linear output");
    // Every pass of the plan is listed; those that ran in the timed frames (2 and 3)
    // have a finite, positive time. The static camera reuses the RSM after frame 1.
    let names: Vec<_> = r.stats.passes.iter().map(|p| p.name.as_str()).collect();
    let plan = frame_plan(&settings(256, 256));
    let expected: Vec<_> = plan.iter().map(|p| p.decl.name).collect();
    assert_eq!(names, expected);
    // The defaults darken only the ambient term with AO, and there is none: SSAO and its
    // blur are skipped, with the reason.
    for p in &r.stats.passes {
        if p.name.starts_with("ssao") {
            assert_eq!(p.status, "skipped", "{p:?}");
            assert!(
                p.reason.as_deref().is_some_and(|r| r.contains("ambient")),
                "{p:?}"
            );
            assert_eq!(p.frames_run, 0, "{p:?}");
            continue;
        }
        if p.name == "rsm" {
            assert_eq!((p.status.as_str(), p.frames_run), ("cached", 0), "{p:?}");
            assert!(p.first_frame_ms.is_some_and(|ms| ms > 0.0), "{p:?}");
            continue;
        }
        assert_eq!(p.status, "run", "{p:?}");
        assert!(
            p.median_ms.is_finite() && p.median_ms > 0.0 && p.frames_run == 2,
            "{}: {} ms over {} frames",
            p.name,
            p.median_ms,
            p.frames_run
        );
    }
    assert_eq!(r.stats.triangles, DEFAULT_SCENE_TRIANGLES);
    assert!(r.stats.timestamp_valid_bits > 0);
}

#[test]
fn walls_shadows_and_spot_cone_in_named_regions() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    // The direct-light buffer: the foundation's shading (indirect light, which reaches the
    // ceiling and fills shadows, is tested in tests/suite/indirect.rs).
    let s = Settings {
        view: bounce::renderer::View::Direct,
        ..settings(256, 256)
    };
    let img = render(&ctx, &scene, &s, 1).expect("render").images;
    assert_not_blank(&img, "direct light");

    // Lower walls are inside the spot cone: the left is red-dominant, the right green.
    let left = world_mean(&scene, &img, Vec3::new(ROOM_MIN.x + 1e-3, 0.5, 0.4), 2);
    let right = world_mean(&scene, &img, Vec3::new(ROOM_MAX.x - 1e-3, 0.5, 0.4), 2);
    assert!(
        left.x > 2.0 * left.y && left.x > 2.0 * left.z && left.x > 0.02,
        "left wall {left}"
    );
    assert!(
        right.y > 1.5 * right.x && right.y > 2.0 * right.z && right.y > 0.02,
        "right wall {right}"
    );

    // Outside the cone: the ceiling (behind the downward spot) and the top of the back wall.
    let ceiling = world_mean(&scene, &img, Vec3::new(0.0, ROOM_MAX.y - 1e-3, -0.6), 2);
    let back_top = world_mean(&scene, &img, Vec3::new(0.0, 1.9, ROOM_MIN.z + 1e-3), 2);
    assert!(
        luminance(ceiling) < 1e-3,
        "ceiling outside the cone is lit: {ceiling}"
    );
    assert!(
        luminance(back_top) < 1e-3,
        "top of the back wall is lit: {back_top}"
    );

    // Box shadow on the floor: find a floor point the camera sees whose light ray is blocked
    // by a box (with a 5 cm margin against the penumbra) and a lit point within 25 cm.
    let boxes = default_boxes();
    let light = scene.lights[0].position;
    let eye = scene.camera.eye;
    let shadowed = |p: Vec3| boxes.iter().any(|b| b.hits_segment(p, light));
    let seen = |p: Vec3| !boxes.iter().any(|b| b.hits_segment(p, eye));
    let (p, q) = floor_shadow_pair(1e-3, &shadowed, &|x| !shadowed(x), &seen)
        .expect("a visible shadowed floor point next to a lit one");
    let dark = luminance(world_mean(&scene, &img, p, 1));
    let lit = luminance(world_mean(&scene, &img, q, 1));
    eprintln!("shadowed floor {p}: {dark:.5}, lit floor {q}: {lit:.5}; left {left}, right {right}");
    assert!(lit > 0.01, "lit floor at {q} is dark: {lit}");
    assert!(
        lit >= 3.0 * dark,
        "shadowed floor {p}: {dark}, lit floor {q}: {lit}"
    );
}

#[test]
fn two_renders_are_bit_identical() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let a = render(&ctx, &scene, &settings(128, 96), 2)
        .expect("render a")
        .images;
    let b = render(&ctx, &scene, &settings(128, 96), 2)
        .expect("render b")
        .images;
    assert!(a
        .hdr
        .iter()
        .zip(&b.hdr)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(a.ldr, b.ldr);
}

#[test]
fn non_square_image_keeps_the_room_centred() {
    let _g = device_lock();
    let scene = Scene::default_scene();
    // The camera target projects to the image centre at any aspect ratio.
    let (x, y) = project_to_pixel(&scene, 320, 200, scene.camera.target).unwrap();
    assert!((x - 160.0).abs() < 0.01 && (y - 100.0).abs() < 0.01);
    // World up is image up (row 0 at the top).
    let (_, y_high) = project_to_pixel(&scene, 320, 200, Vec3::new(0.0, 1.5, 0.0)).unwrap();
    assert!(y_high < 100.0);
}

#[test]
fn absurd_sizes_are_rejected_with_the_limit() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let max = ctx.limits().max_image_dimension2_d;
    for (w, h) in [(0, 64), (64, 0), (max + 1, 64)] {
        let err = match Renderer::new(&ctx, &scene, settings(w, h)) {
            Ok(r) => {
                drop(r);
                panic!("{w}x{h} accepted");
            }
            Err(e) => e.to_string(),
        };
        assert!(err.contains("maxImageDimension2D"), "{err}");
    }
}

#[test]
fn bunny_scene_renders_and_reports_the_files_triangle_count() {
    let obj = "stanford-bunny/stanford-bunny.obj";
    let Some(scene) = scene_with_shared_assets("bunny.toml", obj) else {
        return;
    };
    let ctx = gpu();
    let text = std::fs::read_to_string(assets_dir().join(obj)).unwrap();
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    let r = render(&ctx, &scene, &settings(128, 128), 2).expect("render the bunny");
    assert_eq!(
        r.stats.triangles,
        ROOM_TRIANGLES + faces,
        "room + the OBJ's faces"
    );
    assert_eq!(non_finite(&r.images.hdr), 0);
    assert_not_blank(&r.images, "bunny");
}
