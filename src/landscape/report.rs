//! Classification of minima against the symmetry set, and the `gpsym validate` report.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde::Serialize;

use super::Landscape;
use super::descent::Descent;
use super::minima::{MinimaOptions, Minimum, confirm_minima, find_minima, merge_close};
use super::polish::{PolishOptions, polish_minima};
use crate::so3::{Neighbours, geodesic_angle, rotation_vector};
use crate::symmetry::SymmetrySet;
use crate::{Error, Result};

/// The shape of a minimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MinimumKind {
    /// An isolated minimum.
    Point,
    /// A circle of equal-valued minima { rot(e, φ)·g } of a continuous symmetry.
    Circle,
    /// The whole of SO(3) (a flat landscape, e.g. the sphere's centroid-only GP).
    Everywhere,
}

/// One minimum in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimumRecord {
    /// "point", "circle" or "everywhere".
    pub kind: MinimumKind,
    /// Rotation vector θ·e (θ ∈ [0, π], radians) of the lowest point found (the identity for
    /// "everywhere").
    pub rotation_vector_rad: [f64; 3],
    /// Its rotation angle θ in degrees.
    pub angle_deg: f64,
    /// The distance there.
    pub value: f64,
    /// Geodesic distance (degrees) from that rotation to the symmetry set; for "everywhere",
    /// the largest distance of any sample to the set.
    pub distance_to_symmetry_deg: f64,
    /// Whether `distance_to_symmetry_deg` ≤ the report's `tolerance_deg`.
    pub correct: bool,
    /// For a circle: the continuous axis e (model frame).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub circle_axis: Option<[f64; 3]>,
    /// For a circle: the rotation vector of its discrete element g (the circle is
    /// { rot(e, φ)·g : φ ∈ [0, 2π) }).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub circle_base_rad: Option<[f64; 3]>,
    /// Terminal samples of the descent merged into this minimum.
    pub terminal_samples: usize,
    /// Samples whose descent ends in it.
    pub basin_samples: usize,
    /// Whether it was refined on the continuous distance.
    pub refined: bool,
    /// Whether the randomised confirmation search ran on it (minima first found off the
    /// symmetry set; see [`confirm_minima`](super::confirm_minima)).
    pub confirmed: bool,
}

/// An element of the symmetry set that no minimum reaches within tolerance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissedSymmetry {
    /// "point" (a discrete element) or "circle" (a whole continuous circle).
    pub kind: MinimumKind,
    /// Rotation vector (radians) of the element (for a circle: its discrete element g).
    pub rotation_vector_rad: [f64; 3],
    /// Its rotation angle in degrees.
    pub angle_deg: f64,
    /// For a circle: the continuous axis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub circle_axis: Option<[f64; 3]>,
}

/// The result of a landscape validation (`gpsym validate`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidateReport {
    /// What was validated (mesh path, GP file, …).
    pub source: String,
    /// The object's category (0 = asymmetric, 1…5 as the paper).
    pub category: u8,
    /// The distance's name: "AGPD", "MGPD", "ADD-S", …
    pub metric: String,
    /// Number of SO(3) samples.
    pub samples: usize,
    /// The distinct minima, by increasing value.
    pub minima: Vec<MinimumRecord>,
    /// How many of `minima` are incorrect (off the symmetry set).
    pub incorrect_minima: usize,
    /// Symmetry-set elements that no minimum reaches.
    pub missed_symmetries: Vec<MissedSymmetry>,
    /// Covering radius (dispersion) of the sample set, degrees.
    pub covering_radius_deg: f64,
    /// Wall-clock times of the stages, milliseconds: "evaluate" (only from [`validate`]),
    /// "descent", "minima" (plateaus, escape, clustering, refinement), "confirm", "polish",
    /// "classify" (continuum
    /// detection included), "total".
    pub timings_ms: BTreeMap<String, f64>,
    /// Point minima counted in the rotation-vector ball as the paper does: a rotation by π
    /// counts twice (±v on the boundary; "by π" = within 1° of 180° for a refined minimum,
    /// within the covering radius for an unrefined one). The cube's valid landscape gives 33
    /// (24 rotations).
    pub minima_in_ball: usize,
    /// The correctness tolerance, degrees: max(2 × covering radius, 3°) unless overridden.
    pub tolerance_deg: f64,
    /// The incorrect minimum with the lowest value (the deepest false minimum), if any.
    pub worst_incorrect: Option<MinimumRecord>,
    /// Distinct point minima (rotations).
    pub point_minima: usize,
    /// True when there is no incorrect minimum and no missed symmetry.
    pub valid: bool,
    /// Neighbours per sample used by the descent.
    pub neighbours_k: usize,
    /// Terminal samples of the descent (before merging).
    pub terminal_samples: usize,
    /// Smallest finite value of the landscape.
    pub value_min: f64,
    /// Largest finite value of the landscape.
    pub value_max: f64,
    /// With `gpsym validate --metric certified`: the certificate of the loss validated here
    /// (its construction and the ones rejected before it, [`crate::validate::certify`]);
    /// absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<crate::report::Certificate>,
}

