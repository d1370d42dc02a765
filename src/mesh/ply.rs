//! Stanford PLY reader: ascii, binary little endian and binary big endian.
//!
//! Hand-written rather than built on a PLY crate so that every failure says what is wrong and
//! where (header line, body line or byte offset), and so that no input, however corrupt, can
//! panic or make it allocate more than the file could hold.
//!
//! Read: `element vertex` (x, y, z of any scalar type; optional nx/ny/nz and red/green/blue)
//! and `element face` (a `vertex_indices` or `vertex_index` list; polygons are fan-triangulated).
//! Every other element and property is skipped. A file without faces is a point cloud.

use super::Mesh;
use crate::error::MeshProblem;
use nalgebra::{Point3, Vector3};
use std::path::PathBuf;

/// Parses a whole PLY file. The result is not validated beyond what parsing needs, except that
/// face indices are checked against the header's vertex count (so negative ones cannot wrap).
pub(crate) fn parse_ply(bytes: &[u8]) -> Result<Mesh, MeshProblem> {
    let header = parse_header(bytes)?;
    let layout = Layout::new(&header)?;
    let body = bytes.get(header.body_offset..).unwrap_or_default();
    match header.encoding {
        Encoding::Ascii => read_body(&header, &layout, AsciiReader::new(body, header.lines)),
        Encoding::BinaryLe => read_body(
            &header,
            &layout,
            BinReader::<false>::new(body, header.body_offset),
        ),
        Encoding::BinaryBe => read_body(
            &header,
            &layout,
            BinReader::<true>::new(body, header.body_offset),
        ),
    }
}

// ---------------------------------------------------------------------------------------------
// Header

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the first body byte.
    body_offset: usize,
    /// Number of header lines, so that body line numbers continue from it.
    lines: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header, MeshProblem> {
    let bad = |n: usize, msg: String| MeshProblem::BadHeader(format!("line {n}: {msg}"));
    let mut rest = bytes;
    let mut line_no = 0;
    let (first, tail) = split_line(rest);
    if first.trim_ascii() != b"ply" {
        return Err(MeshProblem::BadHeader(
            "missing 'ply' magic at the start of the file".into(),
        ));
    }
    rest = tail;
    line_no += 1;

    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if rest.is_empty() {
            return Err(MeshProblem::Truncated(format!(
                "file ends inside the header (after line {line_no}), before end_header"
            )));
        }
        let (raw, tail, terminated) = split_line_terminated(rest);
        rest = tail;
        line_no += 1;
        let n = line_no;
        if !terminated && raw.trim_ascii() != b"end_header" {
            return Err(MeshProblem::Truncated(format!(
                "file ends inside the header (line {n}), before end_header"
            )));
        }
        let text =
            std::str::from_utf8(raw).map_err(|_| bad(n, "header is not ASCII text".into()))?;
        let mut words = text.split_ascii_whitespace();
        match words.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match words.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::BinaryLe,
                    Some("binary_big_endian") => Encoding::BinaryBe,
                    other => {
                        return Err(bad(
                            n,
                            format!(
                                "unknown format '{}' (expected ascii, binary_little_endian or \
                                 binary_big_endian)",
                                clip(other.unwrap_or_default())
                            ),
                        ));
                    }
                });
            }
            Some("element") => {
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next())
                else {
                    return Err(bad(
                        n,
                        format!("expected 'element <name> <count>', found '{}'", clip(text)),
                    ));
                };
                let count = count
                    .parse::<usize>()
                    .map_err(|_| bad(n, format!("cannot parse element count '{}'", clip(count))))?;
                elements.push(Element {
                    name: name.to_owned(),
                    count,
                    props: Vec::new(),
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(bad(n, "property line before any element line".into()));
                };
                let prop = parse_property(text).map_err(|msg| bad(n, msg))?;
                element.props.push(prop);
            }
            Some("end_header") => break,
            Some(_) => {
                return Err(bad(n, format!("unexpected header line '{}'", clip(text))));
            }
        }
    }
    let encoding =
        encoding.ok_or_else(|| MeshProblem::BadHeader("no 'format' line in the header".into()))?;
    Ok(Header {
        encoding,
        elements,
        body_offset: bytes.len() - rest.len(),
        lines: line_no,
    })
}

