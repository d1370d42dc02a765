//! The evidence of `--explain` ([`AnalysisOptions::explain`](super::AnalysisOptions::explain)):
//! the checks and margins of each accepted axis, and the rejected candidates closest to passing.
//! The types it fills, [`RotationEvidence`] and [`CriterionCheck`], are in `explain.rs`.
//!
//! Entry points: [`Ctx::axis_evidence`] and [`Ctx::near_symmetries`] (with [`RejectedSeed`], the
//! seeds [`Ctx::search`] gave up on).

use super::analysis::{CHEAP_PROBES, Ctx, REFINE_CAP, SymmetryAnalysis, SymmetryAxis};
use super::explain::{CriterionCheck, RotationEvidence};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::f64::consts::TAU;

/// A screened seed direction and its screened order whose refinement found no symmetry.
pub(super) type RejectedSeed = (Unit<Vector3<f64>>, u32);

/// The most [`SymmetryAnalysis::near_symmetries`] reported.
const MAX_NEAR_SYMMETRIES: usize = 8;

impl Ctx<'_> {
    /// The evidence of the rotation by `angle` about the line through `point` along `axis`
    /// under the discrete test: the cheap first test of [`Self::pass_stats`] and the checks of
    /// [`SymmetryCriteria::passes`](super::SymmetryCriteria::passes).
    fn discrete_evidence(
        &self,
        an: &SymmetryAnalysis,
        axis: &Unit<Vector3<f64>>,
        point: &Point3<f64>,
        angle: f64,
        order: u32,
    ) -> RotationEvidence {
        let offset = (point - an.centroid) / an.diameter;
        let r = UnitQuaternion::from_axis_angle(axis, angle);
        let s = self.decision_stats(&r, &offset);
        let screen = self.test.truncated_mean(
            &r,
            &offset,
            CHEAP_PROBES,
            REFINE_CAP,
            2.0 * self.refined_max,
        );
        let mut checks = vec![CriterionCheck::at_most(
            "screen_mean",
            screen,
            1.5 * self.refined_max,
        )];
        checks.extend(
            self.opts
                .criteria
                .checks(&s, self.test.noise_floor, self.abs_floor),
        );
        RotationEvidence::new(
            arr3(axis),
            [point.x, point.y, point.z],
            angle.to_degrees(),
            Some(order),
            "discrete",
            &s,
            checks,
        )
    }

    /// Why `axis` was accepted: its generator under the discrete test, or, for a truly
    /// continuous axis, the first generic angle under the continuous test and its slippage.
    pub(super) fn axis_evidence(
        &self,
        an: &SymmetryAnalysis,
        axis: &SymmetryAxis,
    ) -> RotationEvidence {
        match axis.order {
            None => self.continuous_evidence(an, &axis.axis, &axis.point),
            Some(n) => self.discrete_evidence(an, &axis.axis, &axis.point, TAU / n as f64, n),
        }
    }

    /// The evidence of the line through `point` along `axis` under the continuous test: the
    /// first generic angle's checks ([`SymmetryCriteria::continuous_checks`](super::SymmetryCriteria::continuous_checks))
    /// and the slippage share, where the probe has normals.
    fn continuous_evidence(
        &self,
        an: &SymmetryAnalysis,
        axis: &Unit<Vector3<f64>>,
        point: &Point3<f64>,
    ) -> RotationEvidence {
        let crit = &self.opts.criteria;
        let offset = (point - an.centroid) / an.diameter;
        let angle = self.generic_angles()[0];
        let s = self.stats(&UnitQuaternion::from_axis_angle(axis, angle), &offset);
        let mut checks: Vec<CriterionCheck> = crit
            .continuous_checks(&s, self.test.noise_floor, self.abs_floor)
            .to_vec();
        if let Some(slip) = self
            .test
            .slip_share(axis, &offset, crit.slip_angle_deg.to_radians())
        {
            checks.push(CriterionCheck::at_most(
                "slip_share",
                slip,
                crit.max_slip_share,
            ));
        }
        RotationEvidence::new(
            arr3(axis),
            [point.x, point.y, point.z],
            angle.to_degrees(),
            None,
            "continuous",
            &s,
            checks,
        )
    }

    /// The rejected candidates closest to passing: each rejected seed at its screened order,
    /// each finite axis at twice its order (within `max_order`) and under the continuous test
    /// (why it is not a surface of revolution: a round object whose features or sampling make it
    /// discrete); rotations the group already holds are left out, a rotation that passes every
    /// check but did not close into the group is marked `group_closure`, and a continuous test
    /// that passes on an axis given a finite order (one above ρ beat its half step) is marked
    /// `finite_order`.
    pub(super) fn near_symmetries(
        &self,
        an: &SymmetryAnalysis,
        rejected: &[RejectedSeed],
    ) -> Vec<RotationEvidence> {
        let mut tried: Vec<(Unit<Vector3<f64>>, Point3<f64>, u32)> = rejected
            .iter()
            .map(|&(dir, n)| (dir, an.centroid, n.max(2)))
            .collect();
        for a in &an.axes {
            if let Some(n) = a.order.filter(|&n| 2 * n <= self.opts.max_order) {
                tried.push((a.axis, a.point, 2 * n));
            }
        }
        let in_group = |axis: &Unit<Vector3<f64>>, n: u32| {
            let r = UnitQuaternion::from_axis_angle(axis, TAU / n as f64);
            an.group.iter().any(|g| g.angle_to(&r) < 2e-2)
                || an
                    .set
                    .continuous_axis
                    .is_some_and(|c| c.dot(axis).abs() > 0.9995)
        };
        let mut out: Vec<RotationEvidence> = tried
            .par_iter()
            .filter(|(axis, _, n)| !in_group(axis, *n))
            .map(|(axis, point, n)| {
                let mut e = self.discrete_evidence(an, axis, point, TAU / *n as f64, *n);
                if e.accepted {
                    e.accepted = false;
                    e.rejected_by.push("group_closure");
                }
                e
            })
            .collect();
        out.par_extend(an.axes.par_iter().filter(|a| a.order.is_some()).map(|a| {
            let mut e = self.continuous_evidence(an, &a.axis, &a.point);
            if e.accepted {
                e.accepted = false;
                e.rejected_by.push("finite_order");
            }
            e
        }));
        out.sort_by(|a, b| {
            b.margin.total_cmp(&a.margin).then(
                a.axis
                    .partial_cmp(&b.axis)
                    .unwrap_or(std::cmp::Ordering::Equal),
            )
        });
        out.truncate(MAX_NEAR_SYMMETRIES);
        out
    }
}

fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}
