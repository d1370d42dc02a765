//! Inference and evaluation: the reference's output selection (the most confident valid pixel),
//! ADD, ADD-S, ADD(S) and A(M)GPD per prediction, and the PoseCNN-style AUC up to 10 cm.
//!
//! Entry points: [`predict`] (poses for a set of samples), [`evaluate`] (per object and overall
//! AUCs, the `gpsym eval` report), [`auc`] (the accuracy–threshold area, 0–100).

use std::collections::BTreeMap;
use std::time::Instant;

use burn::prelude::*;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use super::batch::{Sample, valid_output_pixels};
use super::model::XyzNet;
use super::objects::ObjectSet;
use crate::metric::{add, adds_directed, amgpd};

/// One predicted pose, camera frame, metres.
#[derive(Debug, Clone, Serialize)]
pub struct Prediction {
    /// Object id.
    pub obj_id: u32,
    /// Predicted rotation, model → camera, row-major.
    pub r_m2c: [f64; 9],
    /// Predicted translation in metres.
    pub t_m2c_m: [f64; 3],
    /// Confidence of the chosen pixel.
    pub confidence: f64,
    /// The chosen output pixel (row-major index into the (R/4)² map).
    pub pixel: usize,
}

impl Prediction {
    /// The pose as an isometry (metres).
    pub fn isometry(&self) -> Isometry3<f64> {
        let m = Matrix3::from_row_slice(&self.r_m2c);
        let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
        Isometry3::from_parts(
            Translation3::new(self.t_m2c_m[0], self.t_m2c_m[1], self.t_m2c_m[2]),
            r,
        )
    }
}

/// The ground-truth pose of a sample, camera frame, metres.
pub fn ground_truth(sample: &Sample) -> Isometry3<f64> {
    let m: Matrix3<f64> = sample.r_m2c.cast();
    let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Isometry3::from_parts(Translation3::from(sample.t_m2c_m()), r)
}

/// Predicts a pose for every sample (batches of `batch_size`), with the mean wall time per
/// sample in milliseconds. `net` should be in inference mode ([`burn::module::Module::valid`]).
pub fn predict(
    net: &XyzNet,
    objects: &ObjectSet,
    samples: &[Sample],
    batch_size: usize,
    device: &Device,
) -> (Vec<Prediction>, f64) {
    let t0 = Instant::now();
    let mut out = Vec::with_capacity(samples.len());
    for chunk in samples.chunks(batch_size.max(1)) {
        let refs: Vec<&Sample> = chunk.iter().collect();
        let r = chunk[0].resolution;
        let b = chunk.len();
        let mut input = Vec::with_capacity(b * 6 * r * r);
        for s in &refs {
            input.extend_from_slice(&s.input);
        }
        let input = Tensor::<4>::from_data(TensorData::new(input, [b, 6, r, r]), device);
        let output = net.forward(input);
        let c = net.num_classes();
        let hw = (r / 4) * (r / 4);
        let quat = to_vec(output.quaternion);
        let trans = to_vec(output.translation);
        let conf = to_vec(output.confidence);
        for (i, s) in chunk.iter().enumerate() {
            let class = objects.class_of(s.obj_id).unwrap_or(0);
            let mut candidates = valid_output_pixels(s);
            if candidates.len() < 32 {
                candidates = (0..hw).collect();
            }
            let conf_at = |p: usize| conf[(i * c + class) * hw + p];
            let pixel = candidates
                .iter()
                .copied()
                .max_by(|&a, &b| conf_at(a).total_cmp(&conf_at(b)))
                .unwrap_or(0);
            let q = |k: usize| quat[((i * c + class) * 4 + k) * hw + pixel] as f64;
            let t = |k: usize| trans[((i * c + class) * 3 + k) * hw + pixel] as f64;
            let rot =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q(0), q(1), q(2), q(3)));
            let m = rot.to_rotation_matrix();
            let tt = Vector3::new(t(0), t(1), t(2)) * s.r_n_m + s.centre_m;
            let mut r_m2c = [0.0; 9];
            for a in 0..3 {
                for bb in 0..3 {
                    r_m2c[3 * a + bb] = m[(a, bb)];
                }
            }
            out.push(Prediction {
                obj_id: s.obj_id,
                r_m2c,
                t_m2c_m: [tt.x, tt.y, tt.z],
                confidence: conf_at(pixel) as f64,
                pixel,
            });
        }
    }
    let ms = t0.elapsed().as_secs_f64() * 1e3 / samples.len().max(1) as f64;
    (out, ms)
}

