fn main() {
    let n: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let m = gpsym::mesh::shapes::pyramid(n, 50.0, 100.0);
    let a = gpsym::symmetry::analyze(&m, &Default::default()).unwrap();
    println!(
        "{:?} {:?}",
        a.category,
        a.axes.iter().map(|x| (x.order, x.axis)).collect::<Vec<_>>()
    );
}
