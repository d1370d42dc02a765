//! AGPD and MGPD, the grouped-primitive distances of ES6D (paper §3.4, reference doc §1.4).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rayon::prelude::*;

use crate::gp::{GpMetric, GroupedPrimitives};

/// For one group: for every GT-posed primitive p̂_j = T̂·p_j, the distance to the nearest
/// predicted primitive ṗ_k = Ṫ·p_k of the same group (min over **all** k).
fn group_min_distances<'a>(
    group: &'a [Point3<f64>],
    gt: &'a Isometry3<f64>,
    est: &'a Isometry3<f64>,
) -> impl Iterator<Item = f64> + 'a {
    let predicted: Vec<Point3<f64>> = group.iter().map(|p| est * p).collect();
    group.iter().map(move |p| {
        let p_gt = gt * p;
        predicted
            .iter()
            .map(|q| (p_gt - q).norm())
            .fold(f64::INFINITY, f64::min)
    })
}

/// Average grouped-primitive distance.
///
/// AGPD(T̂, Ṫ) = mean over groups g_i of [ mean over p_j ∈ g_i of min over p_k ∈ g_i of
/// ‖T̂·p_j − Ṫ·p_k‖ ], with T̂ = `gt` and Ṫ = `est`.
///
/// **Direction**: every GT-posed primitive looks for the nearest predicted primitive of its own
/// group. **"k ≠ j"**: the paper writes the inner minimum over k ≠ j; taken literally that drops
/// the true match and leaves single-point groups (the centroid, a single axis tip) with nothing
/// to compare, so — like the ES6D code — the minimum runs over **all** k of the group.
/// Empty groups are skipped; with no non-empty group the distance is 0. Units: those of the
/// primitives (the GP is not rescaled here).
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::gp::{GpMetric, GroupedPrimitives};
/// use gpsym::metric::agpd;
/// use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
///
/// let gp = GroupedPrimitives {
///     metric: GpMetric::Agpd,
///     groups: vec![vec![Point3::origin()], vec![Point3::new(0.0, 0.0, 1.0)]],
/// };
/// let gt = Isometry3::identity();
/// // A pure translation by 0.1 moves every primitive by 0.1.
/// let est = Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity());
/// assert_relative_eq!(agpd(&gp, &gt, &est), 0.1, epsilon = 1e-12);
/// // A rotation about the axis through both primitives leaves them in place.
/// let spin = Isometry3::rotation(Vector3::z() * 1.0);
/// assert_relative_eq!(agpd(&gp, &gt, &spin), 0.0, epsilon = 1e-12);
/// ```
pub fn agpd(gp: &GroupedPrimitives, gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    let mut sum = 0.0;
    let mut n_groups = 0usize;
    for group in gp.groups.iter().filter(|g| !g.is_empty()) {
        let s: f64 = group_min_distances(group, gt, est).sum();
        sum += s / group.len() as f64;
        n_groups += 1;
    }
    if n_groups == 0 {
        0.0
    } else {
        sum / n_groups as f64
    }
}

