//! Point light (omnidirectional; cube shadow map + cube RSM, six 90° faces) on lavapipe
//! with validation on: the lit room and the tall box's shadow, colour bleeding, the exact
//! model's RSM-resolution independence and the sampled gather (which reaches every cube
//! face) against it, a light inside a closed box, and the numerical
//! guards (face seams, a receiver at the light, exact 90° faces).

use crate::common::*;
use bounce::app::{indirect_pair, render, rgb};
use bounce::eval::compare::compare;
use bounce::renderer::{
    cube_face, cube_face_view_projs, project_to_pixel, Settings, View, CUBE_FACE_AXES,
};
use bounce::scene::default::*;
use bounce::scene::{LightKind, Material, Scene, Submesh, Vertex};
use glam::{Vec3, Vec4Swizzles};

/// The point light of these tests: the middle of the default room, 2 W/sr.
const LIGHT_POS: Vec3 = Vec3::new(0.0, 1.5, 0.0);
const LIGHT_I: f32 = 2.0;

/// The built-in scene with its spot light replaced by the point light.
fn point_scene() -> Scene {
    let mut scene = Scene::default_scene();
    scene.lights[0] = point_light(LIGHT_POS, LIGHT_I);
    assert_eq!(scene.lights[0].kind, LightKind::Point);
    scene
}

// The thesis' model: these tests measure Eq. 1-3 for a point light.
use crate::common::thesis_settings as settings;

fn tall_box() -> Obb {
    default_boxes()[1]
}

/// World position of every pixel (the position view) and its geometry mask.
fn positions(ctx: &bounce::gpu::Context, scene: &Scene, s: &Settings) -> (Vec<Vec3>, Vec<bool>) {
    let img = render(
        ctx,
        scene,
        &Settings {
            view: View::Position,
            ..s.clone()
        },
        1,
    )
    .unwrap()
    .images;
    // Geometry: a non-zero normal (the views' alpha is 1 everywhere).
    let normals = render(
        ctx,
        scene,
        &Settings {
            view: View::Normal,
            ..s.clone()
        },
        1,
    )
    .unwrap()
    .images;
    let p = img
        .hdr
        .chunks_exact(4)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    let m = normals
        .hdr
        .chunks_exact(4)
        .map(|c| Vec3::new(c[0], c[1], c[2]).length() > 0.5)
        .collect();
    (p, m)
}

