//! Frames in flight and resizes: the renderer keeps a uniform buffer, a frame set
//! and timestamp queries per slot (`gpu::FRAMES_IN_FLIGHT`), so a frame is recorded while
//! the one before it still runs. Headless, through `gpu::FrameRing` (the window's
//! `Presenter` rotates the same slots): the frames overlap on lavapipe, synchronization
//! validation finds no hazard between them, and the image is the one a single waited
//! frame gives.

use crate::common::*;
use bounce::renderer::frame_plan::PassStatus;
use bounce::renderer::{Renderer, Settings};
use bounce::scene::Scene;

/// A small frame with AO on every term, so that SSAO and its blur run too.
fn settings(width: u32, height: u32) -> Settings {
    Settings {
        width,
        height,
        shadow_map_size: 128,
        ambient: 0.1,
        ao_term: bounce::passes::composite::AoTerm::All,
        ..Settings::default()
    }
}

#[test]
fn frames_in_flight_overlap_without_hazards_and_change_nothing() {
    let ctx = gpu();
    let s = settings(128, 128);
    let scene = Scene::default_scene();
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    let mut ring = ctx.frame_ring().unwrap();
    let frames = 12;
    // Renderer::frame returns the timings of the frame its slot held before; the rest
    // come from remaining_timings once the ring is idle: every frame's, exactly once.
    let mut timings = Vec::new();
    for _ in 0..frames {
        let f = r
            .frame(&ctx, &mut ring, false)
            .unwrap()
            .expect("a ring always makes a frame");
        timings.extend(f.completed);
    }
    ring.wait_all(&ctx).unwrap();
    timings.extend(r.remaining_timings(&ctx).unwrap());
    let overlapped = ring.overlapped_frames();
    eprintln!("{overlapped} of {frames} frames were submitted while the one before still ran");
    assert_eq!(ring.submitted(), frames);
    assert_eq!(timings.len() as u64, frames, "one set of timings per frame");
    // lavapipe runs a submission on its queue thread: recording the next frame takes far
    // less than running this one, so frames do overlap.
    assert!(overlapped >= 1, "no frame overlapped the one before it");
    for t in &timings {
        let names: Vec<&str> = t.iter().map(|p| p.name).collect();
        assert!(
            names.contains(&"gbuffer") && names.contains(&"composite"),
            "{names:?}"
        );
        assert!(t.iter().all(|p| p.ms.is_finite() && p.ms >= 0.0));
    }
    let after = r
        .render_frame(&ctx, true)
        .and_then(|_| r.read_images())
        .unwrap();
    drop((r, ring));
    let mut fresh = Renderer::new(&ctx, &scene, s).unwrap();
    fresh.render_frame(&ctx, true).unwrap();
    let once = fresh.read_images().unwrap();
    drop(fresh);
    assert_same(&after, &once, "a single frame's");
}

#[test]
fn a_resize_rebuilds_only_the_screen_and_matches_a_fresh_renderer() {
    // Renderer::resize keeps the scene upload, the RSM and its cached content and the
    // frame slots: after it the light pass is cached (nothing drawn into the RSM), no
    // compute pipeline is compiled, and the image equals a fresh renderer's at that size,
    // bit for bit. Flux sampling included (it reads the kept RSM into new buffers).
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut s = settings(64, 48);
    s.indirect.flux_samples = 16;
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    r.render_frame(&ctx, false).unwrap();
    assert!(
        r.light_layers_rendered() > 0,
        "the first frame renders the RSM"
    );
    let pipelines = ctx.memoized_pipelines();
    r.resize(&ctx, &scene, 96, 80).unwrap();
    r.render_frame(&ctx, true).unwrap();
    let rsm = r
        .last_plan()
        .iter()
        .find(|p| p.decl.name == "rsm")
        .map(|p| p.status.clone());
    assert!(
        matches!(rsm, Some(PassStatus::Cached(_))),
        "the RSM after a resize: {rsm:?}"
    );
    // (It reported the last rendered layers while cached until this test.)
    assert_eq!(
        r.light_layers_rendered(),
        0,
        "a cached light pass renders no layer"
    );
    assert_eq!(
        ctx.memoized_pipelines(),
        pipelines,
        "a resize compiled pipelines"
    );
    let resized = r.read_images().unwrap();
    assert_eq!((resized.width, resized.height), (96, 80));
    drop(r);
    s.width = 96;
    s.height = 80;
    let mut fresh = Renderer::new(&ctx, &scene, s).unwrap();
    fresh.render_frame(&ctx, true).unwrap();
    let want = fresh.read_images().unwrap();
    drop(fresh);
    assert_same(&resized, &want, "a fresh renderer's");
}
