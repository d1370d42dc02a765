//! The axis × order search: candidates from the inertia structure, screening, refinement,
//! order determination, group closure and the category.

use super::explain::{CriterionCheck, RotationEvidence};
use super::refine::{perpendicular_basis, refine_line, AxisLine};
use super::test::{stats_of, SymmetryTest, TestStats};
use super::{Category, SymmetrySet};
use crate::mesh::Mesh;
use crate::{Error, Result};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// When a rotation counts as a symmetry (distances in units of the diameter).
///
/// A rotation passes when the moved surface lands on the surface *at the sampling noise level*
/// except for localised features: the median distance stays near the noise floor, few points fall
/// in the band of moderate (1–4 % of d) deviation that a systematic mismatch fills, and the points
/// that deviate strongly are a minority. See docs/symmetry-test.md for the calibration.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SymmetryCriteria {
    /// Largest median distance, as a multiple of the noise floor.
    pub max_median_over_floor: f64,
    /// Absolute floor of the median test (units of d), for very finely sampled objects.
    pub min_median: f64,
    /// Largest share of points in the moderate band (1 %–4 % of d).
    pub max_moderate_share: f64,
    /// Smallest share of points within 4 % of d.
    pub min_within_4pct: f64,
    /// Continuous axes: smallest share of points within 4 % of d at generic angles.
    pub continuous_min_within_4pct: f64,
    /// Largest share of points farther than `far` from the surface: a handle or spout swept
    /// into empty space is not a small local feature, however little of the surface it is.
    pub max_far_share: f64,
    /// The "far" distance of `max_far_share`, units of d.
    pub far: f64,
    /// Largest distance of the axis line from the centroid (units of d): features heavy enough
    /// to pull the centroid off the axis are not small local features.
    pub max_axis_offset: f64,
    /// Continuous axes: largest share of the surface whose normal leans more than
    /// `slip_angle_deg` into the direction of motion (0 for a surface of revolution).
    pub max_slip_share: f64,
    /// Continuous axes: the lean angle of the slippage test, degrees.
    pub slip_angle_deg: f64,
    /// Continuous axes: largest median distance at generic angles, as a multiple of the noise floor.
    pub continuous_max_median_over_floor: f64,
    /// Continuous axes: the generic angles' median may exceed the noise floor by at most this
    /// (units of d).
    pub continuous_max_median_excess: f64,
}

impl Default for SymmetryCriteria {
    fn default() -> Self {
        SymmetryCriteria {
            max_median_over_floor: 2.0,
            min_median: 0.002,
            max_moderate_share: 0.16,
            min_within_4pct: 0.92,
            continuous_min_within_4pct: 0.85,
            max_axis_offset: 0.015,
            max_far_share: 0.028,
            far: 0.095,
            max_slip_share: 0.30,
            slip_angle_deg: 5.0,
            continuous_max_median_over_floor: 3.0,
            continuous_max_median_excess: 0.006,
        }
    }
}

impl SymmetryCriteria {
    /// True when `s` (with noise floor `floor`) is a symmetry. `abs_floor` is the absolute
    /// tolerance floor in units of the diameter: the moderate band starts at max(1 % d, floor)
    /// and the median may always reach half of it, so finely scanned small objects are not
    /// held to a tolerance below what their surface carries.
    pub fn passes(&self, s: &TestStats, floor: f64, abs_floor: f64) -> bool {
        self.checks(s, floor, abs_floor)
            .iter()
            .all(super::explain::CriterionCheck::holds)
    }

    /// The looser distance test applied at generic angles once the slippage test has shown the
    /// surface to be one of revolution (small systematic deviations of a nearly round body are
    /// accepted; features are still bounded by `min_within_4pct`).
    pub fn passes_continuous(&self, s: &TestStats, floor: f64, abs_floor: f64) -> bool {
        self.continuous_checks(s, floor, abs_floor)
            .iter()
            .all(super::explain::CriterionCheck::holds)
    }
}

impl SymmetryCriteria {
    /// Every bound loosened (`factor` > 1) or tightened (< 1) together (`--tolerance`): the
    /// bounds on distances, on shares of the surface (for the shares that must stay *within* a
    /// distance, the share allowed outside it), on the axis offset and on slippage are
    /// multiplied by `factor`; the distances that define the bands are kept.
    ///
    /// ```
    /// use gpsym::symmetry::SymmetryCriteria;
    /// let c = SymmetryCriteria::default();
    /// let loose = c.scaled(2.0);
    /// assert_eq!(loose.max_moderate_share, 2.0 * c.max_moderate_share);
    /// assert!((1.0 - loose.min_within_4pct - 2.0 * (1.0 - c.min_within_4pct)).abs() < 1e-12);
    /// ```
    pub fn scaled(&self, factor: f64) -> SymmetryCriteria {
        let share = |b: f64| (b * factor).min(1.0);
        let within = |b: f64| (1.0 - (1.0 - b) * factor).clamp(0.0, 1.0);
        SymmetryCriteria {
            max_median_over_floor: self.max_median_over_floor * factor,
            min_median: self.min_median * factor,
            max_moderate_share: share(self.max_moderate_share),
            min_within_4pct: within(self.min_within_4pct),
            continuous_min_within_4pct: within(self.continuous_min_within_4pct),
            max_far_share: share(self.max_far_share),
            far: self.far,
            max_axis_offset: self.max_axis_offset * factor,
            max_slip_share: share(self.max_slip_share),
            slip_angle_deg: self.slip_angle_deg,
            continuous_max_median_over_floor: self.continuous_max_median_over_floor * factor,
            continuous_max_median_excess: self.continuous_max_median_excess * factor,
        }
    }

    /// The median bound of [`Self::passes_continuous`]: `continuous_max_median_over_floor` ×
    /// the floor, but no more than `continuous_max_median_excess` above it (a coarse cloud's
    /// large floor would otherwise forgive a systematic mismatch), and never below
    /// `min_median` or half the tolerance floor.
    pub fn continuous_median_limit(&self, floor: f64, abs_floor: f64) -> f64 {
        (self.continuous_max_median_over_floor * floor)
            .min(floor + self.continuous_max_median_excess)
            .max(self.min_median)
            .max(0.5 * abs_floor)
    }
}

/// Counts over a growing distance sample (units of d) that tell, before the sample of `n` points
/// is complete, that a test of [`SymmetryCriteria`] can no longer pass: each count below only
/// grows as points are added, and it is compared with its bound plus a point of slack, so a
/// rotation given up here would fail the exact test on all `n` points too.
#[derive(Debug, Clone)]
struct FailureWatch {
    seen: usize,
    median_limit: f64,
    lo: f64,
    hi: f64,
    far: f64,
    /// Bounds as point counts (exceeding one means failure).
    max_above_median: usize,
    max_moderate: f64,
    max_outside: f64,
    max_far: f64,
    above_median: usize,
    moderate: usize,
    outside: usize,
    beyond_far: usize,
}

