//! The analysis on generated shapes: the bundled toy assets, n-gon prisms (D_n) and pyramids
//! (C_n), orientation independence.

use gpsym::mesh::{Mesh, shapes};
use gpsym::report::{ReportOptions, analyze_mesh};
use gpsym::symmetry::{AnalysisOptions, Category, analyze};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

#[test]
fn bundled_assets_match_their_categories() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    for (name, generated, expected) in shapes::toy_assets() {
        let path = dir.join(name);
        let mesh = Mesh::load(&path).unwrap_or_else(|e| panic!("{e} (run `gpsym assets`)"));
        assert_eq!(
            mesh.vertices().len(),
            generated.vertices().len(),
            "{name} is stale: rerun `gpsym assets`"
        );
        let a = analyze_mesh(mesh, &ReportOptions::default(), 0.0).expect("analysis");
        assert_eq!(
            a.report.category, expected,
            "{name}: {:?}",
            a.report.symmetries
        );
    }
}

#[test]
fn cube_has_3_fourfold_4_threefold_6_twofold_axes_and_4_gp_groups() {
    let a = analyze(
        &shapes::cuboid(25.0, 25.0, 25.0, 8),
        &AnalysisOptions::default(),
    )
    .expect("analysis");
    assert_eq!(a.category, Category::MultiDiscrete);
    let count = |n| a.axes.iter().filter(|x| x.order == Some(n)).count();
    assert_eq!((count(4), count(3), count(2)), (3, 4, 6));
    assert_eq!(a.group.len(), 24);
    let mesh = shapes::cuboid(25.0, 25.0, 25.0, 8);
    let gp = gpsym::gp::GroupedPrimitives::build(&mesh, &a, &Default::default());
    let mut sizes: Vec<usize> = gp.groups.iter().map(|g| g.len()).collect();
    sizes.sort();
    assert_eq!(sizes, vec![1, 6, 8, 12]);
}

#[test]
fn box_with_three_distinct_sides_is_d2() {
    let a = analyze(
        &shapes::cuboid(30.0, 20.0, 12.0, 8),
        &AnalysisOptions::default(),
    )
    .expect("analysis");
    assert_eq!(a.category, Category::MultiDiscrete);
    assert_eq!(a.axes.len(), 3);
    assert!(a.axes.iter().all(|x| x.order == Some(2)));
}

#[test]
fn prisms_are_dihedral_and_pyramids_cyclic_for_every_order_3_to_13() {
    for n in 3..=13usize {
        let prism =
            analyze(&shapes::prism(n, 50.0, 120.0), &AnalysisOptions::default()).expect("prism");
        let main = prism.axes.iter().map(|a| a.order.unwrap_or(0)).max();
        assert_eq!(main, Some(n as u32), "prism {n}: {:?}", prism.axes);
        assert_eq!(
            prism.group.len(),
            2 * n,
            "prism {n}: D_{n} has {} elements",
            2 * n
        );
        let expected = if n as u32 > 6 {
            Category::ContinuousWithFlips
        } else {
            Category::MultiDiscrete
        };
        assert_eq!(prism.category, expected, "prism {n}");
        let pyr = analyze(
            &shapes::pyramid(n, 50.0, 100.0),
            &AnalysisOptions::default(),
        )
        .expect("pyramid");
        assert_eq!(pyr.axes.len(), 1, "pyramid {n}: {:?}", pyr.axes);
        assert_eq!(pyr.axes[0].order, Some(n as u32), "pyramid {n}");
        assert_eq!(pyr.axes[0].continuous, n > 6, "pyramid {n}");
        let expected = if n > 6 {
            Category::Continuous
        } else {
            Category::Discrete
        };
        assert_eq!(pyr.category, expected, "pyramid {n}");
        assert!(
            pyr.axes[0].axis.z.abs() > (0.5f64).to_radians().cos(),
            "pyramid {n} axis {:?}",
            pyr.axes[0].axis
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// Rotating and translating the input gives the same category and correspondingly
    /// transformed axes.
    #[test]
    fn analysis_is_orientation_independent(ax in -1.0f64..1.0, ay in -1.0f64..1.0, az in 0.1f64..1.0, angle in 0.1f64..3.0,
                                           tx in -50.0f64..50.0, ty in -50.0f64..50.0, tz in -50.0f64..50.0, which in 0usize..3) {
        let mesh = match which {
            0 => shapes::pyramid(4, 30.0, 40.0),
            1 => shapes::prism(5, 30.0, 70.0),
            _ => shapes::pyramid(96, 30.0, 60.0),
        };
        let rot = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::new(ax, ay, az)), angle);
        let iso = Isometry3::from_parts(Translation3::new(tx, ty, tz), rot);
        let opts = AnalysisOptions::default();
        let a = analyze(&mesh, &opts).expect("analysis");
        let b = analyze(&mesh.transformed(&iso).expect("moved"), &opts).expect("analysis");
        prop_assert_eq!(a.category, b.category);
        prop_assert_eq!(a.axes.len(), b.axes.len());
        let main_a = rot * a.axes[0].axis.into_inner();
        let best = b.axes.iter().map(|x| x.axis.dot(&main_a).abs()).fold(0.0, f64::max);
        prop_assert!(best > (1f64).to_radians().cos(), "axis moved by {}°", best.acos().to_degrees());
    }
}

