//! Tone mapping touches only the display image: the HDR image is bit-identical for every
//! `--tonemap`, and the display image equals the host copy of the curve
//! (`Tonemap::apply` then sRGB) applied to the HDR image, within one 8-bit step.

use crate::common::*;
use bounce::output::{to_srgb8_tonemapped, Tonemap};
use bounce::renderer::Settings;
use bounce::scene::Scene;

/// Pixels of the display image `ldr` (RGBA8) with a channel at 255.
fn clipped_pixels(ldr: &[u8]) -> usize {
    ldr.chunks_exact(4)
        .filter(|p| p[..3].contains(&255))
        .count()
}

#[test]
fn tonemap_changes_only_the_display_image_and_matches_the_host_curve() {
    let _g = device_lock();
    let ctx = context();
    let scene = Scene::default_scene();
    let run = |tonemap: Tonemap| {
        let s = Settings {
            width: 48,
            height: 48,
            exposure: 4.0,
            tonemap,
            ..Settings::default()
        };
        bounce::app::render(&ctx, &scene, &s, 1).unwrap().images
    };
    let none = run(Tonemap::None);
    // At exposure 4 the lit floor clips without tone mapping.
    let clipped = clipped_pixels(&none.ldr);
    assert!(
        clipped > 48 * 48 / 20,
        "only {clipped} clipped pixels at exposure 4"
    );
    for t in [Tonemap::None, Tonemap::Reinhard, Tonemap::Aces] {
        let img = run(t);
        assert!(img.hdr == none.hdr, "{t:?}: the HDR image changed");
        let host = to_srgb8_tonemapped(&img.hdr, 4.0, t);
        let worst = host
            .iter()
            .zip(&img.ldr)
            .map(|(a, b)| (*a as i32 - *b as i32).abs())
            .max()
            .unwrap();
        assert!(
            worst <= 1,
            "{t:?}: display image differs from the host curve by {worst}"
        );
        if t != Tonemap::None {
            let c = clipped_pixels(&img.ldr);
            assert!(
                c < clipped / 4,
                "{t:?}: still {c} clipped pixels (none: {clipped})"
            );
        }
    }
    assert_eq!(ctx.validation_message_count(), 0);
}
