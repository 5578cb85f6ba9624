//! Temporal accumulation (`--accumulate N`; passes/temporal.rs): frame 1
//! is the unaccumulated image, a static camera converges towards the exact model, a moving
//! camera leaves no ghosts (history rejected where another surface was seen), a moving
//! light flickers less, bad settings are refused, no NaN enters the history, a resize
//! starts it over, the same run gives the same bits and a 10,000-frame orbit does not
//! drift.

use crate::common::*;
use bounce::app::rgb;
use bounce::passes::indirect::Fallback;
use bounce::renderer::{Renderer, Settings, View};
use bounce::scene::Scene;
use glam::Quat;

fn settings(accumulate: u32) -> Settings {
    sized_settings(accumulate, 96)
}

fn sized_settings(accumulate: u32, size: u32) -> Settings {
    let mut s = Settings {
        width: size,
        height: size,
        shadow_map_size: 128,
        view: View::Indirect,
        cache_light: true,
        ..Settings::default()
    };
    s.indirect.accumulate = accumulate;
    s
}

/// Indirect irradiance (RGBA) of the last frame.
fn frame(ctx: &bounce::gpu::Context, r: &mut Renderer) -> Vec<f32> {
    r.render_frame(ctx, true).unwrap();
    r.read_images().unwrap().hdr
}

/// The exact model (Eq. 2 over every RSM texel) of the renderer's last frame.
fn exact_of(ctx: &bounce::gpu::Context, r: &mut Renderer) -> Vec<f32> {
    r.exact_indirect(ctx, 32, |_, _| {}).unwrap()
}

/// Relative RMSE of `img` against `exact`, on geometry pixels.
fn error_against(img: &[f32], exact: &[f32]) -> f64 {
    let mask: Vec<bool> = exact.chunks_exact(4).map(|p| p[3] > 0.5).collect();
    bounce::eval::compare::compare(&rgb(img), &rgb(exact), 3, Some(&mask))
        .unwrap()
        .rel_rmse
}

#[test]
fn frame_one_is_the_unaccumulated_image() {
    // Frame 0's pattern rotation and low-res offset are the thesis' (exact zeros added),
    // and a pixel without history keeps its own irradiance.
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut off = Renderer::new(&ctx, &scene, settings(0)).unwrap();
    let mut on = Renderer::new(&ctx, &scene, settings(16)).unwrap();
    assert!(!off.passes().iter().any(|p| p.name == "indirect_temporal"));
    assert!(on.passes().iter().any(|p| p.name == "indirect_temporal"));
    let (a, b) = (frame(&ctx, &mut off), frame(&ctx, &mut on));
    assert!(
        a == b,
        "frame 1 with --accumulate differs from the plain frame"
    );
    // The second frame differs (a turned pattern, averaged in); the plain one does not.
    let (a2, b2) = (frame(&ctx, &mut off), frame(&ctx, &mut on));
    assert!(a2 == a && b2 != b);
    drop(off);
}

#[test]
fn a_static_camera_converges_towards_the_exact_model() {
    // Measured at 64², RSM 128, 200 samples: 0.225, 0.167, 0.159.
    static_convergence(64);
}

#[test]
#[ignore = "long tier: 96²"]
fn a_static_camera_converges_towards_the_exact_model_at_96() {
    // Measured at 96², RSM 128, 200 samples: 0.230, 0.163, 0.147.
    static_convergence(96);
}

/// 16 accumulated frames of a still camera at `size`²: the error against the exact model
/// falls from frame 1 to 4 (by 15 %) and to 16 (by 25 % of frame 1's).
fn static_convergence(size: u32) {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut r = Renderer::new(&ctx, &scene, sized_settings(16, size)).unwrap();
    let mut images = Vec::new();
    for n in 1..=16 {
        let img = frame(&ctx, &mut r);
        if [1, 4, 16].contains(&n) {
            images.push((n, img));
        }
    }
    // The camera and light stand still: one exact model for every frame.
    let exact = exact_of(&ctx, &mut r);
    let errors: Vec<(u32, f64)> = images
        .iter()
        .map(|(n, img)| (*n, error_against(img, &exact)))
        .collect();
    eprintln!("{size}²: rel RMSE vs the exact model after (frames, error): {errors:?}");
    let (e1, e4, e16) = (errors[0].1, errors[1].1, errors[2].1);
    assert!(e4 < 0.85 * e1 && e16 < e4, "{errors:?}");
    assert!(e16 < 0.75 * e1, "{errors:?}");
}

