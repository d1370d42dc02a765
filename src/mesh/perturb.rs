//! Perturbed copies of a mesh, the ways users' meshes differ from a clean CAD model (issue 9):
//! another pose, unit or tessellation, surface noise, a point cloud instead of faces. Every
//! function is deterministic for its seed; lengths are in the mesh's own unit.
//!
//! Entry points:
//! - [`random_pose`], [`posed`]: a uniformly random rigid motion, and the mesh moved by it.
//! - [`subdivided`]: every triangle split in four at its edge midpoints (the same surface).
//! - [`with_vertex_noise`]: isotropic Gaussian noise on every vertex (coincident vertices move
//!   together, so the surface does not crack at seams).
//! - [`point_cloud`]: `n` area-uniform surface samples, no faces, with optional Gaussian noise.
//! - [`scaled`]: the coordinates multiplied by a factor (a change of unit).
//! - [`decimated`]: vertex clustering on a uniform grid, the cell size chosen for a face budget.
//! - [`Perturbation`]: one of the above as a value ([`Perturbation::apply`]), for suites that
//!   run a list of variants over a collection (`examples/perturbation_suite.rs`, `tests/it/perturb.rs`).

use super::Mesh;
use crate::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::collections::HashMap;

/// A standard normal variate (Box–Muller; `rand` itself has no normal distribution).
fn normal(rng: &mut Pcg64Mcg) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]: ln is finite
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A vector of three independent normal variates with standard deviation `sigma`.
fn normal3(rng: &mut Pcg64Mcg, sigma: f64) -> Vector3<f64> {
    Vector3::new(normal(rng), normal(rng), normal(rng)) * sigma
}

/// A rigid motion with a uniformly random rotation (a normalised 4-D Gaussian quaternion) and a
/// translation uniform in the cube [−`max_translation`, `max_translation`]³.
pub fn random_pose(seed: u64, max_translation: f64) -> Isometry3<f64> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let q = nalgebra::Quaternion::new(
        normal(&mut rng),
        normal(&mut rng),
        normal(&mut rng),
        normal(&mut rng),
    );
    let rotation = UnitQuaternion::from_quaternion(q);
    let mut t = || (2.0 * rng.random::<f64>() - 1.0) * max_translation;
    Isometry3::from_parts(Translation3::new(t(), t(), t()), rotation)
}

/// The mesh moved by [`random_pose`]`(seed, max_translation)`, and that pose.
pub fn posed(mesh: &Mesh, seed: u64, max_translation: f64) -> Result<(Mesh, Isometry3<f64>)> {
    let pose = random_pose(seed, max_translation);
    Ok((mesh.transformed(&pose)?, pose))
}

/// Every triangle split into four at its edge midpoints (no smoothing: the surface is unchanged,
/// only its tessellation is finer). Each edge's midpoint is shared by the faces on both sides.
pub fn subdivided(mesh: &Mesh) -> Mesh {
    let mut vertices = mesh.vertices.clone();
    let mut midpoint: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.faces.len() * 2);
    let mut mid = |a: u32, b: u32, vertices: &mut Vec<Point3<f64>>| -> u32 {
        *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let p = nalgebra::center(&vertices[a as usize], &vertices[b as usize]);
            vertices.push(p);
            (vertices.len() - 1) as u32
        })
    };
    let mut faces = Vec::with_capacity(mesh.faces.len() * 4);
    for &[a, b, c] in &mesh.faces {
        let (ab, bc, ca) = (
            mid(a, b, &mut vertices),
            mid(b, c, &mut vertices),
            mid(c, a, &mut vertices),
        );
        faces.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Mesh::from_parts(mesh.source.clone(), vertices, faces)
}

