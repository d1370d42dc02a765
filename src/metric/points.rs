//! Point-based pose errors: ADD, ADD-S, MSSD, rotation and translation error (BOP
//! `pose_error.py`, reference doc §5.2 and §6.3), single and batched.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Isometry3, Point3, UnitQuaternion};
use rayon::prelude::*;

use super::gp::{LANES, rotation_block};
use super::nearest_grid::NearestGrid;

/// Below this many point queries, [`adds_batch`] answers them with the k-d tree directly
/// instead of building the candidate grid.
const GRID_MIN_WORK: usize = 1 << 22;
use crate::so3::geodesic_angle;
use crate::so3::kdtree::KdTree;

/// ADD: the average distance between corresponding model points,
/// mean over x of ‖Ṫ·x − T̂·x‖ (T̂ = `gt`, Ṫ = `est`; BOP `add`). 0 for no points.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::add;
/// use nalgebra::{Isometry3, Point3};
///
/// let points = [Point3::new(1.0, 0.0, 0.0), Point3::new(-1.0, 0.0, 0.0)];
/// let est = Isometry3::translation(0.0, 0.0, 0.25);
/// assert_relative_eq!(add(&points, &Isometry3::identity(), &est), 0.25, epsilon = 1e-12);
/// ```
pub fn add(points_in_model: &[Point3<f64>], gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    if points_in_model.is_empty() {
        return 0.0;
    }
    let s: f64 = points_in_model
        .iter()
        .map(|x| (est * x - gt * x).norm())
        .sum();
    s / points_in_model.len() as f64
}

/// Nearest-point index over a fixed point set (f64 kiddo tree; linear scan for tiny sets).
struct NearestF64 {
    tree: Option<ImmutableKdTree<f64, 3>>,
    points: Vec<[f64; 3]>,
}

impl NearestF64 {
    fn new(points: Vec<[f64; 3]>) -> Self {
        let tree = if points.len() > 32 {
            ImmutableKdTree::<f64, 3>::new_from_slice(&points).ok()
        } else {
            None
        };
        NearestF64 { tree, points }
    }

    /// Distance to the nearest point (∞ for an empty set).
    fn distance(&self, q: &[f64; 3]) -> f64 {
        if let Some(tree) = &self.tree {
            let r = tree
                .query(q)
                .nearest_one::<SquaredEuclidean<f64>>()
                .execute();
            return r.distance.max(0.0).sqrt();
        }
        self.points
            .iter()
            .map(|p| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    }
}

/// Directed ADD-S: mean over the `from`-posed model points of the distance to the nearest
/// `to`-posed model point, mean over x of min over y of ‖T_from·x − T_to·y‖.
///
/// `adds_directed(p, gt, est)` is BOP's `adi` (GT → estimate, the default of [`adds`]);
/// `adds_directed(p, est, gt)` is the ES6D evaluator's direction (prediction → GT). The two
/// coincide for a symmetric pose and differ slightly otherwise. Computed in f64 with a k-d tree
/// on the model points, queried with T_to⁻¹·T_from·x. 0 for no points.
pub fn adds_directed(
    points_in_model: &[Point3<f64>],
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
) -> f64 {
    ModelIndex::new(points_in_model.to_vec()).adds_directed(from, to)
}

/// Model points with their nearest-point k-d tree, built once and reused for many poses (the
/// single-pose [`adds`] builds it on every call; 10⁴ poses should not).
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::{adds, ModelIndex};
/// use nalgebra::{Isometry3, Point3};
///
/// let points: Vec<Point3<f64>> = (0..100).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
/// let index = ModelIndex::new(points.clone());
/// let est = Isometry3::translation(0.0, 0.5, 0.0);
/// let gt = Isometry3::identity();
/// assert_relative_eq!(index.adds(&gt, &est), adds(&points, &gt, &est), epsilon = 1e-12);
/// ```
pub struct ModelIndex {
    points: Vec<Point3<f64>>,
    index: NearestF64,
}

impl ModelIndex {
    /// Indexes `points_in_model`.
    pub fn new(points_in_model: Vec<Point3<f64>>) -> ModelIndex {
        let index = NearestF64::new(points_in_model.iter().map(|p| [p.x, p.y, p.z]).collect());
        ModelIndex {
            points: points_in_model,
            index,
        }
    }

