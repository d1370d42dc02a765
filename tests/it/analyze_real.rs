//! The symmetry analysis on the real datasets in ../shared (T-LESS against BOP's annotations,
//! YCB-V against the geometric expectations of the issue).

use crate::common;

use gpsym::bop::{ModelsInfo, compare};
use gpsym::mesh::find_meshes;
use gpsym::report::{Analysed, ReportOptions, analyze_file, analyze_mesh};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::OnceLock;

fn analyze_dir(dir: &std::path::Path) -> Vec<Analysed> {
    analyze_dir_with(dir, &ReportOptions::default())
}

fn analyze_dir_with(dir: &std::path::Path, opts: &ReportOptions) -> Vec<Analysed> {
    let files: Vec<PathBuf> = find_meshes(dir).expect("meshes");
    files
        .par_iter()
        .map(|f| analyze_file(f, opts).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

/// YCB-V's scanned meshes, in metres, with the explicit 1.5 mm tolerance their scan deviations
/// need (`--unit m --abs-tolerance-mm 1.5`; docs/ycbv.md).
fn ycbv_scan_options() -> ReportOptions {
    ReportOptions {
        unit: Some(gpsym::report::Unit::M),
        analysis: gpsym::symmetry::AnalysisOptions {
            abs_floor_mm: Some(1.5),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The 30 T-LESS models analysed with the default options, once for the tests of this module
/// that read them (the BOP comparison and the ES6D-style GPs).
fn tless_analysed() -> &'static [Analysed] {
    static ANALYSED: OnceLock<Vec<Analysed>> = OnceLock::new();
    ANALYSED.get_or_init(|| analyze_dir(&common::tless_models()))
}

#[test]
fn tless_all_30_agree_with_bop_models_info() {
    let dir = common::tless_models();
    let results = tless_analysed();
    assert_eq!(results.len(), 30);
    let found = ModelsInfo::from_reports(
        &results
            .iter()
            .map(|r| (r.report.clone(), r.mesh.bounding_box()))
            .collect::<Vec<_>>(),
    )
    .expect("distinct object ids");
    let reference = ModelsInfo::load(&dir.join("models_info.json")).expect("models_info");
    let rows = compare(&found, &reference);
    assert_eq!(rows.len(), 30);
    let bad: Vec<_> = rows.iter().filter(|r| !r.agrees).collect();
    assert!(bad.is_empty(), "disagreements: {bad:#?}");
    // obj 27: one 4-fold axis along z, MGPD with 4 auxiliary points.
    let r27 = results
        .iter()
        .find(|r| r.report.source.ends_with("obj_000027.ply"))
        .expect("obj 27");
    assert_eq!(r27.report.category, 2);
    assert_eq!(r27.report.symmetries[0].order, Some(4));
    assert_eq!(
        r27.report
            .gp
            .groups
            .iter()
            .map(|g| g.len())
            .collect::<Vec<_>>(),
        vec![1, 1, 4]
    );
    // obj 25: the axis is a z-parallel line through x ≈ −7 mm (BOP: t = (−14, 0, 0)).
    let r25 = results
        .iter()
        .find(|r| r.report.source.ends_with("obj_000025.ply"))
        .expect("obj 25");
    let x = r25.report.symmetries[0].point[0];
    assert!((x + 7.0).abs() < 1.0, "obj 25 axis passes x = {x}");
}

#[test]
fn ycbv_required_categories() {
    let results = analyze_dir_with(&common::ycbv_models(), &ycbv_scan_options());
    assert_eq!(results.len(), 21);
    let get = |name: &str| {
        results
            .iter()
            .find(|r| r.report.source.contains(name))
            .unwrap_or_else(|| panic!("{name}"))
    };
    assert_eq!(get("024_bowl").report.category, 1, "bowl");
    for clamp in ["051_large_clamp", "052_extra_large_clamp"] {
        let r = &get(clamp).report;
        assert_eq!(r.category, 2, "{clamp}");
        assert_eq!(r.symmetries[0].order, Some(2), "{clamp}");
        assert_eq!(r.gp.metric, gpsym::gp::GpMetric::Mgpd);
    }
    for brick in ["036_wood_block", "061_foam_brick"] {
        assert_eq!(get(brick).report.category, 5, "{brick}");
    }
    // Handles are not small features.
    assert_eq!(get("025_mug").report.category, 0, "mug");
    assert_eq!(get("035_power_drill").report.category, 0, "drill");
}

/// `--gp-style es6d` regenerates ES6D's shipped tless_gp.json: every primitive (relative to its
/// group-0 centroid, up to the sign of the axis, which the reference's clustering picks
/// arbitrarily) within 1 mm, every centroid within 1 mm.
#[test]
fn es6d_style_gp_reproduces_tless_gp_json_within_1mm() {
    use gpsym::gp::{GpOptions, GpStyle, GroupedPrimitives};
    let reference: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::shared_dir().join("data/tless/es6d/tless_gp.json"))
            .expect("tless_gp.json"),
    )
    .expect("json");
    let analysed = tless_analysed();
    let meshes: Vec<&gpsym::mesh::Mesh> = analysed.iter().map(|a| &a.mesh).collect();
    let radius = meshes
        .iter()
        .map(|m| m.bounding_box_diagonal() / 2.0)
        .sum::<f64>()
        / meshes.len() as f64;
    // The reference computed R_avg on its 5000-point clouds (61.83 mm); the meshes give 61.91 mm.
    assert!((radius - 61.83).abs() < 0.1, "R_avg = {radius}");
    let opts = GpOptions {
        style: GpStyle::Es6d,
        radius: Some(radius),
        ..GpOptions::default()
    };
    let errors: Vec<(usize, f64, f64)> = meshes
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let gp = GroupedPrimitives::build(m, &analysed[i].symmetry, &opts);
            let r = reference
                .as_array()
                .and_then(|a| a.iter().find(|e| e["obj_id"] == i))
                .expect("reference entry");
            let rg: Vec<Vec<[f64; 3]>> =
                serde_json::from_value::<Vec<Vec<[f64; 3]>>>(r["groups"].clone())
                    .expect("groups")
                    .into_iter()
                    .map(|g| g.into_iter().map(|p| p.map(|c| c * 1000.0)).collect())
                    .collect();
            let rc = nalgebra::Vector3::from(rg[0][0]);
            let oc = gp.groups[0][0].coords;
            let centroid_err = (rc - oc).norm();
            assert_eq!(rg.len(), gp.groups.len(), "obj {}: group count", i + 1);
            let mut worst: f64 = 0.0;
            for g in rg.iter().skip(1) {
                let best = gp
                    .groups
                    .iter()
                    .skip(1)
                    .filter(|h| h.len() == g.len())
                    .map(|h| {
                        [1.0, -1.0]
                            .iter()
                            .map(|&s| {
                                g.iter()
                                    .map(|p| {
                                        let pr = nalgebra::Vector3::from(*p) - rc;
                                        h.iter()
                                            .map(|q| (pr - s * (q.coords - oc)).norm())
                                            .fold(f64::INFINITY, f64::min)
                                    })
                                    .fold(0.0, f64::max)
                            })
                            .fold(f64::INFINITY, f64::min)
                    })
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(best);
            }
            (i + 1, centroid_err, worst)
        })
        .collect();
    for (id, c, p) in &errors {
        assert!(
            *c <= 1.0 && *p <= 1.0,
            "obj {id}: centroid {c:.2} mm, primitive {p:.2} mm off tless_gp.json"
        );
    }
}

