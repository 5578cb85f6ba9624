//! The bench's markdown: `summary.md` (one table per scene) or, when the run has Table 5.1
//! rows, `results.md` (the reproduction of Table 5.1, the error budget, the
//! geometry-independence table, the Pareto front and the sweep tables).

use super::row::{blur_name, weights_name};
use super::{BenchReport, Row};
use std::fmt::Write as _;

fn fmt_ms(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.2}"),
        _ => "–".into(),
    }
}

fn sum_passes(r: &Row, names: &[&str]) -> Option<f64> {
    let v: Vec<f64> = names.iter().filter_map(|n| r.pass_ms(n)).collect();
    (!v.is_empty()).then(|| v.iter().sum())
}

fn ssao_ms(r: &Row) -> Option<f64> {
    sum_passes(r, &["ssao", "ssao_blur"])
}

/// The AO's rel RMSE against the ray-traced AO, or "–" for a row whose plan ran no SSAO
/// (the default AO darkens only the ambient term, so with ambient 0 it is pruned and the
/// AO image is the constant 1 its target starts as: an "error" of 1 that measures nothing).
fn ao_cell(r: &Row) -> String {
    if ssao_ms(r).is_some() {
        format!("{:.4}", r.gt.ao.all.errors.rel_rmse)
    } else {
        "–".into()
    }
}

fn indirect_ms(r: &Row) -> Option<f64> {
    sum_passes(
        r,
        &[
            "indirect_gather",
            "indirect_interpolate",
            "indirect_fallback",
        ],
    )
}

fn header(report: &BenchReport, title: &str) -> String {
    let m = &report.meta;
    let mut s = format!("# {title}\n\n");
    let _ = writeln!(s, "- Command: `{}`", m.command);
    let _ = writeln!(s, "- bounce {}", m.version);
    let _ = writeln!(
        s,
        "- Device: {} ({}), driver {}",
        m.device, m.device_type, m.driver
    );
    let _ = writeln!(s, "- Date (UTC): {}", m.date_utc);
    let _ = writeln!(
        s,
        "- Machine load: 1-minute load average {:.1} at the start, {:.1} at the end, on {} logical CPUs \
         (a load above the CPU count means other work shared the CPUs and inflated the times)",
        m.load_average[0], m.load_average[1], m.cpus
    );
    let _ = writeln!(
        s,
        "- Run time: {:.0} s; {} timed frame(s) per row after one warm-up frame (medians), in {} round(s) \
         alternating over all rows (times: the median of the rounds; `time_min_ms`/`time_max_ms` in the CSV); \
         validation messages: {}",
        m.seconds, m.frames, m.rounds.max(1), m.validation_messages
    );
    let _ = writeln!(
        s,
        "- Frame time (fps, plot, Pareto front): {}; the tables and the CSV have both the GPU sum \
         (\"GPU ms\", `frame_ms`) and the CPU wall time (\"wall ms\", `frame_wall_ms`)",
        match m.time_basis {
            super::TimeBasis::Gpu => "the sum of the per-pass median GPU times (timestamps)",
            super::TimeBasis::Wall =>
                "the median CPU wall time of record + submit + wait per frame",
        }
    );
    let _ = writeln!(
        s,
        "- References: path-traced ground truth with {} samples per pixel (pixel centres; its noise is \
         in the error budget and the `gt_noise_*` columns), exact RSM model at RSM {}²; Pareto front by {}",
        m.gt_spp,
        m.exact_rsm,
        match m.pareto_metric {
            super::ParetoMetric::GtFlip => "the final image's FLIP against the ground truth",
            super::ParetoMetric::ExactFlip => "the final image's FLIP against the exact model",
        }
    );
    if m.device_type.to_ascii_lowercase().contains("cpu") || m.device.contains("llvmpipe") {
        s += "- **These are lavapipe (CPU) numbers**: Mesa's software Vulkan rasterizer on a 2-core \
              CPU, not a GPU. Absolute times are 1-3 orders of magnitude above a GPU's and the ratios \
              between passes differ from a GPU's (no fixed-function rasterizer, no texture caches).\n";
    }
    s += "\n";
    s
}

