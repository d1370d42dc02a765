//! Landscape validation benchmarks: greedy descent, minima (escape, clustering, refinement)
//! and classification on a synthetic cube AGPD landscape, values precomputed.
//!
//! `cargo bench --bench landscape` (add `-- --quick` for a short run).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gpsym::landscape::{
    Descent, Landscape, MinimaOptions, ReportMeta, ValidateOptions, find_minima, validate_landscape,
};
use gpsym::so3::{Neighbours, super_fibonacci};
use gpsym::symmetry::SymmetrySet;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// The cube's grouped primitives (centroid, 6 faces, 12 edges, 8 vertices), unit half-side.
fn cube_groups() -> Vec<Vec<Point3<f64>>> {
    let mut faces = Vec::new();
    let mut edges = Vec::new();
    let mut verts = Vec::new();
    for a in 0..3 {
        for s in [-1.0, 1.0] {
            let mut p = Vector3::zeros();
            p[a] = s;
            faces.push(Point3::from(p));
            for t in [-1.0, 1.0] {
                let mut e = Vector3::zeros();
                e[(a + 1) % 3] = s;
                e[(a + 2) % 3] = t;
                edges.push(Point3::from(e));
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
    vec![vec![Point3::origin()], faces, edges, verts]
}

/// AGPD(I, R) for every rotation (mean over groups of the mean nearest-point distance).
fn agpd(groups: &[Vec<Point3<f64>>], rots: &[UnitQuaternion<f64>]) -> Vec<f64> {
    rots.par_iter()
        .map(|r| {
            let m = r.to_rotation_matrix();
            groups
                .iter()
                .map(|g| {
                    let moved: Vec<Point3<f64>> = g.iter().map(|p| m * p).collect();
                    g.iter()
                        .map(|p| {
                            moved
                                .iter()
                                .map(|q| (p - q).norm())
                                .fold(f64::INFINITY, f64::min)
                        })
                        .sum::<f64>()
                        / g.len() as f64
                })
                .sum::<f64>()
                / groups.len() as f64
        })
        .collect()
}

/// The octahedral group (24 rotations).
fn octahedral() -> Vec<UnitQuaternion<f64>> {
    let gens = [
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    ];
    let mut g = vec![UnitQuaternion::identity()];
    let mut i = 0;
    while i < g.len() {
        for s in &gens {
            let c = s * g[i];
            if !g.iter().any(|h| h.angle_to(&c) < 1e-9) {
                g.push(c);
            }
        }
        i += 1;
    }
    g
}

/// Covering radii of super-Fibonacci sets (reference doc §7.2 / measured).
fn covering_deg(n: usize) -> f64 {
    if n >= 1_000_000 { 2.43 } else { 5.3 }
}

fn bench_size(c: &mut Criterion, n: usize, label: &str) {
    let groups = cube_groups();
    let distance = |r: &[UnitQuaternion<f64>]| agpd(&groups, r);
    let samples = super_fibonacci(n);
    let nb = Neighbours::build(&samples, 12);
    let land = Landscape::evaluate(samples, distance);
    let set = SymmetrySet {
        center: Point3::origin(),
        discrete: octahedral(),
        continuous_axis: None,
        spherical: false,
    };
    let cov = covering_deg(n);
    let meta = ReportMeta {
        source: "synthetic cube".into(),
        category: 5,
        metric: "AGPD".into(),
        covering_radius_deg: cov,
    };
    let opts = MinimaOptions::from_covering_radius_deg(cov);
    let mut g = c.benchmark_group(label);
    if n >= 1_000_000 {
        g.sample_size(10).measurement_time(Duration::from_secs(10));
    }
    g.bench_function("descent", |b| {
        b.iter(|| Descent::run(black_box(&land.values), &nb))
    });
    g.bench_function("descent + minima", |b| {
        b.iter(|| {
            let d = Descent::run(black_box(&land.values), &nb);
            find_minima(&land, &d, &nb, distance, &opts)
        })
    });
    g.bench_function("validate_landscape (descent + minima + classify)", |b| {
        b.iter(|| {
            validate_landscape(
                black_box(&land),
                &nb,
                distance,
                &set,
                &meta,
                &ValidateOptions::default(),
            )
        })
    });
    g.finish();
}

/// One validation from nothing, as `gpsym validate` runs it: `n` super-Fibonacci rotations with
/// their graph and covering radius, the landscape of `distance`, then descent, minima and
/// classification. `(source, category, metric)` name the report.
fn from_nothing(
    n: usize,
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    set: &SymmetrySet,
    (source, category, metric): (&str, u8, &str),
    opts: &ValidateOptions,
) -> gpsym::Result<gpsym::landscape::ValidateReport> {
    let s = gpsym::validate::SampleSet::new(n, 12);
    let land = Landscape::evaluate(s.samples.clone(), &distance);
    let meta = ReportMeta {
        source: source.into(),
        category,
        metric: metric.into(),
        covering_radius_deg: s.covering_radius_deg,
    };
    validate_landscape(&land, &s.neighbours, &distance, set, &meta, opts)
}

/// The complete pipeline of one object from nothing: super-Fibonacci sampling, neighbour
/// graph, covering radius, evaluation, descent, minima (plateaus, escape, refinement),
/// confirmation, polish and classification. The number the 2 s target refers to.
fn pipeline(c: &mut Criterion) {
    let gp = gpsym::gp::GroupedPrimitives {
        metric: gpsym::gp::GpMetric::Agpd,
        groups: cube_groups(),
    };
    let origin = Point3::origin();
    // The batched f32 kernel `gpsym validate` uses.
    let distance = |r: &[UnitQuaternion<f64>]| gpsym::metric::amgpd_batch(&gp, &origin, r);
    let set = SymmetrySet {
        center: Point3::origin(),
        discrete: octahedral(),
        continuous_axis: None,
        spherical: false,
    };
    let mut g = c.benchmark_group("pipeline 10^6");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function(
        "sample + graph + evaluate + descent + minima + classify",
        |b| {
            b.iter(|| {
                from_nothing(
                    1_000_000,
                    distance,
                    &set,
                    ("synthetic cube", 5, "AGPD"),
                    &ValidateOptions::default(),
                )
            })
        },
    );
    g.finish();
}

/// An ADD-S validation from nothing: 10^5 super-Fibonacci rotations, 1000 surface points of a
/// square pyramid (C4: ADD-S has wrong minima at its flips, so sphere descent runs on them),
/// with the ADD-S defaults of `ValidationOptions::for_loss` (no confirmation, no plateau fill).
fn adds_pipeline(c: &mut Criterion) {
    let mesh = gpsym::mesh::shapes::pyramid(4, 40.0, 60.0);
    let points = mesh.sample_surface(1000, 0xadd5).points;
    let center = mesh.centroid().0;
    let distance = |r: &[UnitQuaternion<f64>]| gpsym::metric::adds_batch(&points, &center, r);
    let set = SymmetrySet {
        center,
        discrete: (0..4)
            .map(|k| {
                UnitQuaternion::from_axis_angle(
                    &nalgebra::Vector3::z_axis(),
                    std::f64::consts::FRAC_PI_2 * k as f64,
                )
            })
            .collect(),
        continuous_axis: None,
        spherical: false,
    };
    let opts = gpsym::validate::ValidationOptions::for_loss(gpsym::validate::LossKind::Adds);
    let mut g = c.benchmark_group("adds 10^5 x 1000 points");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    g.bench_function(
        "sample + graph + evaluate + descent + minima + polish + classify",
        |b| {
            b.iter(|| {
                from_nothing(
                    100_000,
                    distance,
                    &set,
                    ("square pyramid", 2, "ADD-S"),
                    &opts.minima,
                )
            })
        },
    );
    g.finish();
}

fn landscape(c: &mut Criterion) {
    bench_size(c, 100_000, "landscape 10^5");
    bench_size(c, 1_000_000, "landscape 10^6");
    pipeline(c);
    adds_pipeline(c);
}

criterion_group!(benches, landscape);
criterion_main!(benches);
