//! The JSON report of `gpsym analyze` (a contract; see docs/report-schema.md) and the per-file
//! driver that produces it.

use crate::Result;
use crate::gp::{GpOptions, GroupedPrimitives};
use crate::mesh::Mesh;
use crate::symmetry::{
    AnalysisOptions, Category, CriterionCheck, RotationEvidence, SymmetryAnalysis, analyze,
};
use nalgebra::{Matrix3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Length unit of a mesh.
///
/// Serialised as `"mm"`, `"cm"`, `"m"`, `"in"`, or a bare number (millimetres per mesh unit) for a
/// numeric scale. The unit converts lengths for the BOP output only: the symmetry analysis works
/// in units of the object's diameter and does not depend on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    /// Millimetres (BOP models).
    Mm,
    /// Centimetres.
    Cm,
    /// Metres.
    M,
    /// Inches (25.4 mm).
    In,
    /// Any other unit, given as millimetres per mesh unit.
    #[serde(untagged)]
    MmPer(f64),
}

impl Unit {
    /// Millimetres per unit.
    pub fn to_mm(self) -> f64 {
        match self {
            Unit::Mm => 1.0,
            Unit::Cm => 10.0,
            Unit::M => 1000.0,
            Unit::In => 25.4,
            Unit::MmPer(s) => s,
        }
    }

    /// The unit's name: `mm`, `cm`, `m`, `in`, or `mesh unit` for a numeric scale.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Mm => "mm",
            Unit::Cm => "cm",
            Unit::M => "m",
            Unit::In => "in",
            Unit::MmPer(_) => "mesh unit",
        }
    }

    /// The unit's symbol (`mm`, `cm`, `m`, `in`), or `×<mm per unit> mm` for a numeric scale.
    pub fn symbol(self) -> String {
        match self {
            Unit::MmPer(s) => format!("×{s} mm"),
            u => u.name().into(),
        }
    }

    /// The unit guessed from an object's diameter: objects handled in pose estimation are
    /// 1 cm – 2 m, so a diameter above 5 reads as millimetres. Used for the report's lengths
    /// only (`unit_guessed: true`), never for a tolerance.
    pub fn guess(diameter: f64) -> Unit {
        if diameter > 5.0 { Unit::Mm } else { Unit::M }
    }
}

impl std::str::FromStr for Unit {
    type Err = crate::Error;

    /// `mm`, `cm`, `m`, `in` (or `inch`), or a finite number > 0: millimetres per mesh unit.
    ///
    /// ```
    /// use gpsym::report::Unit;
    /// assert_eq!("cm".parse::<Unit>().unwrap().to_mm(), 10.0);
    /// assert_eq!("0.001".parse::<Unit>().unwrap().to_mm(), 0.001);
    /// assert!("furlong".parse::<Unit>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Unit> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mm" => Ok(Unit::Mm),
            "cm" => Ok(Unit::Cm),
            "m" => Ok(Unit::M),
            "in" | "inch" => Ok(Unit::In),
            t => match t.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(Unit::MmPer(x)),
                _ => Err(crate::Error::InvalidOption(format!(
                    "unit '{s}': expected mm, cm, m, in, or a number > 0 (millimetres per mesh unit)"
                ))),
            },
        }
    }
}

/// One symmetry axis line in the report.
#[derive(Debug, Clone, Serialize)]
pub struct SymmetryEntry {
    /// Unit direction.
    pub axis: [f64; 3],
    /// A point on the axis line (mesh unit).
    pub point: [f64; 3],
    /// Order, `null` for a truly continuous axis.
    pub order: Option<u32>,
    /// Treated as continuous (order > ρ or truly continuous).
    pub continuous: bool,
    /// Mean surface distance at the axis's generator rotation (mesh unit).
    pub residual: f64,
}

/// A BOP continuous symmetry.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct BopContinuous {
    /// Axis direction.
    pub axis: [f64; 3],
    /// A point on the axis (mm).
    pub offset: [f64; 3],
}

/// Symmetries in BOP's `models_info.json` convention (mm; identity left out).
#[derive(Debug, Clone, Serialize, Default)]
pub struct BopSymmetries {
    /// Row-major 4×4 transforms x ↦ Rx + t (t in mm).
    pub symmetries_discrete: Vec<[f64; 16]>,
    /// Continuous axes through `offset`.
    pub symmetries_continuous: Vec<BopContinuous>,
}

