//! The BOP symmetry transformations of a model (bop_toolkit `misc.get_symmetry_transformations`,
//! reference doc §6.2), for MSSD.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

/// Upper limit on the discretisation count of one continuous symmetry (guards against a
/// vanishing step).
const MAX_CONTINUOUS_STEPS: usize = 1 << 20;

/// The nearest rotation to `m` in the Frobenius norm: U·diag(1, 1, det(U·Vᵀ))·Vᵀ from the SVD
/// M = U·Σ·Vᵀ. `None` if the SVD fails or the input is not finite.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<Rotation3<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return None;
    };
    let det = (u * v_t).determinant();
    let d = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, det.signum()));
    Some(Rotation3::from_matrix_unchecked(u * d * v_t))
}

/// One BOP `symmetries_discrete` entry (16 floats, **row-major** 4×4, x ↦ R·x + t) as an
/// isometry: the 3×3 block is orthonormalised with [`nearest_rotation`] (the annotations are
/// fitted and carry ~1e-3 noise), the translation (column 4) is kept as is.
pub fn discrete_symmetry_isometry(m: &[f64; 16]) -> Option<Isometry3<f64>> {
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let t = Vector3::new(m[3], m[7], m[11]);
    if !t.iter().all(|v| v.is_finite()) {
        return None;
    }
    let rot = nearest_rotation(&r)?;
    Some(Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&rot),
    ))
}