#[test]
fn room_is_lit_on_every_wall_and_the_tall_box_casts_a_shadow() {
    let ctx = gpu();
    let scene = point_scene();
    let s = settings(256, 256, 256);
    let direct = render_view(&ctx, &scene, &s, View::Direct);
    let final_ = render(&ctx, &scene, &s, 2).unwrap();
    assert_eq!(non_finite(&direct.hdr), 0, "NaN/Inf in the direct light");
    assert_eq!(
        non_finite(&final_.images.hdr),
        0,
        "NaN/Inf in the final image"
    );
    let names: Vec<_> = final_
        .stats
        .passes
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(names[0], "rsm");

    // Every surface of the room is lit at its centre (a spot light leaves the ceiling
    // dark; the point light shines in every direction).
    let boxes = default_boxes();
    let eye = scene.camera.eye;
    let shadowed = |p: Vec3, b: &[Obb]| b.iter().any(|b| b.hits_segment(p, LIGHT_POS));
    let seen = |p: Vec3| !boxes.iter().any(|b| b.hits_segment(p, eye));
    let e = 1e-3;
    // Each surface's centre, or where a box hides it from the camera or the light (the
    // floor's and the back wall's), the visible, unshadowed point nearest to it (5 cm grid).
    let nearest = |c: Vec3, u: Vec3, v: Vec3| {
        (0..41 * 41)
            .map(|k| c + u * (0.05 * (k % 41) as f32 - 1.0) + v * (0.05 * (k / 41) as f32 - 1.0))
            .filter(|&p| seen(p) && !shadowed(p, &boxes))
            .min_by(|a, b| a.distance(c).total_cmp(&b.distance(c)))
            .filter(|p| p.distance(c) < 0.5)
            .unwrap_or_else(|| panic!("no visible lit point within 50 cm of {c}"))
    };
    let centres = [
        ("floor", nearest(Vec3::new(0.0, e, 0.0), Vec3::X, Vec3::Z)),
        (
            "ceiling",
            nearest(Vec3::new(0.0, 2.0 - e, 0.0), Vec3::X, Vec3::Z),
        ),
        (
            "back wall",
            nearest(Vec3::new(0.0, 1.0, -1.0 + e), Vec3::X, Vec3::Y),
        ),
        (
            "left wall",
            nearest(Vec3::new(-1.0 + e, 1.0, 0.0), Vec3::Z, Vec3::Y),
        ),
        (
            "right wall",
            nearest(Vec3::new(1.0 - e, 1.0, 0.0), Vec3::Z, Vec3::Y),
        ),
    ];
    for (name, p) in centres {
        let c = world_mean(&scene, &direct, p, 1);
        eprintln!("{name} centre {p}: direct {c}");
        assert!(luminance(c) > 0.0, "{name} centre {p} is dark: {c}");
    }
    let red = world_mean(&scene, &direct, centres[3].1, 1);
    let green = world_mean(&scene, &direct, centres[4].1, 1);
    assert!(
        red.x > 2.0 * red.y && green.y > 1.5 * green.x,
        "{red} {green}"
    );

    // The tall box's shadow on the floor, away from the light: a floor point the camera
    // sees whose segment to the light passes through the tall box (5 cm margin against the
    // penumbra), and a lit floor point within 25 cm of it.
    let tall = [tall_box()];
    let (p, q) = floor_shadow_pair(e, &|x| shadowed(x, &tall), &|x| !shadowed(x, &boxes), &seen)
        .expect("a visible floor point in the tall box's shadow next to a lit one");
    // Away from the light: the shadow lies on the far side of the box.
    let to_box = (tall_box().center - LIGHT_POS).with_y(0.0);
    assert!((p - LIGHT_POS).with_y(0.0).dot(to_box) > to_box.length_squared());
    let dark = luminance(world_mean(&scene, &direct, p, 1));
    let lit = luminance(world_mean(&scene, &direct, q, 1));
    eprintln!("tall box shadow on the floor at {p}: {dark:.5}, lit floor at {q}: {lit:.5}");
    assert!(lit > 0.01, "lit floor at {q} is dark: {lit}");
    assert!(lit >= 3.0 * dark, "shadowed {p}: {dark}, lit {q}: {lit}");
}

#[test]
fn colour_bleeding_with_the_point_light() {
    let ctx = gpu();
    let scene = point_scene();
    let s = Settings {
        view: View::Indirect,
        ..settings(256, 256, 256)
    };
    let img = render(&ctx, &scene, &s, 1).unwrap().images;
    assert_eq!(non_finite(&img.hdr), 0);
    // White floor 10 cm from each coloured wall, in front of the boxes.
    let near_red = world_mean(&scene, &img, Vec3::new(ROOM_MIN.x + 0.1, 1e-3, 0.6), 2);
    let near_green = world_mean(&scene, &img, Vec3::new(ROOM_MAX.x - 0.1, 1e-3, 0.6), 2);
    let middle = world_mean(
        &scene,
        &img,
        Vec3::new(0.5 * (ROOM_MIN.x + ROOM_MAX.x), 1e-3, 0.6),
        2,
    );
    eprintln!("indirect irradiance: near red wall {near_red}, near green wall {near_green}, middle {middle}");
    // The whole white room lights these points too (the gather reaches every cube face),
    // so the tint is mild: measured red/green 1.18 near the red wall and green/red 1.02
    // near the green wall (the exact model at 96², RSM 6×96²: 1.24 and 1.01; the 1.5x
    // the spot-light test asks for held here only while the gather stayed in the
    // receiver's own cube face and missed most of the white light).
    // Two independent claims, each against the floor's middle (the same distance from
    // both walls): measured red/green 1.178 near the red wall vs 1.077 in the middle (+9 %),
    // green/red 0.983 near the green wall vs 0.929 in the middle (+6 %). Asserted: +5 %
    // and +3 %. (Comparing the two wall points with each other is one inequality, however
    // it is written.)
    let rg = |c: Vec3| c.x / c.y;
    let gr = |c: Vec3| c.y / c.x;
    assert!(rg(near_red) > 1.1, "near the red wall: {near_red}");
    assert!(
        rg(near_red) > 1.05 * rg(middle),
        "near the red wall {near_red} vs the middle {middle}"
    );
    assert!(
        gr(near_green) > 1.03 * gr(middle),
        "near the green wall {near_green} vs the middle {middle}"
    );
}

