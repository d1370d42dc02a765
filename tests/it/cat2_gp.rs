//! Category 2 (one discrete axis, MGPD): the proportions of the grouped primitives decide
//! whether every minimum of MGPD is a correct pose. A tip much shorter than the auxiliary ring
//! gives genuine wrong minima (T-LESS obj 27 had 16 with its pure extents, tip/ring = 0.40);
//! the paper-style GP therefore lengthens the tip to the ring radius.

use approx::assert_relative_eq;
use gpsym::gp::{GpOptions, GroupedPrimitives};
use gpsym::landscape::validate;
use gpsym::mesh::shapes;
use gpsym::metric::{GroupDistance, mgpd_batch};
use gpsym::report::{ReportOptions, analyze_mesh};
use gpsym::symmetry::{AnalysisOptions, SymmetrySet};
use gpsym::validate::{LossKind, SampleSet, ValidationOptions, validate_object_on};
use nalgebra::UnitQuaternion;

fn incorrect_minima(set: &SampleSet, gp: &GroupedPrimitives, sym: &SymmetrySet) -> usize {
    let c = sym.center;
    validate(
        &set.samples,
        &set.neighbours,
        |rs: &[UnitQuaternion<f64>]| mgpd_batch(gp, &c, rs),
        sym,
        "ideal category-2 GP",
        2,
        "MGPD",
        set.covering_radius_deg,
    )
    .expect("validate")
    .incorrect_minima
}

#[test]
fn mgpd_has_only_correct_minima_when_the_tip_is_at_least_the_ring_radius() {
    let set = SampleSet::new(30_000, 12);
    for n in 2..=13 {
        for ratio in [1.0, 1.5, 3.0, 10.0] {
            let (gp, sym) = GroupedPrimitives::ideal_discrete(n, ratio);
            assert_eq!(
                incorrect_minima(&set, &gp, &sym),
                0,
                "order {n}, tip/ring {ratio}"
            );
        }
    }
}

#[test]
fn mgpd_of_a_short_tip_and_a_wide_ring_has_wrong_minima() {
    // obj 27's proportions with the pure extents: order 4, tip/ring 0.40.
    let set = SampleSet::new(30_000, 12);
    let (gp, sym) = GroupedPrimitives::ideal_discrete(4, 0.4);
    assert!(incorrect_minima(&set, &gp, &sym) > 0);
}

/// The tip/ring rule holds for a ring in the plane through the centroid, where gpsym's GPs put
/// it. Lifted one ring radius along the axis, a 3-fold GP with the tip as long as the ring has
/// three incorrect MGPD minima, half-turns about axes perpendicular to the symmetry axis (the
/// 3-blade propeller of issue 10); GSD over the same group has none.
#[test]
fn a_ring_off_the_centroid_plane_breaks_the_tip_ring_rule_and_gsd_does_not() {
    let set = SampleSet::new(30_000, 12);
    let (gp, sym) = GroupedPrimitives::ideal_discrete_with_ring_height(3, 1.0, 1.0);
    let c = sym.center;
    let report = validate(
        &set.samples,
        &set.neighbours,
        |rs: &[UnitQuaternion<f64>]| mgpd_batch(&gp, &c, rs),
        &sym,
        "3-fold GP, ring lifted",
        2,
        "MGPD",
        set.covering_radius_deg,
    )
    .expect("validate");
    let wrong: Vec<_> = report.minima.iter().filter(|m| !m.correct).collect();
    assert_eq!(wrong.len(), 3, "{wrong:?}");
    for m in wrong {
        assert!(m.distance_to_symmetry_deg > 170.0, "{m:?}");
        // the tip's half-turn: 2 × its length
        assert_relative_eq!(m.value, 2.0, epsilon = 1e-3);
    }
    let gsd = GroupDistance::new(&sym, 1.0);
    let report = validate(
        &set.samples,
        &set.neighbours,
        |rs: &[UnitQuaternion<f64>]| gsd.batch(rs),
        &sym,
        "3-fold group",
        2,
        "GSD",
        set.covering_radius_deg,
    )
    .expect("validate");
    assert_eq!(report.incorrect_minima, 0);
    assert!(report.missed_symmetries.is_empty());
    let (flat, sym) = GroupedPrimitives::ideal_discrete_with_ring_height(3, 1.0, 0.0);
    assert_eq!(incorrect_minima(&set, &flat, &sym), 0);
}

/// End to end through the analysis: flat pyramids (height half the base radius, so the tip's
/// extent is about a third of the ring's) of orders 3–7 get a GP whose MGPD has only correct
/// minima; with the pure extents the square one does not. (Flatter ones of order ≥ 5 are
/// taken for cones by the analysis: their corners are too small a share of the surface.)
#[test]
fn flat_pyramid_gp_has_only_correct_mgpd_minima() {
    let set = SampleSet::new(30_000, 12);
    let opts = ValidationOptions::default();
    let report_opts = |tip_ratio: f64| ReportOptions {
        analysis: AnalysisOptions {
            rho: 13,
            ..AnalysisOptions::default()
        },
        gp: GpOptions {
            discrete_tip_min_ratio: tip_ratio,
            ..GpOptions::default()
        },
        ..ReportOptions::default()
    };
    for n in 3..=7 {
        let an =
            analyze_mesh(shapes::pyramid(n, 40.0, 20.0), &report_opts(1.0), 0.0).expect("analysis");
        assert_eq!(an.report.category, 2, "pyramid {n}");
        let tip = (an.report.gp.groups[1][0] - an.report.gp.groups[0][0]).norm();
        let ring = (an.report.gp.groups[2][0] - an.report.gp.groups[0][0]).norm();
        // The report rounds to 9 significant digits.
        assert!(
            tip >= ring * (1.0 - 1e-6),
            "pyramid {n}: tip {tip}, ring {ring}"
        );
        // the ring in the plane through the centroid, where the tip/ring rule holds
        let along_axis = (an.report.gp.groups[2][0] - an.report.gp.groups[0][0])
            .dot(&(an.report.gp.groups[1][0] - an.report.gp.groups[0][0]));
        assert!(
            along_axis.abs() < 1e-6 * tip * ring,
            "pyramid {n}: ring height"
        );
        let v = validate_object_on(&an, LossKind::Amgpd, &opts, &set).expect("validate");
        assert_eq!(
            v.report.incorrect_minima, 0,
            "pyramid {n}: {:?}",
            v.report.worst_incorrect
        );
    }
    let pure =
        analyze_mesh(shapes::pyramid(4, 40.0, 20.0), &report_opts(0.0), 0.0).expect("analysis");
    let v = validate_object_on(&pure, LossKind::Amgpd, &opts, &set).expect("validate");
    assert!(v.report.incorrect_minima > 0);
}
