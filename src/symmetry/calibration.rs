//! The shortfall of nearest-point distances on a noisy surface, measured on the input itself, and
//! the calibration that undoes it.
//!
//! A moved probe point at true distance D from a noisy surface meets many target samples at
//! about that distance, and the nearest of them is the one whose noise carries it furthest
//! towards the point: the nearest-point distance falls short of D by a few σ, and by more the
//! denser the samples (T-LESS obj 21 as a 200 000-point cloud with σ = 0.3 mm: 0.005 d at
//! D = 4 % d, 0.009 d at 9.5 % d). The band edges of [`SymmetryCriteria`](super::SymmetryCriteria)
//! are true distances, so on a noisy input a mismatch looked smaller than it is, and a
//! near-symmetry's features passed the 4 % d bound that fails them on the clean mesh.
//!
//! [`DistanceCalibration::measure`] pushes every probe point a known distance Δ off the surface
//! along its PCA normal (to either side, keeping the side that stays off the surface), at the
//! band edges Δ = 4 % d and 9.5 % d, and takes the median shortfall of the measured distance.
//! [`DistanceCalibration::true_distance`] adds the interpolated shortfall back, to the
//! distances the criteria count ([`SymmetryTest::stats_of_distances`]; the mean, a residual
//! compared with the unmoved probe's, stays as measured). The shortfall is held to
//! [`MAX_SHORTFALL_OVER_NOISE`] × the estimated surface noise, so that the geometry of a clean
//! surface (a push that comes near another part) moves next to nothing.
//!
//! Entry points: [`SymmetryTest::calibration`] (the map of one input) and
//! [`DistanceCalibration::true_distance`]; crate-internal, [`DistanceCalibration::measure`].

use super::test::SymmetryTest;

/// The distances (units of d) at which the shortfall is measured: the band edges of the default
/// criteria (4 % d, and the far distance 9.5 % d).
pub(crate) const CALIBRATION_OFFSETS: [f64; 2] = [0.04, 0.095];

/// Below this distance (units of d: the moderate band's inner edge) nothing is added: there the
/// distances are at the sampling and noise level, which the tolerance floor already measures.
const CALIBRATION_START: f64 = 0.01;

/// The shortfall is at most this many times the surface noise (the nearest of many Gaussian
/// samples lies a few σ towards the point, not more).
pub(crate) const MAX_SHORTFALL_OVER_NOISE: f64 = 4.0;

/// Nearest-point distance → estimated true distance (units of d), a piecewise-linear map:
/// the identity up to [`CALIBRATION_START`], then through (measured, measured + shortfall) at
/// each of [`CALIBRATION_OFFSETS`], and a constant shift beyond the last.
/// Built only by [`DistanceCalibration::measure`], which keeps the nodes increasing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceCalibration {
    /// (measured distance, shortfall) at each of [`CALIBRATION_OFFSETS`]; all zero shortfalls
    /// (the identity) when nothing fell short.
    nodes: [(f64, f64); 2],
}

impl DistanceCalibration {
    /// The identity map (a clean surface).
    pub(crate) fn identity() -> Self {
        DistanceCalibration {
            nodes: CALIBRATION_OFFSETS.map(|delta| (delta, 0.0)),
        }
    }

    /// Measures the shortfall of `test`'s nearest-point distances at its probe points pushed off
    /// the surface ([`SymmetryTest::pushed_distances`]), capped by its surface noise.
    pub(crate) fn measure(test: &SymmetryTest) -> Self {
        let cap = (MAX_SHORTFALL_OVER_NOISE * test.surface_noise).max(0.0);
        let mut nodes = [(0.0, 0.0); 2];
        let mut below = CALIBRATION_START;
        for (node, delta) in nodes.iter_mut().zip(CALIBRATION_OFFSETS) {
            let mut reached = test.pushed_distances(delta);
            let shortfall = if reached.is_empty() {
                0.0
            } else {
                let mid = reached.len() / 2;
                let (_, median, _) = reached.select_nth_unstable_by(mid, f64::total_cmp);
                (delta - *median).clamp(0.0, cap)
            };
            // Keep the map increasing: a node's measured distance lies above the one before.
            let shortfall = shortfall.min(delta - below).max(0.0);
            *node = (delta - shortfall, shortfall);
            below = delta - shortfall;
        }
        DistanceCalibration { nodes }
    }

    /// The estimated true distance of a measured nearest-point distance `d` (units of d).
    #[inline]
    pub fn true_distance(&self, d: f64) -> f64 {
        let [(m0, s0), (m1, s1)] = self.nodes;
        if d <= CALIBRATION_START {
            d
        } else if d <= m0 {
            d + s0 * (d - CALIBRATION_START) / (m0 - CALIBRATION_START)
        } else if d <= m1 {
            d + s0 + (s1 - s0) * (d - m0) / (m1 - m0)
        } else {
            d + s1
        }
    }