fn to_vec(t: Tensor<4>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap_or_default()
}

/// Area under the accuracy–threshold curve from 0 to `max_m`, as a percentage, computed exactly
/// as PoseCNN's `VOCap` (which ES6D's evaluators call): the sorted errors d₀ ≤ d₁ ≤ … are the
/// curve's breakpoints, and the interval ending at dₖ is credited with the accuracy (k+1)/n
/// reached at its right end. Errors above `max_m` (and non-finite ones) count as failures.
///
/// ```
/// use gpsym::train::auc;
/// // Every error 0: full marks. Every error beyond 10 cm: nothing.
/// assert!((auc(&[0.0, 0.0], 0.1) - 100.0).abs() < 1e-9);
/// assert_eq!(auc(&[0.2, f64::NAN], 0.1), 0.0);
/// // One of two at 5 cm: VOCap credits 1/2 on [0, 5 cm] and on [5, 10 cm].
/// assert!((auc(&[0.05, 1.0], 0.1) - 50.0).abs() < 1e-9);
/// // Two of two at 2 and 6 cm: 1/2 on [0, 2], 1 on [2, 10] → 90 %.
/// assert!((auc(&[0.02, 0.06], 0.1) - 90.0).abs() < 1e-9);
/// ```
pub fn auc(distances_m: &[f64], max_m: f64) -> f64 {
    let n = distances_m.len();
    if n == 0 {
        return 0.0;
    }
    let mut d: Vec<f64> = distances_m
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x <= max_m)
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    d.sort_by(f64::total_cmp);
    let mut area = 0.0;
    let mut prev = 0.0;
    for (k, x) in d.iter().enumerate() {
        area += (x - prev) * (k + 1) as f64 / n as f64;
        prev = *x;
    }
    area += (max_m - prev) * d.len() as f64 / n as f64;
    100.0 * area / max_m
}

/// AUCs of one object or of all predictions.
#[derive(Debug, Clone, Serialize)]
pub struct AucRow {
    /// Object id (absent in the overall row).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obj_id: Option<u32>,
    /// Evaluated samples.
    pub samples: usize,
    /// ADD-S AUC (ES6D direction: prediction → GT), 0–100.
    pub adds_auc: f64,
    /// ADD(S) AUC: ADD for asymmetric objects, ADD-S for symmetric ones.
    pub add_or_adds_auc: f64,
    /// A(M)GPD AUC on the raw GP in metres.
    pub amgpd_auc: f64,
    /// GSD AUC (absent for runs whose objects were stored without their group distance).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gsd_auc: Option<f64>,
    /// ADD AUC.
    pub add_auc: f64,
    /// Mean ADD-S in millimetres.
    pub mean_adds_mm: f64,
    /// Mean A(M)GPD in millimetres.
    pub mean_amgpd_mm: f64,
    /// Mean GSD in millimetres (absent with `gsd_auc`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_gsd_mm: Option<f64>,
}

/// The `gpsym eval` report.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Evaluated samples.
    pub samples: usize,
    /// ADD-S AUC over all samples (pooled, PoseCNN convention).
    pub adds_auc: f64,
    /// ADD(S) AUC over all samples.
    pub add_or_adds_auc: f64,
    /// A(M)GPD AUC over all samples.
    pub amgpd_auc: f64,
    /// GSD AUC over all samples (absent when some object has no group distance).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gsd_auc: Option<f64>,
    /// ADD AUC over all samples.
    pub add_auc: f64,
    /// AUC threshold range in metres.
    pub max_threshold_m: f64,
    /// Mean inference time per sample in milliseconds (network forward and selection).
    pub inference_ms_per_sample: f64,
    /// Per object, sorted by id.
    pub per_object: Vec<AucRow>,
    /// Samples that could not be used and why (from data preparation).
    pub skipped: BTreeMap<String, usize>,
}

