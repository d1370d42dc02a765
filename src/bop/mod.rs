//! BOP `models_info.json`: reading, writing, and comparing symmetry annotations.
//!
//! Entry points: [`ModelsInfo::load`], [`ModelsInfo::from_reports`], [`ModelsInfo::write`],
//! [`compare`] (the agreement table of `gpsym analyze --compare`).
//! Scene datasets (`scene_gt.json`, `rgb/`, `depth/`, masks): [`scene`].

mod image_io;
pub mod scene;

pub use scene::{BopDataset, Frame, GtRecord, ImageRecord, SceneWriter, model_paths};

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

impl ObjectInfo {
    /// The annotation of the object moved by `pose` (model frame → new frame, lengths in mm):
    /// every discrete symmetry S becomes P S P⁻¹, every continuous axis is moved with the
    /// object. The bounding box and diameter are kept (they are not symmetries).
    pub fn transformed(&self, pose: &nalgebra::Isometry3<f64>) -> ObjectInfo {
        let p = pose.to_homogeneous();
        let p_inv = pose.inverse().to_homogeneous();
        let discrete = self.symmetries_discrete.as_ref().map(|list| {
            list.iter()
                .map(|m| {
                    if m.len() != 16 {
                        return m.clone();
                    }
                    let s = nalgebra::Matrix4::from_row_slice(m);
                    let moved = p * s * p_inv;
                    (0..4)
                        .flat_map(|i| (0..4).map(move |j| (i, j)))
                        .map(|(i, j)| moved[(i, j)])
                        .collect()
                })
                .collect()
        });
        let continuous = self.symmetries_continuous.as_ref().map(|list| {
            list.iter()
                .map(|c| {
                    let axis = pose.rotation * Vector3::from(c.axis);
                    let offset = pose * nalgebra::Point3::from(c.offset);
                    BopContinuous {
                        axis: axis.into(),
                        offset: offset.coords.into(),
                    }
                })
                .collect()
        });
        ObjectInfo {
            symmetries_discrete: discrete,
            symmetries_continuous: continuous,
            ..self.clone()
        }
    }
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
        if let Some(a) = q.axis()
            && lines.iter().all(|l| l.dot(&a).abs() < 0.996)
        {
            lines.push(a.into_inner());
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
    /// Non-identity elements of the reference's discrete group (closed; modulo the continuous
    /// rotation when there is a continuous axis).
    pub reference_discrete: usize,
    /// The same count for the symmetries found.
    pub discrete: usize,
    /// Largest angle from an element of either discrete group to the nearest element of the
    /// other side's symmetry set (deg; modulo the continuous rotation where there is one).
    pub discrete_error_deg: Option<f64>,
    /// Angle between the reference continuous axis and the found one (deg).
    pub continuous_axis_error_deg: Option<f64>,
    /// Category, groups and angles all agree (continuous ≤ 2°, discrete ≤ 3°).
    pub agrees: bool,
}

/// An annotation's symmetries as a group: the discrete rotations closed under composition (about
/// the origin; BOP's translations only place the axes) and the continuous axes.
#[derive(Debug, Clone)]
struct AnnotatedGroup {
    /// The closed discrete part, identity first; modulo the continuous rotation when there is
    /// one continuous axis. `None` when the listed rotations do not close into a finite group.
    discrete: Option<Vec<UnitQuaternion<f64>>>,
    /// The continuous axes (unit).
    continuous: Vec<Vector3<f64>>,
}

/// Elements closer than this (rad) are one element of a closed group.
const SAME_ELEMENT_RAD: f64 = 0.035;
/// A closure larger than this is not a finite rotation group within tolerance.
const MAX_GROUP: usize = 240;

impl AnnotatedGroup {
    fn of(info: &ObjectInfo) -> AnnotatedGroup {
        let axis = |c: &BopContinuous| Vector3::new(c.axis[0], c.axis[1], c.axis[2]).normalize();
        let continuous: Vec<Vector3<f64>> = info
            .symmetries_continuous
            .iter()
            .flatten()
            .map(axis)
            .collect();
        let generators: Vec<UnitQuaternion<f64>> = info
            .symmetries_discrete
            .iter()
            .flatten()
            .filter_map(|m| rotation_of(m))
            .collect();
        let circle = (continuous.len() == 1).then(|| continuous[0]);
        AnnotatedGroup {
            discrete: close(&generators, circle.as_ref()),
            continuous,
        }
    }

