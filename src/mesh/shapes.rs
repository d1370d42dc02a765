//! Generated test shapes: one per symmetry category, and n-gon prisms / pyramids.
//!
//! These are the bundled toy assets (`gpsym assets` writes them to `assets/`) and the
//! property-test oracles: an n-gon prism has the dihedral group D_n, a pyramid the cyclic C_n.

use super::Mesh;
use nalgebra::{Point3, Vector3};
use std::f64::consts::TAU;

/// A regular n-gon prism: circumradius `radius`, height `height`, centred on the origin, axis z.
/// Symmetry group D_n (D_∞-like for large n); a square prism of height 2·radius·sin(π/4)·… is a cube.
pub fn prism(n: usize, radius: f64, height: f64) -> Mesh {
    let n = n.max(3);
    let h = height / 2.0;
    let mut v = Vec::with_capacity(2 * n + 2);
    for k in 0..n {
        let a = TAU * k as f64 / n as f64;
        v.push(Point3::new(radius * a.cos(), radius * a.sin(), -h));
        v.push(Point3::new(radius * a.cos(), radius * a.sin(), h));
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
    Mesh::from_parts(format!("prism{n}"), v, f)
}

/// A regular n-gon pyramid: base circumradius `radius` at z = 0, apex at z = `height`.
/// Symmetry group C_n (a cone for large n).
pub fn pyramid(n: usize, radius: f64, height: f64) -> Mesh {
    let n = n.max(3);
    let mut v = Vec::with_capacity(n + 2);
    for k in 0..n {
        let a = TAU * k as f64 / n as f64;
        v.push(Point3::new(radius * a.cos(), radius * a.sin(), 0.0));
    }
    let base = v.len() as u32;
    v.push(Point3::new(0.0, 0.0, 0.0));
    let apex = v.len() as u32;
    v.push(Point3::new(0.0, 0.0, height));
    let mut f = Vec::with_capacity(2 * n);
    for k in 0..n as u32 {
        let k1 = (k + 1) % n as u32;
        f.push([k, k1, apex]);
        f.push([base, k1, k]);
    }
    Mesh::from_parts(format!("pyramid{n}"), v, f)
}

/// An axis-aligned box with half-extents `(a, b, c)`, split into a grid of `div` squares per
/// face edge so sampling and tessellation are even. Group O for a cube, D_2 for a generic box.
pub fn cuboid(a: f64, b: f64, c: f64, div: usize) -> Mesh {
    let div = div.max(1);
    let mut v: Vec<Point3<f64>> = Vec::new();
    let mut f: Vec<[u32; 3]> = Vec::new();
    let half = Vector3::new(a, b, c);
    // For each face: normal axis i, sign s; the other two axes j, k span the face (j × k = s·e_i).
    for i in 0..3 {
        for s in [1.0f64, -1.0] {
            let (j, k) = if s > 0.0 {
                ((i + 1) % 3, (i + 2) % 3)
            } else {
                ((i + 2) % 3, (i + 1) % 3)
            };
            let start = v.len() as u32;
            for u in 0..=div {
                for w in 0..=div {
                    let mut p = Vector3::zeros();
                    p[i] = s * half[i];
                    p[j] = half[j] * (2.0 * u as f64 / div as f64 - 1.0);
                    p[k] = half[k] * (2.0 * w as f64 / div as f64 - 1.0);
                    v.push(Point3::from(p));
                }
            }
            f.extend(grid_faces(start, div));
        }
    }
    Mesh::from_parts("cuboid", v, f)
}

/// The two triangles of each cell of a `div` × `div` grid of vertices numbered row by row from
/// `start` (vertex (u, w) is `start + u·(div + 1) + w`), each cell split along its (u, w)–(u + 1,
/// w + 1) diagonal.
pub(crate) fn grid_faces(start: u32, div: usize) -> impl Iterator<Item = [u32; 3]> {
    let idx = move |u: usize, w: usize| start + (u * (div + 1) + w) as u32;
    (0..div).flat_map(move |u| {
        (0..div).flat_map(move |w| {
            [
                [idx(u, w), idx(u + 1, w), idx(u + 1, w + 1)],
                [idx(u, w), idx(u + 1, w + 1), idx(u, w + 1)],
            ]
        })
    })
}

/// An icosphere of radius `radius` with `subdivisions` levels (level 4: 2562 vertices).
pub fn icosphere(radius: f64, subdivisions: usize) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3<f64>> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vector3<f64>>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) / 2.0).normalize());
                (v.len() - 1) as u32
            })
        };
        for [a, b, c] in f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    Mesh::from_parts(
        "sphere",
        v.into_iter().map(|p| Point3::from(p * radius)).collect(),
        f,
    )
}

/// An asymmetric shape: an L-shaped block with a off-centre bump (no proper symmetry).
pub fn asymmetric() -> Mesh {
    let mut parts = vec![
        (Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.6, 0.25, 0.2)),
        (
            Vector3::new(-0.45, 0.45, 0.0),
            Vector3::new(0.15, 0.35, 0.2),
        ),
        (Vector3::new(0.3, -0.05, 0.3), Vector3::new(0.12, 0.1, 0.1)),
    ];
    let mut v = Vec::new();
    let mut f = Vec::new();
    for (c, h) in parts.drain(..) {
        let b = cuboid(h.x, h.y, h.z, 4);
        let off = v.len() as u32;
        v.extend(b.vertices.iter().map(|p| p + c));
        f.extend(b.faces.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    }
    Mesh::from_parts("asymmetric", v, f)
}

/// The bundled toy assets: (file name, mesh, expected category number).
pub fn toy_assets() -> Vec<(&'static str, Mesh, u8)> {
    vec![
        ("cone.ply", pyramid(96, 50.0, 100.0), 1),
        ("square_pyramid.ply", pyramid(4, 50.0, 70.0), 2),
        ("sphere.ply", icosphere(30.0, 4), 3),
        ("cylinder.ply", prism(96, 25.0, 70.0), 4),
        ("cube.ply", cuboid(25.0, 25.0, 25.0, 8), 5),
        ("asymmetric.ply", scale(asymmetric(), 50.0), 0),
    ]
}

fn scale(mut m: Mesh, s: f64) -> Mesh {
    for p in m.vertices.iter_mut() {
        *p = Point3::from(p.coords * s);
    }
    m
}

impl Mesh {
    /// The mesh as an ascii PLY (vertices and triangles).
    pub fn to_ply_ascii(&self) -> String {
        let mut s = format!(
            "ply\nformat ascii 1.0\ncomment generated by gpsym\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            self.vertices.len(),
            self.faces.len()
        );
        for p in &self.vertices {
            s.push_str(&format!("{:.6} {:.6} {:.6}\n", p.x, p.y, p.z));
        }
        for t in &self.faces {
            s.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
        }
        s
    }
}