impl FailureWatch {
    /// The watch for [`SymmetryCriteria::passes`] (`continuous == false`) or
    /// [`SymmetryCriteria::passes_continuous`] over `n` points.
    fn new(c: &SymmetryCriteria, floor: f64, abs_floor: f64, n: usize, continuous: bool) -> Self {
        let nf = n as f64;
        let (median_limit, lo, hi, min_within, max_moderate) = if continuous {
            (
                c.continuous_median_limit(floor, abs_floor),
                f64::INFINITY,
                0.04f64.max(abs_floor),
                c.continuous_min_within_4pct,
                f64::INFINITY,
            )
        } else {
            let lo = abs_floor.max(0.01);
            (
                (c.max_median_over_floor * floor)
                    .max(c.min_median)
                    .max(0.5 * abs_floor),
                lo,
                0.04f64.max(lo),
                c.min_within_4pct,
                c.max_moderate_share * nf + 1.0,
            )
        };
        FailureWatch {
            seen: 0,
            median_limit,
            lo,
            hi,
            far: c.far,
            // The median is the sorted sample's element n/2: it exceeds the limit once
            // n − n/2 points do.
            max_above_median: n - n / 2,
            max_moderate,
            max_outside: (1.0 - min_within) * nf + 1.0,
            max_far: c.max_far_share * nf + 1.0,
            above_median: 0,
            moderate: 0,
            outside: 0,
            beyond_far: 0,
        }
    }

    /// Takes in the points of `d` not seen yet; true once failure is certain.
    fn fails(&mut self, d: &[f64]) -> bool {
        for &x in d.iter().skip(self.seen) {
            self.above_median += usize::from(x > self.median_limit);
            self.moderate += usize::from(x > self.lo && x <= self.hi);
            self.outside += usize::from(x > self.hi);
            self.beyond_far += usize::from(x > self.far);
        }
        self.seen = self.seen.max(d.len());
        self.above_median > self.max_above_median
            || self.moderate as f64 > self.max_moderate
            || self.outside as f64 > self.max_outside
            || self.beyond_far as f64 > self.max_far
    }
}

/// Probe points between two checks of a [`FailureWatch`].
const WATCH_EVERY: usize = 250;

/// The default [`AnalysisOptions::max_order`].
pub const DEFAULT_MAX_ORDER: u32 = 24;

/// The largest [`AnalysisOptions::max_order`] accepted: [`close_group`] holds at most 240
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
    /// starts no lower than this, and the median may reach half of it.
    pub rel_floor: f64,
    /// The tolerance floor is at least this many times the estimated surface noise
    /// ([`SymmetryTest::surface_noise`]): scanned and noisy meshes are not held to a tolerance
    /// below what their surface carries.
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
struct Detection {
    line: AxisLine,
    order: Option<u32>,
    residual: f64,
    /// Continuous only because no finite order's powers all landed on a line where some order
    /// above ρ beat its half step: a moved line may still resolve the order, so a finite
    /// detection of the same line replaces this one.
    provisional: bool,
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
    // The fields of a mesh are public: check its invariants here, so that no inconsistent mesh
    // (empty, indices out of range, non-finite, degenerate) reaches code that relies on them.
    mesh.validate()?;
    let (centroid, centroid_kind) = mesh.centroid();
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
    // A coarse cloud's probe meets its target no closer than the cloud's spacing. Below 1 % d
    // (every mesh's 100 000 samples) it would change nothing — the band starts at 1 % anyway,
    // and twice the noise floor (≈ the p95 spacing) exceeds half of it —, so it is left out and
    // the reported floor stays exactly scale-free.
    let spacing = Some(test.spacing_floor)
        .filter(|&s| s > 0.01)
        .unwrap_or(0.0);
    let abs_floor = tolerance_floor(opts, diameter, test.surface_noise)?.max(spacing);
    let raise = screen_raise(&test, mesh.is_point_cloud());
    let ctx = Ctx {
        test: &test,
        opts,
        abs_floor,
        screen_max: SCREEN_MAX + raise,
        refined_max: REFINED_MAX + raise,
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
            evidence: Vec::new(),
            near_symmetries: Vec::new(),
        });
    }

    let pa = mesh
        .sample_surface(opts.n_probe, opts.seed ^ 0x51)
        .principal_axes(&centroid);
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

/// A screened seed direction and its screened order whose refinement found no symmetry.
type RejectedSeed = (Unit<Vector3<f64>>, u32);

/// The most [`SymmetryAnalysis::near_symmetries`] reported.
const MAX_NEAR_SYMMETRIES: usize = 8;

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
            ))
        }
        (Some(_), None) => {
            return Err(Error::InvalidOption(
                "an absolute tolerance in mm needs the mesh unit (--unit)".into(),
            ))
        }
    };
    Ok(rel.max(k * surface_noise).max(abs))
}

/// How much a true symmetry's truncated mean exceeds the clean-mesh level (units of d): the
/// expected distance of a moved probe point — the identity's mean, with the surface noise of
/// both copies where the probe and target lie on the same noisy triangles (a mesh; a cloud's
/// identity distance holds its noise already) — beyond 0.003 d, the level on a clean mesh.
/// The screening and refinement bounds are raised by it.
fn screen_raise(test: &SymmetryTest, cloud: bool) -> f64 {
    let noise2 = if cloud {
        0.0
    } else {
        2.0 * test.surface_noise.powi(2)
    };
    ((test.identity_mean().powi(2) + noise2).sqrt() - 0.003).max(0.0)
}

struct Ctx<'a> {
    test: &'a SymmetryTest,
    opts: &'a AnalysisOptions,
    /// Absolute tolerance floor in units of the diameter.
    abs_floor: f64,
    /// [`SCREEN_MAX`] and [`REFINED_MAX`], raised by [`screen_raise`].
    screen_max: f64,
    refined_max: f64,
}

const SCREEN_PROBES: usize = 256;
const SCREEN_CAP: f64 = 0.03;
/// Screening keeps candidates whose truncated mean is below this; true symmetries of T-LESS sit
/// below 0.01 even on the unrefined grid, generic rotations above 0.014.
const SCREEN_MAX: f64 = 0.016;
/// After refinement a line whose truncated mean exceeds this is dropped before the full test.
const REFINED_MAX: f64 = 0.012;
const MAX_SEEDS: usize = 6;
/// The half step π/n of a continuous axis must land at least this much (units of d) worse than
/// the identity before the order n may beat it ([`Ctx::high_order_beating_half_step`]).
const MIN_GENERIC_EXCESS: f64 = 0.001;
const REFINE_PROBES: usize = 800;
const REFINE_CAP: f64 = 0.03;

