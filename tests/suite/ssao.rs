//! SSAO (thesis §3.1) on the built-in scene: open floor unoccluded, corners and box bases
//! occluded, no halo behind a box with the bilateral blur, scale invariance, finite values.

use crate::common::*;
use bounce::app::render;
use bounce::passes::ssao::{AoResolution, Blur, BlurKernel, SsaoSettings};
use bounce::renderer::{project_to_pixel, Settings, View};
use bounce::scene::default::*;
use bounce::scene::Scene;
use glam::{Mat3, Vec3};

fn settings(size: u32, view: View, blur: Blur, radius: Option<f32>) -> Settings {
    Settings {
        width: size,
        height: size,
        view,
        ssao: SsaoSettings {
            blur,
            radius,
            ..SsaoSettings::default()
        },
        ..Settings::default()
    }
}

/// AO (red channel of the AO view) for every pixel.
fn ao_image(ctx: &bounce::gpu::Context, scene: &Scene, s: &Settings) -> (Vec<f32>, u32) {
    let img = render(ctx, scene, s, 1).expect("render").images;
    (img.hdr.chunks_exact(4).map(|p| p[0]).collect(), img.width)
}

fn ao_at(scene: &Scene, ao: &[f32], size: u32, p: Vec3, r: i32) -> f32 {
    let (x, y) = project_to_pixel(scene, size, size, p).expect("in front");
    let (cx, cy) = (x as i32, y as i32);
    let mut sum = 0.0;
    let mut n = 0.0;
    for dy in -r..=r {
        for dx in -r..=r {
            sum += ao[((cy + dy) as u32 * size + (cx + dx) as u32) as usize];
            n += 1.0;
        }
    }
    sum / n
}

/// A floor point `gap` in front of the short box's +z face (box-local), at its middle.
fn short_box_base(gap: f32) -> Vec3 {
    let rot = Mat3::from_rotation_y(SHORT_BOX_YAW_DEG.to_radians());
    let local = Vec3::new(0.0, -SHORT_BOX_SIZE.y * 0.5, SHORT_BOX_SIZE.z * 0.5 + gap);
    let p = SHORT_BOX_CENTER + rot * local;
    Vec3::new(p.x, 1e-3, p.z)
}

#[test]
fn open_floor_corners_and_box_bases() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let size = 256;
    let (ao, _) = ao_image(
        &ctx,
        &scene,
        &settings(size, View::Ao, Blur::Bilateral, None),
    );
    let open = ao_at(&scene, &ao, size, Vec3::new(-0.35, 1e-3, 0.6), 2);
    let corner_left = ao_at(
        &scene,
        &ao,
        size,
        Vec3::new(ROOM_MIN.x + 0.03, 1e-3, 0.5),
        1,
    );
    let corner_right = ao_at(
        &scene,
        &ao,
        size,
        Vec3::new(ROOM_MAX.x - 0.03, 1e-3, 0.5),
        1,
    );
    let base = ao_at(&scene, &ao, size, short_box_base(0.03), 1);
    eprintln!("open floor {open:.3}, left corner {corner_left:.3}, right corner {corner_right:.3}, short box base {base:.3}");
    assert!(open >= 0.9, "open floor AO {open}");
    // Margin: corners and box bases at least 0.15 below the open floor.
    for (name, v) in [
        ("left corner", corner_left),
        ("right corner", corner_right),
        ("box base", base),
    ] {
        assert!(
            v <= open - 0.15,
            "{name} AO {v} not clearly below open floor {open}"
        );
    }
}

