//! The three-panel validation figure.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian3d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{DrawResult, render_png, viridis};
use crate::Result;
use crate::gp::{GpMetric, GroupedPrimitives};
use crate::landscape::{Landscape, MinimumKind, MinimumRecord, ValidateReport};
use crate::so3::rotation_vector;
use crate::symmetry::SymmetrySet;

/// Figure size (pixels).
const SIZE: (u32, u32) = (1800, 600);
/// At most this many landscape samples are drawn.
const MAX_POINTS: usize = 20_000;
/// Group colours (Tableau 10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const CORRECT: RGBColor = RGBColor(0, 170, 60);
const INCORRECT: RGBColor = RGBColor(220, 20, 30);
const EXPECTED: RGBColor = RGBColor(30, 60, 200);
const FONT: &str = "sans-serif";
/// A minimum within this angle of π is drawn at both ±v (2°: refined minima of half-turns sit
/// within hundredths of a degree of π).
const SLACK: f64 = 2.0 * PI / 180.0;

/// The inputs of [`plot_validation`].
#[derive(Debug, Clone, Copy)]
pub struct ValidationPlot<'a> {
    /// Figure title (e.g. "cube — AGPD, 10⁶ super-Fibonacci samples").
    pub title: &'a str,
    /// Name of the distance, used in panel (b)'s caption ("AGPD", "ADD-S", …).
    pub metric: &'a str,
    /// The grouped primitives in the model frame (group 0 = centroid).
    pub groups: &'a [Vec<Point3<f64>>],
    /// Rotation vectors of the landscape samples (radians, |v| ≤ π).
    pub rotation_vectors: &'a [Vector3<f64>],
    /// The distance at each sample (same order as `rotation_vectors`).
    pub values: &'a [f64],
    /// The classified minima (from a [`ValidateReport`]).
    pub minima: &'a [MinimumRecord],
    /// The symmetry set as rotation vectors (see [`expected_rotation_vectors`]).
    pub expected: &'a [Vector3<f64>],
}

/// The rotation vectors of a symmetry set, for panel (c): each discrete element (a rotation
/// by π twice, at ±v, as it appears in the ball), continuous circles sampled with
/// `circle_steps` points. Empty for a spherical set.
pub fn expected_rotation_vectors(set: &SymmetrySet, circle_steps: usize) -> Vec<Vector3<f64>> {
    if set.spherical {
        return Vec::new();
    }
    let mut out = Vec::new();
    for q in set.elements(circle_steps.max(1)) {
        push_with_antipode(&mut out, rotation_vector(&q), 1e-6);
    }
    out
}

/// Pushes v, and −v too when |v| ≥ π − `slack` (the same rotation on the ball's boundary).
fn push_with_antipode(out: &mut Vec<Vector3<f64>>, v: Vector3<f64>, slack: f64) {
    out.push(v);
    if v.norm() >= PI - slack {
        out.push(-v);
    }
}

/// Draws the validation figure for a report in one call: the GP, a ≤ 20 000-sample subsample
/// of `landscape`, `report.minima` and `set`'s elements (circles with 72 points).
pub fn plot_validation_report(
    path: &Path,
    gp: &GroupedPrimitives,
    landscape: &Landscape,
    report: &ValidateReport,
    set: &SymmetrySet,
) -> Result<()> {
    let stride = landscape.len().div_ceil(MAX_POINTS).max(1);
    let rv: Vec<Vector3<f64>> = landscape
        .samples
        .iter()
        .step_by(stride)
        .map(rotation_vector)
        .collect();
    let values: Vec<f64> = landscape.values.iter().step_by(stride).copied().collect();
    let expected = expected_rotation_vectors(set, 72);
    let metric = if report.metric.is_empty() {
        match gp.metric {
            GpMetric::Agpd => "AGPD",
            GpMetric::Mgpd => "MGPD",
        }
    } else {
        report.metric.as_str()
    };
    let verdict = if report.valid {
        "valid".to_string()
    } else {
        format!(
            "{} incorrect, {} missed",
            report.incorrect_minima,
            report.missed_symmetries.len()
        )
    };
    // A certified loss names what it replaced, so that the figure says why it is not A(M)GPD.
    let certified = report.certificate.as_ref().map_or(String::new(), |c| {
        let rejected: Vec<&str> = c.rejected.iter().map(|r| r.metric.name()).collect();
        if rejected.is_empty() {
            " (certified)".to_string()
        } else {
            format!(" (certified; rejected {})", rejected.join(", "))
        }
    });
    let title = format!(
        "{} — category {}, {}{certified}, {} samples: {}, {}",
        report.source,
        report.category,
        metric,
        report.samples,
        report.minima_summary(),
        verdict
    );
    plot_validation(
        path,
        &ValidationPlot {
            title: &title,
            metric,
            groups: &gp.groups,
            rotation_vectors: &rv,
            values: &values,
            minima: &report.minima,
            expected: &expected,
        },
    )
}