impl ValidateReport {
    /// The minima in words, with the plural right and each kind named: "24 point minima (33 in
    /// the ball)", "1 circle of minima", "1 circle of minima and 2 point minima (3 in the
    /// ball)", "minimum everywhere (a flat landscape)". A continuous object's minima are
    /// circles, which the paper's in-the-ball count of point minima leaves out.
    pub fn minima_summary(&self) -> String {
        let count = |k: MinimumKind| self.minima.iter().filter(|m| m.kind == k).count();
        let (points, circles) = (count(MinimumKind::Point), count(MinimumKind::Circle));
        if count(MinimumKind::Everywhere) > 0 {
            return "minimum everywhere (a flat landscape)".to_string();
        }
        let plural =
            |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        let point_text = format!(
            "{} ({} in the ball)",
            plural(points, "point minimum", "point minima"),
            self.minima_in_ball
        );
        match (circles, points) {
            (0, _) => point_text,
            (c, 0) => plural(c, "circle of minima", "circles of minima"),
            (c, _) => format!(
                "{} and {point_text}",
                plural(c, "circle of minima", "circles of minima")
            ),
        }
    }
}

/// Descriptive fields of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportMeta {
    /// What was validated.
    pub source: String,
    /// Category number (0…5).
    pub category: u8,
    /// Distance name ("AGPD", "MGPD", "ADD-S", …).
    pub metric: String,
    /// Covering radius of the sample set, degrees (e.g. from
    /// [`covering_radius_deg`](crate::so3::covering_radius_deg)); must be finite and > 0.
    pub covering_radius_deg: f64,
}

/// Tuning of [`validate_landscape`]; `Default` gives the documented values.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateOptions {
    /// Override of the correctness tolerance (degrees). Default `None`: max(2 × covering
    /// radius, 3°). Rationale: an unrefined graph minimum is within about one covering radius
    /// of the true minimum, 2× leaves room for the shallow sides of a minimum, and the 3° floor
    /// absorbs the angular error of a detected (not exact) symmetry set and of refinement on
    /// flat-bottomed minima. Distinct symmetry elements of orders ≤ 6 are ≥ 60° apart, so the
    /// tolerance never confuses two of them at practical sample counts.
    pub tolerance_deg: Option<f64>,
    /// Merge radius = this × covering radius (default 2).
    pub merge_factor: f64,
    /// Refine minima on the continuous distance (default true).
    pub refine: bool,
    /// Smallest refinement step, degrees (default 0.05).
    pub min_step_deg: f64,
    /// Refine at most this many minima (default 2000).
    pub max_refined: usize,
    /// Run the randomised confirmation search on minima off the symmetry set before
    /// reporting them as incorrect (default true).
    pub confirm: bool,
    /// Confirm at most this many (the lowest) suspicious minima (default 200).
    pub max_confirmed: usize,
    /// Run sphere descent ([`polish_minima`](super::polish_minima)) on the minima still off
    /// the symmetry set after confirmation (default true; at most `max_confirmed` of them).
    pub polish: bool,
    /// Let sphere descent flood-fill the plateau of each minimum it keeps (default true).
    /// Needed for maxima such as MGPD, whose landscapes have exactly flat curves; averages of
    /// point distances (ADD, ADD-S) have none off the symmetry set, and there the fill only
    /// walks the small sublevel ball of every genuine minimum, at 1000 point lookups per step.
    pub plateau_search: bool,
    /// Smallest angular step (radians) of sphere descent's pattern search on S² (default
    /// 1e-4: the descending cones at A(M)GPD's half-turn saddles are a fraction of a degree
    /// wide; see [`PolishOptions::angle_min_rad`](super::PolishOptions::angle_min_rad)).
    pub polish_angle_min_rad: f64,
    /// Directions of sphere descent's first probe of each sphere (default 96; see
    /// [`PolishOptions::probe_directions`](super::PolishOptions::probe_directions)).
    pub polish_probe_directions: usize,
    /// Plateau tolerance of the descent's minima, as a fraction of the value range (default
    /// 1e-6; see [`MinimaOptions::plateau`](super::MinimaOptions::plateau)).
    pub plateau_rel: f64,
    /// A minimum's value is "equal to the global minimum" within this fraction of the value
    /// range (default 0.01) when forming circle and everywhere records.
    pub value_tol_rel: f64,
    /// Escape radius = this × covering radius (default 3; see
    /// [`MinimaOptions::escape_radius_rad`]).
    pub escape_factor: f64,
    /// A symmetry circle is a "circle" minimum when the distance evaluated at this many
    /// evenly spaced points on it (default 360) stays within the value tolerance of the
    /// global minimum.
    pub circle_points: usize,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions {
            tolerance_deg: None,
            merge_factor: 2.0,
            refine: true,
            min_step_deg: 0.05,
            max_refined: 2000,
            confirm: true,
            max_confirmed: 200,
            polish: true,
            plateau_search: true,
            polish_angle_min_rad: 1e-4,
            polish_probe_directions: 96,
            plateau_rel: 1e-6,
            value_tol_rel: 0.01,
            escape_factor: 3.0,
            circle_points: 360,
        }
    }
}