/// Parses `property <type> <name>` or `property list <count type> <item type> <name>`.
fn parse_property(line: &str) -> Result<Property, String> {
    let words: Vec<&str> = line.split_ascii_whitespace().skip(1).collect();
    let scalar = |name: &str| {
        Scalar::from_name(name).ok_or_else(|| format!("unknown property type '{}'", clip(name)))
    };
    match words.as_slice() {
        ["list", count, item, name] => {
            let count = scalar(count)?;
            if count.is_float() {
                return Err(format!(
                    "list '{}' has a floating-point count type",
                    clip(name)
                ));
            }
            Ok(Property {
                name: (*name).to_owned(),
                kind: Kind::List {
                    count,
                    item: scalar(item)?,
                },
            })
        }
        [ty, name] if *ty != "list" => Ok(Property {
            name: (*name).to_owned(),
            kind: Kind::Scalar(scalar(ty)?),
        }),
        _ => Err(format!(
            "expected 'property <type> <name>' or 'property list <count type> <item type> \
             <name>', found '{}'",
            clip(line)
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// What to do with each property

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    Coord(usize),
    Normal(usize),
    Color(usize),
    Indices,
}

#[derive(Debug)]
struct Layout {
    /// Per element, per property.
    roles: Vec<Vec<Role>>,
    vertex: usize,
    face: Option<usize>,
    has_normals: bool,
    has_colors: bool,
    n_vertices: usize,
}

impl Layout {
    fn new(header: &Header) -> Result<Layout, MeshProblem> {
        let bad = MeshProblem::BadHeader;
        let unique = |name: &str| -> Result<Option<usize>, MeshProblem> {
            let mut found = header
                .elements
                .iter()
                .enumerate()
                .filter(|(_, e)| e.name == name);
            let first = found.next().map(|(i, _)| i);
            if found.next().is_some() {
                return Err(bad(format!("more than one 'element {name}'")));
            }
            Ok(first)
        };
        let vertex = unique("vertex")?.ok_or_else(|| bad("no 'element vertex' line".into()))?;
        let face = unique("face")?;
        let mut roles: Vec<Vec<Role>> = header
            .elements
            .iter()
            .map(|e| vec![Role::Skip; e.props.len()])
            .collect();
        let (mut has_normals, mut has_colors, mut n_vertices) = (false, false, 0);

        if let (Some(el), Some(r)) = (header.elements.get(vertex), roles.get_mut(vertex)) {
            n_vertices = el.count;
            let find = |names: &[&str]| {
                el.props
                    .iter()
                    .enumerate()
                    .find(|(_, p)| names.contains(&p.name.as_str()))
            };
            for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
                match find(&[name]) {
                    Some((i, p)) if matches!(p.kind, Kind::Scalar(_)) => {
                        set(r, i, Role::Coord(axis))
                    }
                    Some(_) => {
                        return Err(bad(format!(
                            "vertex property '{name}' is a list, expected a scalar"
                        )));
                    }
                    None => return Err(bad(format!("element vertex has no '{name}' property"))),
                }
            }
            // Optional triples count only when all three are scalars.
            let scalar = |names: &[&str]| {
                find(names)
                    .filter(|(_, p)| matches!(p.kind, Kind::Scalar(_)))
                    .map(|(i, _)| i)
            };
            let normals = [
                scalar(&["nx", "normal_x"]),
                scalar(&["ny", "normal_y"]),
                scalar(&["nz", "normal_z"]),
            ];
            if let [Some(a), Some(b), Some(c)] = normals {
                has_normals = true;
                for (axis, i) in [a, b, c].into_iter().enumerate() {
                    set(r, i, Role::Normal(axis));
                }
            }
            let colors = [
                scalar(&["red", "r", "diffuse_red"]),
                scalar(&["green", "g", "diffuse_green"]),
                scalar(&["blue", "b", "diffuse_blue"]),
            ];
            if let [Some(a), Some(b), Some(c)] = colors {
                has_colors = true;
                for (channel, i) in [a, b, c].into_iter().enumerate() {
                    set(r, i, Role::Color(channel));
                }
            }
        }
        if let Some(f) = face
            && let (Some(el), Some(r)) = (header.elements.get(f), roles.get_mut(f))
        {
            let found = el
                .props
                .iter()
                .enumerate()
                .find(|(_, p)| p.name == "vertex_indices" || p.name == "vertex_index");
            match found {
                Some((i, p)) if matches!(p.kind, Kind::List { .. }) => set(r, i, Role::Indices),
                Some((_, p)) => {
                    return Err(bad(format!("face property '{}' must be a list", p.name)));
                }
                None if el.count > 0 => {
                    return Err(bad(
                        "element face has no 'vertex_indices' list property".into()
                    ));
                }
                None => {}
            }
        }
        Ok(Layout {
            roles,
            vertex,
            face,
            has_normals,
            has_colors,
            n_vertices,
        })
    }
}

fn set(roles: &mut [Role], i: usize, role: Role) {
    if let Some(slot) = roles.get_mut(i) {
        *slot = role;
    }
}

// ---------------------------------------------------------------------------------------------
// Body

/// Why reading a value stopped.
#[derive(Debug)]
pub(super) enum Stop {
    /// The data ended.
    Eof,
    /// A value is unusable; the message lacks the location, which the caller adds.
    Bad(String),
    /// A problem that needs no further context.
    Problem(MeshProblem),
}

/// A source of PLY values in file order.
trait Reader {
    /// Starts an element instance (ascii: moves to the next non-blank line).
    fn begin_row(&mut self) -> Result<(), Stop>;
    /// Ends an element instance (ascii: nothing may be left on the line).
    fn end_row(&mut self) -> Result<(), Stop>;
    /// Reads one value of type `t`.
    fn value(&mut self, t: Scalar) -> Result<f64, Stop>;
    /// Skips `n` values of type `t`.
    fn skip(&mut self, t: Scalar, n: usize) -> Result<(), Stop>;
    /// Bytes left; bounds preallocation.
    fn remaining(&self) -> usize;
    /// The fewest bytes one value can take.
    fn min_value_bytes(&self, t: Scalar) -> usize;
    /// Where the reader is, for messages.
    fn location(&self) -> String;
}

fn read_body<R: Reader>(header: &Header, layout: &Layout, mut r: R) -> Result<Mesh, MeshProblem> {
    let mut vertices = Vec::new();
    let mut normals = Vec::new();
    let mut colors = Vec::new();
    let mut faces = Vec::new();
    for (ei, (el, roles)) in header.elements.iter().zip(&layout.roles).enumerate() {
        if el.props.is_empty() {
            // Nothing to read, and nothing that would stop a huge count from spinning.
            continue;
        }
        let min_row: usize = el
            .props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(t) | Kind::List { count: t, .. } => r.min_value_bytes(t),
            })
            .sum();
        let cap = el.count.min(r.remaining() / min_row.max(1));
        let (plural, singular) = match el.name.as_str() {
            "vertex" if ei == layout.vertex => ("vertices".to_owned(), "vertex".to_owned()),
            "face" => ("faces".to_owned(), "face".to_owned()),
            name => (format!("'{name}' elements"), format!("'{name}' element")),
        };
        let fail = |stop: Stop, r: &R, done: usize| match stop {
            Stop::Eof => MeshProblem::Truncated(format!(
                "expected {} {plural}, file ends after {done}",
                el.count
            )),
            Stop::Bad(msg) => {
                MeshProblem::Malformed(format!("{}: {msg} ({singular} {done})", r.location()))
            }
            Stop::Problem(p) => p,
        };
        if ei == layout.vertex {
            vertices.reserve(cap);
            if layout.has_normals {
                normals.reserve(cap);
            }
            if layout.has_colors {
                colors.reserve(cap);
            }
            for i in 0..el.count {
                let (p, n, c) = read_vertex(&mut r, el, roles).map_err(|s| fail(s, &r, i))?;
                vertices.push(Point3::from(p));
                if layout.has_normals {
                    normals.push(Vector3::from(n));
                }
                if layout.has_colors {
                    colors.push(c);
                }
            }
        } else if Some(ei) == layout.face {
            // Most faces are triangles: one triangle per face is the right first guess.
            faces.reserve(cap);
            for i in 0..el.count {
                read_face(&mut r, el, roles, i, layout.n_vertices, &mut faces)
                    .map_err(|s| fail(s, &r, i))?;
            }
        } else {
            for i in 0..el.count {
                skip_row(&mut r, el).map_err(|s| fail(s, &r, i))?;
            }
        }
    }
    Ok(Mesh {
        source: PathBuf::new(),
        vertices,
        faces,
        normals: layout.has_normals.then_some(normals),
        colors: layout.has_colors.then_some(colors),
    })
}

