//! The trainer's subcommands: `model-info`, `train`, `eval`, `predict` (feature `train`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

/// `gpsym model-info`.
#[derive(Args)]
pub struct ModelInfoArgs {
    /// Number of object classes (30 = T-LESS, 21 = YCB-V).
    #[arg(long, default_value_t = 30)]
    pub classes: usize,
    /// Channel-width multiplier (1 = the paper's network).
    #[arg(long, default_value_t = 1.0)]
    pub width_mult: f64,
    /// Write the JSON report here (`-` = stdout).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `gpsym train`.
#[derive(Args)]
pub struct TrainArgs {
    /// A BOP split directory (scene folders), e.g. written by `gpsym synth`.
    #[arg(long)]
    pub data: PathBuf,
    /// The object models (BOP `models/` with obj_XXXXXX.ply, or a YCB-style tree).
    #[arg(long)]
    pub models: PathBuf,
    /// Object ids to train on, comma-separated (default: every object in the data).
    #[arg(long, value_delimiter = ',')]
    pub objects: Vec<u32>,
    /// Loss: amgpd (each object's AGPD or MGPD), gsd (the group symmetric distance, only correct
    /// minima for every symmetry group), certified (per object, its A(M)GPD where the landscape
    /// certificate holds, else GSD), adds or add.
    #[arg(long, default_value = "amgpd")]
    pub loss: String,
    /// SO(3) samples of each object's certificate (`--loss certified`).
    #[arg(long, default_value_t = 100_000)]
    pub certify_samples: usize,
    /// Optimiser steps.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Samples per step.
    #[arg(long, default_value_t = 16)]
    pub batch_size: usize,
    /// Adam learning rate (the reference's 0.002 per GPU).
    #[arg(long, default_value_t = 0.002)]
    pub lr: f64,
    /// Channel-width multiplier of the network (e.g. 0.25 for CPU-sized runs).
    #[arg(long, default_value_t = 1.0)]
    pub width_mult: f64,
    /// Crop side in pixels (a multiple of 16; the paper uses 128).
    #[arg(long, default_value_t = 128)]
    pub resolution: usize,
    /// Normalisation radius r_n in metres (0.10 for T-LESS, 0.15 for YCB-V; default: 0.10 when
    /// every object's diameter is under 0.2 m, else 0.15).
    #[arg(long)]
    pub r_n: Option<f64>,
    /// Seed of initialisation and sample order.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Run directory (metrics.jsonl, checkpoint/).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from the run directory's last checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// Backend: cpu (burn-flex) or wgpu.
    #[arg(long, default_value = "cpu")]
    pub backend: String,
    /// Metrics line every N steps.
    #[arg(long, default_value_t = 10)]
    pub log_every: usize,
    /// Checkpoint every N steps.
    #[arg(long, default_value_t = 100)]
    pub checkpoint_every: usize,
    /// At most this many valid pixels per crop enter the loss.
    #[arg(long, default_value_t = 64)]
    pub max_pixels: usize,
    /// Model points for the ADD / ADD-S losses.
    #[arg(long, default_value_t = 256)]
    pub model_points: usize,
    /// No data augmentation (xyz noise, translation shift, colour jitter).
    #[arg(long)]
    pub no_augment: bool,
    /// Print the summary as JSON here (`-` = stdout).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `gpsym eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// A run directory written by `gpsym train`.
    #[arg(long)]
    pub run: PathBuf,
    /// A BOP split directory to evaluate on.
    #[arg(long)]
    pub data: PathBuf,
    /// Backend: cpu or wgpu.
    #[arg(long, default_value = "cpu")]
    pub backend: String,
    /// Inference batch size.
    #[arg(long, default_value_t = 16)]
    pub batch_size: usize,
    /// Write the JSON report here (`-` = stdout).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `gpsym predict`.
#[derive(Args)]
pub struct PredictArgs {
    /// A run directory written by `gpsym train`.
    #[arg(long)]
    pub run: PathBuf,
    /// A BOP split directory.
    #[arg(long)]
    pub data: PathBuf,
    /// Scene id.
    #[arg(long, default_value_t = 0)]
    pub scene: u32,
    /// Image id.
    #[arg(long)]
    pub image: u32,
    /// Index of the object in the image's scene_gt list.
    #[arg(long, default_value_t = 0)]
    pub gt: u32,
    /// Backend: cpu or wgpu.
    #[arg(long, default_value = "cpu")]
    pub backend: String,
    /// Write the JSON here (`-` = stdout, the default).
    #[arg(long, default_value = "-")]
    pub json: PathBuf,
}

#[cfg(not(feature = "train"))]
mod imp {
    use super::*;
    const MSG: &str = "this gpsym was built without the `train` feature; rebuild with \
                       `cargo build --release --features train` (or `--features wgpu`)";
    pub fn model_info(_: ModelInfoArgs) -> Result<std::process::ExitCode> {
        anyhow::bail!(MSG)
    }
    pub fn train(_: TrainArgs) -> Result<std::process::ExitCode> {
        anyhow::bail!(MSG)
    }
    pub fn eval(_: EvalArgs) -> Result<std::process::ExitCode> {
        anyhow::bail!(MSG)
    }
    pub fn predict(_: PredictArgs) -> Result<std::process::ExitCode> {
        anyhow::bail!(MSG)
    }
}

#[cfg(feature = "train")]
mod imp {
    use super::*;
    use anyhow::{Context, anyhow, bail};
    use gpsym::train::{
        BackendKind, LossKind, MetricsLine, ObjectSet, RunDir, TrainConfig, TrainObserver,
        evaluate, predict as run_predict, train as run_train,
    };
    use indicatif::{ProgressBar, ProgressStyle};
    use std::io::IsTerminal;
    use std::process::ExitCode;

