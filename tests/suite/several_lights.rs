//! Several lights in one scene: every light's shadow map / RSM layers in one array, direct
//! light summed over the lights, and ONE indirect gather whose samples are spread over the
//! lights in proportion to their RSM flux (shaders/indirect_common.glsl, gather_lights).
//! Direct light against the ground truth: tests/suite/groundtruth.rs.

use crate::common::*;
use bounce::app::{indirect_pair, render, rgb};
use bounce::eval::compare::compare;
use bounce::renderer::{Renderer, View};
use bounce::scene::{Light, LightKind, Scene};
use glam::Vec3;

/// A point light hanging in the right back of the built-in room.
fn point_light() -> Light {
    Light {
        position: Vec3::new(0.55, 1.55, -0.45),
        kind: LightKind::Point,
        intensity: 0.8,
        color: Vec3::new(1.0, 0.85, 0.7),
    }
}

/// A sun through the room's open front, high on the right.
fn sun() -> Light {
    Light {
        position: Vec3::ZERO,
        kind: LightKind::Directional {
            direction: Vec3::new(-0.35, -0.55, -1.0).normalize(),
        },
        intensity: 1.5,
        color: Vec3::ONE,
    }
}

/// The built-in room with `lights` instead of its spot (`None`: keep the spot there).
fn room(lights: &[Option<Light>]) -> Scene {
    let mut s = Scene::default_scene();
    let spot = s.lights[0].clone();
    s.lights = lights
        .iter()
        .map(|l| l.clone().unwrap_or_else(|| spot.clone()))
        .collect();
    s
}

/// Relative RMSE of `a` against `b` (RGB) over every pixel.
fn rel(a: &[f32], b: &[f32]) -> f64 {
    compare(&rgb(a), &rgb(b), 3, None)
        .expect("compare")
        .rel_rmse
}

fn sum(a: &[f32], b: &[f32]) -> Vec<f32> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

fn energy(img: &[f32]) -> f64 {
    img.chunks_exact(4)
        .map(|p| (p[0] + p[1] + p[2]) as f64)
        .sum()
}

/// Direct light is the sum of the lights' own (a spot, a point light's cube faces and a
/// sun in one array), to float rounding; each light alone lights a part of the room.
#[test]
fn direct_light_is_the_sum_of_each_lights() {
    let ctx = gpu();
    let s = sized(64, 64, 128);
    let direct = |lights: &[Option<Light>]| render_view(&ctx, &room(lights), &s, View::Direct).hdr;
    let all = direct(&[None, Some(point_light()), Some(sun())]);
    let parts = [
        direct(&[None]),
        direct(&[Some(point_light())]),
        direct(&[Some(sun())]),
    ];
    for (k, p) in parts.iter().enumerate() {
        assert!(energy(p) > 0.05 * energy(&all), "light {k} alone is dark");
    }
    let summed = sum(&sum(&parts[0], &parts[1]), &parts[2]);
    let e = rel(&all, &summed);
    assert!(
        e < 1e-5,
        "three lights' direct light vs the sum of each: {e:.2e}"
    );
    // Positive control: a light left out is far off.
    let two = sum(&parts[0], &parts[1]);
    assert!(rel(&all, &two) > 0.05);
}