type VertexRow = ([f64; 3], [f64; 3], [u8; 3]);

fn read_vertex<R: Reader>(r: &mut R, el: &Element, roles: &[Role]) -> Result<VertexRow, Stop> {
    r.begin_row()?;
    let mut p = [0.0; 3];
    let mut n = [0.0; 3];
    let mut c = [0u8; 3];
    for (prop, role) in el.props.iter().zip(roles) {
        let named = |s: Stop| within(s, &prop.name);
        match (prop.kind, *role) {
            (Kind::Scalar(t), Role::Coord(a)) => {
                let v = r.value(t).map_err(named)?;
                if let Some(slot) = p.get_mut(a) {
                    *slot = v;
                }
            }
            (Kind::Scalar(t), Role::Normal(a)) => {
                let v = r.value(t).map_err(named)?;
                if let Some(slot) = n.get_mut(a) {
                    *slot = v;
                }
            }
            (Kind::Scalar(t), Role::Color(a)) => {
                let v = r.value(t).map_err(named)?;
                if let Some(slot) = c.get_mut(a) {
                    *slot = color_byte(v, t);
                }
            }
            (Kind::Scalar(t), _) => r.skip(t, 1).map_err(named)?,
            (Kind::List { count, item }, _) => skip_list(r, count, item).map_err(named)?,
        }
    }
    r.end_row()?;
    Ok((p, n, c))
}

