//! rerun logging of symmetry analyses and validations (feature `rerun`, rerun 0.36.3; reference
//! doc §10). Open the result with the matching viewer: `pip install rerun-sdk==0.36.3`, then
//! `rerun out.rrd`.
//!
//! One [`Recorder`] holds one recording (a `.rrd` file, a running viewer, or memory); every
//! object logged into it gets its own entity subtree `objects/<name>/…`, and
//! [`Recorder::finish`] sends a blueprint (one tab per object: object + GP | landscape |
//! sweeps over the report) and closes the recording.
//!
//! Entry points:
//! - [`VizInput`]: borrowed views of what `gpsym analyze` / `gpsym validate` computed for one
//!   object ([`VizInput::from_analysed`], [`VizInput::with_validation`]);
//! - [`Recorder::save`] (an `.rrd` file, written atomically: a temporary file in the same
//!   directory, renamed onto the target by [`Recorder::finish`]), [`Recorder::connect`] (a
//!   viewer started with `rerun`, over gRPC; [`connect_url`]), [`Recorder::memory`] (tests);
//!   [`Recorder::log`], [`Recorder::finish`];
//! - [`save_validation`] / [`connect_validation`]: the same for a slice of inputs in one call;
//! - [`log_object`]: logs one object into any [`rerun::RecordingStream`]; [`blueprint`]: the
//!   layout for a set of logged objects; [`entity_name`]: the entity-path-safe object name.
//!
//! Entity layout (`<o>` = `objects/<name>`):
//!
//! | entity | archetype | content |
//! |---|---|---|
//! | `<o>/object/mesh` | Mesh3D (Points3D for point clouds) | the model |
//! | `<o>/object/axes` | Arrows3D | one arrow per symmetry axis through the rotation centre, labelled with its order ("C4", "C∞") |
//! | `<o>/object/gp/<g>` | Points3D | the grouped primitives of group g (one colour per group, class_id = g; group 0 = centroid) |
//! | `<o>/landscape/samples` | Points3D | SO(3) samples at their rotation vectors, viridis by the normalised distance (dark = small), at most [`MAX_LANDSCAPE_POINTS`] |
//! | `<o>/landscape/minima` | Points3D | the minima: green correct, red incorrect, labelled; a rotation by π drawn at ±v |
//! | `<o>/landscape/minima_circles` | LineStrips3D | circle minima of a continuous symmetry, green / red |
//! | `<o>/landscape/expected` | Points3D | the symmetry set S(O) (small white points) |
//! | `<o>/landscape/missed` | Points3D | symmetries no minimum reaches (orange), when any |
//! | `<o>/landscape/ball` | LineStrips3D | three great circles of radius π |
//! | `<o>/sweeps/<label>` | Scalars + SeriesLines | distance against the rotation angle about one axis (paper Fig. 1) |
//! | `<o>/report` | TextDocument (markdown) | source, category, metric, minima, axes |
//! | `<o>/rejected/<metric>/{landscape,report}` | as above | a construction the certificate rejected (`validate --metric certified --show-rejected`; [`rejected_root`]) |
//!
//! Units and frames: `object/…` is in the mesh unit (mm for BOP models), in the object frame
//! translated so that the rotation centre (the centroid, about which the landscape's rotations
//! are taken) is the origin; `landscape/…` is in radians (rotation vectors θ·e, |v| ≤ π, ground
//! truth = identity at the origin). The sweeps are on the sequence timeline
//! [`SWEEP_TIMELINE`] (the angle in thousandths of a degree, 0 … 360 000), their values in the
//! metric's unit (the mesh unit). Everything else is static. Coordinates are logged as f32.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

use nalgebra::{Point3, Vector3};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial3DView, Tabs,
    TextDocumentView, TimeSeriesView, Vertical,
};
use rerun::sink::MemorySinkStorage;
use rerun::{
    Arrows3D, Color, LineStrips3D, Mesh3D, Points3D, Radius, RecordingStream,
    RecordingStreamBuilder, Scalars, SeriesLines, TextDocument, TimeColumn,
};

use crate::gp::GroupedPrimitives;
use crate::landscape::{Landscape, MinimumKind, MinimumRecord, ValidateReport};
use crate::mesh::Mesh;
use crate::report::Analysed;
use crate::so3::{from_rotation_vector, rotation_vector};
use crate::symmetry::{SymmetryAxis, SymmetrySet};
use crate::validate::Validation;
use crate::{Error, Result};

#[cfg(test)]
mod tests;

/// At most this many landscape samples are logged per object (an evenly strided subsample).
pub const MAX_LANDSCAPE_POINTS: usize = 50_000;