/// Writes the three-panel validation figure (1800×600 PNG) to `path`, atomically.
///
/// (a) the grouped primitives, an orthographic 3-D view, one colour per group, with thin lines
/// from the centroid; (b) at most 20 000 samples (an even subsample) at their rotation vectors,
/// coloured by value with [`viridis`] (darker = smaller; low values drawn last so that valleys
/// show through) and a colour bar; (c) the ball with the minima — green = correct, red =
/// incorrect, large markers; circle minima as chains of green dots; a rotation by π at both
/// ±v — and the expected symmetry elements as small hollow blue circles.
pub fn plot_validation(path: &Path, plot: &ValidationPlot<'_>) -> Result<()> {
    render_png(path, SIZE, |root| {
        root.fill(&WHITE)?;
        let body = root.titled(plot.title, (FONT, 26).into_font().color(&BLACK))?;
        let panels = body.split_evenly((1, 3));
        draw_gp_panel(&panels[0], plot.groups)?;
        draw_landscape_panel(&panels[1], plot)?;
        draw_minima_panel(&panels[2], plot)?;
        Ok(())
    })
}

/// Model coordinates (x, y, z) → chart coordinates. Plotters draws its Y axis vertically, so
/// the model's z goes there; the cyclic permutation (x, y, z) → (y, z, x) keeps handedness.
fn p3(x: f64, y: f64, z: f64) -> (f64, f64, f64) {
    (y, z, x)
}

/// [`p3`] of a vector.
fn pv(v: &Vector3<f64>) -> (f64, f64, f64) {
    p3(v.x, v.y, v.z)
}

/// A 3-D Cartesian coordinate system with f64 axes.
type Ball3d = Cartesian3d<RangedCoordf64, RangedCoordf64, RangedCoordf64>;

/// The ball view shared by panels (b) and (c).
type BallChart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Ball3d>;

fn set_view<DB: DrawingBackend>(chart: &mut ChartContext<'_, DB, Ball3d>) {
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.65;
        p.scale = 0.78;
        p.into_matrix()
    });
}

fn ball_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    caption: &str,
) -> std::result::Result<BallChart<'a, 'b>, Box<dyn std::error::Error>> {
    let r = PI * 1.02;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 20))
        .margin(12)
        .build_cartesian_3d(-r..r, -r..r, -r..r)?;
    set_view(&mut chart);
    chart
        .configure_axes()
        .label_style((FONT, 14))
        .light_grid_style(BLACK.mix(0.06))
        .bold_grid_style(BLACK.mix(0.15))
        .max_light_lines(1)
        .x_labels(5)
        .y_labels(5)
        .z_labels(5)
        .x_formatter(&|v| format!("{v:.1}"))
        .y_formatter(&|v| format!("{v:.1}"))
        .z_formatter(&|v| format!("{v:.1}"))
        .draw()?;
    axis_names(
        &mut chart,
        (0.0, 0.0, 0.0),
        r,
        ["vx (rad)", "vy (rad)", "vz (rad)"],
    )?;
    Ok(chart)
}

/// Writes the model axis names next to the tick labels of the chart's three axes (chart
/// centre `c` and half-extent `r`, in chart coordinates; see [`p3`] for the axis order).
fn axis_names<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Ball3d>,
    c: (f64, f64, f64),
    r: f64,
    [x, y, z]: [&str; 3],
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let style = TextStyle::from((FONT, 16).into_font()).color(&BLACK);
    // Chart X (model y) runs along the lower left edge, chart Z (model x) along the lower
    // right edge, chart Y (model z) up the left edge.
    let texts = [
        (y.to_string(), (c.0, c.1 - r, c.2 + 1.45 * r)),
        (x.to_string(), (c.0 + 1.45 * r, c.1 - r, c.2)),
        (z.to_string(), (c.0 - r, c.1 + 1.12 * r, c.2 + r)),
    ];
    chart.draw_series(
        texts
            .into_iter()
            .map(|(s, p)| Text::new(s, p, style.clone())),
    )?;
    Ok(())
}

