//! `gpsym validate`: an object's loss landscape over SO(3), its minima, and whether every
//! minimum is a correct pose (the paper's §3.5 validation, made into a CI check).
//!
//! Entry points: [`validate_object`] (one analysed mesh → [`Validation`]),
//! [`validate_object_on`] with a shared [`SampleSet`] (many objects, one graph; cached per size
//! by [`SampleSet::shared`]), [`LossKind`], [`sweeps`] (the paper's Fig. 1 curves),
//! [`certify`] (the report's certificate: the emitted GP, else the group distance) and
//! [`certify_validated`] (with the validations behind it), [`attach_certificate`] (into a
//! report, as `gpsym analyze` and the Python package do); the guards a run needs before it
//! starts: [`check_sample_budget`] (bounds and memory) and [`check_sampling`] (is the sample
//! set fine enough for the object's symmetries, so that a pass is not vacuous).

use crate::gp::{GpMetric, GroupedPrimitives};
use crate::landscape::{
    Landscape, ReportMeta, ValidateOptions, ValidateReport, validate_landscape,
};
use crate::report::Analysed;
use crate::so3::{Neighbours, covering_radius_deg, super_fibonacci};
use crate::symmetry::Category;
use crate::symmetry::SymmetrySet;
use crate::{Error, Result, metric};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// The distance whose landscape is validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum LossKind {
    /// The object's own grouped-primitive distance: MGPD for category 2, AGPD otherwise.
    Amgpd,
    /// AGPD regardless of category (shows the wrong minimum of single-axis objects).
    Agpd,
    /// ADD-S (BOP `adi`) over surface samples.
    Adds,
    /// ADD over surface samples.
    Add,
    /// The group symmetric distance ([`metric::GroupDistance`]): RMS displacement of the
    /// bounding sphere, minimised over the symmetry group; only correct minima by construction.
    Gsd,
}

impl LossKind {
    /// The name used in reports.
    pub fn name(self, gp: &GroupedPrimitives) -> &'static str {
        match self {
            LossKind::Amgpd => match gp.metric {
                GpMetric::Agpd => "AGPD",
                GpMetric::Mgpd => "MGPD",
            },
            LossKind::Agpd => "AGPD",
            LossKind::Adds => "ADD-S",
            LossKind::Add => "ADD",
            LossKind::Gsd => metric::GSD_NAME,
        }
    }
}

/// Options of [`validate_object`].
#[derive(Debug, Clone)]
pub struct ValidationOptions {
    /// Super-Fibonacci sample count.
    pub samples: usize,
    /// Neighbours per sample in the descent graph.
    pub neighbours: usize,
    /// Surface samples for ADD / ADD-S.
    pub model_points: usize,
    /// Minima classification options.
    pub minima: ValidateOptions,
}

impl Default for ValidationOptions {
    fn default() -> Self {
        ValidationOptions {
            samples: 100_000,
            neighbours: 12,
            model_points: 1000,
            minima: ValidateOptions::default(),
        }
    }
}

impl ValidationOptions {
    /// The defaults for validating `loss`. Point-set distances (ADD, ADD-S) cost ~1000 nearest
    /// point lookups per rotation against ~20 for a GP, so their validation skips the two
    /// stages that exist for the non-smooth maxima and kinks of A(M)GPD: the randomised
    /// confirmation (sphere descent, which always runs, subsumes it) and the plateau flood
    /// fill (ADD and ADD-S have no exactly flat sets off the symmetry set); sphere descent aims
    /// more coarsely (48 probe directions, pattern steps down to 1e-3 rad), since a mean over
    /// 1000 point terms has no sub-degree descending cones. On the YCB bowl this takes an ADD-S
    /// validation of 10⁵ samples from 60 s to 6.5 s, with the same 14 incorrect minima (and the
    /// same counts on obj 1, the clamp, the cone and the pyramid).
    ///
    /// # Examples
    ///
    /// ```
    /// use gpsym::validate::{LossKind, ValidationOptions};
    /// assert!(ValidationOptions::for_loss(LossKind::Amgpd).minima.plateau_search);
    /// assert!(!ValidationOptions::for_loss(LossKind::Adds).minima.confirm);
    /// ```
    pub fn for_loss(loss: LossKind) -> ValidationOptions {
        let mut opts = ValidationOptions::default();
        if matches!(loss, LossKind::Adds | LossKind::Add) {
            opts.minima.confirm = false;
            opts.minima.plateau_search = false;
            // A mean over 1000 point terms has no sub-degree descending cones to aim into, so
            // sphere descent can aim more coarsely.
            opts.minima.polish_angle_min_rad = 1e-3;
            opts.minima.polish_probe_directions = 48;
        }
        opts
    }
}

