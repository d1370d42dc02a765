//! `gpsym`: the command-line interface (a thin layer over the library).

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use gpsym::batch::{Entry, ErrorEntry, Outcome};
use gpsym::bop::{ModelsInfo, compare};
use gpsym::gp::{GpOptions, GpStyle};
use gpsym::mesh::{Mesh, scan_meshes};
use gpsym::report::{Analysed, ReportOptions, Unit};
use gpsym::stream::{JsonlSink, Shard, StreamSummary, stream_jsonl};
use gpsym::symmetry::{AnalysisOptions, MAX_ORDER_LIMIT};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

mod train_cli;

#[derive(Parser)]
#[command(
    name = "gpsym",
    version,
    about = "Rotational symmetry, grouped primitives and symmetry-aware pose distances for 6D pose estimation (ES6D)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default or 0: all cores; at most 256).
    #[arg(long, global = true, value_parser = threads_arg)]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Find every rotational symmetry, the ES6D category and the grouped primitives.
    Analyze(AnalyzeArgs),
    /// Validate a loss: every minimum of its SO(3) landscape must be a correct pose (exit 1 if not).
    Validate(ValidateArgs),
    /// Time the analysis: median load + analysis time per object (one thread per object), and
    /// the wall time of a whole-directory run on all cores.
    Bench {
        /// Mesh files or directories.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Repetitions per object (1…1000).
        #[arg(long, default_value_t = 3, value_parser = repeat_arg)]
        repeat: usize,
    },
    /// Print the XYZNet parameter count (feature `train`).
    ModelInfo(train_cli::ModelInfoArgs),
    /// Train XYZNet with the A(M)GPD, ADD-S or ADD loss on a BOP-format dataset (feature `train`).
    Train(train_cli::TrainArgs),
    /// Evaluate a trained run: ADD-S, ADD(S) and A(M)GPD AUC per object and overall.
    Eval(train_cli::EvalArgs),
    /// Predict the pose of one object instance of one image with a trained run.
    Predict(train_cli::PredictArgs),
    /// Write a synthetic BOP-format training dataset (rendered RGB-D, masks, GT poses).
    Synth(SynthArgs),
    /// Write the bundled toy models (one per category plus an asymmetric one) as PLY files.
    Assets {
        /// Output directory.
        #[arg(long, default_value = "assets")]
        out: PathBuf,
    },
}

