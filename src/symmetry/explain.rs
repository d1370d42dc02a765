//! Why a rotation was accepted or rejected: the bounds of [`SymmetryCriteria`] as checks with
//! margins, so that every decision of the analysis can be read off and its distance from the
//! threshold seen (`gpsym analyze --explain`, the report's `near_symmetries`).
//!
//! Entry points: [`SymmetryCriteria::checks`] and [`SymmetryCriteria::continuous_checks`] (one
//! [`CriterionCheck`] per bound: the very bounds that [`SymmetryCriteria::passes`] and
//! [`SymmetryCriteria::passes_continuous`] apply, which are defined through them), and
//! [`RotationEvidence`], a tested rotation with its checks, as
//! [`SymmetryAnalysis::evidence`](super::SymmetryAnalysis::evidence) (the accepted axes) and
//! [`SymmetryAnalysis::near_symmetries`](super::SymmetryAnalysis::near_symmetries) (the
//! rejected candidates closest to passing).
//!
//! Every check is an upper bound `value ≤ bound` on a statistic of the moved surface's
//! distances (units of the diameter d, or shares of the probe points); its `margin` is
//! `1 − value / bound`: 1 for a perfect landing, 0 at the threshold, negative when it fails.

use super::criteria::SymmetryCriteria;
use super::test::TestStats;

/// One bound of the symmetry test applied to one rotation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CriterionCheck {
    /// The statistic: `median` (median distance, d), `moderate_share` (share of points in the
    /// 1 %–4 % band), `beyond_4pct_share`, `far_share` (beyond
    /// [`SymmetryCriteria::far`]), `slip_share` (continuous axes: surface leaning into the
    /// motion), `screen_mean` (the cheap first test: truncated mean of 400 points, d).
    pub criterion: &'static str,
    /// Its value for this rotation.
    pub value: f64,
    /// The largest value that passes.
    pub bound: f64,
    /// `1 − value / bound`: ≥ 0 passes.
    pub margin: f64,
}

impl CriterionCheck {
    /// The check `value ≤ bound`.
    pub fn at_most(criterion: &'static str, value: f64, bound: f64) -> Self {
        CriterionCheck {
            criterion,
            value,
            bound,
            margin: if bound > 0.0 {
                1.0 - value / bound
            } else if value <= bound {
                0.0
            } else {
                -1.0
            },
        }
    }

    /// True when the value is within its bound.
    pub fn holds(&self) -> bool {
        self.value <= self.bound
    }

    /// The smallest margin of `checks`: how far their decision is from flipping (infinite for
    /// no checks).
    pub fn smallest_margin(checks: &[CriterionCheck]) -> f64 {
        checks
            .iter()
            .map(|c| c.margin)
            .fold(f64::INFINITY, f64::min)
    }
}

impl SymmetryCriteria {
    /// The checks of [`Self::passes`] on `s` (noise floor `floor`, tolerance floor
    /// `abs_floor`, both units of d): the rotation passes exactly when every one holds.
    ///
    /// ```
    /// use gpsym::symmetry::{SymmetryCriteria, TestStats};
    /// use gpsym::symmetry::test::stats_of;
    /// // 4 000 distances, all at the sampling level (0.2 % of d): a clean symmetry.
    /// let s: TestStats = stats_of(&mut vec![0.002; 4000]);
    /// let c = SymmetryCriteria::default();
    /// let checks = c.checks(&s, 0.002, 0.0);
    /// assert!(checks.iter().all(|k| k.holds()));
    /// assert!(c.passes(&s, 0.002, 0.0));
    /// // The median bound is 2 × the floor: a margin of one half.
    /// assert!((checks[0].margin - 0.5).abs() < 1e-12);
    /// ```
    pub fn checks(&self, s: &TestStats, floor: f64, abs_floor: f64) -> [CriterionCheck; 4] {
        // The floor widens the inner band only: the share of strong outliers beyond 4 % of d
        // stays bounded for every object size.
        let lo = abs_floor.max(0.01);
        let hi = 0.04f64.max(lo);
        let inner = s.within(lo);
        let outer = s.within(hi);
        [
            CriterionCheck::at_most("median", s.median, self.median_limit(floor, abs_floor)),
            CriterionCheck::at_most("moderate_share", outer - inner, self.max_moderate_share),
            CriterionCheck::at_most("beyond_4pct_share", 1.0 - outer, 1.0 - self.min_within_4pct),
            CriterionCheck::at_most("far_share", 1.0 - s.within(self.far), self.max_far_share),
        ]
    }

