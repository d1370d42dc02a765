//! Landscape validation on hand-built grouped primitives with known minimum sets
//! (reference doc §1.5).

use std::f64::consts::PI;

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;

use super::*;
use crate::gp::{GpMetric, GroupedPrimitives};
use crate::so3::{Neighbours, covering_radius_deg, geodesic_angle, super_fibonacci};
use crate::symmetry::SymmetrySet;

/// A(M)GPD between the identity (ground truth) and each rotation about the origin, written
/// here from the paper's definition (not `crate::metric`): for each group, each GT point's
/// distance to the nearest rotated point of the same group; AGPD = mean of group means,
/// MGPD = max of group maxima.
fn gpd(gp: &GroupedPrimitives) -> impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64> + '_ {
    move |rots: &[UnitQuaternion<f64>]| {
        rots.par_iter()
            .map(|r| {
                let m = r.to_rotation_matrix();
                let mut acc: f64 = 0.0;
                for g in &gp.groups {
                    let moved: Vec<Point3<f64>> = g.iter().map(|p| m * p).collect();
                    let mut g_acc: f64 = 0.0;
                    for p in g {
                        let d = moved
                            .iter()
                            .map(|q| (p - q).norm())
                            .fold(f64::INFINITY, f64::min);
                        match gp.metric {
                            GpMetric::Agpd => g_acc += d,
                            GpMetric::Mgpd => g_acc = g_acc.max(d),
                        }
                    }
                    match gp.metric {
                        GpMetric::Agpd => acc += g_acc / g.len() as f64,
                        GpMetric::Mgpd => acc = acc.max(g_acc),
                    }
                }
                match gp.metric {
                    GpMetric::Agpd => acc / gp.groups.len() as f64,
                    GpMetric::Mgpd => acc,
                }
            })
            .collect()
    }
}

fn origin() -> Point3<f64> {
    Point3::origin()
}

fn cube_gp() -> GroupedPrimitives {
    let mut faces = Vec::new();
    let mut edges = Vec::new();
    let mut verts = Vec::new();
    for a in 0..3 {
        for s in [-1.0, 1.0] {
            let mut p = Vector3::zeros();
            p[a] = s;
            faces.push(Point3::from(p));
        }
    }
    for a in 0..3 {
        for s in [-1.0, 1.0] {
            for t in [-1.0, 1.0] {
                let mut p = Vector3::zeros();
                p[(a + 1) % 3] = s;
                p[(a + 2) % 3] = t;
                edges.push(Point3::from(p));
            }
        }
    }
    for x in [-1.0, 1.0] {
        for y in [-1.0, 1.0] {
            for z in [-1.0, 1.0] {
                verts.push(Point3::new(x, y, z));
            }
        }
    }
    GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![vec![origin()], faces, edges, verts],
    }
}

/// Closes a set of generators into a finite group (q ≡ −q).
fn close(gens: &[UnitQuaternion<f64>]) -> Vec<UnitQuaternion<f64>> {
    let mut g = vec![UnitQuaternion::identity()];
    let mut i = 0;
    while i < g.len() {
        for s in gens {
            let c = s * g[i];
            if !g.iter().any(|h| geodesic_angle(h, &c) < 1e-9) {
                g.push(c);
            }
        }
        i += 1;
    }
    g
}

fn set_of(discrete: Vec<UnitQuaternion<f64>>) -> SymmetrySet {
    SymmetrySet {
        center: origin(),
        discrete,
        continuous_axis: None,
        spherical: false,
    }
}

fn rot(axis: Vector3<f64>, deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), deg.to_radians())
}

struct Setup {
    samples: Vec<UnitQuaternion<f64>>,
    nb: Neighbours,
    cov: f64,
}

fn setup(n: usize) -> Setup {
    let samples = super_fibonacci(n);
    let nb = Neighbours::build(&samples, 12);
    let cov = covering_radius_deg(&samples, 20_000, 1);
    Setup { samples, nb, cov }
}

