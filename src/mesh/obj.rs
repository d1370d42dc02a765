//! Wavefront OBJ reader, built on `tobj`.
//!
//! A quick scan of the file comes first: it gives line-precise errors (tobj's only name the
//! kind of problem) and rejects the face indices on which tobj's index arithmetic could
//! overflow. All objects / groups are merged into one mesh; polygons are fan-triangulated;
//! points and lines are ignored. Material libraries are never opened: meshes need no
//! materials, and datasets often ship OBJs whose `.mtl` or textures are missing. An OBJ with
//! vertices but no faces is a point cloud. Errors quote the file's own numbers: in
//! [`MeshProblem::ObjFaceIndexOutOfRange`], the line, the 1-based count of `f` lines and the
//! vertex index as written.

use super::Mesh;
use crate::error::MeshProblem;
use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};

/// Reads an OBJ file (not yet validated; [`Mesh::load`] does that).
pub(crate) fn read_obj(path: &Path) -> Result<Mesh> {
    let fail = |p| Error::mesh(path, p);
    let bytes = std::fs::read(path).map_err(|e| fail(MeshProblem::Io(e.to_string())))?;
    let mut mesh = parse_obj(&bytes).map_err(fail)?;
    mesh.source = path.to_path_buf();
    Ok(mesh)
}

/// Parses OBJ text.
fn parse_obj(bytes: &[u8]) -> Result<Mesh, MeshProblem> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes
            .get(..e.valid_up_to())
            .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
            + 1;
        MeshProblem::Malformed(format!("line {line}: not valid UTF-8 text"))
    })?;
    scan(text)?;

    // The update covers fields that exist only with tobj's optional features.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // Material libraries are reported as missing without touching the disk; tobj keeps going.
    let (models, _materials) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| MeshProblem::Malformed(format!("OBJ: {e}")))?;

    let n_positions: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    let n_indices: usize = models.iter().map(|m| m.mesh.indices.len()).sum();
    if n_indices == 0 {
        return Ok(point_cloud(text));
    }
    let mut vertices = Vec::with_capacity(n_positions);
    let mut faces = Vec::with_capacity(n_indices / 3);
    let mut normals = Vec::with_capacity(n_positions);
    let mut colors = Vec::with_capacity(n_positions);
    // Per-vertex normals and colours only when every object has them.
    let mut has_normals = true;
    let mut has_colors = true;
    for model in &models {
        let m = &model.mesh;
        let offset = u32::try_from(vertices.len())
            .map_err(|_| MeshProblem::Malformed("more than 2^32 vertices".into()))?;
        let count = m.positions.len() / 3;
        vertices.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))),
        );
        for tri in m.indices.chunks_exact(3) {
            let corner = |k: usize| tri.get(k).map_or(0, |&i| i.saturating_add(offset));
            faces.push([corner(0), corner(1), corner(2)]);
        }

        has_normals &= !m.normals.is_empty() && m.normal_indices.len() == m.indices.len();
        if has_normals {
            // OBJ normals belong to face corners; a vertex takes the one of its last corner.
            let start = normals.len();
            normals.resize(start + count, Vector3::zeros());
            for (&vi, &ni) in m.indices.iter().zip(&m.normal_indices) {
                let n = m.normals.get(3 * ni as usize..3 * ni as usize + 3);
                if let (Some(slot), Some([x, y, z])) = (normals.get_mut(start + vi as usize), n) {
                    *slot = Vector3::new(f64::from(*x), f64::from(*y), f64::from(*z));
                }
            }
        }
        has_colors &= m.vertex_color.len() == m.positions.len();
        if has_colors {
            colors.extend(m.vertex_color.chunks_exact(3).map(|c| {
                let byte = |v: f32| (v * 255.0).round().clamp(0.0, 255.0) as u8;
                [byte(c[0]), byte(c[1]), byte(c[2])]
            }));
        }
    }
    Ok(Mesh {
        source: PathBuf::new(),
        vertices,
        faces,
        normals: has_normals.then_some(normals),
        colors: has_colors.then_some(colors),
    })
}

