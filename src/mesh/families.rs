//! Generated shape families over every rotation group, for the symmetry study of
//! docs/validation.md (`examples/symmetry_study.rs`, `tests/it/symmetry_study.rs`).
//!
//! Entry points: [`study_objects`] (the whole study: > 300 objects, each with the group it is
//! built with), [`family_representatives`] (one object per family, for CI), and the
//! generators: [`propeller`], [`studded_disc`], [`gear`], [`fluted_column`], [`extrude`],
//! [`high_order_objects`] and [`vase`] (issue 9's high orders), [`bipyramid`], [`twisted_prism`],
//! [`tetrahedron`], [`octahedron`], [`icosahedron`], [`dodecahedron`], [`decorated`],
//! [`revolve`] (cones, bowls, cups, cylinders, capsules), [`random_boxes`]. Pyramids, prisms
//! and boxes come from [`shapes`](super::shapes). Sizes are tens of millimetres, so the unit
//! guess reads them as mm.

use super::Mesh;
use super::shapes::{cuboid, icosphere, prism, pyramid};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use std::f64::consts::{PI, TAU};

/// The rotation group a generated shape is built to have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum BuiltGroup {
    /// No rotation but the identity.
    Trivial,
    /// C_n: one n-fold axis.
    Cyclic(u32),
    /// D_n: an n-fold axis and n two-fold axes perpendicular to it.
    Dihedral(u32),
    /// T (12 rotations).
    Tetrahedral,
    /// O (24 rotations).
    Octahedral,
    /// I (60 rotations).
    Icosahedral,
    /// C∞: every rotation about one axis.
    Conical,
    /// C∞ plus the flips of that axis (D∞).
    Cylindrical,
}

impl BuiltGroup {
    /// The paper's category (0…5) of the group when orders above `rho` count as continuous
    /// (ρ = 6 by default): C_n → 2 (1 above ρ), D_n → 5 (4 above ρ), T / O / I → 5, C∞ → 1,
    /// C∞ with flips → 4, trivial → 0.
    pub fn expected_category(self, rho: u32) -> u8 {
        match self {
            BuiltGroup::Trivial => 0,
            BuiltGroup::Cyclic(n) if n > rho => 1,
            BuiltGroup::Cyclic(_) => 2,
            BuiltGroup::Dihedral(n) if n > rho => 4,
            BuiltGroup::Dihedral(_) => 5,
            BuiltGroup::Tetrahedral | BuiltGroup::Octahedral | BuiltGroup::Icosahedral => 5,
            BuiltGroup::Conical => 1,
            BuiltGroup::Cylindrical => 4,
        }
    }
}

/// One object of the study.
#[derive(Debug, Clone)]
pub struct StudyObject {
    /// Its family ("pyramid", "propeller", …).
    pub family: &'static str,
    /// A unique name (family and parameters).
    pub name: String,
    /// The group it is built with.
    pub group: BuiltGroup,
    /// The mesh.
    pub mesh: Mesh,
}

/// Flips every face of a closed part whose signed volume is negative (outward orientation,
/// so the volume centroid of a union of parts is well defined).
fn outward(mut m: Mesh) -> Mesh {
    if m.signed_volume() < 0.0 {
        for f in m.faces.iter_mut() {
            f.swap(1, 2);
        }
    }
    m
}

/// The union (concatenation) of `parts`, each oriented outward, named `name`.
fn merge(name: &str, parts: Vec<Mesh>) -> Mesh {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for p in parts {
        let p = outward(p);
        let off = v.len() as u32;
        v.extend(p.vertices);
        f.extend(p.faces.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    }
    Mesh::from_parts(name, v, f)
}

fn moved(m: &Mesh, rotation: UnitQuaternion<f64>, t: Vector3<f64>) -> Mesh {
    m.moved_by(&Isometry3::from_parts(Translation3::from(t), rotation))
}

fn about_z(angle_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle_rad)
}