impl Ctx<'_> {
    fn stats(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> TestStats {
        self.test.stats(r, offset)
    }

    fn passes(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> bool {
        self.pass_stats(r, offset).is_some()
    }

    /// The full statistics of `r` when it passes [`SymmetryCriteria::passes`], else `None`.
    fn pass_stats(&self, r: &UnitQuaternion<f64>, offset: &Vector3<f64>) -> Option<TestStats> {
        // Cheap rejection first: a clear non-symmetry needs only a few hundred probe points.
        if self
            .test
            .truncated_mean(r, offset, 400, REFINE_CAP, 2.0 * self.refined_max)
            > 1.5 * self.refined_max
        {
            return None;
        }
        let s = self.watched_stats(r, offset, false)?;
        self.opts
            .criteria
            .passes(&s, self.test.noise_floor, self.abs_floor)
            .then_some(s)
    }

    /// The full statistics of `r` when it passes [`SymmetryCriteria::passes_continuous`].
    fn continuous_stats(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
    ) -> Option<TestStats> {
        let s = self.watched_stats(r, offset, true)?;
        self.opts
            .criteria
            .passes_continuous(&s, self.test.noise_floor, self.abs_floor)
            .then_some(s)
    }

    /// Full statistics over every probe point, or `None` as soon as a [`FailureWatch`] sees
    /// that the (continuous or discrete) test cannot pass.
    fn watched_stats(
        &self,
        r: &UnitQuaternion<f64>,
        offset: &Vector3<f64>,
        continuous: bool,
    ) -> Option<TestStats> {
        let mut watch = FailureWatch::new(
            &self.opts.criteria,
            self.test.noise_floor,
            self.abs_floor,
            self.test.n_probe(),
            continuous,
        );
        let mut d = self
            .test
            .distances_or_give_up(r, offset, WATCH_EVERY, |d| watch.fails(d))?;
        Some(stats_of(&mut d))
    }

    /// The evidence of the rotation by `angle` about the line through `point` along `axis`
    /// under the discrete test: the cheap first test of [`Self::pass_stats`] and the checks of
    /// [`SymmetryCriteria::passes`].
    fn discrete_evidence(
        &self,
        an: &SymmetryAnalysis,
        axis: &Unit<Vector3<f64>>,
        point: &Point3<f64>,
        angle: f64,
        order: u32,
    ) -> RotationEvidence {
        let offset = (point - an.centroid) / an.diameter;
        let r = UnitQuaternion::from_axis_angle(axis, angle);
        let s = self.stats(&r, &offset);
        let screen = self
            .test
            .truncated_mean(&r, &offset, 400, REFINE_CAP, 2.0 * self.refined_max);
        let mut checks = vec![CriterionCheck::at_most(
            "screen_mean",
            screen,
            1.5 * self.refined_max,
        )];
        checks.extend(
            self.opts
                .criteria
                .checks(&s, self.test.noise_floor, self.abs_floor),
        );
        RotationEvidence::new(
            arr3(axis),
            [point.x, point.y, point.z],
            angle.to_degrees(),
            Some(order),
            "discrete",
            s.mean,
            checks,
        )
    }

    /// Why `axis` was accepted: its generator under the discrete test, or, for a truly
    /// continuous axis, the first generic angle under the continuous test and its slippage.
    fn axis_evidence(&self, an: &SymmetryAnalysis, axis: &SymmetryAxis) -> RotationEvidence {
        let crit = &self.opts.criteria;
        let Some(n) = axis.order else {
            let offset = (axis.point - an.centroid) / an.diameter;
            let angle = self.generic_angles()[0];
            let s = self.stats(&UnitQuaternion::from_axis_angle(&axis.axis, angle), &offset);
            let mut checks: Vec<CriterionCheck> = crit
                .continuous_checks(&s, self.test.noise_floor, self.abs_floor)
                .to_vec();
            if let Some(slip) =
                self.test
                    .slip_share(&axis.axis, &offset, crit.slip_angle_deg.to_radians())
            {
                checks.push(CriterionCheck::at_most(
                    "slip_share",
                    slip,
                    crit.max_slip_share,
                ));
            }
            return RotationEvidence::new(
                arr3(&axis.axis),
                [axis.point.x, axis.point.y, axis.point.z],
                angle.to_degrees(),
                None,
                "continuous",
                s.mean,
                checks,
            );
        };
        self.discrete_evidence(an, &axis.axis, &axis.point, TAU / n as f64, n)
    }

    /// The rejected candidates closest to passing: each rejected seed at its screened order,
    /// and each finite axis at twice its order (within `max_order`); rotations the group
    /// already holds are left out, and one that passes every check but did not close into
    /// the group is marked `group_closure`.
    fn near_symmetries(
        &self,
        an: &SymmetryAnalysis,
        rejected: &[RejectedSeed],
    ) -> Vec<RotationEvidence> {
        let mut tried: Vec<(Unit<Vector3<f64>>, Point3<f64>, u32)> = rejected
            .iter()
            .map(|&(dir, n)| (dir, an.centroid, n.max(2)))
            .collect();
        for a in &an.axes {
            if let Some(n) = a.order.filter(|&n| 2 * n <= self.opts.max_order) {
                tried.push((a.axis, a.point, 2 * n));
            }
        }
        let in_group = |axis: &Unit<Vector3<f64>>, n: u32| {
            let r = UnitQuaternion::from_axis_angle(axis, TAU / n as f64);
            an.group.iter().any(|g| g.angle_to(&r) < 2e-2)
                || an
                    .set
                    .continuous_axis
                    .is_some_and(|c| c.dot(axis).abs() > 0.9995)
        };
        let mut out: Vec<RotationEvidence> = tried
            .par_iter()
            .filter(|(axis, _, n)| !in_group(axis, *n))
            .map(|(axis, point, n)| {
                let mut e = self.discrete_evidence(an, axis, point, TAU / *n as f64, *n);
                if e.accepted {
                    e.accepted = false;
                    e.rejected_by.push("group_closure");
                }
                e
            })
            .collect();
        out.sort_by(|a, b| {
            b.margin.total_cmp(&a.margin).then(
                a.axis
                    .partial_cmp(&b.axis)
                    .unwrap_or(std::cmp::Ordering::Equal),
            )
        });
        out.truncate(MAX_NEAR_SYMMETRIES);
        out
    }

    fn rot(line: &AxisLine, angle: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&line.dir, angle)
    }

    /// Candidate axis directions with the orders worth testing, from the inertia structure:
    /// every symmetry maps the principal axes onto themselves, so with three distinct variances
    /// only 2-fold flips about the principal axes are possible; with one degenerate pair, any
    /// order about the unique axis and flips in the degenerate plane; with full degeneracy,
    /// anything (searched over a hemisphere).
    fn search(&self, pa: &crate::mesh::PrincipalAxes) -> (Vec<Detection>, Vec<RejectedSeed>) {
        let v = pa.variances;
        let scale = v[2].max(1e-300);
        let tau = 0.12;
        let deg01 = (v[1] - v[0]) / scale < tau;
        let deg12 = (v[2] - v[1]) / scale < tau;
        // Screening looks at orders up to 6: smaller angles move the surface too little to tell
        // a symmetry from a near miss. Higher orders are decided on the refined line.
        let all_orders: Vec<u32> = (2..=self.opts.max_order.min(6)).collect();
        let mut candidates: Vec<(Unit<Vector3<f64>>, Vec<u32>)> = Vec::new();
        let cone = |e: &Unit<Vector3<f64>>,
                    orders: &[u32],
                    out: &mut Vec<(Unit<Vector3<f64>>, Vec<u32>)>| {
            out.push((*e, orders.to_vec()));
            let (u, w) = perpendicular_basis(e);
            for ring in [0.05f64, 0.10, 0.15] {
                let n = (ring * 60.0) as usize;
                for k in 0..n {
                    let phi = TAU * k as f64 / n as f64;
                    let d = e.into_inner()
                        + (u.into_inner() * phi.cos() + w.into_inner() * phi.sin()) * ring;
                    out.push((Unit::new_normalize(d), orders.to_vec()));
                }
            }
        };
        let circle = |e: &Unit<Vector3<f64>>, out: &mut Vec<(Unit<Vector3<f64>>, Vec<u32>)>| {
            let (u, w) = perpendicular_basis(e);
            for k in 0..360 {
                let phi = PI * k as f64 / 360.0;
                out.push((
                    Unit::new_normalize(u.into_inner() * phi.cos() + w.into_inner() * phi.sin()),
                    vec![2],
                ));
            }
        };
        match (deg01, deg12) {
            (true, true) => {
                for d in crate::so3::fibonacci_sphere(6000)
                    .into_iter()
                    .filter(|d| d.z > 0.0 || (d.z == 0.0 && d.y >= 0.0))
                {
                    candidates.push((Unit::new_normalize(d), vec![2, 3, 4, 5, 6]));
                }
                for a in &pa.axes {
                    cone(a, &all_orders, &mut candidates);
                }
            }
            (true, false) => {
                cone(&pa.axes[2], &all_orders, &mut candidates);
                circle(&pa.axes[2], &mut candidates);
            }
            (false, true) => {
                cone(&pa.axes[0], &all_orders, &mut candidates);
                circle(&pa.axes[0], &mut candidates);
            }
            (false, false) => {
                for a in &pa.axes {
                    cone(a, &[2], &mut candidates);
                }
            }
        }
        // Screen: the best order per candidate direction by a cheap truncated mean.
        let screened: Vec<(Unit<Vector3<f64>>, f64, u32)> = candidates
            .par_iter()
            .filter_map(|(dir, orders)| {
                let line = AxisLine {
                    dir: *dir,
                    offset: Vector3::zeros(),
                };
                let best = orders
                    .iter()
                    .map(|&n| -> (f64, u32) {
                        let r = Self::rot(&line, TAU / n as f64);
                        // Two stages: most candidates are rejected on a couple of dozen points.
                        let quick = self.test.truncated_mean(
                            &r,
                            &line.offset,
                            48,
                            SCREEN_CAP,
                            1.25 * self.screen_max,
                        );
                        if quick > 1.25 * self.screen_max {
                            return (f64::INFINITY, n);
                        }
                        (
                            self.test.truncated_mean(
                                &r,
                                &line.offset,
                                SCREEN_PROBES,
                                SCREEN_CAP,
                                self.screen_max,
                            ),
                            n,
                        )
                    })
                    .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
                (best.0 < self.screen_max).then_some((*dir, best.0, best.1))
            })
            .collect();
        // Cluster unsigned directions (best first), then refine and decide each cluster.
        let mut order: Vec<usize> = (0..screened.len()).collect();
        order.sort_by(|&a, &b| screened[a].1.total_cmp(&screened[b].1).then(a.cmp(&b)));
        let mut seeds: Vec<(Unit<Vector3<f64>>, u32)> = Vec::new();
        for i in order {
            let d = screened[i].0;
            if seeds
                .iter()
                .all(|s| s.0.dot(&d).abs() < (8f64).to_radians().cos())
            {
                seeds.push((d, screened[i].2));
                if seeds.len() == MAX_SEEDS {
                    break;
                }
            }
        }
        // The unique principal axis of a degenerate pair may carry any order, also ones with no
        // divisor up to 6 (7, 11, 13, ...) that the screen above does not look at: seed it with
        // its best order over the whole range.
        let unique = match (deg01, deg12) {
            (true, false) => Some(pa.axes[2]),
            (false, true) => Some(pa.axes[0]),
            _ => None,
        };
        if let Some(e) = unique {
            if seeds
                .iter()
                .all(|s| s.0.dot(&e).abs() < (8f64).to_radians().cos())
            {
                let line = AxisLine {
                    dir: e,
                    offset: Vector3::zeros(),
                };
                let best = (2..=self.opts.max_order)
                    .map(|n| {
                        (
                            self.test.truncated_mean(
                                &Self::rot(&line, TAU / n as f64),
                                &line.offset,
                                SCREEN_PROBES,
                                SCREEN_CAP,
                                self.screen_max,
                            ),
                            n,
                        )
                    })
                    .fold((f64::INFINITY, 2), |a, b| if b.0 < a.0 { b } else { a });
                if best.0 < self.screen_max {
                    seeds.insert(0, (e, best.1));
                }
            }
        }
        // Best seeds first, two at a time; a seed within 8° of a line already found is skipped.
        let mut out: Vec<Detection> = Vec::new();
        let mut rejected: Vec<RejectedSeed> = Vec::new();
        for chunk in seeds.chunks(2) {
            let todo: Vec<(Unit<Vector3<f64>>, u32)> = chunk
                .iter()
                .copied()
                .filter(|(d, _)| {
                    out.iter()
                        .all(|o| o.line.dir.dot(d).abs() < (8f64).to_radians().cos())
                })
                .collect();
            let decided: Vec<(RejectedSeed, Option<Detection>)> = todo
                .par_iter()
                .map(|&(d, n)| ((d, n), self.redetect(d, n)))
                .collect();
            for (seed, detection) in decided {
                match detection {
                    Some(det) => out.push(det),
                    None => rejected.push(seed),
                }
            }
        }
        // Refinement can pull two seeds onto one line: keep the better, and a resolved order
        // before a provisional continuous one.
        out.sort_by(|a, b| {
            a.provisional
                .cmp(&b.provisional)
                .then(a.residual.total_cmp(&b.residual))
        });
        let mut unique: Vec<Detection> = Vec::new();
        for d in out {
            if unique
                .iter()
                .all(|u| u.line.dir.dot(&d.line.dir).abs() < (3f64).to_radians().cos())
            {
                unique.push(d);
            }
        }
        (unique, rejected)
    }

    /// Refines an axis direction (screened best at order `screen_order`) and decides its order.
    fn redetect(&self, dir: Unit<Vector3<f64>>, screen_order: u32) -> Option<Detection> {
        let start = AxisLine {
            dir,
            offset: Vector3::zeros(),
        };
        let screen_order = screen_order.max(2);
        // A seed screened at an order above 6 (the unique principal axis, screened over every
        // order) refines only on the turns of its own group: the loose screen passes a half
        // turn of a 13-flute column, and refining on it tilted the axis 0.33°.
        let mut angle_set: Vec<f64> = self
            .refinement_angles(&start)
            .into_iter()
            .filter(|&a| {
                let m = (TAU / a).round() as u32;
                screen_order <= 6 || (m >= 2 && screen_order.is_multiple_of(m))
            })
            .collect();
        let seed_angle = TAU / screen_order as f64;
        // Without a quarter, third or half turn, refine on the screened order's own large
        // turns: its generator alone moves the surface too little to hold the direction.
        let candidate_turns = if angle_set.iter().any(|&a| a >= TAU / 4.0 - 1e-9) {
            vec![seed_angle]
        } else {
            large_turns(screen_order)
        };
        for a in candidate_turns {
            if !angle_set.iter().any(|b| (a - b).abs() < 1e-9) {
                angle_set.push(a);
            }
        }
        // A seed that only passed at a small angle (order > 6) is refined on that angle alone.
        // Cheap gate: the seed must improve to a plausible score on a small probe set first.
        let (coarse, coarse_score) =
            refine_line(self.test, start, &angle_set, false, 300, REFINE_CAP, 0.02);
        if coarse_score > 2.0 * self.refined_max {
            return None;
        }
        let (line, score) = refine_line(
            self.test,
            coarse,
            &angle_set,
            false,
            REFINE_PROBES,
            REFINE_CAP,
            0.005,
        );
        if score > 2.0 * self.refined_max {
            return None;
        }
        let line = AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        };
        let mut provisional = None;
        if score <= self.refined_max {
            match self.decide_order(line) {
                Some(d) if d.provisional => provisional = Some(d),
                Some(d) => return Some(self.refine_on_large_turns(d, &angle_set)),
                None => {}
            }
        }
        // The centroid can sit off the axis (asymmetric features shift the mass): move the line.
        let line = self.move_line(line, &angle_set);
        match self.decide_order(line) {
            Some(d) if !d.provisional => Some(self.refine_on_large_turns(d, &angle_set)),
            moved => provisional.or(moved),
        }
    }

    /// A line refined on a small angle only (an order above 4 found by screening at 2π/n) is
    /// refined again, once its order n is known, on the rotations of C_n nearest to a half, a
    /// third and a quarter turn, and its order decided again: a small rotation moves the surface
    /// too little to hold the direction, and the larger powers of 2π/n then land worse than
    /// the generator. The new line replaces the old one when it keeps the order.
    fn refine_on_large_turns(&self, d: Detection, refined_on: &[f64]) -> Detection {
        let Some(n) = d.order else { return d };
        let turns = large_turns(n);
        if turns
            .iter()
            .all(|t| refined_on.iter().any(|a| (a - t).abs() < 1e-9))
        {
            return d;
        }
        let (line, _) = refine_line(
            self.test,
            d.line,
            &turns,
            false,
            REFINE_PROBES,
            REFINE_CAP,
            0.003,
        );
        let line = AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        };
        match self.decide_order(line) {
            Some(better) if better.order == d.order => better,
            _ => d,
        }
    }

    /// Moves the axis line to where the rotated surface lands best: ICP-style offset updates
    /// alternating with a direction refinement.
    fn move_line(&self, mut line: AxisLine, angles: &[f64]) -> AxisLine {
        let big: Vec<f64> = angles.iter().copied().filter(|a| *a > 0.5).collect();
        let angles_for_offset = if big.is_empty() { vec![PI] } else { big };
        for round in 0..2 {
            for _ in 0..4 {
                let mut o = Vector3::zeros();
                for &a in &angles_for_offset {
                    o += self
                        .test
                        .offset_step(&line.dir, &line.offset, a, REFINE_PROBES, 0.02);
                }
                line.offset = o / angles_for_offset.len() as f64;
            }
            if round == 0 {
                let (l, _) = refine_line(
                    self.test,
                    line,
                    angles,
                    false,
                    REFINE_PROBES,
                    REFINE_CAP,
                    0.003,
                );
                line = l;
            }
        }
        AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        }
    }

    /// Final refinement of a lone axis: the line may move off the centroid. A finite order n
    /// refines on its rotations nearest to a half, a third and a quarter turn: the generator
    /// 2π/n of a high order moves the surface too little to hold the direction (a 21-tooth
    /// gear's axis tilted 0.3° on 2π/21 and then passed only as 3-fold).
    fn refine_offset(&self, d: Detection) -> Option<Detection> {
        let angles = match d.order {
            None => vec![PI, TAU / 3.0, 1.0],
            Some(n) => large_turns(n),
        };
        let line = self.move_line(d.line, &angles);
        match self.decide_order(line) {
            Some(moved) if !moved.provisional || d.provisional => Some(moved),
            _ => Some(d),
        }
    }

    /// The angles to refine a line on: the passing ones among 180°, 120°, 90° (large angles
    /// constrain the axis best), else the largest passing angle 2π/n.
    fn refinement_angles(&self, line: &AxisLine) -> Vec<f64> {
        let screen = |n: u32| {
            let a = TAU / n as f64;
            self.test.truncated_mean(
                &Self::rot(line, a),
                &line.offset,
                SCREEN_PROBES,
                SCREEN_CAP,
                self.screen_max,
            ) < self.screen_max
        };
        let large: Vec<f64> = [2u32, 3, 4]
            .iter()
            .filter(|&&n| screen(n))
            .map(|&n| TAU / n as f64)
            .collect();
        if !large.is_empty() {
            return large;
        }
        // Small angles move little and pass any loose screen: only orders up to 6 guide refinement.
        (5..=6)
            .find(|&n| screen(n))
            .map(|n| vec![TAU / n as f64])
            .unwrap_or_default()
    }

    /// The order of a refined line: the continuous test, then the passing orders and closure
    /// (every power of the generator must pass).
    fn decide_order(&self, line: AxisLine) -> Option<Detection> {
        let crit = &self.opts.criteria;
        if line.offset.norm() > crit.max_axis_offset {
            return None;
        }
        // Continuous first: a surface of revolution (slippage) that also lands on itself at
        // generic angles. Without normals (no probe point has neighbours enough for PCA) every
        // generic angle must pass the strict test.
        let generic = self.generic_angles();
        let slip = self
            .test
            .slip_share(&line.dir, &line.offset, crit.slip_angle_deg.to_radians());
        // The generic angles' statistics, when every one passes (the first one's mean is the
        // residual of a continuous detection).
        let generic_stats: Option<Vec<TestStats>> = match slip {
            Some(slip) if slip <= crit.max_slip_share => generic
                .iter()
                .map(|&a| self.continuous_stats(&Self::rot(&line, a), &line.offset))
                .collect(),
            Some(_) => None,
            None => generic
                .iter()
                .map(|&a| self.pass_stats(&Self::rot(&line, a), &line.offset))
                .collect(),
        };
        let Some(generic_stats) = generic_stats else {
            return self.decide_finite_order(line, slip.is_none());
        };
        let as_continuous = Detection {
            line,
            order: None,
            residual: generic_stats[0].mean,
            provisional: false,
        };
        let Some(n) = self.high_order_beating_half_step(&line) else {
            return Some(as_continuous);
        };
        // The line was refined on small or foreign angles (the generic ones pass): hold its
        // direction and position with C_n's large turns before the powers of 2π/n are
        // compared. A point cloud's centroid is itself a sample mean (≈ 0.2 % d off the axis
        // for 30 000 points), enough to fail the powers of a 23-tooth gear's hub side.
        let (refined, _) = refine_line(
            self.test,
            line,
            &large_turns(n),
            true,
            REFINE_PROBES,
            REFINE_CAP,
            0.003,
        );
        let refined = AxisLine {
            dir: canonical(refined.dir),
            offset: refined.offset,
        };
        // No order whose powers all land: the line stays what the continuous test found (a
        // noisy ribbed body, T-LESS obj 3 at 0.4 mm, was otherwise lost altogether).
        self.decide_finite_order(refined, slip.is_none())
            .or_else(|| self.decide_finite_order(line, slip.is_none()))
            .or(Some(Detection {
                provisional: true,
                ..as_continuous
            }))
    }

    /// The angles at which a continuous axis must land on itself: none of them near a rotation
    /// of small order.
    fn generic_angles(&self) -> [f64; 4] {
        [
            137.507_764f64.to_radians(),
            1.0,
            TAU / (2 * self.opts.max_order + 1) as f64,
            0.3,
        ]
    }

    /// The finite order of a line that is not a surface of revolution: the largest order whose
    /// every power lands as well as the best one. `no_normals`: the slippage test could not be
    /// read, and a line that passes every order counts as continuous.
    fn decide_finite_order(&self, line: AxisLine, no_normals: bool) -> Option<Detection> {
        let max = self.opts.max_order;
        // Mean residuals by angle (bit pattern), so no rotation of this line is tested twice.
        let memo: std::cell::RefCell<std::collections::HashMap<u64, f64>> = Default::default();
        let residual_at = |a: f64| -> f64 {
            if a == 0.0 {
                // Rotating by 0 leaves every probe point exactly where it is.
                return self.test.identity_mean();
            }
            if let Some(&m) = memo.borrow().get(&a.to_bits()) {
                return m;
            }
            let m = self.stats(&Self::rot(&line, a), &line.offset).mean;
            memo.borrow_mut().insert(a.to_bits(), m);
            m
        };
        // The orders are independent tests: both cores take part.
        let tested: Vec<(u32, Option<f64>)> = (2..=max)
            .into_par_iter()
            .map(|n| {
                let s = self.pass_stats(&Self::rot(&line, TAU / n as f64), &line.offset);
                (n, s.map(|s| s.mean))
            })
            .collect();
        let mut passing: Vec<u32> = Vec::new();
        for &(n, mean) in &tested {
            if let Some(m) = mean {
                memo.borrow_mut().insert((TAU / n as f64).to_bits(), m);
                passing.push(n);
            }
        }
        // Every order up to the search limit passes without a slippage test:
        // continuous for all practical purposes.
        if no_normals && passing.len() as u32 == max - 1 {
            return Some(Detection {
                line,
                order: None,
                residual: residual_at(self.generic_angles()[0]),
                provisional: false,
            });
        }
        // On shapes whose surface barely moves under a wrong rotation (a fine pyramid), many
        // orders pass the tolerance; the true order is the one that lands at the noise level.
        // Keep the orders whose residual is close to the best, then take the largest of them
        // whose every power also lands that well.
        let residuals: Vec<(u32, f64)> = passing
            .iter()
            .map(|&n| (n, residual_at(TAU / n as f64)))
            .collect();
        let best = residuals.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
        // "Close": within 5 % of the identity's own residual (the sampling level) plus a quarter
        // of the best order's excess over it (approximate symmetries of real objects).
        let identity = residual_at(0.0);
        let close = |r: f64| r <= best + 0.25 * (best - identity).max(0.0) + 0.05 * identity;
        let candidates: Vec<u32> = residuals
            .iter()
            .filter(|r| close(r.1))
            .map(|r| r.0)
            .collect();
        for &n in candidates.iter().rev() {
            let powers_ok = (2..=n / 2).all(|k| {
                let g = gcd(k, n);
                (g != 1 && candidates.contains(&(n / g)))
                    || close(residual_at(TAU * k as f64 / n as f64))
            });
            if powers_ok {
                return Some(Detection {
                    line,
                    order: Some(n),
                    residual: residual_at(TAU / n as f64),
                    provisional: false,
                });
            }
        }
        None
    }

    /// The largest order n above ρ that lands clearly better than its own half step π/n on a line
    /// that passed the continuous test: gear teeth, bolt circles and flutes, which cover too
    /// little of the surface for the slippage test, and n-gon pyramids or prisms whose corners
    /// the slippage test misses where it reads PCA normals (noisy meshes, point clouds). The
    /// residual at 2π/n must exceed the identity's by at most half of what π/n does, and that
    /// by at least [`MIN_GENERIC_EXCESS`]: a surface of revolution lands equally well at every
    /// angle, noise included. The half step is the angle farthest from every rotation of C_n,
    /// so no fixed "generic" angle can fall near a multiple of 2π/n (137.5° is 2.5° from 3·45°,
    /// and hid an 8-tooth gear). Above ρ an order counts as continuous, so this changes the
    /// reported order, never the category.
    fn high_order_beating_half_step(&self, line: &AxisLine) -> Option<u32> {
        if self.opts.rho >= self.opts.max_order {
            return None;
        }
        let identity = self.test.identity_mean();
        (self.opts.rho + 1..=self.opts.max_order)
            .into_par_iter()
            .filter(|&n| {
                let half_step = self
                    .stats(&Self::rot(line, PI / n as f64), &line.offset)
                    .mean
                    - identity;
                half_step >= MIN_GENERIC_EXCESS
                    && self
                        .pass_stats(&Self::rot(line, TAU / n as f64), &line.offset)
                        .is_some_and(|s| s.mean - identity <= 0.5 * half_step)
            })
            .max()
    }

    fn assemble(
        &self,
        mesh: &Mesh,
        centroid: Point3<f64>,
        centroid_kind: crate::mesh::CentroidKind,
        diameter: f64,
        detections: Vec<Detection>,
    ) -> Result<SymmetryAnalysis> {
        let rho = self.opts.rho;
        let to_point = |d: &Detection| centroid + d.line.offset * diameter;
        let mut continuous_line = detections.iter().find(|d| d.order.is_none()).cloned();
        let mut axes: Vec<SymmetryAxis> = Vec::new();
        let mut group = vec![UnitQuaternion::identity()];

        if let Some(c) = &continuous_line {
            // With a continuous axis, the only other symmetries are perpendicular flips.
            let flips: Vec<&Detection> = detections
                .iter()
                .filter(|d| {
                    d.order == Some(2)
                        && d.line.dir.dot(&c.line.dir).abs() < (5f64).to_radians().sin()
                })
                .collect();
            axes.push(SymmetryAxis {
                axis: c.line.dir,
                point: to_point(c),
                order: None,
                continuous: true,
                residual: c.residual * diameter,
            });
            if !flips.is_empty() {
                // Every flip perpendicular to the continuous axis is the same symmetry modulo
                // the rotation about it: report the canonical one.
                let dir = canonical_flip_axis(&c.line.dir);
                let flip = UnitQuaternion::from_axis_angle(&dir, PI);
                group.push(flip);
                axes.push(SymmetryAxis {
                    axis: dir,
                    point: centroid,
                    order: Some(2),
                    continuous: false,
                    residual: self.stats(&flip, &Vector3::zeros()).mean * diameter,
                });
            }
        } else {
            // Discrete: grow the group one generator at a time (highest order first), adding a
            // generator only when the group does not already hold it, and keeping it only when
            // every element of the new closure passes the test. A minimal generating set keeps
            // the measurement errors of the axes from compounding in the closure.
            let mut order: Vec<Detection> = detections.clone();
            order.sort_by(|a, b| {
                b.order
                    .cmp(&a.order)
                    .then(a.residual.total_cmp(&b.residual))
            });
            let mut gens: Vec<Detection> = Vec::new();
            // The highest order of a verified closure that only the order limit rejected.
            let mut beyond_limit: Option<u32> = None;
            for d in order {
                let Some(n) = d.order else { continue };
                let g = UnitQuaternion::from_axis_angle(&d.line.dir, TAU / n as f64);
                if group.iter().any(|e| e.angle_to(&g) < 2e-2) {
                    continue;
                }
                let mut generators: Vec<UnitQuaternion<f64>> = gens
                    .iter()
                    .filter_map(|x| {
                        x.order
                            .map(|m| UnitQuaternion::from_axis_angle(&x.line.dir, TAU / m as f64))
                    })
                    .collect();
                generators.push(g);
                let offset = if gens.is_empty() {
                    d.line.offset
                } else {
                    Vector3::zeros()
                };
                if let Some(closed) = close_group(&generators, 240) {
                    // Orders up to the default limit are checked even below a lower
                    // `max_order`: a verified group the limit cuts would be reported as a
                    // smaller, inconsistent one (a cube with max_order 2 as one 2-fold axis).
                    let limit = self.opts.max_order.max(DEFAULT_MAX_ORDER);
                    if is_point_group(&closed, limit)
                        && closed[1..].par_iter().all(|r| self.passes(r, &offset))
                    {
                        let highest = highest_order(&closed);
                        if highest > self.opts.max_order {
                            beyond_limit = beyond_limit.max(Some(highest));
                        } else {
                            group = closed;
                            gens.push(d);
                        }
                    }
                }
            }
            if let Some(n) = beyond_limit {
                return Err(Error::Analysis(format!(
                    "{}: its symmetry group has a rotation of order {n}, above max_order {} \
                     (the symmetries found up to that order close into it, and a group cut at \
                     the limit would be inconsistent); raise --max-order to at least {n}",
                    mesh.source().display(),
                    self.opts.max_order
                )));
            }
            axes = axes_of_group(&group, rho)
                .into_iter()
                .map(|(dir, n)| {
                    let det = gens
                        .iter()
                        .find(|d| d.line.dir.dot(&dir).abs() > (3f64).to_radians().cos());
                    let point = match (gens.len(), det) {
                        (1, Some(d)) => to_point(d),
                        _ => centroid,
                    };
                    let offset = (point - centroid) / diameter;
                    let residual = self
                        .stats(
                            &UnitQuaternion::from_axis_angle(&dir, TAU / n as f64),
                            &offset,
                        )
                        .mean
                        * diameter;
                    SymmetryAxis {
                        axis: dir,
                        point,
                        order: Some(n),
                        continuous: n > rho,
                        residual,
                    }
                })
                .collect();
            // A finite order above ρ counts as continuous (paper): the validation set treats it as a circle.
            if let Some(a) = axes.iter().find(|a| a.continuous) {
                continuous_line = Some(Detection {
                    line: AxisLine {
                        dir: a.axis,
                        offset: (a.point - centroid) / diameter,
                    },
                    order: a.order,
                    residual: a.residual / diameter,
                    provisional: false,
                });
            }
        }
        sort_axes(&mut axes);
        let n_lines = axes.len();
        let n_cont = axes.iter().filter(|a| a.continuous).count();
        let category = Category::from_counts(2 * n_lines, 2 * n_cont);
        let set = match (&continuous_line, category) {
            (Some(c), Category::Continuous | Category::ContinuousWithFlips) => {
                let mut discrete = vec![UnitQuaternion::identity()];
                if let Some(flip) = axes.iter().find(|a| {
                    !a.continuous && a.order == Some(2) && a.axis.dot(&c.line.dir).abs() < 0.1
                }) {
                    discrete.push(UnitQuaternion::from_axis_angle(&flip.axis, PI));
                }
                SymmetrySet {
                    center: centroid + c.line.offset * diameter,
                    discrete,
                    continuous_axis: Some(c.line.dir),
                    spherical: false,
                }
            }
            _ => SymmetrySet {
                center: axes
                    .first()
                    .map(|a| a.point)
                    .filter(|_| n_lines == 1)
                    .unwrap_or(centroid),
                discrete: group.clone(),
                continuous_axis: None,
                spherical: category == Category::Spherical,
            },
        };
        Ok(SymmetryAnalysis {
            centroid,
            centroid_kind,
            diameter,
            axes,
            category,
            set,
            group,
            noise_floor: self.test.noise_floor,
            surface_noise: self.test.surface_noise,
            tolerance_floor: self.abs_floor,
            evidence: Vec::new(),
            near_symmetries: Vec::new(),
        })
    }
}

