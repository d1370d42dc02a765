//! The analysis of one mesh: its options and result types, [`analyze`] (the mesh's checks, the
//! tolerance floor, the spherical test, then the search, the order decision, the group closure
//! and, with [`AnalysisOptions::explain`], the evidence), and [`Ctx`], the state those steps
//! share, with the statistics every decision is made from.
//!
//! Entry points: [`analyze`], [`AnalysisOptions`] (with [`DEFAULT_MAX_ORDER`] and
//! [`MAX_ORDER_LIMIT`]), [`SymmetryAnalysis`] and [`SymmetryAxis`], [`analysis_floor`] (the
//! tolerance floor it holds a [`SymmetryTest`] to); crate-internal, [`Ctx`] with
//! [`Ctx::stats`], [`Ctx::passes`], [`Ctx::pass_stats`] and [`Ctx::continuous_stats`], and
//! [`Detection`], one raw detection before grouping. The other methods of [`Ctx`] follow the
//! decision's path: `search.rs` (candidates and refinement), `order.rs` (the order decision),
//! `closure.rs` (group closure and category) and `evidence.rs` (`--explain`).

use super::criteria::{FailureWatch, SymmetryCriteria, WATCH_EVERY};
use super::explain::{CriterionCheck, RotationEvidence};
use super::refine::AxisLine;
use super::test::{SymmetryTest, TestStats};
use super::{Category, SymmetrySet};
use crate::mesh::Mesh;
use crate::{Error, Result};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};

/// The tolerance floor (units of d) that a target's sample spacing sets, from the p95 of the
/// unmoved probe's nearest-target distances (`SymmetryTest::spacing_floor`).
///
/// A probe point moved by a true symmetry meets the target no closer than its sample spacing,
/// so the moderate band (from max(1 % d, floor)) must start beyond the spacing's own spread.
/// A mesh's 100 000 samples (p95 ≈ 0.005–0.007 d) are the density the criteria were calibrated
/// at: it keeps no spacing floor, and its reported floor stays exactly scale-free. A point
/// cloud's spacing is the sensor's: above 1 % d the floor is 1.5 × its p95 (a 30 000-point cloud
/// of T-LESS obj 11, p95 0.011 d, put 36 % of its true flip's points in a band starting at the
/// p95 itself, against the mesh's 13 %), but never more than 2 % d (half the band's outer edge
/// of 4 % d, so the band keeps its width) unless the p95 itself is.
fn spacing_floor(p95: f64, point_cloud: bool) -> f64 {
    const FACTOR: f64 = 1.5;
    const MAX_RAISED: f64 = 0.02;
    if !point_cloud {
        // Below 1 % d, the band starts at 1 % anyway and twice the noise floor (≈ the p95)
        // already bounds the median.
        return if p95 > 0.01 { p95 } else { 0.0 };
    }
    let raised = p95.max((FACTOR * p95).min(MAX_RAISED));
    if raised > 0.01 { raised } else { 0.0 }
}

/// The default [`AnalysisOptions::max_order`].
pub const DEFAULT_MAX_ORDER: u32 = 24;

/// The largest [`AnalysisOptions::max_order`] accepted: [`close_group`](super::close_group) holds at most 240
/// elements, the dihedral group D₁₂₀.
pub const MAX_ORDER_LIMIT: u32 = 120;