/// Orients each triangle of a convex polyhedron around the origin outward.
fn convex(name: &str, vertices: Vec<Point3<f64>>, faces: Vec<[u32; 3]>) -> Mesh {
    let faces = faces
        .into_iter()
        .map(|[a, b, c]| {
            let (pa, pb, pc) = (
                vertices[a as usize],
                vertices[b as usize],
                vertices[c as usize],
            );
            let n = (pb - pa).cross(&(pc - pa));
            if n.dot(&(pa.coords + pb.coords + pc.coords)) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    Mesh::from_parts(name, vertices, faces)
}

/// A surface of revolution about z: the profile `(radius, z)` turned with `segments` steps.
/// Profile points with radius 0 are poles (one vertex); a profile from pole to pole is closed.
pub fn revolve(name: &str, profile: &[(f64, f64)], segments: usize) -> Mesh {
    let segments = segments.max(3);
    let mut v: Vec<Point3<f64>> = Vec::new();
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &(r, z) in profile {
        if r.abs() <= 1e-12 {
            rings.push(vec![v.len() as u32]);
            v.push(Point3::new(0.0, 0.0, z));
        } else {
            let start = v.len() as u32;
            for k in 0..segments {
                let a = TAU * k as f64 / segments as f64;
                v.push(Point3::new(r * a.cos(), r * a.sin(), z));
            }
            rings.push((start..start + segments as u32).collect());
        }
    }
    let mut f = Vec::new();
    for w in rings.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            match (a.len(), b.len()) {
                (1, 1) => {}
                (1, _) => f.push([a[0], b[k1], b[k]]),
                (_, 1) => f.push([a[k], a[k1], b[0]]),
                _ => {
                    f.push([a[k], a[k1], b[k1]]);
                    f.push([a[k], b[k1], b[k]]);
                }
            }
        }
    }
    outward(Mesh::from_parts(name, v, f))
}

/// A propeller with `blades` blades (C_blades): a hub (a prism whose side count is a
/// multiple of the blade count, with a conical spinner on top, which removes the flips), and
/// flat blades of length `length` and width `width` pitched by `pitch_deg` about their long
/// axis.
pub fn propeller(blades: u32, length: f64, width: f64, pitch_deg: f64) -> Mesh {
    let n = blades.max(1) as usize;
    let sides = n * 24_usize.div_ceil(n).max(1);
    let (hub_r, hub_h) = (8.0, 10.0);
    let mut parts = vec![
        prism(sides.max(3), hub_r, hub_h),
        moved(
            &pyramid(sides.max(3), hub_r, 8.0),
            UnitQuaternion::identity(),
            Vector3::new(0.0, 0.0, hub_h / 2.0),
        ),
    ];
    let blade = cuboid(length / 2.0, width / 2.0, 0.8, 2);
    let pitch = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch_deg.to_radians());
    for k in 0..n {
        let turn = about_z(TAU * k as f64 / n as f64);
        let centre = turn * Vector3::new(hub_r - 1.0 + length / 2.0, 0.0, 0.0);
        parts.push(moved(&blade, turn * pitch, centre));
    }
    merge(
        &format!("propeller{blades}_l{length}_w{width}_p{pitch_deg}"),
        parts,
    )
}

/// A disc of radius `radius` with `studs` round studs on its top face on a circle of 0.65 ×
/// the radius (C_studs; 2 studs: C_2).
pub fn studded_disc(studs: u32, radius: f64, thickness: f64, stud_radius: f64) -> Mesh {
    let n = studs.max(1) as usize;
    let sides = n * 48_usize.div_ceil(n).max(1);
    let mut parts = vec![prism(sides, radius, thickness)];
    let stud = prism(12, stud_radius, 2.0 * stud_radius);
    for k in 0..n {
        let turn = about_z(TAU * k as f64 / n as f64);
        let centre = turn * Vector3::new(0.65 * radius, 0.0, thickness / 2.0 + stud_radius);
        parts.push(moved(&stud, turn, centre));
    }
    merge(&format!("disc{studs}_r{radius}_s{stud_radius}"), parts)
}

