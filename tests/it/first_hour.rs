//! Issue 13: rough edges a newcomer hit in the first hour, each pinned by the command that showed
//! it.

use std::path::{Path, PathBuf};
use std::process::Command;
use tempfile::TempDir;

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(name)
}

fn gpsym(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_gpsym"))
        .args(args)
        .output()
        .expect("run gpsym");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn validate_png_dir_for_one_object_writes_into_the_directory_and_says_where() {
    let dir = TempDir::new().expect("tempdir");
    let out = format!("{}/figs/", dir.path().display());
    let cube = asset("cube.ply");
    let (ok, stdout, stderr) = gpsym(&[
        "validate",
        cube.to_str().expect("utf-8 path"),
        "--samples",
        "20000",
        "--png",
        &out,
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    let figure = dir.path().join("figs/cube_validation.png");
    let sweep = dir.path().join("figs/cube_sweep.png");
    assert!(figure.is_file() && sweep.is_file(), "{stdout}\n{stderr}");
    // The table is printed, and so are the paths of the figures.
    assert!(stdout.contains("cube"), "{stdout}");
    assert!(
        stdout.contains(&format!("wrote {}", figure.display())),
        "{stdout}"
    );
}

#[test]
fn analyze_summary_names_metric_units_plurals_and_the_perpendicular_pick() {
    let cylinder = asset("cylinder.ply");
    let (ok, stdout, stderr) = gpsym(&["analyze", cylinder.to_str().expect("utf-8 path")]);
    assert!(ok, "{stdout}\n{stderr}");
    // "metric AGPD", not Debug's "metric Agpd".
    assert!(stdout.contains("metric AGPD"), "{stdout}");
    assert!(!stdout.contains("Agpd"), "{stdout}");
    // The residual has a unit.
    assert!(
        stdout
            .lines()
            .filter(|l| l.contains("residual"))
            .all(|l| l.trim_end().ends_with(" mm)") || l.trim_end().ends_with(" m)")),
        "{stdout}"
    );
    // The cylinder's flip is one of a continuum of perpendicular 2-fold axes.
    assert!(stdout.contains("one of the continuum"), "{stdout}");
    assert!(!stdout.contains(" 1 groups"), "{stdout}");
}
