//! `gpsym analyze|validate --jsonl / --resume / --shard` end to end: a run killed mid-way and
//! resumed loses and duplicates no line, and the union of the shards is the unsharded run.

use gpsym::mesh::shapes::{cuboid, prism, pyramid};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `n` small distinct meshes plus one broken file (`broken.ply`) in `dir`; returns all paths
/// as the CLI names them (sorted).
fn write_meshes(dir: &Path, n: usize) -> Vec<PathBuf> {
    let mut paths = Vec::new();
    for k in 0..n {
        let mesh = match k % 3 {
            0 => prism(3 + k % 5, 20.0 + k as f64, 40.0),
            1 => pyramid(3 + k % 4, 25.0, 30.0 + k as f64),
            _ => cuboid(10.0 + k as f64, 15.0, 20.0, 2),
        };
        let p = dir.join(format!("mesh_{k:03}.ply"));
        std::fs::write(&p, mesh.to_ply_ascii()).expect("write mesh");
        paths.push(p);
    }
    let broken = dir.join("broken.ply");
    std::fs::write(
        &broken,
        "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n",
    )
    .expect("write broken");
    paths.push(broken);
    paths.sort();
    paths
}

fn gpsym() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gpsym"))
}

/// The lines of a JSON Lines file by source, without timings; panics on a duplicate source or a
/// line that is not JSON.
fn lines_by_source(path: &Path) -> BTreeMap<String, Value> {
    let text = std::fs::read_to_string(path).expect("read jsonl");
    let mut out = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let mut v: Value = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("{}: line {}: {e}", path.display(), i + 1));
        if let Some(o) = v.as_object_mut() {
            o.remove("timings_ms");
        }
        let source = v["source"].as_str().expect("source").to_string();
        assert!(
            out.insert(source.clone(), v).is_none(),
            "{source} has two lines"
        );
    }
    out
}

fn line_count(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count())
}

fn sources(paths: &[PathBuf]) -> Vec<String> {
    paths.iter().map(|p| p.display().to_string()).collect()
}

#[test]
fn killed_analyze_run_resumes_without_lost_or_duplicated_lines() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let meshes = tmp.path().join("meshes");
    std::fs::create_dir_all(&meshes).expect("mkdir");
    let all = write_meshes(&meshes, 24);
    let out = tmp.path().join("out.jsonl");
    let mut child = gpsym()
        .args(["--threads", "1", "analyze"])
        .arg(&meshes)
        .arg("--jsonl")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn gpsym");
    let t0 = Instant::now();
    while line_count(&out) < 2 {
        assert!(t0.elapsed() < Duration::from_secs(300), "no lines written");
        assert!(child.try_wait().expect("wait").is_none(), "finished early");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().expect("kill");
    child.wait().expect("wait");
    let before = line_count(&out);
    assert!(before < all.len(), "the run finished before it was killed");
    // What a kill in the middle of a write leaves: a torn last line.
    let mut torn = std::fs::read(&out).expect("read");
    torn.extend_from_slice(b"{\"source\": \"");
    std::fs::write(&out, torn).expect("tear");
    // Without --resume the file is refused, not appended to.
    let refused = gpsym()
        .arg("analyze")
        .arg(&meshes)
        .arg("--jsonl")
        .arg(&out)
        .output()
        .expect("run");
    assert_eq!(refused.status.code(), Some(2));
    let resumed = gpsym()
        .arg("analyze")
        .arg(&meshes)
        .arg("--jsonl")
        .arg(&out)
        .arg("--resume")
        .output()
        .expect("run");
    // Exit 1 when this run wrote the broken mesh's error line (it sorts first, so the killed
    // run usually wrote it already), else 0.
    assert!(
        matches!(resumed.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let lines = lines_by_source(&out);
    assert_eq!(lines.keys().cloned().collect::<Vec<_>>(), sources(&all));
    assert_eq!(line_count(&out), all.len());
    let broken = &lines[&meshes.join("broken.ply").display().to_string()];
    assert!(
        broken["error"]
            .as_str()
            .is_some_and(|e| e.contains("broken.ply")),
        "{broken}"
    );
    assert!(
        lines
            .values()
            .filter(|v| v.get("error").is_none())
            .all(|v| v["category"].is_u64())
    );
}

/// The shards' lines together are exactly the unsharded run's lines (timings aside).
fn assert_shards_union_is_unsharded(subcommand: &[&str], n_meshes: usize, n_shards: usize) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let meshes = tmp.path().join("meshes");
    std::fs::create_dir_all(&meshes).expect("mkdir");
    let all = write_meshes(&meshes, n_meshes);
    let run = |out: &Path, shard: Option<String>| {
        let mut cmd = gpsym();
        cmd.args(subcommand).arg(&meshes).arg("--jsonl").arg(out);
        if let Some(s) = shard {
            cmd.args(["--shard", &s]);
        }
        let o = cmd.output().expect("run gpsym");
        let lines = lines_by_source(out);
        // Exit 1 exactly when the run holds the broken mesh's error line (or, for validate, an
        // object with incorrect minima).
        let bad = lines.values().any(|v| {
            v.get("error").is_some() || v["incorrect_minima"].as_u64().is_some_and(|n| n > 0)
        });
        assert_eq!(
            o.status.code(),
            Some(if bad { 1 } else { 0 }),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        lines
    };
    let whole = run(&tmp.path().join("all.jsonl"), None);
    assert_eq!(whole.keys().cloned().collect::<Vec<_>>(), sources(&all));
    let mut union = BTreeMap::new();
    for i in 0..n_shards {
        let part = run(
            &tmp.path().join(format!("shard{i}.jsonl")),
            Some(format!("{i}/{n_shards}")),
        );
        assert!(!part.is_empty());
        for (k, v) in part {
            assert!(union.insert(k.clone(), v).is_none(), "{k} in two shards");
        }
    }
    assert_eq!(union, whole);
}

#[test]
fn analyze_shards_union_equals_the_unsharded_run() {
    assert_shards_union_is_unsharded(&["analyze"], 8, 3);
}

#[test]
fn validate_shards_union_equals_the_unsharded_run() {
    assert_shards_union_is_unsharded(&["validate", "--samples", "3000"], 4, 2);
}

#[test]
fn bad_shard_spec_is_a_clear_error() {
    let o = gpsym()
        .args(["analyze", "assets", "--shard", "2/2"])
        .output()
        .expect("run gpsym");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--shard 2/2"), "{err}");
}
