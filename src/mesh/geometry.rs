//! Shape quantities: area-weighted sampling, centroid, diameter, principal axes.

use super::Mesh;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use rand::{Rng, SeedableRng};
use std::collections::HashMap;

/// Deterministic surface samples of a mesh (or the points of a point cloud).
#[derive(Debug, Clone)]
pub struct SurfaceSamples {
    /// The sample positions.
    pub points: Vec<Point3<f64>>,
    /// Unit normal of the face each sample lies on (empty for point clouds).
    pub normals: Vec<Vector3<f64>>,
}

/// Principal axes of the sampled surface about its centroid.
#[derive(Debug, Clone)]
pub struct PrincipalAxes {
    /// Variances along the axes, ascending.
    pub variances: [f64; 3],
    /// Unit axes matching `variances`, forming a right-handed frame.
    pub axes: [Unit<Vector3<f64>>; 3],
}

impl Mesh {
    /// `n` area-weighted uniform samples of the surface, deterministic for a given `seed`.
    /// Point clouds return their points (subsampled without replacement when larger than `n`),
    /// so tessellation density never fakes or breaks a symmetry.
    pub fn sample_surface(&self, n: usize, seed: u64) -> SurfaceSamples {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        if self.is_point_cloud() {
            let mut pts = self.vertices.clone();
            if pts.len() > n {
                // Partial Fisher-Yates: a deterministic uniform subset.
                for i in 0..n {
                    let j = rng.random_range(i..pts.len());
                    pts.swap(i, j);
                }
                pts.truncate(n);
            }
            return SurfaceSamples {
                points: pts,
                normals: Vec::new(),
            };
        }
        let mut cumulative = Vec::with_capacity(self.faces.len());
        let mut total = 0.0;
        for f in &self.faces {
            let [a, b, c] = self.triangle(f);
            total += 0.5 * (b - a).cross(&(c - a)).norm();
            cumulative.push(total);
        }
        let mut points = Vec::with_capacity(n);
        let mut normals = Vec::with_capacity(n);
        for _ in 0..n {
            let u: f64 = rng.random::<f64>() * total;
            let idx = cumulative
                .partition_point(|&c| c < u)
                .min(self.faces.len() - 1);
            let [a, b, c] = self.triangle(&self.faces[idx]);
            let r1: f64 = rng.random::<f64>().sqrt();
            let r2: f64 = rng.random();
            let p = a.coords * (1.0 - r1) + b.coords * (r1 * (1.0 - r2)) + c.coords * (r1 * r2);
            points.push(Point3::from(p));
            normals.push(
                (b - a)
                    .cross(&(c - a))
                    .try_normalize(0.0)
                    .unwrap_or_else(Vector3::z),
            );
        }
        SurfaceSamples { points, normals }
    }

