//! The training loop: Adam with the reference schedule, checkpoints that resume, a metrics log,
//! and a hard stop on a non-finite loss.
//!
//! Entry points: [`TrainConfig`] (every knob, saved with the run), [`train`] (runs or resumes a
//! run in a directory), [`RunDir`] (the files a run directory holds).
//!
//! A run directory holds `config.json`, `objects.json` (the GPs and model points the losses
//! used), `metrics.jsonl` (one JSON line per logged step: `step`, `loss`, `distance`, `lr`,
//! `samples_per_s`), and `checkpoint/` (`model.bpk`, `optimizer.bpk`, `state.json`), each
//! written atomically, so an interrupted run resumes from its last checkpoint.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::batch::{Batch, Sample, gather_prediction};
use super::loss::{LossKind, LossTargets, confidence_weighted, pose_distance};
use super::model::{XyzNet, XyzNetConfig};
use super::objects::ObjectSet;
use crate::data::{AugmentOptions, augment};
use crate::error::{Error, Result};

/// Every setting of a training run (saved as `config.json`).
#[derive(Config, Debug)]
pub struct TrainConfig {
    /// The distance the loss uses.
    pub loss: LossKind,
    /// Optimiser steps.
    #[config(default = 1000)]
    pub steps: usize,
    /// Samples per step (the reference uses 64 per GPU).
    #[config(default = 16)]
    pub batch_size: usize,
    /// Adam learning rate (the reference's 0.002 per GPU).
    #[config(default = 0.002)]
    pub learning_rate: f64,
    /// Linear warm-up from lr/10 over this many steps (the reference: 100 iterations).
    #[config(default = 100)]
    pub warmup_steps: usize,
    /// Fraction of the steps after which the rate drops ×0.1 (the reference: epoch 60 of 120).
    #[config(default = 0.5)]
    pub decay_at: f64,
    /// Weight w of the confidence regulariser `−w·ln c` (ES6D: 0.01).
    #[config(default = 0.01)]
    pub confidence_weight: f64,
    /// At most this many valid output pixels per sample enter the loss.
    #[config(default = 64)]
    pub max_pixels: usize,
    /// Model points for ADD / ADD-S losses.
    #[config(default = 256)]
    pub model_points: usize,
    /// Network channel-width multiplier.
    #[config(default = 1.0)]
    pub width_mult: f64,
    /// Crop side in pixels.
    #[config(default = 128)]
    pub resolution: usize,
    /// Normalisation radius r_n in metres (0.10 T-LESS, 0.15 YCB-V).
    #[config(default = 0.1)]
    pub r_n_m: f64,
    /// Random xyz noise, translation shift and colour jitter per step (es6d-reference §5.1).
    #[config(default = true)]
    pub augment: bool,
    /// Seed of weight initialisation and sample order.
    #[config(default = 7)]
    pub seed: u64,
    /// Write a metrics line every this many steps.
    #[config(default = 10)]
    pub log_every: usize,
    /// Write a checkpoint every this many steps (and at the end).
    #[config(default = 100)]
    pub checkpoint_every: usize,
}

impl TrainConfig {
    /// Learning rate at `step` (0-based): warm-up, then constant, then ×0.1.
    pub fn learning_rate_at(&self, step: usize) -> f64 {
        let base = self.learning_rate;
        if step < self.warmup_steps {
            let f = step as f64 / self.warmup_steps.max(1) as f64;
            return base * (0.1 + 0.9 * f);
        }
        if (step as f64) >= self.decay_at * self.steps as f64 {
            base * 0.1
        } else {
            base
        }
    }

    /// The network this run trains.
    pub fn network(&self, num_classes: usize) -> XyzNetConfig {
        XyzNetConfig::new(num_classes)
            .with_width_mult(self.width_mult)
            .with_resolution(self.resolution)
    }
}

/// The files of a run directory.
#[derive(Debug, Clone)]
pub struct RunDir {
    /// The directory.
    pub root: PathBuf,
}

impl RunDir {
    /// A run directory at `root` (not created until written).
    pub fn new(root: impl Into<PathBuf>) -> RunDir {
        RunDir { root: root.into() }
    }
    /// `config.json`.
    pub fn config(&self) -> PathBuf {
        self.root.join("config.json")
    }
    /// `objects.json`.
    pub fn objects(&self) -> PathBuf {
        self.root.join("objects.json")
    }
    /// `metrics.jsonl`.
    pub fn metrics(&self) -> PathBuf {
        self.root.join("metrics.jsonl")
    }
    /// `checkpoint/model.bpk`.
    pub fn model(&self) -> PathBuf {
        self.root.join("checkpoint").join("model.bpk")
    }
    /// `checkpoint/optimizer.bpk`.
    pub fn optimizer(&self) -> PathBuf {
        self.root.join("checkpoint").join("optimizer.bpk")
    }
    /// `checkpoint/state.json`.
    pub fn state(&self) -> PathBuf {
        self.root.join("checkpoint").join("state.json")
    }

