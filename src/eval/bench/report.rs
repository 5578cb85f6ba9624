//! The bench's outputs: `bench.csv` and `bench.json` with every row, `pareto.png`, and
//! markdown — `summary.md` (one table per scene) or, when the run has Table 5.1 rows,
//! `results.md` (the reproduction of Table 5.1, the geometry-independence table, the
//! Pareto plot and the sweep tables).

use super::markdown::{results_markdown, summary_markdown};
use super::row::pass_names;
use super::{BenchReport, FinalErrors, Row};
use crate::settings::table;
use anyhow::{Context as _, Result};
use std::path::{Path, PathBuf};

/// The CSV header.
pub fn csv_header(passes: &[String]) -> Vec<String> {
    let mut h: Vec<String> = ["scene", "faces", "group", "config", "axis", "thesis"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    // One column per setting of the settings table, named by its file key.
    h.extend(table::SETTINGS.iter().map(|s| s.key()));
    h.extend(
        [
            "width",
            "height",
            "frames",
            "time_ms",
            "time_min_ms",
            "time_max_ms",
            "rounds",
            "frame_ms",
            "frame_wall_ms",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    h.extend(passes.iter().map(|p| format!("{p}_ms")));
    for s in ["fallback_fraction", "error_width", "error_height"] {
        h.push(s.into());
    }
    for (img, _) in super::GtErrors::default().images() {
        for suffix in ["", "_interior"] {
            for m in METRICS {
                h.push(format!("gt_{img}_{m}{suffix}"));
            }
        }
    }
    for s in ["gt_noise_final", "gt_noise_indirect", "gt_noise_irradiance"] {
        h.push(s.into());
    }
    for img in ["exact_indirect", "exact_final"] {
        for m in &METRICS[..4] {
            h.push(format!("{img}_{m}"));
        }
    }
    h.push("exact_final_flip".into());
    h.push("pareto".into());
    h
}

/// The error columns of one image, in order.
const METRICS: [&str; 5] = ["rmse", "rel_rmse", "psnr_db", "mae", "flip"];

fn metric_values(e: &FinalErrors) -> [f64; 5] {
    [
        e.errors.rmse,
        e.errors.rel_rmse,
        e.errors.psnr_db,
        e.errors.mae,
        e.flip,
    ]
}

/// Write every row as CSV (times in ms; a pass a row does not run is an empty cell).
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    let passes = pass_names(rows);
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(csv_header(&passes))?;
    for r in rows {
        let c = &r.config;
        let mut rec: Vec<String> = vec![
            r.scene.clone(),
            r.faces.to_string(),
            r.group.clone(),
            c.name.clone(),
            c.axis.clone(),
            c.thesis.to_string(),
        ];
        rec.extend(table::SETTINGS.iter().map(|s| s.show(&s.get(&c.settings))));
        rec.extend([
            r.width.to_string(),
            r.height.to_string(),
            r.frames.to_string(),
            r.time_ms.to_string(),
            r.time_min_ms.to_string(),
            r.time_max_ms.to_string(),
            r.round_ms.len().to_string(),
            r.frame_ms.to_string(),
            r.frame_wall_ms.to_string(),
        ]);
        for p in &passes {
            rec.push(r.pass_ms(p).map(|v| v.to_string()).unwrap_or_default());
        }
        let mut values = vec![
            r.fallback_fraction,
            r.error_width as f64,
            r.error_height as f64,
        ];
        for (_, pair) in r.gt.images() {
            values.extend(metric_values(&pair.all));
            values.extend(metric_values(&pair.interior));
        }
        values.extend([
            r.gt_noise.final_image,
            r.gt_noise.indirect,
            r.gt_noise.irradiance,
        ]);
        let ex = &r.exact_indirect;
        values.extend([ex.rmse, ex.rel_rmse, ex.psnr_db, ex.mae]);
        values.extend(metric_values(&r.exact_final));
        rec.extend(values.iter().map(|v| v.to_string()));
        rec.push(r.pareto.to_string());
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

/// Write the whole report (meta, rows, reference lookups) as JSON.
pub fn write_json(path: &Path, report: &BenchReport) -> Result<()> {
    let text = serde_json::to_string_pretty(report)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

/// Read a `bench.json` written by `write_json`.
pub fn read_json(path: &Path) -> Result<BenchReport> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a bench.json", path.display()))
}

/// Write every output into `dir`; returns the files written.
pub fn write_all(report: &BenchReport, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut out = Vec::new();
    let csv = dir.join("bench.csv");
    write_csv(&csv, &report.rows)?;
    out.push(csv);
    let plot = dir.join("pareto.png");
    if super::plot::pareto_plot(
        &plot,
        &report.rows,
        report.meta.time_basis,
        report.meta.pareto_metric,
    )? {
        out.push(plot);
    }
    let has_table = report.rows.iter().any(|r| r.group == "table");
    let md = if has_table {
        dir.join("results.md")
    } else {
        dir.join("summary.md")
    };
    let mut text = if has_table {
        results_markdown(report)
    } else {
        summary_markdown(report)
    };
    // Hand-written conclusions kept beside the results (`conclusions.md`) follow the
    // error budget's numbers, so they are read, not generated; `beyond-thesis.md` (the
    // techniques beyond the thesis, from their own bench run: scripts/technique_table.py) follows them,
    // then the frame-plan and speed measurements (`bounce bench --plan|--speed --out DIR`)
    // and the SSAO notes (`ssao.md`, hand-written from A/B renders).
    for extra in [
        "conclusions.md",
        "beyond-thesis.md",
        "plan.md",
        "speed.md",
        "ssao.md",
    ] {
        if let Ok(c) = std::fs::read_to_string(dir.join(extra)) {
            if has_table {
                text += "\n";
                text += &c;
            }
        }
    }
    std::fs::write(&md, text).with_context(|| format!("cannot write {}", md.display()))?;
    out.push(md);
    let json = dir.join("bench.json");
    // The JSON lists the outputs too.
    let mut with_outputs = report.clone();
    with_outputs.outputs = out.clone();
    with_outputs.outputs.push(json.clone());
    write_json(&json, &with_outputs)?;
    out.push(json);
    Ok(out)
}