fn read_face<R: Reader>(
    r: &mut R,
    el: &Element,
    roles: &[Role],
    face: usize,
    n_vertices: usize,
    faces: &mut Vec<[u32; 3]>,
) -> Result<(), Stop> {
    r.begin_row()?;
    for (prop, role) in el.props.iter().zip(roles) {
        let named = |s: Stop| within(s, &prop.name);
        match (prop.kind, *role) {
            (Kind::List { count, item }, Role::Indices) => {
                let n = list_len(r, count).map_err(named)?;
                if n < 3 {
                    return Err(Stop::Bad(format!(
                        "face has {n} vertices, at least 3 needed"
                    )));
                }
                // Fan triangulation: (v0, v1, v2), (v0, v2, v3), ...
                let (mut first, mut prev) = (0, 0);
                for k in 0..n {
                    let v = r.value(item).map_err(named)?;
                    let idx = vertex_index(v, face, n_vertices)?;
                    match k {
                        0 => first = idx,
                        1 => prev = idx,
                        _ => {
                            faces.push([first, prev, idx]);
                            prev = idx;
                        }
                    }
                }
            }
            (Kind::Scalar(t), _) => r.skip(t, 1).map_err(named)?,
            (Kind::List { count, item }, _) => skip_list(r, count, item).map_err(named)?,
        }
    }
    r.end_row()
}

fn skip_row<R: Reader>(r: &mut R, el: &Element) -> Result<(), Stop> {
    r.begin_row()?;
    for prop in &el.props {
        let named = |s: Stop| within(s, &prop.name);
        match prop.kind {
            Kind::Scalar(t) => r.skip(t, 1).map_err(named)?,
            Kind::List { count, item } => skip_list(r, count, item).map_err(named)?,
        }
    }
    r.end_row()
}

fn skip_list<R: Reader>(r: &mut R, count: Scalar, item: Scalar) -> Result<(), Stop> {
    let n = list_len(r, count)?;
    r.skip(item, n)
}

fn list_len<R: Reader>(r: &mut R, count: Scalar) -> Result<usize, Stop> {
    let n = r.value(count)?;
    if n < 0.0 {
        return Err(Stop::Bad(format!("negative list length {n}")));
    }
    Ok(n as usize)
}

/// Checks a face's vertex index against the header's vertex count.
fn vertex_index(v: f64, face: usize, n_vertices: usize) -> Result<u32, Stop> {
    // NaN, infinities and fractions all fail the round trip through i64.
    if v as i64 as f64 != v {
        return Err(Stop::Bad(format!("{v} is not a vertex index")));
    }
    if v < 0.0 || v >= n_vertices as f64 || v > f64::from(u32::MAX) {
        return Err(Stop::Problem(MeshProblem::FaceIndexOutOfRange {
            face,
            index: v as i64,
            n_vertices,
        }));
    }
    Ok(v as u32)
}

