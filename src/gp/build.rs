//! Construction of grouped primitives from a symmetry analysis (supplement §B, ES6D code §2.1).

use super::{GpMetric, GroupedPrimitives};
use crate::mesh::Mesh;
use crate::symmetry::{Category, SymmetryAnalysis};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use std::f64::consts::TAU;

/// Which conventions to build the GP with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GpStyle {
    /// The paper, done faithfully: centroid on the axis, per-object extents in the mesh unit,
    /// auxiliary points at the full extent, principal axes for asymmetric objects.
    #[default]
    Paper,
    /// The ES6D reference code: point-mean centroid, world-x auxiliary base, 0.8 × 0.8 auxiliary
    /// length, model-frame axes trimmed for asymmetric objects, every object normalised so its
    /// farthest primitive lies `radius` from the centroid.
    Es6d,
}

/// Options of [`GroupedPrimitives::build`].
#[derive(Debug, Clone)]
pub struct GpOptions {
    /// The style.
    pub style: GpStyle,
    /// ES6D style: the dataset-wide GP radius R_avg (mesh unit); `None` = the object's own
    /// bounding-box half-diagonal.
    pub radius: Option<f64>,
    /// Paper style: drop the shortest principal axis of an asymmetric object (the reference's trim).
    pub trim_asymmetric: bool,
    /// Paper style, category 2: the axis tip lies at least this × the auxiliary ring's radius
    /// from the centroid (default 1). MGPD is a max of the tip term and the ring term, and
    /// when the tip is much shorter than the ring the two tie at tilts of ≈ 120° and form
    /// genuine wrong minima: below ≈ 0.9 for some orders in 2…13, at 0.4 (T-LESS obj 27's
    /// extents) 16 of them (docs/validation.md, `examples/cat2_proportions.rs`). `0` keeps
    /// the pure extents.
    pub discrete_tip_min_ratio: f64,
    /// Surface samples used to measure extents.
    pub n_samples: usize,
}

impl Default for GpOptions {
    fn default() -> Self {
        GpOptions {
            style: GpStyle::Paper,
            radius: None,
            trim_asymmetric: false,
            discrete_tip_min_ratio: 1.0,
            n_samples: 20_000,
        }
    }
}

/// Largest |v · (p − c)| over the samples: the object's extent along `v`.
fn extent(samples: &[Point3<f64>], c: &Point3<f64>, v: &Vector3<f64>) -> f64 {
    samples
        .iter()
        .map(|p| (p - c).dot(v).abs())
        .fold(0.0, f64::max)
}