/// The report of one mesh (field names are a contract).
#[derive(Debug, Clone, Serialize)]
pub struct AnalyzeReport {
    /// The input file.
    pub source: String,
    /// Length unit of every length below (except `bop`, always mm).
    pub unit: Unit,
    /// True when the unit was guessed from the size.
    pub unit_guessed: bool,
    /// Vertex count.
    pub n_vertices: usize,
    /// Face count (0 for point clouds).
    pub n_faces: usize,
    /// Centroid used for the analysis.
    pub centroid: [f64; 3],
    /// Which centroid (volume / surface / point mean).
    pub centroid_kind: crate::mesh::CentroidKind,
    /// Largest vertex distance.
    pub diameter: f64,
    /// Estimated surface noise, as a fraction of the diameter (the median RMS scatter of the
    /// surface about local planes 2.5 % of d across).
    pub surface_noise: f64,
    /// The tolerance floor the symmetry criteria used, as a fraction of the diameter: the
    /// largest of the relative floor, 4 × the surface noise, and an explicit absolute floor.
    pub tolerance_floor: f64,
    /// How far the nearest-point distances to the surface samples fell short of the true
    /// distance at 4 % and 9.5 % of the diameter (fractions of the diameter), measured on the
    /// input and added back before the criteria: zero on a clean surface, a few × the noise on
    /// a noisy one.
    pub distance_shortfall: [f64; 2],
    /// The paper's category (0 = asymmetric).
    pub category: u8,
    /// Its name.
    pub category_name: String,
    /// Symmetry axis lines.
    pub symmetries: Vec<SymmetryEntry>,
    /// Grouped primitives.
    pub gp: GroupedPrimitives,
    /// BOP symmetries.
    pub bop: BopSymmetries,
    /// Stage timings.
    pub timings_ms: BTreeMap<String, f64>,
    /// Evidence that the emitted loss has only correct minima (`gpsym analyze` by default in
    /// paper style, or with `--certify`; absent otherwise). See
    /// [`certify`](crate::validate::certify).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// With [`AnalysisOptions::explain`] (`--explain`): why each entry of `symmetries` (same
    /// order) was accepted, with the margin of every criterion
    /// ([`crate::symmetry::explain`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub symmetry_evidence: Option<Vec<RotationEvidence>>,
    /// With [`AnalysisOptions::explain`]: the rejected candidate rotations closest to passing,
    /// best margin first, with the criteria that rejected each.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near_symmetries: Option<Vec<RotationEvidence>>,
}

/// A loss construction a certificate names or rejected; in JSON "paper_gp", "es6d_gp" or
/// "group_distance".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Construction {
    /// A(M)GPD on the GP built in the paper's style.
    PaperGp,
    /// A(M)GPD on the GP built in ES6D's code's style.
    Es6dGp,
    /// The group symmetric distance GSD on the symmetry set.
    GroupDistance,
}

impl Construction {
    /// The construction of a GP built in `style`.
    pub fn of_style(style: crate::gp::GpStyle) -> Construction {
        match style {
            crate::gp::GpStyle::Paper => Construction::PaperGp,
            crate::gp::GpStyle::Es6d => Construction::Es6dGp,
        }
    }

    /// The name in reports: "paper_gp", "es6d_gp", "group_distance".
    pub fn name(self) -> &'static str {
        match self {
            Construction::PaperGp => "paper_gp",
            Construction::Es6dGp => "es6d_gp",
            Construction::GroupDistance => "group_distance",
        }
    }
}

impl std::fmt::Display for Construction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// The distance a certificate validated; in JSON "AGPD", "MGPD" or "GSD".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CertifiedMetric {
    /// The average grouped-primitive distance.
    #[serde(rename = "AGPD")]
    Agpd,
    /// The maximum grouped-primitive distance (category 2).
    #[serde(rename = "MGPD")]
    Mgpd,
    /// The group symmetric distance ([`crate::metric::GroupDistance`]).
    #[serde(rename = "GSD")]
    Gsd,
}

