//! Point Cloud Library PCD reader: v0.7 header, `DATA ascii` or `DATA binary`.
//!
//! Fields x, y, z are required; normal_x/normal_y/normal_z and a packed `rgb`/`rgba` are read
//! when present; every other field is skipped by its size. Points with a NaN coordinate mark
//! missing measurements in organised clouds (PCL convention) and are dropped. A PCD file is
//! always a point cloud (no faces). Like the PLY reader it never panics and never allocates
//! more than the file could hold.

use super::Mesh;
use super::ply::{AsciiReader, Stop, clip, show, split_line_terminated};
use crate::error::MeshProblem;
use nalgebra::{Point3, Vector3};
use std::path::PathBuf;

/// Parses a whole PCD file; fails with [`MeshProblem::NoVertices`] when no valid point remains.
pub(crate) fn parse_pcd(bytes: &[u8]) -> Result<Mesh, MeshProblem> {
    let header = parse_header(bytes)?;
    let body = bytes.get(header.body_offset..).unwrap_or_default();
    let points = match header.data {
        Data::Ascii => read_ascii(&header, body)?,
        Data::Binary => read_binary(&header, body)?,
    };
    points.into_mesh(&header)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Data {
    Ascii,
    Binary,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    Coord(usize),
    Normal(usize),
    Rgb,
}

#[derive(Debug)]
struct Field {
    name: String,
    size: usize,
    /// `I`, `U` or `F`.
    ty: u8,
    count: usize,
    role: Role,
    /// Byte offset within a binary point.
    offset: usize,
}

#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    points: usize,
    data: Data,
    has_normals: bool,
    has_colors: bool,
    /// Bytes per binary point.
    point_size: usize,
    body_offset: usize,
    lines: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header, MeshProblem> {
    let bad = |n: usize, msg: String| MeshProblem::BadHeader(format!("line {n}: {msg}"));
    let mut rest = bytes;
    let mut line_no = 0;
    let mut names: Option<Vec<String>> = None;
    let mut sizes: Option<Vec<usize>> = None;
    let mut types: Option<Vec<u8>> = None;
    let mut counts: Option<Vec<usize>> = None;
    let (mut width, mut height, mut points) = (None, None, None);
    let data = loop {
        if rest.is_empty() {
            return Err(if line_no == 0 {
                MeshProblem::BadHeader("empty file, expected a PCD header".into())
            } else {
                MeshProblem::Truncated(format!(
                    "file ends inside the header (after line {line_no}), before the DATA line"
                ))
            });
        }
        let (raw, tail, terminated) = split_line_terminated(rest);
        rest = tail;
        line_no += 1;
        let n = line_no;
        if !terminated && !raw.trim_ascii_start().starts_with(b"DATA") {
            return Err(MeshProblem::Truncated(format!(
                "file ends inside the header (line {n}), before the DATA line"
            )));
        }
        let text =
            std::str::from_utf8(raw).map_err(|_| bad(n, "header is not ASCII text".into()))?;
        let mut words = text.split_ascii_whitespace();
        let Some(key) = words.next() else { continue };
        if key.starts_with('#') {
            continue;
        }
        let numbers = |words: std::str::SplitAsciiWhitespace| -> Result<Vec<usize>, MeshProblem> {
            words
                .map(|w| {
                    w.parse::<usize>()
                        .map_err(|_| bad(n, format!("cannot parse '{}' in {key}", clip(w))))
                })
                .collect()
        };
        let single = |words: std::str::SplitAsciiWhitespace| -> Result<usize, MeshProblem> {
            match numbers(words)?.as_slice() {
                [v] => Ok(*v),
                _ => Err(bad(n, format!("{key} needs exactly one number"))),
            }
        };
        match key.to_ascii_uppercase().as_str() {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" | "COLUMNS" => names = Some(words.map(str::to_owned).collect()),
            "SIZE" => sizes = Some(numbers(words)?),
            "COUNT" => counts = Some(numbers(words)?),
            "TYPE" => {
                let parsed = words
                    .map(|w| match w {
                        "I" | "i" => Ok(b'I'),
                        "U" | "u" => Ok(b'U'),
                        "F" | "f" => Ok(b'F'),
                        _ => Err(bad(
                            n,
                            format!("unknown TYPE '{}' (expected I, U or F)", clip(w)),
                        )),
                    })
                    .collect::<Result<Vec<u8>, _>>()?;
                types = Some(parsed);
            }
            "WIDTH" => width = Some(single(words)?),
            "HEIGHT" => height = Some(single(words)?),
            "POINTS" => points = Some(single(words)?),
            "DATA" => {
                break match words.next() {
                    Some("ascii") => Data::Ascii,
                    Some("binary") => Data::Binary,
                    Some("binary_compressed") => {
                        return Err(MeshProblem::BadHeader(
                            "binary_compressed PCD is not supported (re-save it as binary or \
                             ascii, e.g. with pcl_convert_pcd_ascii_binary)"
                                .into(),
                        ));
                    }
                    other => {
                        return Err(bad(
                            n,
                            format!(
                                "unknown DATA type '{}' (expected ascii or binary)",
                                clip(other.unwrap_or_default())
                            ),
                        ));
                    }
                };
            }
            _ => return Err(bad(n, format!("unknown header entry '{}'", clip(key)))),
        }
    };

    let missing = |what: &str| MeshProblem::BadHeader(format!("no {what} line in the header"));
    let names = names.ok_or_else(|| missing("FIELDS"))?;
    let sizes = sizes.ok_or_else(|| missing("SIZE"))?;
    let types = types.ok_or_else(|| missing("TYPE"))?;
    let counts = counts.unwrap_or_else(|| vec![1; names.len()]);
    for (what, len) in [
        ("SIZE", sizes.len()),
        ("TYPE", types.len()),
        ("COUNT", counts.len()),
    ] {
        if len != names.len() {
            return Err(MeshProblem::BadHeader(format!(
                "{what} has {len} entries but FIELDS has {}",
                names.len()
            )));
        }
    }

    let mut fields = Vec::with_capacity(names.len());
    let mut offset = 0usize;
    for (((name, size), ty), count) in names.into_iter().zip(sizes).zip(types).zip(counts) {
        let ok = match ty {
            b'F' => matches!(size, 4 | 8),
            _ => matches!(size, 1 | 2 | 4 | 8),
        };
        if !ok {
            return Err(MeshProblem::BadHeader(format!(
                "field '{}' has TYPE {} with SIZE {size}",
                clip(&name),
                ty as char
            )));
        }
        if count == 0 {
            return Err(MeshProblem::BadHeader(format!(
                "field '{}' has COUNT 0",
                clip(&name)
            )));
        }
        let role = match name.as_str() {
            "x" => Role::Coord(0),
            "y" => Role::Coord(1),
            "z" => Role::Coord(2),
            "normal_x" => Role::Normal(0),
            "normal_y" => Role::Normal(1),
            "normal_z" => Role::Normal(2),
            "rgb" | "rgba" if size == 4 => Role::Rgb,
            _ => Role::Skip,
        };
        if role != Role::Skip && count != 1 {
            return Err(MeshProblem::BadHeader(format!(
                "field '{name}' has COUNT {count}, expected 1"
            )));
        }
        let bytes = size.checked_mul(count).ok_or_else(|| {
            MeshProblem::BadHeader(format!("field '{}' is too large", clip(&name)))
        })?;
        fields.push(Field {
            name,
            size,
            ty,
            count,
            role,
            offset,
        });
        offset = offset
            .checked_add(bytes)
            .ok_or_else(|| MeshProblem::BadHeader("points are too large".into()))?;
    }
    let has = |role: Role| fields.iter().filter(|f| f.role == role).count();
    for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
        match has(Role::Coord(axis)) {
            0 => return Err(MeshProblem::BadHeader(format!("no '{name}' field"))),
            1 => {}
            _ => {
                return Err(MeshProblem::BadHeader(format!(
                    "more than one '{name}' field"
                )));
            }
        }
    }
    let has_normals = (0..3).all(|a| has(Role::Normal(a)) == 1);
    let has_colors = has(Role::Rgb) == 1;
    if !has_normals || !has_colors {
        // Partial or repeated normals / colours are ignored rather than half-read.
        for f in &mut fields {
            let drop = match f.role {
                Role::Normal(_) => !has_normals,
                Role::Rgb => !has_colors,
                _ => false,
            };
            if drop {
                f.role = Role::Skip;
            }
        }
    }

    let from_size = match (width, height) {
        (Some(w), h) => w.checked_mul(h.unwrap_or(1)),
        (None, _) => None,
    };
    let points = match (points, from_size) {
        (Some(p), Some(wh)) if p != wh => {
            return Err(MeshProblem::BadHeader(format!(
                "POINTS {p} does not match WIDTH * HEIGHT = {wh}"
            )));
        }
        (Some(p), _) => p,
        (None, Some(wh)) => wh,
        (None, None) => {
            return Err(MeshProblem::BadHeader(
                "no POINTS or WIDTH line in the header".into(),
            ));
        }
    };

    Ok(Header {
        fields,
        points,
        data,
        has_normals,
        has_colors,
        point_size: offset,
        body_offset: bytes.len() - rest.len(),
        lines: line_no,
    })
}

