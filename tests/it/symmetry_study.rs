//! The symmetry study on a CI-sized subset: one object per family of
//! `gpsym::mesh::families` through analysis, GP and validation. The certified default has no
//! wrong minimum on any of them; the icosahedron's paper-style AGPD and the 3-blade
//! propeller's paper-style MGPD have wrong minima (the failures the default replaces).

use gpsym::gp::GpStyle;
use gpsym::mesh::families::{family_representatives, icosahedron, propeller, BuiltGroup};
use gpsym::report::{analyze_mesh, ReportOptions};
use gpsym::validate::{
    certify, study_row, validate_object_on, LossKind, SampleSet, ValidationOptions,
};

#[test]
fn certified_default_has_no_wrong_minima_on_one_object_per_family() {
    let set = SampleSet::shared(20_000, 12);
    let opts = ValidationOptions::default();
    let reps = family_representatives();
    assert!(reps.len() >= 15, "{} families", reps.len());
    let mut failures = Vec::new();
    for o in &reps {
        let r = study_row(o, &opts, &set).expect("study row");
        if r.category != r.expected_category || !r.default_valid || r.default_wrong > 0 {
            failures.push(format!("{r:?}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn icosahedron_paper_agpd_has_wrong_minima_and_the_certificate_falls_back_to_gsd() {
    let an = analyze_mesh(icosahedron(45.0), &ReportOptions::default(), 0.0).expect("analysis");
    assert_eq!(an.report.category, BuiltGroup::Icosahedral.expected_category(6));
    assert_eq!(an.symmetry.group.len(), 60);
    let set = SampleSet::shared(20_000, 12);
    let opts = ValidationOptions::default();
    let agpd = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
    assert_eq!(agpd.report.metric, "AGPD");
    assert!(agpd.report.incorrect_minima > 0, "{:?}", agpd.report.minima.len());
    let c = certify(&an, GpStyle::Paper, &opts, &set).expect("certify");
    assert!(c.valid, "{c:?}");
    assert_eq!(c.metric, "GSD");
    assert_eq!(c.construction, "group_distance");
    assert_eq!(c.rejected.len(), 1);
    assert_eq!(c.rejected[0].incorrect_minima, agpd.report.incorrect_minima);
    // All 60 rotations are minima of GSD, and nothing else.
    assert_eq!(c.minima, 60);
    assert_eq!(c.incorrect_minima, 0);
}

#[test]
fn three_blade_propeller_paper_mgpd_has_wrong_minima_and_gsd_has_none() {
    let an = analyze_mesh(
        propeller(3, 30.0, 8.0, 20.0),
        &ReportOptions::default(),
        0.0,
    )
    .expect("analysis");
    assert_eq!(an.report.category, 2);
    let set = SampleSet::shared(20_000, 12);
    let opts = ValidationOptions::default();
    let mgpd = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
    assert_eq!(mgpd.report.metric, "MGPD");
    assert!(mgpd.report.incorrect_minima > 0);
    let gsd = validate_object_on(&an, LossKind::Gsd, &opts, &set).expect("validate");
    assert!(gsd.report.valid, "{:?}", gsd.report.worst_incorrect);
    assert_eq!(gsd.report.minima.len(), 3);
}
