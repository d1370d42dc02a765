//! GSD, the group symmetric distance: a pose distance whose only minima are the symmetric
//! poses, by construction (docs/validation.md, "A distance with only correct minima").
//!
//! For an object with symmetry set G (finite rotations S_k, optionally times the circle of a
//! continuous axis, or all of SO(3)) and bounding-sphere radius r about its centre c:
//!
//! GSD(T̂, Ṫ) = min over S ∈ G of √( ‖Ṫ·c − T̂·c‖² + r²/3 · ‖Ṙ − R̂·S‖_F² ),
//!
//! the root-mean-square displacement of the points of the sphere of radius r about c (mean
//! over the sphere of ‖(Ṙ − R̂S)·r·u + Δc‖², with E[u uᵀ] = I/3 and E[u] = 0), in the model
//! unit. With Q = R̂ᵀṘ, ‖Q − S‖_F² = 8 sin²(θ_S/2) = 8 (1 − ⟨q, s⟩²) where θ_S is the
//! rotation angle between Q and S and ⟨q, s⟩ the quaternion dot product, so the rotation term
//! is a strictly increasing function of the geodesic distance from Q to G. A distance to a
//! closed set decreases strictly along a shortest geodesic towards the set, hence GSD has no
//! local minimum off G.
//!
//! Entry points: [`GroupDistance`] (built from a [`SymmetrySet`] and a radius, or from a mesh
//! and its analysis), [`GroupDistance::distance`] (one pose pair), [`GroupDistance::batch`]
//! (identity ground truth against many rotations about the centre, for the landscape),
//! [`GroupDistance::rotation_functionals`] (the linear form a tensor loss evaluates),
//! [`min_frobenius_sq_about_axis`] (the closed form of min over φ of ‖Q − Rot(a, φ)‖_F²).

use nalgebra::{Isometry3, Matrix3, Point3, Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::mesh::Mesh;
use crate::symmetry::SymmetrySet;

/// The name of the group distance in reports ("GSD").
pub const GSD_NAME: &str = "GSD";

/// The group symmetric distance of one object: its symmetry set and bounding-sphere radius
/// (serde: the trainer stores it with each object).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroupDistance {
    /// The rotation centre c (model frame, model unit): every symmetry is a rotation about it.
    pub center: Point3<f64>,
    /// Radius r of the sphere whose RMS displacement the distance is (model unit).
    pub radius: f64,
    /// The finite part of the group (coset representatives of the circle when
    /// `continuous_axis` is set), identity first.
    pub discrete: Vec<UnitQuaternion<f64>>,
    /// The continuous axis e of the set { Rot(e, φ)·g }, if any (model frame).
    pub continuous_axis: Option<Unit<Vector3<f64>>>,
    /// Every rotation is a symmetry: only the translation term remains.
    pub spherical: bool,
}

impl GroupDistance {
    /// The group distance of symmetry set `set` with sphere radius `radius_in_model` (a
    /// non-finite or negative radius counts as 0: translation term only). An empty finite part
    /// is read as {I}.
    ///
    /// # Examples
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// use gpsym::metric::GroupDistance;
    /// use nalgebra::{UnitQuaternion, Vector3};
    ///
    /// // C4 about z: a quarter turn is a symmetry, an eighth turn is not.
    /// let (_, set) = gpsym::gp::GroupedPrimitives::ideal_discrete(4, 1.0);
    /// let g = GroupDistance::new(&set, 1.0);
    /// let turn = |a: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
    /// let d = g.batch(&[turn(std::f64::consts::FRAC_PI_2), turn(std::f64::consts::FRAC_PI_4)]);
    /// assert!(d[0] < 1e-7);
    /// // r·√(8/3)·sin(θ/2) at θ = 45° from the nearest symmetry.
    /// assert_relative_eq!(d[1], (8.0f64 / 3.0).sqrt() * (std::f64::consts::PI / 8.0).sin(), epsilon = 1e-9);
    /// ```
    pub fn new(set: &SymmetrySet, radius_in_model: f64) -> GroupDistance {
        let radius = if radius_in_model.is_finite() && radius_in_model > 0.0 {
            radius_in_model
        } else {
            0.0
        };
        let discrete = if set.discrete.is_empty() {
            vec![UnitQuaternion::identity()]
        } else {
            set.discrete.clone()
        };
        GroupDistance {
            center: set.center,
            radius,
            discrete,
            continuous_axis: set.continuous_axis,
            spherical: set.spherical,
        }
    }