/// The result of validating one object.
#[derive(Debug, Clone)]
pub struct Validation {
    /// The contract report.
    pub report: ValidateReport,
    /// The evaluated landscape (for plots and the viewer).
    pub landscape: Landscape,
    /// The rotation centre (ground truth is the identity about it).
    pub center: Point3<f64>,
}

/// The distance function of `loss` for `analysed`, evaluating the identity ground truth
/// against rotations about `center`.
pub fn distance_fn<'a>(
    analysed: &'a Analysed,
    loss: LossKind,
    points: &'a [Point3<f64>],
    center: Point3<f64>,
) -> impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64> + 'a {
    let gp = &analysed.report.gp;
    // The group distance about the same centre as the other losses.
    let mut set = analysed.symmetry.set.clone();
    set.center = center;
    let group = metric::GroupDistance::of_mesh(&analysed.mesh, &set);
    move |rotations: &[UnitQuaternion<f64>]| match loss {
        LossKind::Amgpd => metric::amgpd_batch(gp, &center, rotations),
        LossKind::Agpd => metric::agpd_batch(gp, &center, rotations),
        LossKind::Adds => metric::adds_batch(points, &center, rotations),
        LossKind::Add => metric::add_batch(points, &center, rotations),
        LossKind::Gsd => group.batch(rotations),
    }
}

/// The SO(3) sample set of a validation run with its descent graph and covering radius:
/// built once and shared by every object of a run (it does not depend on the object).
#[derive(Debug, Clone)]
pub struct SampleSet {
    /// Super-Fibonacci rotations.
    pub samples: Vec<UnitQuaternion<f64>>,
    /// Their k-nearest-neighbour graph.
    pub neighbours: Neighbours,
    /// Covering radius estimate, degrees.
    pub covering_radius_deg: f64,
    /// Build times, milliseconds: "sample", "neighbour_graph", "covering_radius".
    pub timings_ms: Vec<(&'static str, f64)>,
}

impl SampleSet {
    /// `n` super-Fibonacci rotations, their `k`-nearest-neighbour graph and covering radius.
    ///
    /// # Examples
    ///
    /// ```
    /// let s = gpsym::validate::SampleSet::new(5000, 12);
    /// assert_eq!(s.samples.len(), 5000);
    /// assert_eq!(s.neighbours.k(), 12);
    /// assert!(s.covering_radius_deg > 5.0 && s.covering_radius_deg < 20.0);
    /// ```
    pub fn new(n: usize, k: usize) -> SampleSet {
        let t0 = Instant::now();
        let samples = super_fibonacci(n);
        let t_sample = t0.elapsed().as_secs_f64() * 1e3;
        let t1 = Instant::now();
        let neighbours = Neighbours::build(&samples, k);
        let t_graph = t1.elapsed().as_secs_f64() * 1e3;
        let t2 = Instant::now();
        let covering_radius_deg = covering_radius_deg(&samples, 2000, 11);
        let t_cover = t2.elapsed().as_secs_f64() * 1e3;
        SampleSet {
            samples,
            neighbours,
            covering_radius_deg,
            timings_ms: vec![
                ("sample", t_sample),
                ("neighbour_graph", t_graph),
                ("covering_radius", t_cover),
            ],
        }
    }
}

/// Sample sets already built by [`SampleSet::shared`], by (samples, neighbours).
type SampleCache = Mutex<Vec<((usize, usize), Arc<SampleSet>)>>;

fn sample_cache() -> &'static SampleCache {
    static CACHE: OnceLock<SampleCache> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(Vec::new()))
}