impl CertifiedMetric {
    /// The A(M)GPD a GP calls for.
    pub fn of_gp(gp: &GroupedPrimitives) -> CertifiedMetric {
        match gp.metric {
            crate::gp::GpMetric::Agpd => CertifiedMetric::Agpd,
            crate::gp::GpMetric::Mgpd => CertifiedMetric::Mgpd,
        }
    }

    /// The name in reports: "AGPD", "MGPD", "GSD".
    pub fn name(self) -> &'static str {
        match self {
            CertifiedMetric::Agpd => "AGPD",
            CertifiedMetric::Mgpd => "MGPD",
            CertifiedMetric::Gsd => crate::metric::GSD_NAME,
        }
    }
}

impl std::fmt::Display for CertifiedMetric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// A construction that was validated and failed, before the one the certificate names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RejectedConstruction {
    /// Which construction.
    pub construction: Construction,
    /// Its distance (AGPD or MGPD).
    pub metric: CertifiedMetric,
    /// Distinct minima of its landscape.
    pub minima: usize,
    /// How many of them are incorrect.
    pub incorrect_minima: usize,
    /// Symmetry elements no minimum reaches.
    pub missed_symmetries: usize,
}

/// The certificate of the report: the landscape validation of the loss the report emits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// The certified distance: AGPD / MGPD on the report's `gp`, or GSD (the group symmetric
    /// distance on the report's symmetry set, [`crate::metric::GroupDistance`]).
    pub metric: CertifiedMetric,
    /// The construction certified.
    pub construction: Construction,
    /// SO(3) samples of the validation.
    pub samples: usize,
    /// Their covering radius, degrees.
    pub covering_radius_deg: f64,
    /// Distinct minima found.
    pub minima: usize,
    /// Minima off the symmetry set.
    pub incorrect_minima: usize,
    /// Symmetry elements that no minimum reaches.
    pub missed_symmetries: usize,
    /// No incorrect minimum and no missed symmetry.
    pub valid: bool,
    /// The constructions tried first that failed, in order.
    pub rejected: Vec<RejectedConstruction>,
}

/// Everything one analysed mesh yields, for callers that need more than the report.
#[derive(Debug, Clone)]
pub struct Analysed {
    /// The mesh.
    pub mesh: Mesh,
    /// The symmetry analysis.
    pub symmetry: SymmetryAnalysis,
    /// The report.
    pub report: AnalyzeReport,
}

