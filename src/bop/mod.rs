//! BOP `models_info.json`: reading, writing, and comparing symmetry annotations.
//!
//! Entry points: [`ModelsInfo::load`], [`ModelsInfo::from_reports`], [`ModelsInfo::write`],
//! [`compare`] (the agreement table of `gpsym analyze --compare`).
//! Scene datasets (`scene_gt.json`, `rgb/`, `depth/`, masks): [`scene`].

mod image_io;
pub mod scene;

pub use scene::{model_paths, BopDataset, Frame, GtRecord, ImageRecord, SceneWriter};

use crate::report::{AnalyzeReport, BopContinuous};
use crate::{Error, Result};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One object's entry of `models_info.json` (mm).
#[derive(Debug, Clone, Serialize, Deserialize, Default, PartialEq)]
pub struct ObjectInfo {
    /// Largest vertex distance.
    pub diameter: f64,
    /// Bounding box minimum x.
    pub min_x: f64,
    /// Bounding box minimum y.
    pub min_y: f64,
    /// Bounding box minimum z.
    pub min_z: f64,
    /// Bounding box size x.
    pub size_x: f64,
    /// Bounding box size y.
    pub size_y: f64,
    /// Bounding box size z.
    pub size_z: f64,
    /// Row-major 4×4 discrete symmetries (identity omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetries_discrete: Option<Vec<Vec<f64>>>,
    /// Continuous symmetries.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetries_continuous: Option<Vec<BopContinuous>>,
}

/// A BOP `models_info.json`: object id (as a string) → info, sorted by numeric id.
#[derive(Debug, Clone, Default)]
pub struct ModelsInfo {
    /// Entries keyed by numeric object id.
    pub objects: BTreeMap<u32, ObjectInfo>,
}

/// An axis-aligned bounding box: (minimum corner, maximum corner), mesh unit.
pub type BoundingBox = (nalgebra::Point3<f64>, nalgebra::Point3<f64>);

/// The BOP object id of a model file: the number in `obj_000012.ply`, else `None`.
pub fn object_id(path: &Path) -> Option<u32> {
    let stem = path.file_stem()?.to_str()?;
    let digits = stem.strip_prefix("obj_")?;
    digits.parse().ok()
}

impl ModelsInfo {
    /// Reads a `models_info.json`; errors name the file.
    pub fn load(path: &Path) -> Result<ModelsInfo> {
        let err = |m: String| Error::File {
            path: path.to_path_buf(),
            message: m,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let raw: BTreeMap<String, ObjectInfo> = serde_json::from_str(&text)
            .map_err(|e| err(format!("not a BOP models_info.json: {e}")))?;
        let mut objects = BTreeMap::new();
        for (k, v) in raw {
            let id: u32 = k
                .parse()
                .map_err(|_| err(format!("object key '{k}' is not an integer id")))?;
            objects.insert(id, v);
        }
        Ok(ModelsInfo { objects })
    }

    /// Builds the file from analysis reports, with ids from the file names (`obj_NNNNNN`) or,
    /// failing that, 1-based positions in the (sorted) input order. Lengths are converted to mm.
    /// Two inputs with the same id (two `obj_000001.ply` in different folders, or a position
    /// that equals another file's `obj_` number) are an [`Error::IdCollision`] naming both: an
    /// entry is never dropped silently.
    pub fn from_reports(reports: &[(AnalyzeReport, BoundingBox)]) -> Result<ModelsInfo> {
        let mut objects = BTreeMap::new();
        let mut owner: BTreeMap<u32, &str> = BTreeMap::new();
        for (i, (r, (lo, hi))) in reports.iter().enumerate() {
            let id = object_id(Path::new(&r.source)).unwrap_or(i as u32 + 1);
            if let Some(first) = owner.insert(id, &r.source) {
                return Err(Error::IdCollision {
                    id,
                    first: first.into(),
                    second: r.source.clone().into(),
                });
            }
            let s = r.unit.to_mm();
            let disc: Vec<Vec<f64>> = r
                .bop
                .symmetries_discrete
                .iter()
                .map(|m| m.to_vec())
                .collect();
            objects.insert(
                id,
                ObjectInfo {
                    diameter: r.diameter * s,
                    min_x: lo.x * s,
                    min_y: lo.y * s,
                    min_z: lo.z * s,
                    size_x: (hi.x - lo.x) * s,
                    size_y: (hi.y - lo.y) * s,
                    size_z: (hi.z - lo.z) * s,
                    symmetries_discrete: (!disc.is_empty()).then_some(disc),
                    symmetries_continuous: (!r.bop.symmetries_continuous.is_empty())
                        .then(|| r.bop.symmetries_continuous.clone()),
                },
            );
        }
        Ok(ModelsInfo { objects })
    }

    /// The JSON text (keys as strings, sorted by id).
    pub fn to_json(&self) -> String {
        let mut out = String::from("{\n");
        let n = self.objects.len();
        for (i, (id, info)) in self.objects.iter().enumerate() {
            let v = serde_json::to_string(info).unwrap_or_else(|_| "{}".into());
            out.push_str(&format!(
                "  \"{id}\": {v}{}\n",
                if i + 1 < n { "," } else { "" }
            ));
        }
        out.push_str("}\n");
        out
    }

    /// Writes the file atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::util::write_atomic(path, self.to_json().as_bytes())
    }
}