/// Integer colours are taken as 0..255 (16-bit ones scaled down), float colours as 0..1.
fn color_byte(v: f64, t: Scalar) -> u8 {
    let v = match t {
        Scalar::F32 | Scalar::F64 => v * 255.0,
        Scalar::U16 => v / 257.0,
        _ => v,
    };
    // `as` saturates and maps NaN to 0.
    v.round().clamp(0.0, 255.0) as u8
}

fn within(stop: Stop, prop: &str) -> Stop {
    match stop {
        Stop::Bad(msg) => Stop::Bad(format!("{msg} in property '{prop}'")),
        other => other,
    }
}

// ---------------------------------------------------------------------------------------------
// Ascii values (also used by the PCD reader)

/// Whitespace-separated values, one element instance per line; blank lines are skipped.
/// A single pass over the bytes: tokens are cut where they stand, lines are never split off.
pub(super) struct AsciiReader<'a> {
    rest: &'a [u8],
    line_no: usize,
}

/// Whitespace within a line.
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c')
}

impl<'a> AsciiReader<'a> {
    /// `lines_before` is the number of header lines, so that messages give file line numbers.
    pub(super) fn new(body: &'a [u8], lines_before: usize) -> Self {
        AsciiReader {
            rest: body,
            line_no: lines_before,
        }
    }

    fn skip_blanks(&mut self) {
        let n = self.rest.iter().take_while(|&&b| is_blank(b)).count();
        self.rest = self.rest.get(n..).unwrap_or_default();
    }

    /// Moves to the start of the next non-blank line (the previous one must be finished).
    pub(super) fn next_line(&mut self) -> Result<(), Stop> {
        loop {
            self.skip_blanks();
            match self.rest.split_first() {
                None => return Err(Stop::Eof),
                Some((b'\n', tail)) => {
                    self.rest = tail;
                    self.line_no += 1;
                }
                Some(_) => {
                    self.line_no += 1;
                    return Ok(());
                }
            }
        }
    }

    /// The next value on the current line. Running out on the file's last line is truncation,
    /// running out on an earlier line is a malformed line.
    pub(super) fn token(&mut self) -> Result<&'a [u8], Stop> {
        self.skip_blanks();
        let end = self
            .rest
            .iter()
            .position(|b| b.is_ascii_whitespace() || *b == b'\x0b')
            .unwrap_or(self.rest.len());
        if end == 0 {
            return Err(if self.rest.trim_ascii().is_empty() {
                Stop::Eof
            } else {
                Stop::Bad("too few values on the line".into())
            });
        }
        let (token, tail) = self.rest.split_at(end);
        self.rest = tail;
        Ok(token)
    }

    /// Ends the current line; fails if a value is left on it.
    pub(super) fn finish_line(&mut self) -> Result<(), Stop> {
        self.skip_blanks();
        match self.rest.split_first() {
            None => Ok(()),
            Some((b'\n', tail)) => {
                self.rest = tail;
                Ok(())
            }
            Some(_) => {
                let extra = self.token().unwrap_or_default();
                Err(Stop::Bad(format!(
                    "unexpected extra value '{}' at the end of the line",
                    show(extra)
                )))
            }
        }
    }

    /// The next value, parsed as a float (`float`) or an integer.
    pub(super) fn number(&mut self, float: bool) -> Result<f64, Stop> {
        let token = self.token()?;
        let parsed = if float {
            parse_float(token)
        } else {
            parse_int(token).map(|v| v as f64)
        };
        parsed.ok_or_else(|| {
            Stop::Bad(format!(
                "cannot parse '{}' as {}",
                show(token),
                if float { "float" } else { "integer" }
            ))
        })
    }

    /// The current line number (1-based, counting header lines).
    pub(super) fn line_no(&self) -> usize {
        self.line_no
    }

    pub(super) fn remaining(&self) -> usize {
        self.rest.len()
    }
}

