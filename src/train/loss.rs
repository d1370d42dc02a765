//! The training losses as batched, differentiable burn functions: A(M)GPD on an object's grouped
//! primitives, the group symmetric distance GSD on its symmetry group, and ADD / ADD-S on model
//! points, each with DenseFusion-style confidence weighting.
//!
//! Entry points: [`LossTargets::from_object`] (an object's GP and points as tensors, in the
//! network's normalised units), [`PosePrediction`] (per-pixel poses gathered from the heads),
//! [`pose_distance`] (distance of every predicted pixel pose to the ground truth) and
//! [`confidence_weighted`] (the reference's `D·c − w·ln c`, averaged over valid pixels).
//!
//! The distances follow es6d-reference §1.4 and §2.2: each ground-truth-posed primitive looks for
//! the nearest predicted primitive of the same group, the minimum runs over every member (the
//! paper's "k ≠ j" is not applied), groups are averaged (AGPD) or maximised (MGPD).

use burn::prelude::*;

use crate::gp::GpMetric;

/// Which distance a loss (or an evaluation) uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LossKind {
    /// Each object's own AGPD or MGPD on its grouped primitives (the ES6D loss).
    Amgpd,
    /// ADD-S: each predicted model point to its nearest ground-truth point.
    Adds,
    /// ADD: corresponding model points.
    Add,
    /// GSD: the RMS displacement of the bounding sphere, minimised over the symmetry group
    /// (only correct minima by construction; [`crate::metric::GroupDistance`]).
    Gsd,
    /// Per object, the distance its certificate names
    /// ([`ObjectModel::certified_loss`](crate::train::ObjectModel::certified_loss)): its own
    /// A(M)GPD where that landscape has only correct minima, else GSD.
    Certified,
}

impl LossKind {
    /// The name `--loss` takes (and `config.json` stores).
    pub fn name(self) -> &'static str {
        match self {
            LossKind::Amgpd => "amgpd",
            LossKind::Adds => "adds",
            LossKind::Add => "add",
            LossKind::Gsd => "gsd",
            LossKind::Certified => "certified",
        }
    }

    /// The distance used on an object with these targets: [`LossKind::Certified`] resolves to
    /// the object's certified distance (GSD when it has none), the others to themselves.
    pub fn for_targets(self, targets: &LossTargets) -> LossKind {
        match self {
            LossKind::Certified => targets.certified_loss.unwrap_or(LossKind::Gsd),
            kind => kind,
        }
    }
}

impl std::str::FromStr for LossKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "amgpd" | "agpd" | "mgpd" | "gadd" => Ok(LossKind::Amgpd),
            "adds" | "add-s" | "adi" => Ok(LossKind::Adds),
            "add" => Ok(LossKind::Add),
            "gsd" => Ok(LossKind::Gsd),
            "certified" => Ok(LossKind::Certified),
            other => Err(format!(
                "unknown loss `{other}` (expected amgpd, gsd, certified, adds or add)"
            )),
        }
    }
}

/// An object's loss geometry as tensors, in normalised units (metres / r_n).
#[derive(Debug, Clone)]
pub struct LossTargets {
    /// All GP points, group after group, `[N, 3]`.
    pub gp_points: Tensor<2>,
    /// `(start, len)` of each group in `gp_points`.
    pub gp_groups: Vec<(usize, usize)>,
    /// AGPD (mean over groups) or MGPD (max over groups and points).
    pub gp_metric: GpMetric,
    /// Model surface points, `[M, 3]`.
    pub model_points: Tensor<2>,
    /// The symmetry group for GSD (`None`: GSD falls back to A(M)GPD).
    pub group: Option<GroupTargets>,
    /// The distance [`LossKind::Certified`] uses on this object (`None`: not certified).
    pub certified_loss: Option<LossKind>,
}

/// An object's symmetry group for the GSD loss, in normalised units.
#[derive(Debug, Clone)]
pub struct GroupTargets {
    /// The centre c, `[1, 1, 3, 1]`.
    pub center: Tensor<4>,
    /// r²/3, r = the bounding-sphere radius.
    pub radius_sq_over_3: f64,
    /// [`GroupDistance::rotation_functionals`](crate::metric::GroupDistance::rotation_functionals)
    /// as columns, `[9, K]`.
    pub functionals: Tensor<2>,
    /// The functionals come in triples per coset of a continuous axis.
    pub continuous: bool,
    /// Every rotation is a symmetry (only the centre term remains).
    pub spherical: bool,
}

