//! `gpsym validate`: an object's loss landscape over SO(3), its minima, and whether every
//! minimum is a correct pose (the paper's §3.5 validation, made into a CI check).
//!
//! Entry points: [`validate_object`] (one analysed mesh → [`Validation`]),
//! [`validate_object_on`] with a shared [`SampleSet`] (many objects, one graph), [`LossKind`],
//! [`sweeps`] (the paper's Fig. 1 curves).

use crate::gp::{GpMetric, GroupedPrimitives};
use crate::landscape::{
    validate_landscape, Landscape, ReportMeta, ValidateOptions, ValidateReport,
};
use crate::report::Analysed;
use crate::so3::{covering_radius_deg, super_fibonacci, Neighbours};
use crate::symmetry::Category;
use crate::{metric, Result};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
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
    move |rotations: &[UnitQuaternion<f64>]| match loss {
        LossKind::Amgpd => metric::amgpd_batch(gp, &center, rotations),
        LossKind::Agpd => metric::agpd_batch(gp, &center, rotations),
        LossKind::Adds => metric::adds_batch(points, &center, rotations),
        LossKind::Add => metric::add_batch(points, &center, rotations),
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
            ) {
                if let Some(a) = analysed.symmetry.axes.first() {
                    let (p, _) = crate::symmetry::refine::perpendicular_basis(&a.axis);
                    axes.push((format!("perpendicular axis {}", direction_label(&p)), p));
                }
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
