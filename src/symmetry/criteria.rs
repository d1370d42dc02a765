//! When a rotation counts as a symmetry: the bounds of the symmetry test on the statistics of the
//! moved surface's distances ([`SymmetryCriteria`]), and the early exit that gives a test up as
//! soon as its failure is certain ([`FailureWatch`]).
//!
//! Entry points: [`SymmetryCriteria::passes`] (the discrete test),
//! [`SymmetryCriteria::passes_continuous`] (the looser test at generic angles about a surface of
//! revolution), [`SymmetryCriteria::scaled`] (`--tolerance`) and
//! [`SymmetryCriteria::continuous_median_limit`]; crate-internal, [`FailureWatch::new`] and
//! [`FailureWatch::fails`], checked every [`WATCH_EVERY`] probe points by `Ctx::watched_distances`
//! (`analysis.rs`). The checks the tests are defined through, [`SymmetryCriteria::checks`] and
//! [`SymmetryCriteria::continuous_checks`], are in `explain.rs`.

use super::calibration::DistanceCalibration;
use super::test::TestStats;

/// When a rotation counts as a symmetry (distances in units of the diameter).
///
/// A rotation passes when the moved surface lands on the surface *at the sampling noise level*
/// except for localised features: the median distance stays near the noise floor, few points fall
/// in the band of moderate (1–4 % of d) deviation that a systematic mismatch fills, and the points
/// that deviate strongly are a minority. See docs/symmetry-test.md for the calibration.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SymmetryCriteria {
    /// Largest median distance, as a multiple of the noise floor.
    pub max_median_over_floor: f64,
    /// Absolute floor of the median test (units of d), for very finely sampled objects.
    pub min_median: f64,
    /// Largest share of points in the moderate band (1 %–4 % of d).
    pub max_moderate_share: f64,
    /// Smallest share of points within 4 % of d.
    pub min_within_4pct: f64,
    /// Continuous axes: smallest share of points within 4 % of d at generic angles.
    pub continuous_min_within_4pct: f64,
    /// Largest share of points farther than `far` from the surface: a handle or spout swept
    /// into empty space is not a small local feature, however little of the surface it is.
    pub max_far_share: f64,
    /// The "far" distance of `max_far_share`, units of d.
    pub far: f64,
    /// Largest distance of the axis line from the centroid (units of d): features heavy enough
    /// to pull the centroid off the axis are not small local features.
    pub max_axis_offset: f64,
    /// Continuous axes: largest share of the surface whose normal leans more than
    /// `slip_angle_deg` into the direction of motion (0 for a surface of revolution).
    pub max_slip_share: f64,
    /// Continuous axes: the lean angle of the slippage test, degrees.
    pub slip_angle_deg: f64,
    /// Continuous axes: largest median distance at generic angles, as a multiple of the noise floor.
    pub continuous_max_median_over_floor: f64,
    /// Continuous axes: the generic angles' median may exceed the noise floor by at most this
    /// (units of d).
    pub continuous_max_median_excess: f64,
}

impl Default for SymmetryCriteria {
    fn default() -> Self {
        SymmetryCriteria {
            max_median_over_floor: 2.0,
            min_median: 0.002,
            max_moderate_share: 0.16,
            min_within_4pct: 0.92,
            continuous_min_within_4pct: 0.85,
            max_axis_offset: 0.015,
            max_far_share: 0.028,
            far: 0.095,
            max_slip_share: 0.30,
            slip_angle_deg: 5.0,
            continuous_max_median_over_floor: 3.0,
            continuous_max_median_excess: 0.006,
        }
    }
}

impl SymmetryCriteria {
    /// True when `s` (with noise floor `floor`) is a symmetry. `abs_floor` is the absolute
    /// tolerance floor in units of the diameter: the moderate band starts at max(1 % d, floor)
    /// and the median bound combines it in quadrature with twice the noise floor
    /// ([`Self::median_limit`]), so noisy or finely scanned objects are not held to a
    /// tolerance below what their surface carries.
    pub fn passes(&self, s: &TestStats, floor: f64, abs_floor: f64) -> bool {
        self.checks(s, floor, abs_floor)
            .iter()
            .all(super::explain::CriterionCheck::holds)
    }

