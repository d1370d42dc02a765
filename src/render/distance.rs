//! Exact point–triangle distance (Ericson, *Real-Time Collision Detection*, §5.1.5), used to check
//! that rendered depth lies on the posed mesh.

use nalgebra::{Point3, Vector3};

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
    let ab: Vector3<f64> = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        // Degenerate (zero-area) triangle: fall back to the nearest corner.
        return [*a, *b, *c]
            .into_iter()
            .min_by(|x, y| (x - p).norm_squared().total_cmp(&(y - p).norm_squared()))
            .unwrap_or(*a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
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
}
