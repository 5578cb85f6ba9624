//! `bounce bench`: the quick preset's outputs (CSV rows, finite times and errors against
//! the ground truth and the exact model, JSON, a non-blank Pareto plot), error against
//! the exact model falling with the RSM sample count, one fixed reference for rows of
//! every RSM size, and the reference cache (reused, then invalidated by a changed scene).
//! Vulkan use is serialized (`common::device_lock`) and validated.

use crate::common::*;
use bounce::eval::bench::{self, Axis, BenchOptions, Config, Preset, ProgressMode, RefKind};
use bounce::scene::Scene;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn options(dir: &Path) -> BenchOptions {
    let mut o = BenchOptions::preset(Preset::Quick);
    o.cache_dir = dir.join("cache");
    o.out_dir = None;
    o.progress = ProgressMode::Hidden;
    o.command_line = "tests/suite/bench.rs".into();
    o
}

fn is_time_column(name: &str) -> bool {
    name.ends_with("_ms")
}

fn is_error_column(name: &str) -> bool {
    let name = name.strip_suffix("_interior").unwrap_or(name);
    ["gt_", "exact_"].iter().any(|p| name.starts_with(p))
        && ["rmse", "psnr_db", "mae", "flip"]
            .iter()
            .any(|s| name.ends_with(s))
}

