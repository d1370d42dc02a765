//! Local surface estimates from the target samples around a point (crate-internal): PCA normals
//! that vertex noise and point clouds do not destroy, and the surface noise as the scatter of the
//! samples about a fitted quadric (issue 9). Lengths are in units of the diameter.
//!
//! Entry points: [`pca_normals_at`] (one normal per query point over a ball of each given radius) and
//! [`quadric_noise`] (the median scatter over a subset of query points).

use crate::so3::kdtree::KdTree;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use rayon::prelude::*;

/// A neighbourhood holds at least this many points: where the ball is sparser (a coarse point
/// cloud) the nearest ones are taken instead.
const MIN_NEIGHBOURS: usize = 16;

/// The neighbours of `q`: every target point within `radius`, or the [`MIN_NEIGHBOURS`] nearest
/// when the ball holds fewer. Points closer than 1e-7 (a copy of `q` itself) are left out.
/// `target` holds the tree's points by id; `ball` is scratch space ([`ball_around`]).
fn neighbours(
    tree: &KdTree<3>,
    target: &[[f32; 3]],
    q: &Vector3<f32>,
    radius: f64,
    ball: &mut Vec<(f32, Vector3<f64>)>,
    out: &mut Vec<Vector3<f64>>,
) {
    ball_around(tree, q, radius, ball);
    neighbours_in(tree, target, q, ball, radius, out);
}

/// Every target point within `radius` of `q` but a copy of `q` itself, with its squared
/// distance, in the tree's visiting order.
fn ball_around(
    tree: &KdTree<3>,
    q: &Vector3<f32>,
    radius: f64,
    out: &mut Vec<(f32, Vector3<f64>)>,
) {
    out.clear();
    let pts = tree.points();
    let r2 = (radius * radius) as f32;
    tree.visit_within(&[q.x, q.y, q.z], r2, |pos, d2| {
        if d2 > 1e-14
            && let Some(p) = pts.get(pos)
        {
            out.push((d2, as_vec(p)));
        }
    });
}

fn as_vec(p: &[f32; 3]) -> Vector3<f64> {
    Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// [`neighbours`] within `radius` from `ball`, the ball of a radius at least as large: a
/// smaller ball's visit reaches the same points in the same order (the walk's bounds do not
/// depend on the radius), so the list is the one [`neighbours`] makes.
fn neighbours_in(
    tree: &KdTree<3>,
    target: &[[f32; 3]],
    q: &Vector3<f32>,
    ball: &[(f32, Vector3<f64>)],
    radius: f64,
    out: &mut Vec<Vector3<f64>>,
) {
    let r2 = (radius * radius) as f32;
    out.clear();
    out.extend(ball.iter().filter(|(d2, _)| *d2 <= r2).map(|(_, p)| *p));
    if out.len() < MIN_NEIGHBOURS {
        let mut near: Vec<(f32, u32)> = Vec::new();
        tree.nearest_n(&[q.x, q.y, q.z], MIN_NEIGHBOURS + 1, &mut near);
        out.clear();
        out.extend(
            near.iter()
                .filter(|(d2, _)| *d2 > 1e-14)
                .filter_map(|(_, id)| target.get(*id as usize))
                .map(as_vec),
        );
    }
}

/// Mean and the eigen-decomposition of the covariance of `pts` (`None` for fewer than 3).
fn local_frame(
    pts: &[Vector3<f64>],
) -> Option<(Vector3<f64>, nalgebra::SymmetricEigen<f64, nalgebra::U3>)> {
    if pts.len() < 3 {
        return None;
    }
    let mean = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let mut cov = Matrix3::<f64>::zeros();
    for p in pts {
        let d = p - mean;
        cov += d * d.transpose();
    }
    Some((mean, cov.symmetric_eigen()))
}

/// [`pca_normals_at`] over one radius.
#[cfg(test)]
pub(crate) fn pca_normals(
    tree: &KdTree<3>,
    target: &[[f32; 3]],
    queries: &[Vector3<f32>],
    radius: f64,
) -> Vec<Vector3<f32>> {
    let [normals] = pca_normals_at(tree, target, queries, [radius]);
    normals
}

/// The PCA normal of each query point over each of `radii` (units of d): the least-variance
/// direction of its neighbours within the radius. A surface of revolution keeps its normals
/// perpendicular to the motion under any such smoothing (the ball about a point is
/// mirror-symmetric about its meridian plane), while noise tilts them the less the more of the
/// surface the ball holds. A point with too few neighbours gets the zero vector (it never
/// counts as slipping). The tree is visited once per query point, at the largest radius, and
/// the smaller balls are filtered from it ([`neighbours_in`]): the same normals as one visit
/// per radius.
pub(crate) fn pca_normals_at<const K: usize>(
    tree: &KdTree<3>,
    target: &[[f32; 3]],
    queries: &[Vector3<f32>],
    radii: [f64; K],
) -> [Vec<Vector3<f32>>; K] {
    let widest = radii.iter().copied().fold(0.0, f64::max);
    let per_query: Vec<[Vector3<f32>; K]> = queries
        .par_iter()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(ball, buf), q| {
                ball_around(tree, q, widest, ball);
                radii.map(|r| {
                    neighbours_in(tree, target, q, ball, r, buf);
                    pca_normal(buf)
                })
            },
        )
        .collect();
    std::array::from_fn(|k| per_query.iter().map(|n| n[k]).collect())
}