/// The rotations of C_n nearest to a half, a third and a quarter turn (angles, radians): the
/// ones that move the surface most, and so hold an axis direction best in a refinement.
fn large_turns(n: u32) -> Vec<f64> {
    let mut steps: Vec<u32> = [2, 3, 4]
        .iter()
        .map(|&part| ((n as f64 / part as f64).round() as u32).max(1))
        .collect();
    steps.dedup();
    steps.iter().map(|&k| TAU * k as f64 / n as f64).collect()
}

fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The canonical flip axis perpendicular to a continuous axis `c`: the model's x, y or z axis
/// (in that order) where one is perpendicular to `c` within 1°, else the model axis least aligned
/// with `c`, projected onto the plane perpendicular to `c`.
fn canonical_flip_axis(c: &Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
    let model = [Vector3::x(), Vector3::y(), Vector3::z()];
    let lean = |e: &Vector3<f64>| e.dot(c).abs();
    let pick = model
        .iter()
        .find(|e| lean(e) < 1f64.to_radians().sin())
        .or_else(|| model.iter().min_by(|a, b| lean(a).total_cmp(&lean(b))))
        .copied()
        .unwrap_or_else(Vector3::x);
    let perpendicular = pick - c.into_inner() * pick.dot(c);
    canonical(Unit::new_normalize(perpendicular))
}