#[test]
fn quick_preset_writes_one_row_per_configuration_and_a_plot() {
    let _g = device_lock();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let t0 = Instant::now();
    let run = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(["bench", "--quick", "--out"])
        .arg(&out)
        .arg("--cache")
        .arg(dir.path().join("cache"))
        .env("BOUNCE_VALIDATION", "1")
        .output()
        .expect("run bounce bench");
    eprintln!("bounce bench --quick: {:.1} s", t0.elapsed().as_secs_f64());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        run.status.success(),
        "bounce bench --quick failed: {}\n{stderr}",
        run.status
    );
    // The count the report records is taken while the device lives; this one is printed
    // after it was destroyed, so leaked objects (reported by the layer then) count too.
    assert!(
        stderr.lines().any(|l| l == "validation: 0 message(s)"),
        "no clean validation count after teardown:\n{stderr}"
    );

    // CSV: one row per configuration, every time finite and > 0, every error finite.
    let configs = BenchOptions::preset(Preset::Quick).configs;
    let mut rd = csv::Reader::from_path(out.join("bench.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let records: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(records.len(), configs.len(), "one row per configuration");
    let names: Vec<&str> = records.iter().map(|r| &r[col("config")]).collect();
    let expected: Vec<&str> = configs.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, expected);
    // A column per setting of the settings table, with the row's value.
    for s in bounce::settings::table::SETTINGS.iter() {
        assert!(header.contains(&s.key()), "no {} in {header:?}", s.key());
    }
    let row = |name: &str| records.iter().find(|r| &r[col("config")] == name).unwrap();
    assert_eq!(&row("rsm-samples=25")[col("rsm_samples")], "25");
    assert_eq!(&row("indirect-res=1/2")[col("indirect_scale")], "1/2");
    assert_eq!(&row("base")[col("visibility")], "rsm-camera");
    assert!(
        header.iter().any(|h| h == "indirect_gather_ms"),
        "{header:?}"
    );
    let error_columns = header.iter().filter(|h| is_error_column(h)).count();
    // 5 images × 5 metrics × (all, interior) against the ground truth, 9 against the
    // exact model.
    assert_eq!(error_columns, 59, "{header:?}");
    for name in [
        "gt_final_flip",
        "gt_final_rel_rmse",
        "gt_final_flip_interior",
        "gt_indirect_rel_rmse",
        "gt_indirect_ao_rel_rmse",
        "gt_direct_rel_rmse",
        "gt_ao_rel_rmse_interior",
        "gt_noise_indirect",
        "exact_indirect_rel_rmse",
        "exact_final_flip",
    ] {
        assert!(header.iter().any(|h| h == name), "no {name} in {header:?}");
    }
    for r in &records {
        for (h, v) in header.iter().zip(r.iter()) {
            let must =
                ["time_ms", "frame_ms", "frame_wall_ms", "composite_ms"].contains(&h.as_str());
            if is_time_column(h) && (must || !v.is_empty()) {
                let t: f64 = v.parse().unwrap_or(f64::NAN);
                assert!(
                    t.is_finite() && t > 0.0,
                    "{}: {h} = {v:?}",
                    &r[col("config")]
                );
            }
            if is_error_column(h) {
                let e: f64 = v.parse().unwrap_or(f64::NAN);
                assert!(
                    e.is_finite() && e >= 0.0,
                    "{}: {h} = {v:?}",
                    &r[col("config")]
                );
            }
        }
        let f: f64 = r[col("fallback_fraction")].parse().unwrap();
        assert!((0.0..=1.0).contains(&f));
    }
    assert!(records.iter().any(|r| &r[col("pareto")] == "true"));

    // JSON: the same rows.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), configs.len());
    assert_eq!(json["meta"]["validation_messages"], 0);
    // Every record names the build, the device's driver, the date, the load and the
    // settings it ran with.
    let meta = &json["meta"];
    assert!(
        meta["version"].as_str().unwrap().contains("commit"),
        "{meta}"
    );
    assert!(!meta["driver"].as_str().unwrap().is_empty(), "{meta}");
    assert_eq!(meta["rounds"], 1);
    assert_eq!(meta["gt_spp"], 128);
    for key in [
        "date_utc",
        "load_average",
        "frames",
        "exact_rsm",
        "pareto_metric",
    ] {
        assert!(!meta[key].is_null(), "meta.{key} missing: {meta}");
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| base |") && md.contains("pareto.png"), "{md}");
    assert!(
        md.contains("- bounce 0.") && md.contains("driver") && md.contains("Error budget"),
        "{md}"
    );
    // The AO column: the base (AO on the ambient term only, ambient 0) runs no SSAO, so
    // its AO image is the constant 1 and the column says "–" instead of an "error" of 1;
    // the thesis rows (AO on every term) run it and get a number.
    let ssao_ran = |name: &str| {
        let r = records.iter().find(|r| &r[col("config")] == name).unwrap();
        !r[col("ssao_ms")].is_empty()
    };
    assert!(!ssao_ran("base") && ssao_ran("thesis-200"));
    let table_header = md
        .lines()
        .find(|l| l.starts_with("| config |"))
        .expect("a sweep table");
    let ao_col = table_header
        .split('|')
        .position(|c| c.trim() == "AO rel RMSE")
        .expect("an AO column");
    let ao_cell = |name: &str| {
        let line = md
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row {name} in {md}"));
        line.split('|').nth(ao_col).unwrap().trim().to_string()
    };
    assert_eq!(ao_cell("base"), "–", "{md}");
    let thesis_ao: f64 = ao_cell("**thesis-200**").parse().expect("a number");
    assert!(thesis_ao > 0.0 && thesis_ao < 0.9, "{thesis_ao}");

    // The plot is not blank: many colours, a fair share of non-white pixels, and the
    // scene's series colour.
    let img = image::open(out.join("pareto.png")).unwrap().into_rgb8();
    assert!(img.width() >= 640 && img.height() >= 400);
    let mut colours = std::collections::HashSet::new();
    let (mut ink, mut series) = (0usize, 0usize);
    for p in img.pixels() {
        colours.insert(p.0);
        if p.0 != [255, 255, 255] {
            ink += 1;
        }
        // Blue-ish: the first series colour (0, 114, 178) and its antialiased edges.
        if p.0[2] > 120 && p.0[0] < 90 {
            series += 1;
        }
    }
    let n = (img.width() * img.height()) as usize;
    eprintln!(
        "pareto.png: {} colours, {:.1} % ink, {series} series pixels",
        colours.len(),
        100.0 * ink as f64 / n as f64
    );
    assert!(colours.len() > 50, "{} colours", colours.len());
    assert!(ink * 50 > n, "only {ink} of {n} pixels are not white");
    assert!(series > 200, "{series} pixels of the series colour");

    // --replot rebuilds the same CSV from the JSON without measuring.
    let again = dir.path().join("replot");
    let status = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(["bench", "--replot"])
        .arg(out.join("bench.json"))
        .arg("--out")
        .arg(&again)
        .status()
        .expect("run bounce bench --replot");
    assert!(status.success());
    // Same cells (numbers to 1e-12: serde_json's float parsing is not bit-exact).
    let cells = |p: &Path| -> Vec<Vec<String>> {
        let mut rd = csv::Reader::from_path(p).unwrap();
        rd.records()
            .map(|r| r.unwrap().iter().map(String::from).collect())
            .collect()
    };
    let (a, b) = (
        cells(&out.join("bench.csv")),
        cells(&again.join("bench.csv")),
    );
    assert_eq!(a.len(), b.len());
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(p), Ok(q)) => assert!((p - q).abs() <= 1e-12 * p.abs().max(1.0), "{x} {y}"),
                _ => assert_eq!(x, y),
            }
        }
    }
    assert!(again.join("pareto.png").is_file() && again.join("summary.md").is_file());
}

