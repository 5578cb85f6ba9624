//! Temporal reuse of the visibility reservoirs (`--reservoir-history H`,
//! shaders/indirect_reservoirs.glsl): each low-res sample's reservoirs take in the ones its
//! surface point had in the previous frame. It acts from the second frame on, changes
//! nothing when off, is deterministic, stays near the every-sample gather it stands for (a
//! measured bias: the reuse is not unbiased), and a receiver without light gets 0, never
//! NaN, with nothing kept.

use crate::common::*;
use bounce::renderer::{Renderer, Settings, View};
use bounce::scene::Scene;

fn settings(k: u32, history: u32) -> Settings {
    let mut s = Settings {
        view: View::Indirect,
        cache_light: true,
        ..sized(64, 64, 128)
    };
    s.indirect.accumulate = 16;
    s.indirect.visibility_samples = k;
    s.indirect.reservoir_history = history;
    s
}

/// The indirect irradiance (RGBA) of frames 1, 2 and `last` of a still camera.
fn frames(scene: &Scene, s: Settings, last: usize) -> [Vec<f32>; 3] {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx, scene, s).unwrap();
    let mut out: [Vec<f32>; 3] = Default::default();
    for n in 1..=last {
        r.render_frame(&ctx, true).unwrap();
        match n {
            1 => out[0] = r.read_images().unwrap().hdr,
            2 => out[1] = r.read_images().unwrap().hdr,
            _ => {}
        }
    }
    out[2] = r.read_images().unwrap().hdr;
    out
}

/// On the default room at 64² (RSM 128, 200 samples, `--accumulate 16`, one resampled
/// test per receiver): the first frame has no history, so it is the frame without reuse
/// bit for bit; from the second frame on the reservoirs are reused (the images differ),
/// and after 16 frames the image is within the measured bounds of the every-sample
/// gather. Measured (2026-12-25): 8.3 % and a mean 2.0 % low with H = 8, against 6.5 %
/// and +0.1 % without reuse: the bias of reusing reservoirs across the receivers of a
/// moving low-res grid (shaders/indirect_reservoirs.glsl; 3.1 % low before the
/// normalization counted only the frames that could have drawn the kept sample).
#[test]
fn the_reuse_acts_from_the_second_frame_and_stays_near_the_every_sample_gather() {
    let scene = Scene::default_scene();
    let every = frames(&scene, settings(0, 0), 16);
    let one = frames(&scene, settings(1, 0), 16);
    let reused = frames(&scene, settings(1, 8), 16);
    assert!(one[0] == reused[0], "frame 1 has no history to reuse");
    assert!(one[1] != reused[1], "frame 2 reused nothing");
    assert_eq!(non_finite(&reused[2]), 0);
    let (d0, m0) = against_on_geometry(&one[2], &every[2]);
    let (d, m) = against_on_geometry(&reused[2], &every[2]);
    eprintln!(
        "frame 16 against every sample: K = 1 {:.2} % (mean {m0:.4}), with H = 8 {:.2} % (mean {m:.4})",
        100.0 * d0,
        100.0 * d
    );
    assert!(d < 0.15, "{d}");
    assert!((m - 1.0).abs() < 0.06, "mean ratio {m}");
}

/// Off (H = 0), or without accumulation (no history geometry: the setting does not act),
/// the image is the one without the setting, bit for bit; and two renderers with the
/// reuse on give the same frames (deterministic per seed).
#[test]
fn off_it_changes_nothing_and_on_it_is_deterministic() {
    let scene = Scene::default_scene();
    let mut still = settings(2, 0);
    still.indirect.accumulate = 0;
    let mut still_h = settings(2, 8);
    still_h.indirect.accumulate = 0;
    {
        let ctx = gpu();
        let image = |s: &Settings| bounce::app::render(&ctx, &scene, s, 3).unwrap().images.hdr;
        assert!(image(&still) == image(&still_h));
    }
    let a = frames(&scene, settings(2, 8), 4);
    let b = frames(&scene, settings(2, 8), 4);
    assert!(a[2] == b[2], "two runs of the reuse differ");
}

/// Guard: a spot straight above a bare floor lights only the floor edge-on, so no sample
/// has light (p = 0): every reservoir keeps nothing (RESERVOIR_NONE), none is reused, and
/// the estimate stays 0, never 0 / 0, over frames that reuse.
#[test]
fn receivers_without_light_get_zero_not_nan() {
    let f = frames(&edge_on_floor_scene(), settings(2, 8), 4);
    for (i, img) in f.iter().enumerate() {
        assert_finite_and_unlit(img, 64 * 64, &format!("image {i}"));
    }
}

/// A --reservoir-history beyond its range, and an RSM larger than a kept texel can name,
/// are refused with the limit in the message.
#[test]
fn out_of_range_settings_are_refused_with_the_limit() {
    let mut s = settings(1, 65);
    let e = s.indirect.validate().unwrap_err();
    assert!(
        e.contains("reservoir history = 65 is outside 0..=64"),
        "{e}"
    );
    s.indirect.reservoir_history = 8;
    s.shadow_map_size = 16384;
    let ctx = gpu();
    let e = match Renderer::new(&ctx, &Scene::default_scene(), s) {
        Ok(_) => panic!("a 16384² RSM with --reservoir-history was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("up to 8192²"), "{e}");
}