/// Options of [`analyze`].
#[derive(Debug, Clone)]
pub struct AnalysisOptions {
    /// Orders above this count as continuous (the paper's ρ, default 6).
    pub rho: u32,
    /// Largest finite order searched (default 24); an axis passing every order up to it and
    /// generic angles is truly continuous (`order: None`).
    pub max_order: u32,
    /// Target (k-d tree) sample count.
    pub n_target: usize,
    /// Probe sample count.
    pub n_probe: usize,
    /// Sampling seed; the analysis is deterministic for a seed.
    pub seed: u64,
    /// The symmetry decision.
    pub criteria: SymmetryCriteria,
    /// Relative tolerance floor (units of d): the moderate band of [`SymmetryCriteria::passes`]
    /// starts no lower than this, and it widens the median bound
    /// ([`SymmetryCriteria::median_limit`]).
    pub rel_floor: f64,
    /// The tolerance floor of a mesh is at least this many times its estimated surface noise
    /// ([`SymmetryTest::surface_noise`]): scanned and noisy meshes are not held to a tolerance
    /// below what their surface carries. A point cloud's noise is already in the distances of
    /// its unmoved samples, and so in its spacing floor: this factor does not apply to it.
    pub noise_factor: f64,
    /// An explicit absolute tolerance floor, millimetres (needs `mm_per_unit`); none by default:
    /// no tolerance depends on the object's absolute size.
    pub abs_floor_mm: Option<f64>,
    /// Millimetres per mesh unit (`--unit`); used only by `abs_floor_mm`.
    pub mm_per_unit: Option<f64>,
    /// Collect the evidence of every decision ([`SymmetryAnalysis::evidence`] and
    /// [`SymmetryAnalysis::near_symmetries`]; `--explain`); off by default, it costs a full
    /// test of each rotation it reports.
    pub explain: bool,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            rho: 6,
            max_order: DEFAULT_MAX_ORDER,
            n_target: 100_000,
            n_probe: 4000,
            seed: 7,
            criteria: SymmetryCriteria::default(),
            rel_floor: 0.0,
            noise_factor: 4.0,
            abs_floor_mm: None,
            mm_per_unit: None,
            explain: false,
        }
    }
}

/// One symmetry axis line (e and −e are one line).
#[derive(Debug, Clone, serde::Serialize)]
pub struct SymmetryAxis {
    /// Unit direction (sign canonicalised: first non-zero component positive, largest first).
    pub axis: Unit<Vector3<f64>>,
    /// A point on the axis line, in the mesh frame and unit.
    pub point: Point3<f64>,
    /// Measured order; `None` for a truly continuous axis.
    pub order: Option<u32>,
    /// Treated as continuous: order > ρ, or truly continuous.
    pub continuous: bool,
    /// Mean distance of the moved surface at the axis's generator rotation, in the mesh unit.
    pub residual: f64,
}

/// The result of [`analyze`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct SymmetryAnalysis {
    /// The rotation centre (centroid), mesh frame and unit.
    pub centroid: Point3<f64>,
    /// Which centroid was used.
    pub centroid_kind: crate::mesh::CentroidKind,
    /// BOP diameter (largest vertex distance), mesh unit.
    pub diameter: f64,
    /// Every symmetry axis line, sorted (continuous first, then by order descending, then by direction).
    pub axes: Vec<SymmetryAxis>,
    /// The paper's category.
    pub category: Category,
    /// The symmetry set for validation (continuous axes as circles).
    pub set: SymmetrySet,
    /// The finite rotation group found (all elements, identity first), about `centroid` —
    /// axes with order > ρ keep their finite rotations here.
    pub group: Vec<UnitQuaternion<f64>>,
    /// Sampling noise floor (units of d).
    pub noise_floor: f64,
    /// Estimated surface noise (units of d; see [`SymmetryTest::surface_noise`]).
    pub surface_noise: f64,
    /// The tolerance floor the criteria used (units of d; see [`AnalysisOptions::rel_floor`]).
    pub tolerance_floor: f64,
    /// How far the nearest-point distances fell short of the true distance at 4 % and 9.5 % of
    /// d (units of d), added back before the criteria ([`super::DistanceCalibration`]): zero on a
    /// clean surface.
    pub distance_shortfall: [f64; 2],
    /// With [`AnalysisOptions::explain`] (else empty): why each axis of `axes` (same order) was
    /// accepted, its generator's checks and margins (a continuous axis: a generic angle and the
    /// slippage share).
    pub evidence: Vec<RotationEvidence>,
    /// With [`AnalysisOptions::explain`] (else empty): the rejected candidates closest to
    /// passing, best margin first (at most 8): the
    /// screened seed directions whose refinement found no symmetry, and each finite axis's
    /// next order up (2n).
    pub near_symmetries: Vec<RotationEvidence>,
}