#[test]
fn more_rsm_samples_never_increase_the_indirect_error() {
    let ctx = gpu();
    let dir = tempfile::tempdir().unwrap();
    let mut o = options(dir.path());
    o.frames = 1;
    // The thesis model (no pixel-light visibility, as the exact model has none; the
    // default's visibility would put a floor under the error against it).
    let base = Config::base(128).without_techniques();
    o.configs = bench::sweep(&base, &[Axis::named("rsm-samples").unwrap()], false);
    o.configs.retain(|c| c.settings.indirect.samples <= 400);
    o.configs.sort_by_key(|c| c.settings.indirect.samples);
    let report = bench::run(&ctx, &[Scene::default_scene()], &o).unwrap();
    let e: Vec<(u32, f64)> = report
        .rows
        .iter()
        .map(|r| {
            (
                r.config.settings.indirect.samples,
                r.exact_indirect.rel_rmse,
            )
        })
        .collect();
    eprintln!("indirect rel RMSE against the exact model by RSM samples: {e:?}");
    assert_eq!(
        e.iter().map(|x| x.0).collect::<Vec<_>>(),
        [25, 50, 100, 150, 200, 400]
    );
    // Monotone within 3 % (the stratified patterns of different counts are different
    // point sets; near the interpolation-limited floor their errors may tie).
    for w in e.windows(2) {
        assert!(
            w[1].1 <= w[0].1 * 1.03,
            "{} samples: {} > {} samples: {}",
            w[1].0,
            w[1].1,
            w[0].0,
            w[0].1
        );
    }
    assert!(
        e[5].1 < 0.5 * e[0].1,
        "400 samples must clearly beat 25: {e:?}"
    );
}

/// One ground truth and one exact model per scene and resolution, whatever the rows'
/// RSM sizes: rows that differ only in RSM size are measured against the same references
/// (before, each row's exact model used its own RSM, so `rsm-size=128` was "exact" against
/// itself and always Pareto-optimal). The front ranks by the ground-truth FLIP.
#[test]
fn one_fixed_reference_for_rows_of_every_rsm_size() {
    let ctx = gpu();
    let dir = tempfile::tempdir().unwrap();
    let mut o = options(dir.path());
    (o.frames, o.width, o.height, o.rounds) = (1, 64, 64, 2);
    let mut small = Config::base(64);
    small.name = "rsm-size=64".into();
    o.configs = vec![Config::base(128), small, Config::base(256)];
    o.configs[2].name = "rsm-size=256".into();
    let report = bench::run(&ctx, &[Scene::default_scene()], &o).unwrap();
    let computed = |k: RefKind| {
        report
            .references
            .iter()
            .filter(|e| e.kind == k && e.computed)
            .count()
    };
    assert_eq!(
        computed(RefKind::GroundTruth),
        1,
        "{:#?}",
        report.references
    );
    assert_eq!(computed(RefKind::Indirect), 1, "{:#?}", report.references);
    let e: Vec<(u32, f64, f64)> = report
        .rows
        .iter()
        .map(|r| {
            (
                r.config.settings.shadow_map_size,
                r.exact_indirect.rel_rmse,
                r.gt.indirect.all.errors.rel_rmse,
            )
        })
        .collect();
    eprintln!("(RSM size, sampling error vs exact at RSM 128, error vs ground truth): {e:?}");
    // Against one fixed reference, a coarser RSM is no longer error-free: RSM 64's
    // sampling error is above RSM 128's, whose own RSM is the reference's.
    assert!(e[1].1 > e[0].1, "{e:?}");
    for r in &report.rows {
        // Two timing rounds: the reported time is their median, between min and max.
        assert_eq!(r.round_ms.len(), 2);
        assert!(
            r.time_min_ms <= r.time_ms && r.time_ms <= r.time_max_ms,
            "{r:?}"
        );
        assert!(r.time_min_ms > 0.0 && r.passes.iter().all(|p| p.ms > 0.0));
        assert!(r.gt_noise.irradiance > 0.0 && r.gt_noise.irradiance < 0.2);
        // The front is by ground-truth FLIP: no row dominates a marked one.
        if r.pareto {
            let key = |x: &bench::Row| (x.time_ms, x.gt.final_image.all.flip);
            let (t, f) = key(r);
            assert!(!report.rows.iter().any(|q| key(q).0 < t && key(q).1 < f));
        }
    }
}

