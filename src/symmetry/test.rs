//! The symmetry test: how well a rotated copy of the surface lands on the surface.
//!
//! A dense set of area-weighted surface samples is put in two grids and a k-d tree (the
//! *target*: a query is answered by the 3 × 3 × 3 block of 1 % d cells around it, else by that
//! of 4 % d cells, else by the tree, each exact where it answers); a second,
//! independent sample set (the *probe*) is moved by the candidate rotation and each moved probe
//! point's distance to the nearest target point is taken. Distances are expressed as fractions of
//! the object's diameter, so every threshold is relative to the object (docs/symmetry-test.md).
//! A point cloud is split into target and probe instead (its points are all the samples there
//! are). The probe also carries normals for the slippage test (face normals where there are
//! faces, and PCA normals at three scales) and the surface-noise estimate.
//!
//! Entry points: [`SymmetryTest::new`], [`SymmetryTest::stats`] / [`SymmetryTest::distances`]
//! (the moved probe's distances), [`SymmetryTest::slip_shares`] (slippage), [`stats_of`].

use super::calibration::DistanceCalibration;
use super::grid::NearGrid;
use super::local;
use crate::mesh::Mesh;
use crate::so3::kdtree::KdTree;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};

/// Precomputed target tree and probe samples for one object.
pub struct SymmetryTest {
    /// Centre of rotation (the centroid), in the mesh's unit.
    pub center: Point3<f64>,
    /// Object diameter, in the mesh's unit.
    pub diameter: f64,
    tree: KdTree<3>,
    grid: NearGrid,
    /// The target in cells of [`COARSE_GRID_CELL`].
    coarse_grid: NearGrid,
    target: Vec<[f32; 3]>,
    /// Probe points relative to `center`, in units of the diameter.
    probe: Vec<Vector3<f32>>,
    /// Face normals of the probe points (empty for point clouds).
    probe_normals: Vec<Vector3<f32>>,
    /// PCA normals of the probe points over [`PCA_RADII`] ([`super::local::pca_normals_at`]).
    pca_normals: [Vec<Vector3<f32>>; 3],
    /// Median angle (degrees) between a probe point's face normal and its fine PCA normal: ≈ 0
    /// on a clean mesh, the noise's tilt on a noisy one (0 for a point cloud).
    pub face_roughness_deg: f64,
    /// 95th percentile of the unmoved probe's nearest-target distances (units of d): how far
    /// apart the target samples are (a coarse point cloud's spacing), the least tolerance a
    /// moved probe point can be held to.
    pub spacing_floor: f64,
    /// Median nearest-target distance of an unmoved probe point (the sampling noise floor), in
    /// units of the diameter.
    pub noise_floor: f64,
    /// Mean nearest-target distance of an unmoved probe point, units of the diameter.
    identity_mean: f64,
    /// Estimated surface noise (units of the diameter): the median scatter of the target
    /// samples about local quadrics (`local::quadric_noise`).
    pub surface_noise: f64,
    /// Built from a point cloud (split into probe and target) rather than sampled from faces.
    point_cloud: bool,
    /// Measured nearest-point distance → true distance (`calibration.rs`): the identity on a
    /// clean surface.
    calibration: DistanceCalibration,
}

impl std::fmt::Debug for SymmetryTest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SymmetryTest")
            .field("center", &self.center)
            .field("diameter", &self.diameter)
            .field("n_probe", &self.probe.len())
            .field("noise_floor", &self.noise_floor)
            .finish()
    }
}

/// Distribution of the moved-probe distances, in units of the diameter.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct TestStats {
    /// Mean distance.
    pub mean: f64,
    /// Median distance.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest distance (capped at [`DISTANCE_CAP`]).
    pub max: f64,
    /// Share of probe points within 1 % of the diameter.
    pub within_1pct: f64,
    /// Share of probe points within 2 % of the diameter.
    pub within_2pct: f64,
    /// Share of probe points within 4 % of the diameter.
    pub within_4pct: f64,
    /// All distances, sorted (for thresholds other than the ones above).
    #[serde(skip)]
    pub sorted: Vec<f64>,
}

impl TestStats {
    /// Share of probe points within `t` (units of the diameter).
    pub fn within(&self, t: f64) -> f64 {
        if self.sorted.is_empty() {
            return 0.0;
        }
        self.sorted.partition_point(|&x| x <= t) as f64 / self.sorted.len() as f64
    }
}

/// Distances are capped here (units of d): beyond it a point is simply "off the surface", and a
/// bounded search is several times faster than an unbounded one for such points.
pub const DISTANCE_CAP: f64 = 0.1;

/// Cell size of the grid that answers near-surface queries (units of d): a moved probe point
/// within about this distance of the surface needs no tree walk.
const GRID_CELL: f32 = 0.01;

/// Cell size of the second grid (units of d), for the queries that the first one leaves to a
/// tree walk: a moved probe point one to four [`GRID_CELL`]s off the surface. Its block reaches
/// at least this far around the query, as far as the caps of the refinement's truncated mean
/// (`REFINE_CAP`, 3 % d) and of the failure watch (4 % d), so those queries end in one block
/// scan: nothing nearer than the block's best lies outside the block, and if nothing lies
/// within the cap the answer is the cap. Noisy 60 000-point clouds sent 45 % of the
/// refinement's queries to the tree; 0.03 and 0.05 gave less than 0.04.
const COARSE_GRID_CELL: f32 = 0.04;

