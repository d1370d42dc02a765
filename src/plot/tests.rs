//! PNG output checks.

use std::path::Path;

use nalgebra::{Point3, UnitQuaternion, Vector3};

use super::*;
use crate::gp::{GpMetric, GroupedPrimitives};
use crate::landscape::{Landscape, sweep, validate};
use crate::so3::{Neighbours, super_fibonacci};
use crate::symmetry::SymmetrySet;

/// Checks the PNG signature and the IHDR size; returns the file length.
fn check_png(path: &Path, size: (u32, u32)) -> usize {
    let bytes = std::fs::read(path).expect("png written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    assert_eq!((w, h), size);
    assert_eq!(&bytes[bytes.len() - 8..bytes.len() - 4], b"IEND");
    bytes.len()
}

/// Square pyramid GP (apex + 4-point base ring) and its AGPD / MGPD, ground truth identity.
fn pyramid(metric: GpMetric) -> GroupedPrimitives {
    let base = (0..4)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 * i as f64;
            Point3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.0)
        })
        .collect();
    GroupedPrimitives {
        metric,
        groups: vec![
            vec![Point3::origin()],
            vec![Point3::new(0.0, 0.0, 0.05)],
            base,
        ],
    }
}

fn gpd(gp: &GroupedPrimitives) -> impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64> + '_ {
    move |rots| {
        rots.iter()
            .map(|r| {
                let per_group: Vec<f64> = gp
                    .groups
                    .iter()
                    .map(|g| {
                        let d: Vec<f64> = g
                            .iter()
                            .map(|p| {
                                g.iter()
                                    .map(|q| (p - r * q).norm())
                                    .fold(f64::INFINITY, f64::min)
                            })
                            .collect();
                        match gp.metric {
                            GpMetric::Agpd => d.iter().sum::<f64>() / d.len() as f64,
                            GpMetric::Mgpd => d.iter().copied().fold(0.0, f64::max),
                        }
                    })
                    .collect();
                match gp.metric {
                    GpMetric::Agpd => per_group.iter().sum::<f64>() / per_group.len() as f64,
                    GpMetric::Mgpd => per_group.iter().copied().fold(0.0, f64::max),
                }
            })
            .collect()
    }
}

fn out_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

#[test]
fn validation_png_is_written() {
    let dir = out_dir();
    // Keep a copy for eyeballing when asked to.
    let keep = std::env::var_os("GPSYM_PLOT_DIR");
    let gp = pyramid(GpMetric::Agpd);
    let samples = super_fibonacci(20_000);
    let nb = Neighbours::build(&samples, 12);
    let set = SymmetrySet {
        center: Point3::origin(),
        discrete: (0..4)
            .map(|i| {
                UnitQuaternion::from_axis_angle(
                    &Vector3::z_axis(),
                    std::f64::consts::FRAC_PI_2 * i as f64,
                )
            })
            .collect(),
        continuous_axis: None,
        spherical: false,
    };
    let report = validate(
        &samples,
        &nb,
        gpd(&gp),
        &set,
        "square pyramid",
        2,
        "AGPD",
        8.0,
    )
    .expect("validate");
    assert!(report.incorrect_minima > 0, "AGPD keeps the flip minimum");
    let land = Landscape::evaluate(samples, gpd(&gp));
    let path = dir.path().join("sub").join("validation.png");
    plot_validation_report(&path, &gp, &land, &report, &set).expect("plot");
    let len = check_png(&path, (1800, 600));
    assert!(len > 50_000, "non-trivial PNG: {len} bytes");
    // No temporary file is left behind.
    let left: Vec<_> = std::fs::read_dir(path.parent().expect("dir"))
        .expect("read dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    if let Some(k) = &keep {
        let _ = std::fs::copy(&path, Path::new(k).join("validation.png"));
    }
}

#[test]
fn validation_png_handles_circles_and_everywhere() {
    let dir = out_dir();
    let gp = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![
            vec![Point3::origin()],
            vec![Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.0, -1.0)],
        ],
    };
    let samples = super_fibonacci(10_000);
    let nb = Neighbours::build(&samples, 12);
    let mut set = SymmetrySet::trivial(Point3::origin());
    set.discrete.push(UnitQuaternion::from_axis_angle(
        &Vector3::x_axis(),
        std::f64::consts::PI,
    ));
    set.continuous_axis = Some(Vector3::z_axis());
    let report =
        validate(&samples, &nb, gpd(&gp), &set, "cylinder", 4, "AGPD", 11.0).expect("validate");
    let land = Landscape::evaluate(samples.clone(), gpd(&gp));
    let path = dir.path().join("cyl.png");
    plot_validation_report(&path, &gp, &land, &report, &set).expect("plot");
    check_png(&path, (1800, 600));
    if let Some(k) = std::env::var_os("GPSYM_PLOT_DIR") {
        let _ = std::fs::copy(&path, Path::new(&k).join("cylinder.png"));
    }

    let sphere = GroupedPrimitives {
        metric: GpMetric::Agpd,
        groups: vec![vec![Point3::origin()]],
    };
    let mut sset = SymmetrySet::trivial(Point3::origin());
    sset.spherical = true;
    let report = validate(
        &samples,
        &nb,
        gpd(&sphere),
        &sset,
        "sphere",
        3,
        "AGPD",
        11.0,
    )
    .expect("ok");
    let land = Landscape::evaluate(samples, gpd(&sphere));
    let path = dir.path().join("sphere.png");
    plot_validation_report(&path, &sphere, &land, &report, &sset).expect("plot");
    check_png(&path, (1800, 600));
}

#[test]
fn sweep_png_is_written() {
    let dir = out_dir();
    let agpd = pyramid(GpMetric::Agpd);
    let mgpd = pyramid(GpMetric::Mgpd);
    let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, 0.0, 0.0));
    let curves = vec![
        ("AGPD".to_string(), sweep(&axis, 360, gpd(&agpd))),
        ("MGPD".to_string(), sweep(&axis, 360, gpd(&mgpd))),
    ];
    let path = dir.path().join("sweep.png");
    plot_sweep(
        &path,
        &curves,
        "square pyramid: distance vs rotation about x",
    )
    .expect("plot");
    let len = check_png(&path, (1500, 700));
    assert!(len > 20_000, "non-trivial PNG: {len} bytes");
    if let Some(k) = std::env::var_os("GPSYM_PLOT_DIR") {
        let _ = std::fs::copy(&path, Path::new(&k).join("sweep.png"));
    }
    // An unwritable target is an error, not a panic.
    let bad = dir.path().join("sweep.png").join("x.png");
    assert!(plot_sweep(&bad, &curves, "t").is_err());
}

#[test]
fn viridis_is_dark_to_bright() {
    let lum =
        |c: plotters::style::RGBColor| 0.3 * c.0 as f64 + 0.59 * c.1 as f64 + 0.11 * c.2 as f64;
    let mut last = -1.0;
    for i in 0..=20 {
        let l = lum(viridis(i as f64 / 20.0));
        assert!(l > last);
        last = l;
    }
    assert_eq!(viridis(-1.0), viridis(0.0));
    assert_eq!(viridis(f64::NAN), viridis(1.0));
}