fn run(s: &Setup, gp: &GroupedPrimitives, set: &SymmetrySet, cat: u8) -> ValidateReport {
    let name = match gp.metric {
        GpMetric::Agpd => "AGPD",
        GpMetric::Mgpd => "MGPD",
    };
    match validate(&s.samples, &s.nb, gpd(gp), set, "test", cat, name, s.cov) {
        Ok(r) => r,
        Err(e) => panic!("validate failed: {e}"),
    }
}

fn summary(r: &ValidateReport) -> String {
    let mut s = format!(
        "{} minima, {} in ball, {} incorrect, {} missed, {} terminals, tol {:.2}°\n",
        r.minima.len(),
        r.minima_in_ball,
        r.incorrect_minima,
        r.missed_symmetries.len(),
        r.terminal_samples,
        r.tolerance_deg
    );
    for m in &r.minima {
        s += &format!(
            "  {:?} angle {:7.2}° value {:.5} dist {:.3}° ok {} terms {}\n",
            m.kind, m.angle_deg, m.value, m.distance_to_symmetry_deg, m.correct, m.terminal_samples
        );
    }
    s
}

#[test]
fn cube_agpd_has_33_minima_in_the_ball() {
    let gp = cube_gp();
    let group = close(&[rot(Vector3::z(), 90.0), rot(Vector3::x(), 90.0)]);
    assert_eq!(group.len(), 24);
    let set = set_of(group);
    for n in [30_000, 100_000] {
        let s = setup(n);
        let r = run(&s, &gp, &set, 5);
        let info = summary(&r);
        assert_eq!(r.point_minima, 24, "n = {n}: {info}");
        assert_eq!(r.minima_in_ball, 33, "n = {n}: {info}");
        assert_eq!(r.minima_summary(), "24 point minima (33 in the ball)");
        assert_eq!(r.incorrect_minima, 0, "n = {n}: {info}");
        assert!(r.missed_symmetries.is_empty(), "n = {n}: {info}");
        assert!(r.valid);
        assert!(r.worst_incorrect.is_none());
        // Refined minima sit on the group elements.
        for m in &r.minima {
            assert!(m.distance_to_symmetry_deg < 0.5, "n = {n}: {info}");
            assert!(m.value < 1e-2, "n = {n}: {info}");
        }
        // Counts per rotation angle: identity, 6 × 90°, 8 × 120°, 9 × 180°.
        let count = |deg: f64| {
            r.minima
                .iter()
                .filter(|m| (m.angle_deg - deg).abs() < 1.0)
                .count()
        };
        assert_eq!(
            (count(0.0), count(90.0), count(120.0), count(180.0)),
            (1, 6, 8, 9),
            "{info}"
        );
    }
}

fn pyramid_gp(metric: GpMetric, n: usize) -> GroupedPrimitives {
    let base = (0..n)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / n as f64;
            Point3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    GroupedPrimitives {
        metric,
        groups: vec![vec![origin()], vec![Point3::new(0.0, 0.0, 1.0)], base],
    }
}

/// At 5·10⁴ samples the MGPD landscape of an order-n pyramid shows exactly its n rotations
/// (1 + 2⌊n/2⌋ points in the ball). Denser sets (≥ 3·10⁵) also reach the tiny basins of
/// MGPD's genuine false minima (see `mgpd_square_pyramid_has_a_genuine_false_minimum`).
#[test]
fn pyramid_mgpd_minima_follow_the_order() {
    let s = setup(50_000);
    for n in [2usize, 4, 5, 6] {
        let gp = pyramid_gp(GpMetric::Mgpd, n);
        let set = set_of(close(&[rot(Vector3::z(), 360.0 / n as f64)]));
        assert_eq!(set.discrete.len(), n);
        let r = run(&s, &gp, &set, 2);
        let info = summary(&r);
        assert_eq!(r.incorrect_minima, 0, "order {n}: {info}");
        assert!(r.missed_symmetries.is_empty(), "order {n}: {info}");
        assert_eq!(r.point_minima, n, "order {n}: {info}");
        assert_eq!(r.minima_in_ball, 1 + 2 * (n / 2), "order {n}: {info}");
    }
}