impl SymmetryTest {
    /// Distance (units of d) from `q` to the nearest target point, or `cap` when none is closer.
    #[inline]
    fn nearest_capped(&self, q: &Vector3<f32>, cap: f64) -> f64 {
        let r2 = (cap * cap) as f32;
        let qa = [q.x, q.y, q.z];
        // The fine block first; where it does not settle the query, the coarse block, which
        // reaches past the caps of the refinement and of the failure watch; the tree last.
        let found = self.grid.nearest_local_distance(&qa).within(
            r2,
            |&d2| d2,
            |bound2| {
                self.coarse_grid.nearest_local_distance(&qa).within(
                    bound2,
                    |&d2| d2,
                    |bound2| self.tree.nearest_distance_within(&qa, bound2),
                )
            },
        );
        found.map_or(cap, |d2| (d2 as f64).sqrt().min(cap))
    }

    /// Distance (units of d) and index of the nearest target point within `radius` of `q`.
    #[inline]
    fn nearest_within(&self, q: &Vector3<f32>, radius: f64) -> Option<(f64, usize)> {
        let r2 = (radius * radius) as f32;
        let qa = [q.x, q.y, q.z];
        let found = self.grid.nearest_local(&qa).within(
            r2,
            |b| b.0,
            |bound2| self.tree.nearest_within(&qa, bound2),
        );
        found.map(|(d2, id)| ((d2 as f64).sqrt(), id as usize))
    }