/// The application id of the recordings.
pub const APP_ID: &str = "gpsym";

/// The sequence timeline of the sweeps: the rotation angle in thousandths of a degree.
pub const SWEEP_TIMELINE: &str = "angle_millideg";

/// The root of every object's subtree.
pub const OBJECTS_ROOT: &str = "objects";

/// How long [`Recorder::finish`] waits for a viewer to take the data.
const CONNECT_FLUSH_TIMEOUT: Duration = Duration::from_secs(10);

/// Colour of a correct minimum.
pub const CORRECT_COLOR: [u8; 3] = [40, 200, 60];
/// Colour of an incorrect minimum.
pub const INCORRECT_COLOR: [u8; 3] = [230, 30, 30];

/// The validation part of a [`VizInput`].
#[derive(Debug, Clone, Copy)]
pub struct VizValidation<'a> {
    /// The sampled distance over SO(3) (ground truth = identity).
    pub landscape: &'a Landscape,
    /// The validation report of that landscape.
    pub report: &'a ValidateReport,
    /// Sweeps `(label, [(angle_deg, value)])`, e.g. from [`crate::validate::sweeps`].
    pub sweeps: &'a [(String, Vec<(f64, f64)>)],
}

/// Everything logged for one object, borrowed from the analysis / validation pipeline.
#[derive(Debug, Clone, Copy)]
pub struct VizInput<'a> {
    /// Object name (made entity-path safe by [`entity_name`]; shown in the blueprint).
    pub name: &'a str,
    /// What was analysed (a path), shown in the report document.
    pub source: &'a str,
    /// The model (mesh frame and unit).
    pub mesh: &'a Mesh,
    /// The rotation centre, mesh frame: logged as the origin of `object/…`.
    pub center: Point3<f64>,
    /// Object diameter in the mesh unit (sets arrow length and GP point size). Non-finite or
    /// ≤ 0: the mesh's bounding-box diagonal is used.
    pub diameter: f64,
    /// The mesh unit's name ("mm", "m"), for the report document.
    pub unit: &'a str,
    /// The paper's category number.
    pub category: u8,
    /// The symmetry axes.
    pub axes: &'a [SymmetryAxis],
    /// The symmetry set (for the expected minima in the landscape view).
    pub set: Option<&'a SymmetrySet>,
    /// The grouped primitives (model frame).
    pub gp: &'a GroupedPrimitives,
    /// The landscape, its report and the sweeps; `None` logs only the object.
    pub validation: Option<VizValidation<'a>>,
    /// Constructions the certificate rejected (`gpsym validate --metric certified
    /// --show-rejected`), logged under [`rejected_root`]; usually empty.
    pub rejected: &'a [VizValidation<'a>],
}

impl<'a> VizInput<'a> {
    /// The object part of an analysed mesh (`gpsym analyze`): mesh, axes, GP.
    pub fn from_analysed(name: &'a str, analysed: &'a Analysed) -> VizInput<'a> {
        VizInput {
            name,
            source: &analysed.report.source,
            mesh: &analysed.mesh,
            center: analysed.symmetry.set.center,
            diameter: analysed.symmetry.diameter,
            unit: analysed.report.unit.name(),
            category: analysed.report.category,
            axes: &analysed.symmetry.axes,
            set: Some(&analysed.symmetry.set),
            gp: &analysed.report.gp,
            validation: None,
            rejected: &[],
        }
    }

    /// Adds a validation of the same object (`gpsym validate`); its rotation centre replaces
    /// the analysis's.
    pub fn with_validation(
        mut self,
        validation: &'a Validation,
        sweeps: &'a [(String, Vec<(f64, f64)>)],
    ) -> VizInput<'a> {
        self.center = validation.center;
        self.validation = Some(VizValidation {
            landscape: &validation.landscape,
            report: &validation.report,
            sweeps,
        });
        self
    }

    /// Adds the validations of constructions the certificate rejected, shown beside the
    /// certified one.
    pub fn with_rejected(mut self, rejected: &'a [VizValidation<'a>]) -> VizInput<'a> {
        self.rejected = rejected;
        self
    }
}

impl<'a> VizValidation<'a> {
    /// The landscape and report of `validation`, with `sweeps`.
    pub fn of(validation: &'a Validation, sweeps: &'a [(String, Vec<(f64, f64)>)]) -> Self {
        VizValidation {
            landscape: &validation.landscape,
            report: &validation.report,
            sweeps,
        }
    }
}