/// Sign convention for an axis line: the component of largest magnitude is positive.
fn canonical(d: Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
    let v = d.into_inner();
    let imax = (0..3)
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .unwrap_or(0);
    if v[imax] < 0.0 {
        Unit::new_unchecked(-v)
    } else {
        d
    }
}

/// Closes the group generated by `generators` (quaternions merged within 2e-2 rad); `None` when it
/// exceeds `max_size` elements (not a finite group within tolerance).
pub fn close_group(
    generators: &[UnitQuaternion<f64>],
    max_size: usize,
) -> Option<Vec<UnitQuaternion<f64>>> {
    close_group_by(generators, max_size, |a, b| a.angle_to(b) < 2e-2)
}

/// [`close_group`] with its own equality: `same(candidate, element)` says that a new product is
/// an element already found (e.g. modulo a continuous rotation). Identity first, then breadth
/// first; `None` above `max_size` elements.
pub fn close_group_by(
    generators: &[UnitQuaternion<f64>],
    max_size: usize,
    same: impl Fn(&UnitQuaternion<f64>, &UnitQuaternion<f64>) -> bool,
) -> Option<Vec<UnitQuaternion<f64>>> {
    let mut elements = vec![UnitQuaternion::identity()];
    let mut frontier = elements.clone();
    while !frontier.is_empty() {
        let mut next = Vec::new();
        for e in &frontier {
            for g in generators {
                let p = g * e;
                if !elements.iter().any(|x| same(&p, x)) {
                    elements.push(p);
                    next.push(p);
                    if elements.len() > max_size {
                        return None;
                    }
                }
            }
        }
        frontier = next;
    }
    Some(elements)
}