fn arr(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rounds to 1e-9 relative so the JSON is identical across runs and thread counts even where
/// floating sums are reassociated.
fn r9(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(9 - x.abs().log10().ceil() as i32);
    (x * scale).round() / scale
}

/// BOP symmetries from an analysis (mesh unit → mm with `to_mm`).
pub fn bop_symmetries(sym: &SymmetryAnalysis, to_mm: f64) -> BopSymmetries {
    let mut out = BopSymmetries::default();
    let c = sym.set.center.coords * to_mm;
    let push_discrete = |out: &mut BopSymmetries, q: &UnitQuaternion<f64>| {
        let r: Matrix3<f64> = *q.to_rotation_matrix().matrix();
        let t = c - r * c;
        let mut m = [0.0; 16];
        for i in 0..3 {
            for j in 0..3 {
                m[4 * i + j] = r9(r[(i, j)]);
            }
            m[4 * i + 3] = r9(t[i]);
        }
        m[15] = 1.0;
        out.symmetries_discrete.push(m);
    };
    match (sym.category, sym.set.continuous_axis) {
        (Category::Spherical, _) => {
            // BOP has no spherical entry: three perpendicular continuous axes through the centre.
            for a in [
                nalgebra::Vector3::x(),
                nalgebra::Vector3::y(),
                nalgebra::Vector3::z(),
            ] {
                out.symmetries_continuous.push(BopContinuous {
                    axis: arr(&a),
                    offset: arr(&c).map(r9),
                });
            }
        }
        (_, Some(e)) => {
            out.symmetries_continuous.push(BopContinuous {
                axis: arr(&e).map(r9),
                offset: arr(&c).map(r9),
            });
            for q in sym.set.discrete.iter().skip(1) {
                push_discrete(&mut out, q);
            }
        }
        _ => {
            for q in sym.group.iter().skip(1) {
                push_discrete(&mut out, q);
            }
        }
    }
    out
}

/// `e` with every number rounded as the rest of the report.
fn rounded(e: &RotationEvidence) -> RotationEvidence {
    RotationEvidence {
        axis: e.axis.map(r9),
        point: e.point.map(r9),
        angle_deg: r9(e.angle_deg),
        margin: r9(e.margin),
        mean: r9(e.mean),
        checks: e
            .checks
            .iter()
            .map(|c| CriterionCheck {
                value: r9(c.value),
                bound: r9(c.bound),
                margin: r9(c.margin),
                ..*c
            })
            .collect(),
        ..e.clone()
    }
}

/// Options of [`analyze_file`].
#[derive(Debug, Clone, Default)]
pub struct ReportOptions {
    /// Symmetry analysis options.
    pub analysis: AnalysisOptions,
    /// GP options.
    pub gp: GpOptions,
    /// Unit override (`None` = guess).
    pub unit: Option<Unit>,
}

/// Loads, analyses and reports one mesh file.
pub fn analyze_file(path: &Path, opts: &ReportOptions) -> Result<Analysed> {
    let t0 = Instant::now();
    let mesh = Mesh::load(path)?;
    let t_load = t0.elapsed().as_secs_f64() * 1e3;
    analyze_mesh(mesh, opts, t_load)
}

/// Analyses and reports an already loaded mesh.
pub fn analyze_mesh(mesh: Mesh, opts: &ReportOptions, t_load_ms: f64) -> Result<Analysed> {
    let t1 = Instant::now();
    // The unit reaches the analysis (for an explicit absolute tolerance only).
    let mut analysis = opts.analysis.clone();
    if analysis.mm_per_unit.is_none() {
        analysis.mm_per_unit = opts.unit.map(Unit::to_mm);
    }
    let symmetry = analyze(&mesh, &analysis)?;
    let t_sym = t1.elapsed().as_secs_f64() * 1e3;
    let t2 = Instant::now();
    let gp = GroupedPrimitives::build(&mesh, &symmetry, &opts.gp);
    let t_gp = t2.elapsed().as_secs_f64() * 1e3;
    let (unit, unit_guessed) = match opts.unit {
        Some(u) => (u, false),
        None => (Unit::guess(symmetry.diameter), true),
    };
    let mut timings_ms = BTreeMap::new();
    timings_ms.insert("load".to_string(), t_load_ms);
    timings_ms.insert("symmetry".to_string(), t_sym);
    timings_ms.insert("gp".to_string(), t_gp);
    let gp = GroupedPrimitives {
        metric: gp.metric,
        groups: gp
            .groups
            .iter()
            .map(|g| g.iter().map(|p| p.map(r9)).collect())
            .collect(),
    };
    let report = AnalyzeReport {
        source: mesh.source().display().to_string(),
        unit,
        unit_guessed,
        n_vertices: mesh.vertices().len(),
        n_faces: mesh.faces().len(),
        centroid: arr(&symmetry.centroid.coords).map(r9),
        centroid_kind: symmetry.centroid_kind,
        diameter: r9(symmetry.diameter),
        surface_noise: r9(symmetry.surface_noise),
        tolerance_floor: r9(symmetry.tolerance_floor),
        distance_shortfall: symmetry.distance_shortfall.map(r9),
        category: symmetry.category.number(),
        category_name: symmetry.category.name().to_string(),
        symmetries: symmetry
            .axes
            .iter()
            .map(|a| SymmetryEntry {
                axis: arr(&a.axis).map(r9),
                point: arr(&a.point.coords).map(r9),
                order: a.order,
                continuous: a.continuous,
                residual: r9(a.residual),
            })
            .collect(),
        bop: bop_symmetries(&symmetry, unit.to_mm()),
        gp,
        timings_ms,
        certificate: None,
        symmetry_evidence: analysis
            .explain
            .then(|| symmetry.evidence.iter().map(rounded).collect()),
        near_symmetries: analysis
            .explain
            .then(|| symmetry.near_symmetries.iter().map(rounded).collect()),
    };
    Ok(Analysed {
        mesh,
        symmetry,
        report,
    })
}