impl SampleSet {
    /// [`SampleSet::new`]`(n, k)`, built once per process and shared (the graph of 10⁵
    /// samples takes seconds; every object of a run can use the same). A poisoned cache is
    /// bypassed: the set is then built afresh.
    pub fn shared(n: usize, k: usize) -> Arc<SampleSet> {
        let Ok(mut cache) = sample_cache().lock() else {
            return Arc::new(SampleSet::new(n, k));
        };
        if let Some((_, s)) = cache.iter().find(|(key, _)| *key == (n, k)) {
            return Arc::clone(s);
        }
        let s = Arc::new(SampleSet::new(n, k));
        cache.push(((n, k), Arc::clone(&s)));
        s
    }
}

/// Certifies the loss of an analysed object: validates its own A(M)GPD on the report's GP
/// (built in `style`); if that has an incorrect minimum or misses a symmetry, validates the
/// group distance GSD instead (only correct minima by construction). Returns the certificate
/// of the first construction that passes, naming the ones rejected before it; when none
/// passes, the last one tried with `valid: false`. [`certify_validated`] also returns the
/// validations.
///
/// # Examples
///
/// ```
/// use gpsym::gp::GpStyle;
/// use gpsym::report::{analyze_mesh, ReportOptions};
/// use gpsym::validate::{certify, SampleSet, ValidationOptions};
///
/// let mesh = gpsym::mesh::shapes::cuboid(25.0, 25.0, 25.0, 4);
/// let an = analyze_mesh(mesh, &ReportOptions::default(), 0.0).unwrap();
/// let set = SampleSet::shared(5000, 12);
/// let c = certify(&an, GpStyle::Paper, &ValidationOptions::default(), &set).unwrap();
/// assert!(c.valid);
/// assert_eq!(c.metric, gpsym::report::CertifiedMetric::Agpd);
/// ```
pub fn certify(
    analysed: &Analysed,
    style: crate::gp::GpStyle,
    opts: &ValidationOptions,
    set: &SampleSet,
) -> Result<crate::report::Certificate> {
    Ok(certify_validated(analysed, style, opts, set)?.certificate)
}

/// What [`certify_validated`] found: the certificate with the validations it rests on, so that
/// `gpsym validate --metric certified` shows them without validating again.
#[derive(Debug, Clone)]
pub struct Certified {
    /// The certificate ([`certify`]).
    pub certificate: crate::report::Certificate,
    /// The validation of the certified construction (the last one tried); its report carries
    /// the certificate.
    pub validation: Validation,
    /// The validations of the rejected constructions, in the order of
    /// `certificate.rejected`.
    pub rejected: Vec<Validation>,
}