    /// The first `n` probe points p turned by `angle_rad` about `axis` through
    /// `center + offset` (q), with their nearest targets t within `inlier`: the correspondences
    /// of an ICP step, as (p, q, t), those without a target within `inlier` left out.
    fn inlier_pairs<'a>(
        &'a self,
        axis: &nalgebra::Unit<Vector3<f64>>,
        offset: &Vector3<f64>,
        angle_rad: f64,
        n: usize,
        inlier: f64,
    ) -> impl Iterator<Item = (&'a Vector3<f32>, Vector3<f32>, Vector3<f32>)> + 'a {
        let r = UnitQuaternion::from_axis_angle(axis, angle_rad);
        let (m, shift) = turn_about_line(&r, offset);
        self.probe.iter().take(n).filter_map(move |p| {
            let q = m * p + shift;
            let (_, item) = self.nearest_within(&q, inlier)?;
            let t = self.target.get(item)?;
            Some((p, q, Vector3::new(t[0], t[1], t[2])))
        })
    }

    /// One ICP-style update of the axis line's position for a rotation by `angle_rad` about
    /// `axis` through `center + offset`: the mean residual vector of the inlier correspondences
    /// (within `inlier` of the surface) is the translation error t, and (I − R)·Δo = t gives the
    /// move of the line (perpendicular to the axis). Returns the new offset.
    pub fn offset_step(
        &self,
        axis: &nalgebra::Unit<Vector3<f64>>,
        offset: &Vector3<f64>,
        angle_rad: f64,
        n: usize,
        inlier: f64,
    ) -> Vector3<f64> {
        let mut sum = Vector3::<f64>::zeros();
        let mut count = 0usize;
        for (_, q, t) in self.inlier_pairs(axis, offset, angle_rad, n, inlier) {
            sum += (t - q).cast::<f64>();
            count += 1;
        }
        if count < 10 {
            return *offset;
        }
        let Some((along_u, along_v)) = solve_turn_in_plane(axis, angle_rad, &(sum / count as f64))
        else {
            return *offset;
        };
        let new = offset + along_u + along_v;
        new - axis.into_inner() * axis.dot(&new)
    }

    /// One ICP step for the whole axis line of a rotation by `angle_rad` about `axis` through
    /// `center + offset`: the rigid motion S that best maps the probe points onto their
    /// nearest targets (within `inlier`) after the rotation (Kabsch), whose own rotation axis
    /// and fixed line are the new axis line. Unlike [`offset_step`](Self::offset_step) it
    /// moves direction and position together: a line through the wrong point tilts to
    /// compensate, and the two alternated stall there (a point cloud's centroid is its
    /// surface's, 1.4 % d off T-LESS obj 12's axis). Returns `None` without ten inliers or when
    /// S is no longer a turn about a line near `axis` (within 30°).
    pub fn line_step(
        &self,
        axis: &nalgebra::Unit<Vector3<f64>>,
        offset: &Vector3<f64>,
        angle_rad: f64,
        n: usize,
        inlier: f64,
    ) -> Option<(nalgebra::Unit<Vector3<f64>>, Vector3<f64>)> {
        let pairs: Vec<(Vector3<f64>, Vector3<f64>)> = self
            .inlier_pairs(axis, offset, angle_rad, n, inlier)
            .map(|(p, _, t)| (p.cast::<f64>(), t.cast::<f64>()))
            .collect();
        if pairs.len() < 10 {
            return None;
        }
        let count = pairs.len() as f64;
        let pc = pairs.iter().map(|(p, _)| p).sum::<Vector3<f64>>() / count;
        let tc = pairs.iter().map(|(_, t)| t).sum::<Vector3<f64>>() / count;
        let h: nalgebra::Matrix3<f64> = pairs
            .iter()
            .map(|(p, t)| (p - pc) * (t - tc).transpose())
            .sum();
        let svd = h.svd(true, true);
        let (u, v_t) = (svd.u?, svd.v_t?);
        let mut d = nalgebra::Matrix3::identity();
        d[(2, 2)] = (v_t.transpose() * u.transpose()).determinant().signum();
        let rs = v_t.transpose() * d * u.transpose();
        let ts = tc - rs * pc;
        let (dir, angle) =
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(rs))
                .axis_angle()?;
        // The same motion about the axis turned the other way round, by the opposite angle.
        let (dir, angle) = if dir.dot(axis) < 0.0 {
            (-dir, -angle)
        } else {
            (dir, angle)
        };
        if dir.dot(axis) < (30f64).to_radians().cos() {
            return None;
        }
        // The fixed line of x ↦ Rs x + ts: (I − Rs) x = ts in the plane perpendicular to the axis.
        let (along_u, along_v) = solve_turn_in_plane(&dir, angle, &ts)?;
        Some((dir, along_u + along_v))
    }

    /// Builds the test from `n_target` target and `n_probe` probe samples of the surface. A
    /// point cloud is split instead (`split_cloud`): its points are the only samples of the
    /// surface there are, and a probe drawn from the target itself would land on it exactly.
    pub fn new(
        mesh: &Mesh,
        center: Point3<f64>,
        diameter: f64,
        n_target: usize,
        n_probe: usize,
        seed: u64,
    ) -> Self {
        let scale = 1.0 / diameter;
        let to_local = |p: &Point3<f64>| ((p - center) * scale).cast::<f32>();
        type Samples = (Vec<[f32; 3]>, Vec<Vector3<f32>>, Vec<Vector3<f32>>);
        // The samples, their tree, and their surface noise where it is already known.
        let ((target_pts, probe, probe_normals), tree, known_noise): (
            Samples,
            KdTree<3>,
            Option<f64>,
        ) = if mesh.is_point_cloud() {
            let (t, p) = split_cloud(mesh, n_target, n_probe, seed);
            let t: Vec<[f32; 3]> = t.iter().map(|p| to_local(p).into()).collect();
            let tree = target_tree(&t);
            (
                (t, p.iter().map(to_local).collect(), Vec::new()),
                tree,
                None,
            )
        } else {
            let sample = |weights: Option<&[f64]>| -> Samples {
                let target = mesh.sample_surface_weighted(n_target, seed, weights);
                let probe_src =
                    mesh.sample_surface_weighted(n_probe, seed ^ 0x9e37_79b9_7f4a_7c15, weights);
                (
                    target.points.iter().map(|p| to_local(p).into()).collect(),
                    probe_src.points.iter().map(to_local).collect(),
                    probe_src.normals.iter().map(|n| n.cast::<f32>()).collect(),
                )
            };
            let (t, p, n) = sample(None);
            let tree = target_tree(&t);
            // Vertex noise crumples small faces into a multiple of their area, and their
            // share of the samples grows with it (T-LESS obj 24 at 0.5 mm: the surface 1.9× its
            // area); a noisy mesh is sampled by the areas of its smoothed copy instead, blended
            // in over a band of noise levels so that no noise level switches it abruptly.
            let noise = local::quadric_noise(&tree, &t, &p, FINE_RADIUS);
            let blend = ((noise - RESAMPLE_NOISE[0]) / (RESAMPLE_NOISE[1] - RESAMPLE_NOISE[0]))
                .clamp(0.0, 1.0);
            if blend > 0.0 {
                let smoothed = mesh.smoothed_face_areas(SMOOTHING_PASSES);
                let weights: Vec<f64> = mesh
                    .face_areas()
                    .iter()
                    .zip(&smoothed)
                    .map(|(&area, &s)| (1.0 - blend) * area + blend * s)
                    .collect();
                let resampled = sample(Some(&weights));
                let tree = target_tree(&resampled.0);
                (resampled, tree, None)
            } else {
                ((t, p, n), tree, Some(noise))
            }
        };
        let grid = NearGrid::new(&target_pts, GRID_CELL);
        let coarse_grid = NearGrid::new(&target_pts, COARSE_GRID_CELL);
        let pca_normals = local::pca_normals_at(&tree, &target_pts, &probe, PCA_RADII);
        let face_roughness_deg = median_angle_deg(&probe_normals, &pca_normals[0]);
        let surface_noise = known_noise
            .unwrap_or_else(|| local::quadric_noise(&tree, &target_pts, &probe, FINE_RADIUS));
        let mut test = SymmetryTest {
            center,
            diameter,
            tree,
            grid,
            coarse_grid,
            target: target_pts,
            probe,
            probe_normals,
            pca_normals,
            face_roughness_deg,
            spacing_floor: 0.0,
            noise_floor: 0.0,
            identity_mean: 0.0,
            surface_noise,
            point_cloud: mesh.is_point_cloud(),
            calibration: DistanceCalibration::identity(),
        };
        let mut d0 = test.distances(&UnitQuaternion::identity(), &Vector3::zeros(), usize::MAX);
        let s0 = stats_of(&mut d0);
        test.noise_floor = s0.median;
        test.identity_mean = s0.mean;
        test.spacing_floor = s0
            .sorted
            .get((s0.sorted.len() * 95) / 100)
            .copied()
            .unwrap_or(0.0);
        // After the unmoved distances: the floors above are of the sampling as it is.
        test.calibration = DistanceCalibration::measure(&test);
        test
    }

    /// The calibration that the statistics apply to the measured distances
    /// ([`Self::distances`]) for the noise of this input.
    pub fn calibration(&self) -> &DistanceCalibration {
        &self.calibration
    }

    /// Nearest-target distances (capped at `delta`: only a shortfall counts) of the probe points
    /// pushed `delta` (units of d) off the surface along their 4 % d PCA normals, to the side
    /// that stays farther from it.
    pub(crate) fn pushed_distances(&self, delta: f64) -> Vec<f64> {
        let step = delta as f32;
        self.probe
            .iter()
            .zip(&self.pca_normals[1])
            .map(|(p, n)| {
                let out = self.nearest_capped(&(p + n * step), delta);
                let inward = self.nearest_capped(&(p - n * step), delta);
                out.max(inward)
            })
            .collect()
    }

    /// Number of probe points.
    pub fn n_probe(&self) -> usize {
        self.probe.len()
    }

    /// Nearest-target distance (units of the diameter) of the first `n` probe points after the
    /// rotation `r` about the line through `center + offset` (offset in units of the diameter),
    /// as measured (the statistics calibrate them, [`Self::stats_of_distances`]).
    pub fn distances(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>, n: usize) -> Vec<f64> {
        let (m, shift) = turn_about_line(r, offset);
        self.probe
            .iter()
            .take(n)
            .map(|p| self.nearest_capped(&(m * p + shift), DISTANCE_CAP))
            .collect()
    }

    /// [`Self::distances`] over every probe point, checked as it goes: after each `every` points
    /// `give_up` sees the distances so far, and the computation stops with `None` as soon as it
    /// returns true (a rotation whose failure is already certain needs no more queries).
    ///
    /// `give_up` sees the distances capped at `watch_cap`: a query bounded closer walks less of
    /// the tree, and the points far off the surface are mostly a failing rotation's. Once the
    /// rotation has survived, the points that reached the cap are measured again up to
    /// [`DISTANCE_CAP`], so the result is exactly [`Self::distances`]'s.
    ///
    /// `known` holds the first probe points' distances as already measured up to `known_cap`
    /// ([`Self::capped_distances_below`]): those below it are kept, those at it are measured
    /// again.
    #[allow(clippy::too_many_arguments)]
    pub fn distances_or_give_up(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        every: usize,
        watch_cap: f64,
        known: (&[f64], f64),
        mut give_up: impl FnMut(&[f64]) -> bool,
    ) -> Option<Vec<f64>> {
        let (m, shift) = turn_about_line(r, offset);
        let every = every.max(1);
        let watch_cap = watch_cap.min(DISTANCE_CAP);
        let (known, known_cap) = known;
        let mut d = Vec::with_capacity(self.probe.len());
        for chunk in self.probe.chunks(every) {
            let first = d.len();
            d.extend(
                chunk
                    .iter()
                    .enumerate()
                    .map(|(i, p)| match known.get(first + i) {
                        Some(&x) if x < known_cap => x,
                        _ => self.nearest_capped(&(m * p + shift), watch_cap),
                    }),
            );
            if d.len() < self.probe.len() && give_up(&d) {
                return None;
            }
        }
        if watch_cap < DISTANCE_CAP {
            for (x, p) in d.iter_mut().zip(&self.probe) {
                if *x >= watch_cap {
                    *x = self.nearest_capped(&(m * p + shift), DISTANCE_CAP);
                }
            }
        }
        Some(d)
    }

    /// A second sample for a close call: the nearest-target distances (as measured, like
    /// [`Self::distances`]) of up to `n` target points, spread evenly over the target, after
    /// the rotation `r` about the line through `center + offset`.
    ///
    /// A target point moved far from where it was meets the other target points as an
    /// independent probe point would, so these distances have the probe's distribution and the
    /// two samples can be pooled. A point the rotation moves by less than
    /// [`Self::self_match_radius`] (one near the axis line) would find itself, at a distance
    /// no probe point sees, and is left out.
    pub fn target_distances(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        n: usize,
    ) -> Vec<f64> {
        let (m, shift) = turn_about_line(r, offset);
        let (len, n) = (self.target.len(), n.min(self.target.len()));
        let radius2 = self.self_match_radius().powi(2) as f32;
        (0..n)
            .map(|k| Vector3::from(self.target[k * len / n]))
            .filter_map(|t| {
                let moved = m * t + shift;
                ((moved - t).norm_squared() >= radius2)
                    .then(|| self.nearest_capped(&moved, DISTANCE_CAP))
            })
            .collect()
    }

    /// How far (units of d) a rotation must move a target point for
    /// [`Self::target_distances`] to count it: twice the sampling's p95 spacing, at least 1 % d.
    /// Beyond it the point's own position is seldom its nearest target, and when it is, it is
    /// a sample of the surface like any other.
    pub fn self_match_radius(&self) -> f64 {
        (2.0 * self.spacing_floor).max(0.01)
    }

    /// Mean distance of the unmoved probe (what any rotation's residual is compared with).
    pub fn identity_mean(&self) -> f64 {
        self.identity_mean
    }

    /// True when the test was built from a point cloud (split into probe and target).
    pub fn is_point_cloud(&self) -> bool {
        self.point_cloud
    }

    /// The surface noise (units of d) that the unmoved probe's distances do not hold: a mesh's
    /// [`surface_noise`](Self::surface_noise), its probe and target lying on the same noisy
    /// triangles; none for a point cloud, whose probe and target are both noisy samples.
    pub fn noise_beyond_identity(&self) -> f64 {
        if self.point_cloud {
            0.0
        } else {
            self.surface_noise
        }
    }

    /// Mean of `min(d, cap)` over the first `n` probe points: a smooth, outlier-robust score for
    /// refinement and screening. Stops early (returning a value above `abort`) once the partial
    /// sum can no longer end below `abort`.
    pub fn truncated_mean(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        n: usize,
        cap: f64,
        abort: f64,
    ) -> f64 {
        self.truncated_mean_below(r, offset, n, cap, abort)
            .unwrap_or_else(|partial| partial + abort)
    }

    /// The first `n` probe points' distances capped at `cap` and their mean (what
    /// [`Self::truncated_mean`] gives), or `None` once the mean can no longer end at or below
    /// `abort`: a cheap first look whose measurements a fuller test can go on from
    /// ([`Self::distances_or_give_up`]).
    pub fn capped_distances_below(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        n: usize,
        cap: f64,
        abort: f64,
    ) -> Option<(f64, Vec<f64>)> {
        let mut d = Vec::with_capacity(n.min(self.probe.len()));
        let mean = self
            .capped_walk(r, offset, n, cap, abort, |x| d.push(x))
            .ok()?;
        Some((mean, d))
    }

    /// [`Self::truncated_mean`], or `Err` with the partial mean (the sum so far over `n`) once
    /// the mean can no longer end at or below `abort`.
    pub fn truncated_mean_below(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        n: usize,
        cap: f64,
        abort: f64,
    ) -> Result<f64, f64> {
        self.capped_walk(r, offset, n, cap, abort, |_| {})
    }

    /// The walk behind [`Self::truncated_mean_below`] and [`Self::capped_distances_below`]:
    /// each capped distance of the first `n` moved probe points goes to `record`, and the walk
    /// stops with `Err` (the partial mean) once the mean can no longer end at or below `abort`.
    fn capped_walk(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        n: usize,
        cap: f64,
        abort: f64,
        mut record: impl FnMut(f64),
    ) -> Result<f64, f64> {
        let (m, shift) = turn_about_line(r, offset);
        let n = n.min(self.probe.len()).max(1);
        let budget = abort * n as f64;
        let mut sum = 0.0;
        for p in self.probe.iter().take(n) {
            let x = self.nearest_capped(&(m * p + shift), cap);
            sum += x;
            if sum > budget {
                return Err(sum / n as f64);
            }
            record(x);
        }
        Ok(sum / n as f64)
    }

    /// Slippage test for a continuous rotation about the line through `center + offset` along
    /// `axis`: the share of probe points whose surface normal has a tangential component
    /// |n · t| > sin(`angle_rad`), t the unit direction of motion under the rotation. A surface of
    /// revolution has none (its normals are perpendicular to the motion; Gelfand & Guibas' slippage).
    /// Points within 1 % of d of the axis are skipped. A point counts as slipping only where
    /// every normal estimate slips ([`SlipShares::used`]): vertex noise tilts face normals and
    /// the fine PCA ones at random, a discrete object's facets lean under all of them.
    pub fn slip_shares(
        &self,
        axis: &Vector3<f64>,
        offset: &Vector3<f64>,
        angle_rad: f64,
    ) -> Option<SlipShares> {
        if self.probe.is_empty() {
            return None;
        }
        let e = axis.cast::<f32>();
        let o = offset.cast::<f32>();
        let limit = angle_rad.sin() as f32;
        // The share of points where every normal set (of those with one normal per point) slips.
        let all_slip = |sets: &[&[Vector3<f32>]]| -> Option<f64> {
            let sets: Vec<&[Vector3<f32>]> = sets
                .iter()
                .copied()
                .filter(|s| s.len() == self.probe.len())
                .collect();
            if sets.is_empty() {
                return None;
            }
            let (mut total, mut slipping) = (0usize, 0usize);
            for (i, p) in self.probe.iter().enumerate() {
                let t = e.cross(&(p - o));
                let tn = t.norm();
                if tn < 0.01 {
                    continue;
                }
                total += 1;
                let slips = |s: &&[Vector3<f32>]| (s[i].dot(&t) / tn).abs() > limit;
                slipping += usize::from(sets.iter().all(slips));
            }
            Some(slipping as f64 / total.max(1) as f64)
        };
        let face: &[Vector3<f32>] = &self.probe_normals;
        let [fine, coarse, wide] = &self.pca_normals;
        Some(SlipShares {
            face: all_slip(&[face]).filter(|_| !face.is_empty()),
            pca: all_slip(&[fine, coarse, wide]).unwrap_or(0.0),
            used: all_slip(&[face, fine, coarse, wide]).unwrap_or(0.0),
        })
    }

    /// The slippage statistic the continuous-axis decision uses: the face normals' share on an
    /// exact faceted mesh (face roughness below [`MAX_EXACT_FACE_ROUGHNESS_DEG`]: generated
    /// shapes, some CAD), else [`SlipShares::used`] (a point slips where its face normal and
    /// its three PCA normals all lean into the motion), and [`SlipShares::pca`] on a point
    /// cloud. Mild vertex noise (0.1 % of d) tilts faces by 2.6–4.9°, inside the range of
    /// clean T-LESS meshes (0–16°), and made round objects slip on faces alone under the former
    /// 5° switch (T-LESS: 22 and 24 of 30 on two seeds, 29 and 30 now). On the exact facets of
    /// a flat pyramid the PCA normals blend across edges and hide the lean, so such meshes keep
    /// their face normals.
    pub fn slip_share(
        &self,
        axis: &Vector3<f64>,
        offset: &Vector3<f64>,
        angle_rad: f64,
    ) -> Option<f64> {
        let s = self.slip_shares(axis, offset, angle_rad)?;
        Some(match s.face {
            Some(face) if self.face_roughness_deg < MAX_EXACT_FACE_ROUGHNESS_DEG => face,
            Some(_) => s.used,
            None => s.pca,
        })
    }

    /// Full distance statistics for a rotation about the line through `center + offset`.
    pub fn stats(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> TestStats {
        self.stats_of_distances(self.distances(r, offset, usize::MAX))
    }

    /// The statistics of measured distances `d` ([`Self::distances`]), calibrated for the
    /// input's noise ([`Self::calibration`]) except the mean: the mean stays the measured
    /// residual, comparable with [`Self::identity_mean`].
    pub fn stats_of_distances(&self, mut d: Vec<f64>) -> TestStats {
        let measured_mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
        for x in &mut d {
            *x = self.calibration.true_distance(*x);
        }
        let mut s = stats_of(&mut d);
        s.mean = measured_mean;
        s
    }
}

