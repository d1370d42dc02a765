//! The per-object geometry a training run needs, derived from the meshes by gpsym's own analysis
//! (never typed in): grouped primitives and metric, model points, category, all in metres.
//!
//! Entry points: [`ObjectModel::analyze`] (one mesh), [`ObjectSet`] (the run's objects, their
//! class indices, saved as `objects.json` in the run directory so evaluation uses the same GPs).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::gp::{GpMetric, GroupedPrimitives};
use crate::report::{Analysed, Certificate, ReportOptions, analyze_file};
use crate::train::LossKind;

/// One object's loss and evaluation geometry in metres, model frame.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ObjectModel {
    /// Object id as in the dataset.
    pub obj_id: u32,
    /// The mesh it came from.
    pub source: String,
    /// The paper's category (0 = asymmetric).
    pub category: u8,
    /// Grouped primitives in metres (group 0 = centroid), with AGPD or MGPD.
    pub gp: GroupedPrimitives,
    /// Area-uniform surface points in metres (for ADD / ADD-S).
    pub model_points_m: Vec<[f64; 3]>,
    /// Diameter in metres.
    pub diameter_m: f64,
    /// The group symmetric distance in metres (the GSD loss); absent in runs made before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group_distance_m: Option<crate::metric::GroupDistance>,
    /// The landscape certificate of the object's loss (`--loss certified`): which distance has
    /// only correct minima on this object, its A(M)GPD or the GSD. Absent when not certified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
}

impl ObjectModel {
    /// Analyses one mesh and samples `n_points` surface points (seeded, deterministic). With
    /// `certify_samples`, the GP's loss is certified over that many SO(3) samples
    /// ([`crate::validate::attach_certificate`]), as `gpsym analyze` does.
    pub fn analyze(
        obj_id: u32,
        mesh_path: &Path,
        n_points: usize,
        certify_samples: Option<usize>,
    ) -> Result<ObjectModel> {
        let opts = ReportOptions::default();
        let mut analysed = analyze_file(mesh_path, &opts)?;
        if let Some(samples) = certify_samples {
            crate::validate::attach_certificate(&mut analysed, opts.gp.style, samples)?;
        }
        Ok(ObjectModel::from_analysed(obj_id, &analysed, n_points))
    }

    /// The model of an already analysed mesh.
    pub fn from_analysed(obj_id: u32, analysed: &Analysed, n_points: usize) -> ObjectModel {
        let mesh_path = &analysed.mesh.source();
        let to_m = analysed.report.unit.to_mm() / 1000.0;
        let gp = GroupedPrimitives {
            metric: analysed.report.gp.metric,
            groups: analysed
                .report
                .gp
                .groups
                .iter()
                .map(|g| g.iter().map(|p| Point3::from(p.coords * to_m)).collect())
                .collect(),
        };
        let samples = analysed.mesh.sample_surface(n_points, 0x5eed);
        let model_points_m = samples
            .points
            .iter()
            .map(|p| [p.x * to_m, p.y * to_m, p.z * to_m])
            .collect();
        ObjectModel {
            obj_id,
            source: mesh_path.display().to_string(),
            category: analysed.report.category,
            gp,
            model_points_m,
            diameter_m: analysed.report.diameter * to_m,
            group_distance_m: Some(
                crate::metric::GroupDistance::of_mesh(&analysed.mesh, &analysed.symmetry.set)
                    .scaled(to_m),
            ),
            certificate: analysed.report.certificate.clone(),
        }
    }

    /// The distance `--loss certified` trains this object with: its A(M)GPD when the
    /// certificate holds for it, else GSD (correct minima by construction). `None` without a
    /// certificate.
    pub fn certified_loss(&self) -> Option<LossKind> {
        self.certificate.as_ref().map(|c| {
            if c.valid && c.metric != crate::report::CertifiedMetric::Gsd {
                LossKind::Amgpd
            } else {
                LossKind::Gsd
            }
        })
    }

    /// Symmetric objects (any category but 0) are evaluated with ADD-S in ADD(S).
    pub fn is_symmetric(&self) -> bool {
        self.category != 0
    }

    /// GP groups divided by `r_n_m`, as f32 (network units).
    pub fn gp_normalised(&self, r_n_m: f64) -> Vec<Vec<[f32; 3]>> {
        self.gp
            .groups
            .iter()
            .map(|g| {
                g.iter()
                    .map(|p| {
                        [
                            (p.x / r_n_m) as f32,
                            (p.y / r_n_m) as f32,
                            (p.z / r_n_m) as f32,
                        ]
                    })
                    .collect()
            })
            .collect()
    }

    /// The first `n` model points divided by `r_n_m`, as f32.
    pub fn points_normalised(&self, r_n_m: f64, n: usize) -> Vec<[f32; 3]> {
        self.model_points_m
            .iter()
            .take(n)
            .map(|p| {
                [
                    (p[0] / r_n_m) as f32,
                    (p[1] / r_n_m) as f32,
                    (p[2] / r_n_m) as f32,
                ]
            })
            .collect()
    }

    /// The GP distance metric.
    pub fn metric(&self) -> GpMetric {
        self.gp.metric
    }
}

/// The objects of a run, sorted by id; the class index of an object is its position.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ObjectSet {
    /// The objects, sorted by `obj_id`.
    pub objects: Vec<ObjectModel>,
}

impl ObjectSet {
    /// Analyses (and with `certify_samples`, certifies: [`ObjectModel::analyze`]) every
    /// `(obj_id, mesh)` pair in parallel into a sorted set.
    pub fn analyze(
        meshes: &BTreeMap<u32, PathBuf>,
        n_points: usize,
        certify_samples: Option<usize>,
    ) -> Result<ObjectSet> {
        use rayon::prelude::*;
        let list: Vec<(u32, PathBuf)> = meshes.iter().map(|(k, v)| (*k, v.clone())).collect();
        let objects = list
            .par_iter()
            .map(|(id, path)| ObjectModel::analyze(*id, path, n_points, certify_samples))
            .collect::<Result<Vec<_>>>()?;
        Ok(ObjectSet { objects })
    }

    /// Number of classes the network predicts.
    pub fn num_classes(&self) -> usize {
        self.objects.len()
    }

    /// Class index of `obj_id`.
    pub fn class_of(&self, obj_id: u32) -> Option<usize> {
        self.objects
            .binary_search_by_key(&obj_id, |o| o.obj_id)
            .ok()
    }

    /// The object with `obj_id`.
    pub fn get(&self, obj_id: u32) -> Option<&ObjectModel> {
        self.class_of(obj_id).map(|i| &self.objects[i])
    }

    /// Reads `objects.json`.
    pub fn load(path: &Path) -> Result<ObjectSet> {
        crate::util::read_json(path, "not a gpsym objects file")
    }

    /// Writes `objects.json` atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::util::write_json_atomic(path, self)
    }
}