fn sweep_table(rows: &[&Row]) -> String {
    let mut s = String::from(
        "| config | GPU ms | wall ms | rounds min–max ms | SSAO ms | indirect ms | fallback % | GT final FLIP | GT final rel RMSE (interior) | GT indirect rel RMSE (interior) | GT direct rel RMSE (interior) | AO rel RMSE | sampling: indirect rel RMSE vs exact | Pareto |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|\n",
    );
    for r in rows {
        let g = &r.gt;
        let name = if r.config.thesis {
            format!("**{}**", r.config.name)
        } else {
            r.config.name.clone()
        };
        let _ = writeln!(
            s,
            "| {name} | {:.2} | {:.2} | {:.2}–{:.2} | {} | {} | {:.2} | {:.4} | {:.4} ({:.4}) | {:.4} ({:.4}) | {:.4} ({:.4}) | {} | {:.4} | {} |",
            r.frame_ms,
            r.frame_wall_ms,
            r.time_min_ms,
            r.time_max_ms,
            fmt_ms(ssao_ms(r)),
            fmt_ms(indirect_ms(r)),
            100.0 * r.fallback_fraction,
            g.final_image.all.flip,
            g.final_image.all.errors.rel_rmse,
            g.final_image.interior.errors.rel_rmse,
            g.indirect.all.errors.rel_rmse,
            g.indirect.interior.errors.rel_rmse,
            g.direct.all.errors.rel_rmse,
            g.direct.interior.errors.rel_rmse,
            ao_cell(r),
            r.exact_indirect.rel_rmse,
            if r.pareto { "●" } else { "" }
        );
    }
    s
}

/// Scenes in first-seen order.
fn scenes(rows: &[Row]) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in rows {
        if !v.contains(&r.scene) {
            v.push(r.scene.clone());
        }
    }
    v
}

fn sweep_rows<'a>(rows: &'a [Row], scene: &str) -> Vec<&'a Row> {
    rows.iter()
        .filter(|r| r.group == "sweep" && r.scene == scene)
        .collect()
}

/// The sweep tables, one per scene, and the Pareto discussion.
fn sweep_sections(report: &BenchReport) -> String {
    let mut s = String::new();
    for scene in scenes(&report.rows) {
        let rows = sweep_rows(&report.rows, &scene);
        if rows.is_empty() {
            continue;
        }
        let r0 = rows[0];
        let _ = writeln!(
            s,
            "### {scene} ({} faces), {}x{}\n",
            r0.faces, r0.width, r0.height
        );
        s += &sweep_table(&rows);
        s += "\n";
    }
    s
}