/// One raw detection before grouping.
#[derive(Debug, Clone)]
pub(super) struct Detection {
    pub(super) line: AxisLine,
    pub(super) order: Option<u32>,
    pub(super) residual: f64,
    /// Continuous only because no finite order's powers all landed on a line where some order
    /// above ρ beat its half step: a moved line may still resolve the order, so a finite
    /// detection of the same line replaces this one.
    pub(super) provisional: bool,
}

/// Finds every rotational symmetry of `mesh`, its category and its symmetry set.
pub fn analyze(mesh: &Mesh, opts: &AnalysisOptions) -> Result<SymmetryAnalysis> {
    if opts.max_order < 2 || opts.rho < 1 {
        return Err(Error::InvalidOption(
            "max_order must be ≥ 2 and rho ≥ 1".into(),
        ));
    }
    if opts.max_order > MAX_ORDER_LIMIT {
        return Err(Error::InvalidOption(format!(
            "max_order {} is above the limit {MAX_ORDER_LIMIT}: the group closure holds at most \
             240 rotations (the dihedral group of order {MAX_ORDER_LIMIT}), and orders above ρ count as continuous anyway",
            opts.max_order
        )));
    }
    // Every Mesh is valid (its constructors check, its fields are private): no empty or
    // inconsistent mesh reaches this point.
    let (centroid, centroid_kind) = mesh.centroid();
    let surface_centred = centroid_kind != crate::mesh::CentroidKind::Volume;
    let with_surface_bound;
    let opts = if !surface_centred {
        opts
    } else {
        with_surface_bound = AnalysisOptions {
            criteria: SymmetryCriteria {
                max_axis_offset: SURFACE_CENTROID_OFFSET_FACTOR * opts.criteria.max_axis_offset,
                ..opts.criteria.clone()
            },
            ..opts.clone()
        };
        &with_surface_bound
    };
    let diameter = mesh.diameter();
    if !(diameter.is_finite() && diameter > 0.0) {
        return Err(Error::mesh(
            mesh.source(),
            crate::error::MeshProblem::ZeroExtent,
        ));
    }
    let test = SymmetryTest::new(
        mesh,
        centroid,
        diameter,
        opts.n_target,
        opts.n_probe,
        opts.seed,
    );
    let abs_floor = analysis_floor(&test, opts, diameter)?;
    let raise = screen_raise(&test);
    let ctx = Ctx {
        test: &test,
        opts,
        abs_floor,
        screen_max: SCREEN_MAX + raise,
        refined_max: REFINED_MAX + raise,
        surface_centred,
    };

    // Spherical: generic rotations about generic axes all pass.
    let generic: Vec<UnitQuaternion<f64>> = [
        (0.3, 0.5, 0.8, 1.1),
        (-0.7, 0.2, 0.4, 2.3),
        (0.1, -0.9, 0.3, 0.7),
    ]
    .iter()
    .map(|&(x, y, z, a)| {
        UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::new(x, y, z)), a)
    })
    .collect();
    if generic.iter().all(|r| ctx.passes(r, &Vector3::zeros())) {
        return Ok(SymmetryAnalysis {
            centroid,
            centroid_kind,
            diameter,
            axes: Vec::new(),
            category: Category::Spherical,
            set: SymmetrySet {
                center: centroid,
                discrete: vec![UnitQuaternion::identity()],
                continuous_axis: None,
                spherical: true,
            },
            group: vec![UnitQuaternion::identity()],
            noise_floor: test.noise_floor,
            surface_noise: test.surface_noise,
            tolerance_floor: abs_floor,
            distance_shortfall: test.calibration().shortfalls(),
            evidence: Vec::new(),
            near_symmetries: Vec::new(),
        });
    }

    // The exact second moments of the surface (of the points, for a cloud): no sampling seed
    // moves the candidate axes.
    let pa = mesh.principal_axes(&centroid);
    let (detections, rejected_seeds) = ctx.search(&pa);
    let n_lines = detections.len();
    // Axis lines of several axes must meet in one point: the centroid. A lone axis keeps its
    // refined position.
    let detections: Vec<Detection> = if n_lines == 1 {
        detections
            .into_iter()
            .filter_map(|d| ctx.refine_offset(d))
            .collect()
    } else {
        detections
    };
    let mut analysis = ctx.assemble(mesh, centroid, centroid_kind, diameter, detections)?;
    if opts.explain {
        analysis.evidence = analysis
            .axes
            .iter()
            .map(|a| ctx.axis_evidence(&analysis, a))
            .collect();
        analysis.near_symmetries = ctx.near_symmetries(&analysis, &rejected_seeds);
    }
    Ok(analysis)
}