/// The camera orbits `deg` degrees over `frames` frames; the last frame, and the exact
/// model there when `exact` is set.
fn orbit(
    ctx: &bounce::gpu::Context,
    (accumulate, fallback, size): (u32, Fallback, u32),
    deg: f32,
    frames: u32,
    exact: bool,
) -> (Vec<f32>, Option<Vec<f32>>) {
    let mut scene = Scene::default_scene();
    let start = scene.camera.clone();
    let mut s = sized_settings(accumulate, size);
    s.indirect.fallback = fallback;
    let mut r = Renderer::new(ctx, &scene, s).unwrap();
    let mut img = Vec::new();
    for i in 0..frames {
        let rot = Quat::from_rotation_y((deg * i as f32 / (frames - 1) as f32).to_radians());
        scene.camera.eye = start.target + rot * (start.eye - start.target);
        r.update_uniforms(&scene).unwrap();
        img = frame(ctx, &mut r);
    }
    let e = exact.then(|| exact_of(ctx, &mut r));
    drop(r);
    (img, e)
}

#[test]
fn a_moving_camera_leaves_no_ghosts() {
    // Measured at 64²: 20° over 8 frames, alone 0.210, accumulated 0.188, hierarchical
    // 0.191; 60° over 4 frames, 0.200, 0.185 and 0.188. With the rejection switched off
    // (every history accepted) the 20° orbit accumulates 0.262, which this test fails
    // (as the 96² one does, at 0.200 against 0.190).
    orbit_leaves_no_ghosts(64);
}

#[test]
#[ignore = "long tier: 96²"]
fn a_moving_camera_leaves_no_ghosts_at_96() {
    orbit_leaves_no_ghosts(96);
}

fn orbit_leaves_no_ghosts(size: u32) {
    // History that followed the wrong surface (a disocclusion behind the boxes, the walls
    // sliding past) carries irradiance to where it does not belong and raises the error
    // above a frame without history (--accumulate 1: the same turning pattern, each frame
    // alone). Measured (96², RSM 128): a 20° orbit over 8 frames, alone 0.190,
    // accumulated 0.156; with the rejection switched off (every history accepted) 0.200,
    // which this test fails. A 60° orbit in 4 frames (20° a frame) keeps little history
    // and resamples what it keeps from the nearest pixel: 0.113 alone, 0.117 accumulated
    // (the bound: at most 10 % above). Those figures are with the full-gather fallback,
    // which this check keeps (now 0.190 / 0.156 and 0.120 / 0.119).
    // The hierarchical fallback (the default) makes a frame alone much smoother at 96²
    // (18 % of the pixels fall back: 0.106 alone at 60°), and accumulating then gains
    // nothing at 20° a frame (0.121, 14 % above the frame alone): its error stays within
    // 5 % of the full gather's accumulated one (measured +0.8 % at 20°, +1.8 % at 60°).
    let ctx = gpu();
    for (deg, frames, bound) in [(20.0, 8, 1.0), (60.0, 4, 1.1)] {
        // The three runs end at the same camera: one exact model.
        let (alone, exact) = orbit(&ctx, (1, Fallback::Gather, size), deg, frames, true);
        let exact = exact.unwrap();
        let alone = error_against(&alone, &exact);
        let run = |acc, fallback| orbit(&ctx, (acc, fallback, size), deg, frames, false).0;
        let acc = error_against(&run(16, Fallback::Gather), &exact);
        let hier = error_against(&run(16, Fallback::Hierarchical), &exact);
        eprintln!(
            "{size}², orbit {deg}° over {frames} frames: alone {alone:.4}, accumulated {acc:.4}, \
             accumulated with the hierarchical fallback {hier:.4}"
        );
        assert!(
            acc < bound * alone,
            "orbit {deg}°: accumulated {acc} vs alone {alone}"
        );
        assert!(
            hier < 1.05 * acc,
            "orbit {deg}°: hierarchical {hier} vs gather {acc}"
        );
    }
}