    /// Reads the run's configuration.
    pub fn load_config(&self) -> Result<TrainConfig> {
        crate::util::read_json(&self.config(), "bad run configuration")
    }

    /// Loads the trained network (inference mode) onto `device`.
    pub fn load_network(&self, device: &Device) -> Result<(XyzNet, TrainConfig, ObjectSet)> {
        let config = self.load_config()?;
        let objects = ObjectSet::load(&self.objects())?;
        let net = config.network(objects.num_classes()).init(device);
        let path = self.model();
        let net = net.try_load_file(&path).map_err(|e| Error::File {
            path: path.clone(),
            message: format!("cannot load checkpoint: {e}"),
        })?;
        Ok((net.valid(), config, objects))
    }
}

/// Progress of a resumable run (`checkpoint/state.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunState {
    /// Steps completed.
    step: usize,
}

/// One logged line of `metrics.jsonl`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MetricsLine {
    /// Steps completed.
    pub step: usize,
    /// Mean batch loss over the logged steps.
    pub loss: f64,
    /// Mean pose distance (the loss's own, in metres) over the logged steps' pixels.
    pub distance_m: f64,
    /// Learning rate at this step.
    pub lr: f64,
    /// Training throughput over the logged steps.
    pub samples_per_s: f64,
}

/// What a finished [`train`] call reports.
#[derive(Debug, Clone, Serialize)]
pub struct TrainSummary {
    /// Steps completed in total (including resumed ones).
    pub steps: usize,
    /// Loss of the first logged window of this call.
    pub first_loss: Option<f64>,
    /// Loss of the last logged window.
    pub last_loss: Option<f64>,
    /// Learnable parameters of the network.
    pub parameters: usize,
    /// Mean training throughput of this call.
    pub samples_per_s: f64,
}

/// Loss targets per class, in network units.
pub(crate) fn loss_targets(
    objects: &ObjectSet,
    r_n_m: f64,
    n_points: usize,
    device: &Device,
) -> Vec<LossTargets> {
    objects
        .objects
        .iter()
        .map(|o| {
            LossTargets::from_object(
                &o.gp_normalised(r_n_m),
                o.metric(),
                &o.points_normalised(r_n_m, n_points),
                device,
            )
            .with_group(
                o.group_distance_m.as_ref().map(|g| {
                    super::loss::GroupTargets::from_distance(&g.scaled(1.0 / r_n_m), device)
                }),
            )
            .with_certified_loss(o.certified_loss())
        })
        .collect()
}

/// GSD needs each object's symmetry group, and the certified loss each object's certificate;
/// objects saved without them (older runs, or a run of another loss resumed as certified) are
/// an error: a silent fallback would train another loss than the one asked for.
fn check_loss_inputs(loss: LossKind, objects: &ObjectSet) -> Result<()> {
    let lacking = |missing: &dyn Fn(&super::ObjectModel) -> bool, what: &str| match objects
        .objects
        .iter()
        .find(|o| missing(o))
    {
        Some(o) => Err(Error::Training(format!(
            "loss {}: object {} was stored without its {what}; start a new run",
            loss.name(),
            o.obj_id
        ))),
        None => Ok(()),
    };
    let no_group = |o: &super::ObjectModel| o.group_distance_m.is_none();
    match loss {
        LossKind::Gsd => lacking(&no_group, "symmetry group (a run made before the GSD loss)"),
        LossKind::Certified => {
            lacking(&|o| o.certificate.is_none(), "loss certificate")?;
            lacking(&no_group, "symmetry group")
        }
        _ => Ok(()),
    }
}

