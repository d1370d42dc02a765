//! Rotation vectors and the geodesic distance on SO(3).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The rotation vector v = θ·e of `q`, with θ ∈ [0, π].
///
/// The sign of the quaternion (w, u) is chosen so that w ≥ 0; then
/// θ = 2·atan2(‖u‖, w) and e = u/‖u‖, so `v = 2·atan2(‖u‖, w)·u/‖u‖` (reference doc §7.1).
/// The identity maps to the origin. At θ = π exactly (w = 0) both v and −v describe the same
/// rotation; the one with the stored sign of u is returned.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::so3::rotation_vector;
/// use nalgebra::{UnitQuaternion, Vector3};
///
/// let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5);
/// assert_relative_eq!(rotation_vector(&q), Vector3::new(0.0, 0.0, 0.5), epsilon = 1e-12);
/// // q and −q give the same rotation vector.
/// let minus_q = UnitQuaternion::new_unchecked(-q.into_inner());
/// assert_relative_eq!(rotation_vector(&minus_q), Vector3::new(0.0, 0.0, 0.5), epsilon = 1e-12);
/// ```
pub fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.quaternion();
    let (w, u) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let sin_half = u.norm();
    if sin_half == 0.0 {
        return Vector3::zeros();
    }
    let angle_rad = 2.0 * sin_half.atan2(w);
    u * (angle_rad / sin_half)
}

/// The unit quaternion of a rotation vector v = θ·e (inverse of [`rotation_vector`]).
pub fn from_rotation_vector(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(*v)
}

/// Geodesic distance on SO(3): the angle (radians, in [0, π]) of the rotation q1⁻¹·q2,
/// `2·acos(|⟨q1, q2⟩|)`.
///
/// q and −q are the same rotation, hence the absolute value. It is evaluated in the equivalent,
/// numerically stable form `4·atan2(‖q1 − s·q2‖, ‖q1 + s·q2‖)` with s = sign⟨q1, q2⟩, which keeps
/// full precision for tiny angles where acos loses half the digits.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::so3::geodesic_angle;
/// use nalgebra::{UnitQuaternion, Vector3};
///
/// let a = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.2);
/// let b = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -0.3);
/// assert_relative_eq!(geodesic_angle(&a, &b), 0.5, epsilon = 1e-12);
/// // A rotation by 3 rad one way is 2π − 3 rad the other way.
/// let c = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 3.0);
/// let d = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -3.0);
/// assert_relative_eq!(geodesic_angle(&c, &d), 2.0 * std::f64::consts::PI - 6.0, epsilon = 1e-12);
/// ```
pub fn geodesic_angle(q1: &UnitQuaternion<f64>, q2: &UnitQuaternion<f64>) -> f64 {
    geodesic_angle_raw(q1.quaternion(), q2.quaternion())
}

/// [`geodesic_angle`] on raw (unit) quaternions.
pub(crate) fn geodesic_angle_raw(a: &Quaternion<f64>, b: &Quaternion<f64>) -> f64 {
    let a = &a.coords;
    let b = &b.coords;
    let b = if a.dot(b) < 0.0 { -b } else { *b };
    4.0 * (a - b).norm().atan2((a + b).norm())
}

/// Geodesic angle (radians) corresponding to a chord length `chord` = ‖q1 − q2‖ in R⁴ between
/// unit quaternions on the same hemisphere: θ = 4·asin(chord/2).
pub(crate) fn chord_to_angle_rad(chord: f64) -> f64 {
    4.0 * (0.5 * chord).clamp(0.0, 1.0).asin()
}

/// The sign-canonical form of `q`: the representative with w ≥ 0 (ties at w = 0 broken by the
/// first non-zero imaginary component being positive), as a 4-array (x, y, z, w).
pub(crate) fn canonical_coords(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = &q.quaternion().coords;
    let flip = if c[3] != 0.0 {
        c[3] < 0.0
    } else if c[0] != 0.0 {
        c[0] < 0.0
    } else if c[1] != 0.0 {
        c[1] < 0.0
    } else {
        c[2] < 0.0
    };
    if flip {
        [-c[0], -c[1], -c[2], -c[3]]
    } else {
        [c[0], c[1], c[2], c[3]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn rotation_vector_roundtrip_and_range() {
        for (axis, angle) in [
            (Vector3::new(1.0, 2.0, 3.0), 0.1),
            (Vector3::new(-1.0, 0.5, 0.0), 2.5),
            (Vector3::new(0.0, 0.0, 1.0), PI - 1e-9),
            (Vector3::new(0.3, -0.2, 0.9), 1e-9),
        ] {
            let e = nalgebra::Unit::new_normalize(axis);
            let q = UnitQuaternion::from_axis_angle(&e, angle);
            let v = rotation_vector(&q);
            assert_relative_eq!(v.norm(), angle, epsilon = 1e-12);
            assert_relative_eq!(v, e.into_inner() * angle, epsilon = 1e-12);
            let back = from_rotation_vector(&v);
            assert!(geodesic_angle(&back, &q) < 1e-12);
            let minus = UnitQuaternion::new_unchecked(-q.into_inner());
            assert_relative_eq!(rotation_vector(&minus), v, epsilon = 1e-12);
        }
        assert_eq!(
            rotation_vector(&UnitQuaternion::identity()),
            Vector3::zeros()
        );
    }

    #[test]
    fn geodesic_identifies_antipodes() {
        let a = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.7);
        let minus_a = UnitQuaternion::new_unchecked(-a.into_inner());
        assert!(geodesic_angle(&a, &minus_a) < 1e-15);
        let b = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 1.1);
        let minus_b = UnitQuaternion::new_unchecked(-b.into_inner());
        let d = geodesic_angle(&a, &b);
        assert_relative_eq!(d, geodesic_angle(&a, &minus_b), epsilon = 1e-14);
        assert_relative_eq!(d, (a.inverse() * b).angle(), epsilon = 1e-12);
        let dot = a.quaternion().coords.dot(&b.quaternion().coords).abs();
        assert_relative_eq!(d, 2.0 * dot.min(1.0).acos(), epsilon = 1e-12);
        // Maximum distance is π.
        let c = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI);
        assert_relative_eq!(
            geodesic_angle(&UnitQuaternion::identity(), &c),
            PI,
            epsilon = 1e-12
        );
    }

    #[test]
    fn chord_matches_geodesic() {
        let a = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        let b = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.4);
        let ca = canonical_coords(&a);
        let cb = canonical_coords(&b);
        let chord = (0..4).map(|i| (ca[i] - cb[i]).powi(2)).sum::<f64>().sqrt();
        assert_relative_eq!(
            chord_to_angle_rad(chord),
            geodesic_angle(&a, &b),
            epsilon = 1e-12
        );
    }
}