/// The absolute tolerance floor (units of d) that [`analyze`] holds the rotations of `test` to:
/// the options' floors and, for a mesh, [`AnalysisOptions::noise_factor`] × the surface noise,
/// or a point cloud's sample spacing where that is larger (a cloud's noise is in its spacing).
/// `diameter` is the mesh's, in its unit. An error for invalid floor options.
///
/// ```
/// use gpsym::mesh::shapes;
/// use gpsym::symmetry::{analysis_floor, AnalysisOptions, SymmetryTest};
/// let cube = shapes::cuboid(10.0, 10.0, 10.0, 4);
/// let (centre, _) = cube.centroid();
/// let d = cube.diameter();
/// // As the analysis samples it: 100 000 target and 4 000 probe points.
/// let test = SymmetryTest::new(&cube, centre, d, 100_000, 4_000, 7);
/// let floor = analysis_floor(&test, &AnalysisOptions::default(), d).unwrap();
/// // A clean mesh: 4 × its surface noise, far below the moderate band's 1 % of d.
/// assert!(floor < 0.001, "{floor}");
/// ```
pub fn analysis_floor(test: &SymmetryTest, opts: &AnalysisOptions, diameter: f64) -> Result<f64> {
    // A cloud's unmoved distances, and the spacing floor taken from them, hold its noise.
    Ok(
        tolerance_floor(opts, diameter, test.noise_beyond_identity())?
            .max(spacing_floor(test.spacing_floor, test.is_point_cloud())),
    )
}

/// The tolerance floor in units of d: the largest of [`AnalysisOptions::rel_floor`],
/// [`AnalysisOptions::noise_factor`] × the surface noise, and the explicit absolute floor.
fn tolerance_floor(opts: &AnalysisOptions, diameter: f64, surface_noise: f64) -> Result<f64> {
    let (rel, k) = (opts.rel_floor, opts.noise_factor);
    if !(rel.is_finite() && rel >= 0.0 && k.is_finite() && k >= 0.0) {
        return Err(Error::InvalidOption(
            "rel_floor and noise_factor must be finite and ≥ 0".into(),
        ));
    }
    let abs = match (opts.abs_floor_mm, opts.mm_per_unit) {
        (None, _) => 0.0,
        (Some(f), Some(u)) if f.is_finite() && f >= 0.0 && u.is_finite() && u > 0.0 => {
            f / (diameter * u)
        }
        (Some(_), Some(_)) => {
            return Err(Error::InvalidOption(
                "abs_floor_mm must be ≥ 0 and mm_per_unit > 0, both finite".into(),
            ));
        }
        (Some(_), None) => {
            return Err(Error::InvalidOption(
                "an absolute tolerance in mm needs the mesh unit (--unit)".into(),
            ));
        }
    };
    Ok(rel.max(k * surface_noise).max(abs))
}