    /// The looser distance test applied at generic angles once the slippage test has shown the
    /// surface to be one of revolution (small systematic deviations of a nearly round body are
    /// accepted; features are still bounded by `min_within_4pct`).
    pub fn passes_continuous(&self, s: &TestStats, floor: f64, abs_floor: f64) -> bool {
        self.continuous_checks(s, floor, abs_floor)
            .iter()
            .all(super::explain::CriterionCheck::holds)
    }
}

impl SymmetryCriteria {
    /// Every bound loosened (`factor` > 1) or tightened (< 1) together (`--tolerance`): the
    /// bounds on distances, on shares of the surface (for the shares that must stay *within* a
    /// distance, the share allowed outside it), on the axis offset and on slippage are
    /// multiplied by `factor`; the distances that define the bands are kept.
    ///
    /// ```
    /// use gpsym::symmetry::SymmetryCriteria;
    /// let c = SymmetryCriteria::default();
    /// let loose = c.scaled(2.0);
    /// assert_eq!(loose.max_moderate_share, 2.0 * c.max_moderate_share);
    /// assert!((1.0 - loose.min_within_4pct - 2.0 * (1.0 - c.min_within_4pct)).abs() < 1e-12);
    /// ```
    pub fn scaled(&self, factor: f64) -> SymmetryCriteria {
        let share = |b: f64| (b * factor).min(1.0);
        let within = |b: f64| (1.0 - (1.0 - b) * factor).clamp(0.0, 1.0);
        SymmetryCriteria {
            max_median_over_floor: self.max_median_over_floor * factor,
            min_median: self.min_median * factor,
            max_moderate_share: share(self.max_moderate_share),
            min_within_4pct: within(self.min_within_4pct),
            continuous_min_within_4pct: within(self.continuous_min_within_4pct),
            max_far_share: share(self.max_far_share),
            far: self.far,
            max_axis_offset: self.max_axis_offset * factor,
            max_slip_share: share(self.max_slip_share),
            slip_angle_deg: self.slip_angle_deg,
            continuous_max_median_over_floor: self.continuous_max_median_over_floor * factor,
            continuous_max_median_excess: self.continuous_max_median_excess * factor,
        }
    }

    /// The median bound of [`Self::passes`]: `max_median_over_floor` × the noise floor (at
    /// least `min_median`), combined in quadrature with the tolerance floor. At a true symmetry
    /// of a noisy surface a moved point meets the surface as displaced by the noise of both
    /// copies, independent of the sampling distance the floor measures (T-LESS obj 26 with
    /// vertex noise of 0.5 mm, 0.46 % d: median 0.0048 d at its 2-fold turn, floor 0.0017, 4 ×
    /// the noise 0.0062).
    pub fn median_limit(&self, floor: f64, abs_floor: f64) -> f64 {
        (self.max_median_over_floor * floor)
            .max(self.min_median)
            .hypot(abs_floor)
    }

    /// The median bound of [`Self::passes_continuous`]: `continuous_max_median_over_floor` ×
    /// the floor, but no more than `continuous_max_median_excess` above it (a coarse cloud's
    /// large floor would otherwise forgive a systematic mismatch), and never below
    /// `min_median` or half the tolerance floor.
    pub fn continuous_median_limit(&self, floor: f64, abs_floor: f64) -> f64 {
        (self.continuous_max_median_over_floor * floor)
            .min(floor + self.continuous_max_median_excess)
            .max(self.min_median)
            .max(0.5 * abs_floor)
    }
}