#[test]
fn no_halo_on_the_back_wall_behind_the_short_box() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let size = 256;
    // Find the first back-wall pixel above the short box's silhouette in the column of
    // the box's centre, using the world-position view.
    let pos = render(
        &ctx,
        &scene,
        &settings(size, View::Position, Blur::Bilateral, None),
        1,
    )
    .unwrap()
    .images;
    let (cx, cy) = project_to_pixel(&scene, size, size, SHORT_BOX_CENTER + Vec3::Y * 0.29).unwrap();
    let (cx, mut y) = (cx as u32, cy as u32);
    let z_at = |y: u32| pos.hdr[4 * (y * size + cx) as usize + 2];
    while y > 0 && z_at(y) > ROOM_MIN.z + 1e-3 {
        y -= 1;
    }
    assert!(y > 10, "no back wall above the short box");
    let halo_y = y - 2; // two pixels above the silhouette, on the wall
    let open_y = halo_y - 40; // the same wall higher up, far from any box
    let mut images = Vec::new();
    for blur in [Blur::Bilateral, Blur::Box] {
        let (ao, _) = ao_image(&ctx, &scene, &settings(size, View::Ao, blur, None));
        let at = |y: u32| ao[(y * size + cx) as usize];
        let (halo, open) = (at(halo_y), at(open_y));
        eprintln!("{blur:?}: wall behind box {halo:.3}, open wall {open:.3} (column {cx}, rows {halo_y}/{open_y})");
        // Neither blur shows a halo here (measured 1.000 vs 1.000 for both): the SSAO
        // range check already removed the box as an occluder of the wall, so there is
        // nothing for a blur to smear. Asserted for both.
        assert!(
            (halo - open).abs() <= 0.05,
            "{blur:?} halo: {halo} vs open wall {open}"
        );
        images.push(ao);
    }
    // The box blur is a different filter: it mixes AO across depth edges, which the
    // bilateral blur does not (else the comparison above compared one filter with itself).
    let (bilateral, boxed) = (&images[0], &images[1]);
    let max_diff = bilateral
        .iter()
        .zip(boxed)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    let differing = bilateral
        .iter()
        .zip(boxed)
        .filter(|(a, b)| (*a - *b).abs() > 0.02)
        .count();
    eprintln!(
        "box vs bilateral: max |difference| {max_diff:.3}, {differing} pixels differ by > 0.02"
    );
    assert!(
        max_diff > 0.05 && differing > 100,
        "box {max_diff} / {differing}"
    );
}

#[test]
fn scale_invariance_by_100() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let size = 128;
    let r = 0.3;
    let (a, _) = ao_image(
        &ctx,
        &scene,
        &settings(size, View::Ao, Blur::Bilateral, Some(r)),
    );
    let big = scene.scaled(100.0);
    let (b, _) = ao_image(
        &ctx,
        &big,
        &settings(size, View::Ao, Blur::Bilateral, Some(r * 100.0)),
    );
    let mad: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32;
    eprintln!("mean |AO(1) - AO(100)| = {mad:.5}");
    assert!(mad < 0.01, "mean absolute difference {mad}");
}

#[test]
fn ao_is_finite_everywhere_and_one_on_background() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let size = 96; // not a multiple of the 8×8 workgroup or the 4×4 noise tile: border paths
    for view in [View::AoRaw, View::Ao] {
        for blur in [Blur::Box, Blur::Bilateral] {
            let s = Settings {
                width: size + 5,
                height: size,
                ..settings(size, view, blur, None)
            };
            let img = render(&ctx, &scene, &s, 1).unwrap().images;
            let ao: Vec<f32> = img.hdr.chunks_exact(4).map(|p| p[0]).collect();
            assert_eq!(non_finite(&ao), 0);
            assert!(
                ao.iter().all(|v| (0.0..=1.0).contains(v)),
                "{view:?} {blur:?} out of [0,1]"
            );
            // The top-left corner looks past the room: background, AO exactly 1.
            assert_eq!(ao[0], 1.0);
        }
    }
}

#[test]
fn ssao_against_the_ray_traced_reference() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let size = 128;
    let s = settings(size, View::Ao, Blur::Bilateral, None);
    let radius = bounce::renderer::ssao_radius(&scene, &s);
    let (ssao, _) = ao_image(&ctx, &scene, &s);
    let params = bounce::eval::reference::ao::AoParams {
        radius,
        rays_per_pixel: 256,
        seed: 1,
    };
    let reference = bounce::eval::reference::ao::reference_ao(&scene, size, size, &params, false);
    // Geometry pixels only (both are exactly 1 on the background).
    let normals = render(
        &ctx,
        &scene,
        &settings(size, View::Normal, Blur::Bilateral, None),
        1,
    )
    .unwrap()
    .images;
    let mask: Vec<bool> = normals
        .hdr
        .chunks_exact(4)
        .map(|p| p[0] * p[0] + p[1] * p[1] + p[2] * p[2] > 0.5)
        .collect();
    let e = bounce::eval::compare::compare(&ssao, &reference, 1, Some(&mask)).unwrap();
    eprintln!("SSAO (16 samples, bilateral, half resolution) vs ray-traced AO at {size}²: {e}");
    // A regression bound on the measured MAE on geometry pixels (lavapipe): 0.0199 with
    // the half-resolution default, 0.0227 at full resolution.
    assert!(e.mae < regression_bound(0.0199), "MAE {}", e.mae);
}

