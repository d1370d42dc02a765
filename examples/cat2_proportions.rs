//! Study: for a category-2 GP (axis tip of length `a`, `n` auxiliary points at radius `b`),
//! which tip/ring ratios a/b give an MGPD landscape whose minima are all correct?
use gpsym::gp::{GpMetric, GroupedPrimitives};
use gpsym::landscape::validate;
use gpsym::metric::mgpd_batch;
use gpsym::so3::{covering_radius_deg, super_fibonacci, Neighbours};
use gpsym::symmetry::SymmetrySet;
use nalgebra::{Point3, UnitQuaternion, Vector3};

fn main() {
    let n_samples: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(50_000);
    let samples = super_fibonacci(n_samples);
    let nb = Neighbours::build(&samples, 12);
    let cov = covering_radius_deg(&samples, 2000, 11);
    let ratios: Vec<f64> = std::env::args()
        .nth(2)
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or(vec![
            0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0,
        ]);
    let n_max: u32 = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    print!("n \\ a/b");
    for &r in &ratios {
        print!(" {r:>5}");
    }
    println!();
    for n in 2..=n_max {
        print!("{n:>7}");
        for &r in &ratios {
            let c = Point3::origin();
            let e = Vector3::z_axis();
            let ring: Vec<Point3<f64>> = (0..n)
                .map(|k| {
                    let phi = std::f64::consts::TAU * k as f64 / n as f64;
                    Point3::new(phi.cos(), phi.sin(), 0.0)
                })
                .collect();
            let gp = GroupedPrimitives {
                metric: GpMetric::Mgpd,
                groups: vec![vec![c], vec![Point3::new(0.0, 0.0, r)], ring],
            };
            let set = SymmetrySet {
                center: c,
                discrete: (0..n)
                    .map(|k| {
                        UnitQuaternion::from_axis_angle(
                            &e,
                            std::f64::consts::TAU * k as f64 / n as f64,
                        )
                    })
                    .collect(),
                continuous_axis: None,
                spherical: false,
            };
            let rep = validate(
                &samples,
                &nb,
                |rs: &[UnitQuaternion<f64>]| mgpd_batch(&gp, &c, rs),
                &set,
                "toy",
                2,
                "MGPD",
                cov,
            )
            .unwrap();
            print!(" {:>5}", rep.incorrect_minima);
        }
        println!();
    }
}
