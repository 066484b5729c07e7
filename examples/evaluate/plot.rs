// SPDX-License-Identifier: MIT OR Apache-2.0
//! OTB-style precision and success plots (PNG, plotters).
//!
//! Text needs a TrueType font registered at run time: `SPARSETRACK_FONT`, else DejaVu Sans
//! (Debian package fonts-dejavu-core). Without a font the plots are drawn without any text.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

const FONT_CANDIDATES: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a font once; true if text can be drawn.
pub fn font_available() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        let mut paths: Vec<String> = Vec::new();
        if let Ok(p) = std::env::var("SPARSETRACK_FONT") {
            // An explicit choice (even a bad one) disables the fallbacks.
            paths.push(p);
        } else {
            paths.extend(FONT_CANDIDATES.iter().map(|s| s.to_string()));
        }
        for p in paths {
            if let Ok(bytes) = std::fs::read(&p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

const COLOURS: [RGBColor; 10] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(60, 60, 60),
];

/// One curve: legend label, score shown in the legend, y values over `xs`.
pub struct Curve<'a> {
    pub label: &'a str,
    pub score: f64,
    pub ys: &'a [f64],
}

/// Width of the legend panel beside the chart: a legend inside the axes covered the curves
/// once nine trackers were compared.
const LEGEND_WIDTH: u32 = 210;
/// The y axis goes a little past 1, so a curve at 1.0 is not hidden by the frame.
const Y_MAX: f64 = 1.03;

/// Draws `curves` over `xs` into `path`; curves are ranked by score as in OTB, and the legend
/// (in that order) stands beside the chart.
pub fn draw(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    xs: &[f64],
    curves: &[Curve<'_>],
) -> Result<(), String> {
    let text = font_available();
    let x_max = xs.last().copied().unwrap_or(1.0);
    let mut order: Vec<usize> = (0..curves.len()).collect();
    let key = |i: &usize| {
        let s = curves[*i].score;
        if s.is_finite() {
            -s
        } else {
            f64::INFINITY
        }
    };
    order.sort_by(|a, b| key(a).total_cmp(&key(b)));
    let err = |e: &dyn std::fmt::Display| format!("{}: plotting failed: {e}", path.display());

    let root = BitMapBackend::new(path, (480 + LEGEND_WIDTH, 360)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (plot_area, legend_area) = root.split_horizontally(480);
    let mut builder = ChartBuilder::on(&plot_area);
    builder.margin(12);
    if text {
        builder
            .caption(title, ("sans-serif", 18))
            .x_label_area_size(36)
            .y_label_area_size(44);
    }
    let mut chart = builder
        .build_cartesian_2d(0f64..x_max, 0f64..Y_MAX)
        .map_err(|e| err(&e))?;
    let mut mesh = chart.configure_mesh();
    // no minor grid: keeps the PNGs small
    mesh.light_line_style(TRANSPARENT);
    if text {
        mesh.x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 12))
            .y_labels(7)
            .y_label_formatter(&|y| {
                if *y > 1.0 + 1e-9 {
                    String::new()
                } else {
                    format!("{y:.1}")
                }
            })
            .x_labels(11);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| err(&e))?;
    for (rank, &i) in order.iter().enumerate() {
        let c = &curves[i];
        let colour = COLOURS[i % COLOURS.len()];
        let style = ShapeStyle::from(&colour).stroke_width(if rank == 0 { 3 } else { 2 });
        chart
            .draw_series(LineSeries::new(
                xs.iter()
                    .zip(c.ys)
                    .map(|(x, y)| (*x, if y.is_finite() { *y } else { 0.0 })),
                style,
            ))
            .map_err(|e| err(&e))?;
    }
    if text {
        // the legend panel: one row per curve, best first
        for (rank, &i) in order.iter().enumerate() {
            let c = &curves[i];
            let colour = COLOURS[i % COLOURS.len()];
            let y = 40 + 20 * rank as i32;
            let style = ShapeStyle::from(&colour).stroke_width(if rank == 0 { 3 } else { 2 });
            legend_area
                .draw(&PathElement::new(vec![(4, y), (24, y)], style))
                .map_err(|e| err(&e))?;
            let score = if c.score.is_finite() {
                format!("{:.3}", c.score)
            } else {
                "–".into()
            };
            let mut label: String = c.label.chars().take(22).collect();
            if c.label.chars().count() > 22 {
                label.push('…');
            }
            legend_area
                .draw(&Text::new(
                    format!("[{score}] {label}"),
                    (30, y - 7),
                    ("sans-serif", 12).into_font().color(&BLACK),
                ))
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