#[test]
fn json_report_is_identical_across_thread_counts() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut r = analyze_mesh(
                shapes::pyramid(5, 50.0, 80.0),
                &ReportOptions::default(),
                0.0,
            )
            .expect("analysis")
            .report;
            r.timings_ms.clear();
            serde_json::to_string(&r).expect("json")
        })
    };
    assert_eq!(run(1), run(2));
}

/// `symmetry::analyze` on meshes built field by field (bypassing `Mesh::new`) that break the
/// invariants: an error naming the problem, never a panic.
#[test]
fn inconsistent_meshes_cannot_be_built() {
    use gpsym::mesh::Mesh;
    use nalgebra::Point3;
    let base = shapes::pyramid(4, 30.0, 40.0);
    let (v, f) = (base.vertices().to_vec(), base.faces().to_vec());
    let mut out_of_range = f.clone();
    out_of_range.push([0, 1, 999]);
    let mut non_finite = v.clone();
    non_finite[2] = Point3::new(f64::NAN, 0.0, 0.0);
    let flat = vec![Point3::new(1.0, 2.0, 3.0); v.len()];
    let cases = [
        (Vec::new(), Vec::new(), "no vertices"),
        (v.clone(), out_of_range, "refers to vertex 999"),
        (non_finite, f.clone(), "non-finite"),
        (flat, f.clone(), "coincide"),
    ];
    for (vertices, faces, expected) in cases {
        let err = Mesh::new("bad.ply", vertices, faces).expect_err(expected);
        let text = err.to_string();
        assert!(
            text.contains(expected) && text.contains("bad.ply"),
            "{text}"
        );
        assert!(matches!(err, gpsym::Error::Mesh { .. }), "{text}");
    }
    // The same checks guard every way to a new mesh from a valid one.
    let huge = Point3::new(1e101, 0.0, 0.0);
    let mut moved = v.clone();
    moved[0] = huge;
    assert!(base.with_vertices(moved).is_err());
    assert!(base.with_vertices(v[1..].to_vec()).is_err());
    assert!(gpsym::mesh::perturb::scaled(&base, 1e99).is_err());
    assert!(gpsym::mesh::perturb::scaled(&base, 0.0).is_err());
    assert!(gpsym::mesh::perturb::with_vertex_noise(&base, f64::NAN, 1).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// No tolerance depends on the unit: the same mesh multiplied by any factor from 1e-3 to 1e3
    /// gives the same axes, orders and category.
    #[test]
    fn analysis_is_scale_invariant(log10_scale in -3.0f64..3.0, which in 0usize..4) {
        let mesh = match which {
            0 => shapes::pyramid(5, 30.0, 50.0),
            1 => shapes::prism(7, 30.0, 70.0),
            2 => shapes::cuboid(30.0, 20.0, 12.0, 6),
            _ => shapes::pyramid(96, 30.0, 60.0),
        };
        let s = 10f64.powf(log10_scale);
        let big = gpsym::mesh::perturb::scaled(&mesh, s).expect("a valid scale");
        let opts = AnalysisOptions::default();
        let a = analyze(&mesh, &opts).expect("analysis");
        let b = analyze(&big, &opts).expect("analysis");
        prop_assert_eq!(a.category, b.category);
        prop_assert_eq!(a.axes.len(), b.axes.len());
        for (x, y) in a.axes.iter().zip(&b.axes) {
            prop_assert_eq!(x.order, y.order);
            prop_assert_eq!(x.continuous, y.continuous);
            prop_assert!(x.axis.dot(&y.axis).abs() > 1.0 - 1e-9, "{:?} vs {:?}", x.axis, y.axis);
            prop_assert!((x.point.coords * s - y.point.coords).norm() <= 1e-6 * b.diameter);
        }
        prop_assert!((a.tolerance_floor - b.tolerance_floor).abs() <= 1e-9);
    }
}