#[test]
fn references_are_reused_then_invalidated_when_the_scene_changes() {
    let ctx = gpu();
    let dir = tempfile::tempdir().unwrap();
    let mut o = options(dir.path());
    o.frames = 1;
    o.configs = vec![Config::base(128)];
    // What is cached and when, not how accurate: the smallest references do.
    (o.width, o.height, o.gt_spp, o.ao_rays, o.exact_rsm) = (32, 32, 8, 16, 64);
    let scene = Scene::default_scene();
    let kinds = |r: &bench::BenchReport, computed: bool| -> Vec<RefKind> {
        r.references
            .iter()
            .filter(|e| e.computed == computed)
            .map(|e| e.kind)
            .collect()
    };

    let first = bench::run(&ctx, std::slice::from_ref(&scene), &o).unwrap();
    assert_eq!(
        kinds(&first, true),
        [RefKind::Ao, RefKind::Indirect, RefKind::GroundTruth]
    );
    for e in &first.references {
        assert!(e.path.is_file(), "{} missing", e.path.display());
    }

    let second = bench::run(&ctx, std::slice::from_ref(&scene), &o).unwrap();
    assert_eq!(second.references_computed(), 0, "{:#?}", second.references);
    assert_eq!(
        kinds(&second, false),
        [RefKind::Ao, RefKind::Indirect, RefKind::GroundTruth]
    );
    let (a, b) = (&first.rows[0], &second.rows[0]);
    assert_eq!(
        a.exact_indirect.rmse, b.exact_indirect.rmse,
        "same reference, same image"
    );
    assert_eq!(
        a.gt.final_image.all.errors.rmse,
        b.gt.final_image.all.errors.rmse
    );
    assert_eq!(a.gt.ao.all.errors.rmse, b.gt.ao.all.errors.rmse);

    // Moving the light changes the exact indirect (and the direct light) but not AO.
    let mut lit = scene.clone();
    lit.lights[0].position.x += 0.2;
    let third = bench::run(&ctx, std::slice::from_ref(&lit), &o).unwrap();
    assert_eq!(
        kinds(&third, true),
        [RefKind::Indirect, RefKind::GroundTruth]
    );
    assert_eq!(kinds(&third, false), [RefKind::Ao]);
    assert_ne!(third.rows[0].exact_indirect.rmse, a.exact_indirect.rmse);

    // Moving the camera changes both.
    let mut moved = scene.clone();
    moved.camera.eye.x += 0.1;
    let fourth = bench::run(&ctx, std::slice::from_ref(&moved), &o).unwrap();
    assert_eq!(
        kinds(&fourth, true),
        [RefKind::Ao, RefKind::Indirect, RefKind::GroundTruth]
    );
}

#[test]
fn named_scene_files_load_and_measure() {
    let assets = assets_dir();
    if !assets.is_dir() {
        skip(&format!(
            "the shared assets directory {} is absent",
            assets.display()
        ));
        return;
    }
    let scene = bench::load_scene("car", &assets).unwrap();
    assert!(scene.triangle_count() > 2_000, "{}", scene.triangle_count());
    let ctx = gpu();
    let dir = tempfile::tempdir().unwrap();
    let mut o = options(dir.path());
    (o.width, o.height, o.frames, o.ao_rays, o.gt_spp) = (48, 32, 1, 16, 16);
    o.configs = vec![Config::base(128)];
    let r = bench::run(&ctx, &[scene], &o).unwrap();
    let row = &r.rows[0];
    assert_eq!((row.scene.as_str(), row.faces > 2_000), ("car", true));
    assert!(row.gt.final_image.all.flip.is_finite() && row.exact_indirect.rel_rmse.is_finite());
}