/// A prism over a closed outline in the xy plane, star-shaped about the origin: side walls
/// of height `height` centred on z = 0, and both caps fanned from the axis.
pub fn extrude(name: &str, outline: &[(f64, f64)], height: f64) -> Mesh {
    let n = outline.len() as u32;
    let h = height / 2.0;
    let mut v: Vec<Point3<f64>> = Vec::with_capacity(2 * outline.len() + 2);
    for &(x, y) in outline {
        v.push(Point3::new(x, y, -h));
        v.push(Point3::new(x, y, h));
    }
    let (bottom, top) = (2 * n, 2 * n + 1);
    v.push(Point3::new(0.0, 0.0, -h));
    v.push(Point3::new(0.0, 0.0, h));
    let mut f = Vec::with_capacity(4 * outline.len());
    for k in 0..n {
        let k1 = (k + 1) % n;
        let (b0, t0, b1, t1) = (2 * k, 2 * k + 1, 2 * k1, 2 * k1 + 1);
        f.extend([[b0, b1, t1], [b0, t1, t0], [bottom, b1, b0], [top, t0, t1]]);
    }
    outward(Mesh::from_parts(name, v, f))
}

/// The outline `r(θ)` of a closed curve about the origin, `steps` points per period of
/// `periods` periods; `radius_at(u)` gives the radius at the fraction `u ∈ [0, 1)` of a period.
fn periodic_outline(periods: u32, steps: u32, radius_at: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let total = periods * steps;
    (0..total)
        .map(|i| {
            let u = (i % steps) as f64 / steps as f64;
            let a = TAU * i as f64 / total as f64;
            let r = radius_at(u);
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

/// A spur gear: `teeth` trapezoidal teeth of height `tooth_depth` on a disc of tip radius
/// `radius`, `thickness` thick (D_teeth). With `hub`, a round boss of half the radius on one
/// face removes the flips (C_teeth), as on most real gears.
pub fn gear(teeth: u32, radius: f64, tooth_depth: f64, thickness: f64, hub: bool) -> Mesh {
    let root = radius - tooth_depth;
    // Per tooth: root land, rising flank, tip land, falling flank (symmetric about the tooth's
    // centre line, so the plain gear has the flips of D_n).
    let profile = |u: f64| -> f64 {
        let ramp = |t: f64| root + (radius - root) * t;
        match u {
            u if u < 0.3 => root,
            u if u < 0.45 => ramp((u - 0.3) / 0.15),
            u if u < 0.85 => radius,
            u => ramp(1.0 - (u - 0.85) / 0.15),
        }
    };
    let name = format!(
        "gear{teeth}_r{radius}_d{tooth_depth}{}",
        if hub { "_hub" } else { "" }
    );
    let body = extrude(&name, &periodic_outline(teeth, 20, profile), thickness);
    if !hub {
        return body;
    }
    let boss = moved(
        &prism(48, 0.5 * radius, 0.8 * thickness),
        UnitQuaternion::identity(),
        Vector3::new(0.0, 0.0, 0.9 * thickness),
    );
    merge(&name, vec![body, boss])
}

/// A fluted column: a cylinder of radius `radius` and height `height` with `flutes` rounded
/// grooves of depth `flute_depth` along its length (D_flutes).
pub fn fluted_column(flutes: u32, radius: f64, flute_depth: f64, height: f64) -> Mesh {
    let profile = |u: f64| radius - flute_depth * (0.5 - 0.5 * (TAU * u).cos()).powi(2);
    extrude(
        &format!("column{flutes}_r{radius}_d{flute_depth}_h{height}"),
        &periodic_outline(flutes, 16, profile),
        height,
    )
}

/// The high-order families at order `n` (issue 9): a spur gear (D_n), the same gear with a
/// hub (C_n), a bolt circle (`studded_disc`, C_n) and a fluted column (D_n).
pub fn high_order_objects(n: u32) -> Vec<StudyObject> {
    use BuiltGroup::{Cyclic, Dihedral};
    vec![
        object("gear", Dihedral(n), gear(n, 40.0, 4.0, 10.0, false)),
        object("gear_hub", Cyclic(n), gear(n, 40.0, 4.0, 10.0, true)),
        object("bolt_circle", Cyclic(n), studded_disc(n, 40.0, 6.0, 3.0)),
        object(
            "fluted_column",
            Dihedral(n),
            fluted_column(n, 20.0, 2.0, 80.0),
        ),
    ]
}

/// A vase: a surface of revolution with a waist (C∞), the counter-example of
/// [`high_order_objects`].
pub fn vase() -> Mesh {
    revolve(
        "vase",
        &[
            (0.0, 0.0),
            (20.0, 0.0),
            (12.0, 30.0),
            (18.0, 60.0),
            (0.0, 60.0),
        ],
        96,
    )
}

/// A regular n-gon bipyramid: ring of circumradius `radius` at z = 0, apices at ±`half_height`
/// (D_n; an octahedron for n = 4 and half_height = radius).
pub fn bipyramid(n: usize, radius: f64, half_height: f64) -> Mesh {
    let n = n.max(3);
    let mut v: Vec<Point3<f64>> = (0..n)
        .map(|k| {
            let a = TAU * k as f64 / n as f64;
            Point3::new(radius * a.cos(), radius * a.sin(), 0.0)
        })
        .collect();
    v.push(Point3::new(0.0, 0.0, half_height));
    v.push(Point3::new(0.0, 0.0, -half_height));
    let (top, bottom) = (n as u32, n as u32 + 1);
    let mut f = Vec::new();
    for k in 0..n as u32 {
        let k1 = (k + 1) % n as u32;
        f.push([k, k1, top]);
        f.push([k1, k, bottom]);
    }
    convex(&format!("bipyramid{n}_h{half_height}"), v, f)
}

/// An n-gon prism whose top face is turned by `twist_deg` against its bottom face (D_n: the
/// two-fold axes lie in the mid-plane at half the twist).
pub fn twisted_prism(n: usize, radius: f64, height: f64, twist_deg: f64) -> Mesh {
    let n = n.max(3);
    let h = height / 2.0;
    let tw = twist_deg.to_radians();
    let mut v = Vec::with_capacity(2 * n + 2);
    for k in 0..n {
        let a = TAU * k as f64 / n as f64;
        v.push(Point3::new(radius * a.cos(), radius * a.sin(), -h));
        v.push(Point3::new(
            radius * (a + tw).cos(),
            radius * (a + tw).sin(),
            h,
        ));
    }
    let bottom = v.len() as u32;
    v.push(Point3::new(0.0, 0.0, -h));
    let top = v.len() as u32;
    v.push(Point3::new(0.0, 0.0, h));
    let mut f = Vec::with_capacity(4 * n);
    for k in 0..n as u32 {
        let k1 = (k + 1) % n as u32;
        let (b0, t0, b1, t1) = (2 * k, 2 * k + 1, 2 * k1, 2 * k1 + 1);
        f.push([b0, b1, t1]);
        f.push([b0, t1, t0]);
        f.push([bottom, b1, b0]);
        f.push([top, t0, t1]);
    }
    outward(Mesh::from_parts(
        format!("twisted_prism{n}_t{twist_deg}"),
        v,
        f,
    ))
}

/// Vertex directions of the regular tetrahedron (unit).
fn tetrahedron_dirs() -> Vec<Vector3<f64>> {
    [
        (1.0, 1.0, 1.0),
        (1.0, -1.0, -1.0),
        (-1.0, 1.0, -1.0),
        (-1.0, -1.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
    .collect()
}

/// The 8 cube corner directions (unit).
fn cube_dirs() -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for x in [-1.0, 1.0] {
        for y in [-1.0, 1.0] {
            for z in [-1.0, 1.0] {
                out.push(Vector3::new(x, y, z).normalize());
            }
        }
    }
    out
}

/// The 6 axis directions.
fn axis_dirs() -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for i in 0..3 {
        for s in [-1.0, 1.0] {
            let mut v = Vector3::zeros();
            v[i] = s;
            out.push(v);
        }
    }
    out
}

/// A regular tetrahedron with circumradius `radius` (group T).
pub fn tetrahedron(radius: f64) -> Mesh {
    let v = tetrahedron_dirs()
        .into_iter()
        .map(|d| Point3::from(d * radius))
        .collect();
    convex(
        "tetrahedron",
        v,
        vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
    )
}

/// A regular octahedron with circumradius `radius` (group O).
pub fn octahedron(radius: f64) -> Mesh {
    let v: Vec<Point3<f64>> = axis_dirs()
        .into_iter()
        .map(|d| Point3::from(d * radius))
        .collect();
    // axis_dirs order: −x, +x, −y, +y, −z, +z.
    let mut f = Vec::new();
    for x in [0u32, 1] {
        for y in [2u32, 3] {
            for z in [4u32, 5] {
                f.push([x, y, z]);
            }
        }
    }
    convex("octahedron", v, f)
}

/// A regular icosahedron with circumradius `radius` (group I, 60 rotations).
pub fn icosahedron(radius: f64) -> Mesh {
    let mut m = icosphere(radius, 0);
    m.source = "icosahedron".into();
    m
}

/// The 20 vertex directions of the regular dodecahedron (the icosahedron's face centres).
fn dodecahedron_dirs() -> Vec<Vector3<f64>> {
    let ico = icosphere(1.0, 0);
    ico.faces
        .iter()
        .map(|f| {
            let [a, b, c] = ico.triangle(f);
            (a.coords + b.coords + c.coords).normalize()
        })
        .collect()
}

/// A regular dodecahedron with circumradius `radius` (group I): the icosahedron's dual, each
/// pentagon fanned from its centre.
pub fn dodecahedron(radius: f64) -> Mesh {
    let ico = icosphere(1.0, 0);
    let mut v: Vec<Point3<f64>> = dodecahedron_dirs()
        .into_iter()
        .map(|d| Point3::from(d * radius))
        .collect();
    let mut f = Vec::new();
    for (i, u) in ico.vertices.iter().enumerate() {
        let u = u.coords;
        // The five faces around icosahedron vertex i, in angular order about u.
        let (p, _) =
            crate::symmetry::refine::perpendicular_basis(&nalgebra::Unit::new_normalize(u));
        let q = u.cross(&p);
        let mut ring: Vec<(f64, u32)> = ico
            .faces
            .iter()
            .enumerate()
            .filter(|(_, t)| t.contains(&(i as u32)))
            .map(|(k, _)| {
                let d = v[k].coords;
                (d.dot(&q).atan2(d.dot(&p)), k as u32)
            })
            .collect();
        ring.sort_by(|a, b| a.0.total_cmp(&b.0));
        let centre: Vector3<f64> = ring
            .iter()
            .map(|&(_, k)| v[k as usize].coords)
            .sum::<Vector3<f64>>()
            / 5.0;
        let c = v.len() as u32;
        v.push(Point3::from(centre));
        for (j, &(_, k)) in ring.iter().enumerate() {
            f.push([c, k, ring[(j + 1) % ring.len()].1]);
        }
    }
    convex("dodecahedron", v, f)
}

/// A polyhedron with a ball stud of radius `stud_radius` at `stud_distance` from the centre
/// along every direction of `dirs` (the polyhedron's vertex or face directions keep its
/// group).
pub fn decorated(
    name: &str,
    body: Mesh,
    dirs: &[Vector3<f64>],
    stud_distance: f64,
    stud_radius: f64,
) -> Mesh {
    let ball = icosphere(stud_radius, 2);
    let mut parts = vec![body];
    for d in dirs {
        parts.push(moved(
            &ball,
            UnitQuaternion::identity(),
            d.normalize() * stud_distance,
        ));
    }
    merge(name, parts)
}

/// A union of three or four random boxes (no symmetry), seeded.
pub fn random_boxes(seed: u64) -> Mesh {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0xA5A5_0001);
    let n = rng.random_range(3..=4);
    let mut parts = Vec::new();
    for _ in 0..n {
        let c = Vector3::new(
            rng.random_range(-20.0..20.0),
            rng.random_range(-15.0..15.0),
            rng.random_range(-10.0..10.0),
        );
        let h = Vector3::new(
            rng.random_range(4.0..20.0),
            rng.random_range(4.0..14.0),
            rng.random_range(3.0..10.0),
        );
        let r = UnitQuaternion::from_euler_angles(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-PI..PI),
        );
        parts.push(moved(&cuboid(h.x, h.y, h.z, 3), r, c));
    }
    merge(&format!("boxes{seed}"), parts)
}

fn cone(radius: f64, height: f64) -> Mesh {
    revolve(
        &format!("cone_r{radius}_h{height}"),
        &[(0.0, 0.0), (radius, 0.0), (0.0, height)],
        64,
    )
}

/// A bowl: a spherical shell of radius `radius` and wall `wall`, cut at `opening_deg` from
/// its bottom (90° = a hemisphere).
fn bowl(radius: f64, wall: f64, opening_deg: f64) -> Mesh {
    let steps = 16;
    let top = opening_deg.to_radians();
    let mut profile = Vec::new();
    for i in 0..=steps {
        let a = top * i as f64 / steps as f64;
        profile.push((radius * a.sin(), radius - radius * a.cos()));
    }
    let inner = radius - wall;
    for i in (0..=steps).rev() {
        let a = top * i as f64 / steps as f64;
        profile.push((inner * a.sin(), radius - inner * a.cos()));
    }
    revolve(&format!("bowl_r{radius}_o{opening_deg}"), &profile, 64)
}

/// A cup without handle: a cylinder wall with a bottom, open at the top.
fn cup(radius: f64, height: f64, wall: f64) -> Mesh {
    revolve(
        &format!("cup_r{radius}_h{height}"),
        &[
            (0.0, 0.0),
            (radius, 0.0),
            (radius, height),
            (radius - wall, height),
            (radius - wall, wall),
            (0.0, wall),
        ],
        64,
    )
}

fn cylinder(radius: f64, height: f64) -> Mesh {
    let h = height / 2.0;
    revolve(
        &format!("cylinder_r{radius}_h{height}"),
        &[(0.0, -h), (radius, -h), (radius, h), (0.0, h)],
        64,
    )
}

/// A capsule: a cylinder of radius `radius` and straight length `length` with hemispherical
/// ends.
fn capsule(radius: f64, length: f64) -> Mesh {
    let steps = 8;
    let h = length / 2.0;
    let mut profile = Vec::new();
    for i in 0..=steps {
        let a = PI / 2.0 * i as f64 / steps as f64;
        profile.push((radius * a.sin(), -h - radius * a.cos()));
    }
    for i in (0..=steps).rev() {
        let a = PI / 2.0 * i as f64 / steps as f64;
        profile.push((radius * a.sin(), h + radius * a.cos()));
    }
    revolve(&format!("capsule_r{radius}_l{length}"), &profile, 64)
}

fn object(family: &'static str, group: BuiltGroup, mesh: Mesh) -> StudyObject {
    StudyObject {
        family,
        name: format!("{family}/{}", mesh.source.display()),
        group,
        mesh,
    }
}

/// The platonic solids and their decorated versions of one size.
fn polyhedra(size: f64, out: &mut Vec<StudyObject>, studs: bool) {
    use BuiltGroup::{Icosahedral, Octahedral, Tetrahedral};
    let cube_half = size / 3f64.sqrt();
    // (name, body, group, vertex directions, face directions)
    let bodies = [
        (
            "tetrahedron",
            tetrahedron(size),
            Tetrahedral,
            tetrahedron_dirs(),
            tetrahedron_dirs().into_iter().map(|d| -d).collect(),
        ),
        (
            "cube",
            cuboid(cube_half, cube_half, cube_half, 6),
            Octahedral,
            cube_dirs(),
            axis_dirs(),
        ),
        (
            "octahedron",
            octahedron(size),
            Octahedral,
            axis_dirs(),
            cube_dirs(),
        ),
        (
            "icosahedron",
            icosahedron(size),
            Icosahedral,
            icosphere(1.0, 0)
                .vertices
                .iter()
                .map(|p| p.coords)
                .collect(),
            dodecahedron_dirs(),
        ),
        (
            "dodecahedron",
            dodecahedron(size),
            Icosahedral,
            dodecahedron_dirs(),
            icosphere(1.0, 0)
                .vertices
                .iter()
                .map(|p| p.coords)
                .collect(),
        ),
    ];
    for (name, mut body, group, vertex_dirs, face_dirs) in bodies {
        body.source = format!("{name}_s{size}").into();
        if studs {
            let stud = 0.12 * size;
            out.push(object(
                "decorated",
                group,
                decorated(
                    &format!("{name}_vertex_studs_s{size}"),
                    body.clone(),
                    &vertex_dirs,
                    size,
                    stud,
                ),
            ));
            // Face centres of a regular polyhedron: its inradius, ≥ 1/3 of the circumradius.
            let inradius = face_dirs
                .first()
                .map_or(size / 3.0, |d| inradius_along(&body, d));
            out.push(object(
                "decorated",
                group,
                decorated(
                    &format!("{name}_face_studs_s{size}"),
                    body,
                    &face_dirs,
                    inradius,
                    stud,
                ),
            ));
        } else {
            out.push(object("polyhedron", group, body));
        }
    }
}

/// The largest extent of `m` along the unit direction `d` (the inradius of a regular
/// polyhedron along a face direction).
fn inradius_along(m: &Mesh, d: &Vector3<f64>) -> f64 {
    let d = d.normalize();
    m.vertices
        .iter()
        .map(|p| p.coords.dot(&d))
        .fold(0.0, f64::max)
}

/// The study's objects: > 300 shapes in 15 families over every rotation group (C_n and D_n
/// for n = 2…13, T, O, I, C∞, C∞ with flips, and none), deterministic.
pub fn study_objects() -> Vec<StudyObject> {
    use BuiltGroup::*;
    let mut out = Vec::new();
    for n in 3..=13u32 {
        for h_over_r in [0.25, 0.6, 1.5, 3.0] {
            let mut m = pyramid(n as usize, 30.0, 30.0 * h_over_r);
            m.source = format!("pyramid{n}_h{h_over_r}").into();
            out.push(object("pyramid", Cyclic(n), m));
        }
    }
    for n in 2..=13u32 {
        for (length, width, pitch) in [
            (30.0, 8.0, 20.0),
            (45.0, 6.0, 35.0),
            (20.0, 12.0, 10.0),
            (60.0, 10.0, 50.0),
        ] {
            out.push(object(
                "propeller",
                Cyclic(n),
                propeller(n, length, width, pitch),
            ));
        }
    }
    for n in 2..=13u32 {
        for stud in [3.0, 5.0] {
            out.push(object(
                "studded_disc",
                Cyclic(n),
                studded_disc(n, 40.0, 6.0, stud),
            ));
        }
    }
    for (a, b, c) in [(30.0, 20.0, 10.0), (40.0, 15.0, 8.0), (25.0, 22.0, 12.0)] {
        let mut m = cuboid(a, b, c, 6);
        m.source = format!("box_{a}x{b}x{c}").into();
        out.push(object("box", Dihedral(2), m));
    }
    for n in 3..=13u32 {
        for h in [20.0, 80.0] {
            let mut m = prism(n as usize, 30.0, h);
            m.source = format!("prism{n}_h{h}").into();
            out.push(object("prism", Dihedral(n), m));
        }
        for h in [15.0, 50.0] {
            out.push(object(
                "bipyramid",
                Dihedral(n),
                bipyramid(n as usize, 30.0, h),
            ));
        }
        for twist in [10.0, 25.0, 40.0] {
            out.push(object(
                "twisted_prism",
                Dihedral(n),
                twisted_prism(n as usize, 30.0, 50.0, twist),
            ));
        }
    }
    for size in [30.0, 45.0, 60.0, 90.0] {
        polyhedra(size, &mut out, false);
    }
    for size in [40.0, 70.0] {
        polyhedra(size, &mut out, true);
    }
    for (r, h) in [
        (30.0, 15.0),
        (30.0, 40.0),
        (20.0, 80.0),
        (40.0, 100.0),
        (35.0, 25.0),
        (25.0, 50.0),
        (45.0, 20.0),
    ] {
        out.push(object("cone", Conical, cone(r, h)));
    }
    for (r, opening) in [
        (40.0, 60.0),
        (40.0, 75.0),
        (40.0, 90.0),
        (60.0, 70.0),
        (30.0, 85.0),
        (50.0, 50.0),
        (35.0, 65.0),
    ] {
        out.push(object("bowl", Conical, bowl(r, 3.0, opening)));
    }
    for (r, h) in [
        (30.0, 40.0),
        (30.0, 90.0),
        (40.0, 30.0),
        (25.0, 60.0),
        (35.0, 110.0),
        (45.0, 50.0),
        (20.0, 35.0),
    ] {
        out.push(object("cup", Conical, cup(r, h, 3.0)));
    }
    for (r, h) in [
        (30.0, 10.0),
        (30.0, 40.0),
        (20.0, 90.0),
        (40.0, 70.0),
        (15.0, 120.0),
        (25.0, 25.0),
        (35.0, 55.0),
    ] {
        out.push(object("cylinder", Cylindrical, cylinder(r, h)));
    }
    for (r, l) in [
        (15.0, 20.0),
        (15.0, 60.0),
        (25.0, 40.0),
        (10.0, 90.0),
        (30.0, 10.0),
        (20.0, 30.0),
        (12.0, 45.0),
    ] {
        out.push(object("capsule", Cylindrical, capsule(r, l)));
    }
    for seed in 0..40 {
        out.push(object("asymmetric", Trivial, random_boxes(seed)));
    }
    out
}

/// One object per family of [`study_objects`] (the first of each), for a CI-sized run.
pub fn family_representatives() -> Vec<StudyObject> {
    let mut seen: Vec<&'static str> = Vec::new();
    study_objects()
        .into_iter()
        .filter(|o| {
            if seen.contains(&o.family) {
                false
            } else {
                seen.push(o.family);
                true
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_has_over_300_valid_objects_in_every_group() {
        let all = study_objects();
        assert!(all.len() >= 300, "{}", all.len());
        for o in &all {
            o.mesh
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", o.name));
        }
        let names: std::collections::BTreeSet<&str> = all.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names.len(), all.len(), "names are unique");
        for g in [
            BuiltGroup::Tetrahedral,
            BuiltGroup::Octahedral,
            BuiltGroup::Icosahedral,
            BuiltGroup::Conical,
            BuiltGroup::Cylindrical,
            BuiltGroup::Trivial,
            BuiltGroup::Cyclic(13),
            BuiltGroup::Dihedral(13),
            BuiltGroup::Cyclic(2),
            BuiltGroup::Dihedral(2),
        ] {
            assert!(all.iter().any(|o| o.group == g), "{g:?}");
        }
    }

    #[test]
    fn closed_parts_are_oriented_outward() {
        // (Boxes are not closed by edges: `shapes::cuboid` does not share vertices between faces.)
        for m in [
            studded_disc(3, 40.0, 6.0, 3.0),
            dodecahedron(30.0),
            twisted_prism(5, 30.0, 50.0, 25.0),
            capsule(10.0, 30.0),
            cup(30.0, 40.0, 3.0),
        ] {
            assert!(m.is_closed(), "{}", m.source.display());
            assert!(m.signed_volume() > 0.0, "{}", m.source.display());
        }
    }

    #[test]
    fn dodecahedron_vertices_lie_on_its_circumsphere() {
        let m = dodecahedron(30.0);
        // 20 vertices on the sphere, 12 face centres inside it.
        let on = m
            .vertices
            .iter()
            .filter(|p| (p.coords.norm() - 30.0).abs() < 1e-9)
            .count();
        assert_eq!(on, 20);
        assert_eq!(m.faces.len(), 60);
    }
}
