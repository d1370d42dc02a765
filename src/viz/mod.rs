//! rerun logging of a symmetry validation (feature `rerun`; reference doc §10).
//!
//! One call logs everything `gpsym validate` computed for an object — the model, its symmetry
//! axes, its grouped primitives, the SO(3) landscape with its minima, and the 1-D sweeps — with
//! a blueprint laying out object | landscape | sweeps side by side.
//!
//! Entry points:
//! - [`VizInput`]: borrowed views of the mesh, the axes, the GP, the landscape, the
//!   [`ValidateReport`] and the sweeps;
//! - [`log_validation`]: logs a [`VizInput`] into any [`rerun::RecordingStream`] (file, memory,
//!   gRPC, …) and sends the blueprint;
//! - [`save_validation`]: writes an `.rrd` file atomically (`<path>.rrd.tmp`, flush, rename);
//! - [`connect_validation`]: streams to a running viewer (`rerun` / `rerun --serve`) over gRPC.
//!
//! Entity layout:
//!
//! | entity | archetype | content |
//! |---|---|---|
//! | `object/mesh` | Mesh3D (static; Points3D for point clouds) | the model |
//! | `object/axes` | Arrows3D (static) | one arrow per symmetry axis, labelled "order n" / "continuous" |
//! | `object/gp/<g>` | Points3D (static) | the GP points of group g, class_id = g |
//! | `landscape/samples` | Points3D (static) | SO(3) samples at their rotation vectors, viridis by normalised value (≤ 50 000 shown) |
//! | `landscape/minima` | Points3D (static) | the report's minima: green correct, red incorrect, labelled |
//! | `landscape/missed` | Points3D (static) | symmetries without a minimum (orange), when any |
//! | `landscape/ball` | LineStrips3D (static) | three great circles of radius π |
//! | `sweeps/<label>` | Scalars on the `angle_millideg` timeline | distance against angle |
//! | `report` | TextDocument (static, markdown) | a summary of the report |
//!
//! Coordinates are logged in f32: mesh-frame units for `object/…`, radians for `landscape/…`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use nalgebra::{Point3, Vector3};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial3DView, TextDocumentView, TimeSeriesView,
    Vertical,
};
use rerun::{
    Arrows3D, Color, LineStrips3D, Mesh3D, Points3D, Radius, RecordingStream,
    RecordingStreamBuilder, Scalars, SeriesLines, TextDocument,
};

use crate::gp::GroupedPrimitives;
use crate::landscape::{Landscape, MinimumKind, ValidateReport};
use crate::mesh::Mesh;
use crate::so3::rotation_vector;
use crate::symmetry::SymmetryAxis;
use crate::{Error, Result};

/// At most this many landscape samples are logged (evenly strided subsample).
pub const MAX_LANDSCAPE_POINTS: usize = 50_000;

/// The application id of the recordings written here.
pub const APP_ID: &str = "gpsym";

/// The sequence timeline of the sweeps: the rotation angle in thousandths of a degree.
pub const SWEEP_TIMELINE: &str = "angle_millideg";

/// How long [`connect_validation`] waits for the viewer to take the data.
const CONNECT_FLUSH_TIMEOUT: Duration = Duration::from_secs(10);

/// Everything [`log_validation`] draws, borrowed from the validation pipeline.
#[derive(Debug, Clone, Copy)]
pub struct VizInput<'a> {
    /// Object name (shown in the report document and the recording name).
    pub name: &'a str,
    /// The model (mesh frame and unit).
    pub mesh: &'a Mesh,
    /// Object diameter in the mesh unit (e.g. `SymmetryAnalysis::diameter`); sets arrow length
    /// and GP point size. Non-finite or ≤ 0: the mesh's bounding-box diagonal is used.
    pub diameter: f64,
    /// The symmetry axes (`SymmetryAnalysis::axes`).
    pub axes: &'a [SymmetryAxis],
    /// The grouped primitives.
    pub gp: &'a GroupedPrimitives,
    /// The sampled distance over SO(3).
    pub landscape: &'a Landscape,
    /// The validation report of that landscape.
    pub report: &'a ValidateReport,
    /// Sweeps: `(label, [(angle_deg, value)])`, e.g. `("axis 0 AGPD", landscape::sweep(…))`.
    pub sweeps: &'a [(String, Vec<(f64, f64)>)],
}

/// Error of a failed rerun call: `Error::Write` naming `target` (a file, a URL or the stream).
fn rr_err(target: impl Into<PathBuf>, what: &str, err: impl std::fmt::Display) -> Error {
    Error::Write {
        path: target.into(),
        message: format!("rerun: {what}: {err}"),
    }
}

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn p3(p: &Point3<f64>) -> [f32; 3] {
    v3(&p.coords)
}

