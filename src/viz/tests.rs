//! The viz module on a small pyramid: entity paths in a memory sink, and an `.rrd` file.

use std::collections::BTreeSet;

use nalgebra::UnitQuaternion;

use super::*;
use crate::gp::GroupedPrimitives;
use crate::landscape::{sweep, validate_landscape, ReportMeta, ValidateOptions};
use crate::metric::amgpd_batch;
use crate::so3::{covering_radius_deg, super_fibonacci, Neighbours};
use crate::symmetry::{analyze, AnalysisOptions, SymmetryAnalysis};

struct Fixture {
    mesh: Mesh,
    analysis: SymmetryAnalysis,
    gp: GroupedPrimitives,
    landscape: Landscape,
    report: ValidateReport,
    sweeps: Vec<(String, Vec<(f64, f64)>)>,
}

impl Fixture {
    fn new() -> Fixture {
        let mesh = crate::mesh::shapes::pyramid(4, 50.0, 70.0);
        let analysis = analyze(&mesh, &AnalysisOptions::default()).expect("analysis");
        let gp = GroupedPrimitives::build(&mesh, &analysis, &Default::default());
        let center = analysis.set.center;
        let distance = |r: &[UnitQuaternion<f64>]| amgpd_batch(&gp, &center, r);
        let samples = super_fibonacci(2000);
        let nb = Neighbours::build(&samples, 12);
        let cov = covering_radius_deg(&samples, 5_000, 1);
        let landscape = Landscape::evaluate(samples, distance);
        let meta = ReportMeta {
            source: "pyramid4".into(),
            category: analysis.category.number(),
            metric: "AGPD".into(),
            covering_radius_deg: cov,
        };
        let report = validate_landscape(
            &landscape,
            &nb,
            distance,
            &analysis.set,
            &meta,
            &ValidateOptions::default(),
        )
        .expect("validate");
        let sweeps = analysis
            .axes
            .iter()
            .enumerate()
            .map(|(k, a)| (format!("axis {k} AGPD"), sweep(&a.axis, 72, distance)))
            .collect();
        Fixture {
            mesh,
            analysis,
            gp,
            landscape,
            report,
            sweeps,
        }
    }

    fn input(&self) -> VizInput<'_> {
        VizInput {
            name: "pyramid4",
            mesh: &self.mesh,
            diameter: self.analysis.diameter,
            axes: &self.analysis.axes,
            gp: &self.gp,
            landscape: &self.landscape,
            report: &self.report,
            sweeps: &self.sweeps,
        }
    }
}

/// Entity paths (without the leading `/`) of every chunk in `msgs`.
fn entity_paths(msgs: &[rerun::log::LogMsg]) -> BTreeSet<String> {
    msgs.iter()
        .filter_map(|m| match m {
            rerun::log::LogMsg::ArrowMsg(_, arrow) => Some(
                rerun::log::Chunk::from_arrow_msg(arrow)
                    .expect("chunk")
                    .entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_string(),
            ),
            _ => None,
        })
        .collect()
}

#[test]
fn logs_expected_entities_to_memory() {
    let f = Fixture::new();
    assert!(!f.analysis.axes.is_empty(), "pyramid has a C4 axis");
    assert!(f.gp.groups.len() >= 2);
    let (rec, storage) = RecordingStreamBuilder::new("gpsym")
        .memory()
        .expect("memory sink");
    log_validation(&rec, &f.input()).expect("log");
    rec.flush_blocking().expect("flush");
    let paths = entity_paths(&storage.take());
    for want in [
        "object/mesh",
        "object/axes",
        "object/gp/0",
        "object/gp/1",
        "landscape/samples",
        "landscape/minima",
        "landscape/ball",
        "report",
        "sweeps/axis_0_AGPD",
    ] {
        assert!(paths.contains(want), "missing {want} in {paths:?}");
    }
    assert!(paths.iter().any(|p| p.starts_with("sweeps/")));
}

#[test]
fn subsample_caps_points() {
    assert_eq!(subsample(10, 50), (0..10).collect::<Vec<_>>());
    let s = subsample(120_001, MAX_LANDSCAPE_POINTS);
    assert!(s.len() <= MAX_LANDSCAPE_POINTS && s.len() > MAX_LANDSCAPE_POINTS / 2);
    assert_eq!(s[0], 0);
}

#[test]
fn labels_and_urls() {
    assert_eq!(sanitize("axis 0 AGPD"), "axis_0_AGPD");
    assert_eq!(sanitize("  ///  "), "sweep");
    assert_eq!(connect_url(None), rerun::DEFAULT_CONNECT_URL);
    assert_eq!(
        connect_url(Some("10.0.0.2:9000")),
        "rerun+http://10.0.0.2:9000/proxy"
    );
    assert_eq!(
        connect_url(Some("viewer")),
        "rerun+http://viewer:9876/proxy"
    );
    assert_eq!(
        connect_url(Some("rerun+http://h:1/proxy")),
        "rerun+http://h:1/proxy"
    );
}

#[test]
fn saves_rrd_atomically() {
    let f = Fixture::new();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("out.rrd");
    save_validation(&path, &f.input()).expect("save");
    let bytes = std::fs::read(&path).expect("read rrd");
    assert!(bytes.len() > 1000, "rrd has {} bytes", bytes.len());
    assert_eq!(&bytes[..4], b"RRF2", "rrd magic");
    assert!(
        !path.with_extension("rrd.tmp").exists(),
        "temporary file left"
    );
}

#[test]
fn save_into_missing_directory_fails_cleanly() {
    let f = Fixture::new();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("no/such/dir/out.rrd");
    match save_validation(&path, &f.input()) {
        Err(Error::Write { path: p, .. }) => assert_eq!(p, path),
        other => panic!("expected Error::Write, got {other:?}"),
    }
}

#[test]
fn connect_without_viewer_fails() {
    let f = Fixture::new();
    // Port 1 on localhost: nothing listens there, so the gRPC flush must fail, not hang.
    let t0 = std::time::Instant::now();
    match connect_validation(&f.input(), Some("127.0.0.1:1")) {
        Err(Error::Write { path, message }) => {
            assert_eq!(path, PathBuf::from("rerun+http://127.0.0.1:1/proxy"));
            assert!(message.contains("flush"), "{message}");
        }
        other => panic!("expected Error::Write, got {other:?}"),
    }
    assert!(t0.elapsed() < Duration::from_secs(60));
}
