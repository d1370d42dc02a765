//! From detections to the symmetry group and the category: a continuous axis with its
//! perpendicular flips, or a finite group grown one verified generator at a time; the axes read
//! off the group, sorted; the category and the symmetry set for validation.
//!
//! Entry points: [`Ctx::assemble`], [`close_group`] and [`close_group_by`] (public), and
//! [`canonical`], the sign convention of an axis line.

use super::analysis::{Ctx, DEFAULT_MAX_ORDER, Detection, SymmetryAnalysis, SymmetryAxis};
use super::refine::AxisLine;
use super::{Category, SymmetrySet};
use crate::mesh::Mesh;
use crate::{Error, Result};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

impl Ctx<'_> {
    pub(super) fn assemble(
        &self,
        mesh: &Mesh,
        centroid: Point3<f64>,
        centroid_kind: crate::mesh::CentroidKind,
        diameter: f64,
        detections: Vec<Detection>,
    ) -> Result<SymmetryAnalysis> {
        let rho = self.opts.rho;
        let to_point = |d: &Detection| centroid + d.line.offset * diameter;
        // The point a group of axes turns about (offset from the centroid): a solid's volume
        // centroid, which its every symmetry fixes exactly; else (a cloud's point mean, an
        // open surface's centroid, which an unevenly scanned surface pulls off the centre:
        // YCB-V's foam brick by 1.3 % d) the point of the first generator's line (the highest
        // order, the best residual) nearest the centroid. The point where all the lines meet
        // was tried: it lets a near-flip pick its own height on the main axis, and T-LESS
        // obj 27's flips then passed on its clouds (seed 7: 5 rows lost).
        let centre_of = |lines: &[AxisLine]| match lines {
            [one] => one.offset,
            _ if centroid_kind == crate::mesh::CentroidKind::Volume => Vector3::zeros(),
            [first, ..] => first.offset,
            [] => Vector3::zeros(),
        };
        let mut continuous_line = detections.iter().find(|d| d.order.is_none()).cloned();
        let mut axes: Vec<SymmetryAxis> = Vec::new();
        let mut group = vec![UnitQuaternion::identity()];

        if let Some(c) = &continuous_line {
            // With a continuous axis, the only other symmetries are perpendicular flips.
            let flips: Vec<&Detection> = detections
                .iter()
                .filter(|d| {
                    d.order == Some(2)
                        && d.line.dir.dot(&c.line.dir).abs() < (5f64).to_radians().sin()
                })
                .collect();
            axes.push(SymmetryAxis {
                axis: c.line.dir,
                point: to_point(c),
                order: None,
                continuous: true,
                residual: c.residual * diameter,
            });
            if !flips.is_empty() {
                // Every flip perpendicular to the continuous axis is the same symmetry modulo
                // the rotation about it: report the canonical one.
                let dir = canonical_flip_axis(&c.line.dir);
                let flip = UnitQuaternion::from_axis_angle(&dir, PI);
                group.push(flip);
                axes.push(SymmetryAxis {
                    axis: dir,
                    point: centroid,
                    order: Some(2),
                    continuous: false,
                    residual: self.stats(&flip, &Vector3::zeros()).mean * diameter,
                });
            }
        } else {
            // Discrete: grow the group one generator at a time (highest order first), adding a
            // generator only when the group does not already hold it, and keeping it only when
            // every element of the new closure passes the test. A minimal generating set keeps
            // the measurement errors of the axes from compounding in the closure.
            let mut order: Vec<Detection> = detections.clone();
            order.sort_by(|a, b| {
                b.order
                    .cmp(&a.order)
                    .then(a.residual.total_cmp(&b.residual))
            });
            let mut gens: Vec<Detection> = Vec::new();
            // The highest order of a verified closure that only the order limit rejected.
            let mut beyond_limit: Option<u32> = None;
            for d in order {
                let Some(n) = d.order else { continue };
                let g = UnitQuaternion::from_axis_angle(&d.line.dir, TAU / n as f64);
                if group.iter().any(|e| e.angle_to(&g) < 2e-2) {
                    continue;
                }
                let mut generators: Vec<UnitQuaternion<f64>> = gens
                    .iter()
                    .filter_map(|x| {
                        x.order
                            .map(|m| UnitQuaternion::from_axis_angle(&x.line.dir, TAU / m as f64))
                    })
                    .collect();
                generators.push(g);
                let lines: Vec<AxisLine> = gens.iter().chain([&d]).map(|x| x.line).collect();
                let offset = centre_of(&lines);
                if let Some(closed) = close_group(&generators, 240) {
                    // Orders up to the default limit are checked even below a lower
                    // `max_order`: a verified group the limit cuts would be reported as a
                    // smaller, inconsistent one (a cube with max_order 2 as one 2-fold axis).
                    let limit = self.opts.max_order.max(DEFAULT_MAX_ORDER);
                    if is_point_group(&closed, limit)
                        && closed[1..].par_iter().all(|r| self.passes(r, &offset))
                    {
                        let highest = highest_order(&closed);
                        if highest > self.opts.max_order {
                            beyond_limit = beyond_limit.max(Some(highest));
                        } else {
                            group = closed;
                            gens.push(d);
                        }
                    }
                }
            }
            if let Some(n) = beyond_limit {
                return Err(Error::Analysis(format!(
                    "{}: its symmetry group has a rotation of order {n}, above max_order {} \
                     (the symmetries found up to that order close into it, and a group cut at \
                     the limit would be inconsistent); raise --max-order to at least {n}",
                    mesh.source().display(),
                    self.opts.max_order
                )));
            }
            let lines: Vec<AxisLine> = gens.iter().map(|x| x.line).collect();
            let centre = centroid + centre_of(&lines) * diameter;
            axes = axes_of_group(&group, rho)
                .into_iter()
                .map(|(dir, n)| {
                    let det = gens
                        .iter()
                        .find(|d| d.line.dir.dot(&dir).abs() > (3f64).to_radians().cos());
                    let point = match (gens.len(), det) {
                        (1, Some(d)) => to_point(d),
                        _ => centre,
                    };
                    let offset = (point - centroid) / diameter;
                    let residual = self
                        .stats(
                            &UnitQuaternion::from_axis_angle(&dir, TAU / n as f64),
                            &offset,
                        )
                        .mean
                        * diameter;
                    SymmetryAxis {
                        axis: dir,
                        point,
                        order: Some(n),
                        continuous: n > rho,
                        residual,
                    }
                })
                .collect();
            // A finite order above ρ counts as continuous (paper): the validation set treats it as a circle.
            if let Some(a) = axes.iter().find(|a| a.continuous) {
                continuous_line = Some(Detection {
                    line: AxisLine {
                        dir: a.axis,
                        offset: (a.point - centroid) / diameter,
                    },
                    order: a.order,
                    residual: a.residual / diameter,
                    provisional: false,
                });
            }
        }
        sort_axes(&mut axes);
        let n_lines = axes.len();
        let n_cont = axes.iter().filter(|a| a.continuous).count();
        let category = Category::from_counts(2 * n_lines, 2 * n_cont);
        let set = match (&continuous_line, category) {
            (Some(c), Category::Continuous | Category::ContinuousWithFlips) => {
                let mut discrete = vec![UnitQuaternion::identity()];
                if let Some(flip) = axes.iter().find(|a| {
                    !a.continuous && a.order == Some(2) && a.axis.dot(&c.line.dir).abs() < 0.1
                }) {
                    discrete.push(UnitQuaternion::from_axis_angle(&flip.axis, PI));
                }
                SymmetrySet {
                    center: centroid + c.line.offset * diameter,
                    discrete,
                    continuous_axis: Some(c.line.dir),
                    spherical: false,
                }
            }
            _ => SymmetrySet {
                center: axes.first().map_or(centroid, |a| a.point),
                discrete: group.clone(),
                continuous_axis: None,
                spherical: category == Category::Spherical,
            },
        };
        Ok(SymmetryAnalysis {
            centroid,
            centroid_kind,
            diameter,
            axes,
            category,
            set,
            group,
            noise_floor: self.test.noise_floor,
            surface_noise: self.test.surface_noise,
            tolerance_floor: self.abs_floor,
            distance_shortfall: self.test.calibration().shortfalls(),
            evidence: Vec::new(),
            near_symmetries: Vec::new(),
        })
    }
}