#[test]
fn pyramid_agpd_has_an_incorrect_flip_minimum() {
    // Paper Fig. 1: with AGPD a single discrete axis leaves a false minimum (a half-turn about
    // a perpendicular axis, apex pointing down); MGPD removes it.
    let s = setup(50_000);
    let gp = pyramid_gp(GpMetric::Agpd, 4);
    let set = set_of(close(&[rot(Vector3::z(), 90.0)]));
    let r = run(&s, &gp, &set, 2);
    let info = summary(&r);
    assert!(r.incorrect_minima > 0, "{info}");
    assert!(!r.valid);
    let worst = r.worst_incorrect.as_ref().expect("an incorrect minimum");
    assert!((worst.angle_deg - 180.0).abs() < 1.0, "{info}");
    let v = Vector3::from(worst.rotation_vector_rad);
    assert!(v.z.abs() < 0.05 * v.norm(), "flip axis ⊥ z: {info}");
    assert!(r.missed_symmetries.is_empty(), "{info}");
}

#[test]
fn pyramid_mgpd_order_3_plateau_points_are_not_minima() {
    // With a unit apex and a unit base ring of 3 points, MGPD has curves of equal values at
    // exactly 1 (two base points tied at distance 1 = 2·sin 30°, the apex term below 1),
    // 75–82° from the symmetry set. Session 1 reported them as incorrect minima: nothing
    // within 2° of them is lower. They are plateau points: the plateau search follows the
    // flat curve to a lower point, and only the three rotations of the axis remain.
    let s = setup(50_000);
    let gp = pyramid_gp(GpMetric::Mgpd, 3);
    let set = set_of(close(&[rot(Vector3::z(), 120.0)]));
    let land = Landscape::evaluate(s.samples.clone(), gpd(&gp));
    let meta = ReportMeta {
        source: "pyramid 3".into(),
        category: 2,
        metric: "MGPD".into(),
        covering_radius_deg: s.cov,
    };
    let with = |polish: bool| {
        let opts = ValidateOptions {
            polish,
            ..ValidateOptions::default()
        };
        validate_landscape(&land, &s.nb, gpd(&gp), &set, &meta, &opts).expect("ok")
    };
    let old = with(false);
    let info = summary(&old);
    assert!(old.incorrect_minima > 0, "{info}");
    let worst = old.worst_incorrect.as_ref().expect("incorrect minimum");
    assert!((worst.value - 1.0).abs() < 1e-3, "{info}");
    assert!(worst.distance_to_symmetry_deg > 60.0, "{info}");
    let r = with(true);
    let info = summary(&r);
    assert!(r.missed_symmetries.is_empty(), "{info}");
    assert_eq!(r.incorrect_minima, 0, "{info}");
    assert_eq!(r.minima.iter().filter(|m| m.correct).count(), 3, "{info}");
}

#[test]
fn escape_and_confirmation_remove_stalls() {
    // Pure greedy descent + pattern search (escape, confirmation and polish off) stalls in
    // the cube's non-smooth AGPD valleys at 10^5 samples, k = 12; any one of the three stages
    // alone removes every false minimum.
    let s = setup(100_000);
    let gp = cube_gp();
    let set = set_of(close(&[rot(Vector3::z(), 90.0), rot(Vector3::x(), 90.0)]));
    let land = Landscape::evaluate(s.samples.clone(), gpd(&gp));
    let meta = ReportMeta {
        source: "cube".into(),
        category: 5,
        metric: "AGPD".into(),
        covering_radius_deg: s.cov,
    };
    let with = |escape: bool, confirm: bool, polish: bool| {
        let opts = ValidateOptions {
            escape_factor: if escape { 3.0 } else { 0.0 },
            confirm,
            polish,
            ..ValidateOptions::default()
        };
        validate_landscape(&land, &s.nb, gpd(&gp), &set, &meta, &opts).expect("ok")
    };
    let neither = with(false, false, false);
    assert!(neither.incorrect_minima > 0, "{}", summary(&neither));
    for (escape, confirm, polish) in [
        (true, false, false),
        (false, true, false),
        (false, false, true),
        (true, true, true),
    ] {
        let r = with(escape, confirm, polish);
        let info = summary(&r);
        assert_eq!(
            r.incorrect_minima, 0,
            "escape {escape} confirm {confirm} polish {polish}: {info}"
        );
        assert_eq!(
            r.minima_in_ball, 33,
            "escape {escape} confirm {confirm} polish {polish}: {info}"
        );
    }
}