#[test]
fn exact_model_is_rsm_resolution_independent_and_the_gather_is_close_to_it() {
    // RSM 6×32² against 6×64². Measured: mean irradiance 0.45750 against 0.45587, every
    // face's within 0.7 %.
    let (b, ctx) = exact_model_across_cube_sizes([32, 64]);
    // The gather at 64², RSM 64 per face, against its exact model (the pair `b`).
    // Measured: rel. RMSE 0.186, mean 0.952 of the exact model's (8×8 gathers: the
    // interpolation carries more of the image than at 128², where the mean is 1.006).
    point_gather_vs_exact(&b, regression_bound(0.186), regression_bound(0.0485));
    drop(ctx);
}

#[test]
#[ignore = "long tier: RSM 6×64² against 6×128², the gather at 128²"]
fn exact_model_is_rsm_resolution_independent_and_the_gather_is_close_to_it_at_128() {
    // Measured: mean irradiance 0.45587 against 0.45734.
    let (_, ctx) = exact_model_across_cube_sizes([64, 128]);
    // Sampled (200 samples, 1/8 resolution, interpolation + fallback) against the exact
    // model at 128×128, RSM 128 per face. Measured: rel. RMSE 0.118 against the full exact
    // model, mean 1.006 of it.
    let pair = indirect_pair(
        &ctx,
        &point_scene(),
        &settings(128, 128, 128),
        32,
        |_, _| {},
    )
    .unwrap();
    point_gather_vs_exact(&pair, regression_bound(0.118), 0.05);
}

/// The exact model at 64² with cube maps of the two face sizes `rsm`: the total power
/// (mean irradiance over all geometry) and the mean over the receivers of each cube face
/// (every face with at least 100 pixels, at least 4 faces) agree within 2 %. Returns the
/// finer map's pair and the context.
fn exact_model_across_cube_sizes(rsm: [u32; 2]) -> (bounce::app::IndirectPair, Gpu) {
    let scene = point_scene();
    let size = 64;
    let ctx = gpu();
    // The cube face each pixel's receiver projects into (its major axis from the light).
    let (pos, geo) = positions(&ctx, &scene, &settings(size, size, rsm[0]));
    let face: Vec<usize> = pos.iter().map(|&p| cube_face(p - LIGHT_POS)).collect();
    let a = indirect_pair(&ctx, &scene, &settings(size, size, rsm[0]), 32, |_, _| {}).unwrap();
    let b = indirect_pair(&ctx, &scene, &settings(size, size, rsm[1]), 32, |_, _| {}).unwrap();
    assert_eq!(a.mask, geo);
    assert_eq!(non_finite(&a.exact) + non_finite(&b.exact), 0);
    let (ma, mb) = (mean_red(&a.exact, &b.mask), mean_red(&b.exact, &b.mask));
    eprintln!(
        "exact mean irradiance: RSM 6×{}² {ma:.5}, RSM 6×{}² {mb:.5}",
        rsm[0], rsm[1]
    );
    assert!((ma - mb).abs() / mb < 0.02, "mean irradiance {ma} vs {mb}");
    let mut faces_checked = 0;
    for f in 0..6 {
        let m: Vec<bool> = b
            .mask
            .iter()
            .zip(&face)
            .map(|(&k, &g)| k && g == f)
            .collect();
        let n = m.iter().filter(|&&k| k).count();
        if n < 100 {
            continue;
        }
        faces_checked += 1;
        let (fa, fb) = (mean_red(&a.exact, &m), mean_red(&b.exact, &m));
        eprintln!("  receivers in face {f} ({n} px): {fa:.5} vs {fb:.5}");
        assert!((fa - fb).abs() / fb < 0.02, "face {f}: {fa} vs {fb}");
    }
    assert!(
        faces_checked >= 4,
        "only {faces_checked} faces have receivers"
    );
    let all = compare(&rgb(&a.exact), &rgb(&b.exact), 3, Some(&b.mask)).unwrap();
    eprintln!(
        "exact RSM {} vs {} (per face), per pixel: {all}",
        rsm[0], rsm[1]
    );
    (b, ctx)
}

