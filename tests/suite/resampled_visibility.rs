//! Resampled visibility (`--visibility-samples K`, shaders/indirect_resample.glsl): K
//! visibility tests per receiver, of samples drawn by their unshadowed irradiance, stand
//! for the every-sample gather without bias; the setting does nothing without
//! visibility; a receiver none of whose samples has light gets 0, not 0 / 0.

use crate::common::*;
use bounce::passes::indirect::Visibility;
use bounce::renderer::{Renderer, Settings, View};
use bounce::scene::Scene;

fn settings(k: u32) -> Settings {
    let mut s = Settings {
        view: View::Indirect,
        cache_light: true,
        ..sized(64, 64, 128)
    };
    s.indirect.accumulate = 16;
    s.indirect.visibility_samples = k;
    s
}

/// The indirect irradiance (RGBA) of frames 1 and 16 of a still camera.
fn frames_1_and_16(scene: &Scene, s: Settings) -> (Vec<f32>, Vec<f32>) {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx, scene, s).unwrap();
    let mut first = Vec::new();
    for n in 1..=16 {
        r.render_frame(&ctx, true).unwrap();
        if n == 1 {
            first = r.read_images().unwrap().hdr;
        }
    }
    (first, r.read_images().unwrap().hdr)
}

/// Two tests per receiver against every sample tested, on the default room at 64² (RSM
/// 128, 200 samples, `--accumulate 16`, the same patterns each frame for both): frame 1
/// is noisier than the every-sample gather, and 16 frames average that noise away, so
/// the difference falls by more than half and the mean stays within 1 %: no bias, only
/// variance. A biased estimate (the P / K factor off, or a kept sample's visibility
/// applied to the sum) would keep its difference as the frames add up.
#[test]
fn two_tests_per_receiver_converge_to_the_every_sample_gather() {
    let scene = Scene::default_scene();
    let (every_1, every_16) = frames_1_and_16(&scene, settings(0));
    let (two_1, two_16) = frames_1_and_16(&scene, settings(2));
    assert_eq!(non_finite(&two_1) + non_finite(&two_16), 0);
    let (d1, m1) = against_on_geometry(&two_1, &every_1);
    let (d16, m16) = against_on_geometry(&two_16, &every_16);
    eprintln!(
        "K = 2 against every sample: frame 1 {:.2} % (mean {m1:.4}), frame 16 {:.2} % (mean {m16:.4})",
        100.0 * d1,
        100.0 * d16
    );
    assert!(d1 > 0.01, "K = 2 is the every-sample gather: {d1}");
    assert!(d16 < 0.5 * d1, "no convergence: {d1} -> {d16}");
    assert!((m16 - 1.0).abs() < 0.01, "biased: mean ratio {m16}");
}

/// Without visibility the setting's lane is 0: the image is the every-sample one, bit
/// for bit.
#[test]
fn without_visibility_the_setting_changes_nothing() {
    let scene = Scene::default_scene();
    let off = |k| {
        let mut s = settings(k);
        s.indirect.accumulate = 0;
        s.indirect.visibility = Visibility::Off;
        s
    };
    let ctx = gpu();
    let image = |s: Settings| bounce::app::render(&ctx, &scene, &s, 1).unwrap().images.hdr;
    assert!(image(off(0)) == image(off(4)));
}

/// Guard: a spot straight above a bare floor lights only the floor, so every receiver
/// (on the floor) sees every pixel light edge-on (n_p.(x - x_p) = 0): no sample has p >
/// 0, the reservoirs keep nothing and P = 0. The estimate is 0, finite, as the
/// every-sample gather's; dividing by the kept sample's p would be 0 / 0.
#[test]
fn receivers_without_light_get_zero_not_nan() {
    let scene = edge_on_floor_scene();
    let ctx = gpu();
    for k in [0, 4] {
        let mut s = settings(k);
        s.indirect.accumulate = 0;
        let img = bounce::app::render(&ctx, &scene, &s, 1).unwrap().images;
        assert_finite_and_unlit(&img.hdr, 64 * 64, &format!("K = {k}"));
    }
}
