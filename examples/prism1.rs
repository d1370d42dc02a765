fn main() {
    let n: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let m = gpsym::mesh::shapes::prism(n, 50.0, 120.0);
    let a = gpsym::symmetry::analyze(&m, &Default::default()).unwrap();
    println!(
        "{n} {:?} group {} {:?}",
        a.category,
        a.group.len(),
        a.axes.iter().map(|x| x.order).collect::<Vec<_>>()
    );
}
