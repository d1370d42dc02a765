//! Calibration tool: slippage share (normals leaning into the motion) of T-LESS models about z, y and two principal axes.
use gpsym::mesh::Mesh;
use nalgebra::Vector3;
fn main() {
    for id in 1..=30 {
        let mesh = Mesh::load(format!("../shared/data/tless/models/obj_{id:06}.ply")).unwrap();
        let (c, _) = mesh.centroid();
        let s = mesh.sample_surface(20000, 1);
        let pa = s.principal_axes(&c);
        let mut out = String::new();
        for (name, e) in [
            ("z", Vector3::z()),
            ("y", Vector3::y()),
            ("pa0", pa.axes[0].into_inner()),
            ("pa2", pa.axes[2].into_inner()),
        ] {
            let mut v: Vec<f64> = Vec::new();
            for (p, n) in s.points.iter().zip(&s.normals) {
                let r = p - c;
                let t = e.cross(&r);
                let tn = t.norm();
                if tn < 1e-9 {
                    continue;
                }
                v.push((n.dot(&t) / tn).abs());
            }
            let m = v.len() as f64;
            let share = |a: f64| v.iter().filter(|&&x| x > a.to_radians().sin()).count() as f64 / m;
            out += &format!(
                " {name}: >5:{:.2} >10:{:.2} >20:{:.2} >30:{:.2} mean {:.3} |",
                share(5.0),
                share(10.0),
                share(20.0),
                share(30.0),
                v.iter().sum::<f64>() / m
            );
        }
        println!("obj {id:2}{out}");
    }
}