impl GroupTargets {
    /// Tensors of `group`, already in normalised units (see
    /// [`GroupDistance::scaled`](crate::metric::GroupDistance::scaled)).
    pub fn from_distance(group: &crate::metric::GroupDistance, device: &Device) -> GroupTargets {
        let rows = group.rotation_functionals();
        let k = rows.len();
        let mut cols = vec![0f32; 9 * k.max(1)];
        for (j, row) in rows.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                cols[i * k.max(1) + j] = *v as f32;
            }
        }
        let c = group.center;
        GroupTargets {
            center: Tensor::from_data(
                TensorData::new(vec![c.x as f32, c.y as f32, c.z as f32], [1, 1, 3, 1]),
                device,
            ),
            radius_sq_over_3: group.radius * group.radius / 3.0,
            functionals: Tensor::from_data(TensorData::new(cols, [9, k.max(1)]), device),
            continuous: group.continuous_axis.is_some(),
            spherical: group.spherical || k == 0,
        }
    }
}

impl LossTargets {
    /// Tensors from GP groups and model points already in normalised units.
    pub fn from_object(
        gp_groups: &[Vec<[f32; 3]>],
        gp_metric: GpMetric,
        model_points: &[[f32; 3]],
        device: &Device,
    ) -> LossTargets {
        let mut flat: Vec<f32> = Vec::new();
        let mut ranges = Vec::new();
        for group in gp_groups.iter().filter(|g| !g.is_empty()) {
            ranges.push((flat.len() / 3, group.len()));
            flat.extend(group.iter().flatten());
        }
        let n = flat.len() / 3;
        let m = model_points.len();
        let pts: Vec<f32> = model_points.iter().flatten().copied().collect();
        LossTargets {
            gp_points: Tensor::from_data(TensorData::new(flat, [n, 3]), device),
            gp_groups: ranges,
            gp_metric,
            model_points: Tensor::from_data(TensorData::new(pts, [m, 3]), device),
            group: None,
            certified_loss: None,
        }
    }

    /// The same targets with the symmetry group GSD needs.
    pub fn with_group(mut self, group: Option<GroupTargets>) -> LossTargets {
        self.group = group;
        self
    }

    /// The same targets with the distance the object's certificate names.
    pub fn with_certified_loss(mut self, loss: Option<LossKind>) -> LossTargets {
        self.certified_loss = loss;
        self
    }
}

/// Per-pixel pose predictions of one batch, gathered for each sample's class and pixels.
#[derive(Debug, Clone)]
pub struct PosePrediction {
    /// Quaternions (w first, not normalised), `[B, S, 4]`.
    pub quaternion: Tensor<3>,
    /// Translations (normalised), `[B, S, 3]`.
    pub translation: Tensor<3>,
    /// Confidences in (0, 1), `[B, S]`.
    pub confidence: Tensor<2>,
}

/// Rotation matrices `[B, S, 3, 3]` from quaternions `[B, S, 4]` (w first), normalising first.
pub fn quaternion_to_matrix(q: Tensor<3>) -> Tensor<4> {
    let [b, s, _] = q.dims();
    let norm = q.clone().powi_scalar(2).sum_dim(2).add_scalar(1e-12).sqrt();
    let q = q / norm;
    let part = |i: usize| q.clone().narrow(2, i, 1);
    let (w, x, y, z) = (part(0), part(1), part(2), part(3));
    let two = |t: Tensor<3>| t.mul_scalar(2.0);
    let one = |t: Tensor<3>| t.neg().add_scalar(1.0);
    let xx = x.clone() * x.clone();
    let yy = y.clone() * y.clone();
    let zz = z.clone() * z.clone();
    let xy = x.clone() * y.clone();
    let xz = x.clone() * z.clone();
    let yz = y.clone() * z.clone();
    let wx = w.clone() * x;
    let wy = w.clone() * y;
    let wz = w * z;
    let entries = vec![
        one(two(yy.clone() + zz.clone())),
        two(xy.clone() - wz.clone()),
        two(xz.clone() + wy.clone()),
        two(xy + wz),
        one(two(xx.clone() + zz)),
        two(yz.clone() - wx.clone()),
        two(xz - wy),
        two(yz + wx),
        one(two(xx + yy)),
    ];
    Tensor::cat(entries, 2).reshape([b, s, 3, 3])
}

