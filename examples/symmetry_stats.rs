//! Calibration tool: distance statistics and slippage share of given rotations.
//! `cargo run --release --example symmetry_stats -- MESH  ax ay az n  [ax ay az n ...]`
use gpsym::mesh::Mesh;
use gpsym::symmetry::SymmetryTest;
use nalgebra::{Unit, UnitQuaternion, Vector3};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mesh = Mesh::load(&a[1]).unwrap();
    let (c, _) = mesh.centroid();
    let d = mesh.diameter();
    let t = SymmetryTest::new(&mesh, c, d, 100_000, 4000, 7);
    println!("floor {:.4}", t.noise_floor);
    for i in (2..a.len()).step_by(4) {
        let ax = Unit::new_normalize(Vector3::new(
            a[i].parse().unwrap(),
            a[i + 1].parse().unwrap(),
            a[i + 2].parse().unwrap(),
        ));
        let n: f64 = a[i + 3].parse().unwrap();
        let r = UnitQuaternion::from_axis_angle(&ax, std::f64::consts::TAU / n);
        let s = t.stats(&r, &Vector3::zeros());
        println!(
            "{:?} n={n}: med {:.4} ({:.2}x) w1 {:.3} w4 {:.3} mod {:.3} mean {:.4} far8 {:.3} far6 {:.3} slip {:?}",
            ax.as_ref(),
            s.median,
            s.median / t.noise_floor,
            s.within_1pct,
            s.within_4pct,
            s.within_4pct - s.within_1pct,
            s.mean,
            1.0 - s.within(0.08),
            1.0 - s.within(0.095),
            t.slip_share(&ax, &Vector3::zeros(), 5f64.to_radians())
        );
    }
}
