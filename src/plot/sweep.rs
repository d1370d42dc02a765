//! Distance against the rotation angle about one axis (paper Fig. 1).

use std::path::Path;

use plotters::prelude::*;

use super::render_png;
use crate::Result;

/// Figure size (pixels).
const SIZE: (u32, u32) = (1500, 700);
const FONT: &str = "sans-serif";
/// Width of the legend column right of the chart (pixels).
const LEGEND_WIDTH: u32 = 340;
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// [`plot_sweep_labeled`] with the axis labels "rotation angle about the axis (°)" and
/// "distance to the ground truth (model units)".
pub fn plot_sweep(path: &Path, curves: &[(String, Vec<(f64, f64)>)], title: &str) -> Result<()> {
    plot_sweep_labeled(
        path,
        curves,
        title,
        "rotation angle about the axis (°)",
        "distance to the ground truth (model units)",
    )
}

/// Writes a 1500×700 PNG of one or more curves `(label, [(angle_deg, value)])` over
/// 0–360°, with a legend (in a column of its own, right of the chart) and the given axis labels, atomically. Non-finite values are
/// skipped.
pub fn plot_sweep_labeled(
    path: &Path,
    curves: &[(String, Vec<(f64, f64)>)],
    title: &str,
    x_label: &str,
    y_label: &str,
) -> Result<()> {
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let (lo, hi) = curves
        .iter()
        .flat_map(|(_, c)| c.iter().filter(finite))
        .fold((0.0f64, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let hi = if hi.is_finite() && hi > lo {
        hi
    } else {
        lo + 1.0
    };
    let pad = 0.06 * (hi - lo);
    let span = hi - lo;
    render_png(path, SIZE, |root| {
        root.fill(&WHITE)?;
        let body = root.titled(title, (FONT, 28).into_font().color(&BLACK))?;
        // The legend gets its own column right of the chart, so it never hides a curve.
        let (w, _) = body.dim_in_pixel();
        let (plot_area, legend_area) = body.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(
                0f64..360f64,
                (lo - if lo < 0.0 { pad } else { 0.0 })..(hi + pad),
            )?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .axis_desc_style((FONT, 20))
            .label_style((FONT, 16))
            .x_labels(13)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| crate::util::format_value(*y, span))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()?;
        for (i, (_, pts)) in curves.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let pts: Vec<(f64, f64)> = pts.iter().filter(finite).copied().collect();
            chart.draw_series(LineSeries::new(pts, colour.stroke_width(3)))?;
        }
        draw_legend(&legend_area, curves)?;
        Ok(())
    })
}

/// The legend, one line per curve (wrapped at about 30 characters), top-down in its own column.
fn draw_legend(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    curves: &[(String, Vec<(f64, f64)>)],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let style = TextStyle::from((FONT, 17).into_font()).color(&BLACK);
    let mut y = 40i32;
    for (i, (label, _)) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        area.draw(&PathElement::new(
            vec![(8, y + 9), (40, y + 9)],
            colour.stroke_width(3),
        ))?;
        for line in wrap(label, 30) {
            area.draw(&Text::new(line, (48, y), style.clone()))?;
            y += 21;
        }
        y += 10;
    }
    Ok(())
}

/// Splits `text` at spaces into lines of at most about `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}