/// Maximum grouped-primitive distance.
///
/// MGPD(T̂, Ṫ) = max over groups g_i of [ max over p_j ∈ g_i of min over p_k ∈ g_i of
/// ‖T̂·p_j − Ṫ·p_k‖ ]. Same direction and "all k" convention as [`agpd`]; empty groups are
/// skipped and an empty GP gives 0. ES6D uses MGPD for category 2 (one discrete axis), where
/// AGPD leaves a spurious minimum.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::gp::{GpMetric, GroupedPrimitives};
/// use gpsym::metric::{agpd, mgpd};
/// use nalgebra::{Isometry3, Point3, Vector3};
///
/// // A square pyramid: centroid, apex, four base points.
/// let gp = GroupedPrimitives {
///     metric: GpMetric::Mgpd,
///     groups: vec![
///         vec![Point3::origin()],
///         vec![Point3::new(0.0, 0.0, 1.0)],
///         vec![
///             Point3::new(1.0, 0.0, 0.0),
///             Point3::new(0.0, 1.0, 0.0),
///             Point3::new(-1.0, 0.0, 0.0),
///             Point3::new(0.0, -1.0, 0.0),
///         ],
///     ],
/// };
/// let gt = Isometry3::identity();
/// // A quarter turn about the axis is a symmetry.
/// let quarter = Isometry3::rotation(Vector3::z() * std::f64::consts::FRAC_PI_2);
/// assert_relative_eq!(mgpd(&gp, &gt, &quarter), 0.0, epsilon = 1e-12);
/// // An eighth turn moves every base point by 2·sin(π/8) to its nearest neighbour.
/// let eighth = Isometry3::rotation(Vector3::z() * std::f64::consts::FRAC_PI_4);
/// let d = 2.0 * (std::f64::consts::PI / 8.0).sin();
/// assert_relative_eq!(mgpd(&gp, &gt, &eighth), d, epsilon = 1e-12);
/// assert_relative_eq!(agpd(&gp, &gt, &eighth), d / 3.0, epsilon = 1e-12);
/// ```
pub fn mgpd(gp: &GroupedPrimitives, gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    gp.groups
        .iter()
        .filter(|g| !g.is_empty())
        .map(|g| group_min_distances(g, gt, est).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

/// A(M)GPD: [`agpd`] or [`mgpd`], whichever `gp.metric` names.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::gp::{GpMetric, GroupedPrimitives};
/// use gpsym::metric::{amgpd, mgpd};
/// use nalgebra::{Isometry3, Point3, Vector3};
///
/// let gp = GroupedPrimitives {
///     metric: GpMetric::Mgpd,
///     groups: vec![vec![Point3::origin()], vec![Point3::new(1.0, 0.0, 0.0)]],
/// };
/// let est = Isometry3::rotation(Vector3::z() * 0.3);
/// let gt = Isometry3::identity();
/// assert_relative_eq!(amgpd(&gp, &gt, &est), mgpd(&gp, &gt, &est));
/// assert_relative_eq!(amgpd(&gp, &gt, &est), 2.0 * 0.15f64.sin(), epsilon = 1e-12);
/// ```
pub fn amgpd(gp: &GroupedPrimitives, gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    match gp.metric {
        GpMetric::Agpd => agpd(gp, gt, est),
        GpMetric::Mgpd => mgpd(gp, gt, est),
    }
}

/// The pose "rotation `rotation` about the point `center`": x ↦ R·(x − c) + c.
///
/// This is the estimate the batched metrics evaluate against the identity ground truth.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::rotation_about;
/// use nalgebra::{Point3, UnitQuaternion, Vector3};
///
/// let c = Point3::new(1.0, 2.0, 3.0);
/// let pose = rotation_about(&c, &UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7));
/// assert_relative_eq!(pose * c, c, epsilon = 1e-12);
/// ```
pub fn rotation_about(center: &Point3<f64>, rotation: &UnitQuaternion<f64>) -> Isometry3<f64> {
    let t = center.coords - rotation * center.coords;
    Isometry3::from_parts(Translation3::from(t), *rotation)
}

/// Rotations per SIMD-friendly block of the batched kernels.
pub(crate) const LANES: usize = 8;

/// Row-major 3×3 rotation matrices of a block of up to [`LANES`] rotations, one lane each
/// (unused lanes hold the identity).
#[allow(clippy::needless_range_loop)] // lane loops index several arrays in step
pub(crate) fn rotation_block(rotations: &[UnitQuaternion<f64>]) -> [[f32; LANES]; 9] {
    let mut m = [[0f32; LANES]; 9];
    for l in 0..LANES {
        let r = rotations
            .get(l)
            .map_or_else(nalgebra::Matrix3::identity, |q| {
                *q.to_rotation_matrix().matrix()
            });
        for a in 0..3 {
            for b in 0..3 {
                m[3 * a + b][l] = r[(a, b)] as f32;
            }
        }
    }
    m
}

/// Centred primitives of one group in structure-of-arrays f32 form.
struct CentredGroup {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

/// Which reduction a batched GP distance uses.
#[derive(Clone, Copy)]
enum Reduce {
    Mean,
    Max,
}

#[allow(clippy::needless_range_loop)] // lane loops index several arrays in step
fn gp_batch(
    gp: &GroupedPrimitives,
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
    reduce: Reduce,
) -> Vec<f64> {
    let groups: Vec<CentredGroup> = gp
        .groups
        .iter()
        .filter(|g| !g.is_empty())
        .map(|g| CentredGroup {
            x: g.iter().map(|p| (p.x - center.x) as f32).collect(),
            y: g.iter().map(|p| (p.y - center.y) as f32).collect(),
            z: g.iter().map(|p| (p.z - center.z) as f32).collect(),
        })
        .collect();
    if groups.is_empty() {
        return vec![0.0; rotations.len()];
    }
    let max_len = groups.iter().map(|g| g.x.len()).max().unwrap_or(0);
    let n_groups = groups.len() as f32;
    let mut out = vec![0.0f64; rotations.len()];
    out.par_chunks_mut(LANES)
        .zip(rotations.par_chunks(LANES))
        .with_min_len(64)
        .for_each_init(
            || vec![[[0f32; LANES]; 3]; max_len],
            |rotated, (out, block)| {
                let m = rotation_block(block);
                let mut total = [0f32; LANES];
                for g in &groups {
                    let n = g.x.len();
                    // R·u_k for every primitive of the group, lane-wise.
                    for k in 0..n {
                        let (ux, uy, uz) = (g.x[k], g.y[k], g.z[k]);
                        let r = &mut rotated[k];
                        for l in 0..LANES {
                            r[0][l] = m[0][l] * ux + m[1][l] * uy + m[2][l] * uz;
                            r[1][l] = m[3][l] * ux + m[4][l] * uy + m[5][l] * uz;
                            r[2][l] = m[6][l] * ux + m[7][l] * uy + m[8][l] * uz;
                        }
                    }
                    let mut acc = [0f32; LANES];
                    for j in 0..n {
                        let (ux, uy, uz) = (g.x[j], g.y[j], g.z[j]);
                        let mut best = [f32::INFINITY; LANES];
                        for r in &rotated[..n] {
                            for l in 0..LANES {
                                let dx = ux - r[0][l];
                                let dy = uy - r[1][l];
                                let dz = uz - r[2][l];
                                let d = dx * dx + dy * dy + dz * dz;
                                best[l] = if d < best[l] { d } else { best[l] };
                            }
                        }
                        for l in 0..LANES {
                            let d = best[l].sqrt();
                            acc[l] = match reduce {
                                Reduce::Mean => acc[l] + d,
                                Reduce::Max => acc[l].max(d),
                            };
                        }
                    }
                    for l in 0..LANES {
                        total[l] = match reduce {
                            Reduce::Mean => total[l] + acc[l] / n as f32,
                            Reduce::Max => total[l].max(acc[l]),
                        };
                    }
                }
                for (l, o) in out.iter_mut().enumerate() {
                    *o = match reduce {
                        Reduce::Mean => (total[l] / n_groups) as f64,
                        Reduce::Max => total[l] as f64,
                    };
                }
            },
        );
    out
}

/// [`agpd`] of the identity ground truth against every "rotation about `center`" estimate
/// (x ↦ R·(x − c) + c), for the SO(3) landscape's inner loop.
///
/// With u = p − c the terms are ‖u_j − R·u_k‖. Evaluated in f32 on blocks of 8 rotations
/// (rayon-parallel, deterministic), results in f64; the f32 rounding is ~1e-7 relative to the
/// GP radius.
pub fn agpd_batch(
    gp: &GroupedPrimitives,
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
) -> Vec<f64> {
    gp_batch(gp, center, rotations, Reduce::Mean)
}

/// [`mgpd`] of the identity ground truth against every rotation about `center`; see
/// [`agpd_batch`].
pub fn mgpd_batch(
    gp: &GroupedPrimitives,
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
) -> Vec<f64> {
    gp_batch(gp, center, rotations, Reduce::Max)
}

/// [`amgpd`] (AGPD or MGPD per `gp.metric`) of the identity ground truth against every
/// estimate "rotation R about `center`" (x ↦ R·(x − c) + c).
///
/// `amgpd_batch(gp, c, rs)[i] ≈ amgpd(gp, &Isometry3::identity(), &rotation_about(c, &rs[i]))`
/// up to f32 rounding. Centred primitives are precomputed once; rotations are processed in
/// blocks of 8 lanes (auto-vectorised f32) on rayon. Designed for 10⁶ rotations of GPs with
/// ≤ 30 primitives.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::gp::{GpMetric, GroupedPrimitives};
/// use gpsym::metric::{amgpd, amgpd_batch, rotation_about};
/// use gpsym::so3::super_fibonacci;
/// use nalgebra::{Isometry3, Point3};
///
/// let c = Point3::new(0.0, 0.0, 0.1);
/// let gp = GroupedPrimitives {
///     metric: GpMetric::Agpd,
///     groups: vec![vec![c], vec![Point3::new(0.0, 0.0, 1.1)], vec![Point3::new(1.0, 0.0, 0.1)]],
/// };
/// let rotations = super_fibonacci(100);
/// let batch = amgpd_batch(&gp, &c, &rotations);
/// for (r, d) in rotations.iter().zip(&batch) {
///     let single = amgpd(&gp, &Isometry3::identity(), &rotation_about(&c, r));
///     assert_relative_eq!(*d, single, epsilon = 1e-5);
/// }
/// ```
pub fn amgpd_batch(
    gp: &GroupedPrimitives,
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
) -> Vec<f64> {
    match gp.metric {
        GpMetric::Agpd => agpd_batch(gp, center, rotations),
        GpMetric::Mgpd => mgpd_batch(gp, center, rotations),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::super_fibonacci;
    use approx::assert_relative_eq;
    use nalgebra::{Unit, Vector3};
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// A square-pyramid GP about the axis e through c: [centroid], [axis tip],
    /// [4 auxiliary points around the axis].
    fn pyramid(c: Point3<f64>, e: Unit<Vector3<f64>>, metric: GpMetric) -> GroupedPrimitives {
        let base = if e.x.abs() < 0.9 {
            Vector3::x().cross(&e).normalize()
        } else {
            Vector3::y().cross(&e).normalize()
        };
        let aux = (0..4)
            .map(|i| c + UnitQuaternion::from_axis_angle(&e, i as f64 * FRAC_PI_2) * base * 0.8)
            .collect();
        GroupedPrimitives {
            metric,
            groups: vec![vec![c], vec![c + e.into_inner() * 1.2], aux],
        }
    }

    fn cube_gp(c: Point3<f64>) -> GroupedPrimitives {
        let mut faces = Vec::new();
        let mut edges = Vec::new();
        let mut verts = Vec::new();
        for x in [-1.0f64, 0.0, 1.0] {
            for y in [-1.0f64, 0.0, 1.0] {
                for z in [-1.0f64, 0.0, 1.0] {
                    let nz = [x, y, z].iter().filter(|v| **v != 0.0).count();
                    let p = c + Vector3::new(x, y, z).normalize() * 0.1;
                    match nz {
                        1 => faces.push(p),
                        2 => edges.push(p),
                        3 => verts.push(p),
                        _ => {}
                    }
                }
            }
        }
        GroupedPrimitives {
            metric: GpMetric::Agpd,
            groups: vec![vec![c], faces, edges, verts],
        }
    }

    #[test]
    fn zero_at_identity_and_symmetry() {
        let c = Point3::new(0.1, -0.2, 0.3);
        let e = Unit::new_normalize(Vector3::new(1.0, 1.0, 0.5));
        for metric in [GpMetric::Agpd, GpMetric::Mgpd] {
            let gp = pyramid(c, e, metric);
            let gt = Isometry3::new(Vector3::new(0.5, 0.1, 2.0), Vector3::new(0.2, -0.4, 0.1));
            assert_eq!(amgpd(&gp, &gt, &gt), 0.0);
            for k in 1..4 {
                let s = rotation_about(
                    &c,
                    &UnitQuaternion::from_axis_angle(&e, k as f64 * FRAC_PI_2),
                );
                let est = gt * s;
                assert!(agpd(&gp, &gt, &est) < 1e-12);
                assert!(mgpd(&gp, &gt, &est) < 1e-12);
            }
            // Not a symmetry: a half-turn about a perpendicular axis flips the tip.
            let perp = Unit::new_normalize(e.cross(&Vector3::z()));
            let flip = gt * rotation_about(&c, &UnitQuaternion::from_axis_angle(&perp, PI));
            assert!(amgpd(&gp, &gt, &flip) > 0.5);
        }
    }

    #[test]
    fn mgpd_exceeds_agpd() {
        let c = Point3::origin();
        let gp = pyramid(c, Vector3::z_axis(), GpMetric::Mgpd);
        let gt = Isometry3::identity();
        for angle in [0.1, 0.3, PI / 4.0, 1.0, 2.0, 3.0] {
            for axis in [
                Vector3::z_axis(),
                Vector3::x_axis(),
                Unit::new_normalize(Vector3::new(1.0, 2.0, 3.0)),
            ] {
                let est = rotation_about(&c, &UnitQuaternion::from_axis_angle(&axis, angle));
                let a = agpd(&gp, &gt, &est);
                let m = mgpd(&gp, &gt, &est);
                assert!(m >= a - 1e-15);
                assert!(m > a, "angle {angle}");
            }
        }
        // Eighth turn about the axis: base points move 2·0.8·sin(π/8); centroid and tip stay.
        let est = rotation_about(
            &c,
            &UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI / 4.0),
        );
        let d = 2.0 * 0.8 * (PI / 8.0).sin();
        assert_relative_eq!(mgpd(&gp, &gt, &est), d, epsilon = 1e-12);
        assert_relative_eq!(agpd(&gp, &gt, &est), d / 3.0, epsilon = 1e-12);
    }

    #[test]
    fn translation_moves_every_primitive() {
        let gp = cube_gp(Point3::new(0.0, 0.0, 0.5));
        let gt = Isometry3::identity();
        let est = Isometry3::translation(0.0, 0.003, 0.004);
        assert_relative_eq!(agpd(&gp, &gt, &est), 0.005, epsilon = 1e-12);
        assert_relative_eq!(mgpd(&gp, &gt, &est), 0.005, epsilon = 1e-12);
    }

    #[test]
    fn empty_groups_are_skipped() {
        let mut gp = pyramid(Point3::origin(), Vector3::z_axis(), GpMetric::Agpd);
        let est = Isometry3::translation(0.1, 0.0, 0.0);
        let before = agpd(&gp, &Isometry3::identity(), &est);
        gp.groups.push(Vec::new());
        assert_relative_eq!(agpd(&gp, &Isometry3::identity(), &est), before);
        let empty = GroupedPrimitives {
            metric: GpMetric::Agpd,
            groups: vec![],
        };
        assert_eq!(agpd(&empty, &Isometry3::identity(), &est), 0.0);
        assert_eq!(mgpd(&empty, &Isometry3::identity(), &est), 0.0);
        assert_eq!(
            amgpd_batch(&empty, &Point3::origin(), &super_fibonacci(3)),
            vec![0.0; 3]
        );
    }

    #[test]
    fn cube_minima_at_octahedral_rotations() {
        let c = Point3::new(0.01, 0.02, 0.03);
        let gp = cube_gp(c);
        assert_eq!(gp.groups.iter().map(Vec::len).sum::<usize>(), 27);
        let gt = Isometry3::identity();
        for (axis, angle) in [
            (Vector3::x_axis(), FRAC_PI_2),
            (Vector3::y_axis(), PI),
            (
                Unit::new_normalize(Vector3::new(1.0, 1.0, 1.0)),
                2.0 * PI / 3.0,
            ),
            (Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)), PI),
        ] {
            let est = rotation_about(&c, &UnitQuaternion::from_axis_angle(&axis, angle));
            assert!(agpd(&gp, &gt, &est) < 1e-12);
        }
    }

    #[test]
    fn batch_matches_single() {
        let c = Point3::new(0.2, -0.1, 0.05);
        let rotations = super_fibonacci(2003);
        for gp in [
            cube_gp(c),
            pyramid(
                c,
                Unit::new_normalize(Vector3::new(0.3, 0.1, 1.0)),
                GpMetric::Mgpd,
            ),
            pyramid(c, Vector3::y_axis(), GpMetric::Agpd),
        ] {
            let batch = amgpd_batch(&gp, &c, &rotations);
            assert_eq!(batch.len(), rotations.len());
            for (r, b) in rotations.iter().zip(&batch) {
                let single = amgpd(&gp, &Isometry3::identity(), &rotation_about(&c, r));
                assert!(
                    (b - single).abs() < 1e-5 * (1.0 + single),
                    "{b} vs {single}"
                );
            }
            let a = agpd_batch(&gp, &c, &rotations[..5]);
            let m = mgpd_batch(&gp, &c, &rotations[..5]);
            for i in 0..5 {
                assert!(m[i] >= a[i] - 1e-6);
            }
        }
        assert!(amgpd_batch(&cube_gp(c), &c, &[]).is_empty());
    }

    fn arb_pose() -> impl Strategy<Value = Isometry3<f64>> {
        (
            prop::array::uniform3(-1.0f64..1.0),
            prop::array::uniform3(-3.0f64..3.0),
        )
            .prop_map(|(t, r)| Isometry3::new(Vector3::from(t), Vector3::from(r)))
    }

    proptest! {
        #[test]
        fn prop_nonnegative_and_ordered(gt in arb_pose(), est in arb_pose()) {
            let gp = pyramid(Point3::new(0.1, 0.0, 0.0), Vector3::z_axis(), GpMetric::Agpd);
            let a = agpd(&gp, &gt, &est);
            let m = mgpd(&gp, &gt, &est);
            prop_assert!(a >= 0.0);
            prop_assert!(m >= a - 1e-12);
            prop_assert!(agpd(&gp, &gt, &gt) < 1e-12);
        }

        #[test]
        fn prop_invariant_to_gp_symmetry(
            gt in arb_pose(),
            est in arb_pose(),
            k in 1usize..4,
            mgpd_metric in any::<bool>(),
        ) {
            let c = Point3::new(0.1, 0.2, -0.1);
            let e = Unit::new_normalize(Vector3::new(0.2, -0.5, 1.0));
            let metric = if mgpd_metric { GpMetric::Mgpd } else { GpMetric::Agpd };
            let gp = pyramid(c, e, metric);
            let s = rotation_about(&c, &UnitQuaternion::from_axis_angle(&e, k as f64 * FRAC_PI_2));
            let d = amgpd(&gp, &gt, &est);
            let d_sym = amgpd(&gp, &gt, &(est * s));
            prop_assert!((d - d_sym).abs() < 1e-9 * (1.0 + d));
        }

        #[test]
        fn prop_batch_equals_single(
            r in prop::array::uniform3(-3.0f64..3.0),
            mgpd_metric in any::<bool>(),
        ) {
            let c = Point3::new(-0.05, 0.02, 0.3);
            let mut gp = cube_gp(c);
            if mgpd_metric {
                gp.metric = GpMetric::Mgpd;
            }
            let q = UnitQuaternion::from_scaled_axis(Vector3::from(r));
            let batch = amgpd_batch(&gp, &c, &[q]);
            let single = amgpd(&gp, &Isometry3::identity(), &rotation_about(&c, &q));
            prop_assert!((batch[0] - single).abs() < 1e-6);
        }
    }
}