/// Timing noise, estimated from two rows that do the same work: `base` and
/// `weights=thesis` differ only in the Eq. 3 sample weights.
fn noise_text(report: &BenchReport) -> String {
    let mut parts = Vec::new();
    for scene in scenes(&report.rows) {
        let rows = sweep_rows(&report.rows, &scene);
        let find = |n: &str| rows.iter().find(|r| r.config.name == n);
        if let (Some(a), Some(b)) = (find("base"), find("weights=thesis")) {
            let d = (a.time_ms - b.time_ms).abs() / a.time_ms.min(b.time_ms);
            parts.push(format!("{:.0} % ({scene})", 100.0 * d));
        }
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(
        "Timing noise: `base` and `weights=thesis` do identical work (they differ only in the Eq. 3 \
         weights), yet their frame times differ by {} in this run; smaller differences between rows are \
         not significant. The errors are deterministic.\n\n",
        parts.join(", ")
    )
}

/// Pareto-optimal configurations per scene and where the thesis' ones stand.
fn pareto_text(report: &BenchReport) -> String {
    let metric = report.meta.pareto_metric;
    let err = |r: &Row| r.pareto_error(metric);
    let mut s = String::new();
    for scene in scenes(&report.rows) {
        let rows = sweep_rows(&report.rows, &scene);
        if rows.is_empty() {
            continue;
        }
        let mut front: Vec<&Row> = rows.iter().copied().filter(|r| r.pareto).collect();
        front.sort_by(|a, b| a.time_ms.total_cmp(&b.time_ms));
        let names: Vec<String> = front
            .iter()
            .map(|r| {
                format!(
                    "{} ({:.1} ms, FLIP {:.4})",
                    r.config.name,
                    r.time_ms,
                    err(r)
                )
            })
            .collect();
        let _ = writeln!(s, "- **{scene}** — Pareto-optimal: {}.", names.join(", "));
        for t in rows.iter().filter(|r| r.config.thesis) {
            let (ms, flip) = (t.time_ms, err(t));
            if t.pareto {
                let _ = writeln!(
                    s,
                    "  - {} ({ms:.1} ms, FLIP {flip:.4}) is on the front.",
                    t.config.name
                );
                continue;
            }
            // The front's best error at no more time, and its fastest at no more error.
            let better = front
                .iter()
                .filter(|f| f.time_ms <= ms)
                .min_by(|a, b| err(a).total_cmp(&err(b)));
            let faster = front
                .iter()
                .filter(|f| err(f) <= flip)
                .min_by(|a, b| a.time_ms.total_cmp(&b.time_ms));
            let mut parts = Vec::new();
            if let Some(b) = better {
                parts.push(format!(
                    "{} reaches FLIP {:.4} ({:+.0} %) in {:.1} ms",
                    b.config.name,
                    err(b),
                    100.0 * (err(b) / flip - 1.0),
                    b.time_ms
                ));
            }
            if let Some(f) = faster {
                parts.push(format!(
                    "{} matches its error in {:.1} ms ({:+.0} %)",
                    f.config.name,
                    f.time_ms,
                    100.0 * (f.time_ms / ms - 1.0)
                ));
            }
            let _ = writeln!(
                s,
                "  - {} ({ms:.1} ms, FLIP {flip:.4}) is dominated: {}.",
                t.config.name,
                parts.join("; ")
            );
        }
    }
    s
}

const REFERENCES_NOTE: &str = "References. **Ground truth** (`gt_*`, the errors that rank rows): one path-traced \
image per scene and resolution (`bounce reference groundtruth`: CPU, direct light and exactly one diffuse bounce, \
both with shadow rays, rays through pixel centres, float albedo), rendered once with a fixed sample count and \
independent of every row's settings; its own noise (relative RMS error from its two half-sample images) is listed \
with it. Rows are compared on the final image, the direct light (shadow-map error), the indirect irradiance E \
(`--view indirect`, no AO), the indirect term as composited (final − direct = albedo · E/π · AO) against the true \
indirect radiance, and the AO against the ray-traced AO (`reference::ao`, the same radius and linear falloff as \
SSAO). Each on all geometry pixels and, in parentheses or the `_interior` columns, on interior pixels (no \
silhouette, crease or depth step within one pixel), where a pixel-centre rasterizer and the reference are \
comparable pixel for pixel. **Sampling error** (`exact_*`): the indirect irradiance against the exact model, Eq. 2 \
summed over every texel of an RSM of one fixed size for all rows, i.e. the error of sampling (Eq. 3) and \
interpolation against the model they approximate, blind to the model's own bias (no visibility for pixel \
lights; for a row with `--visibility` the column also holds the leaks its visibility removes). RMSE, relative RMSE (RMSE / RMS of the reference) and PSNR (peak max(1, reference maximum)) are over the \
pixels named; FLIP is NVIDIA's FLIP (`nv-flip`, 67 pixels per degree) of the tone-mapped sRGB images, averaged \
over the same pixels.\n";

/// The error budget of each scene's base configuration (the sweep's `base` row, else the
/// first indirect Table 5.1 row): what the ground truth's error is made of.
fn error_budget(report: &BenchReport) -> String {
    let mut s = String::from(
        "| scene | at | config | GT noise (indirect) | model bias: exact vs GT, indirect rel RMSE (interior) | \
         exact / GT light | row vs exact (sampling, interpolation, visibility) | total: row vs GT, indirect rel RMSE (interior) | \
         row / GT light | shadow map: direct vs GT (interior) | AO vs ray-traced | final vs GT: rel RMSE (interior), FLIP |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for scene in scenes(&report.rows) {
        let here: Vec<&Row> = report.rows.iter().filter(|r| r.scene == scene).collect();
        let base = here
            .iter()
            .find(|r| r.group == "sweep" && r.config.name == "base")
            .or_else(|| here.iter().find(|r| r.config.settings.indirect.enabled));
        let Some(r) = base else { continue };
        let g = &r.gt;
        let _ = writeln!(
            s,
            "| {scene} | {}x{} | {} | {:.4} | {:.4} ({:.4}) | {:.3} | {:.4} | {:.4} ({:.4}) | {:.3} | {:.4} ({:.4}) | {} | {:.4} ({:.4}), {:.4} |",
            r.error_width,
            r.error_height,
            r.config.name,
            r.gt_noise.irradiance,
            r.model_bias.all.errors.rel_rmse,
            r.model_bias.interior.errors.rel_rmse,
            r.model_ratio,
            r.exact_indirect.rel_rmse,
            g.indirect.all.errors.rel_rmse,
            g.indirect.interior.errors.rel_rmse,
            r.indirect_ratio,
            g.direct.all.errors.rel_rmse,
            g.direct.interior.errors.rel_rmse,
            ao_cell(r),
            g.final_image.all.errors.rel_rmse,
            g.final_image.interior.errors.rel_rmse,
            g.final_image.all.flip,
        );
    }
    s
}

const BUDGET_NOTE: &str = "What each scene's indirect-light error against the path-traced ground truth is made of, \
for its base configuration: the **model bias** (the exact RSM model — the thesis' Eq. 2 over every texel, pixel \
lights without visibility — against the ground truth: no sample count of the thesis' gather gets below it), the \
**row against the exact model**, and the **total** (the row against the ground truth); beside them the \
**shadow-map** error of the direct light and the **AO** error. For a row without pixel-light visibility the middle \
column is its sampling and interpolation error; for a row with it (`--visibility`, the default) it \
is that error plus the light the visibility removes, so such a row can lie below the model bias. \"light\" \
columns: mean indirect irradiance over the geometry relative to the ground truth's (above 1: light leaks through \
occluders). The ground truth's own noise is the first column: differences below it are not significant.\n\n";

/// `summary.md`: header and one sweep table per scene.
pub fn summary_markdown(report: &BenchReport) -> String {
    let mut s = header(report, &format!("bounce bench ({:?})", report.meta.preset));
    s += REFERENCES_NOTE;
    s += "\n## Error budget against the ground truth\n\n";
    s += BUDGET_NOTE;
    s += &error_budget(report);
    s += "\n## Sweep\n\n";
    s += &sweep_sections(report);
    s += "## Pareto front (frame time vs final-image FLIP)\n\n![Pareto plot](pareto.png)\n\n";
    s += &noise_text(report);
    s += &pareto_text(report);
    s
}

/// Thesis Table 5.1 (Lin 2010): scene → (faces, [(resolution, DL+SSAO fps, [(RSM
/// samples, low-res, fps, +%)])]).
type ThesisScene = (
    &'static str,
    u32,
    [(&'static str, u32, [(u32, &'static str, u32, u32); 2]); 2],
);
const THESIS: [(&str, ThesisScene); 4] = [
    (
        "car",
        (
            "Ford",
            11_878,
            [
                (
                    "512x512",
                    724,
                    [(200, "64x64", 288, 60), (400, "64x64", 146, 79)],
                ),
                (
                    "1024x768",
                    433,
                    [(200, "128x96", 66, 84), (400, "128x96", 38, 91)],
                ),
            ],
        ),
    ),
    (
        "windmill",
        (
            "Windmill",
            50_176,
            [
                (
                    "512x512",
                    592,
                    [(200, "64x64", 366, 38), (400, "64x64", 190, 68)],
                ),
                (
                    "1024x768",
                    383,
                    [(200, "128x96", 120, 68), (400, "128x96", 67, 82)],
                ),
            ],
        ),
    ),
    (
        "bunny",
        (
            "Bunny",
            130_196,
            [
                (
                    "512x512",
                    411,
                    [(200, "64x64", 349, 15), (400, "64x64", 181, 53)],
                ),
                (
                    "1024x768",
                    265,
                    [(200, "128x96", 76, 71), (400, "128x96", 47, 82)],
                ),
            ],
        ),
    ),
    (
        "buddha",
        (
            "Buddha",
            86_138,
            [
                (
                    "512x512",
                    452,
                    [(200, "64x64", 347, 23), (400, "64x64", 181, 60)],
                ),
                (
                    "1024x768",
                    310,
                    [(200, "128x96", 74, 77), (400, "128x96", 50, 83)],
                ),
            ],
        ),
    ),
];