/// Counts over a growing distance sample (units of d) that tell, before the sample of `n` points
/// is complete, that a test of [`SymmetryCriteria`] can no longer pass: each count below only
/// grows as points are added, and it is compared with its bound plus a point of slack, so a
/// rotation given up here would fail the exact test on all `n` points too. It is also given up
/// when its share so far is beyond doubt above the bound's (the sample is random, and a pass
/// would take odds below e^−[`HOPELESS_LOG_ODDS`]): a rotation that fails by a wide margin is
/// then seen through to a few hundred points rather than to the count's bound. With a relative
/// `slack` > 0 every bound is widened by that share, and a rotation given up fails by more
/// than it (a margin below −slack): one that fails by less is a close call, which the analysis
/// decides on a larger sample.
#[derive(Debug, Clone)]
pub(super) struct FailureWatch {
    /// Points of the full sample.
    n: usize,
    seen: usize,
    median_limit: f64,
    lo: f64,
    hi: f64,
    far: f64,
    /// Bounds as point counts (exceeding one means failure).
    max_above_median: usize,
    max_moderate: f64,
    max_outside: f64,
    max_far: f64,
    above_median: usize,
    moderate: usize,
    outside: usize,
    beyond_far: usize,
    /// The test's distances are calibrated before they are counted, as in its statistics.
    calibration: DistanceCalibration,
}

impl FailureWatch {
    /// The watch for [`SymmetryCriteria::passes`] (`continuous == false`) or
    /// [`SymmetryCriteria::passes_continuous`] over `n` points.
    pub(super) fn new(
        c: &SymmetryCriteria,
        floor: f64,
        abs_floor: f64,
        n: usize,
        continuous: bool,
        slack: f64,
        calibration: DistanceCalibration,
    ) -> Self {
        let nf = n as f64;
        let widen = 1.0 + slack.max(0.0);
        let (median_limit, lo, hi, min_within, max_moderate) = if continuous {
            (
                c.continuous_median_limit(floor, abs_floor),
                f64::INFINITY,
                0.04f64.max(abs_floor),
                c.continuous_min_within_4pct,
                f64::INFINITY,
            )
        } else {
            let lo = abs_floor.max(0.01);
            (
                c.median_limit(floor, abs_floor) * widen,
                lo,
                0.04f64.max(lo),
                c.min_within_4pct,
                c.max_moderate_share * widen * nf + 1.0,
            )
        };
        FailureWatch {
            n,
            seen: 0,
            median_limit,
            lo,
            hi,
            far: c.far,
            // The median is the sorted sample's element n/2: it exceeds the limit once
            // n − n/2 points do.
            max_above_median: n - n / 2,
            max_moderate,
            max_outside: (1.0 - min_within) * widen * nf + 1.0,
            max_far: c.max_far_share * widen * nf + 1.0,
            above_median: 0,
            moderate: 0,
            outside: 0,
            beyond_far: 0,
            calibration,
        }
    }

    /// The least cap at which the distances given to [`Self::fails`] may be measured: every
    /// count stays exact or falls short (a capped point reads beyond the band but not beyond
    /// `far`, nor above a median bound larger than the cap), so the watch still gives up only
    /// on a certain failure.
    pub(super) fn query_cap(&self) -> f64 {
        self.hi.next_up()
    }

    /// Takes in the points of `d` not seen yet; true once failure is certain.
    pub(super) fn fails(&mut self, d: &[f64]) -> bool {
        for &measured in d.iter().skip(self.seen) {
            let x = self.calibration.true_distance(measured);
            self.above_median += usize::from(x > self.median_limit);
            self.moderate += usize::from(x > self.lo && x <= self.hi);
            self.outside += usize::from(x > self.hi);
            self.beyond_far += usize::from(x > self.far);
        }
        self.seen = self.seen.max(d.len());
        let counts = [
            (self.above_median as f64, self.max_above_median as f64),
            (self.moderate as f64, self.max_moderate),
            (self.outside as f64, self.max_outside),
            (self.beyond_far as f64, self.max_far),
        ];
        // Certain: a count past its bound only grows. Beyond doubt: the points seen are a random
        // subset of the n (the probe is drawn i.i.d. and taken in draw order), and their share
        // exceeds the bound's share by more than Hoeffding's bound for sampling without
        // replacement allows, P(share seen − share of all n ≥ t) ≤ exp(−2 k t²), at odds of
        // e^−HOPELESS_LOG_ODDS against a test that would pass.
        let k = self.seen as f64;
        let beyond_doubt = (HOPELESS_LOG_ODDS / (2.0 * k)).sqrt();
        counts.iter().any(|&(count, max)| {
            count > max || (self.seen < self.n && count / k - max / self.n as f64 >= beyond_doubt)
        })
    }
}

