//! Distance against the rotation angle about one axis (paper Fig. 1).

use std::path::Path;

use plotters::prelude::*;

use super::render_png;
use crate::Result;

/// Figure size (pixels).
const SIZE: (u32, u32) = (1200, 700);
const FONT: &str = "sans-serif";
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

/// Writes a 1200×700 PNG of one or more curves `(label, [(angle_deg, value)])` over
/// 0–360°, with a legend and the given axis labels, atomically. Non-finite values are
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
    render_png(path, SIZE, |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 28))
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
            .y_label_formatter(&|y| format!("{y:.3}"))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()?;
        for (i, (label, pts)) in curves.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let pts: Vec<(f64, f64)> = pts.iter().filter(finite).copied().collect();
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(3)))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 28, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 18))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.5))
            .draw()?;
        Ok(())
    })
}