#[test]
fn mgpd_square_pyramid_has_a_genuine_false_minimum() {
    // A finding: the 4-fold pyramid GP (unit apex, unit 4-point base ring) has non-strict
    // MGPD minima at value 2·sin(π/8) ≈ 0.7654 (base points tied at 45° from their nearest
    // rotated points), 54–62° from the symmetry set. The validator finds them at ≥ 3·10⁵
    // super-Fibonacci samples (6 at 3·10⁵, 14 at 10⁶). This rotation is one of them after a
    // long random search; nothing within 2° of it is lower (non-strict: whether its flat set
    // leads lower further away is what the plateau search of `polish_minima` decides).
    let gp = pyramid_gp(GpMetric::Mgpd, 4);
    let f = gpd(&gp);
    let limit = 2.0 * (PI / 8.0).sin();
    let q = UnitQuaternion::from_scaled_axis(Vector3::new(
        0.8611646718835201,
        -0.3567302451487755,
        2.2243554326085837,
    ));
    let v0 = f(&[q])[0];
    assert!((v0 - limit).abs() < 1e-6, "{v0}");
    let set = set_of(close(&[rot(Vector3::z(), 90.0)]));
    assert!(set.distance_rad(&q).to_degrees() > 50.0);
    let dirs = crate::so3::fibonacci_sphere(4000);
    for radius_deg in [1e-4, 0.01, 0.5, 2.0] {
        let c: Vec<UnitQuaternion<f64>> = dirs
            .iter()
            .map(|d| UnitQuaternion::from_scaled_axis(d * f64::to_radians(radius_deg)) * q)
            .collect();
        let lowest = f(&c).into_iter().fold(f64::INFINITY, f64::min);
        assert!(lowest > limit - 1e-9, "radius {radius_deg}°: {lowest}");
    }
}

#[test]
fn confirmation_dissolves_a_saddle_stall() {
    // At 10⁶ samples the asymmetric GP's descent once stalled 1.4° from the half-turn about x
    // (a saddle that descends only along the rotation angle, quadratically, while every
    // lateral move rises linearly). The randomised confirmation walks down to the identity;
    // a genuine minimum stays put.
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![origin()],
            vec![Point3::new(1.0, 0.0, 0.0)],
            vec![Point3::new(0.0, 1.0, 0.0)],
            vec![Point3::new(0.0, 0.0, 1.0)],
        ],
    };
    let f = gpd(&gp);
    let opts = MinimaOptions::from_covering_radius_deg(2.39);
    let start = |q: UnitQuaternion<f64>| Minimum {
        rotation: q,
        value: f(&[q])[0],
        sample: 0,
        terminals: vec![0],
        basin_samples: 1,
        refined: true,
        confirmed: false,
    };
    let stall = UnitQuaternion::from_scaled_axis(Vector3::new(
        3.1170003813727005,
        0.0002669420370682077,
        0.0001278483390330107,
    ));
    let mut m = vec![start(stall), start(UnitQuaternion::identity())];
    assert!(m[0].value > 0.99);
    confirm_minima(&mut m, &f, &opts);
    assert!(m[0].value < 1e-3, "{}", m[0].value);
    assert!(m[0].rotation.angle().to_degrees() < 0.5);
    assert!(m[1].rotation.angle() < 1e-12);
    assert!(m.iter().all(|x| x.confirmed));
}