/// Closes the group generated by `generators` (quaternions merged within 2e-2 rad); `None` when it
/// exceeds `max_size` elements (not a finite group within tolerance).
pub fn close_group(
    generators: &[UnitQuaternion<f64>],
    max_size: usize,
) -> Option<Vec<UnitQuaternion<f64>>> {
    close_group_by(generators, max_size, |a, b| a.angle_to(b) < 2e-2)
}

/// [`close_group`] with its own equality: `same(candidate, element)` says that a new product is
/// an element already found (e.g. modulo a continuous rotation). Identity first, then breadth
/// first; `None` above `max_size` elements.
pub fn close_group_by(
    generators: &[UnitQuaternion<f64>],
    max_size: usize,
    same: impl Fn(&UnitQuaternion<f64>, &UnitQuaternion<f64>) -> bool,
) -> Option<Vec<UnitQuaternion<f64>>> {
    let mut elements = vec![UnitQuaternion::identity()];
    let mut frontier = elements.clone();
    while !frontier.is_empty() {
        let mut next = Vec::new();
        for e in &frontier {
            for g in generators {
                let p = g * e;
                if !elements.iter().any(|x| same(&p, x)) {
                    elements.push(p);
                    next.push(p);
                    if elements.len() > max_size {
                        return None;
                    }
                }
            }
        }
        frontier = next;
    }
    Some(elements)
}