    /// The indexed model points.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// [`adds_directed`] on these points.
    pub fn adds_directed(&self, from: &Isometry3<f64>, to: &Isometry3<f64>) -> f64 {
        if self.points.is_empty() {
            return 0.0;
        }
        let relative = to.inv_mul(from);
        let s: f64 = self
            .points
            .par_iter()
            .map(|x| {
                let y = relative * x;
                self.index.distance(&[y.x, y.y, y.z])
            })
            .sum();
        s / self.points.len() as f64
    }

    /// [`adds`] (BOP `adi`, GT → estimate) on these points.
    pub fn adds(&self, gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
        self.adds_directed(gt, est)
    }
}

/// ADD-S (BOP `adi` direction): mean over the GT-posed points of the distance to the nearest
/// estimate-posed point, mean over x of min over y of ‖T̂·x − Ṫ·y‖.
///
/// The ES6D evaluator goes the other way (each predicted point looks for the nearest GT
/// point); use [`adds_directed`]`(points, est, gt)` for that. ADD-S ≤ ADD always.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::{add, adds};
/// use nalgebra::{Isometry3, Point3, Vector3};
///
/// // Four points on a circle: a quarter turn maps the set onto itself.
/// let points = [
///     Point3::new(1.0, 0.0, 0.0),
///     Point3::new(0.0, 1.0, 0.0),
///     Point3::new(-1.0, 0.0, 0.0),
///     Point3::new(0.0, -1.0, 0.0),
/// ];
/// let gt = Isometry3::identity();
/// let est = Isometry3::rotation(Vector3::z() * std::f64::consts::FRAC_PI_2);
/// assert_relative_eq!(adds(&points, &gt, &est), 0.0, epsilon = 1e-12);
/// assert_relative_eq!(add(&points, &gt, &est), 2f64.sqrt(), epsilon = 1e-12);
/// ```
pub fn adds(points_in_model: &[Point3<f64>], gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    adds_directed(points_in_model, gt, est)
}

/// MSSD (BOP `mssd`): maximum symmetry-aware surface distance,
/// min over S ∈ `symmetries` of max over x of ‖Ṫ·x − T̂·S·x‖.
///
/// `symmetries` are model-frame transforms x ↦ R_S·x + t_S, as produced by
/// [`bop_symmetry_transforms`](super::bop_symmetry_transforms) (identity first). An empty list
/// is treated as {identity}. 0 for no points.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::mssd;
/// use nalgebra::{Isometry3, Point3, Vector3};
///
/// let points = [Point3::new(1.0, 0.0, 0.0), Point3::new(-1.0, 0.0, 0.0)];
/// let half_turn = Isometry3::rotation(Vector3::z() * std::f64::consts::PI);
/// let symmetries = [Isometry3::identity(), half_turn];
/// let gt = Isometry3::identity();
/// assert_relative_eq!(mssd(&points, &symmetries, &gt, &half_turn), 0.0, epsilon = 1e-12);
/// assert_relative_eq!(mssd(&points, &[], &gt, &half_turn), 2.0, epsilon = 1e-12);
/// ```
pub fn mssd(
    points_in_model: &[Point3<f64>],
    symmetries: &[Isometry3<f64>],
    gt: &Isometry3<f64>,
    est: &Isometry3<f64>,
) -> f64 {
    if points_in_model.is_empty() {
        return 0.0;
    }
    let identity = [Isometry3::identity()];
    let symmetries = if symmetries.is_empty() {
        &identity[..]
    } else {
        symmetries
    };
    let posed: Vec<Point3<f64>> = points_in_model.iter().map(|x| est * x).collect();
    symmetries
        .iter()
        .map(|s| {
            let gs = gt * s;
            points_in_model
                .iter()
                .zip(&posed)
                .map(|(x, e)| (e - gs * x).norm())
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Rotation error (radians, in [0, π]): the angle of R_e·R_gᵀ,
/// arccos((tr(R_e·R_gᵀ) − 1)/2) (BOP `re`), evaluated stably from the quaternions.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::rotation_error_rad;
/// use nalgebra::{Isometry3, Vector3};
///
/// let gt = Isometry3::rotation(Vector3::x() * 0.1);
/// let est = Isometry3::rotation(Vector3::x() * 0.4);
/// assert_relative_eq!(rotation_error_rad(&gt, &est), 0.3, epsilon = 1e-12);
/// ```
pub fn rotation_error_rad(gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    geodesic_angle(&gt.rotation, &est.rotation)
}

/// Translation error ‖t_e − t_g‖ (BOP `te`), in the unit of the poses.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::translation_error;
/// use nalgebra::Isometry3;
///
/// let gt = Isometry3::translation(1.0, 2.0, 3.0);
/// let est = Isometry3::translation(1.0, 2.0, 3.5);
/// assert_relative_eq!(translation_error(&gt, &est), 0.5);
/// ```
pub fn translation_error(gt: &Isometry3<f64>, est: &Isometry3<f64>) -> f64 {
    (est.translation.vector - gt.translation.vector).norm()
}

/// Centred model points u = x − c in f32 SoA form.
struct Centred {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl Centred {
    fn new<'a>(points: impl Iterator<Item = &'a Point3<f64>>, center: &Point3<f64>) -> Self {
        let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
        for p in points {
            x.push((p.x - center.x) as f32);
            y.push((p.y - center.y) as f32);
            z.push((p.z - center.z) as f32);
        }
        Centred { x, y, z }
    }

    fn len(&self) -> usize {
        self.x.len()
    }
}

/// [`add`] of the identity ground truth against every estimate "rotation R about `center`":
/// mean over x of ‖(R − I)·(x − c)‖. f32 internally, 8 rotations per block, rayon.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::{add, add_batch, rotation_about};
/// use gpsym::so3::super_fibonacci;
/// use nalgebra::{Isometry3, Point3};
///
/// let points = [Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 2.0, 0.0)];
/// let c = Point3::new(0.0, 0.0, 0.5);
/// let rotations = super_fibonacci(10);
/// let batch = add_batch(&points, &c, &rotations);
/// let single = add(&points, &Isometry3::identity(), &rotation_about(&c, &rotations[3]));
/// assert_relative_eq!(batch[3], single, epsilon = 1e-5);
/// ```
pub fn add_batch(
    points_in_model: &[Point3<f64>],
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
) -> Vec<f64> {
    let u = Centred::new(points_in_model.iter(), center);
    let n = u.len();
    let mut out = vec![0.0f64; rotations.len()];
    if n == 0 {
        return out;
    }
    out.par_chunks_mut(LANES)
        .zip(rotations.par_chunks(LANES))
        .with_min_len(16)
        .for_each(|(out, block)| {
            let m = rotation_block(block);
            let mut acc = [0f32; LANES];
            for i in 0..n {
                let (ux, uy, uz) = (u.x[i], u.y[i], u.z[i]);
                for l in 0..LANES {
                    let dx = m[0][l] * ux + m[1][l] * uy + m[2][l] * uz - ux;
                    let dy = m[3][l] * ux + m[4][l] * uy + m[5][l] * uz - uy;
                    let dz = m[6][l] * ux + m[7][l] * uy + m[8][l] * uz - uz;
                    acc[l] += (dx * dx + dy * dy + dz * dz).sqrt();
                }
            }
            for (l, o) in out.iter_mut().enumerate() {
                *o = (acc[l] / n as f32) as f64;
            }
        });
    out
}

/// [`adds`] (BOP `adi` direction) of the identity ground truth against every estimate
/// "rotation R about `center`": mean over x of min over y of ‖(x − c) − R·(y − c)‖.
///
/// The search structure over the centred GT points is built **once**; each term is the
/// nearest-point distance of Rᵀ·(x − c) (an isometry, so the distance is unchanged). For large
/// batches that structure is a voxel grid of exact candidate lists over the ball ‖u‖ ≤ r_max
/// (where all queries lie), so a query costs a cell lookup plus a short scan however far it is
/// from the surface; small batches use a k-d tree queried in tree order from the previous
/// answer. Both give the same f32 distances. f32 internally (≈1e-7 relative error), f64
/// results, rayon over rotations, deterministic.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::metric::{adds, adds_batch, rotation_about};
/// use gpsym::so3::super_fibonacci;
/// use nalgebra::{Isometry3, Point3};
///
/// let points: Vec<Point3<f64>> = (0..200)
///     .map(|i| i as f64)
///     .map(|t| Point3::new(t.cos(), (0.7 * t).sin(), 0.01 * t))
///     .collect();
/// let c = Point3::new(0.0, 0.0, 1.0);
/// let rotations = super_fibonacci(20);
/// let batch = adds_batch(&points, &c, &rotations);
/// for (r, b) in rotations.iter().zip(&batch) {
///     let single = adds(&points, &Isometry3::identity(), &rotation_about(&c, r));
///     assert_relative_eq!(*b, single, epsilon = 1e-5);
/// }
/// ```
pub fn adds_batch(
    points_in_model: &[Point3<f64>],
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
) -> Vec<f64> {
    let n = points_in_model.len();
    if n == 0 {
        return vec![0.0; rotations.len()];
    }
    let entries: Vec<(u32, [f32; 3])> = points_in_model
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                i as u32,
                [
                    (p.x - center.x) as f32,
                    (p.y - center.y) as f32,
                    (p.z - center.z) as f32,
                ],
            )
        })
        .collect();
    let tree = KdTree::new(entries);
    // Query points in the tree's (spatially coherent) order.
    let queries: Vec<[f32; 3]> = tree.points().to_vec();
    let r_max = queries
        .iter()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0f32, f32::max);
    // The candidate grid pays off once there are many rotations; both paths compute the same
    // f32 squared distances, so they give identical results.
    let g = NearestGrid::side_for(n);
    let grid = (rotations.len().saturating_mul(n) >= GRID_MIN_WORK.max(g * g * g * 8))
        .then(|| NearestGrid::new(&queries, r_max, g));
    rotations
        .par_iter()
        .with_min_len(4)
        .map(|r| {
            let m = r.to_rotation_matrix();
            let m = m.matrix();
            // Rᵀ as f32.
            let rt = [
                [m[(0, 0)] as f32, m[(1, 0)] as f32, m[(2, 0)] as f32],
                [m[(0, 1)] as f32, m[(1, 1)] as f32, m[(2, 1)] as f32],
                [m[(0, 2)] as f32, m[(1, 2)] as f32, m[(2, 2)] as f32],
            ];
            let mut hint = 0usize;
            let mut sum = 0f64;
            for u in &queries {
                let q = [
                    rt[0][0] * u[0] + rt[0][1] * u[1] + rt[0][2] * u[2],
                    rt[1][0] * u[0] + rt[1][1] * u[1] + rt[1][2] * u[2],
                    rt[2][0] * u[0] + rt[2][1] * u[1] + rt[2][2] * u[2],
                ];
                let d2 = match &grid {
                    Some(grid) => grid.nearest_d2(&q),
                    None => {
                        let (d2, pos) = tree.nearest_one_from(&q, hint);
                        hint = pos;
                        d2
                    }
                };
                sum += (d2.max(0.0) as f64).sqrt();
            }
            sum / n as f64
        })
        .collect()
}

