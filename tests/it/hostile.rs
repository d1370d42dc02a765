//! Issue 11: gpsym used as a hostile user would. Outputs at device nodes, FIFOs and symlinks,
//! directory loops, FIFOs among the inputs, vacuous validations, id collisions, closed stdout,
//! unbounded arguments, overflowing coordinates, batches with a bad file, `--max-order` below
//! the object's orders. Each test is named after the bug it pins.

use gpsym::mesh::{Mesh, scan_meshes, shapes};
use gpsym::symmetry::{AnalysisOptions, analyze};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use tempfile::TempDir;

fn gpsym() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gpsym"))
}

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(name)
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("run gpsym")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo")
        .success();
    assert!(ok, "mkfifo {}", path.display());
}

fn is_fifo(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    fs::symlink_metadata(path)
        .map(|m| m.file_type().is_fifo())
        .unwrap_or(false)
}

/// A small, fast mesh (the bundled cube, 8 × 8 facets per side).
fn cube_ply() -> String {
    fs::read_to_string(asset("cube.ply")).expect("assets/cube.ply")
}

fn write(dir: &Path, rel: &str, text: &str) -> PathBuf {
    let p = dir.join(rel);
    if let Some(parent) = p.parent() {
        fs::create_dir_all(parent).expect("mkdir");
    }
    fs::write(&p, text).expect("write");
    p
}

// ---------------------------------------------------------------------------------------------
// 1. Outputs: never replace what is not a regular file.

#[test]
fn json_at_a_character_device_is_written_through_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = TempDir::new().expect("tempdir");
    // A private copy of /dev/null (needs root); otherwise /dev/null itself, which a non-root
    // process cannot replace anyway.
    let dev = dir.path().join("null");
    let made = Command::new("mknod")
        .args([dev.as_os_str(), "c".as_ref(), "1".as_ref(), "3".as_ref()])
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    let dev = if made {
        dev
    } else {
        PathBuf::from("/dev/null")
    };
    let o = run(gpsym()
        .args(["analyze", "--json"])
        .arg(&dev)
        .arg(asset("cube.ply")));
    assert!(o.status.success(), "{}", stderr(&o));
    let m = fs::symlink_metadata(&dev).expect("device still there");
    assert!(
        m.file_type().is_char_device(),
        "{} was replaced",
        dev.display()
    );
}

#[test]
fn json_at_a_fifo_is_written_through_not_replaced() {
    let dir = TempDir::new().expect("tempdir");
    let fifo = dir.path().join("out.json");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read_to_string(&fifo).expect("read the FIFO"))
    };
    let o = run(gpsym()
        .args(["analyze", "--json"])
        .arg(&fifo)
        .arg(asset("cube.ply")));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = reader.join().expect("reader");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON through the FIFO");
    assert_eq!(v["category"], 5);
    assert!(is_fifo(&fifo), "the FIFO was replaced by a file");
}

#[test]
fn json_at_a_symlink_updates_its_target_and_keeps_the_link() {
    let dir = TempDir::new().expect("tempdir");
    let target = write(dir.path(), "real/out.json", "stale");
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&target, &link).expect("symlink");
    let o = run(gpsym()
        .args(["analyze", "--json"])
        .arg(&link)
        .arg(asset("cube.ply")));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        fs::symlink_metadata(&link)
            .expect("link")
            .file_type()
            .is_symlink()
    );
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&target).expect("target")).expect("JSON");
    assert_eq!(v["category"], 5, "the link's target is stale");
}

#[test]
fn json_at_a_dangling_symlink_is_refused_clearly() {
    let dir = TempDir::new().expect("tempdir");
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(dir.path().join("missing/x.json"), &link).expect("symlink");
    let err = gpsym::util::write_atomic(&link, b"{}").expect_err("dangling link");
    assert!(
        err.to_string()
            .contains("symlink to a file that does not exist"),
        "{err}"
    );
    assert!(
        fs::symlink_metadata(&link)
            .expect("link")
            .file_type()
            .is_symlink()
    );
}