fn rotation_of(m: &[f64]) -> Option<UnitQuaternion<f64>> {
    if m.len() < 12 {
        return None;
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    // BOP rotations are fitted and carry noise: take the nearest proper rotation.
    crate::metric::nearest_rotation(&r).map(|r| UnitQuaternion::from_rotation_matrix(&r))
}

/// The paper's category of a BOP annotation.
pub fn category_of(info: &ObjectInfo) -> u8 {
    let disc: Vec<UnitQuaternion<f64>> = info
        .symmetries_discrete
        .iter()
        .flatten()
        .filter_map(|m| rotation_of(m))
        .collect();
    let n_cont = info.symmetries_continuous.as_ref().map_or(0, |c| c.len());
    if n_cont >= 2 {
        return 3;
    }
    if n_cont == 1 {
        return if disc.is_empty() { 1 } else { 4 };
    }
    let mut lines: Vec<Vector3<f64>> = Vec::new();
    for q in &disc {
        if let Some(a) = q.axis() {
            if lines.iter().all(|l| l.dot(&a).abs() < 0.996) {
                lines.push(a.into_inner());
            }
        }
    }
    match lines.len() {
        0 => 0,
        1 => 2,
        _ => 5,
    }
}

/// One row of the agreement table.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    /// Object id.
    pub obj_id: u32,
    /// Category from the reference annotation.
    pub reference_category: u8,
    /// Category found.
    pub category: u8,
    /// Discrete symmetries in the reference / found.
    pub reference_discrete: usize,
    /// Discrete symmetries found.
    pub discrete: usize,
    /// Largest angle between a reference discrete rotation and the nearest found one (deg).
    pub discrete_error_deg: Option<f64>,
    /// Angle between the reference continuous axis and the found one (deg).
    pub continuous_axis_error_deg: Option<f64>,
    /// Category, counts and angles all agree (continuous ≤ 2°, discrete ≤ 3°).
    pub agrees: bool,
}

/// Compares found symmetries (as a [`ModelsInfo`]) with a reference annotation.
pub fn compare(found: &ModelsInfo, reference: &ModelsInfo) -> Vec<CompareRow> {
    let mut rows = Vec::new();
    for (id, f) in &found.objects {
        let Some(r) = reference.objects.get(id) else {
            continue;
        };
        let fd: Vec<UnitQuaternion<f64>> = f
            .symmetries_discrete
            .iter()
            .flatten()
            .filter_map(|m| rotation_of(m))
            .collect();
        let rd: Vec<UnitQuaternion<f64>> = r
            .symmetries_discrete
            .iter()
            .flatten()
            .filter_map(|m| rotation_of(m))
            .collect();
        let discrete_error_deg = (!rd.is_empty() && !fd.is_empty()).then(|| {
            rd.iter()
                .map(|q| {
                    fd.iter()
                        .map(|p| q.angle_to(p))
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
                .to_degrees()
        });
        let axis = |c: &BopContinuous| Vector3::new(c.axis[0], c.axis[1], c.axis[2]).normalize();
        let fc: Vec<Vector3<f64>> = f.symmetries_continuous.iter().flatten().map(axis).collect();
        let rc: Vec<Vector3<f64>> = r.symmetries_continuous.iter().flatten().map(axis).collect();
        let continuous_axis_error_deg = (!rc.is_empty() && !fc.is_empty()).then(|| {
            rc.iter()
                .map(|a| {
                    fc.iter()
                        .map(|b| a.dot(b).abs().min(1.0).acos())
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
                .to_degrees()
        });
        let (rcat, fcat) = (category_of(r), category_of(f));
        let agrees = rcat == fcat
            && rd.len() == fd.len()
            && rc.len() == fc.len()
            && discrete_error_deg.is_none_or(|e| e <= 3.0)
            && continuous_axis_error_deg.is_none_or(|e| e <= 2.0);
        rows.push(CompareRow {
            obj_id: *id,
            reference_category: rcat,
            category: fcat,
            reference_discrete: rd.len(),
            discrete: fd.len(),
            discrete_error_deg,
            continuous_axis_error_deg,
            agrees,
        });
    }
    rows
}
