//! The techniques beyond the thesis, each switch against the path-traced ground
//! truth or a property it must have: pixel-light visibility (`--visibility`), per-pixel
//! pattern rotation and the low-res denoise (`--rotate`, `--denoise`), the tangent-plane
//! interpolation test (`--interp-test`), the albedo precision (`--albedo`) and AO on the
//! ambient term only (`--ao-on`).

use crate::common::*;
use bounce::app::{render, rgb};
use bounce::eval::compare::compare;
use bounce::eval::reference::groundtruth::{self, GroundTruth, GtParams, PixelFilter};
use bounce::passes::composite::AoTerm;
use bounce::passes::gbuffer::AlbedoFormat;
use bounce::passes::indirect::{Fallback, IndirectSettings, InterpTest, Visibility};
use bounce::renderer::{FrameImages, Settings, View};
use bounce::scene::default::*;
use bounce::scene::Scene;
use glam::Vec3;
use std::sync::OnceLock;

const SIZE: u32 = 128;

/// The renderer before the techniques beyond the thesis: every technique off (the full-gather fallback too).
fn thesis_model(view: View) -> Settings {
    Settings {
        width: SIZE,
        height: SIZE,
        shadow_map_size: 256,
        view,
        ..Settings::default().without_techniques()
    }
}

/// The default scene's ground truth at SIZE², 512 samples per pixel (indirect noise about
/// 5 %), traced once for all tests of this file.
fn ground_truth() -> &'static GroundTruth {
    static GT: OnceLock<GroundTruth> = OnceLock::new();
    GT.get_or_init(|| {
        groundtruth::render(
            &Scene::default_scene(),
            SIZE,
            SIZE,
            &GtParams {
                spp: 512,
                seed: 7,
                filter: PixelFilter::Center,
            },
            false,
        )
    })
}

fn frame(s: &Settings) -> FrameImages {
    let ctx = gpu();
    render(&ctx, &Scene::default_scene(), s, 1)
        .expect("render")
        .images
}

/// Relative RMSE of the indirect irradiance against the ground truth's, and the ratio of
/// their means (over geometry pixels).
fn irradiance_error(s: &Settings) -> (f64, f64) {
    let gt = ground_truth();
    let img = frame(&Settings {
        view: View::Indirect,
        ..s.clone()
    });
    assert_eq!(non_finite(&img.hdr), 0);
    let e = compare(&rgb(&img.hdr), &rgb(&gt.irradiance), 3, Some(&gt.mask)).unwrap();
    let sum = |v: &[f32]| {
        v.chunks_exact(4)
            .zip(&gt.mask)
            .filter(|(_, &m)| m)
            .map(|(p, _)| (p[0] + p[1] + p[2]) as f64)
            .sum::<f64>()
    };
    (e.rel_rmse, sum(&img.hdr) / sum(&gt.irradiance))
}

#[test]
fn visibility_removes_the_leak_through_the_boxes() {
    let off = thesis_model(View::Indirect);
    let with = |visibility| Settings {
        indirect: IndirectSettings {
            visibility,
            ..off.indirect.clone()
        },
        ..off.clone()
    };
    let (e_off, m_off) = irradiance_error(&off);
    let (e_rsm, m_rsm) = irradiance_error(&with(Visibility::Rsm));
    let (e_both, m_both) = irradiance_error(&with(Visibility::RsmCamera));
    eprintln!(
        "indirect vs ground truth: off {e_off:.4} (light ×{m_off:.3}), rsm {e_rsm:.4} \
         (×{m_rsm:.3}), rsm-camera {e_both:.4} (×{m_both:.3})"
    );
    // Measured at 128², RSM 256, 200 samples: off 0.272 (×1.158), rsm 0.343 (×0.893),
    // rsm-camera 0.222 (×1.004). Without visibility the room gets 16 % too much light;
    // the RSM test alone removes the leak and more (air hidden from the light counts as
    // inside an object), the camera's agreement brings the mean back to the truth.
    assert!(m_off > 1.08, "the thesis model leaks: ×{m_off}");
    assert!(m_rsm < m_off, "rsm removes light: ×{m_rsm} vs ×{m_off}");
    assert!((m_both - 1.0).abs() < 0.06, "rsm-camera: ×{m_both}");
    assert!(e_both < 0.85 * e_off, "rsm-camera {e_both} vs off {e_off}");
    assert!(e_both < e_rsm, "rsm-camera {e_both} vs rsm {e_rsm}");
}

