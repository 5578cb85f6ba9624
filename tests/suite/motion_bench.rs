//! `bounce bench --path`: error in motion against per-frame truth. A history frozen by
//! the test-only `BOUNCE_FREEZE_HISTORY` never follows a light jump (lag beyond 10
//! frames) and, under a light sweep, flickers with the truth's own change; the default
//! (no history) recovers at once; every output is written with one line per frame.

use crate::common::*;
use std::collections::HashMap;
use std::path::Path;

/// `motion.csv`'s rows by configuration: column name → value.
fn rows(dir: &Path) -> HashMap<String, HashMap<String, String>> {
    let csv = std::fs::read_to_string(dir.join("motion.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{l}");
            let m: HashMap<String, String> = header
                .iter()
                .zip(&cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect();
            (m["config"].clone(), m)
        })
        .collect()
}

fn number(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col} = {:?}", row[col]))
}

/// Run `bench --scenes SCENE --path PATH` with the default and `--accumulate 16` rows at
/// 32², the truth at `spp` samples per pixel (cached in `cache`).
fn bench(
    dir: &Path,
    cache: &Path,
    scene: &str,
    path: &str,
    frames: &str,
    spp: &str,
    env: &[(&str, &str)],
) {
    bench_with(dir, cache, (scene, "32"), path, (frames, spp), &[], env)
}

/// `bench` at `size`² with more arguments (`--base`, `--axes`).
fn bench_with(
    dir: &Path,
    cache: &Path,
    (scene, size): (&str, &str),
    path: &str,
    (frames, spp): (&str, &str),
    more: &[&str],
    env: &[(&str, &str)],
) {
    let args = [
        "bench",
        "--scenes",
        scene,
        "--path",
        path,
        "--frames",
        frames,
        "--width",
        size,
        "--height",
        size,
        "--gt-spp",
        spp,
        "--no-thesis-configs",
    ];
    let mut all: Vec<std::ffi::OsString> = args.iter().chain(more).map(Into::into).collect();
    all.extend(["--out".into(), dir.into(), "--cache".into(), cache.into()]);
    cli::run(Path::new(env!("CARGO_MANIFEST_DIR")), &all, env).ok();
}

#[test]
fn a_frozen_history_lags_and_the_default_does_not() {
    let _g = device_lock();
    let tmp = tempfile::tempdir().unwrap();
    let (frozen, live, cache) = (
        tmp.path().join("f"),
        tmp.path().join("l"),
        tmp.path().join("c"),
    );
    let freeze = [("BOUNCE_FREEZE_HISTORY", "1")];
    // room-side: a spot low on the left; turned by 90° about the room's vertical it
    // lights another wall (the default room's spot, above the centre, barely changes).
    bench(
        &frozen,
        &cache,
        "room-side",
        "light-jump:2:90",
        "16",
        "16",
        &freeze,
    );
    bench(
        &live,
        &cache,
        "room-side",
        "light-jump:2:90",
        "16",
        "16",
        &[],
    );
    let (f, l) = (rows(&frozen), rows(&live));
    // The frozen history keeps frame 0's light: never back within the 13 frames after
    // the jump (an empty lag), so more than 10.
    assert_eq!(
        f["accumulate=16"]["lag_frames"], "",
        "{:?}",
        f["accumulate=16"]
    );
    // No history: back at once, frozen or not (the switch acts on history only).
    for r in [&f["base"], &l["base"]] {
        assert!(number(r, "lag_frames") <= 1.0, "{r:?}");
    }
    let errors = |r: &HashMap<String, String>| {
        let mut r = r.clone();
        r.remove("ms");
        r
    };
    assert_eq!(
        errors(&f["base"]),
        errors(&l["base"]),
        "the switch changed a row without history"
    );
    // The live history does follow the light: its error after the run is below the
    // frozen one's.
    let last = |dir: &Path, config: &str| -> f64 {
        let csv = std::fs::read_to_string(dir.join("motion-frames.csv")).unwrap();
        let line = csv
            .lines()
            .rfind(|l| l.starts_with(&format!("room-side,{config},")))
            .unwrap()
            .to_string();
        line.split(',').nth(4).unwrap().parse().unwrap()
    };
    let (ef, el) = (last(&frozen, "accumulate=16"), last(&live, "accumulate=16"));
    assert!(el < 0.5 * ef, "live {el} against frozen {ef}");
    // Every output: one line per row and frame, the JSON, a plot that is not blank.
    let frames = std::fs::read_to_string(live.join("motion-frames.csv")).unwrap();
    assert_eq!(frames.lines().count(), 1 + 3 * 16, "{frames}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(live.join("motion.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 3);
    let png = image::open(live.join("motion-room-side.png"))
        .unwrap()
        .to_rgb8();
    let coloured = png
        .pixels()
        .filter(|p| p[0] != p[1] || p[1] != p[2])
        .count();
    assert!(coloured > 500, "{coloured} coloured pixels in the plot");
}