#[test]
fn continuous_axis_gives_one_circle() {
    let s = setup(50_000);
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![vec![origin()], vec![Point3::new(0.0, 0.0, 1.0)]],
    };
    let mut set = SymmetrySet::trivial(origin());
    set.continuous_axis = Some(Vector3::z_axis());
    let r = run(&s, &gp, &set, 1);
    let info = summary(&r);
    assert_eq!(r.minima.len(), 1, "{info}");
    assert_eq!(r.minima[0].kind, MinimumKind::Circle, "{info}");
    assert!(r.minima[0].correct);
    assert_eq!(r.minima[0].circle_axis, Some([0.0, 0.0, 1.0]));
    assert!(r.missed_symmetries.is_empty());
    assert_eq!(r.minima_in_ball, 0);
    // Not "1 minima (0 in the ball)", which read as no minimum at all.
    assert_eq!(r.minima_summary(), "1 circle of minima");
    assert!(r.valid);
    // Every sample descends onto the circle.
    assert_eq!(r.minima[0].basin_samples, 50_000, "{info}");
}

#[test]
fn cylinder_gives_two_circles() {
    let s = setup(50_000);
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![origin()],
            vec![Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.0, -1.0)],
        ],
    };
    let mut set = set_of(vec![UnitQuaternion::identity(), rot(Vector3::x(), 180.0)]);
    set.continuous_axis = Some(Vector3::z_axis());
    let r = run(&s, &gp, &set, 4);
    let info = summary(&r);
    assert_eq!(r.minima.len(), 2, "{info}");
    assert!(
        r.minima
            .iter()
            .all(|m| m.kind == MinimumKind::Circle && m.correct)
    );
    assert!(r.missed_symmetries.is_empty());
    assert!(r.valid);

    // A cone's GP (one tip) validated against the cylinder's set misses the flip circle.
    let cone = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![vec![origin()], vec![Point3::new(0.0, 0.0, 1.0)]],
    };
    let r = run(&s, &cone, &set, 4);
    assert_eq!(r.missed_symmetries.len(), 1, "{}", summary(&r));
    assert_eq!(r.missed_symmetries[0].kind, MinimumKind::Circle);
    assert!((r.missed_symmetries[0].angle_deg - 180.0).abs() < 1e-6);
}

#[test]
fn sphere_is_everywhere() {
    let s = setup(20_000);
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![vec![origin()]],
    };
    let mut set = SymmetrySet::trivial(origin());
    set.spherical = true;
    let r = run(&s, &gp, &set, 3);
    assert_eq!(r.minima.len(), 1);
    assert_eq!(r.minima[0].kind, MinimumKind::Everywhere);
    assert!(r.valid);
    let json = serde_json::to_value(&r).expect("serialise");
    assert_eq!(json["minima"][0]["kind"], "everywhere");

    // The same flat landscape for an asymmetric object is one incorrect "everywhere" minimum.
    let r = run(&s, &gp, &SymmetrySet::trivial(origin()), 0);
    assert_eq!(r.incorrect_minima, 1);
    assert!(r.minima[0].distance_to_symmetry_deg > 170.0);
}

#[test]
fn asymmetric_has_only_the_identity() {
    let s = setup(50_000);
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![origin()],
            vec![Point3::new(1.0, 0.0, 0.0)],
            vec![Point3::new(0.0, 1.0, 0.0)],
            vec![Point3::new(0.0, 0.0, 1.0)],
        ],
    };
    let r = run(&s, &gp, &SymmetrySet::trivial(origin()), 0);
    let info = summary(&r);
    assert_eq!(r.minima.len(), 1, "{info}");
    assert_eq!(r.minima_in_ball, 1);
    assert_eq!(r.minima[0].kind, MinimumKind::Point);
    assert!(r.minima[0].angle_deg < 0.2, "{info}");
    assert!(r.valid);
}

