//! `gpsym validate` on the real objects that session 1 found with incorrect A(M)GPD minima
//! (docs/validation.md): the three thin YCB-V objects (saddle stalls, now left by sphere
//! descent) and T-LESS obj 27 (plateau points, now flood-filled, plus genuine wrong minima of
//! its MGPD when the GP's axis tip is much shorter than its auxiliary ring).

use crate::common;

use gpsym::gp::{GpOptions, GpStyle};
use gpsym::report::{ReportOptions, analyze_file};
use gpsym::validate::{LossKind, SampleSet, ValidationOptions, validate_object_on};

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

/// T-LESS obj 27 (4-fold, MGPD): with the pure extents (tip 29.2 mm, ring 73.9 mm) its MGPD
/// has 16 genuine wrong minima, axis tilted by 121.6° where the tip term ties with the ring
/// term; the default GP lengthens the tip to the ring radius and has only correct minima.
#[test]
fn tless_27_mgpd_wrong_minima_go_with_a_tip_as_long_as_the_ring() {
    let set = SampleSet::new(100_000, 12);
    let opts = ValidationOptions::default();
    let path = common::tless_models().join("obj_000027.ply");
    let an = analyze_file(&path, &ReportOptions::default()).expect("analysis");
    let gp = &an.report.gp;
    let tip = (gp.groups[1][0] - gp.groups[0][0]).norm();
    let ring = (gp.groups[2][0] - gp.groups[0][0]).norm();
    // Equal up to the report's rounding to 9 significant digits.
    assert!(
        (tip - ring).abs() < 1e-6 * ring && (ring - 73.9).abs() < 0.5,
        "tip {tip}, ring {ring}"
    );
    let v = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
    let r = &v.report;
    assert_eq!(r.metric, "MGPD");
    assert!(r.missed_symmetries.is_empty());
    assert_eq!(r.minima.iter().filter(|m| m.correct).count(), 4);
    assert_eq!(r.incorrect_minima, 0, "{:?}", r.worst_incorrect);

    let pure = ReportOptions {
        gp: GpOptions {
            discrete_tip_min_ratio: 0.0,
            ..GpOptions::default()
        },
        ..ReportOptions::default()
    };
    let an = analyze_file(&path, &pure).expect("analysis");
    let v = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
    let r = &v.report;
    assert!(r.incorrect_minima > 0);
    for m in r.minima.iter().filter(|m| !m.correct) {
        assert!((m.value - 50.99).abs() < 0.05, "{m:?}");
        assert!((m.distance_to_symmetry_deg - 121.6).abs() < 0.5, "{m:?}");
    }

    // The ES6D reference code's GP (ring at 0.64 of the extent, dataset-wide radius
    // R_avg = 61.83 mm, tip/ring 0.81) has only correct minima on this object too.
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