/// The axis lines of a finite group with the order of each (number of elements about that line, + 1).
fn axes_of_group(group: &[UnitQuaternion<f64>], _rho: u32) -> Vec<(Unit<Vector3<f64>>, u32)> {
    let mut lines: Vec<(Unit<Vector3<f64>>, u32)> = Vec::new();
    for g in group.iter() {
        if g.angle() < 1e-3 {
            continue;
        }
        let Some(axis) = g.axis() else { continue };
        let axis = canonical(axis);
        match lines.iter_mut().find(|(l, _)| l.dot(&axis).abs() > 0.9995) {
            Some((_, n)) => *n += 1,
            None => lines.push((axis, 2)),
        }
    }
    lines
}

/// The highest order of any rotation axis of a finite group (1 for the trivial group).
fn highest_order(group: &[UnitQuaternion<f64>]) -> u32 {
    axes_of_group(group, 0)
        .iter()
        .map(|l| l.1)
        .max()
        .unwrap_or(1)
}

/// True when `group` has the structure of a finite rotation group: C_n or D_n (one axis of order
/// n ≤ `max_order`, any other axes 2-fold and perpendicular to it) or T / O / I (12 / 24 / 60
/// elements). Tolerant closures of nearly-continuous shapes can produce anything else.
fn is_point_group(group: &[UnitQuaternion<f64>], max_order: u32) -> bool {
    let lines = axes_of_group(group, 0);
    let high: Vec<&(Unit<Vector3<f64>>, u32)> = lines.iter().filter(|l| l.1 >= 3).collect();
    match high.len() {
        0 => group.len() <= 4,
        1 => {
            let (main, n) = high[0];
            *n <= max_order
                && lines
                    .iter()
                    .filter(|l| l.1 == 2)
                    .all(|l| l.0.dot(main).abs() < 0.05)
                && (group.len() == *n as usize || group.len() == 2 * *n as usize)
        }
        _ => matches!(group.len(), 12 | 24 | 60),
    }
}

fn sort_axes(axes: &mut [SymmetryAxis]) {
    axes.sort_by(|a, b| {
        let key = |x: &SymmetryAxis| {
            (
                if x.order.is_none() { 0 } else { 1 },
                std::cmp::Reverse(x.order.unwrap_or(u32::MAX)),
            )
        };
        key(a)
            .cmp(&key(b))
            .then_with(|| b.axis.z.total_cmp(&a.axis.z))
            .then_with(|| b.axis.y.total_cmp(&a.axis.y))
            .then_with(|| b.axis.x.total_cmp(&a.axis.x))
    });
}
