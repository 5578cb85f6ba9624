//! One-bounce indirect light (thesis §3.2-3.4) against exact answers: colour bleeding,
//! an analytic point-to-patch form factor, RSM-resolution independence, the sampled +
//! interpolated result against the exact model, the fallback, and the singular cases.

use crate::common::*;
use bounce::app::{indirect_pair, render, rgb};
use bounce::eval::compare::compare;
use bounce::passes::indirect::{Fallback, IndirectSettings};
use bounce::renderer::{light_frustum_half_angle, project_to_pixel, Settings, View};
use bounce::scene::default::*;
use bounce::scene::{Camera, Light, LightKind, Material, Scene, Submesh, Vertex};
use glam::{Vec3, Vec4Swizzles};

use crate::common::thesis_settings as settings;

#[test]
fn colour_bleeding_from_the_red_and_green_walls() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let s = Settings {
        view: View::Indirect,
        ..settings(256, 256, 512)
    };
    let img = render(&ctx, &scene, &s, 1).unwrap().images;
    // White floor 10 cm from each coloured wall, in front of the boxes.
    let near_red = world_mean(&scene, &img, Vec3::new(ROOM_MIN.x + 0.1, 1e-3, 0.6), 2);
    let near_green = world_mean(&scene, &img, Vec3::new(ROOM_MAX.x - 0.1, 1e-3, 0.6), 2);
    eprintln!("indirect irradiance: near red wall {near_red}, near green wall {near_green}");
    assert!(
        near_red.x > 1.5 * near_red.y,
        "near the red wall: {near_red}"
    );
    assert!(
        near_green.y > 1.5 * near_green.x,
        "near the green wall: {near_green}"
    );
}

