//! A k-d tree over rotations: unit quaternions in R⁴ with q ≡ −q.
//!
//! Samples are stored in their canonical hemisphere (w ≥ 0); a query looks up both q and −q and
//! keeps the nearer, which is exactly the geodesic nearest neighbour because the geodesic angle
//! is a monotone function of min(‖q − s‖, ‖q + s‖).

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::UnitQuaternion;

use super::rotation::{canonical_coords, chord_to_angle_rad};

/// Nearest-rotation index over a fixed set of samples.
pub(crate) struct QuatTree {
    tree: Option<ImmutableKdTree<f64, 4>>,
    /// Canonical coordinates, kept for the brute-force fallback.
    points: Vec<[f64; 4]>,
}

/// Below this many samples a linear scan is used.
const BRUTE_FORCE_MAX: usize = 32;

impl QuatTree {
    pub(crate) fn new(samples: &[UnitQuaternion<f64>]) -> Self {
        let points: Vec<[f64; 4]> = samples.iter().map(canonical_coords).collect();
        let tree = if points.len() > BRUTE_FORCE_MAX {
            ImmutableKdTree::<f64, 4>::new_from_slice(&points).ok()
        } else {
            None
        };
        QuatTree { tree, points }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Squared chord to the nearest stored point and its index, for one sign of the query.
    fn nearest_signed(&self, p: &[f64; 4]) -> (f64, usize) {
        if let Some(tree) = &self.tree {
            let r = tree
                .query(p)
                .nearest_one::<SquaredEuclidean<f64>>()
                .execute();
            return (r.distance, r.item as usize);
        }
        let mut best = (f64::INFINITY, 0usize);
        for (i, s) in self.points.iter().enumerate() {
            let d: f64 = (0..4).map(|k| (s[k] - p[k]).powi(2)).sum();
            if d < best.0 {
                best = (d, i);
            }
        }
        best
    }

    /// Geodesic angle (radians) to the nearest sample, and that sample's index.
    /// Returns (∞, 0) for an empty set.
    pub(crate) fn nearest(&self, q: &UnitQuaternion<f64>) -> (f64, usize) {
        let c = &q.quaternion().coords;
        let plus = [c[0], c[1], c[2], c[3]];
        let minus = [-c[0], -c[1], -c[2], -c[3]];
        let a = self.nearest_signed(&plus);
        let b = self.nearest_signed(&minus);
        let (d2, i) = if b.0 < a.0 || (b.0 == a.0 && b.1 < a.1) {
            b
        } else {
            a
        };
        if !d2.is_finite() {
            return (f64::INFINITY, 0);
        }
        (chord_to_angle_rad(d2.max(0.0).sqrt()), i)
    }
}