/// Exact powers of ten (every one up to 1e22 is exactly representable).
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// Parses a float exactly as `str::parse::<f64>` does. Plain decimals of at most 15 digits
/// take a fast path (the bulk of mesh files, and the parse dominates reading them): both the
/// digits and the power of ten are exact doubles, so one division is correctly rounded.
fn parse_float(token: &[u8]) -> Option<f64> {
    let (negative, body) = match token.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, token),
    };
    let mut mantissa = 0u64;
    let (mut digits, mut decimals, mut dot) = (0usize, 0usize, false);
    let mut fast = body.len() <= 16;
    for &b in body {
        if !fast {
            break;
        }
        match b {
            b'0'..=b'9' => {
                mantissa = mantissa * 10 + u64::from(b - b'0');
                digits += 1;
                decimals += usize::from(dot);
            }
            b'.' if !dot => dot = true,
            _ => fast = false,
        }
    }
    // At most 15 digits keeps the mantissa below 2^53, so it is exact.
    if fast
        && (1..=15).contains(&digits)
        && let Some(&scale) = POW10.get(decimals)
    {
        let v = mantissa as f64 / scale;
        return Some(if negative { -v } else { v });
    }
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// Parses a decimal integer like `str::parse::<i64>`, with a fast path for short ones.
fn parse_int(token: &[u8]) -> Option<i64> {
    let (negative, body) = match token.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, token),
    };
    if body.is_empty() || body.len() > 18 {
        return std::str::from_utf8(token).ok()?.parse().ok();
    }
    let mut v = 0i64;
    for &b in body {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v * 10 + i64::from(b - b'0');
    }
    Some(if negative { -v } else { v })
}

impl Reader for AsciiReader<'_> {
    fn begin_row(&mut self) -> Result<(), Stop> {
        self.next_line()
    }

    fn end_row(&mut self) -> Result<(), Stop> {
        self.finish_line()
    }

    fn value(&mut self, t: Scalar) -> Result<f64, Stop> {
        self.number(t.is_float())
    }

    fn skip(&mut self, _t: Scalar, n: usize) -> Result<(), Stop> {
        for _ in 0..n {
            self.token()?;
        }
        Ok(())
    }

    fn remaining(&self) -> usize {
        AsciiReader::remaining(self)
    }

    fn min_value_bytes(&self, _t: Scalar) -> usize {
        2 // one digit and a separator
    }

    fn location(&self) -> String {
        format!("line {}", self.line_no)
    }
}

// ---------------------------------------------------------------------------------------------
// Binary values

struct BinReader<'a, const BIG_ENDIAN: bool> {
    rest: &'a [u8],
    /// File offset of `rest`, for messages.
    offset: usize,
}

impl<'a, const BIG_ENDIAN: bool> BinReader<'a, BIG_ENDIAN> {
    fn new(body: &'a [u8], offset: usize) -> Self {
        BinReader { rest: body, offset }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], Stop> {
        let (head, tail) = self.rest.split_first_chunk::<N>().ok_or(Stop::Eof)?;
        self.rest = tail;
        self.offset += N;
        Ok(*head)
    }
}

macro_rules! decode {
    ($self:ident, $ty:ty) => {{
        let b = $self.take()?;
        (if BIG_ENDIAN {
            <$ty>::from_be_bytes(b)
        } else {
            <$ty>::from_le_bytes(b)
        }) as f64
    }};
}

impl<const BIG_ENDIAN: bool> Reader for BinReader<'_, BIG_ENDIAN> {
    fn begin_row(&mut self) -> Result<(), Stop> {
        Ok(())
    }

    fn end_row(&mut self) -> Result<(), Stop> {
        Ok(())
    }

    fn value(&mut self, t: Scalar) -> Result<f64, Stop> {
        Ok(match t {
            Scalar::I8 => decode!(self, i8),
            Scalar::U8 => decode!(self, u8),
            Scalar::I16 => decode!(self, i16),
            Scalar::U16 => decode!(self, u16),
            Scalar::I32 => decode!(self, i32),
            Scalar::U32 => decode!(self, u32),
            Scalar::F32 => decode!(self, f32),
            Scalar::F64 => decode!(self, f64),
        })
    }

    fn skip(&mut self, t: Scalar, n: usize) -> Result<(), Stop> {
        let bytes = n.checked_mul(t.size()).ok_or(Stop::Eof)?;
        let tail = self.rest.get(bytes..).ok_or(Stop::Eof)?;
        self.rest = tail;
        self.offset += bytes;
        Ok(())
    }

    fn remaining(&self) -> usize {
        self.rest.len()
    }

    fn min_value_bytes(&self, t: Scalar) -> usize {
        t.size()
    }

    fn location(&self) -> String {
        format!("byte {}", self.offset)
    }
}