/// Mean over frames 2.. of the mean |E_k − E_(k−1)| over the image while the spot
/// light turns about the vertical axis by `step` degrees a frame.
fn flicker(
    ctx: &bounce::gpu::Context,
    (accumulate, strata): (u32, u32),
    step: f32,
    frames: u32,
) -> f64 {
    let mut scene = Scene::default_scene();
    let l0 = scene.lights[0].clone();
    let mut s = settings(accumulate);
    s.indirect.gradient_strata = strata;
    let mut r = Renderer::new(ctx, &scene, s).unwrap();
    let mut prev: Option<Vec<f32>> = None;
    let mut sum = 0.0;
    for i in 0..frames {
        let rot = Quat::from_rotation_y((step * i as f32).to_radians());
        scene.lights[0].position = rot * l0.position;
        if let bounce::scene::LightKind::Spot { direction, .. } = &mut scene.lights[0].kind {
            if let bounce::scene::LightKind::Spot { direction: d0, .. } = &l0.kind {
                *direction = rot * *d0;
            }
        }
        r.update_uniforms(&scene).unwrap();
        let img = frame(ctx, &mut r);
        if let Some(p) = &prev {
            let d: f64 = rgb(&img)
                .iter()
                .zip(rgb(p))
                .map(|(a, b)| (a - b).abs() as f64)
                .sum();
            let n = 3 * img.len() / 4;
            sum += d / n.max(1) as f64;
        }
        prev = Some(img);
    }
    drop(r);
    sum / (frames - 1) as f64
}

#[test]
fn a_moving_light_flickers_less() {
    // Without the temporal gradient the history is kept whatever the light does, and the
    // frames flicker less than frames without history. The gradient drops history where
    // the light changed the irradiance (a 1° turn changes it a little everywhere) and
    // trades some of that back for lag; it must not flicker more than 10 % above frames
    // without history. Measured at 96²: off 0.00615, accumulated 0.00558, with the
    // gradient 0.00628 (the unsigned sum of shared.h, GRADIENT_GAIN: 0.00671).
    let ctx = gpu();
    let off = flicker(&ctx, (0, 0), 1.0, 8);
    let acc = flicker(&ctx, (8, 0), 1.0, 8);
    let gradient = flicker(&ctx, (8, 3), 1.0, 8);
    eprintln!(
        "flicker (mean |E_k - E_k-1|, W/m², light turning 1°/frame): off {off:.5}, \
         --accumulate 8 {acc:.5}, with the gradient {gradient:.5}"
    );
    assert!(acc < off, "accumulated {acc} vs off {off}");
    assert!(
        gradient < 1.1 * off,
        "with the gradient {gradient} vs off {off}"
    );
}

/// The last of `frames` frames with --accumulate 16 and gradient strata `strata`, the
/// camera orbiting 20° and the light turning `light_deg` degrees over them.
fn moving(ctx: &bounce::gpu::Context, strata: u32, light_deg: f32, frames: u32) -> Vec<f32> {
    let mut scene = Scene::default_scene();
    let (start, l0) = (scene.camera.clone(), scene.lights[0].clone());
    let mut s = sized_settings(16, 48);
    s.indirect.gradient_strata = strata;
    let mut r = Renderer::new(ctx, &scene, s).unwrap();
    let runs = r.passes().iter().any(|p| p.name == "indirect_gradient");
    assert_eq!(runs, strata > 0, "the gradient pass with S = {strata}");
    let mut img = Vec::new();
    for i in 0..frames {
        let t = i as f32 / (frames - 1) as f32;
        let rot = Quat::from_rotation_y((20.0 * t).to_radians());
        scene.camera.eye = start.target + rot * (start.eye - start.target);
        let turn = Quat::from_rotation_y((light_deg * t).to_radians());
        scene.lights[0].position = turn * l0.position;
        r.update_uniforms(&scene).unwrap();
        img = frame(ctx, &mut r);
    }
    drop(r);
    img
}

#[test]
fn a_still_light_leaves_the_gradient_at_zero() {
    // The gradient re-gathers only in frames whose light moved: along a camera orbit under
    // a still light every frame is bit-identical to one without gradients. The positive
    // control: with the light turning too, the gradient drops history and the frames
    // differ.
    let ctx = gpu();
    let (with, without) = (moving(&ctx, 3, 0.0, 6), moving(&ctx, 0, 0.0, 6));
    assert!(
        with == without,
        "a still light: the gradient changed the image"
    );
    let (with, without) = (moving(&ctx, 3, 30.0, 6), moving(&ctx, 0, 30.0, 6));
    assert!(
        with != without,
        "a moving light: the gradient changed nothing"
    );
}

