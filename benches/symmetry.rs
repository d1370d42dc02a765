//! The symmetry test's hot path: the moved probe's nearest-target queries, on T-LESS obj 27
//! (100 000 target samples, 4 000 probe points, as `gpsym analyze` builds them).
//!
//! `cargo bench --bench symmetry` (add `-- --quick` for a short run). A turn of 1° about an
//! axis off the symmetry leaves most moved points within a grid block of the surface; a turn
//! of 10° sends most of them 1–10 % d off it, to the k-d tree.

mod data;

use criterion::{Criterion, criterion_group, criterion_main};
use data::tless;
use gpsym::symmetry::test::{DISTANCE_CAP, SymmetryTest};
use nalgebra::{UnitQuaternion, Vector3};
use std::hint::black_box;

fn queries(c: &mut Criterion) {
    let mesh = tless(27);
    let (center, _) = mesh.centroid();
    let diameter = mesh.diameter();
    let mut g = c.benchmark_group("symmetry test, T-LESS obj 27");
    g.sample_size(10);
    g.bench_function("SymmetryTest::new (100 000 targets, 4 000 probes)", |b| {
        b.iter(|| SymmetryTest::new(&mesh, center, diameter, 100_000, 4000, 1))
    });
    let test = SymmetryTest::new(&mesh, center, diameter, 100_000, 4000, 1);
    let axis = Vector3::new(1.0, 0.3, 0.2);
    let no_offset = Vector3::zeros();
    for angle_deg in [1.0f64, 10.0] {
        let r = UnitQuaternion::from_scaled_axis(axis.normalize() * angle_deg.to_radians());
        g.bench_function(
            format!("truncated_mean, 400 probes, cap 0.03 d, {angle_deg}° off"),
            |b| b.iter(|| test.truncated_mean(black_box(&r), &no_offset, 400, 0.03, f64::INFINITY)),
        );
        g.bench_function(
            format!("distances, 4 000 probes, cap {DISTANCE_CAP} d, {angle_deg}° off"),
            |b| b.iter(|| test.distances(black_box(&r), &no_offset, usize::MAX)),
        );
    }
    g.finish();
}

criterion_group!(benches, queries);
criterion_main!(benches);