/// The symmetry transformations of a BOP model, exactly as bop_toolkit's
/// `get_symmetry_transformations(model_info, max_sym_disc_step)`:
///
/// 1. the discrete list is the identity followed by `discrete` (each a row-major 4×4,
///    orthonormalised by SVD, translation kept; entries that are not finite are skipped);
/// 2. each continuous entry (axis, offset) becomes n = ⌈π / `max_sym_disc_step`⌉ rotations
///    R_i = rot(i·2π/n, axis), i = 0 … n−1 (the identity included, as in current bop_toolkit),
///    with t_i = −R_i·offset + offset, i.e. rotations about the line through `offset`; all
///    continuous entries are concatenated into one list (a zero or non-finite axis is skipped);
/// 3. the result is every composition, discrete in the outer loop and continuous in the inner:
///    R = R_c·R_d, t = R_c·t_d + t_c; with no continuous entry it is the discrete list alone.
///
/// At the standard step 0.01, n = 315. A step that is not finite and > 0 gives n = 1 (identity
/// only); n is capped at 2²⁰. Units: those of `offset` and the translations (BOP: mm).
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::bop_symmetry_transforms;
/// use nalgebra::{Point3, Vector3};
///
/// // A half-turn about z (discrete) and a continuous axis along z through (0, 0, 0).
/// let half_turn = [
///     -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
/// ];
/// assert_eq!(bop_symmetry_transforms(&[half_turn], &[], 0.01).len(), 2);
/// let s = bop_symmetry_transforms(&[], &[(Vector3::z(), Vector3::zeros())], 0.01);
/// assert_eq!(s.len(), 315);
/// assert_relative_eq!(s[0].rotation.angle(), 0.0);
/// // Continuous axis through an offset: points on the axis stay put.
/// let off = Vector3::new(10.0, 0.0, 0.0);
/// let s = bop_symmetry_transforms(&[half_turn], &[(Vector3::z(), off)], 0.01);
/// assert_eq!(s.len(), 2 * 315);
/// let p = Point3::new(10.0, 0.0, 5.0);
/// assert_relative_eq!(s[100] * p, p, epsilon = 1e-9);
/// ```
pub fn bop_symmetry_transforms(
    discrete: &[[f64; 16]],
    continuous: &[(Vector3<f64>, Vector3<f64>)],
    max_sym_disc_step: f64,
) -> Vec<Isometry3<f64>> {
    let mut trans_disc = vec![Isometry3::identity()];
    trans_disc.extend(discrete.iter().filter_map(discrete_symmetry_isometry));

    let steps = if max_sym_disc_step.is_finite() && max_sym_disc_step > 0.0 {
        let n = (std::f64::consts::PI / max_sym_disc_step).ceil();
        (n as usize).clamp(1, MAX_CONTINUOUS_STEPS)
    } else {
        1
    };
    let step_rad = std::f64::consts::TAU / steps as f64;
    let mut trans_cont = Vec::new();
    for (axis, offset) in continuous {
        if !offset.iter().all(|v| v.is_finite()) {
            continue;
        }
        let Some(axis) = Unit::try_new(*axis, 1e-12) else {
            continue;
        };
        if !axis.iter().all(|v| v.is_finite()) {
            continue;
        }
        for i in 0..steps {
            let r = UnitQuaternion::from_axis_angle(&axis, i as f64 * step_rad);
            let t = -(r * offset) + offset;
            trans_cont.push(Isometry3::from_parts(Translation3::from(t), r));
        }
    }
    if trans_cont.is_empty() {
        return trans_disc;
    }
    let mut out = Vec::with_capacity(trans_disc.len() * trans_cont.len());
    for d in &trans_disc {
        for c in &trans_cont {
            // R = R_c·R_d, t = R_c·t_d + t_c.
            out.push(c * d);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Point3;
    use std::f64::consts::PI;

    #[test]
    fn counts() {
        assert_eq!(bop_symmetry_transforms(&[], &[], 0.01).len(), 1);
        let ax = (Vector3::new(0.0, 0.0, 2.0), Vector3::zeros());
        assert_eq!(bop_symmetry_transforms(&[], &[ax], 0.01).len(), 315);
        assert_eq!(bop_symmetry_transforms(&[], &[ax], 0.1).len(), 32);
        assert_eq!(bop_symmetry_transforms(&[], &[ax, ax], 0.01).len(), 630);
        assert_eq!(bop_symmetry_transforms(&[], &[ax], 0.0).len(), 1);
        assert_eq!(
            bop_symmetry_transforms(&[], &[(Vector3::zeros(), Vector3::zeros())], 0.01).len(),
            1
        );
    }

    #[test]
    fn composition_order() {
        // Discrete: translation-carrying half-turn about x through (0, 5, 0).
        let d = [
            1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 10.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        let off = Vector3::new(1.0, 2.0, 0.0);
        let s = bop_symmetry_transforms(&[d], &[(Vector3::z(), off)], 0.5);
        let n = 7; // ⌈π/0.5⌉
        assert_eq!(s.len(), 2 * n);
        let p = Point3::new(0.3, -0.7, 2.0);
        for (idx, iso) in s.iter().enumerate() {
            let (di, ci) = (idx / n, idx % n);
            let rc = UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                ci as f64 * 2.0 * PI / n as f64,
            );
            let tc = -(rc * off) + off;
            let (rd, td) = if di == 0 {
                (Matrix3::identity(), Vector3::zeros())
            } else {
                (
                    Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
                    Vector3::new(0.0, 10.0, 0.0),
                )
            };
            let r = rc.to_rotation_matrix().matrix() * rd;
            let t = rc * td + tc;
            let expected = r * p.coords + t;
            assert_relative_eq!((iso * p).coords, expected, epsilon = 1e-12);
        }
    }

    #[test]
    fn orthonormalises_noisy_rotation() {
        // A fitted, slightly non-orthogonal half-turn with a 0.5 mm translation.
        let m = [
            -0.9990, 0.0341, 0.0018, 0.5, -0.0330, -0.9995, 0.0090, -0.14, 0.0021, 0.0088, 1.0004,
            0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        let iso = discrete_symmetry_isometry(&m).expect("finite");
        let r = iso.rotation.to_rotation_matrix();
        let rtr = r.matrix().transpose() * r.matrix();
        assert_relative_eq!(rtr, Matrix3::identity(), epsilon = 1e-12);
        assert_relative_eq!(r.matrix().determinant(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(iso.translation.vector, Vector3::new(0.5, -0.14, 0.0));
        // Close to the input.
        let input = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
        assert!((r.matrix() - input).norm() < 0.01);
        // Reflections are mapped to a proper rotation.
        let refl =
            nearest_rotation(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))).expect("svd");
        assert_relative_eq!(refl.matrix().determinant(), 1.0, epsilon = 1e-12);
        let nan = [f64::NAN; 16];
        assert!(discrete_symmetry_isometry(&nan).is_none());
        assert_eq!(bop_symmetry_transforms(&[nan], &[], 0.01).len(), 1);
    }
}
