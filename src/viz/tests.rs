//! The viz module on toy objects: what reaches a memory sink (entity paths, point counts,
//! minima colours and labels, the blueprint), and `.rrd` files written atomically.

use std::collections::BTreeSet;

use rerun::components::{Color, Position3D, Text};
use rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint;
use rerun::external::re_sdk_types::blueprint::components::{ViewClass, ViewOrigin};
use rerun::log::{Chunk, LogMsg};
use rerun::{ComponentIdentifier, StoreKind};

use super::*;
use crate::report::{ReportOptions, analyze_mesh};
use crate::validate::{LossKind, ValidationOptions, sweeps, validate_object};

const SAMPLES: usize = 4000;

struct Fixture {
    analysed: Analysed,
    validation: Validation,
    sweeps: Vec<(String, Vec<(f64, f64)>)>,
}

impl Fixture {
    fn new(mesh: Mesh, loss: LossKind) -> Fixture {
        let analysed = analyze_mesh(mesh, &ReportOptions::default(), 0.0).expect("analysis");
        let opts = ValidationOptions {
            samples: SAMPLES,
            ..ValidationOptions::default()
        };
        let validation = validate_object(&analysed, loss, &opts).expect("validation");
        let sweeps = sweeps(&analysed, 72, 300);
        Fixture {
            analysed,
            validation,
            sweeps,
        }
    }

    fn pyramid() -> Fixture {
        Fixture::new(crate::mesh::shapes::pyramid(4, 50.0, 70.0), LossKind::Amgpd)
    }

    fn input<'a>(&'a self, name: &'a str) -> VizInput<'a> {
        VizInput::from_analysed(name, &self.analysed)
            .with_validation(&self.validation, &self.sweeps)
    }
}

/// The messages of a memory recording: data chunks and blueprint chunks, plus whether a
/// blueprint activation was sent.
struct Logged {
    data: Vec<Chunk>,
    blueprint: Vec<Chunk>,
    activated: bool,
}

fn decode(msgs: Vec<LogMsg>) -> Logged {
    let mut out = Logged {
        data: Vec::new(),
        blueprint: Vec::new(),
        activated: false,
    };
    for m in msgs {
        match m {
            LogMsg::ArrowMsg(store, arrow) => {
                let chunk = Chunk::from_arrow_msg(&arrow).expect("chunk");
                match store.kind() {
                    StoreKind::Blueprint => out.blueprint.push(chunk),
                    StoreKind::Recording => out.data.push(chunk),
                }
            }
            LogMsg::BlueprintActivationCommand(_) => out.activated = true,
            LogMsg::SetStoreInfo(_) => {}
        }
    }
    out
}

fn record(inputs: &[VizInput]) -> (Logged, Vec<String>) {
    let (mut rec, storage) = Recorder::memory().expect("memory recorder");
    for i in inputs {
        rec.log(i).expect("log");
    }
    let roots = rec.object_roots().iter().map(|s| s.to_string()).collect();
    rec.finish().expect("finish");
    (decode(storage.take()), roots)
}

fn path_of(c: &Chunk) -> String {
    c.entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_string()
}

fn entity_paths(chunks: &[Chunk]) -> BTreeSet<String> {
    chunks.iter().map(path_of).collect()
}

/// Every value of component `id` logged at `entity`.
fn values<C: rerun::Component + Clone>(
    chunks: &[Chunk],
    entity: &str,
    id: ComponentIdentifier,
) -> Vec<C> {
    chunks
        .iter()
        .filter(|c| path_of(c) == entity)
        .flat_map(|c| {
            c.iter_component::<C>(id)
                .flat_map(|batch| batch.as_slice().to_vec())
                .collect::<Vec<_>>()
        })
        .collect()
}

fn pos_id() -> ComponentIdentifier {
    Points3D::descriptor_positions().component
}
fn color_id() -> ComponentIdentifier {
    Points3D::descriptor_colors().component
}
fn label_id() -> ComponentIdentifier {
    Points3D::descriptor_labels().component
}

#[test]
fn logs_object_subtree_with_every_layer() {
    let f = Fixture::pyramid();
    assert!(
        !f.analysed.symmetry.axes.is_empty(),
        "pyramid has a C4 axis"
    );
    assert!(f.analysed.report.gp.groups.len() >= 2);
    let (logged, roots) = record(&[f.input("square pyramid")]);
    assert_eq!(roots, ["objects/square_pyramid"]);
    let paths = entity_paths(&logged.data);
    for want in [
        "object/mesh",
        "object/axes",
        "object/gp/0",
        "object/gp/1",
        "landscape/samples",
        "landscape/minima",
        "landscape/expected",
        "landscape/ball",
        "report",
    ] {
        let p = format!("objects/square_pyramid/{want}");
        assert!(paths.contains(&p), "missing {p} in {paths:?}");
    }
    let sweeps: Vec<&String> = paths
        .iter()
        .filter(|p| p.starts_with("objects/square_pyramid/sweeps/"))
        .collect();
    assert_eq!(sweeps.len(), f.sweeps.len(), "{sweeps:?}");
    assert!(
        paths
            .iter()
            .filter(|p| !p.starts_with("__")) // rerun's own, e.g. __properties
            .all(|p| p.starts_with("objects/square_pyramid/")),
        "stray entity in {paths:?}"
    );
}

