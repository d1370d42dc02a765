//! The XYZNet trainer (feature `train`; GPUs with feature `wgpu`): the ES6D network, the
//! A(M)GPD / ADD-S / ADD losses on gpsym's own grouped primitives, training with checkpoints,
//! and ADD(S) / A(M)GPD AUC evaluation.
//!
//! Entry points:
//! - [`XyzNetConfig`] / [`XyzNet`]: the network (`gpsym model-info`).
//! - [`ObjectSet::analyze`]: the GPs and model points of a run's objects, from their meshes.
//! - [`load_samples`], [`Sample`], [`Batch`]: crops from a BOP split, stacked batches.
//! - [`LossKind`], [`pose_distance`], [`confidence_weighted`]: the differentiable losses.
//! - [`TrainConfig`], [`train`], [`RunDir`]: `gpsym train`.
//! - [`predict`], [`evaluate`], [`auc`]: `gpsym eval` and `gpsym predict`.
//! - [`BackendKind::device`]: the CPU (burn-flex) or wgpu device the same code runs on.
//!
//! Units: the network works in the reference's normalised units (metres divided by r_n, 0.10 m
//! for T-LESS and 0.15 m for YCB-V); [`ObjectModel`] keeps metres; reports give metres or mm as
//! their field names say.

mod batch;
mod dataset;
mod eval;
mod loss;
mod model;
mod objects;
mod training;

pub use batch::{Batch, Sample, gather_prediction, synthetic_crop, valid_output_pixels};
pub use dataset::{
    SampleSet, crop_options, default_r_n_m, load_one_sample, load_samples, object_ids,
};
pub use eval::{
    AucRow, EvalReport, PoseErrors, Prediction, auc, distances, evaluate, ground_truth, predict,
};
pub use loss::{
    GroupTargets, LossKind, LossTargets, PosePrediction, confidence_weighted, pose_distance,
    quaternion_to_matrix,
};
pub use model::{XyzNet, XyzNetConfig, XyzNetOutput, upsample_bilinear_2x};
pub use objects::{ObjectModel, ObjectSet};
pub use training::{MetricsLine, Quiet, RunDir, TrainConfig, TrainObserver, TrainSummary, train};

pub use burn::tensor::Device;

use crate::error::Result;

/// Which burn backend runs the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// burn-flex, the pure-Rust multi-threaded CPU backend.
    Cpu,
    /// burn-wgpu (Vulkan, Metal, DX12 or OpenGL; Mesa's lavapipe on CPU-only machines).
    Wgpu,
}

impl std::str::FromStr for BackendKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "cpu" | "flex" => Ok(BackendKind::Cpu),
            "wgpu" | "gpu" => Ok(BackendKind::Wgpu),
            other => Err(format!("unknown backend `{other}` (expected cpu or wgpu)")),
        }
    }
}

impl BackendKind {
    /// The plain (non-autodiff) device of this backend.
    pub fn device(self) -> Result<Device> {
        match self {
            BackendKind::Cpu => Ok(Device::flex()),
            #[cfg(feature = "wgpu")]
            BackendKind::Wgpu => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
            #[cfg(not(feature = "wgpu"))]
            BackendKind::Wgpu => Err(crate::error::Error::InvalidOption(
                "this gpsym was built without the `wgpu` feature (cargo build --features wgpu)"
                    .into(),
            )),
        }
    }
}

/// Learnable parameters of the network (width 1 = full size) for `num_classes` classes.
///
/// Batch-norm running statistics are buffers, not parameters: burn's `Module::num_params`
/// counts them (2 × 9,920 values here), the reference's count does not, so they are skipped.
///
/// ```
/// // The reference's count for T-LESS (30 classes), checked layer by layer in
/// // es6d-reference §4.3: 13,729,536 + 314,752 + 4,562,160.
/// assert_eq!(gpsym::train::parameter_count(30, 1.0), 18_606_448);
/// assert_eq!(gpsym::train::parameter_count(21, 1.0), 18_597_160);
/// ```
pub fn parameter_count(num_classes: usize, width_mult: f64) -> usize {
    let device = Device::flex();
    let net = XyzNetConfig::new(num_classes)
        .with_width_mult(width_mult)
        .init(&device);
    learnable_parameters(&net)
}

/// Learnable parameters of a module, batch-norm running statistics excluded.
pub fn learnable_parameters<M: burn::module::Module>(module: &M) -> usize {
    use burn::module::{ModuleVisitor, Param};
    struct Learnable {
        path: Vec<String>,
        count: usize,
    }
    impl ModuleVisitor for Learnable {
        fn enter_module(&mut self, name: &str, _container_type: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container_type: &str) {
            self.path.pop();
        }
        fn visit_float<const D: usize>(&mut self, param: &Param<burn::Tensor<D>>) {
            let buffer = self
                .path
                .last()
                .is_some_and(|n| n == "running_mean" || n == "running_var");
            if !buffer {
                self.count += param.lazy_shape().num_elements();
            }
        }
    }
    let mut v = Learnable {
        path: Vec::new(),
        count: 0,
    };
    module.visit(&mut v);
    v.count
}

#[cfg(test)]
mod tests;