/// x in the plane perpendicular to `axis` with (I − R) x = t's part in that plane, R the turn by
/// `angle_rad` about `axis` ((I − R) acts there as a scaled rotation, |1 − e^{iθ}| = 2 sin(θ/2)),
/// as its two components along the plane's basis ([`perpendicular_basis`](crate::symmetry::refine::perpendicular_basis)).
/// `None` for a turn too small to solve for (the identity moves nothing).
fn solve_turn_in_plane(
    axis: &nalgebra::Unit<Vector3<f64>>,
    angle_rad: f64,
    t: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let (u, v) = crate::symmetry::refine::perpendicular_basis(axis);
    let (tu, tv) = (t.dot(&u), t.dot(&v));
    let (c, s) = (angle_rad.cos(), angle_rad.sin());
    // (I − R) in the (u, v) basis: [[1 − c, s], [−s, 1 − c]]
    let det = (1.0 - c).powi(2) + s * s;
    if det < 1e-9 {
        return None;
    }
    let du = ((1.0 - c) * tu - s * tv) / det;
    let dv = (s * tu + (1.0 - c) * tv) / det;
    Some((u.into_inner() * du, v.into_inner() * dv))
}

/// The k-d tree over the target samples (ids are their indices).
fn target_tree(target: &[[f32; 3]]) -> KdTree<3> {
    KdTree::new(
        target
            .iter()
            .enumerate()
            .map(|(i, p)| (i as u32, *p))
            .collect(),
    )
}