/// The point light's gather (200 samples, 1/8 resolution, interpolation + fallback)
/// against the exact model of the same frame: rel. RMSE below `bound` (a regression bound
/// on the error measured at that size), the mean within `mean_tol` of the exact model's.
fn point_gather_vs_exact(pair: &bounce::app::IndirectPair, bound: f64, mean_tol: f64) {
    assert_eq!(non_finite(&pair.sampled), 0);
    let e = compare(&rgb(&pair.sampled), &rgb(&pair.exact), 3, Some(&pair.mask)).unwrap();
    let (ms, me) = (
        mean_red(&pair.sampled, &pair.mask),
        mean_red(&pair.exact, &pair.mask),
    );
    eprintln!(
        "point light {}², 200 samples + interpolation vs exact: {e}; mean irradiance: \
         sampled {ms:.5}, exact {me:.5}",
        pair.width
    );
    // The gather lays its pattern on the sphere of directions around the receiver's and
    // fetches from whichever cube face each sample falls in (indirect_common.glsl,
    // gather_point), so it estimates the sum over all six faces (before, centred in the
    // receiver's own face and skipping samples outside it, it measured 0.828 and a mean
    // of 0.196 at 128²: in a closed room a receiver's own face sees mostly its own
    // surface, which sends it nothing, while the walls that light it lie in the other
    // faces).
    assert!(e.rel_rmse < bound, "vs exact: {e}");
    assert!((ms / me - 1.0).abs() < mean_tol, "mean {ms} vs exact {me}");
}

/// Adds a closed axis-aligned box (12 triangles, outward normals, CCW from outside) as
/// its own submesh and material.
fn add_box(scene: &mut Scene, center: Vec3, half: f32, albedo: Vec3) {
    let first = scene.indices.len() as u32;
    for (n, u, v) in bounce::scene::default::BOX_FACES {
        let base = scene.vertices.len() as u32;
        for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            scene.vertices.push(Vertex {
                pos: (center + (n + u * s + v * t) * half).into(),
                normal: n.into(),
                uv: [0.0, 0.0],
            });
        }
        scene
            .indices
            .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    scene.submeshes.push(Submesh {
        name: "closed box".into(),
        first_index: first,
        index_count: 36,
        material: scene.materials.len(),
        bounds_min: center - half,
        bounds_max: center + half,
    });
    scene.materials.push(Material {
        name: "closed box".into(),
        albedo,
        texture: None,
    });
}

/// Pixels of the HDR image `hdr` (RGBA) with any light.
fn lit_pixels(hdr: &[f32]) -> usize {
    hdr.chunks_exact(4)
        .filter(|p| p[0] + p[1] + p[2] > 0.0)
        .count()
}