/// Loss and mean distance of one batch (mixed objects are split by class).
pub(crate) fn batch_loss(
    net: &XyzNet,
    batch: &Batch,
    targets: &[LossTargets],
    kind: LossKind,
    confidence_weight: f64,
) -> (Tensor<1>, Tensor<1>) {
    let output = net.forward(batch.input.clone());
    let pred = gather_prediction(&output, batch);
    let device = batch.input.device();
    let mut classes: Vec<usize> = batch.class.clone();
    classes.sort_unstable();
    classes.dedup();
    let b = batch.len();
    let mut loss_sum: Option<Tensor<1>> = None;
    let mut dist_sum: Option<Tensor<1>> = None;
    for class in classes {
        let rows: Vec<i64> = (0..b)
            .filter(|&i| batch.class[i] == class)
            .map(|i| i as i64)
            .collect();
        let n = rows.len();
        let idx = Tensor::<1, Int>::from_data(TensorData::new(rows, [n]), &device);
        let sub = super::loss::PosePrediction {
            quaternion: pred.quaternion.clone().select(0, idx.clone()),
            translation: pred.translation.clone().select(0, idx.clone()),
            confidence: pred.confidence.clone().select(0, idx.clone()),
        };
        let weights = batch.weights.clone().select(0, idx.clone());
        let d = pose_distance(
            kind,
            &targets[class],
            &sub,
            batch.r_gt.clone().select(0, idx.clone()),
            batch.t_gt.clone().select(0, idx),
        );
        let count = weights.clone().sum().clamp_min(1.0);
        let mean_d = (d.clone().detach() * weights.clone()).sum() / count;
        let l = confidence_weighted(d, sub.confidence, weights, confidence_weight).sum();
        loss_sum = Some(match loss_sum {
            Some(s) => s + l,
            None => l,
        });
        let nf = n as f64;
        dist_sum = Some(match dist_sum {
            Some(s) => s + mean_d.mul_scalar(nf),
            None => mean_d.mul_scalar(nf),
        });
    }
    let zero = || Tensor::<1>::zeros([1], &device);
    (
        loss_sum.unwrap_or_else(zero).div_scalar(b.max(1) as f64),
        dist_sum.unwrap_or_else(zero).div_scalar(b.max(1) as f64),
    )
}

/// Optional per-step hook (progress bars, viewers).
pub trait TrainObserver {
    /// Called after each step with the step count, the batch loss and the learning rate.
    fn on_step(&mut self, _step: usize, _loss: f64, _lr: f64) {}
    /// Called for every metrics line written.
    fn on_log(&mut self, _line: &MetricsLine) {}
}

/// An observer that does nothing.
pub struct Quiet;
impl TrainObserver for Quiet {}