#[test]
fn report_has_the_contract_fields() {
    let s = setup(5_000);
    let gp = cube_gp();
    let set = set_of(close(&[rot(Vector3::z(), 90.0), rot(Vector3::x(), 90.0)]));
    let r = run(&s, &gp, &set, 5);
    let json = serde_json::to_value(&r).expect("serialise");
    for key in [
        "source",
        "category",
        "metric",
        "samples",
        "minima",
        "incorrect_minima",
        "missed_symmetries",
        "covering_radius_deg",
        "timings_ms",
        "minima_in_ball",
        "tolerance_deg",
        "worst_incorrect",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    let m = &json["minima"][0];
    for key in [
        "kind",
        "rotation_vector_rad",
        "angle_deg",
        "value",
        "distance_to_symmetry_deg",
        "correct",
    ] {
        assert!(m.get(key).is_some(), "minimum lacks {key}");
    }
    assert_eq!(json["metric"], "AGPD");
    assert_eq!(json["samples"], 5000);
    assert!(json["timings_ms"]["descent"].as_f64().is_some());
    assert!(json["timings_ms"]["evaluate"].as_f64().is_some());
}

#[test]
fn descent_is_deterministic_and_terminates_on_plateaus() {
    let q = super_fibonacci(4000);
    let nb = Neighbours::build(&q, 12);
    // Exact plateau with a small dip: every path ends in finitely many steps.
    let values: Vec<f64> = q
        .iter()
        .map(|r| (r.angle() - 1.0).clamp(0.0, 0.5))
        .collect();
    let a = Descent::run(&values, &nb);
    let b = Descent::run(&values, &nb);
    assert_eq!(a, b);
    for i in [0usize, 17, 999, 3999] {
        let p = a.path(i);
        assert_eq!(*p.last().expect("path"), a.terminal[i]);
        assert!(p.len() < 4000);
    }
    let total: u32 = a.basin.iter().sum();
    assert_eq!(total, 4000);
    // A single smooth bowl: one terminal.
    let bowl: Vec<f64> = q.iter().map(|r| r.angle()).collect();
    let d = Descent::run(&bowl, &nb);
    assert_eq!(d.minima.len(), 1);
    assert!(q[d.minima[0] as usize].angle() < 0.3);
}

#[test]
fn landscape_helpers() {
    let q = super_fibonacci(100);
    let l = Landscape::evaluate(q.clone(), |r: &[UnitQuaternion<f64>]| {
        vec![1.0; r.len() - 1]
    });
    assert!(l.values[99].is_nan());
    assert!(Landscape::from_values(q.clone(), vec![0.0; 3]).is_err());
    let l = Landscape::from_values(q, (0..100).map(f64::from).collect()).expect("lengths");
    assert_eq!(l.value_range(), (0.0, 99.0));
    assert_eq!(l.rotation_vectors().len(), 100);
    let sw = sweep(&Vector3::z_axis(), 36, |r: &[UnitQuaternion<f64>]| {
        r.iter().map(|q| q.angle()).collect()
    });
    assert_eq!(sw.len(), 37);
    assert_eq!(sw[0].0, 0.0);
    assert!((sw[36].0 - 360.0).abs() < 1e-12);
    assert!((sw[18].1 - PI).abs() < 1e-9);
}

/// Robustness sweep over sample sets and k (slow: `cargo test --lib cube_many_sizes --
/// --ignored --nocapture`). All 14 combinations give 24 points / 33 in the ball.
#[test]
#[ignore]
fn cube_many_sizes() {
    let gp = cube_gp();
    let set = set_of(close(&[rot(Vector3::z(), 90.0), rot(Vector3::x(), 90.0)]));
    for (name, samples) in [
        ("sf 4096", super_fibonacci(4096)),
        ("sf 10^4", super_fibonacci(10_000)),
        ("hopf 2", crate::so3::hopf_grid(2)),
        ("hopf 3", crate::so3::hopf_grid(3)),
        ("sf 3*10^5", super_fibonacci(300_000)),
        ("hopf 4", crate::so3::hopf_grid(4)),
        ("sf 10^6", super_fibonacci(1_000_000)),
    ] {
        for k in [12, 20] {
            let nb = Neighbours::build(&samples, k);
            let cov = covering_radius_deg(&samples, 20_000, 1);
            let r = validate(&samples, &nb, gpd(&gp), &set, "t", 5, "AGPD", cov).expect("ok");
            println!(
                "{name} k {k}: cov {cov:.2} points {} ball {} incorrect {} missed {} terminals {} timings {:?}",
                r.point_minima,
                r.minima_in_ball,
                r.incorrect_minima,
                r.missed_symmetries.len(),
                r.terminal_samples,
                r.timings_ms
            );
        }
    }
}

/// Robustness sweep of the other categories (slow: `cargo test --release --lib other_sizes --
/// --ignored --nocapture`).
#[test]
#[ignore]
fn other_sizes() {
    let cyl = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![origin()],
            vec![Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.0, -1.0)],
        ],
    };
    let mut cyl_set = set_of(vec![UnitQuaternion::identity(), rot(Vector3::x(), 180.0)]);
    cyl_set.continuous_axis = Some(Vector3::z_axis());
    let pyr = pyramid_gp(GpMetric::Mgpd, 4);
    let pyr_set = set_of(close(&[rot(Vector3::z(), 90.0)]));
    let asym = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![origin()],
            vec![Point3::new(1.0, 0.0, 0.0)],
            vec![Point3::new(0.0, 1.0, 0.0)],
            vec![Point3::new(0.0, 0.0, 1.0)],
        ],
    };
    for n in [4096usize, 30_000, 300_000, 1_000_000] {
        let s = setup(n);
        for (name, gp, set) in [
            ("cylinder", &cyl, &cyl_set),
            ("pyramid4 MGPD", &pyr, &pyr_set),
            ("asym", &asym, &SymmetrySet::trivial(origin())),
        ] {
            let r = run(&s, gp, set, 0);
            println!(
                "n {n} {name}: records {} points {} ball {} incorrect {} missed {} minima_ms {:.1}",
                r.minima.len(),
                r.point_minima,
                r.minima_in_ball,
                r.incorrect_minima,
                r.missed_symmetries.len(),
                r.timings_ms.get("minima").copied().unwrap_or(0.0)
            );
            if r.incorrect_minima > 0 {
                println!(
                    "{} confirm {:?} ms",
                    summary(&r),
                    r.timings_ms.get("confirm")
                );
            }
        }
    }
}

