//! `gpsym validate` on the real objects that session 1 found with incorrect A(M)GPD minima
//! (docs/validation.md): the three thin YCB-V objects (saddle stalls, now left by sphere
//! descent) and T-LESS obj 27 (plateau points, now flood-filled, plus genuine wrong minima of
//! its MGPD with the paper-style GP).

mod common;

use gpsym::gp::{GpOptions, GpStyle};
use gpsym::report::{analyze_file, ReportOptions};
use gpsym::validate::{validate_object_on, LossKind, SampleSet, ValidationOptions};

#[test]
fn thin_ycb_objects_have_only_correct_agpd_minima() {
    let set = SampleSet::new(100_000, 12);
    let opts = ValidationOptions::default();
    for name in ["011_banana", "021_bleach_cleanser", "037_scissors"] {
        let path = common::ycbv_models().join(name).join("textured.obj");
        let an = analyze_file(&path, &ReportOptions::default()).expect("analysis");
        let v = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
        let r = &v.report;
        assert_eq!(r.category, 0, "{name}");
        assert_eq!(r.incorrect_minima, 0, "{name}: {:?}", r.worst_incorrect);
        assert!(r.valid, "{name}");
    }
}

#[test]
fn tless_27_mgpd_keeps_only_its_genuine_wrong_minima() {
    let set = SampleSet::new(100_000, 12);
    let opts = ValidationOptions::default();
    let path = common::tless_models().join("obj_000027.ply");
    let an = analyze_file(&path, &ReportOptions::default()).expect("analysis");
    let v = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
    let r = &v.report;
    assert_eq!(r.metric, "MGPD");
    // The four rotations of the 4-fold axis are found.
    assert!(r.missed_symmetries.is_empty());
    assert_eq!(r.minima.iter().filter(|m| m.correct).count(), 4);
    // Every incorrect minimum is the genuine one: a tilt of the axis by 121.6° where the
    // axis-tip term (2 · 29.2 mm · sin 60.8° ≈ 51 mm) ties with the auxiliary ring's term.
    // The ≈ 56.57 mm plateau points of session 1 (ring points tied at 45°) are gone.
    assert!(r.incorrect_minima > 0);
    for m in r.minima.iter().filter(|m| !m.correct) {
        assert!((m.value - 50.99).abs() < 0.05, "{m:?}");
        assert!((m.distance_to_symmetry_deg - 121.6).abs() < 0.5, "{m:?}");
    }
    // With the ES6D reference code's GP (auxiliary ring at 0.64 of the extent, dataset-wide
    // radius R_avg = 61.83 mm for T-LESS) the same object has only correct minima.
    let es6d = ReportOptions {
        gp: GpOptions {
            style: GpStyle::Es6d,
            radius: Some(61.83),
            ..GpOptions::default()
        },
        ..ReportOptions::default()
    };
    let an = analyze_file(&path, &es6d).expect("analysis");
    let v = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
    assert_eq!(
        v.report.incorrect_minima, 0,
        "{:?}",
        v.report.worst_incorrect
    );
}
