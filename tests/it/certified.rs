//! `gpsym validate --metric certified`: the loss the certificate certifies, validated and shown
//! like any other metric, and with `--show-rejected` the construction it replaced beside it.

use std::path::{Path, PathBuf};
use std::process::Command;
use tempfile::TempDir;

fn gpsym(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_gpsym"))
        .args(args)
        .output()
        .expect("run gpsym");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn utf8(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The regular icosahedron of the symmetry study, written as a PLY (not an asset: its paper AGPD
/// fails, and `gpsym validate assets` must pass with the default metric).
fn icosahedron_ply(dir: &Path) -> PathBuf {
    let path = dir.join("icosahedron.ply");
    let mesh = gpsym::mesh::families::icosahedron(45.0);
    std::fs::write(&path, mesh.to_ply_ascii()).expect("write icosahedron.ply");
    path
}

fn read_report(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("read the JSON report");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    v.as_array()
        .and_then(|a| a.first())
        .cloned()
        .expect("one report")
}

#[test]
fn icosahedron_certified_is_gsd_with_the_rejected_agpd_figure_beside_it() {
    let dir = TempDir::new().expect("tempdir");
    let mesh = icosahedron_ply(dir.path());
    let figs = format!("{}/figs/", dir.path().display());
    let json = dir.path().join("report.json");
    // 10⁵ samples: the paper AGPD's wrong minima have basins too narrow for 5·10⁴.
    let (code, stdout, stderr) = gpsym(&[
        "validate",
        utf8(&mesh),
        "--metric",
        "certified",
        "--show-rejected",
        "--png",
        &figs,
        "--json",
        utf8(&json),
    ]);
    // The rejected AGPD that GSD replaced does not fail the run.
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let certified = dir.path().join("figs/icosahedron_validation.png");
    let rejected = dir.path().join("figs/icosahedron_rejected_agpd.png");
    assert!(certified.is_file(), "{stdout}\n{stderr}");
    assert!(rejected.is_file(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains(&format!("wrote {}", rejected.display())),
        "{stdout}"
    );
    assert!(
        stdout.contains("certified GSD (group_distance); rejected AGPD on paper_gp"),
        "{stdout}"
    );

    let r = read_report(&json);
    assert_eq!(r["metric"], "GSD", "{r}");
    assert_eq!(r["valid"], true);
    assert_eq!(r["incorrect_minima"], 0);
    let c = &r["certificate"];
    assert_eq!(c["metric"], "GSD", "{c}");
    assert_eq!(c["construction"], "group_distance");
    assert_eq!(c["valid"], true);
    let rej = c["rejected"].as_array().expect("rejected array");
    assert_eq!(rej.len(), 1, "{c}");
    assert_eq!(rej[0]["metric"], "AGPD");
    assert_eq!(rej[0]["construction"], "paper_gp");
    assert!(rej[0]["incorrect_minima"].as_u64() > Some(0), "{c}");
}

#[test]
fn cube_certified_is_its_own_agpd_with_nothing_rejected() {
    let dir = TempDir::new().expect("tempdir");
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cube.ply");
    let figs = format!("{}/figs/", dir.path().display());
    let json = dir.path().join("report.json");
    let (code, stdout, stderr) = gpsym(&[
        "validate",
        utf8(&cube),
        "--metric",
        "certified",
        "--show-rejected",
        "--samples",
        "20000",
        "--png",
        &figs,
        "--json",
        utf8(&json),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(dir.path().join("figs/cube_validation.png").is_file());
    let pngs: Vec<String> = std::fs::read_dir(dir.path().join("figs"))
        .expect("figs")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!pngs.iter().any(|n| n.contains("rejected")), "{pngs:?}");
    assert!(
        stdout.contains("certified AGPD (paper_gp); nothing rejected"),
        "{stdout}"
    );
    let r = read_report(&json);
    assert_eq!(r["metric"], "AGPD", "{r}");
    assert_eq!(r["certificate"]["construction"], "paper_gp");
    assert_eq!(
        r["certificate"]["rejected"].as_array().map(Vec::len),
        Some(0)
    );
}

#[test]
fn show_rejected_needs_the_certified_metric() {
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cube.ply");
    let (code, stdout, stderr) = gpsym(&["validate", utf8(&cube), "--show-rejected"]);
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    assert!(stderr.contains("--metric certified"), "{stderr}");
}

#[test]
fn other_metrics_have_no_certificate_in_the_report() {
    let dir = TempDir::new().expect("tempdir");
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cube.ply");
    let json = dir.path().join("report.json");
    let (code, stdout, stderr) = gpsym(&[
        "validate",
        utf8(&cube),
        "--samples",
        "20000",
        "--json",
        utf8(&json),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(read_report(&json).get("certificate").is_none());
}