/// Points `[N, 3]` posed by rotations `[B, S, 3, 3]` and translations `[B, S, 3]` → `[B, S, N, 3]`.
fn pose_points(points: &Tensor<2>, rotation: Tensor<4>, translation: Tensor<3>) -> Tensor<4> {
    let [b, s, _, _] = rotation.dims();
    let [n, _] = points.dims();
    let pts_t = points
        .clone()
        .transpose()
        .unsqueeze_dim::<3>(0)
        .expand([b * s, 3, n]);
    rotation
        .reshape([b * s, 3, 3])
        .matmul(pts_t)
        .swap_dims(1, 2)
        .reshape([b, s, n, 3])
        .add(translation.unsqueeze_dim::<4>(2))
}

/// Euclidean norm over the last axis, with a tiny floor so the gradient at zero stays finite.
fn norm_last<const D: usize, const D2: usize>(v: Tensor<D>) -> Tensor<D2> {
    v.powi_scalar(2)
        .sum_dim(D - 1)
        .add_scalar(1e-12)
        .sqrt()
        .squeeze_dim::<D2>(D - 1)
}

/// Distance of every predicted pixel pose to the ground truth, `[B, S]`, in normalised units.
///
/// `r_gt` is `[B, 3, 3]` and `t_gt` `[B, 3]` (model → camera, translation relative to the crop
/// centre, divided by r_n), as in [`crate::train::batch::Batch`].
pub fn pose_distance(
    kind: LossKind,
    targets: &LossTargets,
    prediction: &PosePrediction,
    r_gt: Tensor<3>,
    t_gt: Tensor<2>,
) -> Tensor<2> {
    let kind = kind.for_targets(targets);
    if kind == LossKind::Gsd
        && let Some(group) = &targets.group
    {
        return gsd_distance(group, prediction, r_gt, t_gt);
    }
    let [b, s, _] = prediction.quaternion.dims();
    let r_pred = quaternion_to_matrix(prediction.quaternion.clone());
    let t_pred = prediction.translation.clone();
    let r_gt = r_gt.unsqueeze_dim::<4>(1);
    let t_gt = t_gt.unsqueeze_dim::<3>(1);
    match kind {
        // GSD without a group (targets made without one): the object's A(M)GPD.
        // (Certified has been resolved above.)
        LossKind::Amgpd | LossKind::Gsd | LossKind::Certified => {
            let pred = pose_points(&targets.gp_points, r_pred, t_pred);
            let gt = pose_points(&targets.gp_points, r_gt, t_gt);
            let mut per_group = Vec::with_capacity(targets.gp_groups.len());
            for &(start, len) in &targets.gp_groups {
                let p = pred.clone().narrow(2, start, len); // [B, S, n, 3]
                let g = gt.clone().narrow(2, start, len); // [B, 1, n, 3]
                let diff = g.unsqueeze_dim::<5>(3) - p.unsqueeze_dim::<5>(2); // [B, S, n_gt, n_pred, 3]
                let d: Tensor<4> = norm_last(diff);
                let nearest = d.min_dim(3).squeeze_dim::<3>(3); // [B, S, n_gt]
                let group = match targets.gp_metric {
                    GpMetric::Mgpd => nearest.max_dim(2),
                    GpMetric::Agpd => nearest.mean_dim(2),
                };
                per_group.push(group); // [B, S, 1]
            }
            let all = Tensor::cat(per_group, 2);
            let d = match targets.gp_metric {
                GpMetric::Mgpd => all.max_dim(2),
                GpMetric::Agpd => all.mean_dim(2),
            };
            d.reshape([b, s])
        }
        LossKind::Adds => {
            let pred = pose_points(&targets.model_points, r_pred, t_pred); // [B, S, M, 3]
            let gt = pose_points(&targets.model_points, r_gt, t_gt); // [B, 1, M, 3]
            // ES6D's direction: every predicted point to its nearest ground-truth point.
            let diff = pred.unsqueeze_dim::<5>(3) - gt.unsqueeze_dim::<5>(2); // [B, S, M, M, 3]
            let d: Tensor<4> = norm_last(diff);
            d.min_dim(3).mean_dim(2).reshape([b, s])
        }
        LossKind::Add => {
            let pred = pose_points(&targets.model_points, r_pred, t_pred);
            let gt = pose_points(&targets.model_points, r_gt, t_gt);
            let d: Tensor<3> = norm_last(pred - gt);
            d.mean_dim(2).reshape([b, s])
        }
    }
}