    /// True when every undirected edge is shared by exactly two faces (a closed surface).
    pub fn is_closed(&self) -> bool {
        if self.faces.is_empty() {
            return false;
        }
        let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.faces.len() * 2);
        for f in &self.faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        edges.values().all(|&c| c == 2)
    }

    /// Signed enclosed volume (meaningful for closed, consistently oriented meshes).
    pub fn signed_volume(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = self.triangle(f);
                a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
            })
            .sum()
    }

    /// The centroid the symmetry analysis works about: the volume centroid of a closed mesh,
    /// else the area-weighted surface centroid, else (point cloud) the mean point.
    /// Each is invariant under every symmetry of the object, so every symmetry axis passes through it.
    pub fn centroid(&self) -> (Point3<f64>, CentroidKind) {
        if self.is_point_cloud() {
            let sum: Vector3<f64> = self.vertices.iter().map(|v| v.coords).sum();
            return (
                Point3::from(sum / self.vertices.len() as f64),
                CentroidKind::PointMean,
            );
        }
        // Work relative to a vertex to keep the volume integral well conditioned.
        let o = self.vertices[0].coords;
        if self.is_closed() {
            let mut vol = 0.0;
            let mut moment = Vector3::zeros();
            for f in &self.faces {
                let [a, b, c] = self.triangle(f);
                let (a, b, c) = (a.coords - o, b.coords - o, c.coords - o);
                let v = a.dot(&b.cross(&c)) / 6.0;
                vol += v;
                moment += v * (a + b + c) / 4.0;
            }
            if vol.abs() > 1e-12 * self.bounding_box_diagonal().powi(3) {
                return (Point3::from(moment / vol + o), CentroidKind::Volume);
            }
        }
        let mut area = 0.0;
        let mut moment = Vector3::zeros();
        for f in &self.faces {
            let [a, b, c] = self.triangle(f);
            let w = 0.5 * (b - a).cross(&(c - a)).norm();
            area += w;
            moment += w * (a.coords + b.coords + c.coords - 3.0 * o) / 3.0;
        }
        (Point3::from(moment / area + o), CentroidKind::Surface)
    }

    /// Axis-aligned bounding box (min, max).
    pub fn bounding_box(&self) -> (Point3<f64>, Point3<f64>) {
        let mut lo = self.vertices[0];
        let mut hi = self.vertices[0];
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    /// Length of the bounding-box diagonal.
    pub fn bounding_box_diagonal(&self) -> f64 {
        let (lo, hi) = self.bounding_box();
        (hi - lo).norm()
    }

    /// The largest distance between two vertices (BOP's `diameter`).
    ///
    /// Exact pairs are searched among the vertices extreme along 2 × 512 directions, which holds
    /// both ends of the diameter for any practical mesh; cost O(n · 512) instead of O(n²).
    pub fn diameter(&self) -> f64 {
        let dirs = crate::so3::fibonacci_sphere(512);
        let mut extreme: Vec<usize> = Vec::with_capacity(dirs.len() * 2);
        for d in &dirs {
            let (mut imin, mut imax) = (0usize, 0usize);
            let (mut vmin, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY);
            for (i, v) in self.vertices.iter().enumerate() {
                let s = v.coords.dot(d);
                if s < vmin {
                    vmin = s;
                    imin = i;
                }
                if s > vmax {
                    vmax = s;
                    imax = i;
                }
            }
            extreme.push(imin);
            extreme.push(imax);
        }
        extreme.sort_unstable();
        extreme.dedup();
        let mut best = 0.0f64;
        for (k, &i) in extreme.iter().enumerate() {
            for &j in &extreme[k + 1..] {
                best = best.max((self.vertices[i] - self.vertices[j]).norm_squared());
            }
        }
        best.sqrt()
    }
}

/// Which centroid [`Mesh::centroid`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CentroidKind {
    /// Centroid of the enclosed volume (closed mesh).
    Volume,
    /// Area-weighted centroid of the surface (open mesh).
    Surface,
    /// Mean of the points (point cloud).
    PointMean,
}

impl SurfaceSamples {
    /// Principal axes of the samples about `center` (eigenvectors of the covariance).
    pub fn principal_axes(&self, center: &Point3<f64>) -> PrincipalAxes {
        let mut cov = Matrix3::zeros();
        for p in &self.points {
            let d = p - center;
            cov += d * d.transpose();
        }
        cov /= self.points.len().max(1) as f64;
        let eig = SymmetricEigen::new(cov);
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let col = |i: usize| {
            Vector3::new(
                eig.eigenvectors[(0, i)],
                eig.eigenvectors[(1, i)],
                eig.eigenvectors[(2, i)],
            )
        };
        let a0 = col(idx[0]);
        let a1 = col(idx[1]);
        let a2 = a0.cross(&a1);
        PrincipalAxes {
            variances: [
                eig.eigenvalues[idx[0]],
                eig.eigenvalues[idx[1]],
                eig.eigenvalues[idx[2]],
            ],
            axes: [
                Unit::new_normalize(a0),
                Unit::new_normalize(a1),
                Unit::new_normalize(a2),
            ],
        }
    }
}