#[derive(Args)]
struct SynthArgs {
    /// Models folder (BOP `obj_XXXXXX.ply`, or a tree of meshes numbered 1.. in sorted order).
    #[arg(long)]
    models: PathBuf,
    /// Object ids to render, comma-separated (e.g. `27,5`).
    #[arg(long, value_delimiter = ',', required = true)]
    objects: Vec<u32>,
    /// Number of images.
    #[arg(long, default_value_t = 100)]
    images: usize,
    /// Random seed (same seed, same files).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder (new or empty).
    #[arg(long)]
    out: PathBuf,
    /// Image width (pixels).
    #[arg(long, default_value_t = 640)]
    width: usize,
    /// Image height (pixels).
    #[arg(long, default_value_t = 480)]
    height: usize,
    /// Focal length u (pixels; T-LESS Primesense).
    #[arg(long, default_value_t = 1075.65)]
    fx: f64,
    /// Focal length v (pixels).
    #[arg(long, default_value_t = 1073.90)]
    fy: f64,
    /// Principal point u (default: image centre).
    #[arg(long)]
    cx: Option<f64>,
    /// Principal point v (default: image centre).
    #[arg(long)]
    cy: Option<f64>,
    /// Nearest object distance (mm; raised per object so its crop fits).
    #[arg(long, default_value_t = 600.0)]
    min_distance: f64,
    /// Farthest object distance (mm).
    #[arg(long, default_value_t = 1100.0)]
    max_distance: f64,
    /// At most this many objects per image.
    #[arg(long, default_value_t = 3)]
    max_objects: usize,
    /// At most this many occluding boxes per image.
    #[arg(long, default_value_t = 2)]
    max_occluders: usize,
    /// Depth noise standard deviation (mm).
    #[arg(long, default_value_t = 1.0)]
    depth_noise: f64,
    /// Images per scene folder.
    #[arg(long, default_value_t = 1000)]
    images_per_scene: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum LossArg {
    /// Each object's own A(M)GPD: MGPD for category 2, AGPD otherwise.
    Amgpd,
    /// AGPD for every object.
    Agpd,
    /// ADD-S (BOP adi) over surface samples.
    Adds,
    /// ADD over surface samples.
    Add,
    /// The group symmetric distance GSD (RMS displacement of the bounding sphere, minimised
    /// over the symmetry group; only correct minima by construction).
    Gsd,
    /// The loss the certificate certifies (as `analyze` does): the object's A(M)GPD when it
    /// has only correct minima, else GSD. The report names the construction and the rejected
    /// ones.
    Certified,
}

/// What `gpsym validate` validates per object: one distance, or the certified loss.
#[derive(Clone, Copy)]
enum Chosen {
    Loss(gpsym::validate::LossKind),
    Certified(GpStyle),
}

#[derive(Args)]
struct ValidateArgs {
    /// Mesh files or directories (searched recursively).
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// The distance to validate.
    #[arg(long, value_enum, default_value_t = LossArg::Amgpd)]
    metric: LossArg,
    /// Super-Fibonacci SO(3) samples (100…5·10⁷, and what memory allows). A count too coarse
    /// for the object's symmetries is an error (see --allow-coarse).
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// Neighbours per sample in the descent graph (1…64).
    #[arg(long, default_value_t = 12)]
    neighbours: usize,
    /// Run even when the sample set is too coarse to tell the object's symmetries apart (its
    /// correctness tolerance above a quarter of their separation): such a pass proves little.
    #[arg(long)]
    allow_coarse: bool,
    /// Stop at the first input that fails (default: report it, go on, exit 2 at the end).
    #[arg(long)]
    fail_fast: bool,
    /// Write the JSON reports ('-' = stdout): an array, one report per object.
    #[arg(long, conflicts_with = "jsonl")]
    json: Option<PathBuf>,
    /// Write PNG figures: the three panels and the Fig. 1 sweep (for several objects, a directory).
    #[arg(long, conflicts_with = "jsonl")]
    png: Option<PathBuf>,
    /// With --metric certified: also show each construction the certificate rejected, beside
    /// the certified one (`<name>_rejected_<metric>.png` with --png, `rejected/<metric>` in the
    /// rerun recording, a line in the output).
    #[arg(long)]
    show_rejected: bool,
    /// An object known to have incorrect minima (a path suffix such as `obj_000027.ply`;
    /// repeatable): it does not fail the run, but it does when it no longer has any (stale).
    #[arg(long = "known-incorrect")]
    known_incorrect: Vec<String>,
    #[command(flatten)]
    viz: VizArgs,
    #[command(flatten)]
    batch: BatchArgs,
    #[command(flatten)]
    analysis: AnalysisArgs,
}

#[derive(Args)]
struct BatchArgs {
    /// Stream the reports as JSON Lines to FILE: one line per mesh, appended and flushed as each
    /// mesh finishes (in completion order); a mesh that fails is an error line
    /// `{"source": …, "error": …}` and the run goes on (exit 1 at the end).
    #[arg(long, value_name = "FILE")]
    jsonl: Option<PathBuf>,
    /// With --jsonl: keep FILE's lines and skip the meshes that have one (continue a killed run;
    /// a torn last line is cut off).
    #[arg(long, requires = "jsonl")]
    resume: bool,
    /// Only shard i of n (0-based) of the sorted inputs: the files at positions i, i+n, i+2n, …
    #[arg(long, value_name = "i/n", value_parser = parse_shard)]
    shard: Option<Shard>,
}

fn parse_shard(s: &str) -> std::result::Result<Shard, String> {
    s.parse().map_err(|e: gpsym::Error| e.to_string())
}

#[derive(Args)]
struct VizArgs {
    /// Write a rerun recording of every object to this .rrd file (open it with `rerun FILE`,
    /// rerun-sdk 0.36.3). Needs a build with `--features rerun`.
    #[arg(long, value_name = "FILE", conflicts_with = "jsonl")]
    rrd: Option<PathBuf>,
    /// Stream the recording to a running rerun viewer (host:port or a rerun+http:// URL; default
    /// rerun+http://127.0.0.1:9876/proxy). Needs a build with `--features rerun`.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "", conflicts_with = "jsonl")]
    connect: Option<String>,
}

#[derive(Clone, Copy, ValueEnum)]
enum StyleArg {
    /// The paper's construction (default).
    Paper,
    /// The ES6D reference code's conventions (regenerates tless_gp.json).
    Es6d,
}

#[derive(Args)]
struct AnalysisArgs {
    /// Orders above this count as continuous (the paper's ρ; 1…120).
    #[arg(long, default_value_t = 6, value_parser = rho_arg)]
    rho: u32,
    /// Largest finite order searched (2…120). An object whose verified symmetries close into a
    /// higher order is refused (raise the limit) rather than reported with a cut group.
    #[arg(long, default_value_t = 24, value_parser = max_order_arg)]
    max_order: u32,
    /// Sampling seed (results are deterministic for a seed).
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Length unit of the inputs: mm, cm, m, in, or a number (millimetres per mesh unit).
    /// It sets the unit of the BOP output (models_info.json is in mm) and of `--abs-tolerance-mm`;
    /// the symmetries found do not depend on it. Default: guessed from the size, and said so.
    #[arg(long, value_parser = parse_unit)]
    unit: Option<Unit>,
    /// An absolute tolerance floor in mm for the symmetry test (needs --unit): scanned meshes
    /// whose deviations are known in mm (YCB-V: 1.5). Default: none, every tolerance is
    /// relative to the object or estimated from its surface.
    #[arg(long, value_parser = non_negative_f64)]
    abs_tolerance_mm: Option<f64>,
    /// Loosen (> 1) or tighten (< 1) every criterion of the symmetry test together: each bound
    /// on a distance or a share of the surface is multiplied by this (docs/symmetry-test.md).
    #[arg(long, default_value_t = 1.0, value_parser = tolerance_arg)]
    tolerance: f64,
    /// Explain each decision: print (and put in the JSON as `symmetry_evidence` and
    /// `near_symmetries`) the checks of every accepted axis and of the rejected candidates
    /// closest to passing, with each criterion's value, bound and margin.
    #[arg(long)]
    explain: bool,
    /// The tolerance floor of a mesh is at least this × the surface noise estimated from it
    /// (a point cloud's noise is already in the spacing of its samples, which sets its floor).
    #[arg(long, default_value_t = 4.0, value_parser = non_negative_f64)]
    noise_factor: f64,
    /// A relative tolerance floor, as a fraction of the diameter.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative_f64)]
    rel_floor: f64,
    /// Grouped-primitive style.
    #[arg(long, value_enum, default_value_t = StyleArg::Paper)]
    gp_style: StyleArg,
    /// ES6D style: the dataset-wide GP radius in the mesh unit (default: the mean bounding-box
    /// half-diagonal over all inputs, as the reference computes R_avg).
    #[arg(long)]
    gp_radius: Option<f64>,
    /// Paper style: drop the shortest principal axis of asymmetric objects.
    #[arg(long)]
    trim_asymmetric: bool,
    /// Paper style, category 2: the axis tip lies at least this × the auxiliary ring radius from
    /// the centroid (shorter tips give MGPD wrong minima; 0 = the pure extents).
    #[arg(long, default_value_t = 1.0, value_parser = non_negative_f64)]
    tip_min_ratio: f64,
}

#[derive(Args)]
struct AnalyzeArgs {
    /// Mesh files (.ply, .obj, .pcd) or directories (searched recursively).
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Write the JSON report ('-' = stdout): one object for one mesh, an array for several.
    #[arg(long, conflicts_with = "jsonl")]
    json: Option<PathBuf>,
    /// Write a BOP models_info.json with the symmetries found.
    #[arg(long, conflicts_with = "jsonl")]
    models_info: Option<PathBuf>,
    /// Compare with an existing models_info.json and print the agreement table (exit 1 on any disagreement).
    #[arg(long, conflicts_with = "jsonl")]
    compare: Option<PathBuf>,
    /// Stop at the first input that fails (default: report it, go on, exit 2 at the end).
    #[arg(long)]
    fail_fast: bool,
    /// Certify the emitted loss: validate its landscape over SO(3), fall back to the group
    /// distance GSD when it fails, and put the certificate in the report. Default: on with
    /// `--gp-style paper`, off with `es6d` (whose output stays the reference's, byte for byte).
    #[arg(long, conflicts_with = "no_certify")]
    certify: bool,
    /// No certificate (see --certify).
    #[arg(long)]
    no_certify: bool,
    /// SO(3) samples of the certificate's validation.
    #[arg(long, default_value_t = 100_000)]
    certify_samples: usize,
    #[command(flatten)]
    viz: VizArgs,
    #[command(flatten)]
    batch: BatchArgs,
    #[command(flatten)]
    analysis: AnalysisArgs,
}

/// The most worker threads: rayon starts them all up front, each with its own stack, and
/// gpsym's parallelism (objects, orders, samples) gains nothing from more threads than cores.
const MAX_THREADS: usize = 256;

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads
        && let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
    {
        note(&format!("error: --threads {n}: {e}"));
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Analyze(a) => run_analyze(a),
        Command::Assets { out } => run_assets(&out),
        Command::Synth(a) => run_synth(a),
        Command::Validate(v) => run_validate(v),
        Command::Bench { paths, repeat } => run_bench(&paths, repeat),
        Command::ModelInfo(a) => train_cli::model_info(a),
        Command::Train(a) => train_cli::train(a),
        Command::Eval(a) => train_cli::eval(a),
        Command::Predict(a) => train_cli::predict(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            note(&format!("error: {e:#}"));
            ExitCode::from(2)
        }
    }
}