/// The axis lines of a finite group with the order of each (number of elements about that line, + 1).
fn axes_of_group(group: &[UnitQuaternion<f64>], _rho: u32) -> Vec<(Unit<Vector3<f64>>, u32)> {
    let mut lines: Vec<(Unit<Vector3<f64>>, u32)> = Vec::new();
    for g in group.iter() {
        if g.angle() < 1e-3 {
            continue;
        }
        let Some(axis) = g.axis() else { continue };
        let axis = canonical(axis);
        match lines.iter_mut().find(|(l, _)| l.dot(&axis).abs() > 0.9995) {
            Some((_, n)) => *n += 1,
            None => lines.push((axis, 2)),
        }
    }
    lines
}

/// The highest order of any rotation axis of a finite group (1 for the trivial group).
fn highest_order(group: &[UnitQuaternion<f64>]) -> u32 {
    axes_of_group(group, 0)
        .iter()
        .map(|l| l.1)
        .max()
        .unwrap_or(1)
}

/// True when `group` has the structure of a finite rotation group: C_n or D_n (one axis of order
/// n ≤ `max_order`, any other axes 2-fold and perpendicular to it) or T / O / I (12 / 24 / 60
/// elements). Tolerant closures of nearly-continuous shapes can produce anything else.
fn is_point_group(group: &[UnitQuaternion<f64>], max_order: u32) -> bool {
    let lines = axes_of_group(group, 0);
    let high: Vec<&(Unit<Vector3<f64>>, u32)> = lines.iter().filter(|l| l.1 >= 3).collect();
    match high.len() {
        0 => group.len() <= 4,
        1 => {
            let (main, n) = high[0];
            *n <= max_order
                && lines
                    .iter()
                    .filter(|l| l.1 == 2)
                    .all(|l| l.0.dot(main).abs() < 0.05)
                && (group.len() == *n as usize || group.len() == 2 * *n as usize)
        }
        _ => matches!(group.len(), 12 | 24 | 60),
    }
}

fn sort_axes(axes: &mut [SymmetryAxis]) {
    axes.sort_by(|a, b| {
        let key = |x: &SymmetryAxis| {
            (
                if x.order.is_none() { 0 } else { 1 },
                std::cmp::Reverse(x.order.unwrap_or(u32::MAX)),
            )
        };
        key(a)
            .cmp(&key(b))
            .then_with(|| b.axis.z.total_cmp(&a.axis.z))
            .then_with(|| b.axis.y.total_cmp(&a.axis.y))
            .then_with(|| b.axis.x.total_cmp(&a.axis.x))
    });
}

/// Sign convention for an axis line: the component of largest magnitude is positive.
pub(super) fn canonical(d: Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
    let v = d.into_inner();
    let imax = (0..3)
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .unwrap_or(0);
    if v[imax] < 0.0 {
        Unit::new_unchecked(-v)
    } else {
        d
    }
}

/// The canonical flip axis perpendicular to a continuous axis `c`: the model's x, y or z axis
/// (in that order) where one is perpendicular to `c` within 1°, else the model axis least aligned
/// with `c`, projected onto the plane perpendicular to `c`.
fn canonical_flip_axis(c: &Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
    let model = [Vector3::x(), Vector3::y(), Vector3::z()];
    let lean = |e: &Vector3<f64>| e.dot(c).abs();
    let pick = model
        .iter()
        .find(|e| lean(e) < 1f64.to_radians().sin())
        .or_else(|| model.iter().min_by(|a, b| lean(a).total_cmp(&lean(b))))
        .copied()
        .unwrap_or_else(Vector3::x);
    let perpendicular = pick - c.into_inner() * pick.dot(c);
    canonical(Unit::new_normalize(perpendicular))
}