/// How much a true symmetry's truncated mean exceeds the clean-mesh level (units of d): the
/// expected distance of a moved probe point — the identity's mean, with the surface noise of
/// both copies where the identity does not see it ([`SymmetryTest::noise_beyond_identity`]) —
/// beyond 0.003 d, the level on a clean mesh. The screening and refinement bounds are raised
/// by it.
fn screen_raise(test: &SymmetryTest) -> f64 {
    let noise2 = 2.0 * test.noise_beyond_identity().powi(2);
    ((test.identity_mean().powi(2) + noise2).sqrt() - 0.003).max(0.0)
}

/// The state every step of one analysis shares: the symmetry test of the mesh, the options
/// and the tolerances derived from them. Its methods are spread over the files of the
/// decision's path (see the module doc).
pub(super) struct Ctx<'a> {
    pub(super) test: &'a SymmetryTest,
    pub(super) opts: &'a AnalysisOptions,
    /// Absolute tolerance floor in units of the diameter.
    pub(super) abs_floor: f64,
    /// [`SCREEN_MAX`] and [`REFINED_MAX`], raised by [`screen_raise`].
    pub(super) screen_max: f64,
    pub(super) refined_max: f64,
    /// Whether the centre is a surface's centroid or a cloud's point mean rather than a
    /// solid's volume centroid: axis lines may then lie further off it.
    pub(super) surface_centred: bool,
}

/// Screening keeps candidates whose truncated mean is below this; true symmetries of T-LESS sit
/// below 0.01 even on the unrefined grid, generic rotations above 0.014.
const SCREEN_MAX: f64 = 0.016;
/// After refinement a line whose truncated mean exceeds this is dropped before the full test.
const REFINED_MAX: f64 = 0.012;

/// How much further from the axis the centroid of a surface (an open mesh) or a point cloud
/// may lie than a closed mesh's volume centroid ([`SymmetryCriteria::max_axis_offset`]): thin
/// features carry much surface and little volume, and pull the surface's centroid further.
/// The true axes of the T-LESS objects lie 1.6–2.1 × as far from their clouds' point means as
/// from their volume centroids (obj 12: 0.0118 against 0.0057 d).
pub(super) const SURFACE_CENTROID_OFFSET_FACTOR: f64 = 2.0;

/// Probe points of a line refinement ([`refine_line`](super::refine::refine_line)) and of each
/// offset step of `Ctx::move_line`.
pub(super) const REFINE_PROBES: usize = 800;
/// Distances are capped at this (units of d) in a refinement's truncated mean and in the cheap
/// first test of [`Ctx::pass_stats`].
pub(super) const REFINE_CAP: f64 = 0.03;
/// Probe points of the cheap first test of [`Ctx::pass_stats`].
pub(super) const CHEAP_PROBES: usize = 400;

/// A discrete test whose margin lies within ± this of the bounds is a close call
/// ([`Ctx::settled`]). A share near the 8 % bound of `beyond_4pct_share` scatters by
/// √(0.08 · 0.92 / 4000) ≈ 0.0043, a relative 0.054, from one draw of 4 000 probe points to the
/// next: T-LESS obj 21's near-flip (0.089 of the mesh beyond 4 % d) read 0.0765–0.080 and passed
/// on 10 of the 26 clean and noisy 200 000-point clouds of 13 seeds, each within 0.045 of the bound.
pub(super) const CLOSE_CALL_MARGIN: f64 = 0.1;
/// A close call is decided on the probe and this many times as many target points: four times
/// the sample, half the scatter.
pub(super) const CLOSE_CALL_EXTRA: usize = 3;