/// The exact model (Eq. 2 over every texel of every light's RSM, visibility against each
/// pixel light's own map) is the sum of the lights' exact models; the one gather over both
/// lights is as close to it as the one-light gathers are to theirs, and its mean is the
/// sum's.
#[test]
fn one_gather_over_two_lights_matches_the_sum_of_their_exact_models() {
    let ctx = gpu();
    let s = sized(48, 48, 64);
    let pair = |lights: &[Option<Light>]| {
        indirect_pair(&ctx, &room(lights), &s, 32, |_, _| {}).expect("indirect pair")
    };
    let both = pair(&[None, Some(point_light())]);
    let spot = pair(&[None]);
    let point = pair(&[Some(point_light())]);
    let exact_sum = sum(&spot.exact, &point.exact);
    let e = rel(&both.exact, &exact_sum);
    assert!(
        e < 1e-4,
        "exact model of two lights vs the sum of each: {e:.2e}"
    );
    let err = |p: &bounce::app::IndirectPair| rel_vs_exact(&p.sampled, p);
    let (e_both, e_spot, e_point) = (err(&both), err(&spot), err(&point));
    println!("gather vs exact: both {e_both:.4}, spot {e_spot:.4}, point {e_point:.4}");
    assert!(
        e_both < 1.3 * e_spot.max(e_point),
        "two lights' one gather {e_both:.4} vs one light's {e_spot:.4} / {e_point:.4}"
    );
    // The one gather's expectation is the sum of the one-light gathers' (each light's
    // samples weighted by 1 / its share of the flux).
    let one_light_sum = energy(&spot.sampled) + energy(&point.sampled);
    let ratio = energy(&both.sampled) / one_light_sum;
    println!(
        "mean of the gather / the one-light gathers' sum: {ratio:.4} (/ the exact sum: {:.4})",
        energy(&both.sampled) / energy(&exact_sum)
    );
    // Measured 0.956 (48², RSM 64): the interpolation and fallback's noise.
    assert!((0.92..1.08).contains(&ratio), "mean ratio {ratio:.4}");
    // Positive control: the spot's gather alone misses the point light's share.
    assert!(energy(&spot.sampled) / energy(&exact_sum) < 0.9);
}

/// A light without flux (zero intensity) beside a lit one renders no layer, the plan's
/// culling names it skipped, and the image is the lit light's alone.
#[test]
fn a_dark_light_beside_a_lit_one_is_skipped() {
    let ctx = gpu();
    let s = sized(48, 48, 64);
    let mut dark = point_light();
    dark.intensity = 0.0;
    let both = room(&[None, Some(dark)]);
    let mut r = Renderer::new(&ctx, &both, s.clone()).expect("renderer");
    r.render_frame(&ctx, true).expect("frame");
    let img = r.read_images().expect("images");
    let alone = render(&ctx, &room(&[None]), &s, 1).expect("render");
    let e = rel(&img.hdr, &alone.images.hdr);
    assert!(e < 1e-5, "a dark light changed the image: {e:.2e}");
    let names: Vec<&str> = r.last_culling().iter().map(|c| c.view.as_str()).collect();
    assert!(
        names
            .iter()
            .filter(|n| n.contains("no flux: skipped"))
            .count()
            == 6,
        "the dark point light's six faces are named skipped: {names:?}"
    );
    assert!(names.contains(&"light 0"), "{names:?}");
}

/// Eight lights, five of them point lights (5 × 6 + 3 = 33 layers), render with every
/// light's light in the image and no validation message; the indirect light's mean stays
/// within the exact model's.
#[test]
fn eight_lights_of_every_kind_render() {
    let ctx = gpu();
    let s = sized(32, 32, 32);
    let mut lights = vec![None, Some(sun())];
    for k in 0..5 {
        let mut p = point_light();
        p.position = Vec3::new(-0.7 + 0.35 * k as f32, 1.5, -0.3 + 0.1 * k as f32);
        p.intensity = 0.2;
        lights.push(Some(p));
    }
    let mut spot2 = Scene::default_scene().lights[0].clone();
    spot2.position.x = -0.5;
    lights.push(Some(spot2));
    let scene = room(&lights);
    assert_eq!(bounce::renderer::light_layers(&scene, &s), 33);
    let p = indirect_pair(&ctx, &scene, &s, 32, |_, _| {}).expect("indirect pair");
    let ratio = energy(&p.sampled) / energy(&p.exact);
    println!(
        "8 lights: gather / exact mean {ratio:.4}, rel {:.4}",
        rel_vs_exact(&p.sampled, &p)
    );
    // Measured 1.066 (32², RSM 32).
    assert!((0.85..1.15).contains(&ratio), "mean ratio {ratio:.4}");
    // Every light lights the room: leaving any one out changes the direct light.
    let all = render_view(&ctx, &scene, &s, View::Direct).hdr;
    for k in 0..8 {
        let mut without = scene.clone();
        without.lights[k].intensity = 0.0;
        let d = render_view(&ctx, &without, &s, View::Direct).hdr;
        assert!(energy(&d) < 0.995 * energy(&all), "light {k} adds nothing");
    }
}