#[test]
fn rotation_and_denoise_cut_the_sampling_error_without_bias() {
    let base = thesis_model(View::Indirect);
    let with = |rotate, denoise| Settings {
        indirect: IndirectSettings {
            rotate,
            denoise,
            ..base.indirect.clone()
        },
        ..base.clone()
    };
    let (e0, m0) = irradiance_error(&base);
    let (e_den, _) = irradiance_error(&with(false, true));
    let (e_rot, m_rot) = irradiance_error(&with(true, false));
    let (e_both, m_both) = irradiance_error(&with(true, true));
    eprintln!(
        "indirect vs ground truth: fixed pattern {e0:.4} (×{m0:.4}), denoised {e_den:.4}, \
         rotated {e_rot:.4} (×{m_rot:.4}), rotated + denoised {e_both:.4} (×{m_both:.4})"
    );
    // The rotation and the stratum jitter keep the estimator unbiased: the image's mean
    // light stays within 2 % of the fixed pattern's.
    assert!(
        (m_rot / m0 - 1.0).abs() < 0.02,
        "rotation moved the mean: {m_rot} vs {m0}"
    );
    assert!(
        (m_both / m0 - 1.0).abs() < 0.03,
        "denoise moved the mean: {m_both} vs {m0}"
    );
    // Measured at 128² (thesis model, 16×16 low-res samples): fixed 0.273, denoised 0.261,
    // rotated 0.295, rotated + denoised 0.288. The rotation alone turns the fixed
    // pattern's smooth, structured error (blocks, streaks) into sample-to-sample noise
    // that the bilinear interpolation does not average, so its RMSE rises; the denoise
    // takes part of it back. With visibility at 256² the pair is the lowest of the four
    // (fixed 0.161, denoised 0.142, rotated 0.169, rotated + denoised 0.135: `bounce
    // compare` against a 512-spp ground truth). The denoise lowers the error either way.
    assert!(e_den < e0, "denoised {e_den} vs fixed {e0}");
    assert!(
        e_both < e_rot,
        "rotated + denoised {e_both} vs rotated {e_rot}"
    );
    assert!(
        e_both < regression_bound(0.288),
        "rotated + denoised {e_both}"
    );

    // Noise on a flat wall: the back wall's upper middle (no crease within 0.3 m). The
    // pixel-to-pixel variation of the low-res samples (as shown by --view indirect-lowres)
    // falls with the denoise; with the rotation alone it is what makes the blotches.
    let lowres = |s: &Settings| {
        frame(&Settings {
            view: View::IndirectLowres,
            ..s.clone()
        })
    };
    let scene = Scene::default_scene();
    let px = |p: Vec3| bounce::renderer::project_to_pixel(&scene, SIZE, SIZE, p).unwrap();
    let (lo, hi) = (
        px(Vec3::new(-0.5, 1.7, ROOM_MIN.z)),
        px(Vec3::new(0.5, 1.3, ROOM_MIN.z)),
    );
    let roughness = |img: &FrameImages| {
        // Mean |difference| of horizontally adjacent low-res samples (8 pixels apart,
        // sampled at their blocks' centres) over the wall patch, relative to its mean.
        let (mut d, mut m) = (0.0f64, 0.0f64);
        let cell = |v: f32| (v / 8.0).floor() * 8.0 + 4.0;
        let mut y = cell(lo.1);
        while y <= hi.1 {
            let mut x = cell(lo.0);
            while x + 8.0 <= hi.0 {
                let a = luminance(window_mean(img, x, y, 0)) as f64;
                let b = luminance(window_mean(img, x + 8.0, y, 0)) as f64;
                d += (a - b).abs();
                m += a;
                x += 8.0;
            }
            y += 8.0;
        }
        assert!(m > 0.0, "the wall patch is empty");
        d / m
    };
    let r_rot = roughness(&lowres(&with(true, false)));
    let r_den = roughness(&lowres(&with(true, true)));
    eprintln!("back wall roughness: rotated {r_rot:.4}, denoised {r_den:.4}");
    assert!(r_den < 0.5 * r_rot, "denoise: {r_den} vs {r_rot}");
}