    fn backend(name: &str) -> Result<gpsym::train::Device> {
        let kind: BackendKind = name.parse().map_err(|e: String| anyhow!(e))?;
        Ok(kind.device()?)
    }

    pub fn model_info(a: ModelInfoArgs) -> Result<ExitCode> {
        let parameters = gpsym::train::parameter_count(a.classes, a.width_mult);
        let report = serde_json::json!({
            "network": "XYZNet + ES6D heads",
            "classes": a.classes,
            "width_mult": a.width_mult,
            "input": [6, 128, 128],
            "parameters": parameters,
        });
        match &a.json {
            Some(p) => crate::write_json(p, &report)?,
            None => println!(
                "XYZNet + ES6D heads, {} classes, width ×{}: {} learnable parameters ({:.2} M)",
                a.classes,
                a.width_mult,
                parameters,
                parameters as f64 / 1e6
            ),
        }
        Ok(ExitCode::SUCCESS)
    }

    struct Bar(ProgressBar);
    impl TrainObserver for Bar {
        fn on_step(&mut self, step: usize, loss: f64, lr: f64) {
            self.0.set_position(step as u64);
            self.0.set_message(format!("loss {loss:.4} lr {lr:.1e}"));
        }
        fn on_log(&mut self, line: &MetricsLine) {
            self.0.set_message(format!(
                "loss {:.4} dist {:.1} mm {:.1} samples/s",
                line.loss,
                line.distance_m * 1e3,
                line.samples_per_s
            ));
        }
    }

    /// "MGPD (paper_gp)" or "GSD (group_distance; paper_gp rejected: 3 incorrect minima)"; an
    /// object without a certificate trains with GSD (`LossKind::for_targets`).
    fn certified_name(o: &gpsym::train::ObjectModel) -> String {
        let Some(c) = &o.certificate else {
            return "GSD (no certificate)".to_string();
        };
        let rejected: Vec<String> = c
            .rejected
            .iter()
            .map(|r| {
                format!(
                    "{} rejected: {} incorrect minima",
                    r.construction, r.incorrect_minima
                )
            })
            .collect();
        let why = if rejected.is_empty() {
            String::new()
        } else {
            format!("; {}", rejected.join(", "))
        };
        format!("{} ({}{why})", c.metric, c.construction)
    }