// ---------------------------------------------------------------------------------------------
// Small helpers shared with the PCD reader

/// Splits off the first line (without its `\n` or `\r\n`) from the rest.
pub(super) fn split_line(bytes: &[u8]) -> (&[u8], &[u8]) {
    let (line, rest, _) = split_line_terminated(bytes);
    (line, rest)
}

/// [`split_line`], also telling whether the line ended with `\n` (rather than with the file).
pub(super) fn split_line_terminated(bytes: &[u8]) -> (&[u8], &[u8], bool) {
    let (line, rest, terminated) = match bytes.iter().position(|&b| b == b'\n') {
        Some(i) => {
            let (line, rest) = bytes.split_at(i);
            (line, rest.get(1..).unwrap_or_default(), true)
        }
        None => (bytes, &[][..], false),
    };
    (line.strip_suffix(b"\r").unwrap_or(line), rest, terminated)
}

/// A token for an error message: lossy, and clipped so that a binary blob stays readable.
pub(super) fn show(token: &[u8]) -> String {
    clip(&String::from_utf8_lossy(token))
}

/// Clips text for an error message.
pub(super) fn clip(text: &str) -> String {
    const MAX: usize = 40;
    let text = text.trim();
    if text.chars().count() <= MAX {
        text.to_owned()
    } else {
        let mut s: String = text.chars().take(MAX).collect();
        s.push('…');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_ascii_triangle() {
        let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                    property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                    end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        let m = parse_ply(ply).expect("parses");
        assert_eq!(m.vertices.len(), 3);
        assert_eq!(m.faces, vec![[0, 1, 2]]);
    }

    #[test]
    fn negative_index_does_not_wrap() {
        let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                    property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                    end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n";
        assert_eq!(
            parse_ply(ply),
            Err(MeshProblem::FaceIndexOutOfRange {
                face: 0,
                index: -1,
                n_vertices: 3
            })
        );
    }

    #[test]
    fn number_parsing_matches_std() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let mut cases: Vec<String> = [
            "0",
            "-0",
            "+1",
            "1.",
            ".5",
            "-.5",
            ".",
            "-",
            "+",
            "",
            "1e5",
            "1E-3",
            "nan",
            "NaN",
            "inf",
            "-inf",
            "infinity",
            "0.1",
            "0.3",
            "123456789012345",
            "1234567890123456",
            "9007199254740993",
            "0.000000000000001",
            "1.0000000000000002",
            "12.34.5",
            "1-2",
            "0x10",
            "1_0",
            "١",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for _ in 0..20_000 {
            let v: f64 = rng.random_range(-1e6..1e6) * 10f64.powi(rng.random_range(-8..4));
            let digits = rng.random_range(0..18);
            cases.push(format!("{v:.digits$}"));
            cases.push(format!("{}", rng.random_range(-1_000_000i64..1_000_000)));
        }
        for c in &cases {
            let ours = parse_float(c.as_bytes()).map(f64::to_bits);
            let std = c.parse::<f64>().ok().map(f64::to_bits);
            assert_eq!(ours, std, "float '{c}'");
            assert_eq!(parse_int(c.as_bytes()), c.parse::<i64>().ok(), "int '{c}'");
        }
        for c in [
            "9223372036854775807",
            "-9223372036854775808",
            "9223372036854775808",
            "-",
        ] {
            assert_eq!(parse_int(c.as_bytes()), c.parse::<i64>().ok(), "int '{c}'");
        }
    }

    #[test]
    fn line_numbers_count_header_lines() {
        let ply = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                    property float z\nend_header\n0 0 0\n1 abc 0\n";
        match parse_ply(ply) {
            Err(MeshProblem::Malformed(m)) => {
                assert!(m.starts_with("line 9: cannot parse 'abc' as float"), "{m}")
            }
            other => panic!("{other:?}"),
        }
    }
}