#[test]
fn failed_pixels_take_their_history_and_gather_every_rth_frame() {
    // --fallback-history R: at a still camera the interpolation's failed pixels take their
    // history instead of gathering once it averages the 16 frames --accumulate 16 does,
    // except every R-th frame; before that the same pixels gather as without the fill.
    // The error against the exact model stays close to gathering every frame. Measured at
    // 64², RSM 128, frames 19-24 against R = 0: R = 2 gathers at 0.5 of the pixels, R = 4
    // at 0.24; error after 24 frames 0.158 (R = 0), 0.161 (R = 2), 0.163 (R = 4).
    let ctx = gpu();
    let scene = Scene::default_scene();
    let run = |refresh: u32| {
        let mut s = sized_settings(16, 64);
        s.indirect.fallback_history = refresh;
        let mut r = Renderer::new(&ctx, &scene, s).unwrap();
        let mut pixels = Vec::new();
        for _ in 0..23 {
            frame(&ctx, &mut r);
            pixels.push(r.fallback_stats().unwrap().pixels);
        }
        let (img, exact) = (frame(&ctx, &mut r), exact_of(&ctx, &mut r));
        (pixels, error_against(&img, &exact))
    };
    let ((all, e0), (half, e2), (quarter, e4)) = (run(0), run(2), run(4));
    eprintln!(
        "fallback pixels per frame: R = 0 {all:?}, R = 2 {half:?}, R = 4 {quarter:?}; \
         error {e0:.4} / {e2:.4} / {e4:.4}"
    );
    assert!(
        all[..16] == half[..16] && all[..16] == quarter[..16],
        "a young history gathers"
    );
    let share =
        |v: &[u32]| v[18..].iter().sum::<u32>() as f64 / all[18..].iter().sum::<u32>() as f64;
    let (s2, s4) = (share(&half), share(&quarter));
    assert!(all[22] > 50, "{all:?}");
    assert!(
        (0.35..0.65).contains(&s2),
        "R = 2 gathers at {s2} of the pixels"
    );
    assert!(
        (0.15..0.35).contains(&s4),
        "R = 4 gathers at {s4} of the pixels"
    );
    assert!(
        e2 < 1.05 * e0 && e4 < 1.05 * e0,
        "errors {e0} / {e2} / {e4}"
    );
}

#[test]
fn bad_accumulate_settings_are_refused() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut s = settings(bounce::shared::MAX_ACCUMULATE + 1);
    let e = Renderer::new(&ctx, &scene, s.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("--accumulate 257") && e.contains("at most 256"),
        "{e}"
    );
    s.indirect.accumulate = 4;
    s.indirect.rotate = false;
    let e = Renderer::new(&ctx, &scene, s).err().unwrap().to_string();
    assert!(e.contains("needs --rotate true"), "{e}");
}

