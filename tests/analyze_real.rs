//! The symmetry analysis on the real datasets in ../shared (T-LESS against BOP's annotations,
//! YCB-V against the geometric expectations of the issue).

mod common;

use gpsym::bop::{compare, ModelsInfo};
use gpsym::mesh::find_meshes;
use gpsym::report::{analyze_file, Analysed, ReportOptions};
use rayon::prelude::*;
use std::path::PathBuf;

fn analyze_dir(dir: &std::path::Path) -> Vec<Analysed> {
    let files: Vec<PathBuf> = find_meshes(dir).expect("meshes");
    files
        .par_iter()
        .map(|f| analyze_file(f, &ReportOptions::default()).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

#[test]
fn tless_all_30_agree_with_bop_models_info() {
    let dir = common::tless_models();
    let results = analyze_dir(&dir);
    assert_eq!(results.len(), 30);
    let found = ModelsInfo::from_reports(
        &results
            .iter()
            .map(|r| (r.report.clone(), r.mesh.bounding_box()))
            .collect::<Vec<_>>(),
    );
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
    let results = analyze_dir(&common::ycbv_models());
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
