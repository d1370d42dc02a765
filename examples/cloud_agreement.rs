//! Study: do point clouds of a set of meshes get the answers of the meshes themselves (issue 9,
//! item 3)? Each mesh is analysed, then an area-uniform cloud of it (`mesh::perturb::point_cloud`,
//! optional Gaussian noise), and the two are compared by category and axis orders;
//! docs/ycbv.md has YCB-V's table.
//!
//! `cargo run --release --example cloud_agreement -- DIR [--points N] [--noise-rel S]
//! [--seed S] [--unit U] [--abs-tolerance-mm X]`
//!
//! `--noise-rel` is σ in units of each mesh's diameter; the cloud of the i-th mesh (sorted by
//! path) is drawn with seed S + i (default 77).

use gpsym::mesh::{Mesh, find_meshes, perturb};
use gpsym::report::{Analysed, ReportOptions, Unit, analyze_mesh};
use std::path::PathBuf;

fn arg_after(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1).cloned())
}

/// Category and sorted (order, continuous) pairs: what the comparison asks to be equal.
fn answer(a: &Analysed) -> (u8, Vec<(u32, bool)>) {
    let mut axes: Vec<(u32, bool)> = a
        .symmetry
        .axes
        .iter()
        .map(|x| (x.order.unwrap_or(0), x.continuous))
        .collect();
    axes.sort();
    (a.report.category, axes)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(args.get(1).ok_or("usage: cloud_agreement DIR [options]")?);
    let points: usize = arg_after(&args, "--points").map_or(Ok(60_000), |s| s.parse())?;
    let noise_rel: f64 = arg_after(&args, "--noise-rel").map_or(Ok(0.0), |s| s.parse())?;
    let seed: u64 = arg_after(&args, "--seed").map_or(Ok(77), |s| s.parse())?;
    let mut opts = ReportOptions::default();
    if let Some(u) = arg_after(&args, "--unit") {
        opts.unit = Some(u.parse::<Unit>()?);
    }
    opts.analysis.abs_floor_mm = arg_after(&args, "--abs-tolerance-mm")
        .map(|s| s.parse())
        .transpose()?;
    let files = find_meshes(&dir)?;
    let mut agree = 0;
    for (i, f) in files.iter().enumerate() {
        let mesh = Mesh::load(f)?;
        let sigma = noise_rel * mesh.diameter();
        let cloud = perturb::point_cloud(&mesh, points, sigma, seed + i as u64)?;
        let from_mesh = answer(&analyze_mesh(mesh, &opts, 0.0)?);
        let from_cloud = answer(&analyze_mesh(cloud, &opts, 0.0)?);
        let same = from_mesh == from_cloud;
        agree += usize::from(same);
        println!(
            "{:<60} mesh {} {:?}  cloud {} {:?}{}",
            f.display(),
            from_mesh.0,
            from_mesh.1,
            from_cloud.0,
            from_cloud.1,
            if same { "" } else { "  DIFFERS" }
        );
    }
    println!(
        "{agree}/{} clouds of {points} points (noise {noise_rel} d) agree with their meshes",
        files.len()
    );
    Ok(())
}