/// Decoded points, NaN ones already dropped.
struct Points {
    vertices: Vec<Point3<f64>>,
    normals: Vec<Vector3<f64>>,
    colors: Vec<[u8; 3]>,
}

impl Points {
    fn with_capacity(header: &Header, cap: usize) -> Points {
        let cap = cap.min(header.points);
        Points {
            vertices: Vec::with_capacity(cap),
            normals: Vec::with_capacity(if header.has_normals { cap } else { 0 }),
            colors: Vec::with_capacity(if header.has_colors { cap } else { 0 }),
        }
    }

    fn push(&mut self, header: &Header, p: [f64; 3], n: [f64; 3], rgb: u32) {
        if p.iter().any(|c| c.is_nan()) {
            return;
        }
        self.vertices.push(Point3::from(p));
        if header.has_normals {
            self.normals.push(Vector3::from(n));
        }
        if header.has_colors {
            let [_, r, g, b] = rgb.to_be_bytes();
            self.colors.push([r, g, b]);
        }
    }

    fn into_mesh(self, header: &Header) -> Result<Mesh, MeshProblem> {
        if self.vertices.is_empty() {
            return Err(MeshProblem::NoVertices);
        }
        Ok(Mesh {
            source: PathBuf::new(),
            vertices: self.vertices,
            faces: Vec::new(),
            normals: header.has_normals.then_some(self.normals),
            colors: header.has_colors.then_some(self.colors),
        })
    }
}