#[test]
fn point_light_inside_a_closed_box_lights_nothing_outside() {
    let ctx = gpu();
    let mut scene = point_scene();
    add_box(&mut scene, LIGHT_POS, 0.1, WHITE);
    let s = settings(128, 128, 128);
    for view in [
        View::Final,
        View::Direct,
        View::Indirect,
        View::RsmFlux,
        View::Ao,
    ] {
        let img = render(&ctx, &scene, &Settings { view, ..s.clone() }, 1)
            .unwrap()
            .images;
        assert_eq!(non_finite(&img.hdr), 0, "NaN/Inf in {view:?}");
        assert!(img.hdr.iter().all(|&v| v >= 0.0), "negative in {view:?}");
    }
    // Direct light: every pixel black (the room is in the box's shadow on all six faces,
    // across every cube edge, and the box's outside faces away from the light).
    let direct = render_view(&ctx, &scene, &s, View::Direct);
    let lit = lit_pixels(&direct.hdr);
    assert_eq!(
        lit, 0,
        "direct light leaks out of the closed box at {lit} pixels"
    );
    // Without the indirect term (and ambient 0) the final image is black too.
    let no_ind = Settings {
        indirect: bounce::passes::indirect::IndirectSettings {
            enabled: false,
            ..Default::default()
        },
        ..s.clone()
    };
    let img = render(&ctx, &scene, &no_ind, 1).unwrap().images;
    assert!(img.hdr.chunks_exact(4).all(|p| p[0] + p[1] + p[2] == 0.0));
    assert!(img.ldr.chunks_exact(4).all(|p| p[0] + p[1] + p[2] == 0));
    // With it, the RSM's pixel lights (the box's inside) shine through the box: RSM
    // indirect light has no visibility (thesis §3.2, Fig. 3.8). Reported, not asserted.
    let img = render(&ctx, &scene, &s, 1).unwrap().images;
    let leak = lit_pixels(&img.hdr);
    eprintln!(
        "indirect light through the closed box (no RSM visibility): {leak} of {} pixels",
        128 * 128
    );
}

/// Direct radiance of a Lambertian receiver at `x` (normal `n`, albedo `a`) from the
/// unoccluded point light.
fn analytic_direct(x: Vec3, n: Vec3, a: Vec3) -> Vec3 {
    let d = LIGHT_POS - x;
    let d2 = d.length_squared();
    a / std::f32::consts::PI * (LIGHT_I * n.dot(d / d2.sqrt()).max(0.0) / d2)
}

#[test]
fn no_seams_at_cube_face_edges() {
    // Guard (direct_light.frag): the shadow lookup picks the cube face from the
    // normal-offset lookup point, not from the receiver, so the lookup never projects
    // outside its face. Picked from the receiver, the offset carries points next to a
    // cube edge out of their face, and the spot light's "outside the frustum = unlit"
    // rule makes them black (this test then fails with a relative error of 1.0). The left
    // wall crosses the -X / -Y face edge at y = 0.5 and the ceiling the +Y / ±X edges at
    // x = ±0.5: every unoccluded pixel along them must match the analytic direct light
    // (measured: within 0.84 %).
    let scene = point_scene();
    let s = settings(256, 256, 256);
    let ctx = gpu();
    let (pos, geo) = positions(&ctx, &scene, &s);
    let direct = render_view(&ctx, &scene, &s, View::Direct);
    let boxes = default_boxes();
    let mut worst: f32 = 0.0;
    let mut checked = 0;
    let mut edge_pixels = 0;
    for (name, n, albedo, a, b) in [
        (
            "left wall",
            Vec3::X,
            RED,
            Vec3::new(ROOM_MIN.x, 0.1, 0.3),
            Vec3::new(ROOM_MIN.x, 0.9, 0.3),
        ),
        (
            "ceiling",
            Vec3::NEG_Y,
            WHITE,
            Vec3::new(-0.9, ROOM_MAX.y, -0.3),
            Vec3::new(0.9, ROOM_MAX.y, -0.3),
        ),
    ] {
        let (pa, pb) = (
            project_to_pixel(&scene, 256, 256, a).unwrap(),
            project_to_pixel(&scene, 256, 256, b).unwrap(),
        );
        let steps = ((pb.0 - pa.0).abs().max((pb.1 - pa.1).abs()) as usize).max(1);
        for k in 0..=steps {
            let t = k as f32 / steps as f32;
            let (x, y) = (pa.0 + (pb.0 - pa.0) * t, pa.1 + (pb.1 - pa.1) * t);
            let i = y as usize * 256 + x as usize;
            let p = pos[i];
            // The pixel's own receiver: on this surface, unoccluded, away from creases.
            let on = (p - a).dot(n).abs() < 1e-3;
            let crease = [
                p.y - ROOM_MIN.y,
                ROOM_MAX.y - p.y,
                p.x - ROOM_MIN.x,
                ROOM_MAX.x - p.x,
            ]
            .iter()
            .any(|&d| d.abs() > 1e-3 && d.abs() < 0.1);
            if !(geo[i] && on && !crease) || boxes.iter().any(|b| b.hits_segment(p, LIGHT_POS)) {
                continue;
            }
            let got = Vec3::from_slice(&direct.hdr[4 * i..4 * i + 3]);
            let want = analytic_direct(p, n, albedo);
            let rel = (luminance(got) - luminance(want)).abs() / luminance(want);
            let d = (p - LIGHT_POS).abs();
            let mut sorted = [d.x, d.y, d.z];
            sorted.sort_by(|a, b| b.partial_cmp(a).unwrap());
            // Within 2 % of a cube edge (the two largest components nearly equal).
            if sorted[0] - sorted[1] < 0.02 * sorted[0] {
                edge_pixels += 1;
            }
            if rel > worst {
                eprintln!("{name}: pixel ({x:.0}, {y:.0}) at {p}: {got} vs analytic {want}");
            }
            worst = worst.max(rel);
            checked += 1;
        }
    }
    eprintln!(
        "{checked} pixels checked ({edge_pixels} at cube edges): worst relative error {worst:.4}"
    );
    assert!(
        checked > 150 && edge_pixels >= 2,
        "{checked} / {edge_pixels}"
    );
    assert!(worst < 0.02, "direct light off by {worst} (seam?)");
}