impl Ctx<'_> {
    pub(super) fn stats(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> TestStats {
        self.test.stats(r, offset)
    }

    pub(super) fn passes(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> bool {
        self.pass_stats(r, offset).is_some()
    }

    /// The full statistics of `r` when it passes [`SymmetryCriteria::passes`], else `None`: a
    /// close call's statistics are those of [`Self::settled`], over the larger sample.
    pub(super) fn pass_stats(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
    ) -> Option<TestStats> {
        // Cheap rejection first: a clear non-symmetry needs only a few hundred probe points,
        // whose measurements the full test then goes on from.
        let (mean, first) = self.test.capped_distances_below(
            r,
            offset,
            CHEAP_PROBES,
            REFINE_CAP,
            2.0 * self.refined_max,
        )?;
        if mean > 1.5 * self.refined_max {
            return None;
        }
        let d = self.watched_distances(r, offset, false, (&first, REFINE_CAP))?;
        let s = self.settled(r, offset, d);
        self.opts
            .criteria
            .passes(&s, self.test.noise_floor, self.abs_floor)
            .then_some(s)
    }

    /// The statistics the discrete test of `r` is decided on, from the probe's measured
    /// distances `d`: theirs, unless the decision is a close call (a margin within
    /// ±[`CLOSE_CALL_MARGIN`] of the bounds, where one draw of the probe decides by chance),
    /// then those of `d` pooled with [`CLOSE_CALL_EXTRA`] × as many target points moved
    /// ([`SymmetryTest::target_distances`]).
    pub(super) fn settled(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        mut d: Vec<f64>,
    ) -> TestStats {
        let s = self.test.stats_of_distances(d.clone());
        let margin = CriterionCheck::smallest_margin(&self.opts.criteria.checks(
            &s,
            self.test.noise_floor,
            self.abs_floor,
        ));
        if margin.abs() >= CLOSE_CALL_MARGIN {
            return s;
        }
        d.extend(
            self.test
                .target_distances(r, offset, CLOSE_CALL_EXTRA * d.len()),
        );
        self.test.stats_of_distances(d)
    }

    /// The statistics the discrete test of `r` is decided on ([`Self::settled`]), with no
    /// early exit: what `--explain` reports.
    pub(super) fn decision_stats(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
    ) -> TestStats {
        self.settled(r, offset, self.test.distances(r, offset, usize::MAX))
    }

    /// The full statistics of `r` when it passes [`SymmetryCriteria::passes_continuous`].
    pub(super) fn continuous_stats(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
    ) -> Option<TestStats> {
        let d = self.watched_distances(r, offset, true, (&[], 0.0))?;
        let s = self.test.stats_of_distances(d);
        self.opts
            .criteria
            .passes_continuous(&s, self.test.noise_floor, self.abs_floor)
            .then_some(s)
    }

    /// The measured distances of every probe point, or `None` as soon as a [`FailureWatch`]
    /// sees that the (continuous or discrete) test cannot pass; the discrete test's watch
    /// leaves the close calls to [`Self::settled`]. `known`: the first points' distances as
    /// measured up to a cap ([`SymmetryTest::distances_or_give_up`]).
    fn watched_distances(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        continuous: bool,
        known: (&[f64], f64),
    ) -> Option<Vec<f64>> {
        let mut watch = FailureWatch::new(
            &self.opts.criteria,
            self.test.noise_floor,
            self.abs_floor,
            self.test.n_probe(),
            continuous,
            if continuous { 0.0 } else { CLOSE_CALL_MARGIN },
            *self.test.calibration(),
        );
        self.test
            .distances_or_give_up(r, offset, WATCH_EVERY, watch.query_cap(), known, |d| {
                watch.fails(d)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::spacing_floor;
    use approx::assert_relative_eq;

    #[test]
    fn a_meshs_calibrated_spacing_sets_no_floor() {
        assert_eq!(spacing_floor(0.007, false), 0.0);
        assert_relative_eq!(spacing_floor(0.012, false), 0.012);
    }

    #[test]
    fn a_coarse_clouds_band_starts_beyond_its_spacing_but_keeps_its_width() {
        // A 100 000-point cloud: as a mesh.
        assert_eq!(spacing_floor(0.006, true), 0.0);
        // 30 000 points: 1.5 × the p95.
        assert_relative_eq!(spacing_floor(0.011, true), 0.0165);
        // 20 000 points: raised to 2 % d at most.
        assert_relative_eq!(spacing_floor(0.0156, true), 0.02);
        // 10 000 points: the p95 itself is above 2 % d.
        assert_relative_eq!(spacing_floor(0.0214, true), 0.0214);
    }
}