/// Error of a failed rerun call: [`Error::Write`] naming `target` (a file, a URL or an entity).
fn rr_err(target: impl Into<PathBuf>, what: &str, err: impl std::fmt::Display) -> Error {
    Error::Write {
        path: target.into(),
        message: format!("rerun: {what}: {err}"),
    }
}

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// A qualitative palette (Tableau 10) for GP groups and sweeps.
fn palette(i: usize) -> Color {
    const P: [[u8; 3]; 10] = [
        [78, 121, 167],
        [242, 142, 43],
        [225, 87, 89],
        [118, 183, 178],
        [89, 161, 79],
        [237, 201, 72],
        [176, 122, 161],
        [255, 157, 167],
        [156, 117, 95],
        [186, 176, 172],
    ];
    rgb(P[i % P.len()])
}

/// An entity-path-safe version of a name: ASCII alphanumerics, `-` and `_` kept, `∞` spelled
/// `inf`, the minus sign `−` written `-`, anything else becomes `_` (runs collapsed, ends
/// trimmed); empty → `"object"`.
///
/// ```
/// assert_eq!(gpsym::viz::entity_name("obj 01 (AGPD)"), "obj_01_AGPD");
/// assert_eq!(gpsym::viz::entity_name("AGPD about C∞ axis −z"), "AGPD_about_Cinf_axis_-z");
/// assert_eq!(gpsym::viz::entity_name("///"), "object");
/// ```
pub fn entity_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for ch in name.chars() {
        if ch == '∞' {
            out.push_str("inf");
        } else if ch == '−' {
            out.push('-');
        } else if ch.is_ascii_alphanumeric() || ch == '-' || ch == '_' {
            out.push(ch);
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches('_');
    if out.is_empty() {
        "object".into()
    } else {
        out.to_string()
    }
}

/// "C4", "C∞" (a truly continuous axis) or "C∞ (C12)" (an order above ρ, treated as continuous).
fn axis_label(a: &SymmetryAxis) -> String {
    match (a.continuous, a.order) {
        (_, None) => "C∞".into(),
        (true, Some(n)) => format!("C∞ (C{n})"),
        (false, Some(n)) => format!("C{n}"),
    }
}

fn kind_name(kind: MinimumKind) -> &'static str {
    match kind {
        MinimumKind::Point => "point",
        MinimumKind::Circle => "circle",
        MinimumKind::Everywhere => "everywhere",
    }
}

