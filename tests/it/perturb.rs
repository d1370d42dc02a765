//! The perturbation suite (issue 9): the T-LESS models changed the ways users' meshes differ
//! from BOP's (another unit or scale, vertex noise, point clouds), each variant generated here
//! from the models in ../shared (`gpsym::mesh::perturb`, at a fixed seed), compared with BOP's
//! `models_info.json` by groups (`gpsym::bop::compare`). The whole suite, with more variants
//! and seeds, is `cargo run --example perturbation_suite` (docs/symmetry-test.md).

use crate::common;

use gpsym::bop::{ModelsInfo, compare, object_id};
use gpsym::mesh::perturb::{self, Perturbation};
use gpsym::mesh::{Mesh, find_meshes, shapes};
use gpsym::report::{Analysed, ReportOptions, Unit, analyze_mesh};
use gpsym::symmetry::{AnalysisOptions, Category, analyze};
use rayon::prelude::*;
use std::sync::OnceLock;

/// The 30 T-LESS models (id, mesh), loaded once for every test of this module.
fn tless() -> &'static [(u32, Mesh)] {
    static MODELS: OnceLock<Vec<(u32, Mesh)>> = OnceLock::new();
    MODELS.get_or_init(|| {
        let files = find_meshes(&common::tless_models()).expect("T-LESS models");
        let out: Vec<(u32, Mesh)> = files
            .par_iter()
            .map(|f| {
                let id = object_id(f).unwrap_or_else(|| panic!("{}: no BOP id", f.display()));
                (id, Mesh::load(f).unwrap_or_else(|e| panic!("{e}")))
            })
            .collect();
        assert_eq!(out.len(), 30, "T-LESS must hold 30 models");
        out
    })
}

fn reference() -> ModelsInfo {
    ModelsInfo::load(&common::tless_models().join("models_info.json")).expect("models_info.json")
}

/// Every model multiplied by `scale` (coordinates only).
fn scaled(scale: f64) -> Vec<(u32, Mesh)> {
    tless()
        .iter()
        .map(|(id, m)| (*id, perturb::scaled(m, scale).expect("a valid scale")))
        .collect()
}

/// Every model changed by `p` at `seed` (per object: `seed` × 1000 + id, as the example does).
/// The variants used here involve no pose, so BOP's annotation applies unchanged.
fn perturbed(p: Perturbation, seed: u64) -> Vec<(u32, Mesh)> {
    tless()
        .par_iter()
        .map(|(id, m)| {
            let (mesh, pose) = p
                .apply(m, seed * 1000 + *id as u64)
                .unwrap_or_else(|e| panic!("obj {id}: {e}"));
            assert_eq!(pose, nalgebra::Isometry3::identity());
            (*id, mesh)
        })
        .collect()
}

/// Analyses `meshes` with the unit `unit` (`None` = guessed) and returns the reports with the
/// ids of the objects that disagree with BOP.
fn analyse_and_compare(meshes: Vec<(u32, Mesh)>, unit: Option<Unit>) -> (Vec<Analysed>, Vec<u32>) {
    let opts = ReportOptions {
        unit,
        ..ReportOptions::default()
    };
    let results: Vec<Analysed> = meshes
        .into_par_iter()
        .map(|(id, m)| {
            let m = m.with_source(format!("obj_{id:06}.ply"));
            analyze_mesh(m, &opts, 0.0).unwrap_or_else(|e| panic!("obj {id}: {e}"))
        })
        .collect();
    let found = ModelsInfo::from_reports(
        &results
            .iter()
            .map(|r| (r.report.clone(), r.mesh.bounding_box()))
            .collect::<Vec<_>>(),
    )
    .expect("ids are distinct");
    let rows = compare(&found, &reference());
    assert_eq!(rows.len(), 30);
    let bad = rows
        .iter()
        .filter(|r| !r.agrees)
        .map(|r| r.obj_id)
        .collect();
    (results, bad)
}

