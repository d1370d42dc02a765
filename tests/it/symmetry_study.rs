//! The symmetry study on a CI-sized subset: one object per family of
//! `gpsym::mesh::families` through analysis, GP and validation. The certified default has no
//! wrong minimum on any of them; the icosahedron's paper-style AGPD has wrong minima at 10⁵
//! samples, the failure the certificate's fallback to GSD replaces.

use gpsym::gp::GpStyle;
use gpsym::mesh::families::{BuiltGroup, icosahedron, propeller, study_objects};
use gpsym::report::{ReportOptions, analyze_mesh};
use gpsym::validate::{
    LossKind, SampleSet, ValidationOptions, certify, study_row, validate_object_on,
};

/// One object per family, among those the analysis classifies as built (the study's table in
/// docs/validation.md lists the families' misclassifications: flat pyramids of order ≥ 5,
/// propellers with long blades, discs with small studs).
const REPRESENTATIVES: [&str; 15] = [
    "pyramid/pyramid3_h0.25",
    "propeller/propeller3_l30_w8_p20",
    "studded_disc/disc4_r40_s5",
    "box/box_30x20x10",
    "prism/prism8_h80",
    "bipyramid/bipyramid3_h15",
    "twisted_prism/twisted_prism8_t10",
    "polyhedron/octahedron_s30",
    "decorated/tetrahedron_vertex_studs_s40",
    "cone/cone_r30_h15",
    "bowl/bowl_r40_o60",
    "cup/cup_r30_h40",
    "cylinder/cylinder_r30_h10",
    "capsule/capsule_r15_l20",
    "asymmetric/boxes0",
];

#[test]
fn certified_default_has_no_wrong_minima_on_one_object_per_family() {
    let set = SampleSet::shared(20_000, 12);
    let opts = ValidationOptions::default();
    let all = study_objects();
    let mut families: Vec<&str> = all.iter().map(|o| o.family).collect();
    families.dedup();
    let reps: Vec<_> = all
        .iter()
        .filter(|o| REPRESENTATIVES.contains(&o.name.as_str()))
        .collect();
    assert_eq!(
        reps.len(),
        REPRESENTATIVES.len(),
        "every representative exists"
    );
    for f in &families {
        assert!(
            reps.iter().any(|o| o.family == *f),
            "family {f} has a representative"
        );
    }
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
    assert_eq!(
        an.report.category,
        BuiltGroup::Icosahedral.expected_category(6)
    );
    assert_eq!(an.symmetry.group.len(), 60);
    let sizes: Vec<usize> = an.report.gp.groups.iter().map(|g| g.len()).collect();
    assert_eq!(sizes, vec![1, 12, 20, 30]);
    // The wrong minima have narrow basins: 5·10⁴ samples miss them, 10⁵ find them.
    let set = SampleSet::shared(100_000, 12);
    let c = certify(&an, GpStyle::Paper, &ValidationOptions::default(), &set).expect("certify");
    assert_eq!(c.rejected.len(), 1, "{c:?}");
    assert_eq!(c.rejected[0].metric, gpsym::report::CertifiedMetric::Agpd);
    assert!(c.rejected[0].incorrect_minima > 0, "{c:?}");
    assert!(c.valid, "{c:?}");
    assert_eq!(c.metric, gpsym::report::CertifiedMetric::Gsd);
    assert_eq!(c.construction, gpsym::report::Construction::GroupDistance);
    // All 60 rotations are minima of GSD, and nothing else.
    assert_eq!((c.minima, c.incorrect_minima), (60, 0));
}

#[test]
fn three_blade_propeller_passes_with_its_own_mgpd_and_with_gsd() {
    let an = analyze_mesh(
        propeller(3, 30.0, 8.0, 20.0),
        &ReportOptions::default(),
        0.0,
    )
    .expect("analysis");
    assert_eq!(an.report.category, 2);
    let set = SampleSet::shared(20_000, 12);
    let opts = ValidationOptions::default();
    let c = certify(&an, GpStyle::Paper, &opts, &set).expect("certify");
    assert_eq!(
        (c.metric, c.valid),
        (gpsym::report::CertifiedMetric::Mgpd, true),
        "{c:?}"
    );
    assert!(c.rejected.is_empty());
    let gsd = validate_object_on(&an, LossKind::Gsd, &opts, &set).expect("validate");
    assert!(gsd.report.valid, "{:?}", gsd.report.worst_incorrect);
    assert_eq!(gsd.report.minima.len(), 3);
}