/// The sphere |v| = π as three great circles.
fn draw_ball_outline(chart: &mut BallChart<'_, '_>) -> DrawResult {
    for plane in 0..3 {
        let pts: Vec<(f64, f64, f64)> = (0..=120)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / 120.0;
                let (s, c) = (PI * a.sin(), PI * a.cos());
                match plane {
                    0 => p3(c, s, 0.0),
                    1 => p3(c, 0.0, s),
                    _ => p3(0.0, c, s),
                }
            })
            .collect();
        chart.draw_series(LineSeries::new(pts, BLACK.mix(0.25).stroke_width(1)))?;
    }
    Ok(())
}

fn draw_gp_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    groups: &[Vec<Point3<f64>>],
) -> DrawResult {
    let all: Vec<&Point3<f64>> = groups.iter().flatten().collect();
    let centre = groups
        .first()
        .and_then(|g| g.first())
        .copied()
        .unwrap_or_else(Point3::origin);
    let half = all
        .iter()
        .map(|p| (*p - centre).abs().max())
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.15;
    let (cx, cy, cz) = p3(centre.x, centre.y, centre.z);
    let mut chart = ChartBuilder::on(area)
        .caption("(a) grouped primitives (model frame)", (FONT, 20))
        .margin(12)
        .build_cartesian_3d(
            cx - half..cx + half,
            cy - half..cy + half,
            cz - half..cz + half,
        )?;
    set_view(&mut chart);
    chart
        .configure_axes()
        .label_style((FONT, 14))
        .light_grid_style(BLACK.mix(0.06))
        .bold_grid_style(BLACK.mix(0.15))
        .max_light_lines(1)
        .x_labels(5)
        .y_labels(5)
        .z_labels(5)
        .x_formatter(&|v| format!("{v:.2}"))
        .y_formatter(&|v| format!("{v:.2}"))
        .z_formatter(&|v| format!("{v:.2}"))
        .draw()?;
    let c = (cx, cy, cz);
    axis_names(&mut chart, c, half, ["x", "y", "z"])?;
    for g in groups.iter().skip(1) {
        chart.draw_series(g.iter().map(|p| {
            PathElement::new(vec![c, p3(p.x, p.y, p.z)], BLACK.mix(0.3).stroke_width(1))
        }))?;
    }
    for (gi, g) in groups.iter().enumerate() {
        let colour = PALETTE[gi % PALETTE.len()];
        let label = if gi == 0 && g.len() == 1 {
            "g0: centroid".to_string()
        } else {
            format!(
                "g{gi}: {} point{}",
                g.len(),
                if g.len() == 1 { "" } else { "s" }
            )
        };
        chart
            .draw_series(
                g.iter()
                    .map(move |p| Circle::new(p3(p.x, p.y, p.z), 7, colour.filled())),
            )?
            .label(label)
            .legend(move |(x, y)| Circle::new((x, y), 6, colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

fn draw_landscape_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    plot: &ValidationPlot<'_>,
) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(90));
    let caption = format!("(b) {} landscape at rotation vectors", plot.metric);
    let mut chart = ball_chart(&main, &caption)?;

    let n = plot.rotation_vectors.len().min(plot.values.len());
    let stride = n.div_ceil(MAX_POINTS).max(1);
    let mut idx: Vec<usize> = (0..n).step_by(stride).collect();
    let finite = |v: f64| if v.is_finite() { Some(v) } else { None };
    let (lo, hi) = idx
        .iter()
        .filter_map(|&i| finite(plot.values[i]))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let span = if hi > lo { hi - lo } else { 1.0 };
    // High values first, so the dark valleys are drawn on top.
    idx.sort_by(|&a, &b| plot.values[b].total_cmp(&plot.values[a]).then(a.cmp(&b)));
    chart.draw_series(idx.iter().map(|&i| {
        let v = plot.rotation_vectors[i];
        let t = (plot.values[i] - lo) / span;
        Circle::new(pv(&v), 2, viridis(t).mix(0.85).filled())
    }))?;

    // Colour bar.
    let (bw, bh) = bar.dim_in_pixel();
    let (top, bottom) = (70i32, bh as i32 - 70);
    let x0 = 10i32;
    let x1 = (bw as i32 / 3).max(x0 + 12);
    let steps = 100;
    for s in 0..steps {
        let t = s as f64 / (steps - 1) as f64;
        let y_hi = bottom - ((bottom - top) as f64 * (s + 1) as f64 / steps as f64) as i32;
        let y_lo = bottom - ((bottom - top) as f64 * s as f64 / steps as f64) as i32;
        bar.draw(&Rectangle::new(
            [(x0, y_hi), (x1, y_lo)],
            viridis(t).filled(),
        ))?;
    }
    bar.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(1),
    ))?;
    let style = TextStyle::from((FONT, 14).into_font()).color(&BLACK);
    let (lo_s, hi_s) = if lo.is_finite() {
        (
            crate::util::format_value(lo, hi - lo),
            crate::util::format_value(hi, hi - lo),
        )
    } else {
        ("–".to_string(), "–".to_string())
    };
    bar.draw(&Text::new(hi_s, (x0, top - 20), style.clone()))?;
    bar.draw(&Text::new(lo_s, (x0, bottom + 6), style.clone()))?;
    bar.draw(&Text::new("value", (x0, top - 40), style))?;
    Ok(())
}

