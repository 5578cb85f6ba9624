//! Speed measurement: serialized per-pass timing, the GPU memory report, and the
//! hierarchical fallback's image against the thesis' full-gather fallback.

use crate::common::*;
use bounce::app::render;
use bounce::passes::indirect::Fallback;
use bounce::renderer::{Settings, View};
use bounce::scene::Scene;

fn settings(w: u32, h: u32) -> Settings {
    Settings {
        cache_light: false,
        ..sized(w, h, 256)
    }
}

#[test]
fn serialized_passes_render_the_same_image_with_a_cpu_time_per_pass() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let plain = render(&ctx, &scene, &settings(96, 96), 3).unwrap();
    let serial = render(
        &ctx,
        &scene,
        &Settings {
            serialize_passes: true,
            ..settings(96, 96)
        },
        3,
    )
    .unwrap();
    assert_eq!(plain.images.hdr, serial.images.hdr, "same image");
    assert!(!plain.stats.serialized && serial.stats.serialized);
    // Without the flag no pass has a serialized time; with it every timed pass has one,
    // except the G-buffer, whose render pass it shares with the direct light.
    assert!(plain.stats.passes.iter().all(|p| p.serial_cpu_ms.is_none()));
    for p in serial.stats.passes.iter().filter(|p| p.frames_run > 0) {
        let ms = p.serial_cpu_ms;
        if p.name == "gbuffer" {
            assert!(ms.is_none(), "gbuffer: {ms:?}");
        } else {
            assert!(ms.is_some_and(|v| v > 0.0), "{}: {ms:?}", p.name);
        }
    }
    // No comparison of the two clocks here: on lavapipe a pass's GPU time runs from the
    // previous pass's end timestamp (see GpuTimer::results), which in serialized mode lies
    // in the previous submission, so it includes the host's wait, recording and submit in
    // between. Under CPU load that gap alone read 2.6 ms against a 0.8 ms pass (CI, stop
    // 20). Which column to trust where is a benchmark matter (README "Reading the timings").
}

#[test]
fn stats_report_gpu_memory_per_target() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let (w, h) = (128, 96);
    // AO on every term, so that SSAO runs (the default skips it when there is no ambient).
    let s = Settings {
        ao_term: bounce::passes::composite::AoTerm::All,
        ..settings(w, h)
    };
    let r = render(&ctx, &scene, &s, 1).unwrap();
    let m = &r.stats.memory;
    let sum: u64 = m.targets.iter().map(|t| t.bytes).sum();
    assert_eq!(sum, m.total_allocated_bytes, "{m:?}");
    assert!(m.total_reserved_bytes >= m.total_allocated_bytes);
    assert_eq!(
        m.targets.iter().map(|t| t.count).sum::<usize>(),
        m.allocations
    );
    // Every target at least as large as its texels (alignment may add).
    let px = (w * h) as u64;
    for (name, bytes_per_texel) in [
        ("gbuffer normal", 8),
        ("gbuffer position", 16),
        ("gbuffer depth", 4),
        ("ao", 4),
        ("ao raw", 4),
        ("indirect", 16),
    ] {
        let b = m.bytes_of(name);
        assert!(b >= px * bytes_per_texel, "{name}: {b} bytes");
        assert!(b < px * bytes_per_texel * 2, "{name}: {b} bytes");
    }
    assert_eq!(m.bytes_of("no such target"), 0);
    // Largest first; the table names the total.
    assert!(m.targets.windows(2).all(|p| p[0].bytes >= p[1].bytes));
    let table = r.stats.table();
    assert!(
        table.contains("GPU memory:") && table.contains("gbuffer position"),
        "{table}"
    );
    let json = serde_json::to_value(&r.stats).unwrap();
    assert!(json["memory"]["targets"].as_array().unwrap().len() > 5);
}

#[test]
fn hierarchical_fallback_matches_the_full_gather_fallback() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    for (thesis, bound) in [(true, 0.15), (false, regression_bound(0.222))] {
        hierarchical_vs_gather(&ctx, &scene, thesis, bound);
    }
}