/// The least-variance direction of `pts` (zero for fewer than 3).
fn pca_normal(pts: &[Vector3<f64>]) -> Vector3<f32> {
    local_frame(pts)
        .map(|(_, eig)| {
            let imin = eig.eigenvalues.imin();
            eig.eigenvectors.column(imin).into_owned().cast::<f32>()
        })
        .unwrap_or_else(Vector3::zeros)
}

/// Least-squares scatter (RMS residual, units of d) of `pts` about the quadric height field
/// z = a x² + b xy + c y² + d x + e y + f over their PCA frame; `None` when too few points.
fn quadric_scatter(pts: &[Vector3<f64>]) -> Option<f64> {
    if pts.len() < 10 {
        return None;
    }
    let (mean, eig) = local_frame(pts)?;
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let n = eig.eigenvectors.column(idx[0]).into_owned();
    let u = eig.eigenvectors.column(idx[2]).into_owned();
    let v = eig.eigenvectors.column(idx[1]).into_owned();
    // Scale the tangential coordinates to O(1) so the normal equations are well conditioned.
    let scale = pts
        .iter()
        .map(|p| (p - mean).norm())
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let mut ata = SMatrix::<f64, 6, 6>::zeros();
    let mut atz = SVector::<f64, 6>::zeros();
    let rows: Vec<(SVector<f64, 6>, f64)> = pts
        .iter()
        .map(|p| {
            let d = (p - mean) / scale;
            let (x, y, z) = (d.dot(&u), d.dot(&v), d.dot(&n));
            (SVector::<f64, 6>::from([x * x, x * y, y * y, x, y, 1.0]), z)
        })
        .collect();
    for (a, z) in &rows {
        ata += a * a.transpose();
        atz += a * *z;
    }
    let coef = ata.cholesky()?.solve(&atz);
    let ssr: f64 = rows.iter().map(|(a, z)| (a.dot(&coef) - z).powi(2)).sum();
    Some((ssr / (rows.len() - 6) as f64).sqrt() * scale)
}

/// Query points the surface noise is measured at.
const NOISE_QUERIES: usize = 1000;