/// One prediction's errors against its ground truth, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseErrors {
    /// ADD: corresponding model points.
    pub add_m: f64,
    /// ADD-S, ES6D direction (prediction → ground truth).
    pub adds_m: f64,
    /// A(M)GPD on the object's GP.
    pub amgpd_m: f64,
    /// GSD on the object's symmetry group (`None` for objects stored without it).
    pub gsd_m: Option<f64>,
}

/// Per-sample errors; `None` when the sample's object is not in `objects`.
pub fn distances(objects: &ObjectSet, sample: &Sample, pred: &Prediction) -> Option<PoseErrors> {
    let object = objects.get(sample.obj_id)?;
    let gt = ground_truth(sample);
    let est = pred.isometry();
    let pts: Vec<Point3<f64>> = object
        .model_points_m
        .iter()
        .map(|p| Point3::new(p[0], p[1], p[2]))
        .collect();
    Some(PoseErrors {
        add_m: add(&pts, &gt, &est),
        adds_m: adds_directed(&pts, &est, &gt),
        amgpd_m: amgpd(&object.gp, &gt, &est),
        gsd_m: object
            .group_distance_m
            .as_ref()
            .map(|g| g.distance(&gt, &est)),
    })
}

/// The AUCs and means of a selection of (symmetric, errors) rows.
fn auc_row(obj_id: Option<u32>, rows: &[(bool, PoseErrors)], max_m: f64) -> AucRow {
    let pick = |f: &dyn Fn(&(bool, PoseErrors)) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let add_d = pick(&|r| r.1.add_m);
    let adds_d = pick(&|r| r.1.adds_m);
    let gp_d = pick(&|r| r.1.amgpd_m);
    let adds_or = pick(&|r| if r.0 { r.1.adds_m } else { r.1.add_m });
    let gsd_d: Option<Vec<f64>> = rows.iter().map(|r| r.1.gsd_m).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64 * 1e3;
    AucRow {
        obj_id,
        samples: rows.len(),
        adds_auc: auc(&adds_d, max_m),
        add_or_adds_auc: auc(&adds_or, max_m),
        amgpd_auc: auc(&gp_d, max_m),
        gsd_auc: gsd_d.as_deref().map(|d| auc(d, max_m)),
        add_auc: auc(&add_d, max_m),
        mean_adds_mm: mean(&adds_d),
        mean_amgpd_mm: mean(&gp_d),
        mean_gsd_mm: gsd_d.as_deref().map(mean),
    }
}

/// Evaluates predictions against their samples.
pub fn evaluate(
    objects: &ObjectSet,
    samples: &[Sample],
    predictions: &[Prediction],
    inference_ms_per_sample: f64,
    skipped: BTreeMap<String, usize>,
) -> EvalReport {
    use rayon::prelude::*;
    let max_m = 0.1;
    let rows: Vec<(u32, (bool, PoseErrors))> = samples
        .par_iter()
        .zip(predictions.par_iter())
        .filter_map(|(s, p)| {
            let sym = objects.get(s.obj_id)?.is_symmetric();
            Some((s.obj_id, (sym, distances(objects, s, p)?)))
        })
        .collect();
    let all: Vec<(bool, PoseErrors)> = rows.iter().map(|r| r.1).collect();
    let overall = auc_row(None, &all, max_m);
    let mut ids: Vec<u32> = rows.iter().map(|r| r.0).collect();
    ids.sort_unstable();
    ids.dedup();
    let per_object = ids
        .iter()
        .map(|&id| {
            let sel: Vec<(bool, PoseErrors)> =
                rows.iter().filter(|r| r.0 == id).map(|r| r.1).collect();
            auc_row(Some(id), &sel, max_m)
        })
        .collect();
    EvalReport {
        samples: overall.samples,
        adds_auc: overall.adds_auc,
        add_or_adds_auc: overall.add_or_adds_auc,
        amgpd_auc: overall.amgpd_auc,
        gsd_auc: overall.gsd_auc,
        add_auc: overall.add_auc,
        max_threshold_m: max_m,
        inference_ms_per_sample,
        per_object,
        skipped,
    }
}