/// Set once standard output's reader has gone (`gpsym analyze DIR | head -1`).
static STDOUT_GONE: AtomicBool = AtomicBool::new(false);

/// Writes to standard output. A broken pipe ends the output quietly, as Unix tools do (the
/// exit code still reports the run); any other failure (a full disk) is an error.
fn emit(args: std::fmt::Arguments) -> Result<()> {
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_fmt(args).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            STDOUT_GONE.store(true, Ordering::Relaxed);
            Ok(())
        }
        r => r.context("writing to standard output"),
    }
}

/// `println!` through [`emit`]: `?`-propagates a failed write instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        emit(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// A line on standard error that never panics: when stderr itself is gone there is nowhere
/// left to report to.
fn note(line: &str) {
    let mut err = std::io::stderr().lock();
    if writeln!(err, "{line}").is_err() {
        // Nothing to do: the message has no channel left.
    }
}

/// An integer argument within `lo..=hi`, the error giving the limit and `why`.
fn bounded(s: &str, lo: u64, hi: u64, why: &str) -> std::result::Result<u64, String> {
    let v: u64 = s.parse().map_err(|e| format!("{s}: {e}"))?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside {lo}..={hi}: {why}"))
    }
}

fn threads_arg(s: &str) -> std::result::Result<usize, String> {
    bounded(
        s,
        0,
        MAX_THREADS as u64,
        "rayon starts every thread up front, and more threads than cores only add contention",
    )
    .map(|v| v as usize)
}

fn max_order_arg(s: &str) -> std::result::Result<u32, String> {
    bounded(
        s,
        2,
        u64::from(MAX_ORDER_LIMIT),
        "the group closure holds at most 240 rotations (the dihedral group D120), and every order is a separate test",
    )
    .map(|v| v as u32)
}

fn rho_arg(s: &str) -> std::result::Result<u32, String> {
    bounded(
        s,
        1,
        u64::from(MAX_ORDER_LIMIT),
        "orders above --max-order (at most 120) are never measured",
    )
    .map(|v| v as u32)
}

fn repeat_arg(s: &str) -> std::result::Result<usize, String> {
    bounded(
        s,
        1,
        1000,
        "a median needs one repetition, and a thousand already make it exact to the timer's noise",
    )
    .map(|v| v as usize)
}