/// Evaluates `distance` on `samples` and validates the landscape with the default options:
/// [`Landscape::evaluate`] then [`validate_landscape`]. `neighbours` must be built on the same
/// samples (e.g. `Neighbours::build(samples, 12)`); `covering_radius_deg` is the samples'
/// dispersion. The evaluation time is reported as `timings_ms["evaluate"]`.
#[allow(clippy::too_many_arguments)]
pub fn validate(
    samples: &[UnitQuaternion<f64>],
    neighbours: &Neighbours,
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    set: &SymmetrySet,
    source: &str,
    category: u8,
    metric_name: &str,
    covering_radius_deg: f64,
) -> Result<ValidateReport> {
    let t0 = Instant::now();
    let landscape = Landscape::evaluate(samples.to_vec(), &distance);
    let eval_ms = ms(t0);
    let meta = ReportMeta {
        source: source.to_string(),
        category,
        metric: metric_name.to_string(),
        covering_radius_deg,
    };
    let mut report = validate_landscape(
        &landscape,
        neighbours,
        &distance,
        set,
        &meta,
        &ValidateOptions::default(),
    )?;
    report.timings_ms.insert("evaluate".into(), eval_ms);
    if let Some(t) = report.timings_ms.get_mut("total") {
        *t += eval_ms;
    }
    Ok(report)
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Angle (radians) from rotation `m` to the circle { rot(e, φ) }.
fn distance_to_circle(m: &UnitQuaternion<f64>, e: &Unit<Vector3<f64>>) -> f64 {
    let q = m.quaternion();
    let overlap = (q.w * q.w + q.imag().dot(e).powi(2)).sqrt().min(1.0);
    2.0 * overlap.acos()
}

/// The distinct circles { rot(e, φ)·g } of a continuous set: their base elements g.
fn unique_circles(set: &SymmetrySet, e: &Unit<Vector3<f64>>) -> Vec<UnitQuaternion<f64>> {
    let mut out: Vec<UnitQuaternion<f64>> = Vec::new();
    for g in &set.discrete {
        if !out
            .iter()
            .any(|h| distance_to_circle(&(g * h.inverse()), e) < 1e-6)
        {
            out.push(*g);
        }
    }
    if out.is_empty() {
        out.push(UnitQuaternion::identity());
    }
    out
}

fn point_record(m: &Minimum, set: &SymmetrySet, tol: f64) -> MinimumRecord {
    let v = rotation_vector(&m.rotation);
    let d = set.distance_rad(&m.rotation);
    MinimumRecord {
        kind: MinimumKind::Point,
        rotation_vector_rad: arr(&v),
        angle_deg: v.norm().to_degrees(),
        value: m.value,
        distance_to_symmetry_deg: d.to_degrees(),
        correct: d <= tol,
        circle_axis: None,
        circle_base_rad: None,
        terminal_samples: m.terminals.len(),
        basin_samples: m.basin_samples,
        refined: m.refined,
        confirmed: m.confirmed,
    }
}

/// Validates a precomputed landscape: greedy descent over `neighbours`, escape, clustering and
/// refinement ([`find_minima`]; refinement calls `distance` on small batches), confirmation of
/// the minima off the set ([`confirm_minima`]), continuum detection and classification
/// against `set`.
///
/// - **Flat landscape** (value range ≤ 1e-12 + 1e-9·max|value|): one "everywhere" record,
///   correct iff the set is spherical.
/// - **Spherical set**: all minima are merged into one "everywhere" record (every rotation is
///   a symmetry).
/// - **Continuous axis e**: for each distinct circle { rot(e, φ)·g }, the minima on it (within
///   tolerance) become one "circle" record when the lowest of them is at the global minimum
///   and the distance evaluated along the whole circle (`circle_points` points) stays there
///   too (both within `value_tol_rel` of the value range).
/// - Everything else is a "point" record; correct iff its distance to the set ≤ tolerance.
///
/// Missed symmetries: discrete elements with no point minimum within tolerance; for a
/// continuous set, circles with no minimum on them. Fails when the landscape is empty, the
/// graph was built on a different number of samples, or the covering radius is not > 0.
pub fn validate_landscape(
    landscape: &Landscape,
    neighbours: &Neighbours,
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    set: &SymmetrySet,
    meta: &ReportMeta,
    opts: &ValidateOptions,
) -> Result<ValidateReport> {
    let t_total = Instant::now();
    let n = landscape.len();
    if n == 0 {
        return Err(Error::InvalidOption("validate: no samples".into()));
    }
    if neighbours.len() != n && n > 1 {
        return Err(Error::InvalidOption(format!(
            "validate: neighbour graph has {} rows for {n} samples",
            neighbours.len()
        )));
    }
    let cov_deg = meta.covering_radius_deg;
    if !(cov_deg.is_finite() && cov_deg > 0.0) {
        return Err(Error::InvalidOption(format!(
            "validate: covering radius must be > 0 (got {cov_deg})"
        )));
    }
    let tol_deg = opts
        .tolerance_deg
        .filter(|t| t.is_finite() && *t >= 0.0)
        .unwrap_or((2.0 * cov_deg).max(3.0));
    let tol = tol_deg.to_radians();
    let cov = cov_deg.to_radians();
    let mut timings = BTreeMap::new();
    let (vmin, vmax) = landscape.value_range();
    let scale = vmin.abs().max(vmax.abs());
    let flat = vmin.is_finite() && vmax - vmin <= 1e-12 + 1e-9 * scale;
    let vtol = opts.value_tol_rel * (vmax - vmin).max(0.0) + 1e-12 + 1e-9 * scale;

    let mut records: Vec<MinimumRecord> = Vec::new();
    let terminal_samples;
    if flat {
        // Every sample is a minimum: one record. Its distance to the set is the worst sample's.
        let t = Instant::now();
        let stride = (n / 20_000).max(1);
        let worst = landscape
            .samples
            .iter()
            .step_by(stride)
            .map(|q| set.distance_rad(q))
            .fold(0.0, f64::max);
        records.push(MinimumRecord {
            kind: MinimumKind::Everywhere,
            rotation_vector_rad: [0.0; 3],
            angle_deg: 0.0,
            value: vmin,
            distance_to_symmetry_deg: worst.to_degrees(),
            correct: set.spherical || worst <= tol,
            circle_axis: None,
            circle_base_rad: None,
            terminal_samples: n,
            basin_samples: n,
            refined: false,
            confirmed: false,
        });
        terminal_samples = n;
        timings.insert("classify".to_string(), ms(t));
    } else {
        let t = Instant::now();
        let descent = Descent::run(&landscape.values, neighbours);
        timings.insert("descent".to_string(), ms(t));
        terminal_samples = descent.minima.len();

        let t = Instant::now();
        let mut mopts = MinimaOptions::from_covering_radius_deg(cov_deg);
        mopts.merge_radius_rad = opts.merge_factor * cov;
        mopts.escape_radius_rad = opts.escape_factor * cov;
        mopts.refine = opts.refine;
        mopts.min_step_rad = opts.min_step_deg.to_radians();
        mopts.max_refined = opts.max_refined;
        mopts.plateau_tol = opts.plateau_rel * (vmax - vmin).max(0.0);
        let mut minima = find_minima(landscape, &descent, neighbours, &distance, &mopts);
        timings.insert("minima".to_string(), ms(t));

        // Confirm the minima off the set before calling them incorrect.
        let t = Instant::now();
        if opts.confirm && !set.spherical {
            let idx: Vec<usize> = (0..minima.len())
                .filter(|&i| set.distance_rad(&minima[i].rotation) > tol)
                .take(opts.max_confirmed)
                .collect();
            if !idx.is_empty() {
                let mut sub: Vec<Minimum> = idx.iter().map(|&i| minima[i].clone()).collect();
                confirm_minima(&mut sub, &distance, &mopts);
                for (m, &i) in sub.into_iter().zip(&idx) {
                    minima[i] = m;
                }
                minima = merge_close(minima, mopts.merge_radius_rad);
            }
        }
        timings.insert("confirm".to_string(), ms(t));

        // Sphere descent from the minima still off the set: a saddle or a narrow valley of the
        // non-smooth distance is left along its floor; a genuine minimum stays.
        let t = Instant::now();
        if opts.polish && !set.spherical {
            let idx: Vec<usize> = (0..minima.len())
                .filter(|&i| set.distance_rad(&minima[i].rotation) > tol)
                .take(opts.max_confirmed)
                .collect();
            if !idx.is_empty() {
                let mut popts = PolishOptions::from_covering_radius_deg(cov_deg);
                popts.angle_min_rad = opts.polish_angle_min_rad;
                popts.probe_directions = opts.polish_probe_directions;
                if opts.plateau_search {
                    popts.flat_tol = 0.25 * (vmax - vmin).max(0.0) * popts.lattice_step_rad;
                }
                let mut sub: Vec<Minimum> = idx.iter().map(|&i| minima[i].clone()).collect();
                polish_minima(&mut sub, &distance, &popts);
                for (m, &i) in sub.into_iter().zip(&idx) {
                    minima[i] = m;
                }
                minima = merge_close(minima, mopts.merge_radius_rad);
            }
        }
        timings.insert("polish".to_string(), ms(t));

        let t = Instant::now();
        let gmin = minima.iter().map(|m| m.value).fold(f64::INFINITY, f64::min);
        let mut used = vec![false; minima.len()];
        if set.spherical {
            if let Some(best) = minima.first() {
                let v = rotation_vector(&best.rotation);
                records.push(MinimumRecord {
                    kind: MinimumKind::Everywhere,
                    rotation_vector_rad: arr(&v),
                    angle_deg: v.norm().to_degrees(),
                    value: best.value,
                    distance_to_symmetry_deg: 0.0,
                    correct: true,
                    circle_axis: None,
                    circle_base_rad: None,
                    terminal_samples: minima.iter().map(|m| m.terminals.len()).sum(),
                    basin_samples: minima.iter().map(|m| m.basin_samples).sum(),
                    refined: best.refined,
                    confirmed: false,
                });
                used.iter_mut().for_each(|u| *u = true);
            }
        } else if let Some(e) = &set.continuous_axis {
            for g in unique_circles(set, e) {
                let ginv = g.inverse();
                let on: Vec<usize> = (0..minima.len())
                    .filter(|&i| {
                        !used[i] && distance_to_circle(&(minima[i].rotation * ginv), e) <= tol
                    })
                    .collect();
                if on.is_empty() || minima[on[0]].value > gmin + vtol {
                    continue;
                }
                // The whole circle must be at the global minimum, not just the minima found.
                let steps = opts.circle_points.max(8);
                let circle: Vec<UnitQuaternion<f64>> = (0..steps)
                    .map(|i| {
                        let phi = std::f64::consts::TAU * i as f64 / steps as f64;
                        UnitQuaternion::from_axis_angle(e, phi) * g
                    })
                    .collect();
                let along = distance(&circle);
                let worst = along
                    .iter()
                    .map(|v| if v.is_nan() { f64::INFINITY } else { *v })
                    .fold(f64::NEG_INFINITY, f64::max);
                if along.len() < steps || worst > gmin + vtol {
                    continue;
                }
                // `on` is sorted by value (minima are), so on[0] is the lowest.
                let best = &minima[on[0]];
                let v = rotation_vector(&best.rotation);
                let d = set.distance_rad(&best.rotation);
                records.push(MinimumRecord {
                    kind: MinimumKind::Circle,
                    rotation_vector_rad: arr(&v),
                    angle_deg: v.norm().to_degrees(),
                    value: best.value,
                    distance_to_symmetry_deg: d.to_degrees(),
                    correct: d <= tol,
                    circle_axis: Some(arr(e)),
                    circle_base_rad: Some(arr(&rotation_vector(&g))),
                    terminal_samples: on.iter().map(|&i| minima[i].terminals.len()).sum(),
                    basin_samples: on.iter().map(|&i| minima[i].basin_samples).sum(),
                    refined: best.refined,
                    confirmed: false,
                });
                for i in on {
                    used[i] = true;
                }
            }
        }
        for (m, u) in minima.iter().zip(&used) {
            if !u {
                records.push(point_record(m, set, tol));
            }
        }
        records.sort_by(|a, b| {
            a.value
                .total_cmp(&b.value)
                .then(a.angle_deg.total_cmp(&b.angle_deg))
        });
        timings.insert("classify".to_string(), ms(t));
    }

    let missed = missed_symmetries(&records, set, tol);
    let incorrect_minima = records.iter().filter(|r| !r.correct).count();
    let worst_incorrect = records
        .iter()
        .filter(|r| !r.correct)
        .min_by(|a, b| {
            a.value.total_cmp(&b.value).then(
                b.distance_to_symmetry_deg
                    .total_cmp(&a.distance_to_symmetry_deg),
            )
        })
        .cloned();
    let points: Vec<&MinimumRecord> = records
        .iter()
        .filter(|r| r.kind == MinimumKind::Point)
        .collect();
    // A half-turn sits at ±v on the ball's boundary. Refined minima of half-turns land within
    // hundredths of a degree of 180°; unrefined ones within a covering radius.
    let minima_in_ball = points
        .iter()
        .map(|r| {
            let slack = if r.refined { 1.0 } else { cov_deg };
            if r.angle_deg >= 180.0 - slack { 2 } else { 1 }
        })
        .sum();
    timings.insert("total".to_string(), ms(t_total));
    Ok(ValidateReport {
        source: meta.source.clone(),
        category: meta.category,
        metric: meta.metric.clone(),
        samples: n,
        incorrect_minima,
        valid: incorrect_minima == 0 && missed.is_empty(),
        missed_symmetries: missed,
        covering_radius_deg: cov_deg,
        timings_ms: timings,
        minima_in_ball,
        tolerance_deg: tol_deg,
        worst_incorrect,
        point_minima: points.len(),
        neighbours_k: neighbours.k(),
        terminal_samples,
        value_min: vmin,
        value_max: vmax,
        minima: records,
        certificate: None,
    })
}

fn record_rotation(r: &MinimumRecord) -> UnitQuaternion<f64> {
    let [x, y, z] = r.rotation_vector_rad;
    UnitQuaternion::from_scaled_axis(Vector3::new(x, y, z))
}

/// The elements of `set` that no record reaches within `tol` (radians).
fn missed_symmetries(
    records: &[MinimumRecord],
    set: &SymmetrySet,
    tol: f64,
) -> Vec<MissedSymmetry> {
    if records.iter().any(|r| r.kind == MinimumKind::Everywhere) || set.spherical {
        return Vec::new();
    }
    let rots: Vec<UnitQuaternion<f64>> = records.iter().map(record_rotation).collect();
    let mut out = Vec::new();
    match &set.continuous_axis {
        Some(e) => {
            for g in unique_circles(set, e) {
                let ginv = g.inverse();
                let hit = rots
                    .iter()
                    .any(|q| distance_to_circle(&(q * ginv), e) <= tol);
                if !hit {
                    let v = rotation_vector(&g);
                    out.push(MissedSymmetry {
                        kind: MinimumKind::Circle,
                        rotation_vector_rad: arr(&v),
                        angle_deg: v.norm().to_degrees(),
                        circle_axis: Some(arr(e)),
                    });
                }
            }
        }
        None => {
            for g in &set.discrete {
                let hit = rots.iter().any(|q| geodesic_angle(q, g) <= tol);
                if !hit {
                    let v = rotation_vector(g);
                    out.push(MissedSymmetry {
                        kind: MinimumKind::Point,
                        rotation_vector_rad: arr(&v),
                        angle_deg: v.norm().to_degrees(),
                        circle_axis: None,
                    });
                }
            }
        }
    }
    out
}
