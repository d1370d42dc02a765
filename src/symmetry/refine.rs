//! Local refinement of a symmetry axis: direction and position of the axis line.

use super::test::SymmetryTest;
use nalgebra::{Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// An axis line: unit direction and a point offset from the centre (units of the diameter),
/// kept perpendicular to the direction.
#[derive(Debug, Clone, Copy)]
pub struct AxisLine {
    /// Unit direction of the line.
    pub dir: Unit<Vector3<f64>>,
    /// Offset of the line from the centre, units of the diameter, perpendicular to `dir`.
    pub offset: Vector3<f64>,
}

/// Two unit vectors perpendicular to `e` and to each other (deterministic).
pub fn perpendicular_basis(e: &Unit<Vector3<f64>>) -> (Unit<Vector3<f64>>, Unit<Vector3<f64>>) {
    let helper = if e.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = Unit::new_normalize(helper - e.into_inner() * e.dot(&helper));
    let v = Unit::new_normalize(e.cross(&u));
    (u, v)
}

/// Score of an axis line: mean over `angles_rad` of the truncated mean distance.
pub fn line_score(
    test: &SymmetryTest,
    line: &AxisLine,
    angles_rad: &[f64],
    n_probe: usize,
    cap: f64,
) -> f64 {
    line_score_below(test, line, angles_rad, n_probe, cap, f64::INFINITY).unwrap_or(f64::INFINITY)
}

/// [`line_score`] when it is below `bound`; `None` as soon as one angle's truncated mean alone
/// puts the score at or above it (the means are ≥ 0, so the score is at least that angle's
/// share). Nelder–Mead needs most trial points' scores only to see that they lose, and this
/// stops those early.
fn line_score_below(
    test: &SymmetryTest,
    line: &AxisLine,
    angles_rad: &[f64],
    n_probe: usize,
    cap: f64,
    bound: f64,
) -> Option<f64> {
    let k = angles_rad.len().max(1) as f64;
    let per_angle_abort = bound * k;
    // The angles are independent tests (both cores take part); summed in order afterwards so
    // the score does not depend on the thread count.
    let per_angle: Option<Vec<f64>> = angles_rad
        .par_iter()
        .map(|&a| {
            test.truncated_mean_below(
                &UnitQuaternion::from_axis_angle(&line.dir, a),
                &line.offset,
                n_probe,
                cap,
                per_angle_abort,
            )
            .ok()
        })
        .collect();
    Some(per_angle?.iter().sum::<f64>() / k)
}

/// Nelder–Mead over (tilt u, tilt v[, offset u, offset v]) around `start`; returns the best line.
/// Offsets are only searched when `move_offset` (single-axis objects: the line need not pass
/// through the centroid exactly, e.g. T-LESS obj 25/26).
pub fn refine_line(
    test: &SymmetryTest,
    start: AxisLine,
    angles_rad: &[f64],
    move_offset: bool,
    n_probe: usize,
    cap: f64,
    initial_step_rad: f64,
) -> (AxisLine, f64) {
    let (u, v) = perpendicular_basis(&start.dir);
    let dim = if move_offset { 4 } else { 2 };
    let make = |x: &[f64]| -> AxisLine {
        let dir = Unit::new_normalize(
            start.dir.into_inner() + u.into_inner() * x[0] + v.into_inner() * x[1],
        );
        let mut offset = start.offset;
        if move_offset {
            offset += u.into_inner() * x[2] + v.into_inner() * x[3];
        }
        // keep the offset perpendicular to the axis (the along-axis part is meaningless)
        offset -= dir.into_inner() * dir.dot(&offset);
        AxisLine { dir, offset }
    };
    let f = |x: &[f64]| line_score(test, &make(x), angles_rad, n_probe, cap);
    // The score at `x` if it is below `bound` (else `None`: the step loses to `bound`).
    let f_below =
        |x: &[f64], bound: f64| line_score_below(test, &make(x), angles_rad, n_probe, cap, bound);
    let step = [initial_step_rad, initial_step_rad, 0.01, 0.01];
    let mut simplex: Vec<Vec<f64>> = vec![vec![0.0; dim]];
    for i in 0..dim {
        let mut p = vec![0.0; dim];
        p[i] = step[i];
        simplex.push(p);
    }
    let mut values: Vec<f64> = simplex.iter().map(|p| f(p)).collect();
    for _ in 0..20 * dim {
        let mut order: Vec<usize> = (0..simplex.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        simplex = order.iter().map(|&i| simplex[i].clone()).collect();
        values = order.iter().map(|&i| values[i]).collect();
        let spread = values[dim] - values[0];
        if spread.abs() < 1e-7 {
            break;
        }
        let centroid: Vec<f64> = (0..dim)
            .map(|k| simplex[..dim].iter().map(|p| p[k]).sum::<f64>() / dim as f64)
            .collect();
        let worst = simplex[dim].clone();
        let along = |t: f64| -> Vec<f64> {
            (0..dim)
                .map(|k| centroid[k] + t * (worst[k] - centroid[k]))
                .collect()
        };
        // Each trial score is needed only when it beats the value it is compared with: the
        // reflection's when below the second worst, the expansion's when below the reflection,
        // the contraction's when below the worst.
        let xr = along(-1.0);
        let reflected = f_below(&xr, values[dim - 1]);
        if let Some(fr) = reflected
            && fr < values[0]
        {
            let xe = along(-2.0);
            match f_below(&xe, fr) {
                Some(fe) if fe < fr => {
                    simplex[dim] = xe;
                    values[dim] = fe;
                }
                _ => {
                    simplex[dim] = xr;
                    values[dim] = fr;
                }
            }
        } else if let Some(fr) = reflected
            && fr < values[dim - 1]
        {
            simplex[dim] = xr;
            values[dim] = fr;
        } else {
            let xc = along(0.5);
            if let Some(fc) = f_below(&xc, values[dim])
                && fc < values[dim]
            {
                simplex[dim] = xc;
                values[dim] = fc;
            } else {
                let best = simplex[0].clone();
                for i in 1..=dim {
                    simplex[i] = (0..dim)
                        .map(|k| best[k] + 0.5 * (simplex[i][k] - best[k]))
                        .collect();
                    values[i] = f(&simplex[i]);
                }
            }
        }
    }
    let (best_i, best_v) =
        values.iter().enumerate().fold(
            (0, f64::INFINITY),
            |acc, (i, &v)| if v < acc.1 { (i, v) } else { acc },
        );
    (make(&simplex[best_i]), best_v)
}