fn run_synth(a: SynthArgs) -> Result<ExitCode> {
    use gpsym::synth::{SynthOptions, synthesize};
    let opts = SynthOptions {
        models_dir: a.models,
        obj_ids: a.objects,
        n_images: a.images,
        seed: a.seed,
        fx: a.fx,
        fy: a.fy,
        cx: a.cx,
        cy: a.cy,
        width: a.width,
        height: a.height,
        distance_mm: [a.min_distance, a.max_distance],
        max_objects: a.max_objects,
        max_occluders: a.max_occluders,
        depth_noise_sigma_mm: a.depth_noise,
        images_per_scene: a.images_per_scene,
        ..Default::default()
    };
    let pb = progress(opts.n_images, a.quiet, "rendering");
    let summary = synthesize(&opts, &a.out, &|| pb.inc(1))?;
    pb.finish_and_clear();
    outln!(
        "wrote {} images ({} object instances) in {} scene(s) to {}",
        summary.images,
        summary.instances,
        summary.scenes,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Where `--png` puts each object's two figures.
enum PngPlan {
    /// One object: the figure at the path, its sweep next to it.
    One(PathBuf),
    /// Several objects: a directory with `<name>_validation.png` and `<name>_sweep.png`.
    Dir(PathBuf),
}

/// A file name without its extension ("" for none).
fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

impl PngPlan {
    /// The plan for `png` and `n` objects; an existing file cannot hold several objects.
    fn new(png: &Path, n: usize) -> std::result::Result<PngPlan, String> {
        // A directory means a directory, for one object too (`--png out/`).
        let names_a_dir = png.is_dir() || png.as_os_str().to_string_lossy().ends_with('/');
        if n <= 1 && !names_a_dir {
            return Ok(PngPlan::One(png.to_path_buf()));
        }
        match std::fs::metadata(png) {
            Ok(m) if !m.is_dir() => Err(format!(
                "--png {}: {n} objects write two figures each into a directory, but this is an existing file (give a directory, or one object)",
                png.display()
            )),
            _ => Ok(PngPlan::Dir(png.to_path_buf())),
        }
    }

    /// The figure of the construction `metric` that the certificate rejected for `name`:
    /// `<stem>_rejected_<metric>.png` next to the one figure, or `<name>_rejected_<metric>.png`
    /// in the directory (`icosahedron_rejected_agpd.png`).
    fn rejected_path(&self, name: &str, metric: &str) -> PathBuf {
        let metric = metric
            .to_lowercase()
            .replace(|c: char| !c.is_ascii_alphanumeric(), "");
        match self {
            PngPlan::One(png) => png.with_file_name(format!("{}_rejected_{metric}.png", stem(png))),
            PngPlan::Dir(dir) => dir.join(format!("{name}_rejected_{metric}.png")),
        }
    }

    /// The figure and sweep paths of the object `name`.
    fn paths(&self, name: &str) -> (PathBuf, PathBuf) {
        match self {
            PngPlan::One(png) => (
                png.clone(),
                png.with_file_name(format!("{}_sweep.png", stem(png))),
            ),
            PngPlan::Dir(dir) => (
                dir.join(format!("{name}_validation.png")),
                dir.join(format!("{name}_sweep.png")),
            ),
        }
    }
}

fn run_validate(a: ValidateArgs) -> Result<ExitCode> {
    use gpsym::validate::ValidationOptions;
    use gpsym::validate::{LossKind, SampleSet, check_sample_budget, check_sampling};
    check_sample_budget(a.samples, a.neighbours)?;
    if a.show_rejected && !matches!(a.metric, LossArg::Certified) {
        bail!(
            "--show-rejected needs --metric certified (only the certificate rejects constructions)"
        );
    }
    #[allow(unused_mut, clippy::let_unit_value)]
    let mut viz = open_viz(&a.viz)?;
    let files = a.batch.select(collect_inputs(&a.paths)?);
    let json_stdout = a.json.as_deref() == Some(Path::new("-"));
    let loss = match a.metric {
        LossArg::Amgpd | LossArg::Certified => LossKind::Amgpd,
        LossArg::Agpd => LossKind::Agpd,
        LossArg::Adds => LossKind::Adds,
        LossArg::Add => LossKind::Add,
        LossArg::Gsd => LossKind::Gsd,
    };
    let chosen = match a.metric {
        LossArg::Certified => Chosen::Certified(gp_style(a.analysis.gp_style)),
        _ => Chosen::Loss(loss),
    };
    // The certificate validates A(M)GPD, then GSD: both with A(M)GPD's options.
    let opts = ValidationOptions {
        samples: a.samples,
        neighbours: a.neighbours,
        ..ValidationOptions::for_loss(loss)
    };
    if let Some(jsonl) = &a.batch.jsonl {
        return validate_jsonl(&a, jsonl, &files, chosen, &opts);
    }
    let mut analysed = analyze_all(&files, &a.analysis, a.json.is_some(), a.fail_fast)?;
    if files.len() == 1
        && let Some(e) = gpsym::batch::first_error(&mut analysed)
    {
        return Err(e.into());
    }
    // One sample set and descent graph for every object; no progress bar in --json mode.
    let set = SampleSet::new(opts.samples, opts.neighbours);
    if !a.allow_coarse {
        // A coarse set passes vacuously: refuse before any object is validated.
        let coarse: Vec<String> = analysed
            .iter()
            .filter_map(|o| o.result.as_ref().ok())
            .filter_map(|an| check_sampling(an, &opts, &set).err())
            .map(|e| e.to_string())
            .collect();
        if !coarse.is_empty() {
            bail!("{}", coarse.join("\n"));
        }
    }
    // Outputs that fail are reported at the end, after everything else was written.
    let mut out = ValidateOutputs::default();
    let png_plan = match a.png.as_deref().map(|p| PngPlan::new(p, files.len())) {
        Some(Err(e)) => {
            out.errors.push(e);
            None
        }
        Some(Ok(plan)) => Some(plan),
        None => None,
    };
    let pb = progress(analysed.len(), a.json.is_some(), "validate");
    let mut outcomes: Vec<Outcome<gpsym::landscape::ValidateReport>> = Vec::new();
    for o in analysed {
        let an = match o.result {
            Ok(an) => an,
            Err(e) => {
                outcomes.push(Outcome {
                    path: o.path,
                    result: Err(e),
                });
                continue;
            }
        };
        let (v, rejected) = match validate_chosen(&an, chosen, &opts, &set) {
            Ok(v) => v,
            Err(e) if a.fail_fast => {
                return Err(e).context(format!("validating {}", an.report.source));
            }
            Err(e) => {
                outcomes.push(Outcome {
                    path: o.path,
                    result: Err(e),
                });
                continue;
            }
        };
        let rejected = if a.show_rejected {
            rejected
        } else {
            Vec::new()
        };
        let shown = Shown {
            an: &an,
            v: &v,
            rejected: &rejected,
        };
        show_validation(&shown, png_plan.as_ref(), &mut viz, &a.viz, &opts, &mut out)?;
        outcomes.push(Outcome {
            path: o.path,
            result: Ok(v.report),
        });
        pb.inc(1);
    }
    pb.finish_and_clear();
    finish_viz(viz)?;
    finish_validate(&a, outcomes, out, files.len(), json_stdout)
}

/// `gpsym validate --jsonl`: one report line per mesh, as each finishes.
fn validate_jsonl(
    a: &ValidateArgs,
    jsonl: &Path,
    files: &[PathBuf],
    chosen: Chosen,
    opts: &gpsym::validate::ValidationOptions,
) -> Result<ExitCode> {
    let ropts = streaming_report_options(&a.analysis)?;
    let sink = JsonlSink::open(jsonl, a.batch.resume)?;
    let set = gpsym::validate::SampleSet::new(opts.samples, opts.neighbours);
    let (summary, bad) = stream_jsonl(
        files,
        &sink,
        |f| {
            let an = gpsym::report::analyze_file(f, &ropts)?;
            Ok(validate_chosen(&an, chosen, opts, &set)?.0.report)
        },
        |r: &gpsym::landscape::ValidateReport| {
            let known = a
                .known_incorrect
                .iter()
                .any(|k| r.source.ends_with(k.as_str()));
            r.incorrect_minima > 0 && !known
        },
    )?;
    let new_bad = bad.iter().filter(|b| **b).count();
    if new_bad > 0 {
        eprintln!(
            "{new_bad} object(s) have incorrect minima (see {})",
            jsonl.display()
        );
    }
    Ok(stream_exit(&summary, jsonl, new_bad == 0))
}

/// One object's results as `gpsym validate` shows them: the analysis, the validation of the
/// chosen loss, and the rejected constructions' validations (with --show-rejected).
struct Shown<'a> {
    an: &'a Analysed,
    v: &'a gpsym::validate::Validation,
    rejected: &'a [gpsym::validate::Validation],
}

/// What the outputs of `gpsym validate` wrote and which of them failed.
#[derive(Default)]
struct ValidateOutputs {
    figures: Vec<PathBuf>,
    errors: Vec<String>,
}

#[cfg(feature = "rerun")]
type Viz = Vec<gpsym::viz::Recorder>;
#[cfg(not(feature = "rerun"))]
type Viz = ();

/// The validation of `chosen` on one object and, for the certified loss, the validations of
/// the constructions rejected before it (validated once, by the certificate).
fn validate_chosen(
    an: &Analysed,
    chosen: Chosen,
    opts: &gpsym::validate::ValidationOptions,
    set: &gpsym::validate::SampleSet,
) -> gpsym::Result<(
    gpsym::validate::Validation,
    Vec<gpsym::validate::Validation>,
)> {
    match chosen {
        Chosen::Loss(loss) => Ok((
            gpsym::validate::validate_object_on(an, loss, opts, set)?,
            Vec::new(),
        )),
        Chosen::Certified(style) => {
            let c = gpsym::validate::certify_validated(an, style, opts, set)?;
            Ok((c.validation, c.rejected))
        }
    }
}

/// Logs one validated object to the rerun recordings and writes its figures (the rejected
/// constructions' beside them); a figure that fails is an output error, reported at the end.
fn show_validation(
    s: &Shown,
    png_plan: Option<&PngPlan>,
    viz: &mut Viz,
    viz_args: &VizArgs,
    opts: &gpsym::validate::ValidationOptions,
    out: &mut ValidateOutputs,
) -> Result<()> {
    let name = object_name(&s.an.report.source);
    let curves = if png_plan.is_some() || viz_args.wanted() {
        gpsym::validate::sweeps(s.an, 720, opts.model_points)
    } else {
        Vec::new()
    };
    #[cfg(feature = "rerun")]
    {
        // The rejected landscapes without sweeps: the object's sweeps already show A(M)GPD.
        let rejected: Vec<gpsym::viz::VizValidation> = s
            .rejected
            .iter()
            .map(|r| gpsym::viz::VizValidation::of(r, &[]))
            .collect();
        for r in viz.iter_mut() {
            r.log(
                &gpsym::viz::VizInput::from_analysed(&name, s.an)
                    .with_validation(s.v, &curves)
                    .with_rejected(&rejected),
            )?;
        }
    }
    #[cfg(not(feature = "rerun"))]
    let _ = viz;
    let Some(plan) = png_plan else {
        return Ok(());
    };
    match write_figures(plan, &name, s.an, s.v, &curves) {
        Ok(()) => {
            let (main, sweep) = plan.paths(&name);
            out.figures.push(main);
            out.figures.push(sweep);
        }
        Err(e) => out.errors.push(e.to_string()),
    }
    for r in s.rejected {
        let path = plan.rejected_path(&name, &r.report.metric);
        let written = gpsym::plot::plot_validation_report(
            &path,
            &s.an.report.gp,
            &r.landscape,
            &r.report,
            &s.an.symmetry.set,
        );
        match written {
            Ok(()) => out.figures.push(path),
            Err(e) => out.errors.push(e.to_string()),
        }
    }
    Ok(())
}

/// The end of `gpsym validate`: the JSON reports, the table, the figures written, the
/// certificates, and the exit code (from the validated, or certified, loss).
fn finish_validate(
    a: &ValidateArgs,
    outcomes: Vec<Outcome<gpsym::landscape::ValidateReport>>,
    mut out: ValidateOutputs,
    n_files: usize,
    json_stdout: bool,
) -> Result<ExitCode> {
    if let Some(j) = &a.json {
        let entries: Vec<Entry<'_, gpsym::landscape::ValidateReport>> = outcomes
            .iter()
            .map(|o| match &o.result {
                Ok(r) => Entry::Report(r),
                Err(e) => Entry::Error(ErrorEntry::new(&o.path, e)),
            })
            .collect();
        if let Err(e) = write_json(j, &entries) {
            out.errors.push(format!("{e:#}"));
        }
    }
    if !json_stdout {
        print_validation_table(&outcomes)?;
        print_certificates(&outcomes)?;
        for f in &out.figures {
            outln!("wrote {}", f.display());
        }
    }
    let (reports, failed) = split_outcomes(outcomes);
    let verdict = validation_verdict(&reports, &a.known_incorrect, json_stdout)?;
    for e in &out.errors {
        note(&format!("error: {e}"));
    }
    let failures = report_failures(&failed, n_files);
    Ok(if !out.errors.is_empty() {
        ExitCode::from(2)
    } else {
        failures.unwrap_or(verdict)
    })
}

/// With --metric certified: per object, the construction certified and those rejected.
fn print_certificates(outcomes: &[Outcome<gpsym::landscape::ValidateReport>]) -> Result<()> {
    for o in outcomes {
        let Some(c) = o.result.as_ref().ok().and_then(|r| r.certificate.as_ref()) else {
            continue;
        };
        let name = object_name(&o.path.to_string_lossy());
        let rejected = if c.rejected.is_empty() {
            "nothing rejected".to_string()
        } else {
            let each: Vec<String> = c
                .rejected
                .iter()
                .map(|r| {
                    format!(
                        "{} on {} ({} incorrect minima, {} missed symmetries)",
                        r.metric, r.construction, r.incorrect_minima, r.missed_symmetries
                    )
                })
                .collect();
            format!("rejected {}", each.join(", "))
        };
        outln!(
            "{name}: certified {} ({}){}; {rejected}",
            c.metric,
            c.construction,
            if c.valid { "" } else { ", NOT valid" }
        );
    }
    Ok(())
}

fn gp_style(s: StyleArg) -> GpStyle {
    match s {
        StyleArg::Paper => GpStyle::Paper,
        StyleArg::Es6d => GpStyle::Es6d,
    }
}

/// The two PNG figures of one validated object.
fn write_figures(
    plan: &PngPlan,
    name: &str,
    an: &Analysed,
    v: &gpsym::validate::Validation,
    curves: &[(String, Vec<(f64, f64)>)],
) -> gpsym::Result<()> {
    let (main, sweep) = plan.paths(name);
    gpsym::plot::plot_validation_report(
        &main,
        &an.report.gp,
        &v.landscape,
        &v.report,
        &an.symmetry.set,
    )?;
    let unit = an.report.unit.symbol();
    gpsym::plot::plot_sweep_labeled(
        &sweep,
        curves,
        &format!("{name}: distance vs rotation angle"),
        "rotation angle (deg)",
        &format!("distance ({unit})"),
    )
}

/// The table of `gpsym validate`, one row per input (failed inputs included).
fn print_validation_table(outcomes: &[Outcome<gpsym::landscape::ValidateReport>]) -> Result<()> {
    outln!(
        "{:<40} {:>4} {:>6} {:>7} {:>9} {:>7}  worst incorrect",
        "object",
        "cat",
        "metric",
        "minima",
        "incorrect",
        "missed"
    );
    for o in outcomes {
        let name = o
            .path
            .iter()
            .rev()
            .take(2)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<PathBuf>();
        let r = match &o.result {
            Ok(r) => r,
            Err(e) => {
                outln!("{:<40} ERROR {e}", name.display());
                continue;
            }
        };
        let worst = r.worst_incorrect.as_ref().map_or("-".to_string(), |w| {
            format!(
                "{:.1}° from S(O), value {:.3} (mesh unit)",
                w.distance_to_symmetry_deg, w.value
            )
        });
        outln!(
            "{:<40} {:>4} {:>6} {:>7} {:>9} {:>7}  {}",
            name.display(),
            r.category,
            r.metric,
            r.minima.len(),
            r.incorrect_minima,
            r.missed_symmetries.len(),
            worst
        );
    }
    Ok(())
}

/// The verdict of a validation: exit 0 when every object is valid (no incorrect minimum and no
/// missed symmetry) or a listed known failure, 1 otherwise, or when a `--known-incorrect` entry
/// is stale (no such object fails any more).
fn validation_verdict(
    reports: &[gpsym::landscape::ValidateReport],
    known_incorrect: &[String],
    json_stdout: bool,
) -> Result<ExitCode> {
    let known = |r: &gpsym::landscape::ValidateReport| {
        known_incorrect
            .iter()
            .any(|k| r.source.ends_with(k.as_str()))
    };
    let bad = reports.iter().filter(|r| !r.valid).count();
    let new_bad = reports.iter().filter(|r| !r.valid && !known(r)).count();
    let stale: Vec<&String> = known_incorrect
        .iter()
        .filter(|k| {
            !reports
                .iter()
                .any(|r| !r.valid && r.source.ends_with(k.as_str()))
        })
        .collect();
    if !json_stdout {
        outln!(
            "{} of {} objects valid under {} (only correct minima, no missed symmetry)",
            reports.len() - bad,
            reports.len(),
            // Each object's own A(M)GPD may be AGPD for some and MGPD for others.
            match reports.first().map(|r| r.metric.as_str()) {
                Some(m) if reports.iter().all(|r| r.metric == m) => m,
                Some(_) if reports.iter().any(|r| r.certificate.is_some()) => "the certified loss",
                Some(_) => "A(M)GPD",
                None => "-",
            }
        );
        if bad > new_bad {
            outln!("{} of them known (--known-incorrect)", bad - new_bad);
        }
    }
    for k in &stale {
        note(&format!(
            "error: --known-incorrect {k}: no such object fails validation (stale)"
        ));
    }
    Ok(if new_bad == 0 && stale.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn run_bench(paths: &[PathBuf], repeat: usize) -> Result<ExitCode> {
    use std::time::Instant;
    let files = collect_inputs(paths)?;
    let opts = ReportOptions::default();
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut per_object = Vec::new();
    for f in &files {
        let mut times: Vec<f64> = (0..repeat.max(1))
            .map(|_| {
                let t = Instant::now();
                let r = single.install(|| gpsym::report::analyze_file(f, &opts));
                r.map(|_| t.elapsed().as_secs_f64())
            })
            .collect::<gpsym::Result<_>>()?;
        times.sort_by(f64::total_cmp);
        per_object.push(times[times.len() / 2]);
    }
    // The same on two threads (the analysis of one object uses both cores).
    let pair = rayon::ThreadPoolBuilder::new().num_threads(2).build()?;
    let mut per_object_2 = Vec::new();
    for f in &files {
        let mut times: Vec<f64> = (0..repeat.max(1))
            .map(|_| {
                let t = Instant::now();
                let r = pair.install(|| gpsym::report::analyze_file(f, &opts));
                r.map(|_| t.elapsed().as_secs_f64())
            })
            .collect::<gpsym::Result<_>>()?;
        times.sort_by(f64::total_cmp);
        per_object_2.push(times[times.len() / 2]);
    }
    per_object_2.sort_by(f64::total_cmp);
    let mut sorted = per_object.clone();
    sorted.sort_by(f64::total_cmp);
    let t = Instant::now();
    let _ = files
        .par_iter()
        .map(|f| gpsym::report::analyze_file(f, &opts))
        .collect::<gpsym::Result<Vec<_>>>()?;
    let wall = t.elapsed().as_secs_f64();
    outln!("objects: {}", files.len());
    outln!(
        "per object, load + analysis, 1 thread: median {:.3} s, min {:.3} s, max {:.3} s",
        sorted[sorted.len() / 2],
        sorted[0],
        sorted[sorted.len() - 1]
    );
    outln!(
        "per object, load + analysis, 2 threads: median {:.3} s, min {:.3} s, max {:.3} s",
        per_object_2[per_object_2.len() / 2],
        per_object_2[0],
        per_object_2[per_object_2.len() - 1]
    );
    outln!(
        "whole run on {} threads: {:.2} s",
        rayon::current_num_threads(),
        wall
    );
    bench_certificate(&files, &opts, &pair)?;
    Ok(ExitCode::SUCCESS)
}

/// The certificate's cost at 10⁵ samples on two threads: the shared sample set and graph
/// (once per run), then the validation of each object's emitted loss (with the GSD fallback).
fn bench_certificate(
    files: &[PathBuf],
    opts: &ReportOptions,
    pool: &rayon::ThreadPool,
) -> Result<()> {
    use gpsym::validate::{SampleSet, ValidationOptions, certify};
    use std::time::Instant;
    let t = Instant::now();
    let set = pool.install(|| SampleSet::shared(100_000, 12));
    let t_set = t.elapsed().as_secs_f64();
    let vopts = ValidationOptions::default();
    let mut times = Vec::new();
    let mut fallbacks = 0;
    for f in files {
        let an = gpsym::report::analyze_file(f, opts)?;
        let t = Instant::now();
        let c = pool.install(|| certify(&an, opts.gp.style, &vopts, &set))?;
        times.push(t.elapsed().as_secs_f64());
        fallbacks += usize::from(!c.rejected.is_empty());
    }
    times.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (times.first(), times.last()) {
        println!(
            "certificate, 10^5 samples, 2 threads: sample set and graph {t_set:.2} s once per run; per object median {:.3} s, min {lo:.3} s, max {hi:.3} s ({fallbacks} fell back to GSD)",
            times[times.len() / 2]
        );
    }
    Ok(())
}

fn run_assets(out: &Path) -> Result<ExitCode> {
    for (name, mesh, category) in gpsym::mesh::shapes::toy_assets() {
        let path = out.join(name);
        gpsym::util::write_atomic(&path, mesh.to_ply_ascii().as_bytes())?;
        outln!("{} (expected category {category})", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The short name of an object: its file stem, or the folder above for YCB-V's
/// `<object>/textured.obj`.
fn object_name(source: &str) -> String {
    let stem = Path::new(source).with_extension("");
    let parts = stem
        .iter()
        .rev()
        .take(2)
        .map(|s| s.to_string_lossy().into_owned())
        .collect::<Vec<_>>();
    if parts.first().is_some_and(|n| n == "textured") {
        parts.get(1).cloned().unwrap_or_default()
    } else {
        parts.first().cloned().unwrap_or_default()
    }
}

impl VizArgs {
    fn wanted(&self) -> bool {
        self.rrd.is_some() || self.connect.is_some()
    }
}

/// The rerun recordings asked for (`--rrd`, `--connect`), opened before any work is done.
#[cfg(feature = "rerun")]
fn open_viz(v: &VizArgs) -> Result<Vec<gpsym::viz::Recorder>> {
    let mut out = Vec::new();
    if let Some(p) = &v.rrd {
        out.push(gpsym::viz::Recorder::save(p)?);
    }
    if let Some(addr) = &v.connect {
        out.push(gpsym::viz::Recorder::connect(Some(addr.as_str()))?);
    }
    Ok(out)
}

#[cfg(feature = "rerun")]
fn finish_viz(recorders: Vec<gpsym::viz::Recorder>) -> Result<()> {
    for r in recorders {
        r.finish()?;
    }
    Ok(())
}

#[cfg(not(feature = "rerun"))]
fn open_viz(v: &VizArgs) -> Result<()> {
    if v.wanted() {
        bail!(
            "--rrd / --connect: gpsym was built without the `rerun` feature (rebuild with `cargo build --release --features rerun`)"
        );
    }
    Ok(())
}

#[cfg(not(feature = "rerun"))]
fn finish_viz(_: ()) -> Result<()> {
    Ok(())
}

/// The mesh files under `paths` (each real file once); prints a warning for every entry that
/// is not a regular file (never opened: a FIFO would block).
fn collect_inputs(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let scan = scan_meshes(paths)?;
    for s in &scan.skipped {
        note(&format!(
            "warning: skipping {}: {}, not a regular file",
            s.path.display(),
            s.what
        ));
    }
    Ok(scan.files)
}

fn progress(n: usize, quiet: bool, what: &str) -> ProgressBar {
    if quiet || n < 2 || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(what.to_string());
    pb
}

/// A length unit (clap value parser): mm, cm, m, in, or millimetres per unit.
fn parse_unit(s: &str) -> std::result::Result<Unit, String> {
    s.parse::<Unit>().map_err(|e| e.to_string())
}

/// A finite number ≥ 0 (clap value parser).
fn non_negative_f64(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(_) => Err(format!("{s} is not a finite number ≥ 0")),
        Err(e) => Err(format!("{s}: {e}")),
    }
}

/// `--tolerance`: a scale of the criteria, 0.1…10.
fn tolerance_arg(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if (0.1..=10.0).contains(&x) => Ok(x),
        Ok(_) => Err(format!(
            "{s} is not in 0.1…10 (1 = the calibrated criteria)"
        )),
        Err(e) => Err(format!("{s}: {e}")),
    }
}

fn report_options(a: &AnalysisArgs, meshes: &[Mesh]) -> ReportOptions {
    let style = gp_style(a.gp_style);
    let radius = match (style, a.gp_radius) {
        (GpStyle::Es6d, None) => Some(
            meshes
                .iter()
                .map(|m| m.bounding_box_diagonal() / 2.0)
                .sum::<f64>()
                / meshes.len().max(1) as f64,
        ),
        (_, r) => r,
    };
    ReportOptions {
        analysis: AnalysisOptions {
            rho: a.rho,
            max_order: a.max_order,
            seed: a.seed,
            rel_floor: a.rel_floor,
            noise_factor: a.noise_factor,
            abs_floor_mm: a.abs_tolerance_mm,
            mm_per_unit: a.unit.map(Unit::to_mm),
            criteria: gpsym::symmetry::SymmetryCriteria::default().scaled(a.tolerance),
            explain: a.explain,
            ..AnalysisOptions::default()
        },
        gp: GpOptions {
            style,
            radius,
            trim_asymmetric: a.trim_asymmetric,
            discrete_tip_min_ratio: a.tip_min_ratio,
            ..GpOptions::default()
        },
        unit: a.unit,
    }
}

impl BatchArgs {
    /// The inputs of this shard (all of them without --shard).
    fn select(&self, files: Vec<PathBuf>) -> Vec<PathBuf> {
        match &self.shard {
            Some(s) => s.select(&files),
            None => files,
        }
    }
}

/// Report options for a streamed run, where each mesh is analysed on its own: the ES6D style's
/// dataset-wide radius cannot come from the inputs then, it must be given.
fn streaming_report_options(a: &AnalysisArgs) -> Result<ReportOptions> {
    if matches!(a.gp_style, StyleArg::Es6d) && a.gp_radius.is_none() {
        bail!(
            "--jsonl with --gp-style es6d needs --gp-radius: the dataset-wide radius (mean half-diagonal over all inputs) cannot be computed while streaming one mesh at a time"
        );
    }
    Ok(report_options(a, &[]))
}

/// Prints a streamed run's counts; exit 1 when a mesh failed or `ok` is false.
fn stream_exit(s: &StreamSummary, jsonl: &Path, ok: bool) -> ExitCode {
    eprintln!(
        "{}: {} line(s) written, {} error line(s), {} mesh(es) already there (--resume)",
        jsonl.display(),
        s.written,
        s.errors,
        s.skipped
    );
    if s.errors == 0 && ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Loads and analyses every input in parallel; results in input order, one per input. With
/// `fail_fast`, the first failure ends the run (the error is returned).
fn analyze_all(
    files: &[PathBuf],
    args: &AnalysisArgs,
    quiet: bool,
    fail_fast: bool,
) -> Result<Vec<Outcome<Analysed>>> {
    let pb = progress(files.len() * 2, quiet, "analyze");
    let tick = || pb.inc(1);
    let mut loaded = gpsym::batch::load_all(files, &tick);
    if fail_fast && let Some(e) = gpsym::batch::first_error(&mut loaded) {
        return Err(e.into());
    }
    let meshes: Vec<Mesh> = loaded
        .iter()
        .filter_map(|o| o.result.as_ref().ok().map(|(m, _)| m.clone()))
        .collect();
    let opts = report_options(args, &meshes);
    let mut out = gpsym::batch::analyze_loaded(loaded, &opts, &tick);
    pb.finish_and_clear();
    if fail_fast && let Some(e) = gpsym::batch::first_error(&mut out) {
        return Err(e.into());
    }
    Ok(out)
}

/// Splits outcomes into the results and the error entries of the failed inputs.
fn split_outcomes<T>(outcomes: Vec<Outcome<T>>) -> (Vec<T>, Vec<ErrorEntry>) {
    let mut ok = Vec::new();
    let mut failed = Vec::new();
    for o in outcomes {
        match o.result {
            Ok(v) => ok.push(v),
            Err(e) => failed.push(ErrorEntry::new(&o.path, &e)),
        }
    }
    (ok, failed)
}

/// Prints the failure summary (stderr) of a batch; the exit code a run with failures gets (2).
fn report_failures(failed: &[ErrorEntry], total: usize) -> Option<ExitCode> {
    let text = gpsym::batch::failure_summary(failed, total)?;
    note(&format!("error: {text}"));
    Some(ExitCode::from(2))
}

/// Whether `analyze` certifies: `--certify`, or the paper style without `--no-certify`.
fn certifies(a: &AnalyzeArgs) -> bool {
    a.certify || (!a.no_certify && matches!(a.analysis.gp_style, StyleArg::Paper))
}

/// Puts a certificate into every report (one shared sample set and graph for all objects).
/// A failed certification becomes that input's error (the batch goes on).
fn certify_all(outcomes: &mut [Outcome<Analysed>], args: &AnalysisArgs, samples: usize) {
    for o in outcomes.iter_mut() {
        let Ok(an) = &mut o.result else { continue };
        if let Err(e) = gpsym::validate::attach_certificate(an, gp_style(args.gp_style), samples) {
            o.result = Err(e);
        }
    }
}

fn write_json(target: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    if target == Path::new("-") {
        emit(format_args!("{text}"))?;
    } else {
        gpsym::util::write_atomic(target, text.as_bytes())?;
    }
    Ok(())
}

fn fmt_vec(v: &[f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2])
}

fn run_analyze(a: AnalyzeArgs) -> Result<ExitCode> {
    #[allow(unused_mut, clippy::let_unit_value)]
    let mut viz = open_viz(&a.viz)?;
    let files = a.batch.select(collect_inputs(&a.paths)?);
    if let Some(jsonl) = &a.batch.jsonl {
        let opts = streaming_report_options(&a.analysis)?;
        let sink = JsonlSink::open(jsonl, a.batch.resume)?;
        // Each line is the report `--json` gives, its certificate included.
        let certify = certifies(&a).then(|| gp_style(a.analysis.gp_style));
        let (summary, _) = stream_jsonl(
            &files,
            &sink,
            |f| {
                let mut an = gpsym::report::analyze_file(f, &opts)?;
                if let Some(style) = certify {
                    gpsym::validate::attach_certificate(&mut an, style, a.certify_samples)?;
                }
                Ok(an.report)
            },
            |_: &gpsym::report::AnalyzeReport| (),
        )?;
        return Ok(stream_exit(&summary, jsonl, true));
    }
    let json_stdout = a.json.as_deref() == Some(Path::new("-"));
    let mut outcomes = analyze_all(&files, &a.analysis, json_stdout, a.fail_fast)?;
    if files.len() == 1 {
        // One input: its error is the run's error, as it always was.
        if let Some(e) = gpsym::batch::first_error(&mut outcomes) {
            return Err(e.into());
        }
    }
    if certifies(&a) {
        certify_all(&mut outcomes, &a.analysis, a.certify_samples);
    }
    // The JSON keeps input order, with an error entry for each failed input.
    let entries: Vec<Entry<'_, gpsym::report::AnalyzeReport>> = outcomes
        .iter()
        .map(|o| match &o.result {
            Ok(an) => Entry::Report(&an.report),
            Err(e) => Entry::Error(ErrorEntry::new(&o.path, e)),
        })
        .collect();
    if let Some(j) = &a.json {
        match entries.as_slice() {
            [Entry::Report(one)] => write_json(j, one)?,
            _ => write_json(j, &entries)?,
        }
    }
    if !json_stdout && a.compare.is_none() {
        for o in &outcomes {
            match &o.result {
                Ok(an) => print_analysis(&an.report)?,
                Err(e) => outln!("{}: ERROR {e}", o.path.display()),
            }
        }
    }
    let (results, failed) = split_outcomes(outcomes);
    #[cfg(feature = "rerun")]
    for r in &mut viz {
        for an in &results {
            let name = object_name(&an.report.source);
            r.log(&gpsym::viz::VizInput::from_analysed(&name, an))?;
        }
    }
    finish_viz(viz)?;
    let mut code = ExitCode::SUCCESS;
    if a.models_info.is_some() || a.compare.is_some() {
        let found = ModelsInfo::from_reports(
            &results
                .iter()
                .map(|r| (r.report.clone(), r.mesh.bounding_box()))
                .collect::<Vec<_>>(),
        )?;
        if let Some(p) = &a.models_info {
            // The error names the path already.
            found.write(p)?;
        }
        if let Some(p) = &a.compare {
            code = print_comparison(&found, p)?;
        }
    }
    Ok(report_failures(&failed, files.len()).unwrap_or(code))
}

/// The human summary of one analysis.
fn print_analysis(rep: &gpsym::report::AnalyzeReport) -> Result<()> {
    let metric = match rep.gp.metric {
        gpsym::gp::GpMetric::Agpd => "AGPD",
        gpsym::gp::GpMetric::Mgpd => "MGPD",
    };
    outln!(
        "{}: category {} ({}), metric {metric}, diameter {:.2} {}{}",
        rep.source,
        rep.category,
        rep.category_name,
        rep.diameter,
        rep.unit.symbol(),
        if rep.unit_guessed {
            " (unit guessed from size)"
        } else {
            ""
        }
    );
    let has_continuous_axis = rep.symmetries.iter().any(|s| s.order.is_none());
    for s in &rep.symmetries {
        let order = s.order.map_or("∞".to_string(), |n| n.to_string());
        // With a continuous axis, a perpendicular flip is one pick from a circle of them.
        let pick = if has_continuous_axis && s.order == Some(2) {
            " (one of the continuum of 2-fold axes perpendicular to the ∞ axis)"
        } else {
            ""
        };
        outln!(
            "    axis {} order {}{}{pick} through {} (residual {:.3} {})",
            fmt_vec(&s.axis),
            order,
            if s.continuous { " (continuous)" } else { "" },
            fmt_vec(&s.point),
            s.residual,
            rep.unit.name()
        );
    }
    if let Some(evidence) = &rep.symmetry_evidence {
        let [at_edge, at_far] = rep.distance_shortfall.map(|s| s * rep.diameter);
        if at_edge > 0.0 || at_far > 0.0 {
            outln!(
                "    noisy surface: distances read {at_edge:.3} {unit} short at 4 % of d and \
                 {at_far:.3} {unit} at 9.5 %, added back before the checks",
                unit = rep.unit.name()
            );
        }
        for e in evidence {
            print_evidence("accepted", e)?;
        }
    }
    if let Some(near) = &rep.near_symmetries {
        if near.is_empty() {
            outln!("    near symmetries: none (no rejected candidate)");
        }
        for e in near {
            print_evidence("rejected", e)?;
        }
    }
    let sizes: Vec<usize> = rep.gp.groups.iter().map(|g| g.len()).collect();
    outln!(
        "    grouped primitives: {} group{}, sizes {:?}",
        sizes.len(),
        if sizes.len() == 1 { "" } else { "s" },
        sizes
    );
    if let Some(c) = &rep.certificate {
        let rejected: Vec<String> = c
            .rejected
            .iter()
            .map(|r| {
                format!(
                    "{} {} rejected: {} of {} minima incorrect",
                    r.construction, r.metric, r.incorrect_minima, r.minima
                )
            })
            .collect();
        outln!(
            "    certificate: {} ({}) {}: {} of {} minima incorrect, {} samples{}",
            c.metric,
            c.construction,
            if c.valid { "valid" } else { "NOT VALID" },
            c.incorrect_minima,
            c.minima,
            c.samples,
            if rejected.is_empty() {
                String::new()
            } else {
                format!("; {}", rejected.join("; "))
            }
        );
    }
    Ok(())
}

/// One line per tested rotation of `--explain`, and one per criterion: value, bound, margin.
fn print_evidence(verdict: &str, e: &gpsym::symmetry::RotationEvidence) -> Result<()> {
    let what = match e.order {
        Some(n) => format!("{:.1}° (order {n})", e.angle_deg),
        None => format!("{:.1}° (a generic angle of a continuous axis)", e.angle_deg),
    };
    let why = if e.rejected_by.is_empty() {
        String::new()
    } else {
        format!(", rejected by {}", e.rejected_by.join(", "))
    };
    outln!(
        "    {verdict}: {what} about {} through {}, {} test on {} points, margin {:+.3}{why}",
        fmt_vec(&e.axis),
        fmt_vec(&e.point),
        e.test,
        e.n_points,
        e.margin
    );
    for c in &e.checks {
        outln!(
            "        {:<18} {:>10.5} ≤ {:<10.5} margin {:+.3}{}",
            c.criterion,
            c.value,
            c.bound,
            c.margin,
            if c.holds() { "" } else { "  FAILS" }
        );
    }
    Ok(())
}

/// The agreement table of `--compare`; exit 1 on any disagreement.
fn print_comparison(found: &ModelsInfo, reference_path: &Path) -> Result<ExitCode> {
    let reference = ModelsInfo::load(reference_path)?;
    let rows = compare(found, &reference);
    if rows.is_empty() {
        bail!(
            "{}: no object ids in common with the inputs",
            reference_path.display()
        );
    }
    outln!(
        "{:>4} {:>8} {:>6} {:>9} {:>7} {:>10} {:>10}  agree",
        "obj",
        "ref_cat",
        "cat",
        "ref_disc",
        "disc",
        "disc_err°",
        "cont_err°"
    );
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
    for r in &rows {
        outln!(
            "{:>4} {:>8} {:>6} {:>9} {:>7} {:>10} {:>10}  {}",
            r.obj_id,
            r.reference_category,
            r.category,
            r.reference_discrete,
            r.discrete,
            opt(r.discrete_error_deg),
            opt(r.continuous_axis_error_deg),
            if r.agrees { "yes" } else { "NO" }
        );
    }
    let n_ok = rows.iter().filter(|r| r.agrees).count();
    outln!("agreement: {n_ok}/{}", rows.len());
    Ok(if n_ok == rows.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