#[test]
fn json_at_dev_stdout_goes_to_stdout() {
    let o = run(gpsym()
        .args(["analyze", "--json", "/dev/stdout"])
        .arg(asset("cube.ply"))
        .stdout(Stdio::piped()));
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let start = out.find('{').expect("JSON on stdout");
    let end = out.rfind('}').expect("JSON end");
    let v: serde_json::Value = serde_json::from_str(&out[start..=end]).expect("JSON");
    assert_eq!(v["category"], 5);
}

#[test]
fn output_under_a_regular_file_says_so_not_file_exists() {
    let dir = TempDir::new().expect("tempdir");
    let file = write(dir.path(), "plain", "x");
    let o = run(gpsym()
        .args(["analyze", "--json"])
        .arg(file.join("sub/out.json"))
        .arg(asset("cube.ply")));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("is a file, not a directory"), "{e}");
    assert!(
        !e.contains("os error 17") && !e.contains("os error 20"),
        "{e}"
    );
}

#[test]
fn writing_into_a_directory_path_is_refused() {
    let dir = TempDir::new().expect("tempdir");
    let err = gpsym::util::write_atomic(dir.path(), b"x").expect_err("a directory");
    assert!(err.to_string().contains("a directory"), "{err}");
    assert!(dir.path().is_dir());
}

#[test]
fn atomic_replacement_keeps_the_old_files_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = TempDir::new().expect("tempdir");
    let p = write(dir.path(), "out.json", "old");
    fs::set_permissions(&p, fs::Permissions::from_mode(0o600)).expect("chmod");
    gpsym::util::write_atomic(&p, b"new").expect("write");
    assert_eq!(fs::read(&p).expect("read"), b"new");
    let mode = fs::metadata(&p).expect("meta").permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
    let leftovers: Vec<_> = fs::read_dir(dir.path())
        .expect("ls")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

// ---------------------------------------------------------------------------------------------
// 2. The directory walk.

#[test]
fn symlink_loops_report_each_mesh_once_and_terminate() {
    let dir = TempDir::new().expect("tempdir");
    let root = dir.path();
    write(root, "a.ply", "ply");
    write(root, "sub/b.ply", "ply");
    std::os::unix::fs::symlink(".", root.join("self")).expect("symlink");
    // Two links to the parent: the walk without a visited set is exponential.
    std::os::unix::fs::symlink("..", root.join("sub/up1")).expect("symlink");
    std::os::unix::fs::symlink("..", root.join("sub/up2")).expect("symlink");
    // A second name of the same file is one mesh, not two.
    std::os::unix::fs::symlink("a.ply", root.join("z_alias.ply")).expect("symlink");
    let scan = scan_meshes(&[root.to_path_buf()]).expect("scan");
    assert_eq!(scan.files, vec![root.join("a.ply"), root.join("sub/b.ply")]);
    assert!(scan.skipped.is_empty());
}