fn minimum_at(q: UnitQuaternion<f64>, value: f64) -> Minimum {
    Minimum {
        rotation: q,
        value,
        sample: 0,
        terminals: vec![0],
        basin_samples: 1,
        refined: true,
        confirmed: false,
    }
}

#[test]
fn plateau_flood_fill_removes_false_plateau_minima() {
    // A bowl of radius 1 rad around the identity on an exactly flat plateau, then the same
    // plateau with rounding-level noise. Greedy descent drains exact ties towards smaller
    // indices only, so plateau samples whose neighbours all have larger indices became false
    // minima; the plateau flood fill sends them to the bowl.
    let s = setup(20_000);
    let clean: Vec<f64> = s.samples.iter().map(|q| q.angle().min(1.0)).collect();
    let noisy: Vec<f64> = clean
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if v >= 1.0 {
                v + 1e-9 * ((i * 7919) % 101) as f64
            } else {
                v
            }
        })
        .collect();
    let unused = |r: &[UnitQuaternion<f64>]| vec![f64::NAN; r.len()];
    for (values, tol) in [(clean, 0.0), (noisy, 1e-6)] {
        let land = Landscape::from_values(s.samples.clone(), values).expect("lengths");
        let descent = Descent::run(&land.values, &s.nb);
        let mut opts = MinimaOptions::from_covering_radius_deg(s.cov);
        opts.escape_radius_rad = 0.0;
        opts.refine = false;
        opts.plateau = false;
        let old = find_minima(&land, &descent, &s.nb, unused, &opts);
        assert!(old.len() > 1, "old descent: {} minima", old.len());
        assert!(old.iter().any(|m| m.value >= 1.0));
        opts.plateau = true;
        opts.plateau_tol = tol;
        let new = find_minima(&land, &descent, &s.nb, unused, &opts);
        assert_eq!(
            new.len(),
            1,
            "tol {tol}: {:?}",
            new.iter().map(|m| m.value).collect::<Vec<_>>()
        );
        assert!(new[0].value < 0.1);
        assert_eq!(new[0].basin_samples, s.samples.len());
    }
}