#[test]
fn landscape_points_are_every_sample_in_the_ball_with_viridis_colours() {
    let f = Fixture::pyramid();
    let (logged, _) = record(&[f.input("p")]);
    let pos: Vec<Position3D> = values(&logged.data, "objects/p/landscape/samples", pos_id());
    assert_eq!(pos.len(), SAMPLES, "every sample below the cap is logged");
    let max_norm = pos
        .iter()
        .map(|p| (p.x() * p.x() + p.y() * p.y() + p.z() * p.z()).sqrt())
        .fold(0.0f32, f32::max);
    assert!(
        max_norm <= std::f32::consts::PI + 1e-4,
        "|v| = {max_norm} > π"
    );
    let colors: Vec<Color> = values(&logged.data, "objects/p/landscape/samples", color_id());
    assert_eq!(colors.len(), SAMPLES);
    // The smallest value gets viridis(0), the largest viridis(1).
    let land = &f.validation.landscape;
    let (imin, imax) = (0..land.len()).fold((0, 0), |(a, b), i| {
        (
            if land.values[i] < land.values[a] {
                i
            } else {
                a
            },
            if land.values[i] > land.values[b] {
                i
            } else {
                b
            },
        )
    });
    let v0 = crate::plot::viridis(0.0);
    let v1 = crate::plot::viridis(1.0);
    assert_eq!(colors[imin], Color::from_rgb(v0.0, v0.1, v0.2));
    assert_eq!(colors[imax], Color::from_rgb(v1.0, v1.1, v1.2));
}

#[test]
fn landscape_is_capped_at_max_points() {
    assert_eq!(subsample(10, 50), (0..10).collect::<Vec<_>>());
    let s = subsample(120_001, MAX_LANDSCAPE_POINTS);
    assert!(s.len() <= MAX_LANDSCAPE_POINTS && s.len() > MAX_LANDSCAPE_POINTS / 2);
    assert_eq!(s[0], 0);
    assert!(subsample(5, 0).is_empty());
}

#[test]
fn minima_are_green_when_correct_and_red_when_not() {
    let f = Fixture::pyramid();
    let report = &f.validation.report;
    assert!(report.valid, "MGPD on the pyramid is valid: {report:?}");
    let expected_points = minima_points(&report.minima).len();
    assert!(expected_points >= report.point_minima);

    let (logged, _) = record(&[f.input("p")]);
    let colors: Vec<Color> = values(&logged.data, "objects/p/landscape/minima", color_id());
    let labels: Vec<Text> = values(&logged.data, "objects/p/landscape/minima", label_id());
    assert_eq!(colors.len(), expected_points);
    assert_eq!(labels.len(), expected_points);
    assert!(
        colors.iter().all(|c| *c == rgb(CORRECT_COLOR)),
        "{colors:?}"
    );
    assert!(
        labels
            .iter()
            .all(|l| l.as_str().starts_with("correct point"))
    );

    // The same report with its deepest minimum declared incorrect: exactly its points turn red.
    let mut forged = report.clone();
    forged.minima[0].correct = false;
    forged.minima[0].distance_to_symmetry_deg = 45.0;
    let red_expected = minima_points(&forged.minima[..1]).len();
    let mut input = f.input("p");
    if let Some(v) = input.validation.as_mut() {
        v.report = &forged;
    }
    let (logged, _) = record(&[input]);
    let colors: Vec<Color> = values(&logged.data, "objects/p/landscape/minima", color_id());
    let labels: Vec<Text> = values(&logged.data, "objects/p/landscape/minima", label_id());
    let red = colors
        .iter()
        .filter(|c| **c == rgb(INCORRECT_COLOR))
        .count();
    let green = colors.iter().filter(|c| **c == rgb(CORRECT_COLOR)).count();
    assert_eq!(red, red_expected);
    assert_eq!(green, expected_points - red_expected);
    for (c, l) in colors.iter().zip(&labels) {
        assert_eq!(
            *c == rgb(INCORRECT_COLOR),
            l.as_str().starts_with("INCORRECT"),
            "{l:?}"
        );
    }
    assert!(labels.iter().any(|l| l.as_str().contains("45.0° off S(O)")));
}

