//! High-order axes (issue 9): gears, bolt circles and fluted columns of n = 7…24 teeth, bolts or
//! flutes get `order: n` (continuous, n > ρ), and only surfaces of revolution get `order: null`.
//! Before the half-step test, 24 of these 72 objects were reported as surfaces of revolution:
//! the fixed "generic" angles 137.5°, 1 rad and 0.3 rad fall within 1–3 % of a period of
//! some multiple of 2π/n (137.5° is 2.5° from 3·45°, and hid an 8-tooth gear).

use gpsym::mesh::Mesh;
use gpsym::mesh::families::{BuiltGroup, high_order_objects, vase};
use gpsym::mesh::perturb::{point_cloud, subdivided, with_vertex_noise};
use gpsym::symmetry::{AnalysisOptions, analyze};

/// The four high-order families at order `n`, named, with the group each is built with.
fn named_objects(n: u32) -> Vec<(String, Mesh, BuiltGroup)> {
    high_order_objects(n)
        .into_iter()
        .map(|o| (o.name, o.mesh, o.group))
        .collect()
}

/// The disagreements of `analyze` with order `want` on the main axis (`None`: a surface of
/// revolution) and with the category of `group`.
fn misses(
    objects: &[(String, Mesh, BuiltGroup)],
    want: impl Fn(&BuiltGroup) -> Option<u32>,
) -> Vec<String> {
    let opts = AnalysisOptions::default();
    objects
        .iter()
        .filter_map(|(name, mesh, group)| {
            let a = match analyze(mesh, &opts) {
                Ok(a) => a,
                Err(e) => return Some(format!("{name}: {e}")),
            };
            let main = a.axes.first().map(|x| (x.order, x.continuous));
            let expected = (want(group), true);
            let category = a.category as u8;
            (main != Some(expected) || category != group.expected_category(opts.rho))
                .then(|| format!("{name}: main axis {main:?}, category {category}; want {expected:?}, category {}", group.expected_category(opts.rho)))
        })
        .collect()
}

fn built_order(g: &BuiltGroup) -> Option<u32> {
    match *g {
        BuiltGroup::Cyclic(n) | BuiltGroup::Dihedral(n) => Some(n),
        _ => None,
    }
}

#[test]
fn gears_bolt_circles_and_fluted_columns_of_7_to_24_get_their_order() {
    let objects: Vec<_> = (7..=24).flat_map(named_objects).collect();
    assert_eq!(objects.len(), 72);
    let wrong = misses(&objects, built_order);
    assert!(wrong.is_empty(), "{} of 72 wrong: {wrong:#?}", wrong.len());
}

#[test]
fn noisy_and_sampled_high_order_objects_keep_their_order() {
    // Vertex noise of 0.3 % of d on a twice-subdivided mesh, and 30 000-point clouds with
    // 0.1 % of d of noise (the variants of examples/high_orders.rs), at a few orders.
    let mut objects = Vec::new();
    for n in [7, 13, 17, 24] {
        for (name, mesh, group) in named_objects(n) {
            let d = mesh.diameter();
            let noisy =
                with_vertex_noise(&subdivided(&subdivided(&mesh)), 0.003 * d, 1).expect("noise");
            let cloud = point_cloud(&mesh, 30_000, 0.001 * d, 1).expect("cloud");
            objects.push((format!("{name} + noise"), noisy, group));
            objects.push((format!("{name} as a cloud"), cloud, group));
        }
    }
    let wrong = misses(&objects, built_order);
    assert!(
        wrong.is_empty(),
        "{} of {} wrong: {wrong:#?}",
        wrong.len(),
        objects.len()
    );
}

#[test]
fn surfaces_of_revolution_stay_truly_continuous() {
    let vase = vase();
    let d = vase.diameter();
    let objects = vec![
        ("vase".to_string(), vase.clone(), BuiltGroup::Conical),
        (
            "vase + noise".to_string(),
            with_vertex_noise(&subdivided(&vase), 0.003 * d, 3).expect("noise"),
            BuiltGroup::Conical,
        ),
        (
            "vase as a cloud".to_string(),
            point_cloud(&vase, 30_000, 0.001 * d, 3).expect("cloud"),
            BuiltGroup::Conical,
        ),
    ];
    let wrong = misses(&objects, |_| None);
    assert!(wrong.is_empty(), "{wrong:#?}");
}