/// Which failed pixel claims a block was first-come (atomicCompSwap), so the block was
/// gathered at a pixel that depended on the GPU's scheduling and two renders of one frame
/// could differ (seen once in tests/suite/tonemap.rs, in a CI dry run). The lowest index claims
/// it now (atomicMin, indirect_hier.glsl): renders are bit-identical, on a spot and a point
/// light. (The race is rare on lavapipe: with the first-come claim restored, this test and
/// 8 renders at once with LP_NUM_THREADS=8 all gave identical images; the fix makes the
/// result independent of the order by construction.)
#[test]
fn hierarchical_fallback_renders_are_bit_identical() {
    let ctx = gpu();
    for scene in [
        Scene::default_scene(),
        bounce::scene::load_scene_file(&scenes_dir().join("point-light-room.toml"), &assets_dir())
            .unwrap(),
    ] {
        let mut s = settings(128, 128);
        s.indirect.fallback = Fallback::Hierarchical;
        let first = render(&ctx, &scene, &s, 1).unwrap();
        assert!(first.stats.fallback_block_gathers.iter().sum::<u32>() > 0);
        for _ in 0..3 {
            let again = render(&ctx, &scene, &s, 1).unwrap();
            let d = first
                .images
                .hdr
                .iter()
                .zip(&again.images.hdr)
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(
                d, 0,
                "{}: {d} values differ between two renders",
                scene.name
            );
        }
    }
}

/// The hierarchical fallback against the full-gather one, with the thesis' gather
/// (`thesis`) or today's (visibility, rotation, denoise, the plane test: per-pixel
/// gathers with contact shadows and each pixel's own rotation, whose noise the hierarchy
/// averages and the full gather keeps; measured 0.222, 0.093 with the thesis' gather).
/// This is the difference between the two, not an error: against the ground truth the
/// hierarchy is the more accurate (tests/suite/indirect_techniques.rs).
fn hierarchical_vs_gather(ctx: &bounce::gpu::Context, scene: &Scene, thesis: bool, bound: f64) {
    let view = |fallback, view| {
        let mut s = settings(128, 128);
        if thesis {
            s.indirect = s.indirect.without_techniques();
        }
        s.view = view;
        s.indirect.fallback = fallback;
        render(ctx, scene, &s, 1).unwrap()
    };
    let g = view(Fallback::Gather, View::Indirect);
    let h = view(Fallback::Hierarchical, View::Indirect);
    let failed = view(Fallback::Gather, View::FallbackMask);
    assert_eq!(non_finite(&h.images.hdr), 0);
    // The same pixels fail the 1/8 interpolation; the hierarchy serves them with
    // fewer gathers.
    assert_eq!(g.stats.fallback_pixels, h.stats.fallback_pixels);
    assert!(g.stats.fallback_pixels > 0);
    let gathers =
        h.stats.fallback_block_gathers.iter().sum::<u32>() + h.stats.fallback_full_gathers;
    assert!(
        5 * gathers < 4 * g.stats.fallback_pixels,
        "{gathers} gathers"
    );
    // Away from the failed pixels the two images are identical; on them the hierarchy's
    // interpolated values stay close to the full gathers (relative RMSE < 15 %; the
    // gathers themselves carry ~13 % sampling error against the exact model).
    let rgb = bounce::app::rgb;
    let mask: Vec<bool> = failed
        .images
        .hdr
        .chunks_exact(4)
        .map(|p| p[0] > 0.5)
        .collect();
    assert_eq!(
        mask.iter().filter(|&&m| m).count(),
        g.stats.fallback_pixels as usize
    );
    let other: Vec<bool> = mask.iter().map(|m| !m).collect();
    let same =
        bounce::eval::compare::compare(&rgb(&h.images.hdr), &rgb(&g.images.hdr), 3, Some(&other))
            .unwrap();
    assert_eq!(same.max_abs, 0.0, "{same}");
    let e =
        bounce::eval::compare::compare(&rgb(&h.images.hdr), &rgb(&g.images.hdr), 3, Some(&mask))
            .unwrap();
    eprintln!("hierarchical vs gather on the failed pixels (thesis gather: {thesis}): {e}");
    assert!(e.rel_rmse < bound, "{e}");
}