/// Trains (or, when `run` has a checkpoint and `resume` is set, resumes) on `samples`.
///
/// `device` is a plain device; autodiff is enabled here. Every sample's object must be in
/// `objects`. Fails with [`Error::Training`] on a non-finite loss, naming the step.
pub fn train(
    config: &TrainConfig,
    objects: &ObjectSet,
    samples: &[Sample],
    run: &RunDir,
    resume: bool,
    device: &Device,
    observer: &mut dyn TrainObserver,
) -> Result<TrainSummary> {
    if samples.is_empty() {
        return Err(Error::Training("no training samples".into()));
    }
    if config.resolution == 0 || !config.resolution.is_multiple_of(16) {
        return Err(Error::InvalidOption(format!(
            "resolution {} is not a positive multiple of 16",
            config.resolution
        )));
    }
    let r_n_m = samples[0].r_n_m;
    for s in samples {
        if objects.class_of(s.obj_id).is_none() {
            return Err(Error::Training(format!(
                "sample of object {} but the run's objects are {:?}",
                s.obj_id,
                objects.objects.iter().map(|o| o.obj_id).collect::<Vec<_>>()
            )));
        }
        if s.resolution != config.resolution {
            return Err(Error::Training(format!(
                "sample of resolution {} but the run uses {}",
                s.resolution, config.resolution
            )));
        }
    }
    std::fs::create_dir_all(run.root.join("checkpoint")).map_err(|e| Error::Write {
        path: run.root.clone(),
        message: e.to_string(),
    })?;

    let ad = device.clone().autodiff();
    ad.seed(config.seed);
    let mut net = config.network(objects.num_classes()).init(&ad);
    let mut optim = AdamConfig::new().with_epsilon(1e-8).init();
    let mut start = 0usize;
    if resume && run.state().exists() {
        let state: RunState = crate::util::read_json(&run.state(), "bad checkpoint state")?;
        let path = run.model();
        net = net.try_load_file(&path).map_err(|e| Error::File {
            path: path.clone(),
            message: format!("cannot resume from checkpoint: {e}"),
        })?;
        let path = run.optimizer();
        optim = optim.load(&path).map_err(|e| Error::File {
            path: path.clone(),
            message: format!("cannot resume optimiser state: {e}"),
        })?;
        start = state.step;
    } else {
        crate::util::write_json_atomic(&run.config(), config)?;
        objects.save(&run.objects())?;
        // A fresh run starts a fresh log.
        crate::util::write_atomic(&run.metrics(), b"")?;
    }
    let parameters = super::learnable_parameters(&net);
    // GSD needs each object's symmetry group; objects saved before it existed have none, and a
    // silent fallback to A(M)GPD would train another loss than the one asked for.
    check_loss_inputs(config.loss, objects)?;
    let targets = loss_targets(objects, r_n_m, config.model_points, &ad);
    let class_of = |id: u32| objects.class_of(id).unwrap_or(0);

    // The sample order: a fresh seeded shuffle per epoch, reproducible on resume.
    let order_for_epoch = |epoch: usize| {
        let mut idx: Vec<usize> = (0..samples.len()).collect();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(
            config.seed ^ (epoch as u64).wrapping_mul(0x9e37_79b9),
        );
        idx.shuffle(&mut rng);
        idx
    };
    let per_epoch = samples.len().div_ceil(config.batch_size.max(1)).max(1);
    let mut metrics = std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(run.metrics())
        .map_err(|e| Error::Write {
            path: run.metrics(),
            message: e.to_string(),
        })?;

    let t_call = Instant::now();
    let mut window = (0.0f64, 0.0f64, 0usize, 0usize, Instant::now());
    let (mut first_loss, mut last_loss) = (None, None);
    let mut trained = 0usize;
    let mut order: (usize, Vec<usize>) = (start / per_epoch, order_for_epoch(start / per_epoch));
    for step in start..config.steps {
        let epoch = step / per_epoch;
        if order.0 != epoch {
            order = (epoch, order_for_epoch(epoch));
        }
        let order = &order.1;
        let k = step % per_epoch;
        let chosen: Vec<&Sample> = order
            .iter()
            .skip(k * config.batch_size)
            .take(config.batch_size)
            .map(|&i| &samples[i])
            .collect();
        // Augmentation draws from a generator seeded by (seed, step), so a resumed run sees the
        // same batches as an uninterrupted one.
        let augmented: Vec<Sample> = if config.augment {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(
                config.seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ step as u64,
            );
            chosen
                .iter()
                .map(|s| {
                    let mut c = (*s).clone();
                    augment(&mut c, &mut rng, &AugmentOptions::default());
                    c
                })
                .collect()
        } else {
            Vec::new()
        };
        let chosen: Vec<&Sample> = if config.augment {
            augmented.iter().collect()
        } else {
            chosen
        };
        let batch = Batch::new(&chosen, class_of, config.max_pixels, &ad);
        let (loss, dist) = batch_loss(
            &net,
            &batch,
            &targets,
            config.loss,
            config.confidence_weight,
        );
        let loss_value: f64 = loss.clone().into_scalar::<f32>() as f64;
        if !loss_value.is_finite() {
            return Err(Error::Training(format!(
                "the loss is {loss_value} at step {step}; stopped instead of training on garbage \
                 (last checkpoint: {})",
                run.model().display()
            )));
        }
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        let lr = config.learning_rate_at(step);
        net = optim.step(lr, net, grads);
        trained += chosen.len();
        observer.on_step(step + 1, loss_value, lr);

        window.0 += loss_value;
        window.1 += dist.into_scalar::<f32>() as f64 * r_n_m;
        window.2 += 1;
        window.3 += chosen.len();
        let done = step + 1;
        if done % config.log_every.max(1) == 0 || done == config.steps {
            let secs = window.4.elapsed().as_secs_f64().max(1e-9);
            let line = MetricsLine {
                step: done,
                loss: window.0 / window.2 as f64,
                distance_m: window.1 / window.2 as f64,
                lr,
                samples_per_s: window.3 as f64 / secs,
            };
            first_loss.get_or_insert(line.loss);
            last_loss = Some(line.loss);
            let text = serde_json::to_string(&line).unwrap_or_default();
            writeln!(metrics, "{text}").map_err(|e| Error::Write {
                path: run.metrics(),
                message: e.to_string(),
            })?;
            observer.on_log(&line);
            window = (0.0, 0.0, 0, 0, Instant::now());
        }
        if done % config.checkpoint_every.max(1) == 0 || done == config.steps {
            save_checkpoint(run, &net, &optim, done)?;
        }
    }
    Ok(TrainSummary {
        steps: config.steps,
        first_loss,
        last_loss,
        parameters,
        samples_per_s: trained as f64 / t_call.elapsed().as_secs_f64().max(1e-9),
    })
}

fn save_checkpoint(
    run: &RunDir,
    net: &XyzNet,
    optim: &burn::optim::ModuleOptimizer,
    step: usize,
) -> Result<()> {
    let model = run.model();
    let tmp = model.with_extension("bpk.tmp");
    net.clone().save_file(&tmp).map_err(|e| Error::Write {
        path: model.clone(),
        message: e.to_string(),
    })?;
    rename(&tmp, &model)?;
    let opt = run.optimizer();
    let tmp = opt.with_extension("bpk.tmp");
    optim.save(&tmp).map_err(|e| Error::Write {
        path: opt.clone(),
        message: e.to_string(),
    })?;
    rename(&tmp, &opt)?;
    crate::util::write_json_atomic(&run.state(), &RunState { step })
}

fn rename(from: &Path, to: &Path) -> Result<()> {
    std::fs::rename(from, to).map_err(|e| Error::Write {
        path: to.to_path_buf(),
        message: e.to_string(),
    })
}