    /// Angle (rad) from `r` to the nearest element of this side's symmetry set.
    fn distance_rad(&self, r: &UnitQuaternion<f64>) -> f64 {
        let set = crate::symmetry::SymmetrySet {
            center: nalgebra::Point3::origin(),
            discrete: self
                .discrete
                .clone()
                .unwrap_or_else(|| vec![UnitQuaternion::identity()]),
            continuous_axis: (self.continuous.len() == 1)
                .then(|| nalgebra::Unit::new_normalize(self.continuous[0])),
            spherical: self.continuous.len() >= 2,
        };
        set.distance_rad(r)
    }
}

/// Closes `generators` into a group, elements merged within [`SAME_ELEMENT_RAD`] — modulo the
/// rotations about `circle` when given (so every flip perpendicular to a continuous axis is one
/// element). `None` when the closure exceeds [`MAX_GROUP`] elements.
fn close(
    generators: &[UnitQuaternion<f64>],
    circle: Option<&Vector3<f64>>,
) -> Option<Vec<UnitQuaternion<f64>>> {
    let same = |a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>| match circle {
        None => a.angle_to(b) < SAME_ELEMENT_RAD,
        Some(e) => {
            let set = crate::symmetry::SymmetrySet {
                center: nalgebra::Point3::origin(),
                discrete: vec![*b],
                continuous_axis: Some(nalgebra::Unit::new_normalize(*e)),
                spherical: false,
            };
            set.distance_rad(a) < SAME_ELEMENT_RAD
        }
    };
    crate::symmetry::close_group_by(generators, MAX_GROUP, same)
}

/// Compares found symmetries (as a [`ModelsInfo`]) with a reference annotation, as groups: both
/// sides' discrete rotations are closed into groups, and each element of either group must lie
/// within 3° of the other side's symmetry set (for a continuous axis, modulo the rotation about
/// it: a flip about any perpendicular axis is the same symmetry). The continuous axes must agree
/// within 2° and the categories must be equal.
pub fn compare(found: &ModelsInfo, reference: &ModelsInfo) -> Vec<CompareRow> {
    let mut rows = Vec::new();
    for (id, f) in &found.objects {
        let Some(r) = reference.objects.get(id) else {
            continue;
        };
        let (fg, rg) = (AnnotatedGroup::of(f), AnnotatedGroup::of(r));
        let worst_to = |from: &AnnotatedGroup, to: &AnnotatedGroup| {
            from.discrete
                .iter()
                .flatten()
                .map(|q| to.distance_rad(q))
                .fold(0.0, f64::max)
        };
        let count = |g: &AnnotatedGroup| g.discrete.as_ref().map_or(0, |d| d.len() - 1);
        let (n_f, n_r) = (count(&fg), count(&rg));
        let discrete_error_deg =
            (n_f > 0 || n_r > 0).then(|| worst_to(&rg, &fg).max(worst_to(&fg, &rg)).to_degrees());
        let (fc, rc) = (&fg.continuous, &rg.continuous);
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
        let closed = fg.discrete.is_some() && rg.discrete.is_some();
        let agrees = closed
            && rcat == fcat
            && n_f == n_r
            && rc.len().min(2) == fc.len().min(2)
            && discrete_error_deg.is_none_or(|e| e <= 3.0)
            && continuous_axis_error_deg.is_none_or(|e| e <= 2.0);
        rows.push(CompareRow {
            obj_id: *id,
            reference_category: rcat,
            category: fcat,
            reference_discrete: n_r,
            discrete: n_f,
            discrete_error_deg,
            continuous_axis_error_deg,
            agrees,
        });
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::BopContinuous;

    fn info(discrete: &[UnitQuaternion<f64>], continuous: &[[f64; 3]]) -> ObjectInfo {
        let m = |q: &UnitQuaternion<f64>| {
            let r = q.to_rotation_matrix();
            let mut v = vec![0.0; 16];
            for i in 0..3 {
                for j in 0..3 {
                    v[4 * i + j] = r[(i, j)];
                }
            }
            v[15] = 1.0;
            v
        };
        ObjectInfo {
            diameter: 100.0,
            symmetries_discrete: (!discrete.is_empty()).then(|| discrete.iter().map(m).collect()),
            symmetries_continuous: (!continuous.is_empty()).then(|| {
                continuous
                    .iter()
                    .map(|a| BopContinuous {
                        axis: *a,
                        offset: [0.0; 3],
                    })
                    .collect()
            }),
            ..ObjectInfo::default()
        }
    }

    fn one(found: ObjectInfo, reference: ObjectInfo) -> CompareRow {
        let wrap = |o: ObjectInfo| ModelsInfo {
            objects: [(1, o)].into_iter().collect(),
        };
        compare(&wrap(found), &wrap(reference)).remove(0)
    }

    fn rot(axis: Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
    }

    /// Category 4: a flip about x and a flip about any other axis perpendicular to the
    /// continuous z axis are the same symmetry modulo the rotation about z.
    #[test]
    fn category4_flips_about_different_perpendicular_axes_agree() {
        let flip_x = rot(Vector3::x(), std::f64::consts::PI);
        let flip_diag = rot(Vector3::new(1.0, 0.7, 0.0), std::f64::consts::PI);
        let row = one(
            info(&[flip_diag], &[[0.0, 0.0, 1.0]]),
            info(&[flip_x], &[[0.0, 0.0, 1.0]]),
        );
        assert!(row.agrees, "{row:?}");
        assert_eq!((row.discrete, row.reference_discrete), (1, 1));
        // A flip about a tilted axis is not one of them.
        let tilted = rot(Vector3::new(1.0, 0.0, 0.3), std::f64::consts::PI);
        let row = one(
            info(&[tilted], &[[0.0, 0.0, 1.0]]),
            info(&[flip_x], &[[0.0, 0.0, 1.0]]),
        );
        assert!(!row.agrees, "{row:?}");
    }

    /// A generator list and the full group it generates are the same symmetries.
    #[test]
    fn a_generator_list_agrees_with_the_group_it_generates() {
        let g = rot(Vector3::z(), std::f64::consts::FRAC_PI_2);
        let full = [g, g * g, g * g * g];
        let row = one(info(&[g], &[]), info(&full, &[]));
        assert!(row.agrees, "{row:?}");
        assert_eq!((row.discrete, row.reference_discrete), (3, 3));
        // C_2 is not C_4.
        let row = one(info(&[g * g], &[]), info(&full, &[]));
        assert!(!row.agrees, "{row:?}");
    }

    /// Moving the object and its annotation together keeps the annotation valid: conjugated
    /// rotations and moved axes agree with the symmetries of the moved object.
    #[test]
    fn transformed_annotation_follows_the_pose() {
        let g = rot(Vector3::z(), std::f64::consts::FRAC_PI_2);
        let pose = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(5.0, -2.0, 7.0),
            rot(Vector3::new(0.3, -0.5, 0.8), 1.1),
        );
        let moved = info(&[g], &[]).transformed(&pose);
        let g_moved = pose.rotation * g * pose.rotation.inverse();
        assert!(one(moved.clone(), info(&[g_moved], &[])).agrees);
        assert!(!one(moved, info(&[g], &[])).agrees);
        // The matrix maps moved points as the symmetry maps the original ones.
        let m = info(&[g], &[])
            .transformed(&pose)
            .symmetries_discrete
            .unwrap_or_default();
        let s = nalgebra::Matrix4::from_row_slice(&m[0]);
        let x = nalgebra::Point3::new(1.0, 2.0, 3.0);
        let expected = pose * (g * x);
        let got = s * (pose * x).to_homogeneous();
        assert!((got.xyz() - expected.coords).norm() < 1e-9);
        let c = info(&[], &[[0.0, 0.0, 1.0]]).transformed(&pose);
        let axis = Vector3::from(c.symmetries_continuous.unwrap_or_default()[0].axis);
        assert!((axis - pose.rotation * Vector3::z()).norm() < 1e-12);
    }
}