    /// The group distance of `mesh` with symmetry set `set`: r = the largest distance of a
    /// vertex from the set's centre (the bounding sphere about the centre).
    pub fn of_mesh(mesh: &Mesh, set: &SymmetrySet) -> GroupDistance {
        let r = mesh
            .vertices()
            .iter()
            .map(|p| (p - set.center).norm())
            .fold(0.0, f64::max);
        GroupDistance::new(set, r)
    }

    /// The same distance in another unit: centre and radius multiplied by `factor` (e.g. mm →
    /// m with 1e-3).
    pub fn scaled(&self, factor: f64) -> GroupDistance {
        GroupDistance {
            center: Point3::from(self.center.coords * factor),
            radius: self.radius * factor.abs(),
            ..self.clone()
        }
    }

    /// min over S ∈ G of ‖Q − S‖_F², for the relative rotation Q = R̂ᵀṘ: 8 (1 − max ⟨q, s⟩²),
    /// with the circle's closed form max over φ ⟨q·g⁻¹, Rot(e, φ)⟩² = w² + (v·e)² (q·g⁻¹ =
    /// (w, v)). In [0, 8]; 0 exactly on the set.
    pub fn rotation_term_sq(&self, relative: &UnitQuaternion<f64>) -> f64 {
        if self.spherical {
            return 0.0;
        }
        let q = relative.quaternion();
        let best_overlap_sq = self
            .discrete
            .iter()
            .map(|g| match &self.continuous_axis {
                None => q.coords.dot(&g.quaternion().coords).powi(2),
                Some(e) => {
                    let m = relative * g.inverse();
                    let m = m.quaternion();
                    m.w * m.w + m.imag().dot(e).powi(2)
                }
            })
            .fold(0.0, f64::max);
        (8.0 * (1.0 - best_overlap_sq)).max(0.0)
    }

    /// The rotation term as linear functionals of vec(Q) (Q = R̂ᵀṘ row-major, 9 entries), for
    /// batched tensor losses: one matrix product of the predictions with these, then
    /// [`GroupDistance::rotation_term_from_functionals`].
    ///
    /// A finite group gives vec(S) per element (vec(S)·vec(Q) = tr(SᵀQ)); a continuous axis a
    /// gives, per coset g, vec(a aᵀ G), vec(G) and vec(\[a\]ₓ G) (G = g's matrix): the values
    /// aᵀQ'a, tr Q' and a·w(Q') of Q' = Q Gᵀ. A spherical set gives none.
    pub fn rotation_functionals(&self) -> Vec<[f64; 9]> {
        if self.spherical {
            return Vec::new();
        }
        let vec9 = |m: &Matrix3<f64>| {
            let mut out = [0.0; 9];
            for i in 0..3 {
                for j in 0..3 {
                    out[3 * i + j] = m[(i, j)];
                }
            }
            out
        };
        let mut out = Vec::new();
        for g in &self.discrete {
            let gm = g.to_rotation_matrix().into_inner();
            match &self.continuous_axis {
                None => out.push(vec9(&gm)),
                Some(e) => {
                    let a = e.into_inner();
                    out.push(vec9(&(a * a.transpose() * gm)));
                    out.push(vec9(&gm));
                    out.push(vec9(&(a.cross_matrix() * gm)));
                }
            }
        }
        out
    }

    /// min over S ∈ G of ‖Q − S‖_F² from the values of [`GroupDistance::rotation_functionals`]
    /// at vec(Q) (a rotation Q): 6 − 2 max tr(SᵀQ) for a finite group, and per coset
    /// 6 − 2 (aᵀQ'a + √((tr Q' − aᵀQ'a)² + (a·w)²)) for a continuous axis.
    pub fn rotation_term_from_functionals(&self, values: &[f64]) -> f64 {
        if self.spherical {
            return 0.0;
        }
        let best = match &self.continuous_axis {
            None => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Some(_) => values
                .chunks_exact(3)
                .map(|v| v[0] + (v[1] - v[0]).hypot(v[2]))
                .fold(f64::NEG_INFINITY, f64::max),
        };
        (6.0 - 2.0 * best).clamp(0.0, 8.0)
    }