/// [`certify`], keeping the validations (landscapes and reports) of every construction tried.
pub fn certify_validated(
    analysed: &Analysed,
    style: crate::gp::GpStyle,
    opts: &ValidationOptions,
    set: &SampleSet,
) -> Result<Certified> {
    use crate::report::{Certificate, CertifiedMetric, Construction, RejectedConstruction};
    let own = validate_object_on(analysed, LossKind::Amgpd, opts, set)?;
    let own_metric = CertifiedMetric::of_gp(&analysed.report.gp);
    let certificate = |r: &ValidateReport, metric, construction, rejected| Certificate {
        metric,
        construction,
        samples: r.samples,
        covering_radius_deg: r.covering_radius_deg,
        minima: r.minima.len(),
        incorrect_minima: r.incorrect_minima,
        missed_symmetries: r.missed_symmetries.len(),
        valid: r.valid,
        rejected,
    };
    let done = |mut validation: Validation, certificate: Certificate, rejected| {
        validation.report.certificate = Some(certificate.clone());
        Certified {
            certificate,
            validation,
            rejected,
        }
    };
    let first = Construction::of_style(style);
    if own.report.valid {
        let c = certificate(&own.report, own_metric, first, Vec::new());
        return Ok(done(own, c, Vec::new()));
    }
    let r = &own.report;
    let rejected = vec![RejectedConstruction {
        construction: first,
        metric: own_metric,
        minima: r.minima.len(),
        incorrect_minima: r.incorrect_minima,
        missed_symmetries: r.missed_symmetries.len(),
    }];
    let gsd = validate_object_on(analysed, LossKind::Gsd, opts, set)?;
    let c = certificate(
        &gsd.report,
        CertifiedMetric::Gsd,
        Construction::GroupDistance,
        rejected,
    );
    Ok(done(gsd, c, vec![own]))
}

/// One object of the symmetry study (docs/validation.md): its analysis and the wrong minima
/// of the three constructions.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StudyRow {
    /// The shape family.
    pub family: String,
    /// The object's name.
    pub name: String,
    /// The category its built group has (ρ = 6).
    pub expected_category: u8,
    /// The category the analysis found.
    pub category: u8,
    /// Number of rotations in the finite group the analysis found.
    pub group_order: usize,
    /// Incorrect minima (plus missed symmetries) of A(M)GPD on the ES6D-style GP.
    pub es6d_wrong: usize,
    /// Incorrect minima (plus missed symmetries) of A(M)GPD on the paper-style GP.
    pub paper_wrong: usize,
    /// The certified default's metric ("AGPD", "MGPD" or "GSD").
    pub default_metric: crate::report::CertifiedMetric,
    /// Incorrect minima (plus missed symmetries) of the certified default.
    pub default_wrong: usize,
    /// Whether the default's certificate is valid.
    pub default_valid: bool,
}

/// Runs one study object through the whole pipeline: analysis (paper-style GP), validation of
/// A(M)GPD on the ES6D-style GP and on the paper-style GP, and the certified default
/// ([`certify`]).
pub fn study_row(
    obj: &crate::mesh::families::StudyObject,
    opts: &ValidationOptions,
    set: &SampleSet,
) -> Result<StudyRow> {
    use crate::gp::{GpOptions, GpStyle};
    let an = crate::report::analyze_mesh(
        obj.mesh.clone(),
        &crate::report::ReportOptions::default(),
        0.0,
    )?;
    let mut es6d = an.clone();
    es6d.report.gp = GroupedPrimitives::build(
        &an.mesh,
        &an.symmetry,
        &GpOptions {
            style: GpStyle::Es6d,
            ..GpOptions::default()
        },
    );
    let es6d_report = validate_object_on(&es6d, LossKind::Amgpd, opts, set)?.report;
    let wrong = |r: &ValidateReport| r.incorrect_minima + r.missed_symmetries.len();
    let cert = certify(&an, GpStyle::Paper, opts, set)?;
    let paper_wrong = match cert.rejected.first() {
        Some(r) => r.incorrect_minima + r.missed_symmetries,
        None => cert.incorrect_minima,
    };
    let default_wrong = cert.incorrect_minima + cert.missed_symmetries;
    Ok(StudyRow {
        family: obj.family.to_string(),
        name: obj.name.clone(),
        expected_category: obj.group.expected_category(6),
        category: an.report.category,
        group_order: an.symmetry.group.len(),
        es6d_wrong: wrong(&es6d_report),
        paper_wrong,
        default_metric: cert.metric,
        default_wrong,
        default_valid: cert.valid,
    })
}