#[test]
fn the_temporal_gradient_follows_a_light_jump() {
    // room-side's spot turned by 90° at frame 2. --accumulate 16 with the gradient (S = 3,
    // the default) drops the history where the light changed; without it (S = 0, the
    // positive control) the history keeps the old light for many frames. Measured at 48²,
    // 16 frames, truth 64 spp: lag 0 with S = 2, 3 and 4 and 9 with S = 0; at the jump
    // frame 0.315 against 0.800.
    let _g = device_lock();
    let tmp = tempfile::tempdir().unwrap();
    let (out, cache) = (tmp.path().join("g"), tmp.path().join("c"));
    let more = ["--base", "accumulate=16", "--axes", "gradient-strata"];
    let (scene, frames) = (("room-side", "48"), ("16", "64"));
    bench_with(&out, &cache, scene, "light-jump:2:90", frames, &more, &[]);
    let r = rows(&out);
    let lag = &r["gradient-strata=0"]["lag_frames"];
    assert!(
        lag.is_empty() || lag.parse::<f64>().unwrap() >= 6.0,
        "{r:?}"
    );
    for config in ["base", "gradient-strata=2", "gradient-strata=4"] {
        let row = &r[config];
        assert!(number(row, "lag_frames") <= 3.0, "{config}: {row:?}");
    }
    // The error at the jump frame (motion-frames.csv: scene, config, frame, ..., error).
    let csv = std::fs::read_to_string(out.join("motion-frames.csv")).unwrap();
    let at_jump = |config: &str| -> f64 {
        let line = csv
            .lines()
            .find(|l| l.starts_with(&format!("room-side,{config},2,")))
            .unwrap();
        line.split(',').nth(4).unwrap().parse().unwrap()
    };
    let (with, without) = (at_jump("base"), at_jump("gradient-strata=0"));
    assert!(
        with < 0.5 * without,
        "at the jump: with the gradient {with}, without {without}"
    );
}

#[test]
fn a_still_history_flickers_with_the_truths_own_change() {
    let _g = device_lock();
    let tmp = tempfile::tempdir().unwrap();
    let (frozen, cache) = (tmp.path().join("f"), tmp.path().join("c"));
    // room-side: a spot low on the left, turning 2° a frame; inside the room every pixel
    // is geometry, so the flicker's mask is the whole image.
    let path = "light-sweep:10";
    let freeze = [("BOUNCE_FREEZE_HISTORY", "1")];
    bench(&frozen, &cache, "room-side", path, "6", "128", &freeze);
    let still = number(&rows(&frozen)["accumulate=16"], "flicker");
    // The truth's own change between frames, from its frames as `reference groundtruth
    // --path` writes them (the same cache: nothing is traced again).
    let exr = tmp.path().join("gt.exr");
    let mut args: Vec<std::ffi::OsString> = [
        "reference",
        "groundtruth",
        "--scene",
        "room-side",
        "--path",
        path,
        "--frames",
        "6",
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "128",
    ]
    .iter()
    .map(Into::into)
    .collect();
    args.extend([
        "--cache".into(),
        cache.clone().into_os_string(),
        "--exr".into(),
        exr.into(),
    ]);
    let r = cli::run(Path::new(env!("CARGO_MANIFEST_DIR")), &args, &[]);
    r.ok();
    assert_eq!(
        r.stderr.matches("from the cache").count(),
        6,
        "{}",
        r.stderr
    );
    let truth: Vec<Vec<f32>> = (0..6)
        .map(|k| {
            let f = tmp.path().join(format!("gt_{k:04}.indirect.exr"));
            bounce::output::read_linear_rgb(&f).unwrap().2
        })
        .collect();
    let mut own = 0.0;
    for k in 1..6 {
        let (a, b) = (&truth[k - 1], &truth[k]);
        let sq: f64 = a.iter().zip(b).map(|(x, y)| ((y - x) as f64).powi(2)).sum();
        let level: f64 = a.iter().zip(b).map(|(x, y)| 0.5 * (x + y) as f64).sum();
        own += (sq / a.len() as f64).sqrt() / (level / a.len() as f64) / 5.0;
    }
    // The frozen image does not move: its flicker is the truth's change, which is large
    // (the truth against itself scores 0: eval::motion's unit tests).
    assert!(
        (still - own).abs() <= 0.02 * own && own > 0.03,
        "still {still}, truth's own change {own}"
    );
}

#[test]
fn bench_help_names_the_motion_metrics() {
    let r = cli::run(Path::new("."), &["bench", "--help"], &[]);
    r.ok();
    for word in [
        "--path",
        "indirect rel RMSE",
        "final FLIP",
        "flicker",
        "lag",
    ] {
        assert!(r.stdout.contains(word), "{word}: {}", r.stdout);
    }
}

#[test]
fn a_path_a_scene_cannot_follow_fails_before_the_device() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().to_str().unwrap();
    for (args, words) in [
        (
            &["--path", "light-jump:20:90", "--frames", "8"][..],
            &["scene default", "the run has frames 0..7"][..],
        ),
        (&["--path", "keys"], &["has no keyframes"]),
        (
            &["--path", "orbit:10", "--preset", "thesis"],
            &["drop --preset"],
        ),
    ] {
        let all: Vec<&str> = ["bench", "--out", out]
            .iter()
            .chain(args)
            .copied()
            .collect();
        let r = cli::run(here, &all, &[]);
        r.fails_with(words).before_rendering();
        assert!(!r.stderr.contains("bench --path:"), "{}", r.stderr);
    }
    cli::run(here, &["bench", "--path", "spin:3"], &[]).fails_with(&["unknown motion \"spin\""]);
}
