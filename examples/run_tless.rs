// Temporary: analyze all T-LESS models and print axes.
use gpsym::mesh::Mesh;
use gpsym::symmetry::{analyze, AnalysisOptions};
fn main() {
    let ids: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let ids = if ids.is_empty() {
        (1..=30).collect()
    } else {
        ids
    };
    for id in ids {
        let path = format!("../shared/data/tless/models/obj_{id:06}.ply");
        let t0 = std::time::Instant::now();
        let mesh = Mesh::load(&path).unwrap();
        let t1 = t0.elapsed();
        let a = analyze(&mesh, &AnalysisOptions::default()).unwrap();
        let axes: Vec<String> = a
            .axes
            .iter()
            .map(|x| {
                format!(
                    "[{:.3},{:.3},{:.3}] n={:?} c={} res={:.2} pt=({:.1},{:.1},{:.1})",
                    x.axis.x,
                    x.axis.y,
                    x.axis.z,
                    x.order,
                    x.continuous,
                    x.residual,
                    x.point.x,
                    x.point.y,
                    x.point.z
                )
            })
            .collect();
        println!(
            "obj {id:2} cat {} load {:?} total {:?} {:?}",
            a.category.number(),
            t1,
            t0.elapsed(),
            axes
        );
    }
}
