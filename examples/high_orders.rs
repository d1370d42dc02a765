//! High-order axes: gears (plain, D_n, and with a hub, C_n), bolt circles (studded discs, C_n)
//! and fluted columns (D_n) for n = 7…24 through the analysis, and surfaces of revolution,
//! which alone must get `order: null`. Prints one row per object and the misses.
//!
//! `cargo run --release --example high_orders [-- --from 7 --to 24 --variant V --seed S]`, where
//! V is `clean` (default), `pose` (a random rigid pose), `noise` (two subdivisions, then
//! Gaussian vertex noise of 0.3 % of the diameter) or `cloud` (a 30 000-point cloud with
//! 0.1 % of the diameter of noise).

use gpsym::mesh::Mesh;
use gpsym::mesh::families::{high_order_objects, vase};
use gpsym::mesh::perturb::{point_cloud, posed, subdivided, with_vertex_noise};
use gpsym::symmetry::{AnalysisOptions, analyze};

fn arg(name: &str, default: u32) -> u32 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The mesh as the variant `variant` changes it.
fn perturbed(mesh: &Mesh, variant: &str, seed: u64) -> anyhow::Result<Mesh> {
    let d = mesh.diameter();
    Ok(match variant {
        "clean" => mesh.clone(),
        "pose" => posed(mesh, seed, d)?.0,
        "noise" => with_vertex_noise(&subdivided(&subdivided(mesh)), 0.003 * d, seed)?,
        "cloud" => point_cloud(mesh, 30_000, 0.001 * d, seed)?,
        other => anyhow::bail!("unknown --variant {other} (clean, pose, noise, cloud)"),
    })
}

fn main() -> anyhow::Result<()> {
    let (from, to) = (arg("--from", 7), arg("--to", 24));
    let seed = u64::from(arg("--seed", 1));
    let variant = {
        let args: Vec<String> = std::env::args().collect();
        args.iter()
            .position(|a| a == "--variant")
            .and_then(|i| args.get(i + 1).cloned())
            .unwrap_or_else(|| "clean".into())
    };
    let mut objects: Vec<(String, Mesh, Option<u32>)> = Vec::new();
    for n in from..=to {
        for o in high_order_objects(n) {
            objects.push((o.name, o.mesh, Some(n)));
        }
    }
    objects.push(("vase".into(), vase(), None));
    let opts = AnalysisOptions::default();
    let mut misses = 0;
    for (name, mesh, want) in &objects {
        let mesh = perturbed(mesh, &variant, seed)?;
        let t = std::time::Instant::now();
        let a = analyze(&mesh, &opts)?;
        let main = a.axes.first();
        let got = main.map(|x| x.order);
        let ok = got == Some(*want);
        misses += usize::from(!ok);
        println!(
            "{name:<14} want {:<5} got {:<8} category {} axes {} {:.2} s {}",
            want.map_or("null".into(), |n| n.to_string()),
            got.map_or("none".into(), |o| o
                .map_or("null".into(), |n| n.to_string())),
            a.category as u8,
            a.axes.len(),
            t.elapsed().as_secs_f64(),
            if ok { "" } else { "MISS" }
        );
    }
    println!("{misses} misses of {}", objects.len());
    Ok(())
}