/// Every vertex moved by isotropic Gaussian noise of standard deviation `sigma` per coordinate.
/// Vertices at the same position (the seams of a mesh with per-face normals or texture
/// coordinates) get the same displacement, so the surface stays closed. Normals are dropped
/// (they no longer match the surface). An error for a negative or non-finite `sigma`.
pub fn with_vertex_noise(mesh: &Mesh, sigma: f64, seed: u64) -> Result<Mesh> {
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(Error::InvalidOption(format!(
            "vertex noise σ must be finite and ≥ 0, not {sigma}"
        )));
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut shift: HashMap<[u64; 3], Vector3<f64>> = HashMap::with_capacity(mesh.vertices.len());
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| {
            let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
            v + *shift.entry(key).or_insert_with(|| normal3(&mut rng, sigma))
        })
        .collect();
    mesh.with_vertices(vertices)
}

/// A point cloud of `n` area-uniform samples of the surface (no faces), each moved by isotropic
/// Gaussian noise of standard deviation `sigma` (0 for exact surface samples). An error for a
/// point cloud (it has no surface to sample) or `n` = 0.
pub fn point_cloud(mesh: &Mesh, n: usize, sigma: f64, seed: u64) -> Result<Mesh> {
    if mesh.is_point_cloud() || n == 0 {
        return Err(Error::InvalidOption(format!(
            "{}: a point cloud needs a mesh with faces and n > 0 (n = {n}, {} faces)",
            mesh.source.display(),
            mesh.faces.len()
        )));
    }
    let samples = mesh.sample_surface(n, seed);
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x006e_6f69_7365);
    let vertices = samples
        .points
        .iter()
        .map(|p| {
            if sigma > 0.0 {
                p + normal3(&mut rng, sigma)
            } else {
                *p
            }
        })
        .collect();
    Ok(Mesh::from_parts(mesh.source.clone(), vertices, Vec::new()))
}

/// The mesh with every coordinate multiplied by `factor` (a change of unit; normals kept). An
/// error for a factor that is not finite and positive, or that takes a coordinate past
/// [`MAX_COORDINATE`](super::MAX_COORDINATE).
pub fn scaled(mesh: &Mesh, factor: f64) -> Result<Mesh> {
    if !(factor.is_finite() && factor > 0.0) {
        return Err(Error::InvalidOption(format!(
            "a scale factor must be finite and > 0, not {factor}"
        )));
    }
    let mut out = mesh.clone();
    for v in out.vertices.iter_mut() {
        v.coords *= factor;
    }
    out.validate()?;
    Ok(out)
}

/// Vertex clustering (Rossignac & Borrel; representatives after Lindstrom): the vertices are
/// merged per cell of a uniform grid whose cell size is chosen (by bisection) so that at most
/// `target_faces` distinct non-degenerate triangles remain (faces that land on one cluster
/// triple are all kept, so a wall thinner than a cell keeps both its sides and a closed mesh
/// stays closed). Each cell's representative minimises the area-weighted squared distances to
/// the planes of its faces (so edges and corners survive), falling back to the mean of its
/// vertices along directions the planes leave free.
/// An error for a point cloud or `target_faces` = 0; a mesh already within the budget is
/// returned unchanged.
pub fn decimated(mesh: &Mesh, target_faces: usize) -> Result<Mesh> {
    if mesh.is_point_cloud() || target_faces == 0 {
        return Err(Error::InvalidOption(format!(
            "{}: decimation needs a mesh with faces and a face budget > 0",
            mesh.source.display()
        )));
    }
    if mesh.faces.len() <= target_faces {
        return Ok(mesh.clone());
    }
    let diag = mesh.bounding_box_diagonal();
    // Cell sizes from 1e-5 to 1 diagonal: the face count falls as the cells grow.
    let (mut lo, mut hi) = (diag * 1e-5, diag);
    let (mut best, _) = cluster(mesh, hi);
    for _ in 0..40 {
        let h = (lo * hi).sqrt();
        let (m, distinct) = cluster(mesh, h);
        if distinct <= target_faces {
            hi = h;
            best = m;
        } else {
            lo = h;
        }
        if hi / lo < 1.01 {
            break;
        }
    }
    // A budget too small for any surface leaves nothing valid to return.
    best.validate()?;
    Ok(best)
}

