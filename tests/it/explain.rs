//! `gpsym analyze --explain` (issue 9, item 6): every accepted axis with the margins of its
//! checks, and the rejected candidates closest to passing with the criterion that rejected each,
//! on the T-LESS objects the issue names; `--tolerance` scales every criterion together.

use crate::common;
use std::process::Command;

fn gpsym_json(args: &[&str]) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_gpsym"))
        .args(args)
        .output()
        .expect("run gpsym");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON report")
}

fn tless(id: u32) -> String {
    common::tless_models()
        .join(format!("obj_{id:06}.ply"))
        .display()
        .to_string()
}

/// `gpsym analyze obj_000028.ply --explain --json -`, run once for the tests that read it.
fn obj28_explained() -> &'static serde_json::Value {
    static REPORT: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    REPORT.get_or_init(|| {
        gpsym_json(&[
            "analyze",
            &tless(28),
            "--explain",
            "--no-certify",
            "--json",
            "-",
        ])
    })
}

/// A rejected candidate's `rejected_by` lists exactly its failing checks.
fn assert_rejected_by_its_failing_checks(e: &serde_json::Value) {
    let rejected_by = e["rejected_by"].as_array().expect("rejected_by");
    assert!(!rejected_by.is_empty(), "{e}");
    for c in e["checks"].as_array().expect("checks") {
        let fails = c["value"].as_f64() > c["bound"].as_f64();
        assert_eq!(fails, rejected_by.contains(&c["criterion"]), "{c}");
    }
}

#[test]
fn explain_names_the_criterion_that_rejects_obj_28s_quarter_turn() {
    let r = obj28_explained();
    // BOP: 2-fold about z, not 4-fold (docs/symmetry-test.md, "Why not one statistic").
    let evidence = r["symmetry_evidence"]
        .as_array()
        .expect("symmetry_evidence");
    assert_eq!(
        evidence.len(),
        r["symmetries"].as_array().map_or(0, |s| s.len())
    );
    let accepted = &evidence[0];
    assert_eq!(accepted["accepted"], true);
    assert_eq!(accepted["order"], 2);
    let margin = accepted["margin"].as_f64().expect("margin");
    assert!(margin > 0.0 && margin <= 1.0, "{accepted}");
    let near = r["near_symmetries"].as_array().expect("near_symmetries");
    let quarter = near
        .iter()
        .find(|e| e["order"] == 4 && e["axis"][2].as_f64().is_some_and(|z| z.abs() > 0.99))
        .unwrap_or_else(|| panic!("no 4-fold about z among {near:#?}"));
    assert_eq!(quarter["accepted"], false);
    assert!(
        quarter["margin"].as_f64().is_some_and(|m| m < 0.0),
        "{quarter}"
    );
    // The reasons are exactly the failing checks.
    assert_rejected_by_its_failing_checks(quarter);
    // Sorted: the best margin first.
    let margins: Vec<f64> = near.iter().filter_map(|e| e["margin"].as_f64()).collect();
    assert!(margins.windows(2).all(|w| w[0] >= w[1]), "{margins:?}");
}

#[test]
fn reports_without_explain_have_no_evidence_fields() {
    let r = gpsym_json(&["analyze", &tless(27), "--no-certify", "--json", "-"]);
    assert!(r.get("symmetry_evidence").is_none() && r.get("near_symmetries").is_none());
}

#[test]
fn tolerance_scales_every_criterion_and_can_loosen_a_rejected_flip_into_a_symmetry() {
    // obj 27's perpendicular flip is rejected (BOP: 4-fold about z only) with a margin of
    // about −0.23: loosening the criteria by 2 accepts it, tightening keeps it rejected.
    let category = |tol: &str| {
        gpsym_json(&[
            "analyze",
            &tless(27),
            "--no-certify",
            "--tolerance",
            tol,
            "--json",
            "-",
        ])["category"]
            .as_u64()
    };
    assert_eq!(category("1"), Some(2));
    assert_eq!(category("0.9"), Some(2));
    assert_eq!(category("2"), Some(5));
    let o = Command::new(env!("CARGO_BIN_EXE_gpsym"))
        .args(["analyze", &tless(27), "--tolerance", "0"])
        .output()
        .expect("run gpsym");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("0.1…10"));
}

/// Why a finite axis is not a surface of revolution: its continuous test is among the rejected
/// candidates (obj 28, 2-fold about z), with the criteria that reject it. On a 17-tooth gear the
/// continuous test passes, and order 17 beating its half step makes the axis finite: marked
/// `finite_order`.
#[test]
fn explain_says_why_a_finite_axis_is_not_continuous() {
    let r = obj28_explained();
    let near = r["near_symmetries"].as_array().expect("near_symmetries");
    let continuous = near
        .iter()
        .find(|e| e["test"] == "continuous")
        .unwrap_or_else(|| panic!("no continuous test among {near:#?}"));
    assert_eq!(continuous["accepted"], false, "{continuous}");
    assert!(continuous["order"].is_null(), "{continuous}");
    assert!(
        continuous["axis"][2]
            .as_f64()
            .is_some_and(|z| z.abs() > 0.99),
        "{continuous}"
    );
    assert!(
        continuous["margin"].as_f64().is_some_and(|m| m < 0.0),
        "{continuous}"
    );
    assert_rejected_by_its_failing_checks(continuous);

    use gpsym::symmetry::{AnalysisOptions, analyze};
    let gear = gpsym::mesh::families::high_order_objects(17)
        .into_iter()
        .find(|o| o.family == "gear")
        .expect("a 17-tooth gear");
    let a = analyze(
        &gear.mesh,
        &AnalysisOptions {
            explain: true,
            ..Default::default()
        },
    )
    .expect("analysis");
    assert_eq!(a.axes[0].order, Some(17), "{}", gear.name);
    let continuous = a
        .near_symmetries
        .iter()
        .find(|e| e.test == "continuous")
        .unwrap_or_else(|| {
            panic!(
                "{}: no continuous test in {:#?}",
                gear.name, a.near_symmetries
            )
        });
    assert_eq!(
        continuous.rejected_by,
        vec!["finite_order"],
        "{continuous:?}"
    );
}
