//! The Pareto plot (plotters, bitmap backend, PNG written with `image`): frame time
//! against final-image FLIP for the sweep rows, one colour per scene, each scene's
//! Pareto-optimal configurations filled and joined, the thesis' configurations drawn as
//! labelled squares.
//!
//! Text uses an embedded subset of DejaVu Sans (`DejaVuSans-subset.ttf`, licence in
//! `DejaVuSans-LICENSE.txt`), so no system fonts are needed.

use super::{ParetoMetric, Row, TimeBasis};
use anyhow::{anyhow, Context as _, Result};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;

static FONT: &[u8] = include_bytes!("DejaVuSans-subset.ttf");
const FAMILY: &str = "sans-serif";

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            log::warn!("the embedded plot font could not be loaded");
        }
    });
}

/// Plot size in pixels.
pub const WIDTH: u32 = 1000;
pub const HEIGHT: u32 = 680;

/// One colour per scene (colour-blind-friendly Okabe-Ito order).
const COLOURS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
];

/// Draw the plot of the `sweep` rows to `path`; Ok(false) (nothing written) when there
/// is no sweep row with finite time and error.
pub fn pareto_plot(
    path: &Path,
    rows: &[Row],
    basis: TimeBasis,
    metric: ParetoMetric,
) -> Result<bool> {
    let rows: Vec<&Row> = rows
        .iter()
        .filter(|r| {
            r.group == "sweep"
                && r.time_ms.is_finite()
                && r.time_ms > 0.0
                && r.pareto_error(metric).is_finite()
        })
        .collect();
    if rows.is_empty() {
        return Ok(false);
    }
    register_font();
    let mut buf = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    draw(&mut buf, &rows, basis, metric)
        .map_err(|e| anyhow!("cannot draw the Pareto plot: {e}"))?;
    image::save_buffer(path, &buf, WIDTH, HEIGHT, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(true)
}

/// 1-2-5 ticks per decade inside [lo, hi], or finer ones when that gives fewer than 4.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let in_range = |mults: &[f64]| -> Vec<f64> {
        let mut v = Vec::new();
        let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        for k in k0..=k1 {
            for m in mults {
                let t = m * 10f64.powi(k);
                if t >= lo && t <= hi {
                    v.push(t);
                }
            }
        }
        v
    };
    let v = in_range(&[1.0, 2.0, 5.0]);
    if v.len() >= 4 {
        return v;
    }
    let v = in_range(&[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    if v.len() >= 3 {
        return v;
    }
    // Less than a factor 1.5 wide: evenly spaced.
    (0..=4).map(|i| lo + (hi - lo) * i as f64 / 4.0).collect()
}

fn tick_label(v: f64) -> String {
    if v >= 10.0 {
        format!("{v:.0}")
    } else if v >= 1.0 {
        let s = format!("{v:.1}");
        s.trim_end_matches(".0").to_string()
    } else {
        format!("{v:.2}")
    }
}

fn flip_label(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v >= 0.1 {
        format!("{v:.2}")
    } else if v >= 0.01 {
        format!("{v:.3}")
    } else if v >= 0.001 {
        format!("{v:.4}")
    } else {
        format!("{v:.1e}")
    }
}

fn draw(
    buf: &mut [u8],
    rows: &[&Row],
    basis: TimeBasis,
    metric: ParetoMetric,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(buf, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;

    let tmin = rows.iter().map(|r| r.time_ms).fold(f64::INFINITY, f64::min);
    let tmax = rows.iter().map(|r| r.time_ms).fold(0.0, f64::max);
    let fmax = rows
        .iter()
        .map(|r| r.pareto_error(metric))
        .fold(0.0, f64::max);
    let fmin = rows
        .iter()
        .map(|r| r.pareto_error(metric))
        .filter(|&f| f > 0.0)
        .fold(f64::INFINITY, f64::min);
    let (x0, x1) = (tmin / 1.15, tmax * 1.15);
    // Log error axis (scenes differ by orders of magnitude), with the top quarter free
    // for the legend.
    let fmax = fmax.max(1e-5);
    let y0 = (fmin.min(fmax) / 1.4).max(1e-6);
    let (lo, hi) = (y0.log10(), fmax.log10().max(y0.log10() + 0.3));
    let y1 = 10f64.powf(hi + 0.4 * (hi - lo));
    let (w, h) = (rows[0].width, rows[0].height);
    let caption = format!("Frame time vs final-image error ({w}x{h}, lavapipe)");

    let mut chart = ChartBuilder::on(&root)
        .caption(caption, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(ticks(x0, x1)),
            (y0..y1).log_scale().with_key_points(ticks(y0, y1)),
        )
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(match basis {
            TimeBasis::Gpu => "frame time, ms (sum of per-pass median GPU times, log scale)",
            TimeBasis::Wall => "frame time, ms (median CPU wall time per frame, log scale)",
        })
        .y_desc(match metric {
            ParetoMetric::GtFlip => {
                "mean FLIP of the final image vs path-traced ground truth (log)"
            }
            ParetoMetric::ExactFlip => "mean FLIP of the final image vs the exact RSM model (log)",
        })
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| flip_label(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;

    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    for (i, scene) in scenes.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let pts: Vec<&&Row> = rows.iter().filter(|r| r.scene == *scene).collect();
        let xy = |r: &Row| (r.time_ms, r.pareto_error(metric));
        // Every configuration: hollow circle.
        chart
            .draw_series(
                pts.iter()
                    .map(|r| Circle::new(xy(r), 4, colour.stroke_width(2))),
            )
            .map_err(|x| e(&x))?
            .label(format!("{scene} ({} faces)", pts[0].faces))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
        // The front: joined, filled.
        let mut front: Vec<(f64, f64)> = pts.iter().filter(|r| r.pareto).map(|r| xy(r)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(front.clone(), colour.stroke_width(2)))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(front.iter().map(|&p| Circle::new(p, 6, colour.filled())))
            .map_err(|x| e(&x))?;
        // The thesis' configurations: labelled squares.
        chart
            .draw_series(pts.iter().filter(|r| r.config.thesis).map(|r| {
                EmptyElement::at(xy(r))
                    + Rectangle::new([(-7, -7), (7, 7)], BLACK.stroke_width(2))
                    + Text::new(
                        r.config.name.clone(),
                        // 400 below the marker, the others above: the two often coincide.
                        if r.config.settings.indirect.samples >= 400 {
                            (9, 4)
                        } else {
                            (9, -18)
                        },
                        (FAMILY, 14).into_font(),
                    )
            }))
            .map_err(|x| e(&x))?;
    }
    // Legend entries for the markers.
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(|x| e(&x))?
        .label("Pareto-optimal (joined)")
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.filled()));
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(|x| e(&x))?
        .label("thesis configuration (ξ1² weights, box blur)")
        .legend(|(x, y)| Rectangle::new([(x + 3, y - 7), (x + 17, y + 7)], BLACK.stroke_width(2)));
    finish(chart, &root)
}