/// Surface noise (units of d) over which a mesh's sampling weights go from its face areas to
/// the areas of its smoothed copy ([`Mesh::smoothed_face_areas`]), linearly: clean T-LESS meshes
/// carry a median of 0.00005 (obj 2, 3, 7, 8 0.0002–0.0005; obj 1, 9 and 10, with fine ribs,
/// 0.0007–0.003), decimated ones up to 0.0003, vertex noise of 0.3 mm 0.0007–0.0017.
pub const RESAMPLE_NOISE: [f64; 2] = [0.00035, 0.0007];

/// Taubin passes of the smoothed copy whose face areas weight a noisy mesh's samples.
const SMOOTHING_PASSES: usize = 5;

/// Radius (units of d) of the surface-noise quadrics, and the smallest of [`PCA_RADII`]: small
/// enough for T-LESS's features, large enough to hold a few dozen target samples.
pub const FINE_RADIUS: f64 = 0.015;

/// Radii (units of d) of the PCA normals of the slippage test: noise of 0.3–0.5 % d tilts the
/// fine ones by several degrees, the wide ones by about one.
pub const PCA_RADII: [f64; 3] = [FINE_RADIUS, 0.04, 0.08];

/// Faces that agree with their fine PCA normals to within this (median angle, degrees) are
/// exact facets and the slippage test reads them alone: generated shapes ≈ 0°, clean T-LESS
/// meshes 0–16° (most 1–5°), 0.1 % of d of vertex noise 2.6–4.9°.
pub const MAX_EXACT_FACE_ROUGHNESS_DEG: f64 = 0.5;