#[test]
fn the_plane_test_lowers_the_indirect_error_and_creases_still_fall_back() {
    let base = Settings {
        indirect: IndirectSettings {
            rotate: true,
            denoise: true,
            ..thesis_model(View::Indirect).indirect
        },
        ..thesis_model(View::Indirect)
    };
    let plane = Settings {
        indirect: IndirectSettings {
            interp_test: InterpTest::Plane,
            ..base.indirect.clone()
        },
        ..base.clone()
    };
    let (e_dist, _) = irradiance_error(&base);
    let (e_plane, _) = irradiance_error(&plane);
    eprintln!("indirect vs ground truth: distance test {e_dist:.4}, plane test {e_plane:.4}");
    // Measured at 128² (rotated, denoised, no visibility): 0.289 (distance) and 0.275
    // (plane). A pixel-difference streak metric on the left wall (seen at a grazing
    // angle) did not separate the two at this size (0.0075 vs 0.0129, the ground truth's
    // own noise 0.088), so only the error is asserted here; the images are in docs/.
    assert!(e_plane < e_dist, "plane {e_plane} vs distance {e_dist}");
    // Creases still fall back (PLANE_MIN_WEIGHT): the fallback still serves pixels.
    let ctx = gpu();
    let mut r = bounce::renderer::Renderer::new(&ctx, &Scene::default_scene(), plane).unwrap();
    r.render_frame(&ctx, false).unwrap();
    let fb = r.fallback_stats().unwrap();
    eprintln!("plane test fallback: {fb:?}");
    // Measured 18.8 % of the pixels at 128² (16×16 low-res samples: every crease is a
    // wide band); 3.9 % at 256² (`bounce render --width 256 --height 256`).
    assert!(fb.pixels > 0 && fb.fraction < 0.25, "{fb:?}");
}

/// The hierarchical fallback (the default: 2×2 blocks, then each remaining pixel's gather
/// averaged with its neighbours') against the thesis' full gather at every failed pixel,
/// every other default on: fewer gathers, and no more indirect error.
#[test]
fn the_hierarchical_fallback_is_no_less_accurate_than_the_full_gather() {
    let hier = Settings {
        width: SIZE,
        height: SIZE,
        shadow_map_size: 256,
        view: View::Indirect,
        ..Settings::default()
    };
    assert_eq!(hier.indirect.fallback, Fallback::Hierarchical);
    let mut gather = hier.clone();
    gather.indirect.fallback = Fallback::Gather;
    let (e_h, m_h) = irradiance_error(&hier);
    let (e_g, m_g) = irradiance_error(&gather);
    eprintln!(
        "indirect vs ground truth: hierarchical fallback {e_h:.4} (×{m_h:.3}), full gather \
         {e_g:.4} (×{m_g:.3})"
    );
    // Measured at 128²: 0.2028 (×0.983) against 0.2067 (×0.985); at 256² on six scenes
    // 0.2-3.1 points lower (docs/results.md, run E).
    assert!(e_h <= e_g, "hierarchical {e_h} vs gather {e_g}");
    assert!((m_h - m_g).abs() < 0.01, "means ×{m_h} vs ×{m_g}");
}