/// One vertex-clustering pass with cell size `h` (see [`decimated`]): the mesh, and its number
/// of distinct faces (cluster triples).
fn cluster(mesh: &Mesh, h: f64) -> (Mesh, usize) {
    let (origin, _) = mesh.bounding_box();
    let cell_of = |p: &Point3<f64>| {
        let c = (p - origin) / h;
        [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
    };
    let mut cell_id: HashMap<[i64; 3], u32> = HashMap::new();
    let mut id_of_vertex = Vec::with_capacity(mesh.vertices.len());
    for v in &mesh.vertices {
        let next = cell_id.len() as u32;
        id_of_vertex.push(*cell_id.entry(cell_of(v)).or_insert(next));
    }
    let n = cell_id.len();
    // Per cluster: vertex sum and count, and the plane quadric A x = b of its faces.
    let mut sum = vec![Vector3::zeros(); n];
    let mut count = vec![0usize; n];
    let mut a = vec![Matrix3::zeros(); n];
    let mut b = vec![Vector3::zeros(); n];
    for (v, &c) in mesh.vertices.iter().zip(&id_of_vertex) {
        sum[c as usize] += v.coords;
        count[c as usize] += 1;
    }
    for f in &mesh.faces {
        let [p, q, r] = mesh.triangle(f);
        let cross = (q - p).cross(&(r - p));
        let area = 0.5 * cross.norm();
        let Some(nrm) = cross.try_normalize(0.0) else {
            continue;
        };
        let (nn, off) = (
            nrm * nrm.transpose() * area,
            nrm * (nrm.dot(&p.coords) * area),
        );
        for &i in f {
            let c = id_of_vertex[i as usize] as usize;
            a[c] += nn;
            b[c] += off;
        }
    }
    let vertices: Vec<Point3<f64>> = (0..n)
        .map(|c| {
            let mean = sum[c] / count[c].max(1) as f64;
            Point3::from(plane_fit_point(&a[c], &b[c], &mean, h))
        })
        .collect();
    // Every face that keeps three clusters is kept, repeats too: the clustered faces are the
    // image of the original surface, closed wherever it was closed (the two sides of a wall
    // thinner than a cell stay two faces of opposite orientation). Keeping one face per cluster
    // triple left such a wall a one-sided sheet, the surface open, and the volume centroid lost
    // (T-LESS obj 27 decimated to 25 % moved its centre by 0.5 mm); cancelling the two sides
    // instead can erase a thin part altogether. The budget counts distinct triples, as before.
    let faces: Vec<[u32; 3]> = mesh
        .faces
        .iter()
        .map(|f| f.map(|i| id_of_vertex[i as usize]))
        .filter(|g| g[0] != g[1] && g[1] != g[2] && g[0] != g[2])
        .collect();
    let distinct = faces
        .iter()
        .map(|g| {
            let mut key = *g;
            key.sort_unstable();
            key
        })
        .collect::<std::collections::HashSet<_>>()
        .len();
    (
        Mesh::from_parts(mesh.source.clone(), vertices, faces),
        distinct,
    )
}

/// The point minimising xᵀA x − 2 bᵀx (the planes' squared distances) nearest `mean`: a
/// pseudo-inverse that leaves directions with little plane support at the mean, kept within
/// one cell size `h` of the mean.
fn plane_fit_point(
    a: &Matrix3<f64>,
    b: &Vector3<f64>,
    mean: &Vector3<f64>,
    h: f64,
) -> Vector3<f64> {
    let eig = a.symmetric_eigen();
    let top = eig.eigenvalues.amax();
    if !(top.is_finite() && top > 0.0) {
        return *mean;
    }
    let r = b - a * mean;
    let mut x = *mean;
    for k in 0..3 {
        let lambda = eig.eigenvalues[k];
        if lambda > 1e-3 * top {
            let e = eig.eigenvectors.column(k);
            x += e * (e.dot(&r) / lambda);
        }
    }
    let step = x - mean;
    if step.norm() > h {
        mean + step * (h / step.norm())
    } else {
        x
    }
}

/// One perturbation as a value: what [`Perturbation::apply`] does to a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Perturbation {
    /// A random rigid pose (translation up to one diameter).
    Pose,
    /// 1-to-4 subdivision, then a random pose.
    SubdividedPosed,
    /// Gaussian vertex noise, standard deviation in the mesh unit.
    VertexNoise(f64),
    /// A point cloud of this many points with this noise (mesh unit).
    Cloud(usize, f64),
    /// The coordinates multiplied by this factor.
    Scale(f64),
    /// Decimated to this share of the faces.
    DecimateShare(f64),
    /// Decimated to this many faces.
    DecimateFaces(usize),
}