#[test]
fn plan_bench_reports_every_comparison_with_finite_ratios() {
    let _g = device_lock();
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args([
            "bench", "--plan", "--width", "48", "--height", "48", "--frames", "1",
        ])
        .arg("--out")
        .arg(dir.path())
        .env("BOUNCE_VALIDATION", "1")
        .output()
        .expect("run bounce bench --plan");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "bounce bench --plan failed: {stderr}");
    let md = std::fs::read_to_string(dir.path().join("plan.md")).unwrap();
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| comparison"))
        .collect();
    assert_eq!(rows.len(), 7, "{md}");
    for r in &rows {
        let cells: Vec<&str> = r.split('|').map(str::trim).collect();
        for c in &cells[2..8] {
            // (The geometry columns may be 0: `--view normal` has no light pass.)
            let v: f64 = c.parse().unwrap_or_else(|_| panic!("{c:?} in {r}"));
            assert!(v.is_finite() && v > 0.0, "{r}");
        }
    }
    // The cached row runs no RSM pass; the culled row culls the panels in both views.
    assert!(md.contains("- **orbit, RSM cached**: gbuffer,"), "{md}");
    let panels = (20 * bounce::scene::default::OFFSCREEN_PANEL_TRIANGLES).to_string();
    assert!(
        md.contains(&format!("camera: 664 drawn / {panels} culled")),
        "{md}"
    );
}

/// `bench --speed`: every row measured, the per-pass split from the serialized
/// runs has exactly the passes each row runs, and the goal ratios are finite.
#[test]
fn speed_bench_measures_every_row_with_its_own_passes() {
    let _g = device_lock();
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(["bench", "--speed", "--scenes", "default", "--width", "48"])
        .args(["--frames", "1", "--rounds", "1", "--out"])
        .arg(dir.path())
        .env("BOUNCE_VALIDATION", "1")
        .output()
        .expect("run bounce bench --speed");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "bounce bench --speed failed: {stderr}"
    );
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let md = std::fs::read_to_string(dir.path().join("speed.md")).unwrap();
    // The goals row of the one scene and size: ten finite ratios.
    let goals = md
        .lines()
        .find(|l| l.starts_with("| default | 48×48 |"))
        .unwrap_or_else(|| panic!("{md}"));
    let cells: Vec<&str> = goals.split('|').map(str::trim).collect();
    for c in &cells[3..13] {
        let v: f64 = c.parse().unwrap_or_else(|_| panic!("{c:?} in {goals}"));
        assert!(v.is_finite() && v > 0.0, "{goals}");
    }
    // The per-scene table: header, then one line per row.
    let table: Vec<&str> = md
        .lines()
        .skip_while(|l| !l.starts_with("| row |"))
        .take_while(|l| l.starts_with('|'))
        .collect();
    let header: Vec<&str> = table[0].split('|').map(str::trim).collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let row = |name: &str| -> Vec<String> {
        let line = table
            .iter()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row {name}: {md}"));
        line.split('|').map(|c| c.trim().to_string()).collect()
    };
    for name in [
        "dl+ssao",
        "default",
        "accumulate",
        "accumulate-150",
        "accumulate-resampled",
        "gather",
        "ssao-2d",
        "ssao-full",
        "thesis",
        "thesis dl+ssao",
    ] {
        let r = row(name);
        let frame: f64 = r[col("frame ms")].parse().unwrap();
        assert!(frame > 0.0, "{name}: {r:?}");
        let has = |pass: &str| r[col(pass)] != "–";
        // Rows without indirect light run none of its passes; the others all four.
        let indirect = !name.contains("dl+ssao");
        for p in [
            "indirect_gather",
            "indirect_interpolate",
            "indirect_fallback",
        ] {
            assert_eq!(has(p), indirect, "{name}: {p} in {r:?}");
        }
        // Only the accumulating rows run the temporal pass.
        let temporal = name.starts_with("accumulate");
        assert_eq!(has("indirect_temporal"), temporal, "{name}: {r:?}");
        // (At half resolution the upsample is part of the `ssao_blur` pass.)
        assert!(has("ssao") && has("ssao_blur"), "{name}: {r:?}");
    }
}