#[test]
fn receiver_at_the_point_light_stays_finite() {
    // Guards: a receiver exactly at the light position has no direction from it. The
    // point-light gather (gather_point, indirect_common.glsl) would normalize u = 0 and
    // the near-field window (near_centre) divide by lp.w = 0 in every face; the direct
    // light clamps d² (direct_light.frag); the RSM sees the light's own surface edge-on or
    // closer than the near plane. Put the light exactly at the G-buffer
    // position of a floor pixel (the G-buffer does not depend on the light, so that pixel
    // is then exactly at the light).
    let mut scene = point_scene();
    let s = settings(64, 64, 64);
    let ctx = gpu();
    let (pos, _) = positions(&ctx, &scene, &s);
    let (x, y) = project_to_pixel(&scene, 64, 64, Vec3::new(-0.3, 0.0, 0.75)).unwrap();
    let p = pos[y as usize * 64 + x as usize];
    assert!(p.y.abs() < 1e-6, "not a floor pixel: {p}");
    scene.lights[0].position = p;
    // The case is provoked: that receiver's projection into its face has w = 0 (up to
    // rounding). (Lavapipe's clamp() happens to map the unguarded 0/0 to 0, so on this
    // driver the test stays green without the guard too; GLSL leaves clamp(NaN) undefined.)
    let faces = cube_face_view_projs(&scene, p);
    let w = (faces[cube_face(Vec3::ZERO)] * p.extend(1.0)).w;
    assert!(w.abs() < 1e-6, "w = {w}");
    for view in [
        View::Final,
        View::Direct,
        View::Indirect,
        View::IndirectLowres,
    ] {
        for interpolation in [true, false] {
            let mut s = Settings { view, ..s.clone() };
            s.indirect.interpolation = interpolation;
            let img = render(&ctx, &scene, &s, 1).unwrap().images;
            assert_eq!(non_finite(&img.hdr), 0, "NaN/Inf in {view:?}");
            assert!(img.hdr.iter().all(|&v| v >= 0.0), "negative in {view:?}");
        }
    }
    let pair = indirect_pair(&ctx, &scene, &s, 16, |_, _| {}).unwrap();
    assert_eq!(non_finite(&pair.exact), 0, "exact model");
    assert_eq!(non_finite(&pair.sampled), 0, "sampled");
}