    /// GSD between the ground truth `gt` and the estimate `est` (poses model → camera), in the
    /// model unit.
    ///
    /// # Examples
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// use gpsym::metric::GroupDistance;
    /// use gpsym::symmetry::SymmetrySet;
    /// use nalgebra::{Isometry3, Point3, Vector3};
    ///
    /// let g = GroupDistance::new(&SymmetrySet::trivial(Point3::origin()), 2.0);
    /// let gt = Isometry3::translation(0.0, 0.0, 500.0);
    /// // A translation by 3 moves every point by 3.
    /// assert_relative_eq!(g.distance(&gt, &Isometry3::translation(3.0, 0.0, 500.0)), 3.0, epsilon = 1e-12);
    /// // A half turn: r·√(8/3).
    /// let flip = gt * Isometry3::rotation(Vector3::x() * std::f64::consts::PI);
    /// assert_relative_eq!(g.distance(&gt, &flip), 2.0 * (8.0f64 / 3.0).sqrt(), epsilon = 1e-9);
    /// ```
    pub fn distance(&self, gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
        let dc = est * self.center - gt * self.center;
        let relative = gt.rotation.inverse() * est.rotation;
        let rot = self.radius * self.radius / 3.0 * self.rotation_term_sq(&relative);
        (dc.norm_squared() + rot).sqrt()
    }

    /// GSD of the identity ground truth against every estimate "rotation R about the centre"
    /// (x ↦ R·(x − c) + c; the centre does not move, so only the rotation term remains):
    /// r·√(min ‖R − S‖_F² / 3). f64, rayon-parallel, deterministic; |G| dot products per
    /// rotation.
    pub fn batch(&self, rotations: &[UnitQuaternion<f64>]) -> Vec<f64> {
        let r2 = self.radius * self.radius / 3.0;
        rotations
            .par_iter()
            .with_min_len(1024)
            .map(|q| (r2 * self.rotation_term_sq(q)).sqrt())
            .collect()
    }
}