/// Median angle (degrees) between paired unit normals, sign ignored, zero normals skipped; 0 when
/// the lists differ in length or hold no pair.
fn median_angle_deg(a: &[Vector3<f32>], b: &[Vector3<f32>]) -> f64 {
    if a.len() != b.len() {
        return 0.0;
    }
    let mut angles: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.norm_squared() > 0.5 && y.norm_squared() > 0.5)
        .map(|(x, y)| (x.dot(y).abs().min(1.0) as f64).acos().to_degrees())
        .collect();
    if angles.is_empty() {
        return 0.0;
    }
    angles.sort_by(f64::total_cmp);
    angles[angles.len() / 2]
}

/// Shares of the probe points that slip under a continuous rotation
/// ([`SymmetryTest::slip_shares`]), by the normals used.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SlipShares {
    /// Face normals alone (`None` for a point cloud).
    pub face: Option<f64>,
    /// Points where the PCA normals over every radius of [`PCA_RADII`] slip.
    pub pca: f64,
    /// Points where every normal (face and PCA) slips: the statistic of the decision.
    pub used: f64,
}

/// Largest share of a point cloud that goes to the probe.
const CLOUD_PROBE_SHARE: usize = 3;

/// The rotation `r` about the line through `center + offset` as it acts on points relative to
/// `center` (units of d, the probe's and target's frame): x ↦ m x + shift.
fn turn_about_line(r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> (Matrix3<f32>, Vector3<f32>) {
    let m = r.to_rotation_matrix().matrix().cast::<f32>();
    let o = offset.cast::<f32>();
    (m, o - m * o)
}

/// The split of a point cloud into target and probe: a seeded shuffle, the first
/// min(`n_probe`, n/3) points the probe, the rest (at most `n_target`, the size of a mesh's
/// target sample) the target. The probe then meets the target at the cloud's own spacing, as a
/// mesh's independent samples do; a denser cloud is thinned to a mesh's density, where every
/// query costs what it does on a mesh.
fn split_cloud(
    mesh: &Mesh,
    n_target: usize,
    n_probe: usize,
    seed: u64,
) -> (Vec<Point3<f64>>, Vec<Point3<f64>>) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x0063_6c6f_7564);
    let mut pts = mesh.vertices().to_vec();
    let n = pts.len();
    let n_probe = (n / CLOUD_PROBE_SHARE).clamp(1, n_probe.max(1)).min(n);
    let keep = (n_probe + n_target.max(1)).min(n);
    // Partial Fisher–Yates over the points that are used.
    for i in 0..keep {
        let j = rng.random_range(i..n);
        pts.swap(i, j);
    }
    pts.truncate(keep);
    let target = pts.split_off(n_probe);
    let target = if target.is_empty() {
        pts.clone()
    } else {
        target
    };
    (target, pts)
}