#[test]
fn continuous_symmetry_minima_are_drawn_as_circles() {
    let f = Fixture::new(
        crate::mesh::shapes::pyramid(96, 50.0, 100.0),
        LossKind::Amgpd,
    );
    assert!(
        f.validation
            .report
            .minima
            .iter()
            .any(|m| m.kind == MinimumKind::Circle),
        "the cone's minimum is a circle"
    );
    let (logged, _) = record(&[f.input("cone")]);
    let paths = entity_paths(&logged.data);
    assert!(
        paths.contains("objects/cone/landscape/minima_circles"),
        "{paths:?}"
    );
    let labels: Vec<Text> = values(
        &logged.data,
        "objects/cone/object/axes",
        Arrows3D::descriptor_labels().component,
    );
    assert!(
        labels.iter().any(|l| l.as_str().starts_with("C∞")),
        "{labels:?}"
    );
}

#[test]
fn axes_are_labelled_with_their_order() {
    let f = Fixture::pyramid();
    let (logged, _) = record(&[f.input("p")]);
    let labels: Vec<Text> = values(
        &logged.data,
        "objects/p/object/axes",
        Arrows3D::descriptor_labels().component,
    );
    assert_eq!(labels.len(), f.analysed.symmetry.axes.len());
    assert!(labels.iter().any(|l| l.as_str() == "C4"), "{labels:?}");
}

#[test]
fn mesh_is_centred_on_the_rotation_centre() {
    let offset = Vector3::new(100.0, -40.0, 7.0);
    let mesh = crate::mesh::shapes::pyramid(4, 50.0, 70.0)
        .transformed(&nalgebra::Isometry3::translation(
            offset.x, offset.y, offset.z,
        ))
        .unwrap();
    let f = Fixture::new(mesh, LossKind::Amgpd);
    let (logged, _) = record(&[f.input("p")]);
    let pos: Vec<Position3D> = values(
        &logged.data,
        "objects/p/object/mesh",
        Mesh3D::descriptor_vertex_positions().component,
    );
    assert_eq!(pos.len(), f.analysed.mesh.vertices().len());
    let c = f.validation.center;
    for (p, v) in pos.iter().zip(f.analysed.mesh.vertices()) {
        let d = v - c;
        assert!((p.x() as f64 - d.x).abs() < 1e-3 && (p.y() as f64 - d.y).abs() < 1e-3);
    }
    let gp0: Vec<Position3D> = values(&logged.data, "objects/p/object/gp/0", pos_id());
    assert_eq!(gp0.len(), 1);
    let g = f.analysed.report.gp.groups[0][0] - c;
    assert!((gp0[0].z() as f64 - g.z).abs() < 1e-3);
}

#[test]
fn sweeps_are_scalars_on_the_angle_timeline() {
    let f = Fixture::pyramid();
    let (logged, _) = record(&[f.input("p")]);
    let id = Scalars::descriptor_scalars().component;
    let chunks: Vec<&Chunk> = logged
        .data
        .iter()
        .filter(|c| path_of(c).starts_with("objects/p/sweeps/"))
        .filter(|c| c.components().get_array(id).is_some())
        .collect();
    assert_eq!(chunks.len(), f.sweeps.len());
    for c in chunks {
        assert_eq!(c.num_rows(), 73, "0…360° in 5° steps");
        assert!(c.timelines().keys().any(|t| t.as_str() == SWEEP_TIMELINE));
    }
}

#[test]
fn blueprint_has_one_tab_per_object_with_its_views() {
    let a = Fixture::pyramid();
    let b = Fixture::new(
        crate::mesh::shapes::cuboid(25.0, 25.0, 25.0, 4),
        LossKind::Amgpd,
    );
    let (logged, roots) = record(&[a.input("obj"), b.input("obj")]);
    assert_eq!(
        roots,
        ["objects/obj", "objects/obj_2"],
        "repeated names get a suffix"
    );
    assert!(logged.activated, "blueprint activation sent");
    let mut views = BTreeSet::new();
    for c in &logged.blueprint {
        let classes: Vec<ViewClass> = values(
            std::slice::from_ref(c),
            &path_of(c),
            ViewBlueprint::descriptor_class_identifier().component,
        );
        let origins: Vec<ViewOrigin> = values(
            std::slice::from_ref(c),
            &path_of(c),
            ViewBlueprint::descriptor_space_origin().component,
        );
        for (cl, o) in classes.iter().zip(&origins) {
            views.insert((cl.0.as_str().to_string(), o.0.as_str().to_string()));
        }
    }
    for root in ["objects/obj", "objects/obj_2"] {
        for (class, sub) in [
            ("3D", "object"),
            ("3D", "landscape"),
            ("TimeSeries", "sweeps"),
            ("TextDocument", "report"),
        ] {
            let want = (class.to_string(), format!("/{root}/{sub}"));
            assert!(views.contains(&want), "missing view {want:?} in {views:?}");
        }
    }
    assert_eq!(views.len(), 8, "{views:?}");
}