fn read_ascii(header: &Header, body: &[u8]) -> Result<Points, MeshProblem> {
    let mut r = AsciiReader::new(body, header.lines);
    let tokens: usize = header.fields.iter().map(|f| f.count).sum();
    // Each value takes at least a digit and a separator.
    let mut out = Points::with_capacity(header, r.remaining() / tokens.max(1).saturating_mul(2));
    for i in 0..header.points {
        let fail = |stop: Stop, r: &AsciiReader| match stop {
            Stop::Eof => MeshProblem::Truncated(format!(
                "expected {} points, file ends after {i}",
                header.points
            )),
            Stop::Bad(msg) => {
                MeshProblem::Malformed(format!("line {}: {msg} (point {i})", r.line_no()))
            }
            Stop::Problem(p) => p,
        };
        let row = read_ascii_point(&mut r, header);
        let (p, n, rgb) = row.map_err(|s| fail(s, &r))?;
        out.push(header, p, n, rgb);
    }
    Ok(out)
}

fn read_ascii_point(
    r: &mut AsciiReader,
    header: &Header,
) -> Result<([f64; 3], [f64; 3], u32), Stop> {
    r.next_line()?;
    let (mut p, mut n, mut rgb) = ([0.0; 3], [0.0; 3], 0u32);
    for f in &header.fields {
        let named = |s: Stop| match s {
            Stop::Bad(msg) => Stop::Bad(format!("{msg} in field '{}'", f.name)),
            other => other,
        };
        match f.role {
            Role::Coord(a) => set(&mut p, a, r.number(true).map_err(named)?),
            Role::Normal(a) => set(&mut n, a, r.number(true).map_err(named)?),
            Role::Rgb => {
                let token = r.token().map_err(named)?;
                rgb = ascii_rgb(token, f.ty).ok_or_else(|| {
                    Stop::Bad(format!("cannot parse '{}' as a packed colour", show(token)))
                })?;
            }
            Role::Skip => {
                for _ in 0..f.count {
                    r.token().map_err(named)?;
                }
            }
        }
    }
    r.finish_line()?;
    Ok((p, n, rgb))
}