/// Statistics of a distance sample (sorted in place).
pub fn stats_of(d: &mut [f64]) -> TestStats {
    if d.is_empty() {
        return TestStats::default();
    }
    d.sort_by(f64::total_cmp);
    let n = d.len() as f64;
    let q = |p: f64| d[((p * (d.len() - 1) as f64).round() as usize).min(d.len() - 1)];
    let within = |t: f64| d.partition_point(|&x| x <= t) as f64 / n;
    TestStats {
        mean: d.iter().sum::<f64>() / n,
        median: q(0.5),
        p90: q(0.9),
        max: d[d.len() - 1],
        within_1pct: within(0.01),
        within_2pct: within(0.02),
        within_4pct: within(0.04),
        sorted: d.to_vec(),
    }
}

/// A connected region of probe points that do not land on the surface.
#[derive(Debug, Clone, serde::Serialize)]
pub struct OutlierCluster {
    /// Share of all probe points in the cluster.
    pub share: f64,
    /// Largest distance of a member from the cluster's mean, in units of the diameter.
    pub radius: f64,
    /// Mean deviation of the members, in units of the diameter.
    pub mean_deviation: f64,
}

impl SymmetryTest {
    /// Probe points (relative to the centre, units of the diameter).
    pub fn probe_points(&self) -> &[Vector3<f32>] {
        &self.probe
    }