/// The viridis colour at `t` ∈ [0, 1] (NaN → top colour), via [`crate::plot::viridis`].
fn viridis(t: f64) -> Color {
    let c = crate::plot::viridis(t);
    Color::from_rgb(c.0, c.1, c.2)
}

/// A qualitative palette (Tableau 10) for GP groups and sweeps.
fn palette(i: usize) -> Color {
    const P: [(u8, u8, u8); 10] = [
        (78, 121, 167),
        (242, 142, 43),
        (225, 87, 89),
        (118, 183, 178),
        (89, 161, 79),
        (237, 201, 72),
        (176, 122, 161),
        (255, 157, 167),
        (156, 117, 95),
        (186, 176, 172),
    ];
    let (r, g, b) = P[i % P.len()];
    Color::from_rgb(r, g, b)
}

/// An entity-path-safe version of a label: ASCII alphanumerics, `-` and `_` kept, anything
/// else becomes `_` (runs collapsed); empty → `"sweep"`.
fn sanitize(label: &str) -> String {
    let mut out = String::with_capacity(label.len());
    for ch in label.chars() {
        if ch.is_ascii_alphanumeric() || ch == '-' || ch == '_' {
            out.push(ch);
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches('_').to_string();
    if out.is_empty() {
        "sweep".into()
    } else {
        out
    }
}

fn kind_name(kind: MinimumKind) -> &'static str {
    match kind {
        MinimumKind::Point => "point",
        MinimumKind::Circle => "circle",
        MinimumKind::Everywhere => "everywhere",
    }
}

/// The layout: object | landscape | (sweeps over report).
fn blueprint() -> Blueprint {
    Blueprint::new(Horizontal::new([
        Spatial3DView::new("object").with_origin("object").into(),
        Spatial3DView::new("landscape")
            .with_origin("landscape")
            .into(),
        Vertical::new([
            TimeSeriesView::new("sweeps").with_origin("sweeps").into(),
            TextDocumentView::new("report").with_origin("report").into(),
        ])
        .into(),
    ]))
}

/// Three great circles of radius π (xy, yz, zx planes), 129 points each.
fn ball_strips() -> Vec<Vec<[f32; 3]>> {
    use std::f64::consts::PI;
    (0..3)
        .map(|plane| {
            (0..=128)
                .map(|i| {
                    let t = 2.0 * PI * i as f64 / 128.0;
                    let (a, b) = ((PI * t.cos()) as f32, (PI * t.sin()) as f32);
                    match plane {
                        0 => [a, b, 0.0],
                        1 => [0.0, a, b],
                        _ => [b, 0.0, a],
                    }
                })
                .collect()
        })
        .collect()
}

/// Indices of at most `max` samples, evenly strided (all of them when `n ≤ max`).
fn subsample(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    let stride = n.div_ceil(max);
    (0..n).step_by(stride).collect()
}

fn report_markdown(input: &VizInput) -> String {
    let r = input.report;
    let mut s = format!(
        "# {}\n\n- metric: **{}**, category {}\n- samples: {} (covering radius {:.2}°, k = {})\n\
         - tolerance: {:.2}°\n- value range: {:.4} … {:.4}\n- minima: {} ({} incorrect), \
         missed symmetries: {}\n- **{}**\n",
        input.name,
        r.metric,
        r.category,
        r.samples,
        r.covering_radius_deg,
        r.neighbours_k,
        r.tolerance_deg,
        r.value_min,
        r.value_max,
        r.minima.len(),
        r.incorrect_minima,
        r.missed_symmetries.len(),
        if r.valid { "valid" } else { "INVALID" },
    );
    if !input.axes.is_empty() {
        s.push_str("\n## Axes\n\n");
        for (i, a) in input.axes.iter().enumerate() {
            s.push_str(&format!(
                "- axis {i}: ({:.4}, {:.4}, {:.4}), {}\n",
                a.axis.x,
                a.axis.y,
                a.axis.z,
                axis_label(a)
            ));
        }
    }
    s
}

fn axis_label(a: &SymmetryAxis) -> String {
    match (a.continuous, a.order) {
        (true, _) | (false, None) => "continuous".into(),
        (false, Some(n)) => format!("order {n}"),
    }
}

/// Logs `input` into `rec` (entity layout in the [module docs](self)) and sends the blueprint.
///
/// Everything but the sweeps is logged static; the sweeps are on the [`SWEEP_TIMELINE`]
/// sequence timeline, which is reset afterwards. A failed rerun call gives
/// [`Error::Write`] naming the entity.
pub fn log_validation(rec: &RecordingStream, input: &VizInput) -> Result<()> {
    let log_static = |path: &str, arch: &dyn rerun::AsComponents| {
        rec.log_static(path, arch)
            .map_err(|e| rr_err(format!("rerun:{path}"), "log", e))
    };

    let mesh = input.mesh;
    let diameter = if input.diameter.is_finite() && input.diameter > 0.0 {
        input.diameter
    } else {
        mesh.bounding_box_diagonal().max(f64::MIN_POSITIVE)
    };

    // The model.
    let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(p3).collect();
    if mesh.faces.is_empty() {
        log_static(
            "object/mesh",
            &Points3D::new(positions)
                .with_radii([Radius::new_ui_points(1.0)])
                .with_colors([Color::from_rgb(170, 170, 170)]),
        )?;
    } else {
        let mut m = Mesh3D::new(positions).with_triangle_indices(mesh.faces.iter().copied());
        if let Some(n) = mesh
            .normals
            .as_ref()
            .filter(|n| n.len() == mesh.vertices.len())
        {
            m = m.with_vertex_normals(n.iter().map(v3));
        }
        match mesh
            .colors
            .as_ref()
            .filter(|c| c.len() == mesh.vertices.len())
        {
            Some(c) => {
                m = m.with_vertex_colors(c.iter().map(|c| Color::from_rgb(c[0], c[1], c[2])))
            }
            None => m = m.with_albedo_factor(rerun::Rgba32::from_rgb(190, 190, 200)),
        }
        log_static("object/mesh", &m)?;
    }

    // Symmetry axes, from their point, 0.6 diameter long.
    if !input.axes.is_empty() {
        let len = 0.6 * diameter;
        let origins: Vec<[f32; 3]> = input.axes.iter().map(|a| p3(&a.point)).collect();
        let vectors: Vec<[f32; 3]> = input
            .axes
            .iter()
            .map(|a| v3(&(a.axis.into_inner() * len)))
            .collect();
        let labels: Vec<String> = input.axes.iter().map(axis_label).collect();
        let colors: Vec<Color> = input
            .axes
            .iter()
            .map(|a| {
                if a.continuous || a.order.is_none() {
                    Color::from_rgb(230, 60, 200)
                } else {
                    Color::from_rgb(230, 160, 30)
                }
            })
            .collect();
        log_static(
            "object/axes",
            &Arrows3D::from_vectors(vectors)
                .with_origins(origins)
                .with_labels(labels)
                .with_colors(colors)
                .with_radii([(0.006 * diameter) as f32]),
        )?;
    }

    // Grouped primitives, one entity per group.
    let gp_radius = (0.012 * diameter) as f32;
    for (g, pts) in input.gp.groups.iter().enumerate() {
        let n = pts.len();
        log_static(
            &format!("object/gp/{g}"),
            &Points3D::new(pts.iter().map(p3))
                .with_radii([gp_radius])
                .with_colors([palette(g)])
                .with_class_ids(std::iter::repeat_n(g.min(u16::MAX as usize) as u16, n))
                .with_labels(std::iter::repeat_n(format!("group {g}"), n))
                .with_show_labels(false),
        )?;
    }

    // The landscape at rotation vectors, coloured by normalised value.
    let land = input.landscape;
    let (lo, hi) = land.value_range();
    let span = if hi > lo { hi - lo } else { 1.0 };
    let idx = subsample(land.len(), MAX_LANDSCAPE_POINTS);
    let pts: Vec<[f32; 3]> = idx
        .iter()
        .map(|&i| v3(&rotation_vector(&land.samples[i])))
        .collect();
    let colors: Vec<Color> = idx
        .iter()
        .map(|&i| {
            let v = land.values.get(i).copied().unwrap_or(f64::NAN);
            viridis(if v.is_finite() {
                (v - lo) / span
            } else {
                f64::NAN
            })
        })
        .collect();
    log_static(
        "landscape/samples",
        &Points3D::new(pts)
            .with_colors(colors)
            .with_radii([Radius::new_ui_points(1.5)]),
    )?;

    // Minima: green correct, red incorrect.
    let minima = &input.report.minima;
    log_static(
        "landscape/minima",
        &Points3D::new(
            minima
                .iter()
                .map(|m| m.rotation_vector_rad.map(|x| x as f32)),
        )
        .with_colors(minima.iter().map(|m| {
            if m.correct {
                Color::from_rgb(40, 200, 60)
            } else {
                Color::from_rgb(230, 30, 30)
            }
        }))
        .with_radii([Radius::new_ui_points(6.0)])
        .with_labels(minima.iter().map(|m| {
            format!(
                "{} {:.1}° d={:.3}{}",
                kind_name(m.kind),
                m.angle_deg,
                m.value,
                if m.correct { "" } else { " ✗" }
            )
        })),
    )?;
    let missed = &input.report.missed_symmetries;
    if !missed.is_empty() {
        log_static(
            "landscape/missed",
            &Points3D::new(
                missed
                    .iter()
                    .map(|m| m.rotation_vector_rad.map(|x| x as f32)),
            )
            .with_colors([Color::from_rgb(255, 140, 0)])
            .with_radii([Radius::new_ui_points(6.0)])
            .with_labels(
                missed
                    .iter()
                    .map(|m| format!("missed {} {:.1}°", kind_name(m.kind), m.angle_deg)),
            ),
        )?;
    }
    log_static(
        "landscape/ball",
        &LineStrips3D::new(ball_strips())
            .with_colors([Color::from_unmultiplied_rgba(128, 128, 128, 160)])
            .with_radii([Radius::new_ui_points(0.75)]),
    )?;

    log_static(
        "report",
        &TextDocument::from_markdown(report_markdown(input)),
    )?;

    // Sweeps on the angle timeline.
    let mut used: Vec<String> = Vec::new();
    for (k, (label, series)) in input.sweeps.iter().enumerate() {
        let mut name = sanitize(label);
        if used.contains(&name) {
            name = format!("{name}_{k}");
        }
        used.push(name.clone());
        let path = format!("sweeps/{name}");
        log_static(
            &path,
            &SeriesLines::new()
                .with_names([label.as_str()])
                .with_colors([palette(k)]),
        )?;
        for &(angle_deg, value) in series {
            if !(angle_deg.is_finite() && value.is_finite()) {
                continue;
            }
            rec.set_time_sequence(SWEEP_TIMELINE, (angle_deg * 1000.0).round() as i64);
            rec.log(path.as_str(), &Scalars::single(value))
                .map_err(|e| rr_err(format!("rerun:{path}"), "log", e))?;
        }
    }
    rec.reset_time();

    blueprint()
        .send(rec, BlueprintActivation::default())
        .map_err(|e| rr_err("rerun:blueprint", "send blueprint", e))?;
    Ok(())
}

/// Writes `input` as a rerun recording to `path` (conventionally `*.rrd`), atomically: the
/// data goes to `path.with_extension("rrd.tmp")`, is flushed and finalised, then renamed onto
/// `path`. On failure the temporary file is removed and [`Error::Write`] names `path`.
pub fn save_validation(path: &Path, input: &VizInput) -> Result<()> {
    let tmp = path.with_extension("rrd.tmp");
    let result = (|| -> Result<()> {
        let rec = RecordingStreamBuilder::new(APP_ID)
            .recording_name(input.name)
            .save(&tmp)
            .map_err(|e| rr_err(path, "open", e))?;
        log_validation(&rec, input).map_err(|e| match e {
            Error::Write { message, .. } => Error::Write {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })?;
        rec.flush_blocking().map_err(|e| rr_err(path, "flush", e))?;
        // Drops the file sink, which writes the footer and joins the writer thread.
        rec.finalize_deferred_sinks();
        drop(rec);
        let len = std::fs::metadata(&tmp)
            .map_err(|e| rr_err(path, "stat temporary file", e))?
            .len();
        if len == 0 {
            return Err(rr_err(path, "write", "empty recording"));
        }
        std::fs::rename(&tmp, path).map_err(|e| Error::Write {
            path: path.to_path_buf(),
            message: format!("rename from {}: {e}", tmp.display()),
        })
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The gRPC proxy URL for `addr`: `None` → [`rerun::DEFAULT_CONNECT_URL`]
/// (`rerun+http://127.0.0.1:9876/proxy`); a full URL (`rerun+http://…`, `rerun://…`) is kept;
/// `host:port` or `host` becomes `rerun+http://host:port/proxy` (default port 9876).
pub fn connect_url(addr: Option<&str>) -> String {
    match addr.map(str::trim).filter(|a| !a.is_empty()) {
        None => rerun::DEFAULT_CONNECT_URL.to_string(),
        Some(a) if a.contains("://") => a.to_string(),
        Some(a) if a.contains(':') => format!("rerun+http://{a}/proxy"),
        Some(a) => format!("rerun+http://{a}:{}/proxy", rerun::DEFAULT_SERVER_PORT),
    }
}

/// Streams `input` to a running rerun viewer (start one with `rerun`) at `addr` (see
/// [`connect_url`]; `None` = the local default), then waits up to 10 s for the data to be sent.
/// [`Error::Write`] names the URL when the connection or the flush fails.
pub fn connect_validation(input: &VizInput, addr: Option<&str>) -> Result<()> {
    let url = connect_url(addr);
    let rec = RecordingStreamBuilder::new(APP_ID)
        .recording_name(input.name)
        .connect_grpc_opts(url.clone())
        .map_err(|e| rr_err(&url, "connect", e))?;
    log_validation(&rec, input)?;
    rec.flush_with_timeout(CONNECT_FLUSH_TIMEOUT).map_err(|e| {
        rr_err(
            &url,
            "flush (is a viewer running? start one with `rerun`)",
            e,
        )
    })?;
    Ok(())
}

#[cfg(test)]
mod tests;