#[test]
fn analysis_only_objects_get_no_landscape() {
    let f = Fixture::pyramid();
    let (logged, _) = record(&[VizInput::from_analysed("p", &f.analysed)]);
    let paths = entity_paths(&logged.data);
    assert!(paths.contains("objects/p/object/mesh"));
    assert!(
        !paths
            .iter()
            .any(|p| p.contains("landscape") || p.contains("sweeps"))
    );
}

#[test]
fn saves_rrd_atomically_creating_the_directory() {
    let f = Fixture::pyramid();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("sub").join("out.rrd");
    save_validation(&path, &[f.input("p")]).expect("save");
    let bytes = std::fs::read(&path).expect("read rrd");
    assert!(bytes.len() > 10_000, "rrd has {} bytes", bytes.len());
    assert_eq!(&bytes[..4], b"RRF2", "rrd magic");
    let left: Vec<_> = std::fs::read_dir(dir.path().join("sub"))
        .expect("read dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(
        left,
        [std::ffi::OsString::from("out.rrd")],
        "temporary file left"
    );
}

#[test]
fn save_below_a_file_fails_cleanly() {
    let f = Fixture::pyramid();
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("file"), b"x").expect("write");
    let path = dir.path().join("file/sub/out.rrd");
    match save_validation(&path, &[f.input("p")]) {
        Err(Error::Write { path: p, message }) => {
            assert_eq!(p, path);
            assert!(message.contains("directory"), "{message}");
        }
        other => panic!("expected Error::Write, got {other:?}"),
    }
}

#[test]
fn dropped_recorder_leaves_no_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("out.rrd");
    let r = Recorder::save(&path).expect("open");
    drop(r);
    let left = std::fs::read_dir(dir.path()).expect("read dir").count();
    assert_eq!(left, 0);
}

#[test]
fn names_and_urls() {
    assert_eq!(entity_name("axis 0 AGPD"), "axis_0_AGPD");
    assert_eq!(entity_name("  ///  "), "object");
    assert_eq!(object_root("obj_000001"), "objects/obj_000001");
    assert_eq!(connect_url(None), rerun::DEFAULT_CONNECT_URL);
    assert_eq!(
        connect_url(Some("rerun+http://h:1/proxy")),
        "rerun+http://h:1/proxy"
    );
}

#[test]
fn connect_without_viewer_fails() {
    let f = Fixture::pyramid();
    // Port 1 on localhost: nothing listens there, so the flush must fail, not hang.
    let t0 = std::time::Instant::now();
    match connect_validation(&[f.input("p")], Some("127.0.0.1:1")) {
        Err(Error::Write { path, message }) => {
            assert_eq!(path, PathBuf::from("rerun+http://127.0.0.1:1/proxy"));
            assert!(message.contains("flush"), "{message}");
        }
        other => panic!("expected Error::Write, got {other:?}"),
    }
    assert!(t0.elapsed() < Duration::from_secs(60));
}

#[test]
fn rejected_constructions_are_logged_under_rejected_with_their_own_view() {
    let f = Fixture::pyramid();
    // The object's own validation stands in for a rejected one: only the layout is tested.
    let rejected = [VizValidation::of(&f.validation, &[])];
    let (logged, roots) = record(&[f.input("p").with_rejected(&rejected)]);
    let metric = f.validation.report.metric.to_lowercase();
    let sub = format!("objects/p/rejected/{metric}");
    assert_eq!(rejected_root(&roots[0], &f.validation.report.metric), sub);
    let paths = entity_paths(&logged.data);
    for p in ["landscape/samples", "landscape/minima", "report"] {
        assert!(
            paths.contains(&format!("{sub}/{p}")),
            "{sub}/{p} in {paths:?}"
        );
    }
    // The certified landscape is still where it was.
    assert!(paths.contains("objects/p/landscape/samples"));
    let origins: BTreeSet<String> = logged
        .blueprint
        .iter()
        .flat_map(|c| {
            values::<ViewOrigin>(
                std::slice::from_ref(c),
                &path_of(c),
                ViewBlueprint::descriptor_space_origin().component,
            )
        })
        .map(|o| o.0.as_str().to_string())
        .collect();
    assert!(
        origins.contains(&format!("/{sub}/landscape")),
        "{origins:?}"
    );
    assert!(origins.contains(&format!("/{sub}/report")), "{origins:?}");
}