    /// Connected regions (single linkage with `link` in units of the diameter) of the probe points
    /// whose distance in `d` (from [`SymmetryTest::distances`] over all probes) exceeds `threshold`.
    /// Sorted by share, largest first.
    pub fn outlier_clusters(&self, d: &[f64], threshold: f64, link: f64) -> Vec<OutlierCluster> {
        let idx: Vec<usize> = (0..d.len().min(self.probe.len()))
            .filter(|&i| d[i] > threshold)
            .collect();
        if idx.is_empty() {
            return Vec::new();
        }
        let pts: Vec<[f32; 3]> = idx.iter().map(|&i| self.probe[i].into()).collect();
        let Ok(tree) = ImmutableKdTree::<f32, 3>::new_from_slice(&pts) else {
            return Vec::new();
        };
        let mut parent: Vec<usize> = (0..pts.len()).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let r2 = (link * link) as f32;
        for (i, p) in pts.iter().enumerate() {
            for hit in tree
                .query(p)
                .within::<SquaredEuclidean<f32>>(r2)
                .unsorted()
                .execute()
            {
                let j = hit.item as usize;
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        for i in 0..pts.len() {
            let root = find(&mut parent, i);
            groups.entry(root).or_default().push(i);
        }
        let n_probe = self.probe.len() as f64;
        let mut out: Vec<OutlierCluster> = groups
            .values()
            .map(|members| {
                let mean: Vector3<f32> = members
                    .iter()
                    .map(|&i| Vector3::from(pts[i]))
                    .sum::<Vector3<f32>>()
                    / members.len() as f32;
                let radius = members
                    .iter()
                    .map(|&i| (Vector3::from(pts[i]) - mean).norm())
                    .fold(0.0f32, f32::max) as f64;
                let mean_deviation =
                    members.iter().map(|&i| d[idx[i]]).sum::<f64>() / members.len() as f64;
                OutlierCluster {
                    share: members.len() as f64 / n_probe,
                    radius,
                    mean_deviation,
                }
            })
            .collect();
        out.sort_by(|a, b| b.share.total_cmp(&a.share));
        out
    }
}

#[cfg(test)]
mod line_step_tests {
    use super::*;
    use crate::mesh::shapes;
    use nalgebra::Unit;

    /// From a line through the wrong point, tilted to compensate (what a refinement of the
    /// direction alone returns there), ICP on the whole line returns to the box's 2-fold axis.
    #[test]
    fn icp_on_the_whole_line_leaves_the_tilted_line_through_the_wrong_point() {
        let mesh = shapes::cuboid(30.0, 20.0, 10.0, 8);
        let (c, _) = mesh.centroid();
        let test = SymmetryTest::new(&mesh, c, mesh.diameter(), 50_000, 4_000, 3);
        let tilt = 3f64.to_radians();
        let mut dir = Unit::new_normalize(Vector3::new(tilt.sin(), 0.0, tilt.cos()));
        let mut offset = Vector3::new(0.01, 0.004, 0.0);
        offset -= dir.into_inner() * dir.dot(&offset);
        for _ in 0..40 {
            let (d, o) = test
                .line_step(&dir, &offset, std::f64::consts::PI, usize::MAX, 0.03)
                .expect("inliers");
            (dir, offset) = (d, o);
        }
        assert!(dir.z > 0.3f64.to_radians().cos(), "{dir:?}");
        assert!(offset.norm() < 0.002, "{offset:?}");
    }
}

#[cfg(test)]
mod target_distances_tests {
    use super::*;
    use crate::mesh::shapes;
    use approx::assert_relative_eq;

    /// Moved by a true symmetry, target points meet the other target points as probe points
    /// do, so a close call may pool the two samples; a point the rotation leaves in place would
    /// find itself, and is left out.
    #[test]
    fn target_points_moved_by_a_true_symmetry_land_like_probe_points() {
        let cube = shapes::cuboid(10.0, 10.0, 10.0, 4);
        let (c, _) = cube.centroid();
        let test = SymmetryTest::new(&cube, c, cube.diameter(), 20_000, 4_000, 3);
        let zero = Vector3::zeros();
        let identity = UnitQuaternion::identity();
        assert!(test.target_distances(&identity, &zero, 6_000).is_empty());
        let quarter =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let probe = stats_of(&mut test.distances(&quarter, &zero, usize::MAX));
        let target = stats_of(&mut test.target_distances(&quarter, &zero, 6_000));
        // Only the points near the axis, where it pierces the top and bottom faces, are left out.
        assert!(target.sorted.len() > 5_800, "{}", target.sorted.len());
        assert_relative_eq!(target.median, probe.median, max_relative = 0.15);
        assert_relative_eq!(target.within_1pct, probe.within_1pct, epsilon = 0.02);
    }
}

#[cfg(test)]
mod nearest_tests {
    use super::*;
    use crate::mesh::shapes;
    use crate::so3::kdtree::dist2;
    use crate::symmetry::analysis::REFINE_CAP;
    use rand::{Rng, SeedableRng};

    /// The two grids and the tree answer a capped query exactly as a scan of every target point
    /// does, wherever the query lands: on the surface (the fine block), one to four fine cells
    /// off it (the coarse block), or farther (the tree, or the bound of the coarse rings).
    #[test]
    fn capped_distances_are_the_brute_force_nearest_at_every_cap() {
        let mesh = shapes::cuboid(30.0, 20.0, 10.0, 6);
        let (c, _) = mesh.centroid();
        let test = SymmetryTest::new(&mesh, c, mesh.diameter(), 20_000, 500, 5);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        for p in &test.probe {
            let off = Vector3::new(
                rng.random_range(-1.0f32..1.0),
                rng.random_range(-1.0f32..1.0),
                rng.random_range(-1.0f32..1.0),
            ) * rng.random_range(0.0f32..0.15);
            let q = p + off;
            let qa = [q.x, q.y, q.z];
            let best2 = test
                .target
                .iter()
                .map(|t| dist2(t, &qa))
                .fold(f32::INFINITY, f32::min);
            for cap in [0.01, REFINE_CAP, 0.04, DISTANCE_CAP] {
                let expected = if best2 < (cap * cap) as f32 {
                    (best2 as f64).sqrt().min(cap)
                } else {
                    cap
                };
                assert_eq!(test.nearest_capped(&q, cap), expected, "{q:?} cap {cap}");
            }
        }
    }
}