/// The blur kernels against each other, and half-resolution SSAO (the default) against
/// full resolution, against the ray-traced reference at 128² on geometry pixels (the whole
/// default view).
#[test]
fn separable_blur_and_half_resolution_against_the_reference() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let size = 128;
    let with = |blur, kernel, resolution| {
        let mut s = settings(size, View::Ao, blur, None);
        s.ssao.blur_kernel = kernel;
        s.ssao.resolution = resolution;
        s
    };
    let radius = bounce::renderer::ssao_radius(
        &scene,
        &with(Blur::Box, BlurKernel::TwoD, AoResolution::Full),
    );
    let params = bounce::eval::reference::ao::AoParams {
        radius,
        rays_per_pixel: 256,
        seed: 1,
    };
    let reference = bounce::eval::reference::ao::reference_ao(&scene, size, size, &params, false);
    let mae = |ao: &[f32]| bounce::eval::compare::compare(ao, &reference, 1, None).unwrap();
    let max_diff = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    let image = |blur, kernel, res| ao_image(&ctx, &scene, &with(blur, kernel, res)).0;
    // The box blur is separable: rows then columns give the 2D average (up to rounding).
    let box2d = image(Blur::Box, BlurKernel::TwoD, AoResolution::Full);
    let box_sep = image(Blur::Box, BlurKernel::Separable, AoResolution::Full);
    let d = max_diff(&box2d, &box_sep);
    assert!(d < 1e-5, "separable box differs from 2D box by {d}");
    // The bilateral blur's separable approximation: no worse than the 2D kernel (measured
    // MAE 0.019262 for both at 128²; 0.018370 against 0.018380 at 256²).
    let bil2d = image(Blur::Bilateral, BlurKernel::TwoD, AoResolution::Full);
    let bil_sep = image(Blur::Bilateral, BlurKernel::Separable, AoResolution::Full);
    let (e2d, esep) = (mae(&bil2d), mae(&bil_sep));
    eprintln!("bilateral 2D: {e2d}\nbilateral separable: {esep}");
    assert!(
        esep.mae <= e2d.mae * 1.002,
        "separable {} vs 2D {}",
        esep.mae,
        e2d.mae
    );
    // The tiled kernel reads the 2D kernel's taps from shared memory in the same order: the
    // same image, bit for bit, for both blurs (measured: 0 difference; also at half
    // resolution, which no longer runs it). At half resolution every kernel is the tent.
    for blur in [Blur::Box, Blur::Bilateral] {
        let a = image(blur, BlurKernel::TwoD, AoResolution::Full);
        let b = image(blur, BlurKernel::Tiled, AoResolution::Full);
        assert_eq!(max_diff(&a, &b), 0.0, "tiled vs 2D, {blur:?}");
        let half = |k| image(blur, k, AoResolution::Half);
        let h2d = half(BlurKernel::TwoD);
        for k in [BlurKernel::Separable, BlurKernel::Tiled] {
            assert_eq!(max_diff(&h2d, &half(k)), 0.0, "half, {k:?} vs 2D, {blur:?}");
        }
    }
    // Half resolution (the default): the 3x3 tent over blocks plus the edge refinement is
    // more accurate than full resolution (MAE 0.01695 against 0.01926 at 128², 0.01777
    // against 0.01838 at 256²); without the refinement it is less accurate (0.01975), as
    // the 4x4 blur over blocks before it was (0.0237).
    let half = image(Blur::Bilateral, BlurKernel::Tiled, AoResolution::Half);
    let unrefined = image(
        Blur::Bilateral,
        BlurKernel::Tiled,
        AoResolution::HalfUnrefined,
    );
    assert_eq!(non_finite(&half), 0);
    let (eh, eu) = (mae(&half), mae(&unrefined));
    eprintln!("half resolution: {eh}\nhalf resolution, unrefined: {eu}");
    assert!(eh.mae < e2d.mae, "half {} vs full {}", eh.mae, e2d.mae);
    assert!(eh.mae < regression_bound(0.01695), "half: MAE {}", eh.mae);
    assert!(
        eu.mae > eh.mae && eu.mae < regression_bound(0.01975),
        "unrefined {} vs refined {}",
        eu.mae,
        eh.mae
    );
    // Half resolution at an odd size (the last block is partly outside) stays finite and
    // in [0, 1].
    let mut odd = with(Blur::Bilateral, BlurKernel::Tiled, AoResolution::Half);
    odd.width = 97;
    odd.height = 61;
    let (ao, _) = ao_image(&ctx, &scene, &odd);
    assert_eq!(ao.len(), 97 * 61);
    assert!(ao.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
}

