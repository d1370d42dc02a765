//! Shape quantities: area-weighted sampling, centroid, diameter, principal axes.
//!
//! The exact geometry is parry3d's (in its f64 build, like the meshes): the convex hull behind
//! the diameter, the half-edge topology behind closedness, the mass properties behind the
//! volume centroid.

use super::Mesh;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use parry3d_f64::mass_properties::MassProperties;
use parry3d_f64::math::Vector as ParryVector;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use parry3d_f64::transformation::try_convex_hull;
use rand::{Rng, SeedableRng};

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
        self.sample_surface_weighted(n, seed, None)
    }

    /// [`Self::sample_surface`] with the faces drawn in proportion to `face_weights` (one
    /// non-negative weight per face; `None`, or a slice of another length, or weights that sum
    /// to zero: the faces' own areas). The samples still lie on the faces as they are.
    pub fn sample_surface_weighted(
        &self,
        n: usize,
        seed: u64,
        face_weights: Option<&[f64]>,
    ) -> SurfaceSamples {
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
        let areas;
        let weights = match face_weights
            .filter(|w| w.len() == self.faces.len() && w.iter().all(|x| x.is_finite() && *x >= 0.0))
            .filter(|w| w.iter().sum::<f64>() > 0.0)
        {
            Some(w) => w,
            None => {
                areas = self.face_areas();
                &areas
            }
        };
        let mut cumulative = Vec::with_capacity(self.faces.len());
        let mut total = 0.0;
        for w in weights {
            total += w;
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

    /// The area of each face, in face order (empty for a point cloud).
    pub fn face_areas(&self) -> Vec<f64> {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = self.triangle(f);
                triangle_area(&a.coords, &b.coords, &c.coords)
            })
            .collect()
    }

    /// The face areas of a copy of the mesh smoothed by `iterations` passes of Taubin's λ|μ
    /// filter (λ = 0.5, μ = −0.53, the umbrella operator over the faces' edges; Taubin 1995):
    /// the areas the surface had before vertex noise crumpled it. Noise of σ on faces of size
    /// L inflates their area by about (σ/L)², so on a noisy mesh its finely tessellated parts
    /// (fillets, small features) take a multiple of their true share of area-weighted samples;
    /// these areas give them back their share. The vertices move in every direction, since
    /// noise folds small faces within the surface too (moving along the normals only kept
    /// T-LESS obj 24's tabs crumpled at 0.3 mm); the price is some drift of large faces with few
    /// neighbours, such as a rectangle's boundary. The mesh itself is not changed. Empty for a
    /// point cloud.
    pub fn smoothed_face_areas(&self, iterations: usize) -> Vec<f64> {
        if self.is_point_cloud() {
            return Vec::new();
        }
        let n = self.vertices.len();
        // Each undirected edge once, as a vertex's neighbour list (CSR).
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * self.faces.len());
        for f in &self.faces {
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                if a != b {
                    edges.push((a.min(b), a.max(b)));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut start = vec![0usize; n + 1];
        for &(a, b) in &edges {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut nbr = vec![0u32; 2 * edges.len()];
        for &(a, b) in &edges {
            nbr[fill[a as usize]] = b;
            fill[a as usize] += 1;
            nbr[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
        let mut pos: Vec<Vector3<f64>> = self.vertices.iter().map(|p| p.coords).collect();
        let mut next = pos.clone();
        for _ in 0..iterations {
            for factor in [0.5, -0.53] {
                for (i, out) in next.iter_mut().enumerate() {
                    let ns = &nbr[start[i]..start[i + 1]];
                    *out = if ns.is_empty() {
                        pos[i]
                    } else {
                        let mean = ns.iter().map(|&j| pos[j as usize]).sum::<Vector3<f64>>()
                            / ns.len() as f64;
                        pos[i] + factor * (mean - pos[i])
                    };
                }
                std::mem::swap(&mut pos, &mut next);
            }
        }
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| pos[i as usize]);
                triangle_area(&a, &b, &c)
            })
            .collect()
    }

    /// True when the surface is closed: every edge shared by exactly two consistently oriented
    /// faces (parry3d's half-edge topology) as the faces index the vertices or, failing that,
    /// every edge crossed as often in each direction (the surface's boundary as a 2-chain is
    /// zero) after merging vertices at identical positions (a textured mesh duplicates them
    /// along its UV seams) and dropping the triangles that degenerate. The second test accepts
    /// pinched surfaces, whose edges four faces share: a simplified mesh whose clusters meet at
    /// an edge or a vertex, or a welded one (YCB-V's tomato soup can has two vertices at one
    /// position). They still bound a solid, and its volume centroid is exact.
    pub fn is_closed(&self) -> bool {
        self.closed_surface().is_some()
    }

    /// The mesh as parry3d builds it when it is closed ([`Mesh::is_closed`]).
    fn closed_surface(&self) -> Option<TriMesh> {
        if self.faces.is_empty() {
            return None;
        }
        let build = |flags: TriMeshFlags| {
            TriMesh::with_flags(to_parry_points(&self.vertices), self.faces.clone(), flags).ok()
        };
        // A non-manifold or inconsistently oriented mesh has no topology; a border half-edge
        // has no twin.
        let manifold = || {
            build(TriMeshFlags::HALF_EDGE_TOPOLOGY).filter(|mesh| {
                mesh.topology()
                    .is_some_and(|t| t.half_edges.iter().all(|h| h.twin != u32::MAX))
            })
        };
        // A closed manifold after welding passes this too (each edge once in each direction),
        // so no half-edge test of the welded mesh is needed; the divergence theorem behind the
        // volume centroid needs no more than a zero boundary.
        let welded_cycle = || {
            build(
                TriMeshFlags::MERGE_DUPLICATE_VERTICES | TriMeshFlags::DELETE_DEGENERATE_TRIANGLES,
            )
            .filter(|mesh| has_no_boundary(mesh.indices()))
        };
        manifold().or_else(welded_cycle)
    }

    /// The volume, centroid and inertia of the enclosed solid (unit density), from parry3d's
    /// exact mass properties; `None` unless the mesh is closed ([`Mesh::is_closed`]) and
    /// encloses a volume.
    pub fn volume_properties(&self) -> Option<VolumeProperties> {
        let surface = self.closed_surface()?;
        // Relative to a vertex: the volume integral stays well conditioned far from the origin.
        let o = self.vertices[0].coords;
        let shifted: Vec<ParryVector> = surface
            .vertices()
            .iter()
            .map(|v| ParryVector::new(v.x - o.x, v.y - o.y, v.z - o.z))
            .collect();
        let mass = MassProperties::from_trimesh(1.0, &shifted, surface.indices());
        let volume = mass.mass();
        if !(volume.is_finite() && volume > 1e-12 * self.bounding_box_diagonal().powi(3)) {
            return None;
        }
        let c = mass.local_com;
        let frame = mass.principal_inertia_local_frame;
        let axis = |v: ParryVector| Unit::new_normalize(Vector3::new(v.x, v.y, v.z));
        let inertia = mass.principal_inertia();
        Some(VolumeProperties {
            volume,
            centroid: Point3::new(c.x, c.y, c.z) + o,
            principal_inertia: [inertia.x, inertia.y, inertia.z],
            principal_axes: [
                axis(frame * ParryVector::X),
                axis(frame * ParryVector::Y),
                axis(frame * ParryVector::Z),
            ],
        })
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
        if let Some(solid) = self.volume_properties() {
            return (solid.centroid, CentroidKind::Volume);
        }
        // Relative to a vertex, for the conditioning far from the origin.
        let o = self.vertices[0].coords;
        let mut area = 0.0;
        let mut moment = Vector3::zeros();
        for f in &self.faces {
            let [a, b, c] = self.triangle(f);
            let w = triangle_area(&a.coords, &b.coords, &c.coords);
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

    /// The largest distance between two vertices (BOP's `diameter`), exactly: the farthest pair
    /// of the convex hull's vertices (parry3d), every pair compared for hulls of up to 20 000
    /// vertices (`EXACT_PAIRS_MAX`). A larger hull (a dense scan of a round object) is searched
    /// among the vertices extreme along 2 × 4096 directions, each then moved to its farthest
    /// hull vertex until no pair grows: exact in practice, and never below
    /// cos(1.2°) ≈ 0.9998 of the diameter.
    ///
    /// ```
    /// let cube = gpsym::mesh::shapes::cuboid(0.5, 1.0, 1.0, 1); // half-extents: 1 × 2 × 2
    /// approx::assert_relative_eq!(cube.diameter(), 3.0, epsilon = 1e-12);
    /// ```
    pub fn diameter(&self) -> f64 {
        let (lo, hi) = self.bounding_box();
        let (known_sq, candidates) =
            diameter_candidates(&self.vertices, &nalgebra::center(&lo, &hi));
        let hull = hull_vertices(&candidates);
        let points = hull.as_deref().unwrap_or(&candidates);
        let found = if points.len() <= EXACT_PAIRS_MAX {
            farthest_pair_exact(points).0.sqrt()
        } else {
            farthest_pair_from_extremes(points)
        };
        found.max(known_sq.sqrt())
    }

    /// The principal axes of the surface about `center`, from its exact area-weighted second
    /// moments (a triangle's is A/12 · (Σ vᵢvᵢᵀ + (Σ vᵢ)(Σ vᵢ)ᵀ), vᵢ relative to `center`), or
    /// of the points of a point cloud. The surface's, not the solid's: a point cloud of the
    /// surface has the same ones, so a mesh and its scan are searched about the same axes.
    pub fn principal_axes(&self, center: &Point3<f64>) -> PrincipalAxes {
        let mut moment = Matrix3::zeros();
        let mut weight = 0.0;
        if self.is_point_cloud() {
            for p in &self.vertices {
                let d = p - center;
                moment += d * d.transpose();
            }
            weight = self.vertices.len() as f64;
        } else {
            for f in &self.faces {
                let [a, b, c] = self.triangle(f).map(|v| v - center);
                let area = triangle_area(&a, &b, &c);
                let s = a + b + c;
                moment +=
                    (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose())
                        * (area / 12.0);
                weight += area;
            }
        }
        principal_axes_of(moment / weight.max(f64::MIN_POSITIVE))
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
        principal_axes_of(cov)
    }
}

/// The eigen-frame of a second-moment matrix, variances ascending, right-handed.
fn principal_axes_of(cov: Matrix3<f64>) -> PrincipalAxes {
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

/// The volume properties of a closed mesh ([`Mesh::volume_properties`]).
#[derive(Debug, Clone, PartialEq)]
pub struct VolumeProperties {
    /// The enclosed volume, in the mesh unit cubed.
    pub volume: f64,
    /// The centroid of the enclosed volume.
    pub centroid: Point3<f64>,
    /// The principal moments of inertia about the centroid, at unit density.
    pub principal_inertia: [f64; 3],
    /// The principal axes matching `principal_inertia`.
    pub principal_axes: [Unit<Vector3<f64>>; 3],
}

/// The area of the triangle with corners `a`, `b`, `c`.
pub(crate) fn triangle_area(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    0.5 * (b - a).cross(&(c - a)).norm()
}

/// The most hull vertices [`Mesh::diameter`] compares pairwise (≈ 2 · 10⁸ pairs at most).
const EXACT_PAIRS_MAX: usize = 20_000;

fn to_parry_points(points: &[Point3<f64>]) -> Vec<ParryVector> {
    points
        .iter()
        .map(|p| ParryVector::new(p.x, p.y, p.z))
        .collect()
}

/// A lower bound on the diameter of `points` (squared: the pair from the point farthest from
/// `centre` c, their bounding box's centre, to the point farthest from it, so that the bound is a pair's
/// distance), and the points that can belong to a longer pair: one of |p − q| > D₀ has
/// |p − c| > D₀ − R, R the largest distance from c, and the other end likewise. On a scan
/// that leaves the points near its far ends: the hull of all 200 000 points of a noisy scan
/// was 8 % of its analysis, even split in halves (parry3d's quickhull: time ∝ input × hull
/// size).
fn diameter_candidates(points: &[Point3<f64>], centre: &Point3<f64>) -> (f64, Vec<Point3<f64>>) {
    let Some(first) = points.first() else {
        return (0.0, Vec::new());
    };
    let farthest_from = |c: &Point3<f64>| {
        points.iter().fold((0.0f64, *first), |best, p| {
            let d_sq = (p - c).norm_squared();
            if d_sq > best.0 { (d_sq, *p) } else { best }
        })
    };
    let (r_sq, end) = farthest_from(centre);
    let (known_sq, _) = farthest_from(&end);
    let r = r_sq.sqrt();
    // Rounding of the norms is far below this slack; a point kept in excess costs nothing.
    let keep_beyond = known_sq.sqrt() - r - 1e-9 * r;
    let candidates = points
        .iter()
        .filter(|p| (*p - centre).norm() >= keep_beyond)
        .copied()
        .collect();
    (known_sq, candidates)
}

/// Above this many points [`hull_vertices`] splits its input in two.
const HULL_SPLIT_ABOVE: usize = 16_384;

/// The vertices of the convex hull of `points`, or `None` when parry3d cannot build one (fewer
/// than 4 points, all coplanar) and every point must be compared.
///
/// A large input is split in two halves whose hulls are built (in parallel) and then merged:
/// the hull of the halves' hull vertices. Every vertex of the whole hull is a vertex of its
/// half's hull, so the result is the same hull. parry3d's quickhull zeroes a workspace as
/// long as its input for every point it adds (`fix_silhouette_topology`), so its time grows
/// with input size × hull size: on a 200 000-point cloud that was a quarter of the analysis.
fn hull_vertices(points: &[Point3<f64>]) -> Option<Vec<Point3<f64>>> {
    if points.len() > HULL_SPLIT_ABOVE {
        let (a, b) = points.split_at(points.len() / 2);
        // A half without a hull (degenerate) keeps all its points: only interior points are
        // ever dropped before the merge.
        let (ha, hb) = rayon::join(
            || hull_vertices(a).unwrap_or_else(|| a.to_vec()),
            || hull_vertices(b).unwrap_or_else(|| b.to_vec()),
        );
        return quickhull([ha, hb].concat().as_slice());
    }
    quickhull(points)
}

/// parry3d's convex hull of `points`, as its vertices; `None` as for [`hull_vertices`].
fn quickhull(points: &[Point3<f64>]) -> Option<Vec<Point3<f64>>> {
    let input = to_parry_points(points);
    // parry3d reports degenerate input as an error, but near-degenerate input has made its
    // quickhull panic in the past; a failed hull only costs the exact fallback.
    let hull = std::panic::catch_unwind(|| try_convex_hull(&input))
        .ok()?
        .ok()?;
    let vertices: Vec<Point3<f64>> = hull.0.iter().map(|v| Point3::new(v.x, v.y, v.z)).collect();
    (vertices.len() >= 2).then_some(vertices)
}

/// The largest squared distance between two of `points` and one end of that pair, every pair
/// compared (pairs that cannot beat the best so far, by their distances from the centre of the
/// bounding box, are skipped). `None` for no points.
fn farthest_pair_exact(points: &[Point3<f64>]) -> (f64, Option<Point3<f64>>) {
    let Some(first) = points.first() else {
        return (0.0, None);
    };
    let (lo, hi) = points
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let centre = nalgebra::center(&lo, &hi);
    let mut by_radius: Vec<(f64, Point3<f64>)> =
        points.iter().map(|p| ((p - centre).norm(), *p)).collect();
    by_radius.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut best_sq = 0.0f64;
    let mut end = *first;
    for (i, (ri, pi)) in by_radius.iter().enumerate() {
        // |pᵢ − pⱼ| ≤ rᵢ + rⱼ: nothing left can beat the best once the largest sum cannot.
        if (ri + by_radius[0].0).powi(2) <= best_sq {
            break;
        }
        for (rj, pj) in &by_radius[i + 1..] {
            if (ri + rj).powi(2) <= best_sq {
                break;
            }
            let d_sq = (pi - pj).norm_squared();
            if d_sq > best_sq {
                best_sq = d_sq;
                end = *pi;
            }
        }
    }
    (best_sq, Some(end))
}

/// The farthest pair among the points extreme along 2 × 4096 directions (their covering radius
/// is below 1.2°, hence the bound cos 1.2°), then grown: from one end of the pair, the farthest
/// of all points, and from there again, while the pair gets longer.
fn farthest_pair_from_extremes(points: &[Point3<f64>]) -> f64 {
    use rayon::prelude::*;
    let key = |i: usize, d: &Vector3<f64>| points[i].coords.dot(d);
    let mut extreme: Vec<usize> = crate::so3::fibonacci_sphere(4096)
        .par_iter()
        .flat_map_iter(|d| {
            let lo = (0..points.len()).min_by(|&a, &b| key(a, d).total_cmp(&key(b, d)));
            let hi = (0..points.len()).max_by(|&a, &b| key(a, d).total_cmp(&key(b, d)));
            lo.into_iter().chain(hi)
        })
        .collect();
    extreme.sort_unstable();
    extreme.dedup();
    let candidates: Vec<Point3<f64>> = extreme.iter().map(|&i| points[i]).collect();
    let (mut best_sq, Some(mut end)) = farthest_pair_exact(&candidates) else {
        return 0.0;
    };
    let farthest_from = |p: &Point3<f64>| {
        points
            .par_iter()
            .map(|q| ((q - p).norm_squared(), *q))
            .reduce(|| (0.0, *p), |a, b| if b.0 > a.0 { b } else { a })
    };
    loop {
        let (d_sq, next) = farthest_from(&end);
        if d_sq <= best_sq {
            break;
        }
        best_sq = d_sq;
        end = next;
    }
    best_sq.sqrt()
}

/// True when the triangles, as an oriented 2-chain, have no boundary: every edge is used as
/// often from a to b as from b to a (a closed surface, manifold or pinched). At least one face.
fn has_no_boundary(faces: &[[u32; 3]]) -> bool {
    let mut balance: std::collections::HashMap<(u32, u32), i32> =
        std::collections::HashMap::with_capacity(faces.len() * 2);
    for f in faces {
        for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
            let (key, step) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
            *balance.entry(key).or_insert(0) += step;
        }
    }
    !faces.is_empty() && balance.values().all(|&n| n == 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use approx::assert_relative_eq;

    /// `mesh` as a triangle soup: every face with its own three vertices, as a textured mesh
    /// duplicates them along its UV seams.
    fn unwelded(mesh: &Mesh) -> Mesh {
        let vertices: Vec<Point3<f64>> = mesh.faces.iter().flat_map(|f| mesh.triangle(f)).collect();
        let faces = (0..mesh.faces.len() as u32)
            .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect();
        Mesh::from_parts("soup", vertices, faces)
    }

    /// A unit square in z = 0 of two grids of triangles: its left half `coarse` × `coarse`
    /// cells wide, its right half `fine` × `fine`.
    fn half_fine_square(coarse: usize, fine: usize) -> Mesh {
        let mut vertices = Vec::new();
        let mut faces = Vec::new();
        for (x0, n) in [(0.0, coarse), (0.5, fine)] {
            let base = vertices.len() as u32;
            for j in 0..=n {
                for i in 0..=n {
                    let (x, y) = (x0 + 0.5 * i as f64 / n as f64, j as f64 / n as f64);
                    vertices.push(Point3::new(x, y, 0.0));
                }
            }
            faces.extend(shapes::grid_faces(base, n));
        }
        Mesh::from_parts("half fine square", vertices, faces)
    }

    /// Vertex noise crumpled the finely tessellated half of a surface into a multiple of its
    /// area, and area-weighted samples crowded there (T-LESS obj 24 at 0.5 mm: the surface
    /// 1.9× its area); the smoothed copy's areas give each half its true share.
    #[test]
    fn vertex_noise_does_not_crowd_samples_into_fine_faces() {
        let square = half_fine_square(6, 60);
        let fine_share = |s: &SurfaceSamples| {
            s.points.iter().filter(|p| p.x > 0.5).count() as f64 / s.points.len() as f64
        };
        // Half the fine spacing (1/120) of noise.
        let noisy = crate::mesh::perturb::with_vertex_noise(&square, 0.004, 3).expect("noise");
        let raw = noisy.sample_surface(20_000, 1);
        assert!(fine_share(&raw) > 0.55, "raw share {}", fine_share(&raw));
        let weighted =
            noisy.sample_surface_weighted(20_000, 1, Some(&noisy.smoothed_face_areas(5)));
        assert!(
            (fine_share(&weighted) - 0.5).abs() < 0.05,
            "smoothed share {}",
            fine_share(&weighted)
        );
        // The clean square keeps its halves' shares.
        let clean = square.sample_surface_weighted(20_000, 1, Some(&square.smoothed_face_areas(5)));
        assert!(
            (fine_share(&clean) - 0.5).abs() < 0.05,
            "clean share {}",
            fine_share(&clean)
        );
    }

    /// Closedness counted edges by vertex index, so a closed mesh with seams was open and got
    /// its surface centroid, not its volume centroid.
    #[test]
    fn seams_do_not_open_a_closed_mesh() {
        let pyramid = shapes::pyramid(5, 1.0, 2.0);
        let soup = unwelded(&pyramid);
        assert!(pyramid.is_closed() && soup.is_closed());
        let (c, kind) = soup.centroid();
        assert_eq!(kind, CentroidKind::Volume);
        // A pyramid's volume centroid is a quarter of the height above the base.
        let (c0, _) = pyramid.centroid();
        assert_relative_eq!(c, c0, epsilon = 1e-12);
        let mut open = pyramid.clone();
        open.faces.pop();
        assert!(!open.is_closed());
        assert_eq!(open.centroid().1, CentroidKind::Surface);
    }

    /// Two boxes that touch along an edge (as a vertex-clustering simplification pinches a thin
    /// part): four faces share that edge, parry's half-edge topology refuses it, and the mesh
    /// got its surface centroid (T-LESS obj 7 and 11 are pinched so, and every decimated copy
    /// of obj 27 was).
    #[test]
    fn boxes_touching_along_an_edge_are_closed_and_get_their_volume_centroid() {
        let moved = |m: Mesh, by: Vector3<f64>| {
            let vertices: Vec<Point3<f64>> = m.vertices.iter().map(|p| p + by).collect();
            (vertices, m.faces)
        };
        // [0, 1]³ and [1, 3] × [1, 3] × [0, 1]: the edge x = y = 1 is shared, 4 cells along z
        // on both, so its vertices coincide.
        let (mut vertices, mut faces) =
            moved(shapes::cuboid(0.5, 0.5, 0.5, 4), Vector3::repeat(0.5));
        let (v2, f2) = moved(
            shapes::cuboid(1.0, 1.0, 0.5, 4),
            Vector3::new(2.0, 2.0, 0.5),
        );
        let base = vertices.len() as u32;
        vertices.extend(v2);
        faces.extend(f2.iter().map(|f| f.map(|i| i + base)));
        let pinched = Mesh::from_parts("pinched boxes", vertices, faces);
        assert!(pinched.is_closed());
        let (c, kind) = pinched.centroid();
        assert_eq!(kind, CentroidKind::Volume);
        // Volumes 1 and 4 about (0.5, 0.5, 0.5) and (2, 2, 0.5).
        assert_relative_eq!(c, Point3::new(1.7, 1.7, 0.5), epsilon = 1e-9);
        // A missing face still opens it.
        let mut open = pinched.clone();
        open.faces.pop();
        assert!(!open.is_closed());
    }

    #[test]
    fn volume_properties_of_a_box() {
        let (a, b, c) = (1.0, 2.0, 4.0);
        let solid = shapes::cuboid(a / 2.0, b / 2.0, c / 2.0, 2)
            .volume_properties()
            .expect("closed");
        assert_relative_eq!(solid.volume, a * b * c, epsilon = 1e-9);
        assert_relative_eq!(solid.centroid, Point3::origin(), epsilon = 1e-9);
        let mut moments = solid.principal_inertia;
        moments.sort_by(f64::total_cmp);
        let m = a * b * c / 12.0;
        let expected = [
            m * (a * a + b * b),
            m * (a * a + c * c),
            m * (b * b + c * c),
        ];
        for (got, want) in moments.iter().zip(expected) {
            assert_relative_eq!(*got, want, epsilon = 1e-9);
        }
    }

    proptest::proptest! {
        /// Leaving out the points that cannot end a pair longer than the first pair found
        /// loses no longest pair: round, flat and elongated clouds, and clouds of a few points.
        #[test]
        fn the_diameter_of_the_candidates_is_the_brute_force_diameter(
            n in 1usize..400,
            extent in proptest::array::uniform3(0.01f64..10.0),
            on_shell in proptest::bool::ANY,
            seed in 0u64..10_000,
        ) {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
            let points: Vec<Point3<f64>> = (0..n)
                .map(|_| {
                    let mut v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
                    if on_shell {
                        v = v.try_normalize(1e-9).unwrap_or_else(Vector3::x);
                    }
                    Point3::from(v.component_mul(&Vector3::from(extent)))
                })
                .collect();
            let mut brute = 0.0f64;
            for (i, p) in points.iter().enumerate() {
                for q in &points[i + 1..] {
                    brute = brute.max((p - q).norm_squared());
                }
            }
            let cloud = Mesh::from_parts("cloud", points, Vec::new());
            proptest::prop_assert_eq!(cloud.diameter(), brute.sqrt());
        }
    }

    /// The exact diameter on a hull too large for every pair (a round scan) agrees with the
    /// brute force over all points.
    #[test]
    fn diameter_of_a_large_hull_matches_brute_force() {
        // Points on a round surface are all hull vertices.
        let points = crate::so3::fibonacci_sphere(EXACT_PAIRS_MAX + 5000)
            .into_iter()
            .map(|d| Point3::from(Vector3::new(1.0 * d.x, 0.8 * d.y, 0.7 * d.z)))
            .collect();
        let cloud = Mesh::from_parts("ellipsoid", points, Vec::new());
        let hull = hull_vertices(&cloud.vertices).expect("hull");
        assert!(hull.len() > EXACT_PAIRS_MAX, "{} hull vertices", hull.len());
        let mut brute = 0.0f64;
        for (i, p) in cloud.vertices.iter().enumerate() {
            for q in &cloud.vertices[i + 1..] {
                brute = brute.max((p - q).norm_squared());
            }
        }
        assert_relative_eq!(cloud.diameter(), brute.sqrt(), epsilon = 1e-12);
    }

    /// Splitting a large input (the hulls of its halves, then the hull of their vertices) gives
    /// the hull of every point: a noisy ellipsoid shell, whose hull has thousands of vertices.
    #[test]
    fn split_hull_is_the_hull_of_every_point() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let points: Vec<Point3<f64>> = crate::so3::fibonacci_sphere(3 * HULL_SPLIT_ABOVE)
            .into_iter()
            .map(|d| {
                let r = 1.0 + 0.01 * rng.random::<f64>();
                Point3::new(r * d.x, 0.8 * r * d.y, 0.5 * r * d.z)
            })
            .collect();
        let sorted = |v: Vec<Point3<f64>>| {
            let mut v: Vec<[f64; 3]> = v.iter().map(|p| [p.x, p.y, p.z]).collect();
            v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
            v
        };
        let split = sorted(hull_vertices(&points).expect("hull"));
        assert!(split.len() > 1000, "{} hull vertices", split.len());
        assert_eq!(split, sorted(quickhull(&points).expect("hull")));
    }

    #[test]
    fn diameter_of_coplanar_points_falls_back_to_every_pair() {
        let square = Mesh::from_parts(
            "square",
            vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(3.0, 0.0, 0.0),
                Point3::new(3.0, 4.0, 0.0),
                Point3::new(0.0, 4.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        assert_relative_eq!(square.diameter(), 5.0, epsilon = 1e-12);
    }

    /// The exact surface moments agree with those of many surface samples.
    #[test]
    fn exact_principal_axes_match_the_sampled_ones() {
        let box_mesh = shapes::cuboid(1.0, 2.0, 4.0, 1);
        let exact = box_mesh.principal_axes(&Point3::origin());
        let sampled = box_mesh
            .sample_surface(200_000, 1)
            .principal_axes(&Point3::origin());
        for k in 0..3 {
            assert_relative_eq!(
                exact.variances[k],
                sampled.variances[k],
                max_relative = 0.02
            );
            assert!(exact.axes[k].dot(&sampled.axes[k]).abs() > 0.999);
        }
    }
}
