use gpsym::mesh::Mesh;
use gpsym::symmetry::SymmetryTest;
use nalgebra::{Unit, UnitQuaternion, Vector3};
fn main() {
    let mesh = Mesh::load("../shared/data/tless/models/obj_000016.ply").unwrap();
    let (c, _) = mesh.centroid();
    let d = mesh.diameter();
    let t = SymmetryTest::new(&mesh, c, d, 100_000, 4000, 7);
    let dirs = gpsym::so3::fibonacci_sphere(6000);
    let t0 = std::time::Instant::now();
    let mut n = 0;
    for dd in &dirs {
        if dd.z <= 0.0 {
            continue;
        }
        for k in 2..=6 {
            let r = UnitQuaternion::from_axis_angle(
                &Unit::new_normalize(*dd),
                std::f64::consts::TAU / k as f64,
            );
            if t.truncated_mean(&r, &Vector3::zeros(), 24, 0.03, 0.024) < 0.024 {
                n += 1;
            }
        }
    }
    println!(
        "screen stage1 over hemisphere: {:?} passing {n}",
        t0.elapsed()
    );
    for (name, r) in [
        ("identity", UnitQuaternion::identity()),
        (
            "generic",
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 0.3, 0.2)), 2.0),
        ),
    ] {
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for _ in 0..10 {
            acc += t.truncated_mean(&r, &Vector3::zeros(), 4000, 0.03, f64::INFINITY);
        }
        println!(
            "{name} truncated_mean 40k queries: {:?} ({acc:.3})",
            t0.elapsed()
        );
        let t0 = std::time::Instant::now();
        for _ in 0..10 {
            acc += t.distances(&r, &Vector3::zeros(), 4000)[0];
        }
        println!("{name} distances 40k queries: {:?}", t0.elapsed());
    }
}
#[allow(dead_code)]
fn unused() {}