/// The `v` lines of a file without faces.
fn point_cloud(text: &str) -> Mesh {
    let vertices = text
        .lines()
        .filter_map(|line| {
            let mut words = line.split_ascii_whitespace();
            (words.next() == Some("v"))
                .then(|| vertex(words).ok())
                .flatten()
        })
        .map(Point3::from)
        .collect();
    Mesh {
        source: PathBuf::new(),
        vertices,
        faces: Vec::new(),
        normals: None,
        colors: None,
    }
}

/// Parses the numbers of a `v` line the way tobj accepts them: `x y z`, `x y z w` (w ≠ 0) or
/// `x y z r g b`.
fn vertex<'a>(words: impl Iterator<Item = &'a str>) -> Result<[f64; 3], String> {
    let words: Vec<&str> = words.collect();
    let mut values = Vec::with_capacity(words.len());
    for w in &words {
        values.push(
            w.parse::<f64>()
                .map_err(|_| format!("cannot parse '{}' as a coordinate", clip(w)))?,
        );
    }
    match values.as_slice() {
        [x, y, z] | [x, y, z, _, _, _] => Ok([*x, *y, *z]),
        [_, _, _, w] if *w == 0.0 => Err("vertex has weight w = 0".into()),
        [x, y, z, w] => Ok([x / w, y / w, z / w]),
        _ => Err(format!(
            "expected 'v x y z', 'v x y z w' or 'v x y z r g b', found {} numbers",
            values.len()
        )),
    }
}

/// Checks the syntax of v / vt / vn lines and every face index, with line numbers.
fn scan(text: &str) -> Result<(), MeshProblem> {
    let at = |n: usize, msg: String| MeshProblem::Malformed(format!("line {n}: {msg}"));
    let floats = |words: std::str::SplitAsciiWhitespace, k: usize, what: &str| {
        let ok = words.take(k).filter(|w| w.parse::<f64>().is_ok()).count() == k;
        if ok {
            Ok(())
        } else {
            Err(format!("a '{what}' line needs {k} numbers"))
        }
    };
    // Pass 1: syntax and totals (positive face indices may refer to later lines).
    let mut totals = [0usize; 3];
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_ascii_whitespace();
        let checked = match words.next() {
            Some("v") => vertex(words).map(|_| 0),
            Some("vt") => floats(words, 2, "vt").map(|_| 1),
            Some("vn") => floats(words, 3, "vn").map(|_| 2),
            _ => continue,
        };
        let kind = checked.map_err(|msg| at(i + 1, msg))?;
        if let Some(t) = totals.get_mut(kind) {
            *t += 1;
        }
    }
    // Pass 2: face indices, resolving negative (relative) ones against the counts so far.
    let mut so_far = [0usize; 3];
    let mut face = 0;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            Some("v") => so_far[0] += 1,
            Some("vt") => so_far[1] += 1,
            Some("vn") => so_far[2] += 1,
            Some(key @ ("f" | "l")) => {
                let mut corners = 0;
                for corner in words {
                    corners += 1;
                    let parts: Vec<&str> = corner.split('/').collect();
                    if parts.len() > 3 {
                        return Err(at(i + 1, format!("bad face vertex '{}'", clip(corner))));
                    }
                    for (k, part) in parts.iter().enumerate().filter(|(_, p)| !p.is_empty()) {
                        let x: i64 = part.parse().map_err(|_| {
                            at(
                                i + 1,
                                format!("cannot parse '{}' as a face vertex", clip(corner)),
                            )
                        })?;
                        let (total, before) = (totals[k] as i64, so_far[k] as i64);
                        let index = if x < 0 { before + x } else { x - 1 };
                        if x == 0 {
                            return Err(at(i + 1, "index 0 is invalid (OBJ counts from 1)".into()));
                        }
                        if index >= 0 && index < total {
                            continue;
                        }
                        if k == 0 && key == "f" {
                            // The file's own index, not the resolved 0-based one.
                            return Err(MeshProblem::ObjFaceIndexOutOfRange {
                                line: i + 1,
                                face: face + 1,
                                index: x,
                                n_vertices: totals[0],
                            });
                        }
                        let what = ["vertex", "texture coordinate", "normal"][k];
                        return Err(at(
                            i + 1,
                            format!("refers to {what} {x}, but there are only {total}"),
                        ));
                    }
                }
                if corners == 0 {
                    return Err(at(i + 1, format!("'{key}' line without vertices")));
                }
                if key == "f" {
                    face += 1;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn clip(text: &str) -> String {
    super::ply::clip(text)
}
