//! Pose-metric benchmarks (the SO(3) landscape's inner loops).
//!
//! `cargo bench --bench metric` (add `-- --quick` for a short run).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gpsym::gp::{GpMetric, GroupedPrimitives};
use gpsym::metric::{adds_batch, amgpd_batch, bop_symmetry_transforms, mssd, mssd_batch};
use gpsym::so3::super_fibonacci;
use nalgebra::{Isometry3, Point3, Vector3};

/// The cube-like 27-point GP: centroid, 6 face, 12 edge and 8 vertex directions.
fn cube_gp(c: Point3<f64>) -> GroupedPrimitives {
    let mut groups = vec![vec![c], Vec::new(), Vec::new(), Vec::new()];
    for x in [-1.0f64, 0.0, 1.0] {
        for y in [-1.0f64, 0.0, 1.0] {
            for z in [-1.0f64, 0.0, 1.0] {
                let nonzero = [x, y, z].iter().filter(|v| **v != 0.0).count();
                if nonzero > 0 {
                    groups[nonzero].push(c + Vector3::new(x, y, z).normalize() * 0.06);
                }
            }
        }
    }
    GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups,
    }
}

/// 1000 points on a capped cylinder (radius 30, height 80).
fn cylinder_points(n: usize) -> Vec<Point3<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 2.399_963_229_728_653;
            let z = (i as f64 + 0.5) / n as f64 - 0.5;
            Point3::new(30.0 * a.cos(), 30.0 * a.sin(), 80.0 * z)
        })
        .collect()
}

fn metrics(c: &mut Criterion) {
    let center = Point3::new(0.001, -0.002, 0.0);
    let gp = cube_gp(center);
    let rot6 = super_fibonacci(1_000_000);
    let mut g = c.benchmark_group("metric");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("amgpd_batch 10^6 rotations, 27-point cube GP", |b| {
        b.iter(|| amgpd_batch(black_box(&gp), &center, black_box(&rot6)))
    });

    let points = cylinder_points(1000);
    let origin = Point3::origin();
    let rot5 = super_fibonacci(100_000);
    g.bench_function("adds_batch 10^5 rotations x 1000 points", |b| {
        b.iter(|| adds_batch(black_box(&points), &origin, black_box(&rot5)))
    });

    let syms = bop_symmetry_transforms(&[], &[(Vector3::z(), Vector3::zeros())], 0.01);
    let rot4 = super_fibonacci(10_000);
    g.bench_function(
        "mssd_batch 10^4 rotations x 1000 points x 315 symmetries",
        |b| b.iter(|| mssd_batch(black_box(&points), &syms, &origin, black_box(&rot4))),
    );
    g.finish();

    let gt = Isometry3::new(Vector3::new(0.0, 0.0, 500.0), Vector3::new(0.1, 0.2, 0.3));
    let est = gt * Isometry3::rotation(Vector3::new(0.02, -0.01, 0.4));
    c.bench_function("mssd single, 1000 points x 315 symmetries", |b| {
        b.iter(|| mssd(black_box(&points), &syms, &gt, black_box(&est)))
    });
}

criterion_group!(benches, metrics);
criterion_main!(benches);