/// Half resolution (the default) against the full-resolution 2D blur (the SSAO before issue
/// 15) and the separable one, on the five bench scenes at 128² and 256², against the
/// ray-traced reference (256 rays per pixel, all pixels). Measured MAE (2D / half):
/// default 0.01926 / 0.01695 and 0.01838 / 0.01777, bunny 0.01938 / 0.01714 and
/// 0.01730 / 0.01666, buddha 0.03068 / 0.02796 and 0.02819 / 0.02725, car 0.02609 /
/// 0.02417 and 0.02465 / 0.02398, cornell-box 0.02263 / 0.02162 and 0.02058 / 0.02060
/// (the one tie, within 0.1 %). Without the edge refinement half resolution is worse than
/// full on all but car (e.g. default 0.01975 and 0.01956).
#[test]
fn half_resolution_is_no_less_accurate_on_the_bench_scenes() {
    half_resolution_against_full(&[128]);
}

#[test]
#[ignore = "long tier: 256²"]
fn half_resolution_is_no_less_accurate_on_the_bench_scenes_at_256() {
    half_resolution_against_full(&[256]);
}

fn half_resolution_against_full(sizes: &[u32]) {
    if !assets_dir().exists() {
        return skip("../shared/assets is absent (bunny, buddha, car, cornell-box)");
    }
    assert_eq!(SsaoSettings::default().resolution, AoResolution::Half);
    let ctx = gpu();
    for name in ["default", "bunny", "buddha", "car", "cornell-box"] {
        let scene = bounce::scene::load(name, &assets_dir()).unwrap().scene;
        for &size in sizes {
            let with = |resolution, blur_kernel| Settings {
                width: size,
                height: size,
                view: View::Ao,
                ssao: SsaoSettings {
                    resolution,
                    blur_kernel,
                    ..SsaoSettings::default()
                },
                ..Settings::default()
            };
            let full_2d = with(AoResolution::Full, BlurKernel::TwoD);
            let radius = bounce::renderer::ssao_radius(&scene, &full_2d);
            let params = bounce::eval::reference::ao::AoParams {
                radius,
                rays_per_pixel: 256,
                seed: 1,
            };
            let reference =
                bounce::eval::reference::ao::reference_ao(&scene, size, size, &params, false);
            let mae = |s: &Settings| {
                let (ao, _) = ao_image(&ctx, &scene, s);
                assert_eq!(non_finite(&ao), 0, "{name} {size}²");
                bounce::eval::compare::compare(&ao, &reference, 1, None)
                    .unwrap()
                    .mae
            };
            let e2d = mae(&full_2d);
            let esep = mae(&with(AoResolution::Full, BlurKernel::Separable));
            let ehalf = mae(&with(AoResolution::Half, BlurKernel::Separable));
            eprintln!(
                "{name} {size}²: MAE full 2D {e2d:.5}, full separable {esep:.5}, half {ehalf:.5}"
            );
            assert!(
                ehalf <= e2d * 1.005 && ehalf <= esep * 1.005,
                "{name} {size}²: half {ehalf} against full 2D {e2d}, separable {esep}"
            );
        }
    }
}