/// The analysis's decisions do not depend on the unit: the models in mm, cm, m and ×1000 (a
/// numeric scale) all agree with BOP, and their reports are the same up to the scale (axes,
/// orders, categories equal; lengths scaled; BOP output in mm equal).
#[test]
fn tless_in_mm_cm_m_and_x1000_agree_with_bop_and_give_the_same_report_up_to_scale() {
    let variants: [(&str, f64, Unit); 4] = [
        ("mm", 1.0, Unit::Mm),
        ("cm", 0.1, Unit::Cm),
        ("m", 0.001, Unit::M),
        ("x1000", 1000.0, Unit::MmPer(0.001)),
    ];
    let runs: Vec<(&str, f64, Vec<Analysed>, Vec<u32>)> = variants
        .iter()
        .map(|&(name, scale, unit)| {
            let (r, bad) = analyse_and_compare(scaled(scale), Some(unit));
            (name, scale, r, bad)
        })
        .collect();
    for (name, _, _, bad) in &runs {
        assert!(bad.is_empty(), "{name}: objects {bad:?} disagree with BOP");
    }
    // Equal decisions; the refined axis lines agree to a small angle (the refinement's path
    // depends on rounding at the 1e-16 level, which the scaled coordinates change).
    let (_, _, base, _) = &runs[0];
    let (mut worst_axis_deg, mut worst_point, mut worst_residual) = (0.0f64, 0.0f64, 0.0f64);
    for (name, scale, results, _) in &runs[1..] {
        for (a, b) in base.iter().zip(results) {
            let (ra, rb) = (&a.report, &b.report);
            let what = format!("{name}, {}", ra.source);
            assert_eq!(ra.category, rb.category, "{what}");
            assert_eq!(ra.symmetries.len(), rb.symmetries.len(), "{what}");
            approx::assert_relative_eq!(ra.diameter * scale, rb.diameter, max_relative = 1e-9);
            for (sa, sb) in ra.symmetries.iter().zip(&rb.symmetries) {
                assert_eq!(sa.order, sb.order, "{what}");
                assert_eq!(sa.continuous, sb.continuous, "{what}");
                let cos: f64 = (0..3).map(|k| sa.axis[k] * sb.axis[k]).sum();
                worst_axis_deg = worst_axis_deg.max(cos.abs().min(1.0).acos().to_degrees());
                let dp: f64 = (0..3)
                    .map(|k| (sa.point[k] * scale - sb.point[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                worst_point = worst_point.max(dp / rb.diameter);
                worst_residual =
                    worst_residual.max((sa.residual * scale - sb.residual).abs() / rb.diameter);
            }
            assert_eq!(
                ra.bop.symmetries_discrete.len(),
                rb.bop.symmetries_discrete.len(),
                "{what}"
            );
        }
    }
    assert!(
        worst_axis_deg < 0.5 && worst_point < 0.005 && worst_residual < 0.001,
        "across units: axes differ by up to {worst_axis_deg:.4}°, axis points by \
         {worst_point:.2e} d, residuals by {worst_residual:.2e} d"
    );
}

/// Scanner-level vertex noise (σ = 0.3 mm, 0.14–0.5 % of the diameters) and a 30 000-point cloud
/// of each surface (no faces) agree with BOP nearly as well as the clean models (seed 3, not a
/// tuning seed; docs/symmetry-test.md has the suite on more seeds and levels).
#[test]
fn tless_with_vertex_noise_and_as_point_clouds_agree_with_bop() {
    for (p, at_least) in [
        (Perturbation::VertexNoise(0.3), NOISE_AT_LEAST),
        (Perturbation::Cloud(30_000, 0.0), CLOUD_AT_LEAST),
    ] {
        let (_, bad) = analyse_and_compare(perturbed(p, 3), Some(Unit::Mm));
        assert!(
            30 - bad.len() >= at_least,
            "{}: {}/30 agree (at least {at_least} expected); disagree: {bad:?}",
            p.name(),
            30 - bad.len()
        );
    }
}

/// T-LESS obj `id` changed by `p` as the suite's `seed` changes it, analysed with the default
/// options.
fn analysed_variant(p: Perturbation, seed: u64, id: u32) -> gpsym::symmetry::SymmetryAnalysis {
    let (_, m) = tless()
        .iter()
        .find(|(i, _)| *i == id)
        .expect("T-LESS model");
    let (changed, _) = p.apply(m, seed * 1000 + id as u64).expect("variant");
    analyze(&changed, &AnalysisOptions::default()).expect("analysis")
}

/// T-LESS obj `id` as the suite's 20 000-point cloud with σ = 0.3 mm of seed 7.
fn analysed_noisy_cloud(id: u32) -> gpsym::symmetry::SymmetryAnalysis {
    analysed_variant(Perturbation::Cloud(20_000, 0.3), 7, id)
}

/// The nearest of many noisy samples lies a few σ towards a moved point, so on a noisy surface
/// every mismatch reads smaller than it is. T-LESS obj 21 (asymmetric) has a near-flip that the
/// clean mesh fails on its 4 % d bound (9 % of the surface beyond it, against 8 %); with vertex
/// noise of 0.3 mm (seed 1) the measured share was 7.98 % and the flip passed. The analysis
/// now measures the shortfall on the input and adds it back (`DistanceCalibration`); obj 11's
/// true flip, with as much mismatch as the clean mesh allows, still passes on the same noise.
#[test]
fn obj21_near_flip_is_not_hidden_by_vertex_noise() {
    let noise = Perturbation::VertexNoise(0.3);
    let a = analysed_variant(noise, 1, 21);
    assert_eq!(a.category, Category::Asymmetric, "{:?}", a.axes);
    assert!(
        a.distance_shortfall[0] > 0.0 && a.distance_shortfall[1] >= a.distance_shortfall[0],
        "{:?}",
        a.distance_shortfall
    );
    let b = analysed_variant(noise, 1, 11);
    assert_eq!(b.category, Category::Discrete, "{:?}", b.near_symmetries);
}

/// Obj 21's near-flip lies within the sampling scatter of the 8 % bound on `beyond_4pct_share`:
/// on the 200 000-point clouds of seeds 102 and 112 one draw of 4 000 probe points read 0.080
/// and 0.0765 and the flip passed (margins 0.000 and +0.044). A close call is now decided on four
/// times the sample (`Ctx::settled`), where the flip fails. Obj 11's true flip, on the same
/// clouds, still passes.
#[test]
fn obj21_near_flip_is_not_passed_by_one_lucky_draw() {
    for seed in [102, 112] {
        let cloud = Perturbation::Cloud(200_000, 0.0);
        let a = analysed_variant(cloud, seed, 21);
        assert_eq!(
            a.category,
            Category::Asymmetric,
            "seed {seed}: {:?}",
            a.axes
        );
        let b = analysed_variant(cloud, seed, 11);
        assert_eq!(
            b.category,
            Category::Discrete,
            "seed {seed}: {:?}",
            b.near_symmetries
        );
    }
}

/// A point cloud's centre is the mean of its points, which T-LESS obj 12's surface pulls 1.4 % d
/// off its 2-fold axis (its volume centroid is 0.6 % d off). Refined through that point, the
/// axis tilts 3° to compensate and the half-turn fails; an ICP on the whole line
/// (`SymmetryTest::line_step`) finds it (seed 7, 20 000 points with 0.3 mm of noise).
#[test]
fn obj12_cloud_axis_off_its_point_mean_is_found() {
    let a = analysed_noisy_cloud(12);
    assert_eq!(a.category, Category::Discrete, "{:?}", a.near_symmetries);
    assert_eq!(a.axes[0].order, Some(2));
    assert!(
        a.axes[0].axis.z.abs() > 1f64.to_radians().cos(),
        "{:?}",
        a.axes[0]
    );
    // The mesh's own axis passes x = 0.20 mm, the cloud's point mean is at x = -1.22 mm.
    assert!(a.axes[0].point.x > -0.3, "{:?}", a.axes[0]);
}

/// A point cloud's noise is already in the distances of its unmoved samples, and so in its
/// spacing floor. T-LESS obj 18 (asymmetric, nearly round) as a 20 000-point cloud with
/// σ = 0.3 mm (0.27 % d; the suite's seed 7) estimates its surface noise at ≈ 0.8 % d from its
/// sparse patches, and 4 × that, a floor of 3.2 % d, let it pass as a surface of revolution
/// (margin +0.009). Its floor is now its spacing floor alone, at most 2 % d.
#[test]
fn obj18_noisy_cloud_is_not_made_round_by_its_noise_estimate() {
    let a = analysed_noisy_cloud(18);
    assert_eq!(a.category, Category::Asymmetric, "{:?}", a.axes);
    // The estimate that used to set the floor, and the floor now.
    assert!(4.0 * a.surface_noise > 0.025, "noise {}", a.surface_noise);
    assert!(
        a.tolerance_floor <= 0.02 + 1e-12,
        "floor {}",
        a.tolerance_floor
    );
}

// Seed 3 agrees 30/30 on both (session 10): one object of slack, not three.
const NOISE_AT_LEAST: usize = 29;
const CLOUD_AT_LEAST: usize = 29;

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 2, ..Default::default() })]

    /// A finely tessellated 5-gon pyramid keeps its C₅ under vertex noise of 0.3 % of the
    /// diameter, and as a 20 000-point cloud, whatever the seed.
    #[test]
    fn noisy_and_sampled_pyramid_keeps_its_order(seed in 0u64..1_000_000) {
        let fine = perturb::subdivided(&perturb::subdivided(&perturb::subdivided(
            &shapes::pyramid(5, 30.0, 50.0),
        )));
        let sigma = 0.003 * fine.diameter();
        for mesh in [
            perturb::with_vertex_noise(&fine, sigma, seed).expect("noise"),
            perturb::point_cloud(&fine, 20_000, 0.0, seed).expect("cloud"),
        ] {
            let a = analyze(&mesh, &AnalysisOptions::default()).expect("analysis");
            proptest::prop_assert_eq!(a.category, Category::Discrete, "{:?}", a.axes);
            proptest::prop_assert_eq!(a.axes[0].order, Some(5));
        }
    }
}