impl Perturbation {
    /// A short name for tables (lengths as the mesh unit's numbers).
    pub fn name(&self) -> String {
        match *self {
            Perturbation::Pose => "random pose".into(),
            Perturbation::SubdividedPosed => "subdivided + pose".into(),
            Perturbation::VertexNoise(s) => format!("vertex noise {s}"),
            Perturbation::Cloud(n, s) if s > 0.0 => format!("cloud {n} + noise {s}"),
            Perturbation::Cloud(n, _) => format!("cloud {n}"),
            Perturbation::Scale(f) => format!("scale x{f}"),
            Perturbation::DecimateShare(s) => format!("decimated to {s} of the faces"),
            Perturbation::DecimateFaces(n) => format!("decimated to {n} faces"),
        }
    }

    /// The perturbed mesh and the rigid motion it underwent (identity unless posed), so that a
    /// reference annotation can be moved with it ([`crate::bop::ObjectInfo::transformed`]).
    pub fn apply(&self, mesh: &Mesh, seed: u64) -> Result<(Mesh, Isometry3<f64>)> {
        let id = Isometry3::identity();
        Ok(match *self {
            Perturbation::Pose => posed(mesh, seed, mesh.bounding_box_diagonal())?,
            Perturbation::SubdividedPosed => {
                posed(&subdivided(mesh), seed, mesh.bounding_box_diagonal())?
            }
            Perturbation::VertexNoise(s) => (with_vertex_noise(mesh, s, seed)?, id),
            Perturbation::Cloud(n, s) => (point_cloud(mesh, n, s, seed)?, id),
            Perturbation::Scale(f) => (scaled(mesh, f)?, id),
            Perturbation::DecimateShare(s) => {
                let target = ((mesh.faces.len() as f64 * s).round() as usize).max(1);
                (decimated(mesh, target)?, id)
            }
            Perturbation::DecimateFaces(n) => (decimated(mesh, n)?, id),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn random_pose_is_deterministic_and_rigid() {
        let (a, b) = (random_pose(3, 10.0), random_pose(3, 10.0));
        assert_eq!(a, b);
        assert_ne!(a, random_pose(4, 10.0));
        assert!(a.translation.vector.amax() <= 10.0);
        let m = shapes::cuboid(3.0, 2.0, 1.0, 2);
        let (p, pose) = posed(&m, 3, 10.0).unwrap();
        let d = |m: &Mesh| (m.vertices[0] - m.vertices[5]).norm();
        assert!((d(&m) - d(&p)).abs() < 1e-12);
        assert!((pose * m.vertices[5] - p.vertices[5]).norm() < 1e-12);
    }

    #[test]
    fn subdivision_keeps_the_surface_and_quadruples_the_faces() {
        let m = shapes::pyramid(5, 2.0, 3.0);
        let s = subdivided(&m);
        assert_eq!(s.faces.len(), 4 * m.faces.len());
        assert!((s.surface_area() - m.surface_area()).abs() < 1e-9 * m.surface_area());
        // Shared edges share their midpoint: V' = V + E (closed mesh: E = 3F/2).
        assert_eq!(s.vertices.len(), m.vertices.len() + 3 * m.faces.len() / 2);
        assert!(s.is_closed());
        s.validate().expect("valid");
    }

    #[test]
    fn vertex_noise_has_the_requested_spread_and_moves_coincident_vertices_together() {
        let mut m = subdivided(&subdivided(&shapes::cuboid(10.0, 10.0, 10.0, 8)));
        // A seam: a copy of vertex 0 used by nothing.
        m.vertices.push(m.vertices[0]);
        let n = with_vertex_noise(&m, 0.1, 9).unwrap();
        assert_eq!(n, with_vertex_noise(&m, 0.1, 9).unwrap());
        let last = n.vertices.len() - 1;
        assert_eq!(n.vertices[0], n.vertices[last]);
        let d: Vec<f64> = m
            .vertices
            .iter()
            .zip(&n.vertices)
            .flat_map(|(a, b)| (b - a).iter().copied().collect::<Vec<_>>())
            .collect();
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        assert!((rms - 0.1).abs() < 0.01, "rms {rms}");
    }

    #[test]
    fn point_cloud_samples_the_surface_and_refuses_a_cloud() {
        // The cube |x|∞ = 2 (cuboid takes half-extents).
        let m = shapes::cuboid(2.0, 2.0, 2.0, 4);
        let c = point_cloud(&m, 1000, 0.0, 1).expect("cloud");
        assert!(c.is_point_cloud());
        assert_eq!(c.vertices.len(), 1000);
        // Every exact sample lies on a face of the cube.
        assert!(
            c.vertices
                .iter()
                .all(|p| (p.coords.amax() - 2.0).abs() < 1e-9)
        );
        let noisy = point_cloud(&m, 1000, 0.05, 1).expect("cloud");
        assert!(
            noisy
                .vertices
                .iter()
                .any(|p| (p.coords.amax() - 2.0).abs() > 1e-3)
        );
        assert!(point_cloud(&c, 10, 0.0, 1).is_err());
        assert!(point_cloud(&m, 0, 0.0, 1).is_err());
    }

    #[test]
    fn decimation_meets_the_budget_and_keeps_the_shape() {
        // A 20 × 12 × 8 box (cuboid takes half-extents).
        let m = subdivided(&subdivided(&subdivided(&shapes::cuboid(10.0, 6.0, 4.0, 6))));
        let d = decimated(&m, m.faces.len() / 4).expect("decimated");
        assert!(d.faces.len() <= m.faces.len() / 4, "{}", d.faces.len());
        assert!(d.faces.len() >= m.faces.len() / 20, "{}", d.faces.len());
        d.validate().expect("valid");
        // Corners survive the plane-fit representatives: the box keeps its extent.
        let (lo, hi) = d.bounding_box();
        assert!(((hi - lo) - Vector3::new(20.0, 12.0, 8.0)).amax() < 0.05);
        assert!((d.surface_area() - m.surface_area()).abs() < 0.05 * m.surface_area());
        assert!(decimated(&m, 0).is_err());
        assert_eq!(decimated(&m, usize::MAX).expect("unchanged"), m);
    }

    /// A wall thinner than the clustering cell: its two sides collapse onto the same clusters.
    /// Keeping one face per cluster triple, whatever its orientation, left a one-sided sheet,
    /// so the decimated copy was open and lost its volume centroid (T-LESS obj 27's moved by
    /// 0.5 mm).
    #[test]
    fn decimating_a_thin_plate_keeps_it_closed() {
        let plate = subdivided(&subdivided(&shapes::cuboid(10.0, 6.0, 0.4, 6)));
        assert!(plate.is_closed());
        let d = decimated(&plate, plate.faces.len() / 8).expect("decimated");
        assert!(d.faces.len() <= plate.faces.len() / 4);
        assert!(d.is_closed());
    }

    #[test]
    fn scaling_is_a_change_of_unit() {
        let m = shapes::pyramid(4, 1.0, 1.0);
        let s = scaled(&m, 25.4).unwrap();
        assert!((s.diameter() - 25.4 * m.diameter()).abs() < 1e-9);
        assert_eq!(s.faces, m.faces);
    }
}