/// The default at SIZE², the indirect view, RSM 256 (the fallback tests' base).
fn fallback_base() -> Settings {
    Settings {
        width: SIZE,
        height: SIZE,
        shadow_map_size: 256,
        view: View::Indirect,
        ..Settings::default()
    }
}

/// Pixels that failed the interpolation under `s`, and how many pixels of `s`'s indirect
/// image `other`'s changes (the fallback switches must change those and no others).
fn fallback_and_changed(s: &Settings, other: &Settings) -> (usize, usize) {
    // The GPU lock is held only for this block (frame() takes it again).
    let failed = {
        let ctx = gpu();
        let mut r =
            bounce::renderer::Renderer::new(&ctx, &Scene::default_scene(), s.clone()).unwrap();
        r.render_frame(&ctx, false).unwrap();
        r.fallback_stats().unwrap().pixels as usize
    };
    let (a, b) = (frame(s), frame(other));
    assert_eq!(non_finite(&b.hdr), 0);
    let changed = a
        .hdr
        .chunks_exact(4)
        .zip(b.hdr.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    (failed, changed)
}

/// `--fallback-samples`: the fallback's own pattern changes the fallback's pixels and no
/// other (the low-res gather keeps its pattern), the same count as `--rsm-samples` is the
/// default bit for bit, and fewer samples there cost indirect error against the ground
/// truth (measured at 256² on six scenes: docs/results.md, "The fallback's samples").
#[test]
fn fallback_samples_change_only_the_fallbacks_pixels() {
    let base = fallback_base();
    let with = |n: u32| {
        let mut s = base.clone();
        s.indirect.fallback_samples = n;
        s
    };
    assert_eq!(
        frame(&with(base.indirect.samples)).hdr,
        frame(&base).hdr,
        "--fallback-samples = --rsm-samples is the default"
    );
    let (failed, differ) = fallback_and_changed(&base, &with(25));
    eprintln!("fallback samples 25: {differ} pixels differ, {failed} failed the interpolation");
    // Measured at 128²: 3085 pixels differ, all 3085 that failed the interpolation.
    assert!(
        differ > 0 && differ <= failed,
        "{differ} pixels differ, {failed} failed"
    );
    let (e_base, _) = irradiance_error(&base);
    let (e_few, _) = irradiance_error(&with(25));
    eprintln!("indirect vs ground truth: fallback samples 200 {e_base:.4}, 25 {e_few:.4}");
    // Measured at 128²: 0.2028 (200) against 0.2632 (25).
    assert!(
        e_few > e_base,
        "25 fallback samples {e_few} vs 200 {e_base}"
    );
}

/// `--fallback-window W`: the fallback gathers sum the (2W + 1)² texels around the
/// receiver's projection exactly and sample only outside them. Only the fallback's pixels
/// change, the indirect error against the ground truth drops (run G: up to 1.2 points at
/// 256²), and the guards hold where the window meets the map's border or the receiver
/// lies outside the spot's frustum (the corner view of the guards test below, W = 8).
#[test]
fn the_fallback_window_changes_only_the_fallback_and_lowers_the_error() {
    let base = fallback_base();
    let mut window = base.clone();
    window.indirect.fallback_window = 6;
    let (failed, differ) = fallback_and_changed(&base, &window);
    eprintln!("fallback window 6: {differ} pixels differ, {failed} failed the interpolation");
    // Measured at 128²: 882 pixels differ of the 3085 that failed (the rest see no light
    // within the window).
    assert!(
        differ > 0 && differ <= failed,
        "{differ} pixels differ, {failed} failed"
    );
    let (e_base, m_base) = irradiance_error(&base);
    let (e_w, m_w) = irradiance_error(&window);
    eprintln!("indirect vs ground truth: no window {e_base:.4} (×{m_base:.3}), W = 6 {e_w:.4} (×{m_w:.3})");
    // Measured at 128²: 0.2028 (×0.983) without the window, 0.1971 (×0.984) with W = 6.
    assert!(e_w < e_base, "window {e_w} vs none {e_base}");
    assert!(
        (m_w - m_base).abs() < 0.01,
        "means ×{m_w} vs ×{m_base}: no bias"
    );
    let mut scene = Scene::default_scene();
    scene.camera.eye = Vec3::new(ROOM_MIN.x + 0.02, 1.95, 0.8);
    scene.camera.target = Vec3::new(ROOM_MAX.x, 0.2, -1.0);
    let s = Settings {
        width: 96,
        height: 96,
        shadow_map_size: 128,
        view: View::Indirect,
        indirect: IndirectSettings {
            fallback_window: bounce::passes::indirect::MAX_FALLBACK_WINDOW,
            ..IndirectSettings::default()
        },
        ..Settings::default()
    };
    let ctx = gpu();
    let img = render(&ctx, &scene, &s, 1).unwrap().images;
    assert_eq!(non_finite(&img.hdr), 0);
    assert_not_blank(&img, "corner view, fallback window 8");
}

#[test]
fn albedo_precision_of_the_dark_channels() {
    // The red wall's albedo is (0.63, 0.065, 0.05): its green and blue channels are the
    // darkest values of the built-in scene. UNORM8 rounds them to 17/255 and 13/255
    // (+2.6 %, +2.0 %); sRGB8 and f16 keep them within 0.5 %.
    let scene = Scene::default_scene();
    let p = Vec3::new(ROOM_MIN.x, 1.0, -0.5);
    for (fmt, bound_ok) in [
        (AlbedoFormat::Unorm, false),
        (AlbedoFormat::Srgb, true),
        (AlbedoFormat::F16, true),
    ] {
        let img = frame(&Settings {
            albedo: fmt,
            ..thesis_model(View::Albedo)
        });
        let a = world_mean(&scene, &img, p, 1);
        let rel = Vec3::new(
            (a.y - RED.y).abs() / RED.y,
            (a.z - RED.z).abs() / RED.z,
            (a.x - RED.x).abs() / RED.x,
        );
        eprintln!("{fmt:?}: red wall albedo {a}, relative error (g, b, r) {rel}");
        if bound_ok {
            assert!(rel.max_element() < 0.005, "{fmt:?}: {rel}");
        } else {
            assert!(
                rel.x > 0.015 && rel.y > 0.015,
                "UNORM rounds the dark channels: {rel}"
            );
        }
    }
}

#[test]
fn ao_on_the_ambient_term_only() {
    // With no ambient term the AO darkens nothing: SSAO is skipped (and the image equals
    // the one without SSAO).
    let plan = bounce::renderer::frame_plan(&Settings {
        ao_term: AoTerm::Ambient,
        ambient: 0.0,
        ..thesis_model(View::Final)
    });
    let ssao = plan.iter().find(|p| p.decl.name == "ssao").unwrap();
    assert_eq!(
        ssao.status.reason(),
        Some("AO darkens only the ambient term (--ao-on ambient), which is 0")
    );
    let s = |ao_term, ambient, ssao_on| {
        let mut s = Settings {
            ao_term,
            ambient,
            ..thesis_model(View::Final)
        };
        s.ssao.enabled = ssao_on;
        s
    };
    let skipped = frame(&s(AoTerm::Ambient, 0.0, true));
    let no_ssao = frame(&s(AoTerm::All, 0.0, false));
    assert_eq!(skipped.hdr, no_ssao.hdr, "no ambient: AO changes nothing");

    // With an ambient term: all ≤ ambient-only everywhere (the AO ≤ 1 now spares the
    // indirect term), and strictly less in the creases, where AO < 1.
    let all = frame(&s(AoTerm::All, 0.2, true));
    let amb = frame(&s(AoTerm::Ambient, 0.2, true));
    let worse = all
        .hdr
        .iter()
        .zip(&amb.hdr)
        .filter(|(a, b)| **a > **b + 1e-5)
        .count();
    assert_eq!(worse, 0, "AO on everything is never brighter");
    let scene = Scene::default_scene();
    // The floor at the tall box's foot, on the camera side.
    let crease = Vec3::new(TALL_BOX_CENTER.x + 0.05, 0.01, TALL_BOX_CENTER.z + 0.33);
    let (a, b) = (
        luminance(world_mean(&scene, &all, crease, 1)),
        luminance(world_mean(&scene, &amb, crease, 1)),
    );
    eprintln!("crease at the tall box: AO on all {a:.4}, on ambient {b:.4}");
    assert!(
        a < 0.97 * b,
        "AO darkens the indirect term only with --ao-on all"
    );
}

#[test]
fn guards_of_the_new_techniques_stay_finite_at_grazing_and_near_views() {
    // The camera inside the room's corner, close to two walls seen edge-on: the plane
    // test's 1/cos (clamped at cos 0.25), the denoise's spacing guard and the visibility
    // march's outside-the-map guard (segments leaving the spot's frustum) all act.
    let mut scene = Scene::default_scene();
    scene.camera.eye = Vec3::new(ROOM_MIN.x + 0.02, 1.95, 0.8);
    scene.camera.target = Vec3::new(ROOM_MAX.x, 0.2, -1.0);
    let ctx = gpu();
    for view in [View::Indirect, View::Final] {
        let s = Settings {
            view,
            ..sized(96, 96, 128)
        };
        let img = render(&ctx, &scene, &s, 1).unwrap().images;
        assert_eq!(non_finite(&img.hdr), 0, "{view:?}");
        assert_not_blank(&img, &format!("{view:?}"));
    }
}

/// The exact model (`bounce reference indirect`) with pixel-light visibility: every texel
/// runs the march too, and llvmpipe's loop limit counts those iterations, so the exact
/// model's bands shrink by the march's steps (`Indirect::exact_indirect`). Without that
/// the sum silently lost most texels above RSM 128²: at 64², RSM 256, its mean irradiance
/// was 0.090 against the gather's 0.174 (0.167 at RSM 128, where it still fitted).
#[test]
fn the_exact_model_with_visibility_sums_every_texel() {
    // Measured with RSM 128: the gather's mean 0.935 of the exact model's (6.5 % low).
    exact_with_visibility_against_the_gather(128, regression_bound(0.065));
}

#[test]
#[ignore = "long tier: RSM 256"]
fn the_exact_model_with_visibility_sums_every_texel_at_256() {
    exact_with_visibility_against_the_gather(256, 0.08);
}

/// The exact model with visibility (every texel marched) at 64² and an `rsm`² RSM: the
/// default gather's mean irradiance within `tol` of it, every value finite.
fn exact_with_visibility_against_the_gather(rsm: u32, tol: f64) {
    let ctx = gpu();
    let s = sized(64, 64, rsm);
    assert_ne!(s.indirect.visibility, Visibility::Off);
    let pair =
        bounce::app::indirect_pair(&ctx, &Scene::default_scene(), &s, 32, |_, _| {}).unwrap();
    let mean = |v: &[f32]| {
        let (sum, n) = v
            .chunks_exact(4)
            .zip(&pair.mask)
            .filter(|(_, &m)| m)
            .fold((0.0f64, 0usize), |(s, n), (p, _)| (s + p[0] as f64, n + 1));
        sum / n as f64
    };
    let (sampled, exact) = (mean(&pair.sampled), mean(&pair.exact));
    eprintln!("mean irradiance with visibility: gather {sampled:.4}, exact {exact:.4}");
    assert!(
        (sampled / exact - 1.0).abs() < tol,
        "gather {sampled} vs exact {exact}"
    );
    assert_eq!(non_finite(&pair.exact), 0);
}