#[test]
fn sphere_descent_leaves_a_thin_saddle() {
    // A thin asymmetric GP (primitives at 10, 1, 1 along x, y, z), like the YCB banana: near
    // the half-turn about the long axis AGPD descends only inside a cone a fraction of a
    // degree wide about the rotation about x (every lateral move costs the long tip), so a
    // stall there is a saddle. Sphere descent walks it down to the identity; the identity,
    // a genuine minimum, stays put.
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![origin()],
            vec![Point3::new(10.0, 0.0, 0.0)],
            vec![Point3::new(0.0, 1.0, 0.0)],
            vec![Point3::new(0.0, 0.0, 1.0)],
        ],
    };
    let f = gpd(&gp);
    let stall = rot(Vector3::new(1.0, 0.002, -0.001), 179.0);
    let v = f(&[stall])[0];
    assert!(v > 0.9, "{v}");
    let mut m = vec![
        minimum_at(stall, v),
        minimum_at(UnitQuaternion::identity(), 0.0),
    ];
    polish_minima(&mut m, &f, &PolishOptions::from_covering_radius_deg(5.3));
    assert!(m[0].value < 0.01, "{}", m[0].value);
    assert!(m[0].rotation.angle().to_degrees() < 1.0);
    assert_eq!(m[1].rotation, UnitQuaternion::identity());
}

/// Rotation-vector coordinates near the identity.
fn rv(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.scaled_axis()
}

#[test]
fn plateau_search_leaves_a_flat_curve_with_an_exit() {
    // f = 1 along the segment x ∈ [−0.5, 0] of the x axis (rotation vectors), rising steeply
    // off it, and descending for x > 0: the start is a plateau point, not a minimum. Sphere
    // descent alone cannot see the exit 0.3 rad away; the plateau search reaches it.
    let f = |r: &[UnitQuaternion<f64>]| -> Vec<f64> {
        r.iter()
            .map(|q| {
                let v = rv(q);
                1.0 - v.x.clamp(0.0, 0.2) + (v.x + 0.5).min(0.0).abs() + 10.0 * v.yz().norm()
            })
            .collect()
    };
    let start = UnitQuaternion::from_scaled_axis(Vector3::new(-0.3, 0.0, 0.0));
    let mut opts = PolishOptions::from_covering_radius_deg(5.3);
    let mut m = vec![minimum_at(start, 1.0)];
    polish_minima(&mut m, f, &opts);
    assert_eq!(m[0].rotation, start, "no plateau search: stays");
    opts.flat_tol = 0.25 * 10.0 * opts.lattice_step_rad;
    polish_minima(&mut m, f, &opts);
    assert!(m[0].value < 0.81, "{}", m[0].value);
    assert!(rv(&m[0].rotation).x > 0.19);
}

#[test]
fn plateau_search_keeps_a_genuine_flat_minimum() {
    // The same flat segment, rising at both ends: a genuine (non-strict) minimum stays.
    let f = |r: &[UnitQuaternion<f64>]| -> Vec<f64> {
        r.iter()
            .map(|q| {
                let v = rv(q);
                1.0 + (v.x.abs() - 0.2).max(0.0) + 10.0 * v.yz().norm()
            })
            .collect()
    };
    let start = UnitQuaternion::from_scaled_axis(Vector3::new(0.05, 0.0, 0.0));
    let mut opts = PolishOptions::from_covering_radius_deg(5.3);
    opts.flat_tol = 0.25 * 10.0 * opts.lattice_step_rad;
    let mut m = vec![minimum_at(start, 1.0)];
    polish_minima(&mut m, f, &opts);
    assert_eq!(m[0].rotation, start);
    assert_eq!(m[0].value, 1.0);
}
