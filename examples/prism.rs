fn main() {
    for n in 3..=13 {
        let m = gpsym::mesh::shapes::prism(n, 50.0, 120.0);
        let a = gpsym::symmetry::analyze(&m, &Default::default()).unwrap();
        println!(
            "{n} {:?} group {} {:?}",
            a.category,
            a.group.len(),
            a.axes.iter().map(|x| x.order).collect::<Vec<_>>()
        );
    }
}