/// The label of a minimum in the landscape view.
fn minimum_label(m: &MinimumRecord) -> String {
    if m.correct {
        format!(
            "correct {} {:.1}° d={:.3}",
            kind_name(m.kind),
            m.angle_deg,
            m.value
        )
    } else {
        format!(
            "INCORRECT {} {:.1}° d={:.3} ({:.1}° off S(O))",
            kind_name(m.kind),
            m.angle_deg,
            m.value,
            m.distance_to_symmetry_deg
        )
    }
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

/// Indices of at most `max` of `n` samples, evenly strided (all of them when `n ≤ max`).
fn subsample(n: usize, max: usize) -> Vec<usize> {
    if max == 0 {
        return Vec::new();
    }
    if n <= max {
        return (0..n).collect();
    }
    let stride = n.div_ceil(max);
    (0..n).step_by(stride).collect()
}

/// A rotation within this angle of π is drawn at both ±v (it is one rotation on the ball's
/// boundary; the paper counts it twice).
const PI_SLACK_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// The drawn points of the minima: position, correct, label (π-rotations twice).
fn minima_points(minima: &[MinimumRecord]) -> Vec<([f32; 3], bool, String)> {
    let mut out = Vec::new();
    for m in minima.iter().filter(|m| m.kind != MinimumKind::Circle) {
        let v = Vector3::from(m.rotation_vector_rad);
        let label = minimum_label(m);
        out.push((v3(&v), m.correct, label.clone()));
        if v.norm() >= std::f64::consts::PI - PI_SLACK_RAD {
            out.push((v3(&-v), m.correct, label));
        }
    }
    out
}

/// A circle minimum { rot(e, φ)·g } as rotation-vector polylines, split where the curve
/// leaves the ball at |v| = π and re-enters at −v.
fn circle_strips(axis: &[f64; 3], base_rad: &[f64; 3], steps: usize) -> Vec<Vec<[f32; 3]>> {
    let Some(e) = nalgebra::Unit::try_new(Vector3::from(*axis), 1e-12) else {
        return Vec::new();
    };
    let g = from_rotation_vector(&Vector3::from(*base_rad));
    let mut strips: Vec<Vec<[f32; 3]>> = vec![Vec::new()];
    let mut prev: Option<Vector3<f64>> = None;
    for i in 0..=steps {
        let phi = std::f64::consts::TAU * i as f64 / steps as f64;
        let v = rotation_vector(&(nalgebra::UnitQuaternion::from_axis_angle(&e, phi) * g));
        if let Some(p) = prev {
            // A jump across the ball (antipodal wrap) starts a new strip.
            if (v - p).norm() > std::f64::consts::PI {
                strips.push(Vec::new());
            }
        }
        if let Some(s) = strips.last_mut() {
            s.push(v3(&v));
        }
        prev = Some(v);
    }
    strips.retain(|s| s.len() >= 2);
    strips
}

fn report_markdown(input: &VizInput) -> String {
    let mut s = format!(
        "# {}\n\n- source: `{}`\n- category {}; diameter {:.2} {}\n",
        input.name, input.source, input.category, input.diameter, input.unit
    );
    if let Some(v) = &input.validation {
        let r = v.report;
        s.push_str(&format!(
            "- metric: **{}**; {} samples (covering radius {:.2}°, k = {}), tolerance {:.2}°\n\
             - distance range: {} … {} {}\n- minima: {}, **{} incorrect**, \
             {} missed symmetries → **{}**\n",
            r.metric,
            r.samples,
            r.covering_radius_deg,
            r.neighbours_k,
            r.tolerance_deg,
            crate::util::format_value(r.value_min, r.value_max - r.value_min),
            crate::util::format_value(r.value_max, r.value_max - r.value_min),
            input.unit,
            r.minima_summary(),
            r.incorrect_minima,
            r.missed_symmetries.len(),
            if r.valid { "valid" } else { "INVALID" },
        ));
        if let Some(w) = &r.worst_incorrect {
            s.push_str(&format!(
                "- worst incorrect: {} at {:.1}°, {:.1}° from S(O), d = {:.4}\n",
                kind_name(w.kind),
                w.angle_deg,
                w.distance_to_symmetry_deg,
                w.value
            ));
        }
    }
    if !input.axes.is_empty() {
        s.push_str("\n## Axes\n\n");
        for (i, a) in input.axes.iter().enumerate() {
            s.push_str(&format!(
                "- axis {i}: {} along ({:.4}, {:.4}, {:.4}), residual {:.3} {}\n",
                axis_label(a),
                a.axis.x,
                a.axis.y,
                a.axis.z,
                a.residual,
                input.unit
            ));
        }
    }
    s
}

/// The entity root of an object: `objects/<entity_name(name)>`.
pub fn object_root(name: &str) -> String {
    format!("{OBJECTS_ROOT}/{}", entity_name(name))
}

/// Logs one object under `root` (e.g. [`object_root`]; layout in the [module docs](self)).
///
/// Everything but the sweeps is static; the sweeps are columns on [`SWEEP_TIMELINE`]. A failed
/// rerun call gives [`Error::Write`] naming the entity.
pub fn log_object(rec: &RecordingStream, root: &str, input: &VizInput) -> Result<()> {
    let log_static =
        |sub: &str, arch: &dyn rerun::AsComponents| log_static_under(rec, root, sub, arch);
    let mesh = input.mesh;
    let diameter = if input.diameter.is_finite() && input.diameter > 0.0 {
        input.diameter
    } else {
        mesh.bounding_box_diagonal().max(f64::MIN_POSITIVE)
    };
    let c = input.center.coords;
    let centred = |p: &Point3<f64>| v3(&(p.coords - c));

    // The model, centred on the rotation centre.
    let positions: Vec<[f32; 3]> = mesh.vertices().iter().map(centred).collect();
    if mesh.faces().is_empty() {
        log_static(
            "object/mesh",
            &Points3D::new(positions)
                .with_radii([Radius::new_ui_points(1.0)])
                .with_colors([rgb([170, 170, 170])]),
        )?;
    } else {
        let mut m = Mesh3D::new(positions).with_triangle_indices(mesh.faces().iter().copied());
        if let Some(n) = mesh.normals().filter(|n| n.len() == mesh.vertices().len()) {
            m = m.with_vertex_normals(n.iter().map(v3));
        }
        match mesh.colors().filter(|c| c.len() == mesh.vertices().len()) {
            Some(cols) => m = m.with_vertex_colors(cols.iter().map(|&c| rgb(c))),
            None => m = m.with_albedo_factor(rerun::Rgba32::from_rgb(190, 190, 200)),
        }
        log_static("object/mesh", &m)?;
    }

    // Symmetry axes: through the rotation centre's foot on the axis line, 1.1 diameters long,
    // so each pierces the whole model with its arrowhead and label outside.
    if !input.axes.is_empty() {
        let len = 1.1 * diameter;
        let mut origins = Vec::with_capacity(input.axes.len());
        let mut vectors = Vec::with_capacity(input.axes.len());
        for a in input.axes {
            let e = a.axis.into_inner();
            let foot = a.point.coords + e * (c - a.point.coords).dot(&e);
            origins.push(v3(&(foot - c - e * (0.5 * len))));
            vectors.push(v3(&(e * len)));
        }
        log_static(
            "object/axes",
            &Arrows3D::from_vectors(vectors)
                .with_origins(origins)
                .with_labels(input.axes.iter().map(axis_label))
                .with_colors(input.axes.iter().map(|a| {
                    if a.continuous || a.order.is_none() {
                        rgb([230, 60, 200])
                    } else {
                        rgb([230, 160, 30])
                    }
                }))
                .with_radii([(0.006 * diameter) as f32]),
        )?;
    }

    // Grouped primitives, one entity per group.
    let gp_radius = (0.015 * diameter) as f32;
    for (g, pts) in input.gp.groups.iter().enumerate() {
        let class = u16::try_from(g).unwrap_or(u16::MAX);
        log_static(
            &format!("object/gp/{g}"),
            &Points3D::new(pts.iter().map(centred))
                .with_radii([gp_radius])
                .with_colors([palette(g)])
                .with_class_ids(std::iter::repeat_n(class, pts.len())),
        )?;
    }

    log_static(
        "report",
        &TextDocument::from_markdown(report_markdown(input)),
    )?;

    if let Some(val) = &input.validation {
        log_validation(rec, root, input.set, val)?;
    }
    // A construction the certificate rejected: its landscape beside the certified one.
    for r in input.rejected {
        let sub = rejected_root(root, &r.report.metric);
        log_static_under(
            rec,
            &sub,
            "report",
            &TextDocument::from_markdown(rejected_markdown(input, r)),
        )?;
        log_validation(rec, &sub, input.set, r)?;
    }
    Ok(())
}

/// Logs `arch` as static data at `<root>/<sub>`; an error names the entity.
fn log_static_under(
    rec: &RecordingStream,
    root: &str,
    sub: &str,
    arch: &dyn rerun::AsComponents,
) -> Result<()> {
    let path = format!("{root}/{sub}");
    rec.log_static(path.as_str(), arch)
        .map_err(|e| rr_err(format!("rerun entity {path}"), "log", e))
}

/// The entity root of a rejected construction's landscape: `<root>/rejected/<metric>`
/// (lower case, e.g. `objects/icosahedron/rejected/agpd`).
pub fn rejected_root(root: &str, metric: &str) -> String {
    format!("{root}/rejected/{}", entity_name(metric).to_lowercase())
}

/// The report document of a rejected construction: its validation and why it was replaced.
fn rejected_markdown(input: &VizInput, r: &VizValidation) -> String {
    let mut doc = report_markdown(&VizInput {
        validation: Some(*r),
        axes: &[],
        rejected: &[],
        ..*input
    });
    doc.push_str("\n**Rejected** by the certificate: it has incorrect minima or misses a symmetry; the certified loss replaces it.\n");
    doc
}

/// Logs a validation under `root`: `landscape/…` and `sweeps/…` (layout in the
/// [module docs](self)).
fn log_validation(
    rec: &RecordingStream,
    root: &str,
    set: Option<&SymmetrySet>,
    val: &VizValidation,
) -> Result<()> {
    let log_static =
        |sub: &str, arch: &dyn rerun::AsComponents| log_static_under(rec, root, sub, arch);
    // The landscape at rotation vectors, viridis by the normalised distance.
    let land = val.landscape;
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
            let t = if v.is_finite() {
                (v - lo) / span
            } else {
                f64::NAN
            };
            let p = crate::plot::viridis(t);
            Color::from_rgb(p.0, p.1, p.2)
        })
        .collect();
    log_static(
        "landscape/samples",
        &Points3D::new(pts)
            .with_colors(colors)
            .with_radii([Radius::new_ui_points(1.5)]),
    )?;

    log_minima(rec, root, set, val.report)?;
    log_sweeps(rec, root, val.sweeps)
}