/// Samples SO(3), evaluates the loss, runs the descent and classifies the minima
/// ([`SampleSet::new`] then [`validate_object_on`]).
pub fn validate_object(
    analysed: &Analysed,
    loss: LossKind,
    opts: &ValidationOptions,
) -> Result<Validation> {
    let set = SampleSet::new(opts.samples, opts.neighbours);
    validate_object_on(analysed, loss, opts, &set)
}

/// [`validate_object`] on a prebuilt sample set (`opts.samples` and `opts.neighbours` are
/// ignored: the set's own are used). The report's timings include the set's build times.
pub fn validate_object_on(
    analysed: &Analysed,
    loss: LossKind,
    opts: &ValidationOptions,
    set: &SampleSet,
) -> Result<Validation> {
    let center = analysed.symmetry.set.center;
    let points = analysed
        .mesh
        .sample_surface(opts.model_points, 0xadd5)
        .points;
    let distance = distance_fn(analysed, loss, &points, center);
    let t3 = Instant::now();
    let values = distance(&set.samples);
    let t_eval = t3.elapsed().as_secs_f64() * 1e3;
    let landscape = Landscape::from_values(set.samples.clone(), values)?;
    let meta = ReportMeta {
        source: analysed.report.source.clone(),
        category: analysed.report.category,
        metric: loss.name(&analysed.report.gp).to_string(),
        covering_radius_deg: set.covering_radius_deg,
    };
    let mut report = validate_landscape(
        &landscape,
        &set.neighbours,
        &distance,
        &analysed.symmetry.set,
        &meta,
        &opts.minima,
    )?;
    for (name, t) in &set.timings_ms {
        report.timings_ms.insert((*name).into(), *t);
    }
    report.timings_ms.insert("evaluate".into(), t_eval);
    Ok(Validation {
        report,
        landscape,
        center,
    })
}

/// An axis direction for a legend: "+z" or "−x" within 0.5° of a model axis, else its
/// components, "(0.58, 0.58, 0.58)". Distinguishes a cube's three 4-fold axes.
fn direction_label(axis: &Unit<Vector3<f64>>) -> String {
    let aligned = (0.5f64).to_radians().cos();
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let c = axis[i];
        if c.abs() >= aligned {
            return format!("{}{name}", if c > 0.0 { "+" } else { "−" });
        }
    }
    format!("({:.2}, {:.2}, {:.2})", axis.x, axis.y, axis.z)
}

/// The paper's Fig. 1: A(M)GPD and ADD-S against the rotation angle (0–360°) about each
/// symmetry axis (at most three; principal axes for asymmetric and spherical objects), and for
/// a single axis (categories 1 and 2) also about an axis perpendicular to it. Labels name the
/// axis and the loss.
pub fn sweeps(
    analysed: &Analysed,
    steps: usize,
    model_points: usize,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let center = analysed.symmetry.set.center;
    let points = analysed.mesh.sample_surface(model_points, 0xadd5).points;
    let axes: Vec<(String, Unit<Vector3<f64>>)> =
        if analysed.symmetry.axes.is_empty() || analysed.symmetry.category == Category::Spherical {
            let pa = analysed
                .mesh
                .sample_surface(4000, 0x51)
                .principal_axes(&analysed.symmetry.centroid);
            pa.axes
                .iter()
                .enumerate()
                .map(|(i, a)| (format!("principal axis {i} {}", direction_label(a)), *a))
                .collect()
        } else {
            let mut axes: Vec<(String, Unit<Vector3<f64>>)> = analysed
                .symmetry
                .axes
                .iter()
                .take(3)
                .map(|a| {
                    let order = match (a.continuous, a.order) {
                        (_, None) => "C∞".to_string(),
                        (true, Some(n)) => format!("C∞ (C{n})"),
                        (false, Some(n)) => format!("C{n}"),
                    };
                    (format!("{order} axis {}", direction_label(&a.axis)), a.axis)
                })
                .collect();
            // A single axis: also turn the object over, about a perpendicular axis. That is
            // where ADD-S has its wrong minima (the bowl upside down, the paper's Fig. 1).
            if matches!(
                analysed.symmetry.category,
                Category::Continuous | Category::Discrete
            ) && let Some(a) = analysed.symmetry.axes.first()
            {
                let (p, _) = crate::symmetry::refine::perpendicular_basis(&a.axis);
                axes.push((format!("perpendicular axis {}", direction_label(&p)), p));
            }
            axes
        };
    let mut out = Vec::new();
    for (name, axis) in axes {
        for loss in [LossKind::Amgpd, LossKind::Adds] {
            let d = distance_fn(analysed, loss, &points, center);
            out.push((
                format!("{} about {name}", loss.name(&analysed.report.gp)),
                crate::landscape::sweep(&axis, steps, &d),
            ));
        }
    }
    out
}