/// The history's finite guard (indirect_temporal.comp), through the command line: the
/// test-only `BOUNCE_POISON_INDIRECT` is read once per process. It makes every fourth
/// pixel of every fourth row NaN as the accumulation's frames 0 and 2 arrive. Frame 1 (no
/// history yet) shows 0 there, which proves the poison arrived; frame 3 keeps those
/// pixels' history (frame 2's sample, from frame 1), close to their neighbours; and no
/// NaN reaches a buffer (`BOUNCE_CHECK_FINITE` would fail the frame) or the image.
///
/// The fp16 guard: in the accumulation's frame 1 the pixels at (2, 2) off the poisoned
/// ones arrive as 1e6, beyond fp16's largest finite value. Frame 2 shows their mean as
/// computed (above 65504); the history keeps it clamped to 65504, so frame 3 shows a
/// finite mean of at most 65504 there. Where a device's fp16 conversion gives Inf (Vulkan
/// allows it), the history would hold Inf without the clamp and `BOUNCE_CHECK_FINITE`
/// would fail frame 3; lavapipe's conversion saturates by itself (the test passes there
/// without the clamp: measured).
#[test]
fn non_finite_irradiance_never_enters_the_history() {
    let _g = device_lock();
    let tmp = tempfile::tempdir().unwrap();
    let size = 32;
    let frame = |frames: u32| -> Vec<f32> {
        let exr = tmp.path().join(format!("frame{frames}.exr"));
        let (n, s) = (frames.to_string(), size.to_string());
        let args = [
            "render",
            "--width",
            &s,
            "--height",
            &s,
            "--rsm-size",
            "128",
            "--accumulate",
            "4",
            "--frames",
            &n,
            "--view",
            "indirect",
            "--out",
            exr.to_str().unwrap(),
        ];
        let env = [
            ("BOUNCE_POISON_INDIRECT", "1"),
            ("BOUNCE_CHECK_FINITE", "1"),
        ];
        cli::run(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")),
            &args,
            &env,
        )
        .ok();
        let (w, h, rgb) = bounce::output::read_linear_rgb(&exr).unwrap();
        assert_eq!((w, h), (size as u32, size as u32));
        assert_eq!(
            non_finite(&rgb),
            0,
            "frame {frames}: NaN or Inf in the image"
        );
        rgb
    };
    let value = |img: &[f32], x: usize, y: usize| img[3 * (y * size + x)];
    // The poisoned pixels whose four neighbours all see indirect light, with the
    // neighbours' mean (red channel).
    let lit_poisoned = |img: &[f32]| -> Vec<(usize, usize, f32)> {
        let mut v = Vec::new();
        for y in (4..size - 1).step_by(4) {
            for x in (4..size - 1).step_by(4) {
                let n =
                    [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)].map(|(i, j)| value(img, i, j));
                if n.iter().all(|&e| e > 1e-4) {
                    v.push((x, y, n.iter().sum::<f32>() / 4.0));
                }
            }
        }
        v
    };
    let first = frame(1);
    let lit = lit_poisoned(&first);
    assert!(lit.len() >= 12, "only {} lit poisoned pixels", lit.len());
    for &(x, y, _) in &lit {
        assert_eq!(
            value(&first, x, y),
            0.0,
            "frame 1 at ({x}, {y}): the poison did not arrive"
        );
    }
    let third = frame(3);
    let kept: Vec<f32> = lit_poisoned(&third)
        .iter()
        .map(|&(x, y, mean)| value(&third, x, y) / mean)
        .collect();
    let close = kept.iter().filter(|r| (0.5..=2.0).contains(*r)).count();
    assert!(
        close * 10 >= kept.len() * 9,
        "frame 3: the poisoned pixels' value / their neighbours' mean {kept:?}"
    );
    // The fp16 guard, on every pixel that the 1e6 frame reached.
    let huge: Vec<(usize, usize)> = (0..size / 4)
        .flat_map(|j| (0..size / 4).map(move |i| (4 * i + 2, 4 * j + 2)))
        .collect();
    let second = frame(2);
    let beyond: Vec<_> = huge
        .iter()
        .filter(|&&(x, y)| value(&second, x, y) > 65504.0)
        .collect();
    assert!(
        beyond.len() * 2 >= huge.len(),
        "frame 2: only {} of {} pixels show a mean beyond fp16's range",
        beyond.len(),
        huge.len()
    );
    for &&(x, y) in &beyond {
        let v = value(&third, x, y);
        assert!(
            (1e3..=65504.0).contains(&v),
            "frame 3 at ({x}, {y}): {v}, not the history clamped to 65504 and averaged"
        );
    }
}

