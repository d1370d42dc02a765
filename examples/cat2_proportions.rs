//! Study: for a category-2 GP (axis tip at `a`, `n` auxiliary points at radius `b`, the ring
//! at height `h` along the axis), which tip/ring ratios a/b give an MGPD landscape whose
//! minima are all correct? Prints the number of incorrect minima per order (rows) and ratio
//! (columns), one table per ring height h/b; docs/validation.md.
//!
//! `cargo run --release --example cat2_proportions -- [SAMPLES] [RATIO,…] [MAX_ORDER] [HEIGHT,…]`
//!
//! gpsym's own GPs put the ring in the plane through the centroid (h = 0, the default); the
//! heights show what a GP with its ring off that plane (a hand-made or imported one) risks.

use gpsym::gp::GroupedPrimitives;
use gpsym::landscape::validate;
use gpsym::metric::mgpd_batch;
use gpsym::validate::SampleSet;
use nalgebra::UnitQuaternion;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |i: usize| std::env::args().nth(i);
    let list = |i: usize, default: Vec<f64>| -> Vec<f64> {
        arg(i)
            .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
            .unwrap_or(default)
    };
    let n_samples: usize = arg(1).and_then(|s| s.parse().ok()).unwrap_or(50_000);
    let ratios = list(
        2,
        vec![
            0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0,
        ],
    );
    let max_order: u32 = arg(3).and_then(|s| s.parse().ok()).unwrap_or(8);
    let heights = list(4, vec![0.0]);
    let set = SampleSet::new(n_samples, 12);
    for &height in &heights {
        println!("ring height h/b = {height}");
        print!("n \\ a/b");
        for r in &ratios {
            print!(" {r:>5}");
        }
        println!();
        for n in 2..=max_order {
            print!("{n:>7}");
            for &r in &ratios {
                let (gp, sym) = GroupedPrimitives::ideal_discrete_with_ring_height(n, r, height);
                let c = sym.center;
                let report = validate(
                    &set.samples,
                    &set.neighbours,
                    |rs: &[UnitQuaternion<f64>]| mgpd_batch(&gp, &c, rs),
                    &sym,
                    "ideal category-2 GP",
                    2,
                    "MGPD",
                    set.covering_radius_deg,
                )?;
                print!(" {:>5}", report.incorrect_minima);
            }
            println!();
        }
    }
    Ok(())
}