impl GroupedPrimitives {
    /// Builds the GP of `mesh` from its symmetry analysis.
    ///
    /// Per category (supplement): 1 → one axis tip; 2 → the axis tip and |a| auxiliary points
    /// around the axis (metric MGPD); 3 → the centroid only; 4 → both axis tips; 5 → one group
    /// per orbit of axis tips under the symmetry group; asymmetric → three principal axes.
    /// Group 0 is always the centroid. Points are absolute, in the mesh frame and unit. Paper
    /// style puts each group at the object's extent along it, except that a category-2 axis tip
    /// is lengthened to the auxiliary ring's radius ([`GpOptions::discrete_tip_min_ratio`]), so
    /// that every minimum of its MGPD is a correct pose.
    pub fn build(mesh: &Mesh, sym: &SymmetryAnalysis, opts: &GpOptions) -> GroupedPrimitives {
        let samples = mesh.sample_surface(opts.n_samples, 0x6770).points;
        let es6d = opts.style == GpStyle::Es6d;
        // Centre: the paper's object frame is the centroid; for single-axis objects take its
        // projection on the axis line so the GP is exactly symmetric.
        let c = if es6d {
            let sum: Vector3<f64> = samples.iter().map(|p| p.coords).sum();
            Point3::from(sum / samples.len().max(1) as f64)
        } else {
            match (sym.category, sym.axes.first()) {
                (
                    Category::Continuous | Category::Discrete | Category::ContinuousWithFlips,
                    Some(a),
                ) => {
                    let d = sym.centroid - a.point;
                    a.point + a.axis.into_inner() * d.dot(&a.axis)
                }
                _ => sym.centroid,
            }
        };
        let axis0 = sym.axes.first().map(|a| a.axis);
        // Directions (unit) per group, before scaling.
        let mut dirs: Vec<Vec<Vector3<f64>>> = Vec::new();
        let mut aux_factor = vec![];
        match (sym.category, axis0) {
            (Category::Spherical, _) => {}
            (Category::Continuous, Some(e)) => dirs.push(vec![e.into_inner()]),
            (Category::ContinuousWithFlips, Some(e)) => {
                dirs.push(vec![e.into_inner(), -e.into_inner()])
            }
            (Category::Discrete, Some(e)) => {
                let n = sym.axes[0].order.unwrap_or(2).max(2);
                let base = if es6d {
                    es6d_base(&e)
                } else {
                    shape_base(&samples, &c, &e)
                };
                let generator = UnitQuaternion::from_axis_angle(&e, TAU / n as f64);
                let mut aux = Vec::with_capacity(n as usize);
                let mut b = base.into_inner();
                for _ in 0..n {
                    b = generator * b;
                    aux.push(b);
                }
                dirs.push(vec![e.into_inner()]);
                dirs.push(aux);
                aux_factor = vec![(1, if es6d { 0.8 } else { 1.0 })];
            }
            (Category::MultiDiscrete, _) => {
                // Primitives are the tips ±e of every axis; two tips share a group when a group
                // element maps one onto the other (within 3°, the group is measured, not exact).
                let tips: Vec<Vector3<f64>> = sym
                    .axes
                    .iter()
                    .flat_map(|a| [a.axis.into_inner(), -a.axis.into_inner()])
                    .collect();
                let mut assigned = vec![false; tips.len()];
                let cos_tol = 3f64.to_radians().cos();
                for i in 0..tips.len() {
                    if assigned[i] {
                        continue;
                    }
                    assigned[i] = true;
                    let mut members = vec![tips[i]];
                    for j in (i + 1)..tips.len() {
                        if !assigned[j]
                            && sym
                                .group
                                .iter()
                                .any(|g| (g * tips[i]).dot(&tips[j]) > cos_tol)
                        {
                            assigned[j] = true;
                            members.push(tips[j]);
                        }
                    }
                    dirs.push(members);
                }
            }
            _ => {
                // Asymmetric: principal axes (paper) or model-frame axes (ES6D), signs from the shape.
                let axes: Vec<Vector3<f64>> = if es6d {
                    vec![Vector3::x(), Vector3::y(), Vector3::z()]
                } else {
                    let pa = mesh
                        .sample_surface(4000, 0x51)
                        .principal_axes(&sym.centroid);
                    pa.axes
                        .iter()
                        .rev()
                        .map(|a| skew_sign(&samples, &c, &a.into_inner()))
                        .collect()
                };
                let mut groups: Vec<(f64, Vector3<f64>)> =
                    axes.iter().map(|a| (extent(&samples, &c, a), *a)).collect();
                if es6d || opts.trim_asymmetric {
                    // drop the axis of smallest extent, keep the others in their order
                    if let Some(imin) =
                        (0..groups.len()).min_by(|&i, &j| groups[i].0.total_cmp(&groups[j].0))
                    {
                        groups.remove(imin);
                    }
                }
                for (_, a) in groups {
                    dirs.push(vec![a]);
                }
            }
        }
        // Scale by shape: each primitive becomes v · (extent along v); auxiliary groups keep
        // their factor (ES6D applies 0.8 before and the extent after: 0.64 × extent).
        let mut groups: Vec<Vec<Vector3<f64>>> = dirs
            .iter()
            .enumerate()
            .map(|(gi, g)| {
                let f = aux_factor
                    .iter()
                    .find(|(i, _)| *i == gi)
                    .map(|&(_, f)| f)
                    .unwrap_or(1.0);
                // One extent per group keeps the group exactly symmetric.
                let ext = g
                    .iter()
                    .map(|v| extent(&samples, &c, v))
                    .fold(0.0, f64::max);
                g.iter().map(|v| v * f * (f * ext)).collect::<Vec<_>>()
            })
            .collect();
        if !es6d {
            // Paper style: auxiliary points at the full extent (the f·f above is 1), and for
            // category 2 the tip no shorter than `discrete_tip_min_ratio` × the ring radius.
            if sym.category == Category::Discrete && groups.len() == 2 {
                let ring = groups[1].first().map_or(0.0, |v| v.norm());
                let floor = opts.discrete_tip_min_ratio * ring;
                if let Some(tip) = groups[0].first_mut() {
                    let len = tip.norm();
                    if len > 0.0 && len < floor {
                        *tip *= floor / len;
                    }
                }
            }
        } else {
            let longest = groups
                .iter()
                .flatten()
                .map(|v| v.norm())
                .fold(0.0, f64::max);
            let radius = opts
                .radius
                .unwrap_or_else(|| mesh.bounding_box_diagonal() / 2.0);
            if longest > 0.0 {
                for g in groups.iter_mut() {
                    for v in g.iter_mut() {
                        *v *= radius / longest;
                    }
                }
            }
        }
        let mut out = vec![vec![c]];
        out.extend(
            groups
                .into_iter()
                .map(|g| g.into_iter().map(|v| c + v).collect()),
        );
        GroupedPrimitives {
            metric: if sym.category == Category::Discrete {
                GpMetric::Mgpd
            } else {
                GpMetric::Agpd
            },
            groups: out,
        }
    }
}

/// The ES6D auxiliary base: world x projected onto the plane perpendicular to `e`, with a
/// deterministic fallback when `e` is parallel to x (the reference code's NaN case).
fn es6d_base(e: &Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
    let x = Vector3::x();
    let pv = x - e.into_inner() * e.dot(&x);
    Unit::try_new(pv, 1e-6).unwrap_or_else(|| {
        Unit::new_normalize(Vector3::y() - e.into_inner() * e.dot(&Vector3::y()))
    })
}

/// An orientation-independent base perpendicular to `e`: towards the surface sample farthest
/// from the axis, so the auxiliary points follow the object's own shape.
fn shape_base(
    samples: &[Point3<f64>],
    c: &Point3<f64>,
    e: &Unit<Vector3<f64>>,
) -> Unit<Vector3<f64>> {
    let mut best = Vector3::zeros();
    let mut best_r = -1.0;
    for p in samples {
        let d = p - c;
        let perp = d - e.into_inner() * d.dot(e);
        let r = perp.norm();
        if r > best_r {
            best_r = r;
            best = perp;
        }
    }
    Unit::try_new(best, 1e-12).unwrap_or_else(|| crate::symmetry::refine::perpendicular_basis(e).0)
}

/// The sign of `a` that points towards the heavier tail of the shape (third moment), so the
/// asymmetric GP does not depend on the sign an eigen-solver returns.
fn skew_sign(samples: &[Point3<f64>], c: &Point3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
    let m3: f64 = samples.iter().map(|p| (p - c).dot(a).powi(3)).sum();
    if m3 < 0.0 { -a } else { *a }
}