/// Two-triangle quad with corners a, b, c, d (counter-clockwise seen from `n`).
fn quad(v: &mut Vec<Vertex>, i: &mut Vec<u32>, corners: [Vec3; 4], n: Vec3) {
    let base = v.len() as u32;
    for c in corners {
        v.push(Vertex {
            pos: c.into(),
            normal: n.into(),
            uv: [0.0, 0.0],
        });
    }
    i.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// Irradiance at a point from a uniformly emitting parallel square (side 2a, centred below
/// at height h, offset (ox, oz)): exitance × the point-to-rectangle form factor, summed
/// from the standard corner formula for the four rectangles meeting under the point.
fn patch_form_factor(a: f64, h: f64, ox: f64, oz: f64) -> f64 {
    // F for a point at height h above a corner of a w×l rectangle.
    let corner = |w: f64, l: f64| {
        let (x, y) = (w / h, l / h);
        let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
        (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
    };
    // Signed rectangles: [x0, x1] × [z0, z1] relative to the point.
    let (x0, x1, z0, z1) = (-a - ox, a - ox, -a - oz, a - oz);
    let f = |x: f64, z: f64| corner(x.abs(), z.abs()) * x.signum() * z.signum();
    f(x1, z1) - f(x0, z1) - f(x1, z0) + f(x0, z0)
}

#[test]
fn exact_model_matches_the_analytic_patch_form_factor() {
    let ctx = gpu();
    // A 4 cm white square on the floor, lit from 0.3 m above by a narrow spot; a large
    // ceiling 0.6 m above it (behind the light, so neither lit nor in the RSM) receives.
    let (half, light_h, ceiling_h, albedo, intensity) = (0.02f32, 0.3f32, 0.6f32, 0.8f32, 2.0f32);
    let mut v = Vec::new();
    let mut i = Vec::new();
    quad(
        &mut v,
        &mut i,
        [
            Vec3::new(-half, 0.0, half),
            Vec3::new(half, 0.0, half),
            Vec3::new(half, 0.0, -half),
            Vec3::new(-half, 0.0, -half),
        ],
        Vec3::Y,
    );
    let c = 3.0;
    quad(
        &mut v,
        &mut i,
        [
            Vec3::new(-c, ceiling_h, -c),
            Vec3::new(c, ceiling_h, -c),
            Vec3::new(c, ceiling_h, c),
            Vec3::new(-c, ceiling_h, c),
        ],
        Vec3::NEG_Y,
    );
    let sub = |name: &str, first, material| Submesh {
        name: name.into(),
        first_index: first,
        index_count: 6,
        material,
        bounds_min: Vec3::splat(-c),
        bounds_max: Vec3::splat(c),
    };
    let scene = Scene {
        name: "patch".into(),
        vertices: v,
        indices: i,
        submeshes: vec![sub("patch", 0, 0), sub("ceiling", 6, 1)],
        materials: vec![
            Material {
                name: "patch".into(),
                albedo: Vec3::splat(albedo),
                texture: None,
            },
            Material {
                name: "ceiling".into(),
                albedo: Vec3::splat(0.5),
                texture: None,
            },
        ],
        textures: vec![],
        camera: Camera {
            eye: Vec3::new(0.0, 0.05, 0.0),
            target: Vec3::new(0.0, ceiling_h, 0.0),
            up: Vec3::NEG_Z,
            fov_y_deg: 90.0,
            near: 0.01,
            far: 10.0,
        },
        lights: vec![Light {
            position: Vec3::new(0.0, light_h, 0.0),
            kind: LightKind::Spot {
                direction: Vec3::NEG_Y,
                inner_deg: 14.0,
                outer_deg: 15.0,
            },
            intensity,
            color: Vec3::ONE,
        }],
        keyframes: Default::default(),
    };
    // Exitance of the patch: albedo · I · cos³ / h² (spot = 1 inside the inner cone; the
    // patch spans ±5.4°, so cos³ varies < 1.3 % across it — the numeric integral below
    // includes it, the closed form uses the centre value, and both must agree within 1 %).
    let exitance = |x: f64, z: f64| {
        let d2 = x * x + z * z + (light_h as f64).powi(2);
        let cos = light_h as f64 / d2.sqrt();
        albedo as f64 * intensity as f64 * cos / d2
    };
    // The comparison is at each test pixel's own ceiling point, so the image size only
    // sets which points those are: 32² keeps the exact model's cost down.
    let size = 32;
    let mut errors = Vec::new();
    for rsm in [32u32, 256] {
        let pair = indirect_pair(&ctx, &scene, &settings(size, size, rsm), 16, |_, _| {}).unwrap();
        let mut worst: f64 = 0.0;
        for (px, pz) in [(0.0f32, 0.0f32), (0.15, 0.0), (0.1, 0.2), (-0.3, 0.1)] {
            let p = Vec3::new(px, ceiling_h, pz);
            let (x, y) = project_to_pixel(&scene, size, size, p).unwrap();
            let (xi, yi) = (x as u32, y as u32);
            // The pixel centre's own ceiling point (unproject the pixel centre).
            let ndc = glam::Vec2::new(
                (xi as f32 + 0.5) / size as f32 * 2.0 - 1.0,
                (yi as f32 + 0.5) / size as f32 * 2.0 - 1.0,
            );
            let inv = bounce::renderer::camera_view_proj(&scene, size, size).inverse();
            let a = inv * glam::Vec4::new(ndc.x, ndc.y, 0.0, 1.0);
            let b = inv * glam::Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
            let (a, b) = (a.xyz() / a.w, b.xyz() / b.w);
            let t = (ceiling_h - a.y) / (b.y - a.y);
            let q = a + (b - a) * t;
            // Numeric integral of exitance × point-to-patch kernel (200² cells) and the
            // closed form with the centre exitance, which must agree with each other.
            let n = 200;
            let mut numeric = 0.0f64;
            let h = ceiling_h as f64;
            for j in 0..n {
                for k in 0..n {
                    let x = -half as f64 + (j as f64 + 0.5) / n as f64 * 2.0 * half as f64;
                    let z = -half as f64 + (k as f64 + 0.5) / n as f64 * 2.0 * half as f64;
                    let d2 = (x - q.x as f64).powi(2) + (z - q.z as f64).powi(2) + h * h;
                    let cos2 = h * h / d2;
                    let da = (2.0 * half as f64 / n as f64).powi(2);
                    numeric += exitance(x, z) * cos2 / (std::f64::consts::PI * d2) * da;
                }
            }
            let closed = exitance(0.0, 0.0)
                * patch_form_factor(half as f64, h, -(q.x as f64), -(q.z as f64));
            assert!(
                (numeric - closed).abs() / closed < 0.01,
                "numeric {numeric} vs closed {closed}"
            );
            let got = pair.exact[4 * (yi * size + xi) as usize] as f64;
            let rel = (got - closed).abs() / closed;
            eprintln!("RSM {rsm}: ceiling {q}: exact model {got:.6}, analytic {numeric:.6} (closed form {closed:.6}), rel. error {rel:.4}");
            worst = worst.max(rel);
        }
        errors.push(worst);
    }
    // Measured 1.10 % at every test point. (2.87 % for a while: llvmpipe's loop limit cut
    // the exact model's bands once the visibility march was compiled into the texel sum,
    // even with visibility off; Indirect::exact now counts it.)
    assert!(
        errors[1] < 0.02,
        "RSM 256: worst relative error {}",
        errors[1]
    );
    assert!(
        errors[1] < errors[0],
        "error does not shrink with RSM resolution: {errors:?}"
    );
}

/// Distance from `p` to the nearest surface of the default scene other than the one `p`
/// lies on (room planes and the two boxes): how close the pixel is to a crease.
fn crease_distance(p: Vec3) -> f32 {
    let mut d = f32::INFINITY;
    let planes = [
        p.y - ROOM_MIN.y,
        ROOM_MAX.y - p.y,
        p.x - ROOM_MIN.x,
        ROOM_MAX.x - p.x,
        p.z - ROOM_MIN.z,
    ];
    for v in planes {
        if v.abs() > 2e-3 {
            d = d.min(v.abs());
        }
    }
    for b in default_boxes() {
        let inv = glam::Mat3::from_rotation_y(-b.yaw_deg.to_radians());
        let l = inv * (p - b.center);
        let q = (l.abs() - b.size * 0.5).max(Vec3::ZERO);
        let outside = q.length();
        if outside > 2e-3 {
            d = d.min(outside);
        }
    }
    d
}

#[test]
fn exact_model_is_independent_of_rsm_resolution() {
    // Measured at 32², RSM 64 against 256: 3.79 % over all geometry, 2.15 % away from
    // creases (texels of ~10 cm on the floor, so "away" is 20 cm). Regression bounds on
    // those.
    exact_model_across_rsm_sizes(
        &Scene::default_scene(),
        32,
        [64, 256],
        0.2,
        [regression_bound(0.0379), regression_bound(0.0215)],
    );
}

#[test]
fn a_suns_exact_model_is_independent_of_rsm_resolution() {
    // The same room under a directional light (scenes/room-sun.toml): orthographic texels
    // of one size, whose footprints' corner rays are parallel (indirect_common.glsl,
    // footprint_corner). Measured at 32², RSM 64 against 256: 9.25 % over all geometry,
    // 2.50 % away from creases (the spot: 3.79 %, 2.15 %). The sun lights more creases than
    // the spot (the floor's edges along the red wall and the boxes), and there a texel of
    // the coarser map straddling the crease puts its flux on one surface. (With the point
    // form at every texel instead of the near-field footprints: 10.3 % and 2.49 %.)
    let scene = bounce::scene::load_scene_file(&scenes_dir().join("room-sun.toml"), &assets_dir())
        .expect("room-sun");
    exact_model_across_rsm_sizes(
        &scene,
        32,
        [64, 256],
        0.2,
        [regression_bound(0.0925), regression_bound(0.0250)],
    );
}

#[test]
#[ignore = "long tier: RSM 128 against 512"]
fn exact_model_is_independent_of_rsm_resolution_at_128_and_512() {
    // Measured: 2.61 % over all geometry, 1.39 % away from creases (with the point form
    // alone at every texel: 4.99 % and 1.39 %, the difference all crease pixels, where a
    // texel-sized pixel light sits next to the receiver; the near-field footprint in
    // indirect_common.glsl removes it). NEAR_FIELD_K = 4, 16, 36 gave 2.61, 2.55, 2.53 %.
    // What is left is texels straddling a crease (their flux sits on one surface). The
    // all-geometry figure also guards the footprint's on-the-plane tolerance: without it
    // the tall box's faces received light from their own texels (15.8 %).
    // (5.59 % for a while: the loop limit of Indirect::exact, see above.)
    exact_model_across_rsm_sizes(&Scene::default_scene(), 64, [128, 512], 0.1, [0.03, 0.03]);
}

/// The exact model at `size`² with the two RSM sizes `rsm`: the mean irradiance (total
/// power) within 1 %, and the per-pixel relative RMSE below `bounds` over all geometry
/// and more than `away` (m) from creases, where a texel-sized pixel light next to the
/// receiver dominates (two texels of the coarser map on the floor).
fn exact_model_across_rsm_sizes(
    scene: &Scene,
    size: u32,
    rsm: [u32; 2],
    away: f32,
    bounds: [f64; 2],
) {
    let ctx = gpu();
    let a = indirect_pair(&ctx, scene, &settings(size, size, rsm[0]), 32, |_, _| {}).unwrap();
    let b = indirect_pair(&ctx, scene, &settings(size, size, rsm[1]), 32, |_, _| {}).unwrap();
    let all = compare(&rgb(&a.exact), &rgb(&b.exact), 3, Some(&b.mask)).unwrap();
    // Away from creases: more than two RSM-128 texels (≈ 5 cm each on the floor) from
    // another surface, where a texel-sized pixel light next to the receiver dominates.
    let pos = render(
        &ctx,
        scene,
        &Settings {
            view: View::Position,
            ..settings(size, size, rsm[0])
        },
        1,
    )
    .unwrap()
    .images;
    let away_mask: Vec<bool> = pos
        .hdr
        .chunks_exact(4)
        .zip(&b.mask)
        .map(|(p, &m)| m && crease_distance(Vec3::new(p[0], p[1], p[2])) > away)
        .collect();
    let bulk = compare(&rgb(&a.exact), &rgb(&b.exact), 3, Some(&away_mask)).unwrap();
    eprintln!(
        "RSM {} vs {}, all geometry: {all}\nRSM {} vs {}, > {away} m from creases ({} px): {bulk}",
        rsm[0], rsm[1], rsm[0], rsm[1], bulk.pixels
    );
    // The mean irradiance (total power) agrees closely everywhere.
    let (ma, mb) = (mean_red(&a.exact, &b.mask), mean_red(&b.exact, &b.mask));
    assert!((ma - mb).abs() / mb < 0.01, "mean irradiance {ma} vs {mb}");
    assert!(bulk.rel_rmse < bounds[1], "away from creases: {bulk}");
    assert!(all.rel_rmse < bounds[0], "all geometry: {all}");
}

/// The thesis' gather (Eq. 3 samples, 1/8 resolution, interpolation and the full-gather
/// fallback, unbiased weights, r_max = 1) against the exact model at `size`² with an
/// `rsm`² RSM, at 200 and 400 samples (`bounds`: regression bounds on the errors measured
/// there); and the hierarchical fallback (the default) with the same gather, which may
/// not be worse than 1 %.
fn sampled_vs_exact(size: u32, rsm: u32, bounds: [f64; 2]) {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let variants: Vec<Settings> = [200u32, 400]
        .iter()
        .flat_map(|&samples| {
            let s = Settings {
                indirect: IndirectSettings {
                    samples,
                    ..IndirectSettings::default().without_techniques()
                },
                ..settings(size, size, rsm)
            };
            let mut h = s.clone();
            h.indirect.fallback = Fallback::Hierarchical;
            [s, h]
        })
        .collect();
    let (pair, rest) = exact_and_sampled(&ctx, &scene, &variants);
    let images: Vec<&[f32]> = std::iter::once(pair.sampled.as_slice())
        .chain(rest.iter().map(|v| v.as_slice()))
        .collect();
    for (k, (samples, bound)) in [(200u32, bounds[0]), (400, bounds[1])]
        .into_iter()
        .enumerate()
    {
        let (gather, hier) = (images[2 * k], images[2 * k + 1]);
        assert_eq!(non_finite(gather) + non_finite(hier), 0);
        let e = rel_vs_exact(gather, &pair);
        let eh = rel_vs_exact(hier, &pair);
        eprintln!(
            "{size}², RSM {rsm}, {samples} samples vs exact: full-gather fallback {e:.4}, \
             hierarchical {eh:.4}"
        );
        assert!(e < bound, "{samples} samples: rel. RMSE {e} ≥ {bound}");
        assert!(eh <= 1.01 * e, "hierarchical {eh} vs gather {e}");
    }
}

#[test]
fn sampled_and_interpolated_against_the_exact_model() {
    // Measured at 64×64, RSM 128 (8×8 gathers): relative RMSE 0.2143 at 200 samples and
    // 0.2079 at 400; the hierarchy 0.2146 and 0.2084.
    sampled_vs_exact(
        64,
        128,
        [regression_bound(0.2143), regression_bound(0.2079)],
    );
}

#[test]
#[ignore = "long tier: 128², RSM 256"]
fn sampled_and_interpolated_against_the_exact_model_at_128() {
    // Measured at 128×128, RSM 256, 1/8 resolution (16×16 gathers), unbiased weights,
    // r_max = 1: relative RMSE 0.192 at 200 samples and 0.172 at 400 (0.194 and 0.172
    // before the near-field footprint); the hierarchy 0.1908 and 0.1718 (against 0.1917
    // and 0.1719 with the full gather).
    sampled_vs_exact(128, 256, [regression_bound(0.192), regression_bound(0.172)]);
}

#[test]
fn fallback_fraction_and_skipped_fallback() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let with = |fallback| {
        let mut s = settings(256, 256, 256);
        s.indirect.fallback = fallback;
        s
    };
    let mut r = bounce::renderer::Renderer::new(&ctx, &scene, with(Fallback::Gather)).unwrap();
    r.render_frame(&ctx, false).unwrap();
    let fb = r.fallback_stats().unwrap();
    drop(r);
    eprintln!("default scene fallback (gather): {fb:?}");
    assert!(fb.fraction < 0.10 && fb.pixels > 0, "{fb:?}");
    assert_eq!(
        fb.invocations, fb.pixels,
        "every failed pixel gathered exactly once"
    );
    assert_eq!((fb.full_gathers, fb.block_gathers), (fb.pixels, [0, 0]));

    // The hierarchical fallback (the default): the same failed pixels, served by fewer
    // gathers, and none of them full: level 1's 1×1 blocks gather every pixel level 0
    // left. Measured at 256²: 2247 failed pixels, 825 + 619 block gathers (64 %), 0 full.
    let mut r =
        bounce::renderer::Renderer::new(&ctx, &scene, with(Fallback::Hierarchical)).unwrap();
    r.render_frame(&ctx, false).unwrap();
    let h = r.fallback_stats().unwrap();
    drop(r);
    eprintln!("default scene fallback (hierarchical): {h:?}");
    assert_eq!(h.pixels, fb.pixels, "the 1/8 interpolation is the same");
    let gathers = h.block_gathers[0] + h.block_gathers[1] + h.full_gathers;
    assert!(
        h.block_gathers[0] > 0 && 5 * gathers < 4 * h.pixels,
        "{h:?}"
    );
    assert!(h.block_gathers[1] > 0 && h.full_gathers == 0, "{h:?}");
    assert_eq!(
        h.invocations, h.full_gathers,
        "full gathers counted once each"
    );

    // Looking straight at the upper back wall: every pixel interpolates, and the
    // indirect dispatch runs zero workgroups (no fallback invocation at all).
    let mut wall = scene.clone();
    wall.camera.eye = Vec3::new(0.5, 1.6, 0.0);
    wall.camera.target = Vec3::new(0.5, 1.6, -1.0);
    wall.camera.fov_y_deg = 30.0;
    let mut r = bounce::renderer::Renderer::new(&ctx, &wall, settings(256, 256, 256)).unwrap();
    r.render_frame(&ctx, false).unwrap();
    let fb = r.fallback_stats().unwrap();
    drop(r);
    eprintln!("wall view fallback: {fb:?}");
    assert_eq!((fb.pixels, fb.invocations), (0, 0));
}

#[test]
fn receivers_at_pixel_lights_and_empty_texels_stay_finite() {
    let ctx = gpu();
    // The camera is the light: same position, direction, frustum and resolution as the
    // RSM, so every lit pixel's position equals its RSM texel's position (|x − x_p| = 0),
    // and the map's border texels see no geometry (zero flux, zero area). Guards provoked
    // (indirect_common.glsl): |d| = 0 and flux.a = 0 in vpl_irradiance and near_correction;
    // in the near-field footprint, receivers on the emitter's plane (every neighbouring
    // texel of the same surface, within the f32 tolerance) and clipped corners on the
    // receiver's plane; where a wall is seen edge-on, corner rays at grazing angles
    // (FOOTPRINT_MIN_COS) can occur too.
    let mut scene = Scene::default_scene();
    let light = scene.lights[0].clone();
    let LightKind::Spot {
        direction,
        outer_deg,
        ..
    } = light.kind
    else {
        unreachable!("the default light is a spot light")
    };
    scene.camera.eye = light.position;
    scene.camera.target = light.position + direction;
    scene.camera.up = Vec3::Y;
    scene.camera.fov_y_deg = 2.0 * light_frustum_half_angle(outer_deg).to_degrees();
    let size = 64;
    let pair = indirect_pair(&ctx, &scene, &settings(size, size, size), 16, |_, _| {}).unwrap();
    assert_eq!(non_finite(&pair.exact), 0, "exact model");
    assert_eq!(non_finite(&pair.sampled), 0, "sampled");
    assert!(pair.exact.iter().chain(&pair.sampled).all(|&v| v >= 0.0));
    let lit = pair.mask.iter().filter(|&&m| m).count();
    assert!(
        lit > size as usize * size as usize / 2,
        "the view should be mostly geometry"
    );
    drop(ctx);
    grazing_footprints_stay_finite(96);
}

#[test]
#[ignore = "long tier: 192²"]
fn grazing_footprints_stay_finite_at_192() {
    grazing_footprints_stay_finite(192);
}

fn grazing_footprints_stay_finite(size: u32) {
    let ctx = gpu();

    // Grazing footprints: a spot light 1 cm above the floor, shining along it at the back
    // wall, so the floor next to the wall is lit at a cosine of ~0.005. Receivers on the
    // wall just above the floor have those floor texels as near texels, whose corner rays
    // meet the floor's plane below FOOTPRINT_MIN_COS: the footprint is unusable and the
    // texel is summed as a point. The exact model counts every corner ray the guard
    // rejects (indirect_common.glsl, COUNT_GUARDS): asserted > 0, so the branch ran.
    let mut scene = Scene::default_scene();
    scene.lights[0].position = Vec3::new(0.0, 0.01, 0.9);
    scene.lights[0].kind = LightKind::Spot {
        direction: Vec3::NEG_Z,
        inner_deg: 25.0,
        outer_deg: 30.0,
    };
    let pair = indirect_pair(&ctx, &scene, &settings(size, size, 128), 32, |_, _| {}).unwrap();
    eprintln!(
        "{size}²: grazing footprint corner rays rejected: {}",
        pair.footprint_grazing
    );
    assert!(
        pair.footprint_grazing > 0,
        "the FOOTPRINT_MIN_COS guard never ran"
    );
    assert_eq!(non_finite(&pair.exact), 0, "exact model, grazing");
    assert_eq!(non_finite(&pair.sampled), 0, "sampled, grazing");
    assert!(pair.exact.iter().chain(&pair.sampled).all(|&v| v >= 0.0));
}
