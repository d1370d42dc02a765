//! Exact point–triangle distance (parry3d's projection, degenerate triangles included), used to
//! check that rendered depth lies on the posed mesh.

use nalgebra::Point3;
use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Triangle;

/// The point of triangle `(a, b, c)` closest to `p`.
///
/// ```
/// use gpsym::render::closest_point_on_triangle;
/// use nalgebra::Point3;
/// let (a, b, c) = (Point3::origin(), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0));
/// let q = closest_point_on_triangle(&Point3::new(0.2, 0.2, 5.0), &a, &b, &c);
/// approx::assert_relative_eq!(q, Point3::new(0.2, 0.2, 0.0));
/// ```
pub fn closest_point_on_triangle(
    p: &Point3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
) -> Point3<f64> {
    let v = |q: &Point3<f64>| Vector::new(q.x, q.y, q.z);
    // Solid: a point in the triangle's plane and inside it projects onto itself. parry3d
    // projects a degenerate (collinear) triangle onto its longest edge.
    let q = Triangle::new(v(a), v(b), v(c))
        .project_local_point(v(p), true)
        .point;
    Point3::new(q.x, q.y, q.z)
}

/// Distance from `p` to triangle `(a, b, c)`.
pub fn point_triangle_distance(
    p: &Point3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
) -> f64 {
    (closest_point_on_triangle(p, a, b, c) - p).norm()
}

/// For every `stride`-th pixel of `mask` with depth > 0: the distance (mm) from its back-projected
/// point (`x = (u − c_x) z / f_x`, no half-pixel offset) to the nearest of `triangles`
/// (camera frame, mm). Brute force over the triangles, in parallel over the pixels; for tests and
/// data checks.
pub fn surface_distances_mm(
    depth_mm: &[f32],
    mask: &[bool],
    camera: &super::Camera,
    triangles: &[[Point3<f64>; 3]],
    stride: usize,
) -> Vec<f64> {
    use rayon::prelude::*;
    let w = camera.width.max(1);
    let pixels: Vec<usize> = (0..depth_mm.len().min(mask.len()))
        .filter(|&k| mask[k] && depth_mm[k] > 0.0)
        .step_by(stride.max(1))
        .collect();
    pixels
        .par_iter()
        .map(|&k| {
            let (u, v) = ((k % w) as f64, (k / w) as f64);
            let p = Point3::from(camera.back_project(u, v, depth_mm[k] as f64));
            triangles
                .iter()
                .map(|[a, b, c]| point_triangle_distance(&p, a, b, c))
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    proptest! {
        /// The closest point is no farther than any point of the triangle sampled by barycentrics.
        #[test]
        fn closest_point_beats_every_sampled_triangle_point(
            p in prop::array::uniform3(-2.0f64..2.0),
            v in prop::array::uniform9(-1.0f64..1.0),
            s in 0.0f64..1.0, t in 0.0f64..1.0,
        ) {
            let (a, b, c) = (
                Point3::new(v[0], v[1], v[2]),
                Point3::new(v[3], v[4], v[5]),
                Point3::new(v[6], v[7], v[8]),
            );
            let p = Point3::new(p[0], p[1], p[2]);
            let (s, t) = if s + t > 1.0 { (1.0 - s, 1.0 - t) } else { (s, t) };
            let q = a + (b - a) * s + (c - a) * t;
            let d = point_triangle_distance(&p, &a, &b, &c);
            prop_assert!(d <= (q - p).norm() + 1e-9);
        }
    }

    #[test]
    fn distance_to_edge_and_corner_regions() {
        let (a, b, c) = (
            Point3::origin(),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        );
        assert_relative_eq!(
            point_triangle_distance(&Point3::new(0.5, -1.0, 0.0), &a, &b, &c),
            1.0
        );
        assert_relative_eq!(
            point_triangle_distance(&Point3::new(-3.0, -4.0, 0.0), &a, &b, &c),
            5.0
        );
    }

    /// The hand-written projection this replaced returned NaN for a triangle with two equal
    /// corners (0/0 on its zero-length edge): the distance is the one to the remaining edge.
    #[test]
    fn triangle_with_two_equal_corners_is_its_edge() {
        let (a, c) = (Point3::origin(), Point3::new(2.0, 0.0, 0.0));
        let p = Point3::new(1.0, 1.0, 0.0);
        assert_relative_eq!(
            point_triangle_distance(&p, &a, &a, &c),
            1.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            closest_point_on_triangle(&p, &a, &a, &c),
            Point3::new(1.0, 0.0, 0.0),
            epsilon = 1e-12
        );
    }
}