/// The most SO(3) samples a validation takes: the sample set, the landscape and the descent
/// graph need about [`bytes_per_sample`] each (16 GB at this count with 12 neighbours).
pub const MAX_SAMPLES: usize = 50_000_000;

/// The fewest SO(3) samples a validation takes (fewer cannot resolve any symmetry).
pub const MIN_SAMPLES: usize = 100;

/// The most neighbours per sample in the descent graph: beyond this each sample's neighbourhood
/// spans several covering radii, and descent stops seeing local minima.
pub const MAX_NEIGHBOURS: usize = 64;

/// Memory per SO(3) sample of a validation, in bytes, with `k` neighbours (an upper estimate:
/// the rotation, its copy in the landscape, its value, the k-NN lists, descent and k-d tree
/// bookkeeping).
pub fn bytes_per_sample(k: usize) -> u64 {
    160 + 8 * k as u64
}

/// Certifies the loss an analysis emits ([`certify`] on the process-wide [`SampleSet::shared`]
/// set of `samples` rotations, 12 neighbours) and puts the certificate, and its time as
/// `timings_ms.certify`, in the report: what `gpsym analyze` does to every report, streamed or
/// not, and what the Python package's `analyze` does.
pub fn attach_certificate(
    analysed: &mut Analysed,
    style: crate::gp::GpStyle,
    samples: usize,
) -> Result<()> {
    check_sample_budget(samples, 12)?;
    let t = Instant::now();
    let set = SampleSet::shared(samples, 12);
    let c = certify(analysed, style, &ValidationOptions::default(), &set)?;
    analysed
        .report
        .timings_ms
        .insert("certify".into(), t.elapsed().as_secs_f64() * 1e3);
    analysed.report.certificate = Some(c);
    Ok(())
}

/// Checks a validation's sample count and neighbour count before anything is allocated: within
/// [`MIN_SAMPLES`]…[`MAX_SAMPLES`], 1…[`MAX_NEIGHBOURS`] neighbours, and a memory need
/// ([`bytes_per_sample`]) within what the system has available. Errors give the limit and why.
///
/// # Examples
///
/// ```
/// use gpsym::validate::check_sample_budget;
/// assert!(check_sample_budget(100_000, 12).is_ok());
/// assert!(check_sample_budget(10_000_000_000, 12).is_err());
/// assert!(check_sample_budget(100_000, 0).is_err());
/// ```
pub fn check_sample_budget(samples: usize, neighbours: usize) -> Result<()> {
    if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&samples) {
        return Err(Error::InvalidOption(format!(
            "--samples {samples} is outside {MIN_SAMPLES}..={MAX_SAMPLES}: fewer samples resolve no \
             symmetry, more need over {} GB for the sample set, landscape and descent graph",
            MAX_SAMPLES as u64 * bytes_per_sample(12) / 1_000_000_000
        )));
    }
    if !(1..=MAX_NEIGHBOURS).contains(&neighbours) {
        return Err(Error::InvalidOption(format!(
            "--neighbours {neighbours} is outside 1..={MAX_NEIGHBOURS}: the descent graph needs a \
             neighbour, and wider neighbourhoods span several covering radii and hide local minima"
        )));
    }
    let need = samples as u64 * bytes_per_sample(neighbours);
    if let Some(available) = crate::util::available_memory_bytes()
        && need > available
    {
        return Err(Error::InvalidOption(format!(
            "--samples {samples} needs about {:.1} GB, but only {:.1} GB of memory is available",
            need as f64 / 1e9,
            available as f64 / 1e9
        )));
    }
    Ok(())
}