/// A point cloud's centre is the mean of its points, which an unevenly scanned surface pulls
/// off the centre of symmetry: YCB-V's foam brick's 60 000-point cloud by 1.3 mm, across its
/// 4-fold axis. The closure of several axes turns about the 4-fold line's point nearest that
/// mean, and the cloud keeps its mesh's D₄, centred within half that offset of the volume
/// centroid. (Its potted meat can, 3.5 mm off along its first axis, still loses two flips.)
#[test]
fn ycbv_foam_brick_cloud_keeps_its_group_though_its_point_mean_is_off_centre() {
    use gpsym::mesh::{Mesh, perturb};
    let mesh = Mesh::load(common::ycbv_models().join("061_foam_brick/textured.obj"))
        .unwrap_or_else(|e| panic!("{e}"));
    let (volume_centroid, _) = mesh.centroid();
    let cloud = perturb::point_cloud(&mesh, 60_000, 0.0, 97).expect("cloud");
    let (point_mean, _) = cloud.centroid();
    let an = analyze_mesh(cloud, &ycbv_scan_options(), 0.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(an.report.category, 5, "{:?}", an.symmetry.axes);
    assert_eq!(an.symmetry.axes[0].order, Some(4));
    let centre = an.symmetry.set.center;
    let (off_mean, off_centre) = (
        (point_mean - volume_centroid).norm(),
        (centre - volume_centroid).norm(),
    );
    assert!(
        off_mean > 1e-3 && off_centre < 0.5 * off_mean,
        "point mean {off_mean} m, centre {off_centre} m off the volume centroid"
    );
}