/// The surface noise (units of d): the median, over up to [`NOISE_QUERIES`] of the query points,
/// of the scatter of the target samples within `radius` about their fitted quadric. A quadric
/// absorbs the curvature of a smooth surface, so a clean one gives ≈ 0 and a noisy one its noise
/// at scales below `radius` (vertex noise seen through the triangles, or a cloud's own noise);
/// edges, corners and thin walls are a minority of the neighbourhoods, which the median ignores.
/// 0 when too few neighbourhoods hold enough points.
pub(crate) fn quadric_noise(
    tree: &KdTree<3>,
    target: &[[f32; 3]],
    queries: &[Vector3<f32>],
    radius: f64,
) -> f64 {
    let step = (queries.len() / NOISE_QUERIES).max(1);
    let picked: Vec<&Vector3<f32>> = queries.iter().step_by(step).collect();
    let mut scatter: Vec<f64> = picked
        .par_iter()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(ball, buf), q| {
                neighbours(tree, target, q, radius, ball, buf);
                quadric_scatter(buf)
            },
        )
        .flatten()
        .collect();
    if scatter.len() < 10 {
        return 0.0;
    }
    scatter.sort_by(f64::total_cmp);
    scatter[scatter.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree_of(pts: &[Vector3<f32>]) -> (KdTree<3>, Vec<[f32; 3]>) {
        let target: Vec<[f32; 3]> = pts.iter().map(|p| [p.x, p.y, p.z]).collect();
        let tree = KdTree::new(
            target
                .iter()
                .enumerate()
                .map(|(i, p)| (i as u32, *p))
                .collect(),
        );
        (tree, target)
    }

    /// Points on the sphere of radius 0.5 (a Fibonacci lattice), pushed radially by `noise(i)`.
    fn sphere(n: usize, noise: impl Fn(usize) -> f32) -> Vec<Vector3<f32>> {
        crate::so3::fibonacci_sphere(n)
            .into_iter()
            .enumerate()
            .map(|(i, d)| d.cast::<f32>() * (0.5 + noise(i)))
            .collect()
    }

    #[test]
    fn pca_normals_of_a_sphere_are_radial() {
        let pts = sphere(20_000, |_| 0.0);
        let (tree, target) = tree_of(&pts);
        let normals = pca_normals(&tree, &target, &pts[..200], 0.03);
        for (p, n) in pts.iter().zip(&normals) {
            let cos = (n.dot(p) / p.norm()).abs();
            assert!(cos > 0.9995, "cos {cos}");
        }
    }

    /// Filtered from the widest ball, each radius's neighbours are those of its own visit,
    /// in the same order: the normals are bit-identical, the sparse ones (the nearest-16
    /// fallback) included.
    #[test]
    fn normals_from_the_widest_ball_are_those_of_one_visit_per_radius() {
        let pts = sphere(5_000, |i| 0.002 * ((i * 7919) % 5) as f32);
        let (tree, target) = tree_of(&pts);
        let radii = [0.01, 0.04, 0.08];
        let at = pca_normals_at(&tree, &target, &pts[..300], radii);
        let (mut ball, mut buf) = (Vec::new(), Vec::new());
        for (k, &r) in radii.iter().enumerate() {
            let one_by_one: Vec<Vector3<f32>> = pts[..300]
                .iter()
                .map(|q| {
                    neighbours(&tree, &target, q, r, &mut ball, &mut buf);
                    pca_normal(&buf)
                })
                .collect();
            assert_eq!(at[k], one_by_one, "radius {r}");
        }
    }

    #[test]
    fn quadric_noise_is_zero_on_a_clean_sphere_and_tracks_the_noise() {
        let clean = sphere(20_000, |_| 0.0);
        let (tree, target) = tree_of(&clean);
        let n0 = quadric_noise(&tree, &target, &clean, 0.03);
        assert!(n0 < 1e-4, "clean {n0}");
        // Deterministic ±0.004 "noise" (a hash of the index): RMS 0.004.
        let noisy = sphere(20_000, |i| {
            if (i * 2_654_435_761) % 7 < 3 {
                0.004
            } else {
                -0.004
            }
        });
        let (tree, target) = tree_of(&noisy);
        let n1 = quadric_noise(&tree, &target, &noisy, 0.03);
        assert!((0.003..0.005).contains(&n1), "noisy {n1}");
    }
}