fn thesis_entry(scene: &str, res: &str, samples: u32) -> Option<(u32, u32, u32)> {
    let (_, (_, _, table)) = THESIS.iter().find(|(k, _)| *k == scene)?;
    let (_, dl, ind) = table.iter().find(|(r, _, _)| *r == res)?;
    let (_, _, fps, pct) = ind.iter().find(|(n, ..)| *n == samples)?;
    Some((*dl, *fps, *pct))
}

/// The thesis' "+%": the fps drop from DL + SSAO to indirect, (fps_dl − fps_ind)/fps_dl.
pub fn fps_drop_percent(dl_ms: f64, ind_ms: f64) -> f64 {
    let (a, b) = (1000.0 / dl_ms, 1000.0 / ind_ms);
    (a - b) / a * 100.0
}

fn table51(report: &BenchReport) -> String {
    let mut s = String::from(
        "| Scene (faces) | Resolution | SSAO samples | DL+SSAO ms (fps) | RSM samples | Low-res | Indirect ms (fps) | +% | Thesis fps DL / ind / +% | AO rel RMSE | GT indirect rel RMSE (interior) | GT final rel RMSE (interior) | GT final FLIP | sampling: indirect vs exact |\n\
         |---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let rows: Vec<&Row> = report.rows.iter().filter(|r| r.group == "table").collect();
    for scene in scenes(&report.rows) {
        for t in &report.meta.table {
            let at = |r: &&&Row| r.scene == scene && (r.width, r.height) == (t.width, t.height);
            let here: Vec<&&Row> = rows.iter().filter(at).collect();
            let Some(dl) = here.iter().find(|r| !r.config.settings.indirect.enabled) else {
                continue;
            };
            let res = format!("{}x{}", t.width, t.height);
            for (k, r) in here
                .iter()
                .filter(|r| r.config.settings.indirect.enabled)
                .enumerate()
            {
                let c = &r.config;
                let low = format!(
                    "{}x{}",
                    t.width.div_ceil(c.settings.indirect.scale),
                    t.height.div_ceil(c.settings.indirect.scale)
                );
                let thesis = thesis_entry(&scene, &res, c.settings.indirect.samples)
                    .map(|(a, b, p)| format!("{a} / {b} / {p}"))
                    .unwrap_or_else(|| "–".into());
                let g = &r.gt;
                let (scene_cell, res_cell, dl_cell, ssao_cell) = if k == 0 {
                    (
                        format!("{scene} ({})", r.faces),
                        res.clone(),
                        format!("{:.1} ({:.1})", dl.time_ms, 1000.0 / dl.time_ms),
                        dl.config.settings.ssao.samples.to_string(),
                    )
                } else {
                    Default::default()
                };
                let _ = writeln!(
                    s,
                    "| {scene_cell} | {res_cell} | {ssao_cell} | {dl_cell} | {} | {low} | {:.1} ({:.1}) | {:.0} | {thesis} | {:.4} | {:.4} ({:.4}) | {:.4} ({:.4}) | {:.4} | {:.4} |",
                    c.settings.indirect.samples,
                    r.time_ms,
                    1000.0 / r.time_ms,
                    fps_drop_percent(dl.time_ms, r.time_ms),
                    g.ao.all.errors.rel_rmse,
                    g.indirect.all.errors.rel_rmse,
                    g.indirect.interior.errors.rel_rmse,
                    g.final_image.all.errors.rel_rmse,
                    g.final_image.interior.errors.rel_rmse,
                    g.final_image.all.flip,
                    r.exact_indirect.rel_rmse
                );
            }
        }
    }
    s
}

fn geometry_table(report: &BenchReport) -> String {
    let mut s = String::new();
    let passes = [
        ("rsm", "RSM"),
        ("gbuffer", "G-buffer"),
        ("ssao", "SSAO"),
        ("ssao_blur", "SSAO blur"),
        ("indirect_gather", "gather"),
        ("indirect_interpolate", "interpolation"),
        ("indirect_fallback", "fallback"),
        ("composite", "composite"),
    ];
    for t in &report.meta.table {
        let mut rows: Vec<&Row> = report
            .rows
            .iter()
            .filter(|r| {
                r.group == "table"
                    && (r.width, r.height) == (t.width, t.height)
                    && r.config.settings.indirect.enabled
                    && r.config.settings.indirect.samples == 200
            })
            .collect();
        if rows.is_empty() {
            continue;
        }
        rows.sort_by_key(|r| r.faces);
        let _ = writeln!(
            s,
            "**{}x{}, 200 RSM samples at 1/8 resolution** (median ms per pass):\n",
            t.width, t.height
        );
        s += "| Scene | Faces |";
        for (_, label) in passes {
            let _ = write!(s, " {label} |");
        }
        s += " fallback % | GPU sum | wall |\n|---|---:|";
        s += &"---:|".repeat(passes.len() + 3);
        s += "\n";
        for r in &rows {
            let _ = write!(s, "| {} | {} |", r.scene, r.faces);
            for (name, _) in passes {
                let _ = write!(s, " {} |", fmt_ms(r.pass_ms(name)));
            }
            let _ = writeln!(
                s,
                " {:.2} | {:.2} | {:.2} |",
                100.0 * r.fallback_fraction,
                r.frame_ms,
                r.frame_wall_ms
            );
        }
        // Spread (max / min) of each pass over the scenes.
        let _ = write!(s, "| max/min | {:.1}× |", {
            let f: Vec<f64> = rows.iter().map(|r| r.faces as f64).collect();
            spread(&f)
        });
        for (name, _) in passes {
            let v: Vec<f64> = rows.iter().filter_map(|r| r.pass_ms(name)).collect();
            let _ = write!(s, " {:.1}× |", spread(&v));
        }
        let fr: Vec<f64> = rows.iter().map(|r| r.frame_ms).collect();
        let fw: Vec<f64> = rows.iter().map(|r| r.frame_wall_ms).collect();
        let _ = writeln!(s, " | {:.1}× | {:.1}× |\n", spread(&fr), spread(&fw));
    }
    s
}

fn spread(v: &[f64]) -> f64 {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo > 0.0 {
        hi / lo
    } else {
        f64::NAN
    }
}

/// `results.md`: Table 5.1 reproduced, the geometry-independence table, the Pareto plot
/// and the sweep tables.
pub fn results_markdown(report: &BenchReport) -> String {
    let m = &report.meta;
    let mut s = header(
        report,
        "Results: Table 5.1 of Lin 2010 on lavapipe, and a frame-time/error sweep",
    );
    let table_rows: Vec<&Row> = report.rows.iter().filter(|r| r.group == "table").collect();
    let cfg = table_rows
        .iter()
        .find(|r| r.config.settings.indirect.enabled)
        .map(|r| &r.config);
    s += "## Table 5.1, reproduced\n\n";
    if let Some(c) = cfg {
        let errs: Vec<String> = m
            .table
            .iter()
            .map(|t| {
                format!(
                    "{}x{} at {}x{}",
                    t.width, t.height, t.error_width, t.error_height
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "Timings at full resolution; RSM {}² (the thesis does not state its RSM size), SSAO {} samples with the \
             thesis' {} blur, the thesis' ξ1² sample weights (`--rsm-weights {}`), interpolation from 1/{} resolution. \
             **The error columns are measured at a reduced resolution** — {} (same settings) — against the \
             path-traced ground truth (indirect irradiance and final image; in parentheses on interior pixels) and, in \
             the last column, against the exact RSM model (the sampling error); the thesis has no error columns. \
             fps = 1000 / frame ms ({}); \"+%\" is computed as in the thesis, the fps drop \
             (fps_DL − fps_ind) / fps_DL · 100. The thesis' own numbers (GTX 295, its face counts: Ford 11,878, \
             Windmill 50,176, Bunny 130,196, Buddha 86,138) are given for comparison.\n",
            c.settings.shadow_map_size,
            c.settings.ssao.samples,
            blur_name(c.settings.ssao.blur),
            weights_name(c.settings.indirect.weights),
            c.settings.indirect.scale,
            errs.join(", "),
            match m.time_basis {
                super::TimeBasis::Gpu => "sum of the per-pass median GPU times",
                super::TimeBasis::Wall => "median CPU wall time per frame",
            }
        );
    }
    s += &table51(report);
    s += "\n## Error budget against the ground truth\n\n";
    s += BUDGET_NOTE;
    s += &error_budget(report);
    s += "\n## Geometry independence (thesis §5: \"the performance does not depend on the geometry complexity\")\n\n";
    s += "Per-pass GPU time of the 200-sample configuration against the face count. The screen-space passes \
          (SSAO, blur, gather, interpolation, fallback, composite) should not depend on the face count; the RSM and \
          G-buffer passes rasterize the geometry and do. The last row is each column's spread (max / min) over the \
          scenes.\n\n";
    s += &geometry_table(report);
    if report.rows.iter().any(|r| r.group == "sweep") {
        let _ = writeln!(
            s,
            "## Frame time against final-image error (sweep at {}x{})\n",
            m.sweep_width, m.sweep_height
        );
        s += "One axis at a time around the base configuration (the renderer's defaults: 200 RSM samples \
              at 1/8 resolution with interpolation, unbiased weights, pixel-light visibility through the RSM \
              and camera depth, per-pixel rotation, the low-res denoise, the plane test, the hierarchical \
              fallback, sRGB albedo, AO on the ambient term only (so with ambient 0 no SSAO runs and its \
              axes change nothing), RSM 256²), plus the thesis' configurations (**bold**; ξ1² weights, \
              box blur) and the renderer with the techniques beyond the thesis off (`techniques-off`). Filled markers: Pareto-optimal (no other \
              configuration of the scene is both faster and more accurate). Squares: the thesis' configurations.\n\n\
              ![Pareto plot: frame time against final-image FLIP vs the ground truth](pareto.png)\n\n";
        s += &noise_text(report);
        s += &pareto_text(report);
        s += "\n";
        s += &sweep_sections(report);
    }
    s += "## Method\n\n";
    s += REFERENCES_NOTE;
    let computed = report.references_computed();
    let _ = writeln!(
        s,
        "\nReferences: {} looked up, {computed} computed in this run, the others read from the cache.",
        report.references.len()
    );
    s += "Every row is in `bench.csv` / `bench.json` (all passes, fallback fraction, all error measures).\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fps_drop_is_the_thesis_formula() {
        // Ford 512x512: 724 fps DL, 288 fps indirect → 60 %.
        let p = fps_drop_percent(1000.0 / 724.0, 1000.0 / 288.0);
        assert!((p - 60.2).abs() < 0.1, "{p}");
        assert_eq!(thesis_entry("bunny", "1024x768", 400), Some((265, 47, 82)));
    }
}