/// The closed form of min over φ of ‖Q − Rot(a, φ)‖_F² for a 3×3 matrix Q and a unit axis a.
///
/// With Rot(a, φ) = a aᵀ + cos φ (I − a aᵀ) + sin φ \[a\]ₓ,
/// tr(Rot(a, φ)ᵀ Q) = aᵀQa + A cos φ + B sin φ with A = tr Q − aᵀQa and B = a · w,
/// w = (Q₃₂ − Q₂₃, Q₁₃ − Q₃₁, Q₂₁ − Q₁₂); its maximum over φ is aᵀQa + √(A² + B²), so
/// min ‖Q − Rot‖² = ‖Q‖_F² + 3 − 2 (aᵀQa + √(A² + B²)). For a rotation Q this equals
/// 8 (1 − w_q² − (v_q·a)²) with q = (w_q, v_q) its quaternion.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::min_frobenius_sq_about_axis;
/// use nalgebra::{Matrix3, Rotation3, Vector3};
///
/// let z = Vector3::z_axis();
/// // Any rotation about the axis is at distance 0 from the circle.
/// let q = *Rotation3::from_axis_angle(&z, 1.1).matrix();
/// assert!(min_frobenius_sq_about_axis(&q, &z) < 1e-12);
/// // A half turn about x is as far as a rotation can be from the circle about z.
/// let flip = *Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI).matrix();
/// assert_relative_eq!(min_frobenius_sq_about_axis(&flip, &z), 8.0, epsilon = 1e-12);
/// ```
pub fn min_frobenius_sq_about_axis(q: &Matrix3<f64>, axis: &Unit<Vector3<f64>>) -> f64 {
    let a = axis.into_inner();
    let aqa = a.dot(&(q * a));
    let big_a = q.trace() - aqa;
    let w = Vector3::new(
        q[(2, 1)] - q[(1, 2)],
        q[(0, 2)] - q[(2, 0)],
        q[(1, 0)] - q[(0, 1)],
    );
    let big_b = a.dot(&w);
    (q.norm_squared() + 3.0 - 2.0 * (aqa + big_a.hypot(big_b))).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::GroupedPrimitives;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    fn quat(v: [f64; 4]) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(v[0], v[1], v[2], v[3]))
    }

    fn circle_set(axis: Unit<Vector3<f64>>, flip: bool) -> SymmetrySet {
        let mut discrete = vec![UnitQuaternion::identity()];
        if flip {
            let (p, _) = crate::symmetry::refine::perpendicular_basis(&axis);
            discrete.push(UnitQuaternion::from_axis_angle(&p, PI));
        }
        SymmetrySet {
            center: Point3::new(1.0, -2.0, 3.0),
            discrete,
            continuous_axis: Some(axis),
            spherical: false,
        }
    }

    /// min over S of ‖Q − S‖_F² by brute force: matrices, the circle sampled densely.
    fn brute_force_sq(g: &GroupDistance, q: &UnitQuaternion<f64>, steps: usize) -> f64 {
        let qm = q.to_rotation_matrix().into_inner();
        let elements: Vec<UnitQuaternion<f64>> = match &g.continuous_axis {
            None => g.discrete.clone(),
            Some(e) => g
                .discrete
                .iter()
                .flat_map(|s| {
                    (0..steps).map(move |i| {
                        UnitQuaternion::from_axis_angle(e, TAU * i as f64 / steps as f64) * s
                    })
                })
                .collect(),
        };
        elements
            .iter()
            .map(|s| (qm - s.to_rotation_matrix().into_inner()).norm_squared())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn gsd_is_zero_at_every_symmetric_pose() {
        for order in [2, 3, 5, 13] {
            let (_, set) = GroupedPrimitives::ideal_discrete(order, 1.0);
            let g = GroupDistance::new(&set, 40.0);
            let gt = Isometry3::new(
                Vector3::new(10.0, -5.0, 700.0),
                Vector3::new(0.3, 0.2, -1.0),
            );
            for s in &set.discrete {
                let est = gt * Isometry3::from_parts(nalgebra::Translation3::identity(), *s);
                assert!(g.distance(&gt, &est) < 1e-5, "order {order}");
            }
        }
        let set = circle_set(Vector3::y_axis(), true);
        let g = GroupDistance::new(&set, 10.0);
        for phi in [0.0, 0.7, 2.0, 4.5] {
            for s in &set.discrete {
                let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), phi) * s;
                assert!(g.batch(&[q])[0] < 1e-5);
            }
        }
    }

    #[test]
    fn gsd_is_positive_off_the_set_and_a_function_of_the_angle_to_it() {
        let (_, set) = GroupedPrimitives::ideal_discrete(3, 1.0);
        let g = GroupDistance::new(&set, 1.0);
        for (i, q) in crate::so3::super_fibonacci(500).iter().enumerate() {
            let theta = set.distance_rad(q);
            let d = g.batch(&[*q])[0];
            let expect = (8.0f64 / 3.0).sqrt() * (theta / 2.0).sin();
            assert_relative_eq!(d, expect, epsilon = 1e-9);
            if theta > 1e-3 {
                assert!(d > 0.0, "sample {i}");
            }
        }
    }

    #[test]
    fn spherical_gsd_is_the_centre_displacement() {
        let mut set = SymmetrySet::trivial(Point3::new(0.0, 0.0, 1.0));
        set.spherical = true;
        let g = GroupDistance::new(&set, 5.0);
        let gt = Isometry3::identity();
        let est = Isometry3::new(Vector3::new(0.0, 2.0, 0.0), Vector3::new(1.0, 2.0, 0.5));
        assert_relative_eq!(
            g.distance(&gt, &est),
            (est * set.center - set.center).norm(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn gsd_is_the_rms_displacement_of_the_bounding_sphere() {
        // Mean over a dense Fibonacci sphere of ‖Ṫx − T̂x‖² for the best symmetric GT.
        let set = SymmetrySet::trivial(Point3::new(1.0, 2.0, 3.0));
        let r = 7.0;
        let g = GroupDistance::new(&set, r);
        let gt = Isometry3::new(Vector3::new(0.0, 0.0, 100.0), Vector3::new(0.1, 0.2, 0.3));
        let est = Isometry3::new(Vector3::new(1.0, -1.0, 102.0), Vector3::new(-0.4, 0.5, 0.3));
        let dirs = crate::so3::fibonacci_sphere(20_000);
        let ms: f64 = dirs
            .iter()
            .map(|u| {
                let x = set.center + u * r;
                (est * x - gt * x).norm_squared()
            })
            .sum::<f64>()
            / dirs.len() as f64;
        assert_relative_eq!(g.distance(&gt, &est), ms.sqrt(), max_relative = 1e-3);
    }

    #[test]
    fn axis_closed_form_matches_dense_minimisation_over_phi() {
        let a = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
        for (i, q) in crate::so3::super_fibonacci(200).iter().enumerate() {
            let qm = q.to_rotation_matrix().into_inner();
            let closed = min_frobenius_sq_about_axis(&qm, &a);
            let dense = (0..20_000)
                .map(|k| {
                    let r = Rotation3::from_axis_angle(&a, TAU * k as f64 / 20_000.0);
                    (qm - r.matrix()).norm_squared()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(closed <= dense + 1e-12, "sample {i}");
            assert_relative_eq!(closed, dense, epsilon = 1e-6);
            // The quaternion form the batched kernel uses.
            let v = q.quaternion();
            let quat_form = 8.0 * (1.0 - v.w * v.w - v.imag().dot(&a).powi(2));
            assert_relative_eq!(closed, quat_form, epsilon = 1e-9);
        }
        // A general (non-rotation) matrix too.
        let m = Matrix3::new(0.3, -1.0, 2.0, 0.5, 0.1, -0.2, 1.5, 0.4, 0.9);
        let dense = (0..200_000)
            .map(|k| {
                let r = Rotation3::from_axis_angle(&a, TAU * k as f64 / 200_000.0);
                (m - r.matrix()).norm_squared()
            })
            .fold(f64::INFINITY, f64::min);
        assert_relative_eq!(min_frobenius_sq_about_axis(&m, &a), dense, epsilon = 1e-6);
    }

    #[test]
    fn nonfinite_radius_leaves_the_translation_term() {
        let g = GroupDistance::new(&SymmetrySet::trivial(Point3::origin()), f64::NAN);
        assert_eq!(g.radius, 0.0);
        let est = Isometry3::rotation(Vector3::x() * 1.0);
        assert_eq!(g.distance(&Isometry3::identity(), &est), 0.0);
    }

    #[test]
    fn tensor_functionals_give_the_same_rotation_term() {
        let axis = Unit::new_normalize(Vector3::new(0.2, 0.9, -0.4));
        let sets = [
            GroupedPrimitives::ideal_discrete(5, 1.0).1,
            circle_set(axis, false),
            circle_set(axis, true),
        ];
        for set in &sets {
            let g = GroupDistance::new(set, 1.0);
            let f = g.rotation_functionals();
            for q in crate::so3::super_fibonacci(300) {
                let m = q.to_rotation_matrix().into_inner();
                let values: Vec<f64> = f
                    .iter()
                    .map(|row| (0..9).map(|k| row[k] * m[(k / 3, k % 3)]).sum())
                    .collect();
                assert_relative_eq!(
                    g.rotation_term_from_functionals(&values),
                    g.rotation_term_sq(&q),
                    epsilon = 1e-9
                );
            }
        }
    }

    proptest! {
        #[test]
        fn closed_form_equals_brute_force_over_the_group(
            q in prop::array::uniform4(-1.0f64..1.0),
            e in prop::array::uniform3(-1.0f64..1.0),
            order in 1u32..8,
            kind in 0usize..3,
        ) {
            prop_assume!(q.iter().map(|x| x * x).sum::<f64>() > 1e-3);
            prop_assume!(e.iter().map(|x| x * x).sum::<f64>() > 1e-3);
            let q = quat(q);
            let axis = Unit::new_normalize(Vector3::new(e[0], e[1], e[2]));
            let set = match kind {
                0 => GroupedPrimitives::ideal_discrete(order, 1.0).1,
                1 => circle_set(axis, false),
                _ => circle_set(axis, true),
            };
            let g = GroupDistance::new(&set, 1.0);
            let closed = g.rotation_term_sq(&q);
            let brute = brute_force_sq(&g, &q, 4000);
            // The dense circle overestimates by at most the step's chord, ~(2π/4000)²·2.
            prop_assert!(closed <= brute + 1e-9);
            prop_assert!(brute - closed < 1e-4, "closed {closed} brute {brute}");
        }
    }
}