    pub fn train(a: TrainArgs) -> Result<ExitCode> {
        let loss: LossKind = a.loss.parse().map_err(|e: String| anyhow!(e))?;
        let device = backend(&a.backend)?;
        let dataset = gpsym::bop::BopDataset::open(&a.data)?;
        let ids = if a.objects.is_empty() {
            gpsym::train::object_ids(&dataset)
        } else {
            let mut ids = a.objects.clone();
            ids.sort_unstable();
            ids.dedup();
            ids
        };
        if ids.is_empty() {
            bail!("{}: the dataset annotates no objects", a.data.display());
        }
        let run = RunDir::new(&a.out);
        let objects = if a.resume && run.objects().exists() {
            ObjectSet::load(&run.objects())?
        } else {
            let meshes = gpsym::bop::model_paths(&a.models)?;
            let mut wanted = std::collections::BTreeMap::new();
            for id in &ids {
                let mesh = meshes
                    .get(id)
                    .with_context(|| format!("{}: no model for object {id}", a.models.display()))?;
                wanted.insert(*id, mesh.clone());
            }
            let certify = (loss == LossKind::Certified).then_some(a.certify_samples);
            eprintln!(
                "analysing {} object model(s) for their grouped primitives{}",
                wanted.len(),
                if certify.is_some() {
                    " and certifying their losses"
                } else {
                    ""
                }
            );
            let objects = ObjectSet::analyze(&wanted, 1000, certify)?;
            if certify.is_some() {
                for o in &objects.objects {
                    eprintln!("object {}: certified loss {}", o.obj_id, certified_name(o));
                }
            }
            objects
        };
        let r_n_m = match (a.resume, a.r_n) {
            (true, _) if run.config().exists() => run.load_config()?.r_n_m,
            (_, Some(r)) => r,
            _ => gpsym::train::default_r_n_m(&objects),
        };
        let opts = gpsym::train::crop_options(a.resolution, r_n_m);
        let data = gpsym::train::load_samples(&a.data, &ids, &opts)?;
        let config = TrainConfig::new(loss)
            .with_steps(a.steps)
            .with_batch_size(a.batch_size)
            .with_learning_rate(a.lr)
            .with_width_mult(a.width_mult)
            .with_resolution(a.resolution)
            .with_r_n_m(r_n_m)
            .with_seed(a.seed)
            .with_log_every(a.log_every)
            .with_checkpoint_every(a.checkpoint_every)
            .with_max_pixels(a.max_pixels)
            .with_model_points(a.model_points)
            .with_augment(!a.no_augment);
        let quiet = a.json.as_deref() == Some(std::path::Path::new("-"));
        let pb = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            let pb = ProgressBar::new(a.steps as u64);
            pb.set_style(
                ProgressStyle::with_template(
                    "train [{bar:30}] {pos}/{len} {per_sec} eta {eta} {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            pb
        };
        if !quiet {
            eprintln!(
                "training on {} crops of object(s) {:?} (skipped: {:?}), loss {:?}, r_n {} m",
                data.samples.len(),
                ids,
                data.skipped,
                loss,
                r_n_m
            );
        }
        let mut bar = Bar(pb);
        let summary = run_train(
            &config,
            &objects,
            &data.samples,
            &run,
            a.resume,
            &device,
            &mut bar,
        )
        .with_context(|| format!("training run {}", a.out.display()))?;
        bar.0.finish_and_clear();
        match &a.json {
            Some(p) => crate::write_json(p, &summary)?,
            None => eprintln!(
                "done: {} steps, loss {:.4} → {:.4}, {:.1} samples/s, {} parameters; run in {}",
                summary.steps,
                summary.first_loss.unwrap_or(f64::NAN),
                summary.last_loss.unwrap_or(f64::NAN),
                summary.samples_per_s,
                summary.parameters,
                a.out.display()
            ),
        }
        Ok(ExitCode::SUCCESS)
    }

    pub fn eval(a: EvalArgs) -> Result<ExitCode> {
        let device = backend(&a.backend)?;
        let run = RunDir::new(&a.run);
        let (net, config, objects) = run.load_network(&device)?;
        let ids: Vec<u32> = objects.objects.iter().map(|o| o.obj_id).collect();
        let opts = gpsym::train::crop_options(config.resolution, config.r_n_m);
        let data = gpsym::train::load_samples(&a.data, &ids, &opts)?;
        if data.samples.is_empty() {
            bail!("{}: no usable crops of objects {:?}", a.data.display(), ids);
        }
        let (preds, ms) = run_predict(&net, &objects, &data.samples, a.batch_size, &device);
        let report = evaluate(&objects, &data.samples, &preds, ms, data.skipped);
        match &a.json {
            Some(p) => crate::write_json(p, &report)?,
            None => {
                let gsd = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"));
                println!(
                    "{:>8} {:>7} {:>9} {:>9} {:>9} {:>9}",
                    "object", "crops", "ADD-S", "ADD(S)", "A(M)GPD", "GSD"
                );
                for r in &report.per_object {
                    println!(
                        "{:>8} {:>7} {:>9.2} {:>9.2} {:>9.2} {:>9}",
                        r.obj_id.unwrap_or(0),
                        r.samples,
                        r.adds_auc,
                        r.add_or_adds_auc,
                        r.amgpd_auc,
                        gsd(r.gsd_auc)
                    );
                }
                println!(
                    "{:>8} {:>7} {:>9.2} {:>9.2} {:>9.2} {:>9}   (AUC up to 10 cm; {:.1} ms per crop)",
                    "all",
                    report.samples,
                    report.adds_auc,
                    report.add_or_adds_auc,
                    report.amgpd_auc,
                    gsd(report.gsd_auc),
                    report.inference_ms_per_sample
                );
            }
        }
        Ok(ExitCode::SUCCESS)
    }

    pub fn predict(a: PredictArgs) -> Result<ExitCode> {
        let device = backend(&a.backend)?;
        let run = RunDir::new(&a.run);
        let (net, config, objects) = run.load_network(&device)?;
        let opts = gpsym::train::crop_options(config.resolution, config.r_n_m);
        let sample = gpsym::train::load_one_sample(&a.data, a.scene, a.image, a.gt, &opts)?;
        let (preds, ms) = run_predict(&net, &objects, std::slice::from_ref(&sample), 1, &device);
        let pred = preds.into_iter().next().context("no prediction")?;
        let errors =
            gpsym::train::distances(&objects, &sample, &pred).context("object not in the run")?;
        let report = serde_json::json!({
            "scene_id": a.scene, "im_id": a.image, "gt_index": a.gt,
            "prediction": pred,
            "inference_ms": ms,
            "errors_vs_ground_truth_mm": {
                "add": errors.add_m * 1e3,
                "adds": errors.adds_m * 1e3,
                "amgpd": errors.amgpd_m * 1e3,
                "gsd": errors.gsd_m.map(|d| d * 1e3),
            },
        });
        crate::write_json(&a.json, &report)?;
        Ok(ExitCode::SUCCESS)
    }
}

pub use imp::{eval, model_info, predict, train};
