//! The symmetry set S(O) as a set of rotations about the object's centroid.

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use serde::Serialize;

/// The rotations (about `center`) that map the object onto itself.
///
/// The full set is `{ R_c(φ) · g : g ∈ discrete, φ ∈ [0, 2π) }` when `continuous_axis` is set,
/// `discrete` alone otherwise, and all of SO(3) when `spherical`.
#[derive(Debug, Clone, Serialize)]
pub struct SymmetrySet {
    /// The point every symmetry axis passes through (the centroid).
    pub center: Point3<f64>,
    /// The finite part, identity first.
    pub discrete: Vec<UnitQuaternion<f64>>,
    /// The continuous axis, if any.
    pub continuous_axis: Option<Unit<Vector3<f64>>>,
    /// Every rotation is a symmetry.
    pub spherical: bool,
}

impl SymmetrySet {
    /// The trivial set {I} about `center`.
    pub fn trivial(center: Point3<f64>) -> Self {
        SymmetrySet {
            center,
            discrete: vec![UnitQuaternion::identity()],
            continuous_axis: None,
            spherical: false,
        }
    }

    /// Geodesic distance (rotation angle, radians) from `r` to the nearest element of the set.
    pub fn distance_rad(&self, r: &UnitQuaternion<f64>) -> f64 {
        if self.spherical {
            return 0.0;
        }
        self.discrete
            .iter()
            .map(|g| {
                let m = r * g.inverse();
                match &self.continuous_axis {
                    None => m.angle(),
                    Some(e) => distance_to_circle(&m, e),
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// True when `r` lies within `tol_rad` of the set.
    pub fn contains(&self, r: &UnitQuaternion<f64>, tol_rad: f64) -> bool {
        self.distance_rad(r) <= tol_rad
    }

    /// `n` evenly spaced rotations of the set (continuous axes discretised with `steps` steps).
    pub fn elements(&self, steps: usize) -> Vec<UnitQuaternion<f64>> {
        match &self.continuous_axis {
            None => self.discrete.clone(),
            Some(e) => {
                let mut out = Vec::with_capacity(steps * self.discrete.len());
                for g in &self.discrete {
                    for i in 0..steps {
                        let phi = std::f64::consts::TAU * i as f64 / steps as f64;
                        out.push(UnitQuaternion::from_axis_angle(e, phi) * g);
                    }
                }
                out
            }
        }
    }
}

/// Angle from rotation `m` to the circle { rot(e, φ) }: with m = (w, v), the closest element's
/// quaternion overlap is √(w² + (v·e)²).
fn distance_to_circle(m: &UnitQuaternion<f64>, e: &Unit<Vector3<f64>>) -> f64 {
    let q = m.quaternion();
    let overlap = (q.w * q.w + q.imag().dot(e).powi(2)).sqrt().min(1.0);
    2.0 * overlap.acos()
}