#[test]
fn fifo_named_ply_in_a_directory_is_skipped_with_a_warning_not_opened() {
    let dir = TempDir::new().expect("tempdir");
    fs::copy(asset("cube.ply"), dir.path().join("cube.ply")).expect("copy");
    let fifo = dir.path().join("x.ply");
    mkfifo(&fifo);
    let scan = scan_meshes(&[dir.path().to_path_buf()]).expect("scan");
    assert_eq!(scan.files, vec![dir.path().join("cube.ply")]);
    assert_eq!(scan.skipped.len(), 1);
    assert_eq!(scan.skipped[0].path, fifo);
    assert_eq!(scan.skipped[0].what, "a FIFO");
    // The CLI would hang in open() before the fix; a timeout guards the test.
    let mut child = gpsym()
        .arg("analyze")
        .arg(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let t0 = std::time::Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if t0.elapsed().as_secs() > 120 {
            child.kill().expect("kill");
            panic!("gpsym analyze hangs on a FIFO named x.ply");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let o = child.wait_with_output().expect("output");
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("skipping") && e.contains("x.ply") && e.contains("FIFO"),
        "{e}"
    );
    assert!(stdout(&o).contains("category 5"));
}

#[test]
fn fifo_given_as_input_path_gets_a_clear_message_not_not_a_directory() {
    let dir = TempDir::new().expect("tempdir");
    let fifo = dir.path().join("in.ply");
    mkfifo(&fifo);
    let err = scan_meshes(std::slice::from_ref(&fifo)).expect_err("a FIFO");
    let text = err.to_string();
    assert!(text.contains("a FIFO") && text.contains("in.ply"), "{text}");
    assert!(!text.contains("Not a directory"), "{text}");
    let err = Mesh::load(&fifo).expect_err("a FIFO is not opened");
    assert!(err.to_string().contains("not a regular file"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// 3. validate never passes falsely.

#[test]
fn validate_cube_on_200_samples_is_refused_as_too_coarse() {
    let o = run(gpsym()
        .args(["validate", "--samples", "200"])
        .arg(asset("cube.ply")));
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(e.contains("too coarse") && e.contains("--samples"), "{e}");
}

#[test]
fn validate_exit_code_follows_valid_missed_symmetries_fail() {
    let dir = TempDir::new().expect("tempdir");
    let json = dir.path().join("v.json");
    let o = run(gpsym()
        .args(["validate", "--samples", "200", "--allow-coarse", "--json"])
        .arg(&json)
        .arg(asset("cube.ply")));
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&json).expect("json")).expect("JSON");
    let r = &v[0];
    assert_eq!(r["valid"], false, "{r}");
    assert!(
        !r["missed_symmetries"]
            .as_array()
            .expect("missed")
            .is_empty()
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "invalid must exit 1: {}",
        stdout(&o)
    );
    assert!(
        stdout(&o).contains("0 of 1 objects valid"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn validate_bowl_adds_on_100_samples_is_refused_as_too_coarse() {
    let bowl = crate::common::ycbv_models().join("024_bowl");
    assert!(bowl.exists(), "{} missing", bowl.display());
    let o = run(gpsym()
        .args(["validate", "--metric", "adds", "--samples", "100"])
        .arg(&bowl));
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(stderr(&o).contains("too coarse"), "{}", stderr(&o));
}

// ---------------------------------------------------------------------------------------------
// 4. models_info id collisions.

#[test]
fn models_info_id_collision_is_an_error_naming_both_files() {
    let dir = TempDir::new().expect("tempdir");
    let a = write(dir.path(), "a/obj_000001.ply", &cube_ply());
    let b = write(dir.path(), "b/obj_000001.ply", &cube_ply());
    let out = dir.path().join("models_info.json");
    let o = run(gpsym()
        .args(["analyze", "--models-info"])
        .arg(&out)
        .arg(dir.path()));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains(&*a.to_string_lossy()) && e.contains(&*b.to_string_lossy()),
        "{e}"
    );
    assert!(e.contains("object id 1"), "{e}");
    assert!(
        !out.exists(),
        "a models_info.json missing an object was written"
    );
}

#[test]
fn models_info_position_id_colliding_with_an_obj_number_is_an_error() {
    let dir = TempDir::new().expect("tempdir");
    // Sorted: a/obj_000002.ply (id 2), b/cube.ply (position 2 → id 2).
    write(dir.path(), "a/obj_000002.ply", &cube_ply());
    write(dir.path(), "b/cube.ply", &cube_ply());
    let o = run(gpsym()
        .args(["analyze", "--models-info"])
        .arg(dir.path().join("mi.json"))
        .arg(dir.path()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("object id 2"), "{}", stderr(&o));
}

#[test]
fn models_info_write_error_names_the_path_once() {
    let dir = TempDir::new().expect("tempdir");
    let file = write(dir.path(), "plain", "x");
    let target = file.join("mi.json");
    let o = run(gpsym()
        .args(["analyze", "--models-info"])
        .arg(&target)
        .arg(asset("cube.ply")));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.matches(&*target.to_string_lossy()).count(), 1, "{e}");
}

// ---------------------------------------------------------------------------------------------
// 5. Crashes and unbounded work.

#[test]
fn closed_stdout_exits_quietly_without_a_panic() {
    let dir = TempDir::new().expect("tempdir");
    for name in ["cube.ply", "cone.ply", "square_pyramid.ply"] {
        fs::copy(asset(name), dir.path().join(name)).expect("copy");
    }
    let mut child = gpsym()
        .arg("analyze")
        .arg(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // The reader goes away before gpsym writes anything (`| head -0`).
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("output");
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(o.status.code(), Some(0), "{e}");
}

#[test]
fn huge_sample_count_is_an_error_giving_the_limit_not_an_abort() {
    let o = run(gpsym()
        .args(["validate", "--samples", "10000000000"])
        .arg(asset("cube.ply")));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("50000000") && e.contains("GB"), "{e}");
}

#[test]
fn size_arguments_are_bounded_with_the_limit_and_why() {
    for (args, limit) in [
        (vec!["--threads", "1000000", "analyze"], "0..=256"),
        (vec!["analyze", "--max-order", "100000"], "2..=120"),
        (vec!["analyze", "--rho", "0"], "1..=120"),
        (vec!["validate", "--neighbours", "100000"], "1..=64"),
        (vec!["bench", "--repeat", "0"], "1..=1000"),
    ] {
        let o = run(gpsym().args(&args).arg(asset("cube.ply")));
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = stderr(&o);
        assert!(e.contains(limit), "{args:?}: {e}");
    }
    let err = analyze(
        &shapes::cuboid(25.0, 25.0, 25.0, 2),
        &AnalysisOptions {
            max_order: 100_000,
            ..AnalysisOptions::default()
        },
    )
    .expect_err("library bound");
    assert!(err.to_string().contains("120"), "{err}");
}

#[test]
fn coordinates_near_1e155_are_rejected_not_an_infinite_diameter() {
    let dir = TempDir::new().expect("tempdir");
    // The unit cube's PLY with every vertex line's coordinates times 1e155 (no such Mesh can
    // be built in memory: its constructors refuse it).
    let huge: String = shapes::cuboid(1.0, 1.0, 1.0, 1)
        .to_ply_ascii()
        .lines()
        .map(|line| {
            let coords: Option<Vec<f64>> = line.split(' ').map(|w| w.parse().ok()).collect();
            match coords {
                Some(c) if c.len() == 3 => {
                    format!("{:e} {:e} {:e}\n", c[0] * 1e155, c[1] * 1e155, c[2] * 1e155)
                }
                _ => format!("{line}\n"),
            }
        })
        .collect();
    let p = write(dir.path(), "huge.ply", &huge);
    let err = Mesh::load(&p).expect_err("overflowing extent");
    let text = err.to_string();
    assert!(
        text.contains("huge.ply") && text.contains("1e100"),
        "{text}"
    );
    let o = run(gpsym().arg("analyze").arg(&p));
    assert_eq!(o.status.code(), Some(2));
}

// ---------------------------------------------------------------------------------------------
// 6. Batches survive a bad file.

fn batch_dir() -> TempDir {
    let dir = TempDir::new().expect("tempdir");
    fs::copy(asset("cube.ply"), dir.path().join("a_cube.ply")).expect("copy");
    write(
        dir.path(),
        "b_broken.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\n",
    );
    fs::copy(asset("cone.ply"), dir.path().join("c_cone.ply")).expect("copy");
    dir
}

#[test]
fn one_bad_file_does_not_end_the_batch() {
    let dir = batch_dir();
    let json = dir.path().join("out/report.json");
    let o = run(gpsym()
        .args(["analyze", "--json"])
        .arg(&json)
        .arg(dir.path()));
    assert_eq!(o.status.code(), Some(2), "failures exit 2 at the end");
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&json).expect("json")).expect("JSON");
    let entries = v.as_array().expect("array");
    assert_eq!(entries.len(), 3);
    assert_eq!(entries[0]["category"], 5);
    assert!(
        entries[1]["error"]
            .as_str()
            .expect("error entry")
            .contains("b_broken.ply")
    );
    assert_eq!(entries[2]["category"], 1);
    let out = stdout(&o);
    assert!(out.contains("b_broken.ply: ERROR"), "{out}");
    assert!(out.contains("category 1"), "{out}");
    assert!(
        stderr(&o).contains("1 of 3 inputs failed"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn fail_fast_keeps_the_old_stop_at_the_first_error() {
    let dir = batch_dir();
    let json = dir.path().join("report.json");
    let o = run(gpsym()
        .args(["analyze", "--fail-fast", "--json"])
        .arg(&json)
        .arg(dir.path()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("b_broken.ply"), "{}", stderr(&o));
    assert!(!json.exists());
}

#[test]
fn validate_batch_reports_the_bad_file_and_validates_the_rest() {
    let dir = batch_dir();
    let json = dir.path().join("v.json");
    let o = run(gpsym()
        .args(["validate", "--samples", "20000", "--json"])
        .arg(&json)
        .arg(dir.path()));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&json).expect("json")).expect("JSON");
    let entries = v.as_array().expect("array");
    assert_eq!(entries.len(), 3);
    assert!(entries[0]["valid"].is_boolean());
    assert!(entries[1]["error"].is_string());
    assert!(entries[2]["valid"].is_boolean());
    assert!(stdout(&o).contains("ERROR"));
}

// ---------------------------------------------------------------------------------------------
// 7. --max-order below the object's orders.

#[test]
fn max_order_below_the_cubes_orders_is_refused_not_a_smaller_group() {
    let cube = shapes::cuboid(25.0, 25.0, 25.0, 8);
    for max_order in [2, 3] {
        let err = analyze(
            &cube,
            &AnalysisOptions {
                max_order,
                ..AnalysisOptions::default()
            },
        )
        .expect_err("a cut group");
        let text = err.to_string();
        assert!(text.contains("raise --max-order"), "{text}");
        assert!(
            text.contains("order 3") || text.contains("order 4"),
            "{text}"
        );
    }
    // At its own orders the cube is the full octahedral group.
    let a = analyze(
        &cube,
        &AnalysisOptions {
            max_order: 4,
            ..AnalysisOptions::default()
        },
    )
    .expect("analysis");
    assert_eq!(a.group.len(), 24);
}

// ---------------------------------------------------------------------------------------------
// 8. Smaller items.

#[test]
fn validate_with_a_bad_png_path_still_writes_the_json() {
    let dir = TempDir::new().expect("tempdir");
    let file = write(dir.path(), "plain", "x");
    let json = dir.path().join("v.json");
    let o = run(gpsym()
        .args(["validate", "--samples", "20000", "--json"])
        .arg(&json)
        .arg("--png")
        .arg(file.join("fig.png"))
        .arg(asset("square_pyramid.ply")));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(json.exists(), "the JSON was not written");
    assert!(
        stderr(&o).contains("is a file, not a directory"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn png_at_an_existing_file_with_several_objects_says_a_directory_is_needed() {
    let dir = TempDir::new().expect("tempdir");
    let file = write(dir.path(), "fig.png", "not a directory");
    let json = dir.path().join("v.json");
    let o = run(gpsym()
        .args(["validate", "--samples", "20000", "--json"])
        .arg(&json)
        .arg("--png")
        .arg(&file)
        .arg(asset("square_pyramid.ply"))
        .arg(asset("cone.ply")));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("into a directory") && e.contains("existing file"),
        "{e}"
    );
    assert!(json.exists());
    assert_eq!(fs::read_to_string(&file).expect("file"), "not a directory");
}

#[test]
fn obj_face_index_error_quotes_the_files_own_index() {
    let dir = TempDir::new().expect("tempdir");
    let p = write(
        dir.path(),
        "bad.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999\n",
    );
    let err = Mesh::load(&p).expect_err("out of range");
    let text = err.to_string();
    assert!(
        text.contains("line 4: face 1 refers to vertex 99999, but there are only 3 vertices"),
        "{text}"
    );
}