/// The smallest angle (radians) between two distinct elements of the discrete part of `set`,
/// which for a group is the smallest rotation angle of its non-identity elements; π when there
/// is no other element (an asymmetric object, or a single symmetry circle: the farthest pose is
/// then a half-turn away); `None` for a spherical set (every pose is correct).
///
/// # Examples
///
/// ```
/// use gpsym::symmetry::SymmetrySet;
/// use nalgebra::{Point3, UnitQuaternion, Vector3};
/// let mut set = SymmetrySet::trivial(Point3::origin());
/// assert_eq!(gpsym::validate::symmetry_separation_rad(&set), Some(std::f64::consts::PI));
/// set.discrete.push(UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0));
/// assert!((gpsym::validate::symmetry_separation_rad(&set).unwrap() - 1.0).abs() < 1e-12);
/// ```
pub fn symmetry_separation_rad(set: &SymmetrySet) -> Option<f64> {
    if set.spherical {
        return None;
    }
    let smallest = set
        .discrete
        .iter()
        .map(|g| g.angle())
        .filter(|&a| a > 1e-6)
        .fold(std::f64::consts::PI, f64::min);
    Some(smallest)
}

/// The correctness tolerance (degrees) a validation with `opts` uses on `set`: the override, or
/// max(2 × covering radius, 3°), as [`validate_landscape`] computes it.
pub fn tolerance_deg(opts: &ValidationOptions, set: &SampleSet) -> f64 {
    opts.minima
        .tolerance_deg
        .filter(|t| t.is_finite() && *t >= 0.0)
        .unwrap_or((2.0 * set.covering_radius_deg).max(3.0))
}

/// Checks that `set` is fine enough to validate `analysed`: the correctness tolerance must be at
/// most a quarter of the angle between the object's nearest two symmetries
/// ([`symmetry_separation_rad`]). A coarser set makes every minimum land "within tolerance" of
/// some symmetry and passes vacuously (a cube on 200 samples, the bowl's ADD-S on 100). The
/// error names the object, the angles and the sample count that would do.
pub fn check_sampling(
    analysed: &Analysed,
    opts: &ValidationOptions,
    set: &SampleSet,
) -> Result<()> {
    let Some(sep_rad) = symmetry_separation_rad(&analysed.symmetry.set) else {
        return Ok(());
    };
    let sep_deg = sep_rad.to_degrees();
    let tol_deg = tolerance_deg(opts, set);
    let max_tol_deg = sep_deg / 4.0;
    if tol_deg <= max_tol_deg {
        return Ok(());
    }
    // The covering radius falls as n^(-1/3); the tolerance is twice it (above the 3° floor).
    let cov_needed = max_tol_deg / 2.0;
    let advice = if opts.minima.tolerance_deg.is_none() && max_tol_deg >= 3.0 {
        let ratio = set.covering_radius_deg / cov_needed;
        let n = (set.samples.len() as f64 * ratio.powi(3) * 1.2).ceil();
        format!("use --samples {n:.0} or more")
    } else {
        "no sample count helps at the 3° tolerance floor".to_string()
    };
    Err(Error::InvalidOption(format!(
        "{}: {} samples are too coarse to validate it: the correctness tolerance is {tol_deg:.1}° \
         (covering radius {:.1}°), but its nearest symmetries are {sep_deg:.1}° apart, and a \
         tolerance above a quarter of that ({max_tol_deg:.1}°) would call wrong minima correct; \
         {advice} (or --allow-coarse to run anyway)",
        analysed.report.source,
        set.samples.len(),
        set.covering_radius_deg,
    )))
}
