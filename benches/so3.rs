//! SO(3) sampling and neighbour-graph benchmarks.
//!
//! `cargo bench --bench so3` (add `-- --quick` for a short run).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gpsym::so3::{Neighbours, hopf_grid, super_fibonacci};

fn sampling(c: &mut Criterion) {
    c.bench_function("super_fibonacci 2^20", |b| {
        b.iter(|| super_fibonacci(black_box(1 << 20)))
    });
    c.bench_function("hopf_grid level 4 (294 912)", |b| {
        b.iter(|| hopf_grid(black_box(4)))
    });
}

fn neighbours(c: &mut Criterion) {
    let q5 = super_fibonacci(100_000);
    c.bench_function("Neighbours::build 10^5, k = 16", |b| {
        b.iter(|| Neighbours::build(black_box(&q5), 16))
    });
    let q6 = super_fibonacci(1_000_000);
    let mut g = c.benchmark_group("large");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    g.bench_function("Neighbours::build 10^6, k = 16", |b| {
        b.iter(|| Neighbours::build(black_box(&q6), 16))
    });
    g.bench_function("Neighbours::build 10^6, k = 12", |b| {
        b.iter(|| Neighbours::build(black_box(&q6), 12))
    });
    g.finish();
}

criterion_group!(benches, sampling, neighbours);
criterion_main!(benches);
