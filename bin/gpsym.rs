//! `gpsym`: the command-line interface (a thin layer over the library).

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use gpsym::bop::{compare, ModelsInfo};
use gpsym::gp::{GpOptions, GpStyle};
use gpsym::mesh::{find_meshes, Mesh};
use gpsym::report::{analyze_mesh, Analysed, ReportOptions, Unit};
use gpsym::symmetry::AnalysisOptions;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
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
        /// Repetitions per object.
        #[arg(long, default_value_t = 3)]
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
}

#[derive(Args)]
struct ValidateArgs {
    /// Mesh files or directories (searched recursively).
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// The distance to validate.
    #[arg(long, value_enum, default_value_t = LossArg::Amgpd)]
    metric: LossArg,
    /// Super-Fibonacci SO(3) samples.
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// Neighbours per sample in the descent graph.
    #[arg(long, default_value_t = 12)]
    neighbours: usize,
    /// Write the JSON reports ('-' = stdout): an array, one report per object.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write PNG figures: the three panels and the Fig. 1 sweep (for several objects, a directory).
    #[arg(long)]
    png: Option<PathBuf>,
    /// An object known to have incorrect minima (a path suffix such as `obj_000027.ply`;
    /// repeatable): it does not fail the run, but it does when it no longer has any (stale).
    #[arg(long = "known-incorrect")]
    known_incorrect: Vec<String>,
    #[command(flatten)]
    viz: VizArgs,
    #[command(flatten)]
    analysis: AnalysisArgs,
}