    /// The shortfalls at [`CALIBRATION_OFFSETS`] (units of d).
    pub fn shortfalls(&self) -> [f64; 2] {
        self.nodes.map(|(_, s)| s)
    }

    /// True when the map changes nothing.
    pub fn is_identity(&self) -> bool {
        self.nodes.iter().all(|&(_, s)| s == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The calibrated distance is increasing in the measured one and never below it, so
        /// the order of the distances and every share "within t" keeps its meaning.
        #[test]
        fn calibration_is_increasing_and_never_shortens(
            s0 in 0.0f64..0.02, s1 in 0.0f64..0.04, a in 0.0f64..0.2, b in 0.0f64..0.2,
        ) {
            let s0 = s0.min(CALIBRATION_OFFSETS[0] - CALIBRATION_START);
            let m0 = CALIBRATION_OFFSETS[0] - s0;
            let s1 = s1.min(CALIBRATION_OFFSETS[1] - m0);
            let c = DistanceCalibration { nodes: [(m0, s0), (CALIBRATION_OFFSETS[1] - s1, s1)] };
            let (lo, hi) = (a.min(b), a.max(b));
            prop_assert!(c.true_distance(lo) <= c.true_distance(hi) + 1e-12);
            prop_assert!(c.true_distance(lo) >= lo);
            // Each node maps to its offset.
            for (delta, (m, _)) in CALIBRATION_OFFSETS.iter().zip(c.nodes) {
                prop_assert!((c.true_distance(m) - delta).abs() < 1e-12);
            }
        }
    }

    /// A 20° turn of a box (no symmetry) puts shares of the surface beyond 4 % d and 9.5 % d
    /// that noise of σ = 0.3 % d shrinks as measured; calibrated, they come back to within
    /// half of what the noise hid.
    #[test]
    fn noise_hides_a_mismatch_until_the_distances_are_calibrated() {
        use crate::mesh::{perturb, shapes};
        use crate::symmetry::SymmetryTest;
        use nalgebra::{UnitQuaternion, Vector3};
        let mesh = shapes::cuboid(30.0, 20.0, 10.0, 8);
        let d = mesh.diameter();
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 20f64.to_radians());
        let shares = |sigma: f64| {
            let cloud = perturb::point_cloud(&mesh, 200_000, sigma * d, 5).expect("cloud");
            let (c, _) = cloud.centroid();
            let test = SymmetryTest::new(&cloud, c, cloud.diameter(), 100_000, 4_000, 7);
            let measured = crate::symmetry::test::stats_of(&mut test.distances(
                &turn,
                &Vector3::zeros(),
                usize::MAX,
            ));
            let calibrated = test.stats(&turn, &Vector3::zeros());
            let beyond =
                |s: &crate::symmetry::TestStats| [1.0 - s.within(0.04), 1.0 - s.within(0.095)];
            (
                test.calibration().shortfalls(),
                beyond(&measured),
                beyond(&calibrated),
            )
        };
        let sigma = 0.003;
        let (clean_shortfall, clean, clean_calibrated) = shares(0.0);
        let (noisy_shortfall, noisy, noisy_calibrated) = shares(sigma);
        // A clean box falls short nowhere: its distances are left as they are.
        assert_eq!(clean_shortfall, [0.0, 0.0]);
        assert_eq!(clean, clean_calibrated);
        // The nearest of many noisy samples: between σ/2 and the cap, more at the far edge.
        for s in noisy_shortfall {
            assert!(
                (0.5 * sigma..=MAX_SHORTFALL_OVER_NOISE * sigma).contains(&s),
                "{s}"
            );
        }
        assert!(noisy_shortfall[1] >= noisy_shortfall[0]);
        // Measured: 0.203 and 0.026 against the clean 0.236 and 0.037; calibrated 0.223 and
        // 0.035 (the target thinned to 100 000 points, as `split_cloud` does).
        for k in 0..2 {
            let hidden = clean[k] - noisy[k];
            assert!(hidden > 0.01, "band {k}: {clean:?} {noisy:?}");
            assert!(
                (clean[k] - noisy_calibrated[k]).abs() < 0.5 * hidden,
                "band {k}: clean {clean:?}, measured {noisy:?}, calibrated {noisy_calibrated:?}"
            );
        }
    }

    #[test]
    fn identity_changes_nothing() {
        let c = DistanceCalibration::identity();
        assert!(c.is_identity());
        for d in [0.0, 0.005, 0.02, 0.04, 0.07, 0.095, 0.1] {
            assert_eq!(c.true_distance(d), d);
        }
    }
}
