use gpsym::report::{analyze_file, ReportOptions};
use gpsym::validate::{validate_object_on, LossKind, SampleSet, ValidationOptions};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let set = SampleSet::new(100_000, 12);
    let an = analyze_file(std::path::Path::new(&path), &ReportOptions::default()).unwrap();
    for (confirm, polish, plateau) in [
        (true, true, false),
        (false, true, false),
        (true, false, false),
        (false, true, true),
    ] {
        let mut opts = ValidationOptions::default();
        opts.minima.confirm = confirm;
        opts.minima.polish = polish;
        opts.minima.plateau_search = plateau;
        let v = validate_object_on(&an, LossKind::Adds, &opts, &set).unwrap();
        let t = &v.report.timings_ms;
        println!("confirm {confirm} polish {polish} plateau {plateau}: incorrect {} minima {} | eval {:.0} minima {:.0} confirm {:.0} polish {:.0} ms; worst {:?}",
            v.report.incorrect_minima, v.report.minima.len(), t["evaluate"], t["minima"], t["confirm"], t["polish"],
            v.report.worst_incorrect.as_ref().map(|m| (m.distance_to_symmetry_deg, m.value)));
    }
}