#[derive(Args)]
struct VizArgs {
    /// Write a rerun recording of every object to this .rrd file (open it with `rerun FILE`,
    /// rerun-sdk 0.36.3). Needs a build with `--features rerun`.
    #[arg(long, value_name = "FILE")]
    rrd: Option<PathBuf>,
    /// Stream the recording to a running rerun viewer (host:port or a rerun+http:// URL; default
    /// rerun+http://127.0.0.1:9876/proxy). Needs a build with `--features rerun`.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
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
    /// Orders above this count as continuous (the paper's ρ).
    #[arg(long, default_value_t = 6)]
    rho: u32,
    /// Largest finite order searched.
    #[arg(long, default_value_t = 24)]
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
    /// The tolerance floor is at least this × the surface noise estimated from the mesh.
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
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write a BOP models_info.json with the symmetries found.
    #[arg(long)]
    models_info: Option<PathBuf>,
    /// Compare with an existing models_info.json and print the agreement table (exit 1 on any disagreement).
    #[arg(long)]
    compare: Option<PathBuf>,
    #[command(flatten)]
    viz: VizArgs,
    #[command(flatten)]
    analysis: AnalysisArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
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
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run_synth(a: SynthArgs) -> Result<ExitCode> {
    use gpsym::synth::{synthesize, SynthOptions};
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
    println!(
        "wrote {} images ({} object instances) in {} scene(s) to {}",
        summary.images,
        summary.instances,
        summary.scenes,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn run_validate(a: ValidateArgs) -> Result<ExitCode> {
    use gpsym::validate::{sweeps, validate_object_on, LossKind, SampleSet, ValidationOptions};
    #[allow(unused_mut, clippy::let_unit_value)]
    let mut viz = open_viz(&a.viz)?;
    let files = collect_inputs(&a.paths)?;
    let json_stdout = a.json.as_deref() == Some(Path::new("-"));
    let analysed = analyze_all(&files, &a.analysis, a.json.is_some())?;
    let loss = match a.metric {
        LossArg::Amgpd => LossKind::Amgpd,
        LossArg::Agpd => LossKind::Agpd,
        LossArg::Adds => LossKind::Adds,
        LossArg::Add => LossKind::Add,
    };
    let opts = ValidationOptions {
        samples: a.samples,
        neighbours: a.neighbours,
        ..ValidationOptions::for_loss(loss)
    };
    // One sample set and descent graph for every object; no progress bar in --json mode.
    let set = SampleSet::new(opts.samples, opts.neighbours);
    let pb = progress(analysed.len(), a.json.is_some(), "validate");
    let mut reports = Vec::new();
    for an in &analysed {
        let v = validate_object_on(an, loss, &opts, &set)
            .with_context(|| format!("validating {}", an.report.source))?;
        let name = object_name(&an.report.source);
        let curves = if a.png.is_some() || a.viz.wanted() {
            sweeps(an, 720, opts.model_points)
        } else {
            Vec::new()
        };
        #[cfg(feature = "rerun")]
        for r in &mut viz {
            r.log(&gpsym::viz::VizInput::from_analysed(&name, an).with_validation(&v, &curves))?;
        }
        if let Some(png) = &a.png {
            let (main, sweep) = if analysed.len() == 1 {
                (
                    png.clone(),
                    png.with_file_name(format!(
                        "{}_sweep.png",
                        png.file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default()
                    )),
                )
            } else {
                (
                    png.join(format!("{name}_validation.png")),
                    png.join(format!("{name}_sweep.png")),
                )
            };
            if let Some(dir) = main.parent() {
                std::fs::create_dir_all(dir).ok();
            }
            gpsym::plot::plot_validation_report(
                &main,
                &an.report.gp,
                &v.landscape,
                &v.report,
                &an.symmetry.set,
            )?;
            gpsym::plot::plot_sweep_labeled(
                &sweep,
                &curves,
                &format!("{name}: distance vs rotation angle"),
                "rotation angle (deg)",
                &format!("distance ({})", an.report.unit.symbol()),
            )?;
        }
        reports.push(v.report);
        pb.inc(1);
    }
    pb.finish_and_clear();
    finish_viz(viz)?;
    if let Some(j) = &a.json {
        write_json(j, &reports)?;
    }
    if !json_stdout {
        println!(
            "{:<40} {:>4} {:>6} {:>7} {:>9} {:>7}  worst incorrect",
            "object", "cat", "metric", "minima", "incorrect", "missed"
        );
        for r in &reports {
            let name = Path::new(&r.source)
                .iter()
                .rev()
                .take(2)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<PathBuf>();
            let worst = r.worst_incorrect.as_ref().map_or("-".to_string(), |w| {
                format!(
                    "{:.1}° from S(O), value {:.3}",
                    w.distance_to_symmetry_deg, w.value
                )
            });
            println!(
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
    }
    let known = |r: &gpsym::landscape::ValidateReport| {
        a.known_incorrect
            .iter()
            .any(|k| r.source.ends_with(k.as_str()))
    };
    let bad = reports.iter().filter(|r| r.incorrect_minima > 0).count();
    let new_bad = reports
        .iter()
        .filter(|r| r.incorrect_minima > 0 && !known(r))
        .count();
    let stale: Vec<&String> = a
        .known_incorrect
        .iter()
        .filter(|k| {
            !reports
                .iter()
                .any(|r| r.incorrect_minima > 0 && r.source.ends_with(k.as_str()))
        })
        .collect();
    if !json_stdout {
        println!(
            "{} of {} objects have only correct minima under {}",
            reports.len() - bad,
            reports.len(),
            // Each object's own A(M)GPD may be AGPD for some and MGPD for others.
            match reports.first().map(|r| r.metric.as_str()) {
                Some(m) if reports.iter().all(|r| r.metric == m) => m,
                Some(_) => "A(M)GPD",
                None => "-",
            }
        );
        if bad > new_bad {
            println!("{} of them known (--known-incorrect)", bad - new_bad);
        }
    }
    for k in &stale {
        eprintln!("error: --known-incorrect {k}: no such object with incorrect minima (stale)");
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
    println!("objects: {}", files.len());
    println!(
        "per object, load + analysis, 1 thread: median {:.3} s, min {:.3} s, max {:.3} s",
        sorted[sorted.len() / 2],
        sorted[0],
        sorted[sorted.len() - 1]
    );
    println!(
        "per object, load + analysis, 2 threads: median {:.3} s, min {:.3} s, max {:.3} s",
        per_object_2[per_object_2.len() / 2],
        per_object_2[0],
        per_object_2[per_object_2.len() - 1]
    );
    println!(
        "whole run on {} threads: {:.2} s",
        rayon::current_num_threads(),
        wall
    );
    Ok(ExitCode::SUCCESS)
}

fn run_assets(out: &Path) -> Result<ExitCode> {
    for (name, mesh, category) in gpsym::mesh::shapes::toy_assets() {
        let path = out.join(name);
        gpsym::util::write_atomic(&path, mesh.to_ply_ascii().as_bytes())?;
        println!("{} (expected category {category})", path.display());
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
        bail!("--rrd / --connect: gpsym was built without the `rerun` feature (rebuild with `cargo build --release --features rerun`)");
    }
    Ok(())
}

#[cfg(not(feature = "rerun"))]
fn finish_viz(_: ()) -> Result<()> {
    Ok(())
}

fn collect_inputs(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in paths {
        files.extend(find_meshes(p)?);
    }
    files.sort();
    files.dedup();
    Ok(files)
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

fn report_options(a: &AnalysisArgs, meshes: &[Mesh]) -> ReportOptions {
    let style = match a.gp_style {
        StyleArg::Paper => GpStyle::Paper,
        StyleArg::Es6d => GpStyle::Es6d,
    };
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

/// Loads and analyses every input in parallel; results in input order.
fn analyze_all(files: &[PathBuf], args: &AnalysisArgs, quiet: bool) -> Result<Vec<Analysed>> {
    let pb = progress(files.len() * 2, quiet, "analyze");
    let loaded: Vec<(Mesh, f64)> = files
        .par_iter()
        .map(|f| {
            let t = std::time::Instant::now();
            let m = Mesh::load(f);
            pb.inc(1);
            m.map(|m| (m, t.elapsed().as_secs_f64() * 1e3))
        })
        .collect::<gpsym::Result<_>>()?;
    let meshes: Vec<Mesh> = loaded.iter().map(|(m, _)| m.clone()).collect();
    let opts = report_options(args, &meshes);
    let out = loaded
        .into_par_iter()
        .map(|(m, t)| {
            let r = analyze_mesh(m, &opts, t);
            pb.inc(1);
            r
        })
        .collect::<gpsym::Result<Vec<_>>>()?;
    pb.finish_and_clear();
    Ok(out)
}

fn write_json(target: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    if target == Path::new("-") {
        print!("{text}");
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
    let files = collect_inputs(&a.paths)?;
    let json_stdout = a.json.as_deref() == Some(Path::new("-"));
    let results = analyze_all(&files, &a.analysis, json_stdout)?;
    #[cfg(feature = "rerun")]
    for r in &mut viz {
        for an in &results {
            let name = object_name(&an.report.source);
            r.log(&gpsym::viz::VizInput::from_analysed(&name, an))?;
        }
    }
    finish_viz(viz)?;
    if let Some(j) = &a.json {
        let reports: Vec<&gpsym::report::AnalyzeReport> =
            results.iter().map(|r| &r.report).collect();
        if reports.len() == 1 {
            write_json(j, reports[0])?;
        } else {
            write_json(j, &reports)?;
        }
    }
    if !json_stdout && a.compare.is_none() {
        for r in &results {
            let rep = &r.report;
            println!(
                "{}: category {} ({}), metric {:?}, diameter {:.2} {}{}",
                rep.source,
                rep.category,
                rep.category_name,
                rep.gp.metric,
                rep.diameter,
                rep.unit.symbol(),
                if rep.unit_guessed {
                    " (unit guessed from size)"
                } else {
                    ""
                }
            );
            for s in &rep.symmetries {
                let order = s.order.map_or("∞".to_string(), |n| n.to_string());
                println!(
                    "    axis {} order {}{} through {} (residual {:.3})",
                    fmt_vec(&s.axis),
                    order,
                    if s.continuous { " (continuous)" } else { "" },
                    fmt_vec(&s.point),
                    s.residual
                );
            }
            let sizes: Vec<usize> = rep.gp.groups.iter().map(|g| g.len()).collect();
            println!(
                "    grouped primitives: {} groups, sizes {:?}",
                sizes.len(),
                sizes
            );
        }
    }
    let found = ModelsInfo::from_reports(
        &results
            .iter()
            .map(|r| (r.report.clone(), r.mesh.bounding_box()))
            .collect::<Vec<_>>(),
    );
    if let Some(p) = &a.models_info {
        found
            .write(p)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.compare {
        let reference = ModelsInfo::load(p)?;
        let rows = compare(&found, &reference);
        if rows.is_empty() {
            bail!("{}: no object ids in common with the inputs", p.display());
        }
        println!(
            "{:>4} {:>8} {:>6} {:>9} {:>7} {:>10} {:>10}  agree",
            "obj", "ref_cat", "cat", "ref_disc", "disc", "disc_err°", "cont_err°"
        );
        let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
        for r in &rows {
            println!(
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
        println!("agreement: {n_ok}/{}", rows.len());
        if n_ok != rows.len() {
            return Ok(ExitCode::from(1));
        }
    }
    Ok(ExitCode::SUCCESS)
}