/// Logs the minima of `report` under `<root>/landscape`, with the symmetry set, the missed
/// symmetries and the ball's outline.
fn log_minima(
    rec: &RecordingStream,
    root: &str,
    set: Option<&SymmetrySet>,
    report: &ValidateReport,
) -> Result<()> {
    let log_static =
        |sub: &str, arch: &dyn rerun::AsComponents| log_static_under(rec, root, sub, arch);
    // Minima: green correct, red incorrect.
    let drawn = minima_points(&report.minima);
    log_static(
        "landscape/minima",
        &Points3D::new(drawn.iter().map(|d| d.0))
            .with_colors(
                drawn
                    .iter()
                    .map(|d| rgb(if d.1 { CORRECT_COLOR } else { INCORRECT_COLOR })),
            )
            .with_radii([Radius::new_ui_points(6.0)])
            .with_labels(drawn.iter().map(|d| d.2.as_str())),
    )?;
    let circles: Vec<(Vec<[f32; 3]>, bool)> = report
        .minima
        .iter()
        .filter_map(|m| match (m.kind, &m.circle_axis, &m.circle_base_rad) {
            (MinimumKind::Circle, Some(a), Some(b)) => Some((circle_strips(a, b, 180), m.correct)),
            _ => None,
        })
        .flat_map(|(strips, ok)| strips.into_iter().map(move |s| (s, ok)))
        .collect();
    if !circles.is_empty() {
        log_static(
            "landscape/minima_circles",
            &LineStrips3D::new(circles.iter().map(|c| c.0.clone()))
                .with_colors(
                    circles
                        .iter()
                        .map(|c| rgb(if c.1 { CORRECT_COLOR } else { INCORRECT_COLOR })),
                )
                .with_radii([Radius::new_ui_points(3.0)]),
        )?;
    }
    if let Some(set) = set.filter(|s| !s.spherical) {
        let expected = crate::plot::expected_rotation_vectors(set, 72);
        log_static(
            "landscape/expected",
            &Points3D::new(expected.iter().map(v3))
                .with_colors([rgb([255, 255, 255])])
                .with_radii([Radius::new_ui_points(3.0)]),
        )?;
    }
    let missed = &report.missed_symmetries;
    if !missed.is_empty() {
        log_static(
            "landscape/missed",
            &Points3D::new(
                missed
                    .iter()
                    .map(|m| m.rotation_vector_rad.map(|x| x as f32)),
            )
            .with_colors([rgb([255, 140, 0])])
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

    Ok(())
}

/// Logs the sweeps under `<root>/sweeps`, one column per curve on [`SWEEP_TIMELINE`].
fn log_sweeps(
    rec: &RecordingStream,
    root: &str,
    sweeps: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    let log_static =
        |sub: &str, arch: &dyn rerun::AsComponents| log_static_under(rec, root, sub, arch);
    // Sweeps, one column per curve on the angle timeline.
    let mut used = BTreeSet::new();
    for (k, (label, series)) in sweeps.iter().enumerate() {
        let mut name = entity_name(label);
        if !used.insert(name.clone()) {
            // Not `_{k}`: a trailing number reads like an order ("…_order_4_2").
            name = format!("{name}_sweep{k}");
            used.insert(name.clone());
        }
        let sub = format!("sweeps/{name}");
        log_static(
            &sub,
            &SeriesLines::new()
                .with_names([label.as_str()])
                .with_colors([palette(k)]),
        )?;
        let finite: Vec<&(f64, f64)> = series
            .iter()
            .filter(|(a, v)| a.is_finite() && v.is_finite())
            .collect();
        let times = TimeColumn::new_sequence(
            SWEEP_TIMELINE,
            finite.iter().map(|(a, _)| (a * 1000.0).round() as i64),
        );
        let path = format!("{root}/{sub}");
        let columns = Scalars::new(finite.iter().map(|(_, v)| *v))
            .columns_of_unit_batches()
            .map_err(|e| rr_err(format!("rerun entity {path}"), "serialize", e))?;
        rec.send_columns(path.as_str(), [times], columns)
            .map_err(|e| rr_err(format!("rerun entity {path}"), "send columns", e))?;
    }
    Ok(())
}

/// What the blueprint needs of one logged object.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoggedObject {
    /// Its entity root (`objects/<name>`).
    pub root: String,
    /// The tab's name.
    pub name: String,
    /// Whether a landscape was logged.
    pub validated: bool,
    /// `(metric, entity root)` of each rejected construction logged ([`rejected_root`]).
    pub rejected: Vec<(String, String)>,
}

/// One object's tab: object + GP | landscape (| each rejected landscape) | sweeps over the
/// report (a validated object), or the object view and the report (an analysed one).
fn object_layout(o: &LoggedObject) -> ContainerLike {
    let (root, name) = (&o.root, &o.name);
    let object = Spatial3DView::new(format!("{name}: object + GP"))
        .with_origin(format!("{root}/object"))
        .into();
    let report =
        TextDocumentView::new(format!("{name}: report")).with_origin(format!("{root}/report"));
    if !o.validated {
        return Horizontal::new([object, report.into()])
            .with_column_shares([2.0, 1.0])
            .with_name(name)
            .into();
    }
    let mut columns: Vec<ContainerLike> = vec![
        object,
        Spatial3DView::new(format!("{name}: landscape"))
            .with_origin(format!("{root}/landscape"))
            .into(),
    ];
    let mut side: Vec<ContainerLike> = vec![
        TimeSeriesView::new(format!("{name}: sweeps"))
            .with_origin(format!("{root}/sweeps"))
            .into(),
        report.into(),
    ];
    for (metric, r) in &o.rejected {
        columns.push(
            Spatial3DView::new(format!("{name}: rejected {metric} landscape"))
                .with_origin(format!("{r}/landscape"))
                .into(),
        );
        side.push(
            TextDocumentView::new(format!("{name}: rejected {metric}"))
                .with_origin(format!("{r}/report"))
                .into(),
        );
    }
    let mut shares = vec![2.0, 1.0];
    shares.resize(side.len(), 1.0);
    columns.push(Vertical::new(side).with_row_shares(shares).into());
    Horizontal::new(columns).with_name(name).into()
}

/// The layout of a recording: one tab per object.
pub fn blueprint(objects: &[LoggedObject]) -> Blueprint {
    Blueprint::new(Tabs::new(objects.iter().map(object_layout))).with_auto_views(false)
}

/// Where a [`Recorder`] writes.
#[derive(Debug)]
enum Target {
    /// An `.rrd` file, written to `tmp` and renamed onto `path` at the end.
    File { path: PathBuf, tmp: PathBuf },
    /// A viewer over gRPC.
    Grpc { url: String },
    /// A memory sink.
    Memory,
}

impl Target {
    fn name(&self) -> PathBuf {
        match self {
            Target::File { path, .. } => path.clone(),
            Target::Grpc { url } => PathBuf::from(url),
            Target::Memory => PathBuf::from("rerun memory sink"),
        }
    }
}

/// One rerun recording being written: objects are logged into it one by one
/// ([`Recorder::log`]), then [`Recorder::finish`] sends the blueprint and closes it.
///
/// Dropping a file recorder without `finish` removes its temporary file; the target is never
/// left half-written.
#[derive(Debug)]
pub struct Recorder {
    rec: RecordingStream,
    target: Target,
    /// Every object logged, in order.
    objects: Vec<LoggedObject>,
    finished: bool,
}

/// The gRPC proxy URL for `addr`: `None` → [`rerun::DEFAULT_CONNECT_URL`]
/// (`rerun+http://127.0.0.1:9876/proxy`); a full URL (`rerun+http://…`, `rerun://…`) is kept;
/// `host:port` or `host` becomes `rerun+http://host:port/proxy` (default port 9876).
///
/// ```
/// use gpsym::viz::connect_url;
/// assert_eq!(connect_url(Some("10.0.0.2:9000")), "rerun+http://10.0.0.2:9000/proxy");
/// assert_eq!(connect_url(Some("viewer")), "rerun+http://viewer:9876/proxy");
/// ```
pub fn connect_url(addr: Option<&str>) -> String {
    match addr.map(str::trim).filter(|a| !a.is_empty()) {
        None => rerun::DEFAULT_CONNECT_URL.to_string(),
        Some(a) if a.contains("://") => a.to_string(),
        Some(a) if a.contains(':') => format!("rerun+http://{a}/proxy"),
        Some(a) => format!("rerun+http://{a}:{}/proxy", rerun::DEFAULT_SERVER_PORT),
    }
}

/// The temporary file next to `path` that a recording is written to before the rename.
fn temp_path(path: &Path) -> PathBuf {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out.rrd".to_string());
    dir.join(format!(".{file_name}.tmp-{}", std::process::id()))
}

impl Recorder {
    fn new(rec: RecordingStream, target: Target) -> Result<Recorder> {
        if !rec.is_enabled() {
            return Err(rr_err(
                target.name(),
                "open",
                "logging is disabled (is RERUN=off set in the environment?)",
            ));
        }
        Ok(Recorder {
            rec,
            target,
            objects: Vec::new(),
            finished: false,
        })
    }

    /// A recording written to the `.rrd` file `path` (its directory is created) once
    /// [`finish`](Self::finish) succeeds; until then the data goes to a temporary file in the
    /// same directory.
    pub fn save(path: &Path) -> Result<Recorder> {
        let tmp = temp_path(path);
        if let Some(dir) = tmp.parent() {
            std::fs::create_dir_all(dir).map_err(|e| rr_err(path, "create the directory", e))?;
        }
        let rec = RecordingStreamBuilder::new(APP_ID)
            .save(&tmp)
            .map_err(|e| rr_err(path, "open", e))?;
        Recorder::new(
            rec,
            Target::File {
                path: path.to_path_buf(),
                tmp,
            },
        )
    }

    /// A recording streamed to a running viewer (start one with `rerun`) at `addr`
    /// ([`connect_url`]; `None` = the local default). Nothing is checked until
    /// [`finish`](Self::finish), which fails when the viewer did not take the data.
    pub fn connect(addr: Option<&str>) -> Result<Recorder> {
        let url = connect_url(addr);
        let rec = RecordingStreamBuilder::new(APP_ID)
            .connect_grpc_opts(url.clone())
            .map_err(|e| rr_err(&url, "connect", e))?;
        Recorder::new(rec, Target::Grpc { url })
    }

    /// A recording kept in memory (for tests): the returned storage yields the log messages.
    pub fn memory() -> Result<(Recorder, MemorySinkStorage)> {
        let (rec, storage) = RecordingStreamBuilder::new(APP_ID)
            .memory()
            .map_err(|e| rr_err("rerun memory sink", "open", e))?;
        Ok((Recorder::new(rec, Target::Memory)?, storage))
    }

    /// The underlying stream (to log more data next to the objects).
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Logs one object under `objects/<name>` (a repeated name gets `_2`, `_3`, … appended) and
    /// returns that entity root.
    pub fn log(&mut self, input: &VizInput) -> Result<String> {
        let base = object_root(input.name);
        let mut root = base.clone();
        let mut k = 2;
        while self.objects.iter().any(|o| o.root == root) {
            root = format!("{base}_{k}");
            k += 1;
        }
        log_object(&self.rec, &root, input).map_err(|e| match e {
            Error::Write { message, path } => Error::Write {
                path: self.target.name(),
                message: format!("{message} ({})", path.display()),
            },
            other => other,
        })?;
        let shown = root
            .trim_start_matches(OBJECTS_ROOT)
            .trim_start_matches('/');
        let rejected = input
            .rejected
            .iter()
            .map(|r| {
                (
                    r.report.metric.clone(),
                    rejected_root(&root, &r.report.metric),
                )
            })
            .collect();
        self.objects.push(LoggedObject {
            root: root.clone(),
            name: shown.to_string(),
            validated: input.validation.is_some(),
            rejected,
        });
        Ok(root)
    }

    /// The entity roots logged so far, in order.
    pub fn object_roots(&self) -> Vec<&str> {
        self.objects.iter().map(|o| o.root.as_str()).collect()
    }

    /// Sends the blueprint, flushes, and for a file closes it and renames it onto the target.
    /// A viewer that does not take the data within 10 s is an error naming the URL.
    pub fn finish(mut self) -> Result<()> {
        self.finished = true;
        let target = self.target.name();
        blueprint(&self.objects)
            .send(&self.rec, BlueprintActivation::default())
            .map_err(|e| rr_err(&target, "send blueprint", e))?;
        match &self.target {
            Target::Memory => self
                .rec
                .flush_blocking()
                .map_err(|e| rr_err(&target, "flush", e)),
            Target::Grpc { .. } => {
                self.rec
                    .flush_with_timeout(CONNECT_FLUSH_TIMEOUT)
                    .map_err(|e| {
                        rr_err(
                            &target,
                            "flush (is a viewer running? start one with `rerun`)",
                            e,
                        )
                    })
            }
            Target::File { path, tmp } => {
                let result = (|| {
                    self.rec
                        .flush_blocking()
                        .map_err(|e| rr_err(path, "flush", e))?;
                    // Drops the file sink: writes the footer and joins the writer thread.
                    self.rec.finalize_deferred_sinks();
                    let len = std::fs::metadata(tmp)
                        .map_err(|e| rr_err(path, "stat the temporary file", e))?
                        .len();
                    if len == 0 {
                        return Err(rr_err(path, "write", "empty recording"));
                    }
                    std::fs::rename(tmp, path).map_err(|e| Error::Write {
                        path: path.clone(),
                        message: format!("rename from {}: {e}", tmp.display()),
                    })
                })();
                if result.is_err() {
                    let _ = std::fs::remove_file(tmp);
                }
                result
            }
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if let (false, Target::File { tmp, .. }) = (self.finished, &self.target) {
            self.rec.finalize_deferred_sinks();
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Writes `inputs` as one recording to the `.rrd` file `path`, atomically (see
/// [`Recorder::save`]).
pub fn save_validation(path: &Path, inputs: &[VizInput]) -> Result<()> {
    let mut r = Recorder::save(path)?;
    for input in inputs {
        r.log(input)?;
    }
    r.finish()
}

/// Streams `inputs` to a running viewer at `addr` (see [`Recorder::connect`]).
pub fn connect_validation(inputs: &[VizInput], addr: Option<&str>) -> Result<()> {
    let mut r = Recorder::connect(addr)?;
    for input in inputs {
        r.log(input)?;
    }
    r.finish()
}