/// PCL writes packed colours as the float whose bits are 0x00RRGGBB (or as an integer).
fn ascii_rgb(token: &[u8], ty: u8) -> Option<u32> {
    let text = std::str::from_utf8(token).ok()?;
    match ty {
        b'F' => text.parse::<f32>().ok().map(f32::to_bits),
        _ => text.parse::<i64>().ok().map(|v| v as u32),
    }
}

fn read_binary(header: &Header, body: &[u8]) -> Result<Points, MeshProblem> {
    let size = header.point_size.max(1);
    let mut out = Points::with_capacity(header, body.len() / size);
    let mut rows = body.chunks_exact(size);
    for i in 0..header.points {
        let Some(row) = rows.next() else {
            return Err(MeshProblem::Truncated(format!(
                "expected {} points, file ends after {i}",
                header.points
            )));
        };
        let (mut p, mut n, mut rgb) = ([0.0; 3], [0.0; 3], 0u32);
        for f in &header.fields {
            let Some(bytes) = row.get(f.offset..f.offset + f.size) else {
                continue;
            };
            match f.role {
                Role::Coord(a) => set(&mut p, a, binary_number(bytes, f.ty)),
                Role::Normal(a) => set(&mut n, a, binary_number(bytes, f.ty)),
                Role::Rgb => {
                    if let Ok(b) = <[u8; 4]>::try_from(bytes) {
                        rgb = u32::from_le_bytes(b);
                    }
                }
                Role::Skip => {}
            }
        }
        out.push(header, p, n, rgb);
    }
    Ok(out)
}

/// A little-endian number of PCD type `ty` (`I`, `U`, `F`) and `bytes.len()` bytes.
fn binary_number(bytes: &[u8], ty: u8) -> f64 {
    macro_rules! le {
        ($t:ty) => {
            <[u8; std::mem::size_of::<$t>()]>::try_from(bytes)
                .map(|b| <$t>::from_le_bytes(b) as f64)
                .unwrap_or(f64::NAN)
        };
    }
    match (ty, bytes.len()) {
        (b'F', 4) => le!(f32),
        (b'F', 8) => le!(f64),
        (b'I', 1) => le!(i8),
        (b'I', 2) => le!(i16),
        (b'I', 4) => le!(i32),
        (b'I', 8) => le!(i64),
        (_, 1) => le!(u8),
        (_, 2) => le!(u16),
        (_, 4) => le!(u32),
        (_, 8) => le!(u64),
        _ => f64::NAN,
    }
}

fn set(v: &mut [f64; 3], i: usize, x: f64) {
    if let Some(slot) = v.get_mut(i) {
        *slot = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_with_nan_and_rgb() {
        let pcd = b"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\n\
                    COUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n\
                    DATA ascii\n1 2 3 4.2108e+06\nnan nan nan 0\n4 5 6 0\n";
        let m = parse_pcd(pcd).expect("parses");
        assert_eq!(m.vertices.len(), 2);
        assert_eq!(m.vertices[1], Point3::new(4.0, 5.0, 6.0));
        let c = (4.2108e6f32).to_bits().to_be_bytes();
        assert_eq!(m.colors.expect("colours")[0], [c[1], c[2], c[3]]);
    }

    #[test]
    fn compressed_is_refused() {
        let pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\n\
                    DATA binary_compressed\n";
        match parse_pcd(pcd) {
            Err(MeshProblem::BadHeader(m)) => {
                assert!(m.contains("binary_compressed PCD is not supported"))
            }
            other => panic!("{other:?}"),
        }
    }
}