/// The gradient's guards: with `BOUNCE_POISON_INDIRECT` the gradient keeps a NaN sample in
/// every other stratum in frames 0 and 2 and its re-gather is NaN in the other strata in
/// frames 1 and 3, while the light turns every frame (so the gradient gathers). Neither
/// reaches the gradient's images, the history or the image: `BOUNCE_CHECK_FINITE` checks
/// all of them after every frame. Removing either guard fails the check, naming `temporal gradient
/// samples` or `temporal gradient`.
#[test]
fn nan_never_enters_the_gradient() {
    let _g = device_lock();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.exr");
    let args = [
        "render",
        "--width",
        "48",
        "--height",
        "48",
        "--rsm-size",
        "128",
        "--accumulate",
        "4",
        "--frames",
        "5",
        "--path",
        "light-sweep:20",
        "--view",
        "indirect",
        "--out",
        out.to_str().unwrap(),
    ];
    let env = [
        ("BOUNCE_POISON_INDIRECT", "1"),
        ("BOUNCE_CHECK_FINITE", "1"),
    ];
    let r = cli::run(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")),
        &args,
        &env,
    );
    r.ok();
    let ran = r
        .stdout
        .lines()
        .any(|l| l.starts_with("indirect_gradient") && l.ends_with(" run"));
    assert!(ran, "the gradient did not run: {}", r.stdout);
    for k in 0..5 {
        let f = tmp.path().join(format!("out_{k:04}.exr"));
        let (_, _, rgb) = bounce::output::read_linear_rgb(&f).unwrap();
        assert_eq!(non_finite(&rgb), 0, "frame {k}: NaN or Inf in the image");
    }
}

/// A resize starts the history over: the frame after it is a fresh renderer's first frame
/// at that size, bit for bit (a kept history would average in frames of the old size,
/// reprojected onto the new pixels), and so is the frame after resizing back. The frames
/// before the resize differ from a first frame (the history was in use).
#[test]
fn a_resize_starts_the_history_over() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let first_frame = |size: u32| {
        let mut fresh = Renderer::new(&ctx, &scene, sized_settings(16, size)).unwrap();
        frame(&ctx, &mut fresh)
    };
    let (big, small) = (first_frame(48), first_frame(32));
    let mut r = Renderer::new(&ctx, &scene, sized_settings(16, 48)).unwrap();
    let mut last = Vec::new();
    for _ in 0..4 {
        last = frame(&ctx, &mut r);
    }
    assert!(last != big, "four accumulated frames equal the first");
    r.resize(&ctx, &scene, 32, 32).unwrap();
    assert!(
        frame(&ctx, &mut r) == small,
        "after the resize to 32²: history kept"
    );
    frame(&ctx, &mut r);
    r.resize(&ctx, &scene, 48, 48).unwrap();
    assert!(
        frame(&ctx, &mut r) == big,
        "after the resize back to 48²: history kept"
    );
}

#[test]
fn the_same_accumulated_orbit_gives_the_same_bits() {
    // Every random choice (pattern rotation, flux draws, refresh phases) is a hash of the
    // pixel and the frame index: two runs of 6 accumulated frames along an orbit, each in
    // its own renderer, give bit-identical images. A different path gives another image
    // (the comparison can fail).
    let ctx = gpu();
    let fb = Settings::default().indirect.fallback;
    let (a, _) = orbit(&ctx, (16, fb, 32), 20.0, 6, false);
    let (b, _) = orbit(&ctx, (16, fb, 32), 20.0, 6, false);
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
        "runs differ"
    );
    let (c, _) = orbit(&ctx, (16, fb, 32), 21.0, 6, false);
    assert!(
        a.iter().zip(&c).any(|(x, y)| x != y),
        "the path changes nothing"
    );
}

#[test]
#[ignore = "long tier: 11,000 accumulated frames"]
fn ten_thousand_frames_of_orbit_keep_the_error_bounded() {
    // Ten laps of the room in 10,000 frames (0.36° a frame) with --accumulate 16 against
    // one lap in 1,000 frames at the same speed: both end at the start view, where the
    // exact model is the same. The history keeps no state that grows or drifts over the
    // laps, so the error after ten laps is within 10 % (plus 0.005) of the error after one.
    // Measured: 0.2140 after one lap, 0.2196 after ten (109 s for both runs).
    let ctx = gpu();
    let fb = Settings::default().indirect.fallback;
    let (one, exact) = orbit(&ctx, (16, fb, 32), 360.0, 1_000, true);
    let (ten, exact_ten) = orbit(&ctx, (16, fb, 32), 3600.0, 10_000, true);
    let (e1, e10) = (
        error_against(&one, &exact.unwrap()),
        error_against(&ten, &exact_ten.unwrap()),
    );
    eprintln!("32², --accumulate 16: rel RMSE vs the exact model after 1 lap {e1:.4}, after 10 laps {e10:.4}");
    assert_eq!(non_finite(&ten), 0);
    assert!(e10 <= 1.1 * e1 + 0.005, "after 10 laps {e10} vs 1 lap {e1}");
}