/// [`mssd`] of the identity ground truth against every estimate "rotation R about `center`":
/// min over S of max over x of ‖R·(x − c) + c − S·x‖.
///
/// S·x is precomputed for every symmetry; per rotation the symmetries are tried starting from
/// the one whose rotation is nearest to R, points are visited farthest-from-`center` first, and a
/// symmetry is abandoned as soon as its running maximum exceeds the best so far (exact: the
/// result is the same minimum). An empty `symmetries` list is treated as {identity}.
/// f32 internally, f64 results, rayon over rotations.
pub fn mssd_batch(
    points_in_model: &[Point3<f64>],
    symmetries: &[Isometry3<f64>],
    center: &Point3<f64>,
    rotations: &[UnitQuaternion<f64>],
) -> Vec<f64> {
    let n = points_in_model.len();
    if n == 0 {
        return vec![0.0; rotations.len()];
    }
    let identity = [Isometry3::identity()];
    let symmetries = if symmetries.is_empty() {
        &identity[..]
    } else {
        symmetries
    };
    // Farthest points first: the maximum is found early and wrong symmetries exit early.
    let mut order: Vec<usize> = (0..n).collect();
    let r2 = |i: usize| (points_in_model[i] - center).norm_squared();
    order.sort_by(|&a, &b| r2(b).total_cmp(&r2(a)).then(a.cmp(&b)));
    let ordered: Vec<&Point3<f64>> = order.iter().map(|&i| &points_in_model[i]).collect();
    let u = Centred::new(ordered.iter().copied(), center);
    // Targets S·x − c, per symmetry, SoA.
    let targets: Vec<Centred> = symmetries
        .iter()
        .map(|s| {
            let moved: Vec<Point3<f64>> = ordered.iter().map(|x| s * *x).collect();
            Centred::new(moved.iter(), center)
        })
        .collect();
    let n_sym = targets.len();
    let sym_q: Vec<[f64; 4]> = symmetries
        .iter()
        .map(|s| {
            let c = &s.rotation.quaternion().coords;
            [c[0], c[1], c[2], c[3]]
        })
        .collect();
    let mut out = vec![0.0f64; rotations.len()];
    out.par_chunks_mut(64)
        .zip(rotations.par_chunks(64))
        .for_each(|(out, chunk)| {
            let mut rotated = (vec![0f32; n], vec![0f32; n], vec![0f32; n]);
            for (o, r) in out.iter_mut().zip(chunk) {
                // Start with the symmetry whose rotation is nearest to R: usually the winner,
                // so the others are abandoned after a point or two.
                let rq = &r.quaternion().coords;
                let start = sym_q
                    .iter()
                    .enumerate()
                    .map(|(i, s)| {
                        let dot = s[0] * rq[0] + s[1] * rq[1] + s[2] * rq[2] + s[3] * rq[3];
                        (dot.abs(), i)
                    })
                    .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a })
                    .1;
                let m = r.to_rotation_matrix();
                let m = m.matrix().map(|v| v as f32);
                for i in 0..n {
                    let (x, y, z) = (u.x[i], u.y[i], u.z[i]);
                    rotated.0[i] = m[(0, 0)] * x + m[(0, 1)] * y + m[(0, 2)] * z;
                    rotated.1[i] = m[(1, 0)] * x + m[(1, 1)] * y + m[(1, 2)] * z;
                    rotated.2[i] = m[(2, 0)] * x + m[(2, 1)] * y + m[(2, 2)] * z;
                }
                let mut best = f32::INFINITY;
                for step in 0..n_sym {
                    let si = (start + step) % n_sym;
                    let t = &targets[si];
                    let mut worst = 0f32;
                    for i in 0..n {
                        let dx = rotated.0[i] - t.x[i];
                        let dy = rotated.1[i] - t.y[i];
                        let dz = rotated.2[i] - t.z[i];
                        let d = dx * dx + dy * dy + dz * dz;
                        if d > worst {
                            worst = d;
                            if worst >= best {
                                break;
                            }
                        }
                    }
                    if worst < best {
                        best = worst;
                    }
                }
                *o = (best.max(0.0) as f64).sqrt();
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::{bop_symmetry_transforms, rotation_about};
    use crate::so3::super_fibonacci;
    use approx::assert_relative_eq;
    use nalgebra::{Unit, Vector3};
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn random_points(n: usize, seed: u64) -> Vec<Point3<f64>> {
        let mut rng = Pcg64::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                Point3::new(
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.02..0.08),
                )
            })
            .collect()
    }

    /// Points on a cylinder about z through `c` (continuous symmetry about z).
    fn cylinder(n: usize, c: Point3<f64>) -> Vec<Point3<f64>> {
        (0..n)
            .map(|i| {
                let a = i as f64 * 2.399963;
                let z = (i as f64 / n as f64) - 0.5;
                c + Vector3::new(0.3 * a.cos(), 0.3 * a.sin(), z * 0.4)
            })
            .collect()
    }

    #[test]
    fn add_and_adds_basics() {
        let pts = random_points(500, 1);
        let gt = Isometry3::new(Vector3::new(0.1, 0.2, 0.9), Vector3::new(0.3, -0.2, 0.1));
        assert_eq!(add(&pts, &gt, &gt), 0.0);
        assert!(adds(&pts, &gt, &gt) < 1e-12);
        let est = gt * Isometry3::rotation(Vector3::new(0.05, 0.0, 0.02));
        let a = add(&pts, &gt, &est);
        let s = adds(&pts, &gt, &est);
        let s_rev = adds_directed(&pts, &est, &gt);
        assert!(s <= a + 1e-12 && s_rev <= a + 1e-12);
        assert!(s > 0.0);
        assert_eq!(add(&[], &gt, &est), 0.0);
        assert_eq!(adds(&[], &gt, &est), 0.0);
        assert_eq!(mssd(&[], &[], &gt, &est), 0.0);
    }

    #[test]
    fn adds_matches_brute_force() {
        let pts = random_points(300, 2);
        let gt = Isometry3::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.1, 0.2, 0.3));
        let est = Isometry3::new(Vector3::new(0.01, 0.0, 1.02), Vector3::new(0.2, 0.1, 0.3));
        let brute: f64 = pts
            .iter()
            .map(|x| {
                let g = gt * x;
                pts.iter()
                    .map(|y| (g - est * y).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / pts.len() as f64;
        assert_relative_eq!(adds(&pts, &gt, &est), brute, epsilon = 1e-12);
    }

    #[test]
    fn mssd_zero_for_symmetric_pose() {
        let c = Point3::new(0.0, 0.0, 0.02);
        let pts = cylinder(400, c);
        let syms = bop_symmetry_transforms(&[], &[(Vector3::z(), c.coords)], 0.01);
        assert_eq!(syms.len(), 315);
        let gt = Isometry3::new(Vector3::new(0.1, 0.0, 0.8), Vector3::new(0.4, 0.1, -0.2));
        // A rotation about the cylinder axis by a multiple of the discretisation step.
        let step = 2.0 * PI / 315.0;
        let est = gt
            * rotation_about(
                &c,
                &UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 40.0 * step),
            );
        assert!(mssd(&pts, &syms, &gt, &est) < 1e-9);
        // Without symmetries it is large; ADD-S is small.
        assert!(mssd(&pts, &[], &gt, &est) > 0.2); // 2·0.3·sin(22.9°) ≈ 0.233
        assert!(adds(&pts, &gt, &est) < 0.02);
        // Off-step angles: MSSD ≤ the farthest point's movement over half a step.
        let est = gt
            * rotation_about(
                &c,
                &UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 40.5 * step),
            );
        assert!(mssd(&pts, &syms, &gt, &est) <= 2.0 * 0.3 * (0.5 * step / 2.0).sin() + 1e-9);
    }

    #[test]
    fn errors() {
        let gt = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.0, 0.0, 0.5));
        let est = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.0, 0.0, -0.5));
        assert_relative_eq!(rotation_error_rad(&gt, &est), 1.0, epsilon = 1e-12);
        assert_eq!(translation_error(&gt, &est), 0.0);
        // Matches the trace formula.
        let m = est.rotation.to_rotation_matrix().matrix()
            * gt.rotation.to_rotation_matrix().matrix().transpose();
        let tr_angle = ((m.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        assert_relative_eq!(rotation_error_rad(&gt, &est), tr_angle, epsilon = 1e-12);
    }

    #[test]
    fn batches_match_single() {
        let pts = random_points(257, 3);
        let c = Point3::new(0.01, -0.02, 0.03);
        let rotations = super_fibonacci(301);
        let add_b = add_batch(&pts, &c, &rotations);
        let adds_b = adds_batch(&pts, &c, &rotations);
        let syms = bop_symmetry_transforms(
            &[[
                -1.0, 0.0, 0.0, 0.02, 0.0, -1.0, 0.0, -0.04, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ]],
            &[],
            0.01,
        );
        let mssd_b = mssd_batch(&pts, &syms, &c, &rotations);
        for (i, r) in rotations.iter().enumerate() {
            let est = rotation_about(&c, r);
            let id = Isometry3::identity();
            assert_relative_eq!(add_b[i], add(&pts, &id, &est), epsilon = 1e-6);
            assert_relative_eq!(adds_b[i], adds(&pts, &id, &est), epsilon = 1e-6);
            assert_relative_eq!(mssd_b[i], mssd(&pts, &syms, &id, &est), epsilon = 1e-6);
            assert!(adds_b[i] <= add_b[i] + 1e-6);
        }
        assert!(adds_batch(&[], &c, &rotations).iter().all(|d| *d == 0.0));
        assert!(mssd_batch(&pts, &[], &c, &[]).is_empty());
    }

    #[test]
    fn adds_batch_grid_path_matches_single() {
        // 257 points × 20 000 rotations is enough work to take the candidate-grid path.
        let pts = random_points(257, 11);
        let c = Point3::new(0.0, 0.01, 0.0);
        let rotations = super_fibonacci(20_000);
        let batch = adds_batch(&pts, &c, &rotations);
        for i in (0..rotations.len()).step_by(97) {
            let single = adds(
                &pts,
                &Isometry3::identity(),
                &rotation_about(&c, &rotations[i]),
            );
            assert_relative_eq!(batch[i], single, epsilon = 1e-6);
        }
        // Same values as the k-d tree path (small batches).
        let small = adds_batch(&pts, &c, &rotations[..50]);
        assert_eq!(&batch[..50], &small[..]);
    }

    #[test]
    fn mssd_batch_with_continuous_symmetry() {
        let c = Point3::new(0.0, 0.0, 0.0);
        let pts = cylinder(300, c);
        let syms = bop_symmetry_transforms(&[], &[(Vector3::z(), Vector3::zeros())], 0.05);
        let rotations: Vec<UnitQuaternion<f64>> = (0..50)
            .map(|i| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), i as f64 * 0.37))
            .chain(super_fibonacci(50))
            .collect();
        let b = mssd_batch(&pts, &syms, &c, &rotations);
        for (r, d) in rotations.iter().zip(&b) {
            let single = mssd(&pts, &syms, &Isometry3::identity(), &rotation_about(&c, r));
            assert_relative_eq!(*d, single, epsilon = 1e-6);
        }
    }

    #[test]
    fn adds_is_symmetry_blind_on_a_square() {
        // Four-fold symmetric point set: ADD-S vanishes at the quarter turn, ADD does not.
        let c = Point3::origin();
        let mut pts = Vec::new();
        for k in 0..4 {
            let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), k as f64 * FRAC_PI_2);
            for p in random_points(50, 7) {
                pts.push(c + r * p.coords);
            }
        }
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
        let est = rotation_about(&c, &q);
        assert!(adds(&pts, &Isometry3::identity(), &est) < 1e-12);
        assert!(add(&pts, &Isometry3::identity(), &est) > 0.01);
        assert!(adds_batch(&pts, &c, &[q])[0] < 1e-6);
        let axis = Unit::new_normalize(Vector3::new(1.0, 0.0, 0.0));
        let flip = UnitQuaternion::from_axis_angle(&axis, 1.0);
        assert!(adds_batch(&pts, &c, &[flip])[0] > 1e-3);
    }

    fn arb_pose() -> impl Strategy<Value = Isometry3<f64>> {
        (
            prop::array::uniform3(-0.5f64..0.5),
            prop::array::uniform3(-3.0f64..3.0),
        )
            .prop_map(|(t, r)| Isometry3::new(Vector3::from(t), Vector3::from(r)))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn prop_adds_le_add_and_nonnegative(
            gt in arb_pose(),
            est in arb_pose(),
            seed in 0u64..1000,
        ) {
            let pts = random_points(64, seed);
            let a = add(&pts, &gt, &est);
            let s = adds(&pts, &gt, &est);
            let s2 = adds_directed(&pts, &est, &gt);
            let m = mssd(&pts, &[], &gt, &est);
            prop_assert!(s >= 0.0 && s2 >= 0.0 && a >= 0.0 && m >= 0.0);
            prop_assert!(s <= a + 1e-12);
            prop_assert!(s2 <= a + 1e-12);
            // MSSD with {I} is the max point distance, ≥ the mean.
            prop_assert!(m + 1e-12 >= a);
            prop_assert!(rotation_error_rad(&gt, &est) >= 0.0);
            prop_assert!(rotation_error_rad(&gt, &est) <= PI + 1e-12);
        }

        #[test]
        fn prop_batches_equal_single(r in prop::array::uniform3(-3.0f64..3.0), seed in 0u64..1000) {
            let pts = random_points(100, seed);
            let c = Point3::new(0.0, 0.01, 0.02);
            let q = UnitQuaternion::from_scaled_axis(Vector3::from(r));
            let est = rotation_about(&c, &q);
            let id = Isometry3::identity();
            prop_assert!((add_batch(&pts, &c, &[q])[0] - add(&pts, &id, &est)).abs() < 1e-6);
            prop_assert!((adds_batch(&pts, &c, &[q])[0] - adds(&pts, &id, &est)).abs() < 1e-6);
            let m = mssd(&pts, &[], &id, &est);
            prop_assert!((mssd_batch(&pts, &[], &c, &[q])[0] - m).abs() < 1e-6);
        }
    }
}