/// A [`FailureWatch`] gives a test up, before its failure is certain, when the points seen so
/// far make a pass less likely than e^−30 ≈ 10⁻¹³: over the ≈ 10⁸ looks of a perturbation-suite
/// run (5 000 analyses × 400 tests × 15 looks × 4 counts) the chance that any decision differs
/// from the full sample's is below 10⁻⁴.
const HOPELESS_LOG_ODDS: f64 = 30.0;

/// Probe points between two checks of a [`FailureWatch`].
pub(super) const WATCH_EVERY: usize = 250;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::explain::CriterionCheck;
    use crate::symmetry::test::stats_of;
    use proptest::prelude::*;

    /// A rotation with 40 % of its points beyond 4 % d (the bound, widened by the close-call
    /// slack, allows 8.8 %) is given up at the first look, 250 points in, where only 100 of the
    /// 353 points that make its failure certain have been seen: on noisy point clouds most
    /// failing rotations were measured to 1 000–2 000 points.
    #[test]
    fn a_rotation_failing_by_far_is_given_up_at_the_first_look() {
        let n = 4000;
        // Two points of every five land 5 % d off: 40 % beyond the band.
        let d: Vec<f64> = (0..n)
            .map(|i| if i % 5 < 2 { 0.05 } else { 0.002 })
            .collect();
        let c = SymmetryCriteria::default();
        let new_watch = || {
            FailureWatch::new(
                &c,
                0.002,
                0.0,
                n,
                false,
                0.1,
                DistanceCalibration::identity(),
            )
        };
        assert!(new_watch().fails(&d[..WATCH_EVERY]));
        let mut certain_only = new_watch();
        certain_only.n = WATCH_EVERY;
        assert!(!certain_only.fails(&d[..WATCH_EVERY]));
    }

    proptest! {
        /// The watch gives a rotation up only when the full sample fails by more than its
        /// slack, also when it sees the distances capped at its `query_cap`: a close call
        /// (margin within ±slack) is always seen through to the end, and with no slack a
        /// given-up rotation fails.
        #[test]
        fn a_given_up_rotation_fails_by_more_than_the_slack(
            base in 0.0005f64..0.03,
            moderate in 0usize..1200,
            beyond in 0usize..600,
            far in 0usize..300,
            floor in 0.0005f64..0.01,
            abs_floor in 0.0f64..0.02,
            slack in prop_oneof![Just(0.0), Just(0.1)],
            seed in 0u64..1000,
        ) {
            use rand::{SeedableRng, seq::SliceRandom};
            let n = 4000;
            let mut d: Vec<f64> = (0..n)
                .map(|i| {
                    let t = i as f64 / n as f64;
                    if i < far {
                        0.095 + 0.005 * t
                    } else if i < far + beyond {
                        0.041 + 0.05 * t
                    } else if i < far + beyond + moderate {
                        0.011 + 0.028 * t
                    } else {
                        base * (0.5 + t)
                    }
                })
                .collect();
            d.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(seed));
            let c = SymmetryCriteria::default();
            let mut watch =
                FailureWatch::new(&c, floor, abs_floor, n, false, slack, DistanceCalibration::identity());
            let capped: Vec<f64> = d.iter().map(|&x| x.min(watch.query_cap())).collect();
            let gave_up = (WATCH_EVERY..n)
                .step_by(WATCH_EVERY)
                .any(|k| watch.fails(&capped[..k]));
            let margin =
                CriterionCheck::smallest_margin(&c.checks(&stats_of(&mut d), floor, abs_floor));
            if gave_up {
                prop_assert!(margin < -slack, "given up at margin {margin}, slack {slack}");
            }
        }
    }
}