/// GSD of every predicted pixel pose to the ground truth, `[B, S]`, in normalised units:
/// √(‖Δc‖² + r²/3 · min over S ∈ G of ‖Ṙ − R̂S‖_F²), the rotation term from one product of
/// vec(R̂ᵀṘ) with the group's functionals (mirrors
/// [`GroupDistance::rotation_term_from_functionals`](crate::metric::GroupDistance::rotation_term_from_functionals)).
fn gsd_distance(
    group: &GroupTargets,
    prediction: &PosePrediction,
    r_gt: Tensor<3>,
    t_gt: Tensor<2>,
) -> Tensor<2> {
    let [b, s, _] = prediction.quaternion.dims();
    let r_pred = quaternion_to_matrix(prediction.quaternion.clone()); // [B, S, 3, 3]
    let r_gt = r_gt.unsqueeze_dim::<4>(1).expand([b, s, 3, 3]); // [B, S, 3, 3]
    // The centre's displacement (Ṙc + ṫ) − (R̂c + t̂).
    let c = group.center.clone().expand([b, s, 3, 1]);
    let pred_c =
        r_pred.clone().matmul(c.clone()).reshape([b, s, 3]) + prediction.translation.clone();
    let gt_c = r_gt.clone().matmul(c).reshape([b, s, 3]) + t_gt.unsqueeze_dim::<3>(1);
    let dc2: Tensor<2> = (pred_c - gt_c).powi_scalar(2).sum_dim(2).reshape([b, s]);
    if group.spherical {
        return dc2.add_scalar(1e-12).sqrt();
    }
    // vec(Q), Q = R̂ᵀṘ, against the functionals: [B·S, K].
    let q = r_gt.swap_dims(2, 3).matmul(r_pred).reshape([b * s, 9]);
    let values = q.matmul(group.functionals.clone());
    let best = if group.continuous {
        let [_, k] = values.dims();
        let v = values.reshape([b * s, k / 3, 3]);
        let aqa = v.clone().narrow(2, 0, 1);
        let trace = v.clone().narrow(2, 1, 1);
        let skew = v.narrow(2, 2, 1);
        let amplitude = ((trace - aqa.clone()).powi_scalar(2) + skew.powi_scalar(2))
            .add_scalar(1e-12)
            .sqrt();
        (aqa + amplitude).max_dim(1).reshape([b, s])
    } else {
        values.max_dim(1).reshape([b, s])
    };
    let rotation = best.mul_scalar(-2.0).add_scalar(6.0).clamp_min(0.0);
    (dc2 + rotation.mul_scalar(group.radius_sq_over_3))
        .add_scalar(1e-12)
        .sqrt()
}

/// The reference's confidence-weighted loss per sample, `[B]`: the mean over valid pixels of
/// `D·c − w·ln c` (w = 0.01 in ES6D). `weights` `[B, S]` is 1 for a valid pixel and 0 for padding;
/// a sample without valid pixels contributes 0.
pub fn confidence_weighted(
    distance: Tensor<2>,
    confidence: Tensor<2>,
    weights: Tensor<2>,
    w: f64,
) -> Tensor<1> {
    let [b, _] = distance.dims();
    let c = confidence.clamp_min(1e-6);
    let per_pixel = distance * c.clone() - c.log().mul_scalar(w);
    let count = weights.clone().sum_dim(1).clamp_min(1.0);
    (per_pixel * weights).sum_dim(1).div(count).reshape([b])
}
