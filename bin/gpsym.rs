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

#[derive(Parser)]
#[command(name = "gpsym", version, about = "Rotational symmetry, grouped primitives and symmetry-aware pose distances for 6D pose estimation (ES6D)")]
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
    /// Write the bundled toy models (one per category plus an asymmetric one) as PLY files.
    Assets {
        /// Output directory.
        #[arg(long, default_value = "assets")]
        out: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum UnitArg {
    Mm,
    M,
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
    /// Length unit of the inputs (default: guessed from the size, and said so in the report).
    #[arg(long, value_enum)]
    unit: Option<UnitArg>,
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
    analysis: AnalysisArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(n).build_global();
    }
    let result = match cli.command {
        Command::Analyze(a) => run_analyze(a),
        Command::Assets { out } => run_assets(&out),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run_assets(out: &Path) -> Result<ExitCode> {
    for (name, mesh, category) in gpsym::mesh::shapes::toy_assets() {
        let path = out.join(name);
        gpsym::util::write_atomic(&path, mesh.to_ply_ascii().as_bytes())?;
        println!("{} (expected category {category})", path.display());
    }
    Ok(ExitCode::SUCCESS)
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
    pb.set_style(ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    pb.set_message(what.to_string());
    pb
}

fn report_options(a: &AnalysisArgs, meshes: &[Mesh]) -> ReportOptions {
    let style = match a.gp_style {
        StyleArg::Paper => GpStyle::Paper,
        StyleArg::Es6d => GpStyle::Es6d,
    };
    let radius = match (style, a.gp_radius) {
        (GpStyle::Es6d, None) => Some(meshes.iter().map(|m| m.bounding_box_diagonal() / 2.0).sum::<f64>() / meshes.len().max(1) as f64),
        (_, r) => r,
    };
    ReportOptions {
        analysis: AnalysisOptions { rho: a.rho, max_order: a.max_order, seed: a.seed, ..AnalysisOptions::default() },
        gp: GpOptions { style, radius, trim_asymmetric: a.trim_asymmetric, ..GpOptions::default() },
        unit: a.unit.map(|u| match u {
            UnitArg::Mm => Unit::Mm,
            UnitArg::M => Unit::M,
        }),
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
    let files = collect_inputs(&a.paths)?;
    let json_stdout = a.json.as_deref() == Some(Path::new("-"));
    let results = analyze_all(&files, &a.analysis, json_stdout)?;
    if let Some(j) = &a.json {
        let reports: Vec<&gpsym::report::AnalyzeReport> = results.iter().map(|r| &r.report).collect();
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
                if rep.unit == Unit::Mm { "mm" } else { "m" },
                if rep.unit_guessed { " (unit guessed from size)" } else { "" }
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
            println!("    grouped primitives: {} groups, sizes {:?}", sizes.len(), sizes);
        }
    }
    let found = ModelsInfo::from_reports(&results.iter().map(|r| (r.report.clone(), r.mesh.bounding_box())).collect::<Vec<_>>());
    if let Some(p) = &a.models_info {
        found.write(p).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.compare {
        let reference = ModelsInfo::load(p)?;
        let rows = compare(&found, &reference);
        if rows.is_empty() {
            bail!("{}: no object ids in common with the inputs", p.display());
        }
        println!("{:>4} {:>8} {:>6} {:>9} {:>7} {:>10} {:>10}  agree", "obj", "ref_cat", "cat", "ref_disc", "disc", "disc_err°", "cont_err°");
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