    /// The checks of [`Self::passes_continuous`] (the distance test at generic angles of a
    /// surface of revolution; the slippage test is a separate check).
    pub fn continuous_checks(
        &self,
        s: &TestStats,
        floor: f64,
        abs_floor: f64,
    ) -> [CriterionCheck; 3] {
        let hi = 0.04f64.max(abs_floor);
        [
            CriterionCheck::at_most(
                "median",
                s.median,
                self.continuous_median_limit(floor, abs_floor),
            ),
            CriterionCheck::at_most(
                "beyond_4pct_share",
                1.0 - s.within(hi),
                1.0 - self.continuous_min_within_4pct,
            ),
            CriterionCheck::at_most("far_share", 1.0 - s.within(self.far), self.max_far_share),
        ]
    }
}

/// A rotation the analysis tested, with its statistics and checks.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RotationEvidence {
    /// Axis direction (unit, model frame).
    pub axis: [f64; 3],
    /// A point on the axis line (model frame and unit).
    pub point: [f64; 3],
    /// The rotation angle, degrees.
    pub angle_deg: f64,
    /// The order whose generator this is (2π/n); `None` for a generic angle of a continuous
    /// axis.
    pub order: Option<u32>,
    /// `"discrete"` ([`SymmetryCriteria::checks`]) or `"continuous"`
    /// ([`SymmetryCriteria::continuous_checks`] and the slippage share).
    pub test: &'static str,
    /// True when every check holds.
    pub accepted: bool,
    /// The criteria that failed, in the order of `checks`.
    pub rejected_by: Vec<&'static str>,
    /// The smallest margin over the checks: how far the decision is from flipping.
    pub margin: f64,
    /// Mean distance of the moved surface, units of d.
    pub mean: f64,
    /// The points the statistics were taken over: the probe (4 000 by default), or for a close
    /// call of the discrete test the probe pooled with moved target points (about four times
    /// as many).
    pub n_points: usize,
    /// Every check.
    pub checks: Vec<CriterionCheck>,
}

impl RotationEvidence {
    /// The evidence of one rotation from the statistics `s` its checks were made on.
    pub fn new(
        axis: [f64; 3],
        point: [f64; 3],
        angle_deg: f64,
        order: Option<u32>,
        test: &'static str,
        s: &TestStats,
        checks: Vec<CriterionCheck>,
    ) -> Self {
        let rejected_by: Vec<&'static str> = checks
            .iter()
            .filter(|c| !c.holds())
            .map(|c| c.criterion)
            .collect();
        let margin = CriterionCheck::smallest_margin(&checks);
        RotationEvidence {
            axis,
            point,
            angle_deg,
            order,
            test,
            accepted: rejected_by.is_empty(),
            rejected_by,
            margin: if margin.is_finite() { margin } else { 0.0 },
            mean: s.mean,
            n_points: s.sorted.len(),
            checks,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::test::stats_of;
    use proptest::prelude::*;

    proptest! {
        /// `passes` is defined by the checks: the explanation can never disagree with the
        /// decision.
        #[test]
        fn passes_is_exactly_all_checks_holding(
            base in 0.0005f64..0.01,
            outliers in 0usize..800,
            far in 0.0f64..0.2,
            floor in 0.0005f64..0.005,
            abs_floor in 0.0f64..0.02,
        ) {
            let mut d: Vec<f64> = (0..4000)
                .map(|i| if i < outliers { far * (1.0 + i as f64 / 800.0) } else { base })
                .collect();
            let s = stats_of(&mut d);
            let c = SymmetryCriteria::default();
            let all = c.checks(&s, floor, abs_floor).iter().all(CriterionCheck::holds);
            prop_assert_eq!(c.passes(&s, floor, abs_floor), all);
            let all_c = c.continuous_checks(&s, floor, abs_floor).iter().all(CriterionCheck::holds);
            prop_assert_eq!(c.passes_continuous(&s, floor, abs_floor), all_c);
        }
    }

    #[test]
    fn margin_is_zero_at_the_bound_and_negative_beyond() {
        assert_eq!(CriterionCheck::at_most("x", 0.5, 0.5).margin, 0.0);
        assert!(CriterionCheck::at_most("x", 0.6, 0.5).margin < 0.0);
        assert!(!CriterionCheck::at_most("x", 0.6, 0.5).holds());
        assert_eq!(CriterionCheck::at_most("x", 0.0, 0.0).margin, 0.0);
    }
}
