//! A distance over SO(3), greedy descent, its minima and their classification (paper §3.5,
//! "Validation of A(M)GPD"; reference doc §1.5).
//!
//! The ground truth is the identity; a pose distance `d(I, R)` is evaluated on a dense sample set
//! of SO(3), every sample descends greedily through its k nearest neighbours (geodesic metric,
//! q ≡ −q) to a local minimum of the sample graph, those terminal samples are clustered and
//! refined on the continuous function, and each minimum is checked against the object's
//! [`SymmetrySet`](crate::symmetry::SymmetrySet): a valid loss has every minimum on the set and
//! misses no element of it.
//!
//! Entry points:
//! - [`Landscape::evaluate`] (samples + a batched distance closure → values),
//!   [`Landscape::from_values`];
//! - [`Descent::run`]: the paper's greedy descent (rayon, deterministic), terminal samples and
//!   basins;
//! - [`find_minima`] with [`MinimaOptions`]: let stalled terminals escape, cluster, refine
//!   locally ([`refine_minima`]); [`confirm_minima`]: a randomised local search that
//!   confirms suspicious minima before they are reported as incorrect; [`polish_minima`]
//!   ([`PolishOptions`]): sphere descent, a continuous local optimiser for the non-smooth
//!   kinks of A(M)GPD, run on every minimum still off the symmetry set;
//! - [`validate`] / [`validate_landscape`] with [`ValidateOptions`]: the whole pipeline,
//!   returning a [`ValidateReport`] (serde) of [`MinimumRecord`]s and [`MissedSymmetry`]s;
//! - [`sweep`]: the distance along a one-parameter rotation about an axis (paper Fig. 1).
//!
//! Distances are passed as closures `Fn(&[UnitQuaternion<f64>]) -> Vec<f64>` (one value per
//! rotation, ground truth = identity), so any pose distance (AGPD, MGPD, ADD-S, …) can be
//! validated and the closure is free to parallelise internally.

mod descent;
mod minima;
mod polish;
mod report;
#[cfg(test)]
mod tests;

pub use descent::Descent;
pub use minima::{MinimaOptions, Minimum, confirm_minima, find_minima, refine_minima};
pub use polish::{PolishOptions, polish_minima};
pub use report::{
    MinimumKind, MinimumRecord, MissedSymmetry, ReportMeta, ValidateOptions, ValidateReport,
    validate, validate_landscape,
};

use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::so3::rotation_vector;
use crate::{Error, Result};

/// A distance sampled over SO(3): `values[i] = d(I, samples[i])`.
#[derive(Debug, Clone, PartialEq)]
pub struct Landscape {
    /// The sample rotations.
    pub samples: Vec<UnitQuaternion<f64>>,
    /// The distance at each sample (same length as `samples`).
    pub values: Vec<f64>,
}

impl Landscape {
    /// Evaluates `distance` on all `samples` (one batched call).
    ///
    /// The closure receives all samples at once and must return one value per sample. If it
    /// returns fewer, the missing values are NaN; extra values are dropped. NaN values are
    /// treated as +∞ by the descent (never a minimum while a finite neighbour exists).
    pub fn evaluate(
        samples: Vec<UnitQuaternion<f64>>,
        distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    ) -> Landscape {
        let mut values = distance(&samples);
        values.resize(samples.len(), f64::NAN);
        Landscape { samples, values }
    }

    /// A landscape from precomputed values; fails when the lengths differ.
    pub fn from_values(samples: Vec<UnitQuaternion<f64>>, values: Vec<f64>) -> Result<Landscape> {
        if samples.len() != values.len() {
            return Err(Error::InvalidOption(format!(
                "landscape: {} samples but {} values",
                samples.len(),
                values.len()
            )));
        }
        Ok(Landscape { samples, values })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The smallest and largest finite value (`(∞, −∞)` when there is none).
    pub fn value_range(&self) -> (f64, f64) {
        self.values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// The rotation vector θ·e (θ ∈ [0, π], radians) of every sample, for plotting.
    pub fn rotation_vectors(&self) -> Vec<Vector3<f64>> {
        use rayon::prelude::*;
        self.samples.par_iter().map(rotation_vector).collect()
    }
}

/// The distance along the rotation about `axis` by angles 0…360°: `steps + 1` points
/// `(angle_deg, d(I, rot(axis, angle)))`, both ends included (paper Fig. 1). `steps = 0` gives
/// the single point at 0°.
pub fn sweep(
    axis: &Unit<Vector3<f64>>,
    steps: usize,
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
) -> Vec<(f64, f64)> {
    let angles: Vec<f64> = (0..=steps)
        .map(|i| {
            if steps == 0 {
                0.0
            } else {
                360.0 * i as f64 / steps as f64
            }
        })
        .collect();
    let rotations: Vec<UnitQuaternion<f64>> = angles
        .iter()
        .map(|a| UnitQuaternion::from_axis_angle(axis, a.to_radians()))
        .collect();
    let values = distance(&rotations);
    angles
        .into_iter()
        .enumerate()
        .map(|(i, a)| (a, values.get(i).copied().unwrap_or(f64::NAN)))
        .collect()
}