/// Draw the legend (top right) and write the drawing to its buffer.
fn finish<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    mut chart: ChartContext<'a, DB, CT>,
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FAMILY, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| x.to_string())?;
    root.present().map_err(|x| x.to_string())
}

/// A line per series of `y` against its index (frame 0, 1, …) to `path`, linear axes,
/// with the legend top right. Non-finite values are left out of the line.
pub fn series_plot(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    register_font();
    let mut buf = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    draw_series(&mut buf, title, x_desc, y_desc, series)
        .map_err(|e| anyhow!("cannot draw {}: {e}", path.display()))?;
    image::save_buffer(path, &buf, WIDTH, HEIGHT, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write {}", path.display()))
}

fn draw_series(
    buf: &mut [u8],
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<f64>)],
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(buf, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = series
        .iter()
        .map(|(_, v)| v.len())
        .max()
        .unwrap_or(0)
        .max(2);
    let ymax = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-6);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(0.0..(n - 1) as f64, 0.0..ymax * 1.35)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| flip_label(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    for (i, (name, v)) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let pts: Vec<(f64, f64)> = v
            .iter()
            .enumerate()
            .filter(|(_, y)| y.is_finite())
            .map(|(k, &y)| (k as f64, y))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(|x| e(&x))?;
    }
    finish(chart, &root)
}