#[test]
fn frame_uniforms_of_point_and_spot_lights() {
    // The std140 offsets themselves: renderer::uniforms::tests (against shared.h).
    let u = bounce::renderer::frame_uniforms(&point_scene(), &settings(64, 64, 32));
    assert_eq!(u.modes.z, bounce::shared::LIGHT_POINT);
    assert_eq!(u.light_layers.x, bounce::shared::CUBE_FACES);
    assert_eq!(
        u.spot_cos[0].w,
        2.0 / 32.0,
        "texel size at distance 1 of a 90° face"
    );
    assert_eq!(
        u.face_view_proj[..6],
        cube_face_view_projs(&point_scene(), LIGHT_POS)
    );
    assert_eq!(
        u.light_info[0],
        glam::UVec4::new(bounce::shared::LIGHT_POINT, 0, 6, 0b111111)
    );
    let spot = bounce::renderer::frame_uniforms(&Scene::default_scene(), &settings(64, 64, 32));
    assert_eq!(spot.modes.z, bounce::shared::LIGHT_SPOT);
    assert_eq!(spot.light_layers.x, 1);
    assert_eq!(spot.face_view_proj[0], spot.light_view_proj);
    // The inverses (texel footprints in the near-field indirect term).
    for (m, inv) in u.face_view_proj.iter().zip(&u.inv_face_view_proj).take(6) {
        assert!((*m * *inv).abs_diff_eq(glam::Mat4::IDENTITY, 1e-4));
    }
    assert!((spot.face_view_proj[0] * spot.inv_face_view_proj[0])
        .abs_diff_eq(glam::Mat4::IDENTITY, 1e-4));
}

#[test]
fn cube_faces_tile_every_direction_exactly() {
    // Guard (renderer::cube_face_view_projs): the faces' frusta are exactly 90° (in f32,
    // 1 / tan(π/4) = 1.0000001 would leave them a hair narrower), so every direction
    // projects inside the face `cube_face` picks for it, with w > 0, and face corners
    // land on ±1. No light is needed beyond its position and the scene bounds.
    let scene = point_scene();
    let faces = cube_face_view_projs(&scene, LIGHT_POS);
    // Deterministic pseudo-random directions (xorshift), plus directions on the cube's
    // edges and corners, where two or three components tie.
    let mut state = 0x9e37_79b9u32;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f32 / u32::MAX as f32 * 2.0 - 1.0
    };
    let mut dirs: Vec<Vec3> = (0..20000).map(|_| Vec3::new(rnd(), rnd(), rnd())).collect();
    for a in [-1.0f32, 1.0] {
        for b in [-1.0f32, 1.0] {
            for c in [-1.0f32, 0.0, 0.5, 1.0] {
                dirs.extend([Vec3::new(a, b, c), Vec3::new(a, c, b), Vec3::new(c, a, b)]);
            }
        }
    }
    for d in dirs {
        if d.length() < 1e-3 {
            continue;
        }
        let face = cube_face(d);
        assert!(d.dot(CUBE_FACE_AXES[face]) > 0.0);
        for dist in [0.1f32, 1.0] {
            let x = LIGHT_POS + d.normalize() * dist;
            let c = faces[face] * x.extend(1.0);
            assert!(c.w > 0.0, "{d}: w = {}", c.w);
            let ndc = c.xyz() / c.w;
            assert!(
                ndc.x.abs() <= 1.0 + 1e-6 && ndc.y.abs() <= 1.0 + 1e-6,
                "{d} projects outside face {face}: {ndc}"
            );
            assert!((0.0..=1.0).contains(&ndc.z), "{d}: depth {}", ndc.z);
        }
    }
    // The corner directions land on the face's corners.
    for (f, &axis) in CUBE_FACE_AXES.iter().enumerate() {
        let k = f / 2;
        let (eb, ec) = (Vec3::AXES[(k + 1) % 3], Vec3::AXES[(k + 2) % 3]);
        for (s, t) in [(1.0f32, 1.0f32), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let c = faces[f] * (LIGHT_POS + axis + eb * s + ec * t).extend(1.0);
            let ndc = c.xyz() / c.w;
            assert!(
                (ndc.x.abs() - 1.0).abs() < 1e-6 && (ndc.y.abs() - 1.0).abs() < 1e-6,
                "face {f}: corner at {ndc}"
            );
        }
    }
}