fn draw_minima_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    plot: &ValidationPlot<'_>,
) -> DrawResult {
    let correct = plot.minima.iter().filter(|m| m.correct).count();
    let caption = format!(
        "(c) minima: {correct} correct, {} incorrect",
        plot.minima.len() - correct
    );
    let mut chart = ball_chart(area, &caption)?;
    draw_ball_outline(&mut chart)?;

    // Sampled circles give many expected points: smaller rings and dots there.
    let dense = plot.expected.len() > 64;
    let (ring, ring_w, dot) = if dense { (6, 1, 4) } else { (12, 2, 8) };
    let mut points_ok = Vec::new();
    let mut points_bad = Vec::new();
    let mut everywhere = None;
    for m in plot.minima {
        let target = if m.correct {
            &mut points_ok
        } else {
            &mut points_bad
        };
        match m.kind {
            MinimumKind::Point => {
                push_with_antipode(target, Vector3::from(m.rotation_vector_rad), SLACK);
            }
            MinimumKind::Circle => {
                let axis = m.circle_axis.map(Vector3::from);
                let base = m
                    .circle_base_rad
                    .map(Vector3::from)
                    .unwrap_or_else(Vector3::zeros);
                if let Some(e) = axis.and_then(|a| Unit::try_new(a, 1e-12)) {
                    let g = UnitQuaternion::from_scaled_axis(base);
                    for i in 0..72 {
                        let phi = 2.0 * PI * i as f64 / 72.0;
                        let q = UnitQuaternion::from_axis_angle(&e, phi) * g;
                        push_with_antipode(target, rotation_vector(&q), 1e-6);
                    }
                } else {
                    push_with_antipode(target, Vector3::from(m.rotation_vector_rad), SLACK);
                }
            }
            MinimumKind::Everywhere => everywhere = Some(m.correct),
        }
    }
    chart
        .draw_series(
            points_ok
                .iter()
                .map(|v| Circle::new(pv(v), dot, CORRECT.filled())),
        )?
        .label("correct minimum")
        .legend(|(x, y)| Circle::new((x, y), 7, CORRECT.filled()));
    chart
        .draw_series(
            points_bad
                .iter()
                .map(|v| Circle::new(pv(v), dot + 1, INCORRECT.filled())),
        )?
        .label("incorrect minimum")
        .legend(|(x, y)| Circle::new((x, y), 7, INCORRECT.filled()));
    chart
        .draw_series(
            plot.expected
                .iter()
                .map(|v| Circle::new(pv(v), ring, EXPECTED.stroke_width(ring_w))),
        )?
        .label("symmetry set")
        .legend(|(x, y)| Circle::new((x, y), 7, EXPECTED.stroke_width(2)));

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    if let Some(ok) = everywhere {
        let (w, h) = area.dim_in_pixel();
        let (text, colour) = if ok {
            ("minimum everywhere (flat landscape): correct", CORRECT)
        } else {
            ("minimum everywhere (flat landscape): INCORRECT", INCORRECT)
        };
        let style = TextStyle::from((FONT, 18).into_font()).color(&colour);
        area.draw(&Text::new(text, (20, h as i32 - 40), style))?;
        let _ = w;
    }
    Ok(())
}
