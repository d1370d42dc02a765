// Temporary calibration harness: stats of BOP symmetries vs nearby non-symmetries on T-LESS.
use gpsym::mesh::Mesh;
use gpsym::symmetry::SymmetryTest;
use nalgebra::{Matrix3, Point3, Rotation3, Unit, UnitQuaternion, Vector3};

fn load_ascii_ply(path: &str) -> Mesh {
    let s = std::fs::read_to_string(path).unwrap();
    let mut lines = s.lines();
    let (mut nv, mut nf) = (0, 0);
    for l in lines.by_ref() {
        if l.starts_with("element vertex") {
            nv = l[15..].trim().parse().unwrap();
        }
        if l.starts_with("element face") {
            nf = l[13..].trim().parse().unwrap();
        }
        if l == "end_header" {
            break;
        }
    }
    let mut v = Vec::new();
    for _ in 0..nv {
        let t: Vec<f64> = lines
            .next()
            .unwrap()
            .split_whitespace()
            .take(3)
            .map(|x| x.parse().unwrap())
            .collect();
        v.push(Point3::new(t[0], t[1], t[2]));
    }
    let mut f = Vec::new();
    for _ in 0..nf {
        let t: Vec<u32> = lines
            .next()
            .unwrap()
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        f.push([t[0], t[1], t[2]]);
    }
    Mesh::new(path, v, f).unwrap()
}

fn main() {
    let info: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("../shared/data/tless/models/models_info.json").unwrap(),
    )
    .unwrap();
    for id in 1..=30 {
        let path = format!("../shared/data/tless/models/obj_{id:06}.ply");
        let t0 = std::time::Instant::now();
        let mesh = load_ascii_ply(&path);
        let (c, kind) = mesh.centroid();
        let d = mesh.diameter();
        let test = SymmetryTest::new(&mesh, c, d, 100_000, 4000, 7);
        let samples = mesh.sample_surface(4000, 3);
        let pa = samples.principal_axes(&c);
        let e = &info[id.to_string()];
        let mut rows: Vec<(String, UnitQuaternion<f64>, Vector3<f64>)> = vec![];
        let mut axis = Vector3::z();
        let mut order = 0u32;
        if let Some(ds) = e["symmetries_discrete"].as_array() {
            for m in ds {
                let m: Vec<f64> = m
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
                let t = Vector3::new(m[3], m[7], m[11]);
                let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
                // BOP x -> R x + t. Our rotation about c+o: x -> R(x - c - o) + c + o. Solve o (least squares) from t = (I-R)(c+o).
                let a = Matrix3::identity() - q.to_rotation_matrix().matrix();
                let rhs = t - a * c.coords;
                let o = a.svd(true, true).solve(&rhs, 1e-9).unwrap();
                rows.push((format!("bop {:.0}deg", q.angle().to_degrees()), q, o / d));
                axis = q.axis().map(|a| a.into_inner()).unwrap_or(axis);
                order = order.max((std::f64::consts::TAU / q.angle()).round() as u32);
            }
        }
        if let Some(cs) = e["symmetries_continuous"].as_array() {
            for s in cs {
                let a: Vec<f64> = s["axis"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                axis = Vector3::new(a[0], a[1], a[2]);
                for deg in [30.0f64, 90.0, 137.0] {
                    rows.push((
                        format!("bop cont {deg}"),
                        UnitQuaternion::from_axis_angle(
                            &Unit::new_normalize(axis),
                            deg.to_radians(),
                        ),
                        Vector3::zeros(),
                    ));
                }
                order = 1000;
            }
        }
        let ax = Unit::new_normalize(axis);
        let perp = Unit::new_normalize(
            ax.cross(&Vector3::x())
                .try_normalize(1e-6)
                .unwrap_or(ax.cross(&Vector3::y())),
        );
        let perp2 = Unit::new_normalize(ax.cross(&perp));
        if order == 0 {
            for (k, a) in pa.axes.iter().enumerate() {
                for n in [2u32, 3, 4] {
                    rows.push((
                        format!("NON pa{k} n{n}"),
                        UnitQuaternion::from_axis_angle(a, std::f64::consts::TAU / n as f64),
                        Vector3::zeros(),
                    ));
                }
            }
            for n in [4u32, 6, 8, 12, 16, 24, 32] {
                rows.push((
                    format!("pa? n{n}"),
                    UnitQuaternion::from_axis_angle(&pa.axes[2], std::f64::consts::TAU / n as f64),
                    Vector3::zeros(),
                ));
            }
        } else if order == 1000 {
            for n in [2u32, 3, 4, 5, 6, 7, 8, 10, 12, 16, 20, 24, 32, 48] {
                rows.push((
                    format!("cont n{n}"),
                    UnitQuaternion::from_axis_angle(&ax, std::f64::consts::TAU / n as f64),
                    Vector3::zeros(),
                ));
            }
            rows.push((
                "NON flip perp".into(),
                UnitQuaternion::from_axis_angle(&perp, std::f64::consts::PI),
                Vector3::zeros(),
            ));
            rows.push((
                "NON flip perp2".into(),
                UnitQuaternion::from_axis_angle(&perp2, std::f64::consts::PI),
                Vector3::zeros(),
            ));
        } else {
            let o = rows[0].2;
            rows.push((
                format!("NON half-step {}", 2 * order),
                UnitQuaternion::from_axis_angle(&ax, std::f64::consts::PI / order as f64),
                o,
            ));
            rows.push((
                "NON flip perp".into(),
                UnitQuaternion::from_axis_angle(&perp, std::f64::consts::PI),
                Vector3::zeros(),
            ));
            rows.push((
                "NON flip perp2".into(),
                UnitQuaternion::from_axis_angle(&perp2, std::f64::consts::PI),
                Vector3::zeros(),
            ));
        }
        println!(
            "obj {id} d={d:.1} c=({:.2},{:.2},{:.2}) {:?} var={:?} floor={:.4} load+build {:?}",
            c.x,
            c.y,
            c.z,
            kind,
            pa.variances.map(|v| (v / (d * d) * 1e4).round() / 1e4),
            test.noise_floor,
            t0.elapsed()
        );
        for (name, q, o) in rows {
            let s = test.stats(&q, &o);
            let tm = test.truncated_mean(&q, &o, 4000, 0.03, 1.0);
            let dd = test.distances(&q, &o, usize::MAX);
            let link = 2.5 * (mesh.surface_area() / 4000.0).sqrt() / d;
            let cl = test.outlier_clusters(&dd, 0.02, link);
            let big: Vec<String> = cl
                .iter()
                .take(3)
                .map(|c| format!("{:.3}/{:.2}/{:.3}", c.share, c.radius, c.mean_deviation))
                .collect();
            println!("  {name:18} ncl {} big {:?}", cl.len(), big);
            println!("  {name:18} mean {:.4} med {:.4} p90 {:.4} w1 {:.2} w2 {:.2} w4 {:.2} max {:.3} tmean3 {:.4}", s.mean, s.median, s.p90, s.within_1pct, s.within_2pct, s.within_4pct, s.max, tm);
        }
    }
}
