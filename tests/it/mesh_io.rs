//! Mesh readers end to end: every error names the file and the problem; PLY round trips
//! through a test-only writer (ascii, binary little / big endian, many scalar types); PCD and
//! OBJ; random and damaged input never panics; and the real T-LESS and YCB-V models load.

use gpsym::Error;
use gpsym::error::MeshProblem;
use gpsym::mesh::{Format, Mesh};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

// ---------------------------------------------------------------------------------------------
// Helpers

fn write(dir: &TempDir, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).expect("write test file");
    path
}

/// Loads a file that must fail; checks the error names the file and returns the problem.
fn failure(path: &Path) -> (String, MeshProblem) {
    let err = Mesh::load(path).expect_err("loading should fail");
    let text = err.to_string();
    assert!(
        text.contains(&path.display().to_string()),
        "error does not name the file: {text}"
    );
    match err {
        Error::Mesh { path: p, problem } => {
            assert_eq!(p, path);
            (text, problem)
        }
        other => panic!("not a mesh error: {other:?}"),
    }
}

/// Writes `bytes` to `name`, loads it, and checks the error's kind and message.
fn expect_failure(
    name: &str,
    bytes: impl AsRef<[u8]>,
    kind: fn(&MeshProblem) -> bool,
    needle: &str,
) -> MeshProblem {
    let dir = TempDir::new().expect("tempdir");
    let path = write(&dir, name, bytes);
    let (text, problem) = failure(&path);
    assert!(kind(&problem), "{name}: unexpected problem {problem:?}");
    assert!(
        text.contains(needle),
        "{name}: '{text}' does not contain '{needle}'"
    );
    problem
}

fn is_bad_header(p: &MeshProblem) -> bool {
    matches!(p, MeshProblem::BadHeader(_))
}
fn is_truncated(p: &MeshProblem) -> bool {
    matches!(p, MeshProblem::Truncated(_))
}
fn is_malformed(p: &MeshProblem) -> bool {
    matches!(p, MeshProblem::Malformed(_))
}
fn is_out_of_range(p: &MeshProblem) -> bool {
    matches!(
        p,
        MeshProblem::FaceIndexOutOfRange { .. } | MeshProblem::ObjFaceIndexOutOfRange { .. }
    )
}

// ---------------------------------------------------------------------------------------------
// A tiny PLY writer (test only)

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Enc {
    Ascii,
    Le,
    Be,
}

const ENCODINGS: [Enc; 3] = [Enc::Ascii, Enc::Le, Enc::Be];

#[derive(Clone)]
struct PlySpec {
    vertices: Vec<[f64; 3]>,
    normals: Option<Vec<[f64; 3]>>,
    colors: Option<Vec<[u8; 3]>>,
    /// `None`: no face element (a point cloud).
    faces: Option<Vec<Vec<i64>>>,
    coord_type: &'static str,
    count_type: &'static str,
    index_type: &'static str,
    index_name: &'static str,
    /// Comments, obj_info, extra vertex / face properties, an `edge` element and a trailing
    /// `material` element, all of which the reader must skip.
    extras: bool,
}

impl PlySpec {
    fn new(vertices: Vec<[f64; 3]>, faces: Option<Vec<Vec<i64>>>) -> PlySpec {
        PlySpec {
            vertices,
            normals: None,
            colors: None,
            faces,
            coord_type: "float",
            count_type: "uchar",
            index_type: "int",
            index_name: "vertex_indices",
            extras: false,
        }
    }
}

/// Appends one value of PLY type `ty`.
fn put(out: &mut Vec<u8>, enc: Enc, ty: &str, v: f64) {
    macro_rules! bin {
        ($t:ty) => {{
            let x = v as $t;
            out.extend_from_slice(&if enc == Enc::Be {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            });
        }};
    }
    match enc {
        Enc::Ascii => {
            if !matches!(out.last(), None | Some(b'\n')) {
                out.push(b' ');
            }
            out.extend_from_slice(v.to_string().as_bytes());
        }
        _ => match ty {
            "char" | "int8" => bin!(i8),
            "uchar" | "uint8" => bin!(u8),
            "short" | "int16" => bin!(i16),
            "ushort" | "uint16" => bin!(u16),
            "int" | "int32" => bin!(i32),
            "uint" | "uint32" => bin!(u32),
            "float" | "float32" => bin!(f32),
            "double" | "float64" => bin!(f64),
            _ => panic!("unknown type {ty}"),
        },
    }
}

fn end_row(out: &mut Vec<u8>, enc: Enc) {
    if enc == Enc::Ascii {
        out.push(b'\n');
    }
}

fn write_ply(spec: &PlySpec, enc: Enc) -> Vec<u8> {
    let mut h = String::from("ply\n");
    h += match enc {
        Enc::Ascii => "format ascii 1.0\n",
        Enc::Le => "format binary_little_endian 1.0\n",
        Enc::Be => "format binary_big_endian 1.0\n",
    };
    if spec.extras {
        h += "comment written by the gpsym test suite\nobj_info a test cube\n";
    }
    let ct = spec.coord_type;
    writeln!(h, "element vertex {}", spec.vertices.len()).unwrap();
    writeln!(h, "property {ct} x\nproperty {ct} y\nproperty {ct} z").unwrap();
    if spec.extras {
        h += "property float u\nproperty list uchar float texcoord\n";
    }
    if spec.normals.is_some() {
        h += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if spec.colors.is_some() {
        h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    if spec.extras {
        h += "property uchar alpha\nelement edge 2\nproperty int vertex1\nproperty int vertex2\n";
    }
    if let Some(faces) = &spec.faces {
        writeln!(h, "element face {}", faces.len()).unwrap();
        writeln!(
            h,
            "property list {} {} {}",
            spec.count_type, spec.index_type, spec.index_name
        )
        .unwrap();
        if spec.extras {
            h += "property int material_index\nproperty list uchar float texcoord\n";
        }
    }
    if spec.extras {
        h += "element material 1\nproperty float shininess\nproperty list int uchar name\n";
    }
    h += "end_header\n";

    let mut out = h.into_bytes();
    for (i, v) in spec.vertices.iter().enumerate() {
        for &c in v {
            put(&mut out, enc, ct, c);
        }
        if spec.extras {
            put(&mut out, enc, "float", 0.25);
            put(&mut out, enc, "uchar", 2.0);
            put(&mut out, enc, "float", 0.5);
            put(&mut out, enc, "float", -0.5);
        }
        if let Some(n) = &spec.normals {
            for &c in &n[i] {
                put(&mut out, enc, "float", c);
            }
        }
        if let Some(col) = &spec.colors {
            for &c in &col[i] {
                put(&mut out, enc, "uchar", f64::from(c));
            }
        }
        if spec.extras {
            put(&mut out, enc, "uchar", 255.0);
        }
        end_row(&mut out, enc);
    }
    if spec.extras {
        for (a, b) in [(0.0, 1.0), (1.0, 2.0)] {
            put(&mut out, enc, "int", a);
            put(&mut out, enc, "int", b);
            end_row(&mut out, enc);
        }
    }
    if let Some(faces) = &spec.faces {
        for f in faces {
            put(&mut out, enc, spec.count_type, f.len() as f64);
            for &i in f {
                put(&mut out, enc, spec.index_type, i as f64);
            }
            if spec.extras {
                put(&mut out, enc, "int", 7.0);
                put(&mut out, enc, "uchar", 0.0);
            }
            end_row(&mut out, enc);
        }
    }
    if spec.extras {
        put(&mut out, enc, "float", 0.5);
        put(&mut out, enc, "int", 3.0);
        for c in b"abc" {
            put(&mut out, enc, "uchar", f64::from(*c));
        }
        end_row(&mut out, enc);
    }
    out
}

/// Offset of the first body byte.
fn body_start(ply: &[u8]) -> usize {
    let marker = b"end_header\n";
    ply.windows(marker.len())
        .position(|w| w == marker)
        .expect("end_header")
        + marker.len()
}

/// Number of header lines.
fn header_lines(ply: &[u8]) -> usize {
    ply[..body_start(ply)]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

fn cube_vertices() -> Vec<[f64; 3]> {
    vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ]
}

fn cube_quads() -> Vec<Vec<i64>> {
    vec![
        vec![0, 3, 2, 1],
        vec![4, 5, 6, 7],
        vec![0, 1, 5, 4],
        vec![1, 2, 6, 5],
        vec![2, 3, 7, 6],
        vec![3, 0, 4, 7],
    ]
}

/// Fan triangulation, as the readers do it.
fn fan(polys: &[Vec<i64>]) -> Vec<[u32; 3]> {
    polys
        .iter()
        .flat_map(|p| (2..p.len()).map(move |k| [p[0] as u32, p[k - 1] as u32, p[k] as u32]))
        .collect()
}

fn cube_triangles() -> Vec<Vec<i64>> {
    fan(&cube_quads())
        .into_iter()
        .map(|t| t.iter().map(|&i| i64::from(i)).collect())
        .collect()
}

fn points(v: &[[f64; 3]]) -> Vec<Point3<f64>> {
    v.iter().map(|&p| Point3::from(p)).collect()
}

fn load_bytes(dir: &TempDir, name: &str, bytes: &[u8]) -> Mesh {
    let path = write(dir, name, bytes);
    Mesh::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

// ---------------------------------------------------------------------------------------------
// PLY round trips

#[test]
fn ply_cube_round_trips_in_every_encoding() {
    let dir = TempDir::new().unwrap();
    let spec = PlySpec::new(cube_vertices(), Some(cube_triangles()));
    for enc in ENCODINGS {
        let mesh = load_bytes(&dir, &format!("cube_{enc:?}.ply"), &write_ply(&spec, enc));
        assert_eq!(mesh.vertices(), points(&cube_vertices()), "{enc:?}");
        assert_eq!(mesh.faces(), fan(&cube_quads()), "{enc:?}");
        assert_eq!(mesh.normals(), None);
        assert_eq!(mesh.colors(), None);
        assert!(!mesh.is_point_cloud());
        assert!((mesh.surface_area() - 6.0).abs() < 1e-12);
        assert_eq!(mesh.source(), dir.path().join(format!("cube_{enc:?}.ply")));
    }
}

#[test]
fn ply_quads_and_polygons_are_fan_triangulated() {
    let dir = TempDir::new().unwrap();
    let spec = PlySpec::new(cube_vertices(), Some(cube_quads()));
    for enc in ENCODINGS {
        let mesh = load_bytes(&dir, "quads.ply", &write_ply(&spec, enc));
        assert_eq!(mesh.faces().len(), 12);
        assert_eq!(mesh.faces()[..2], [[0, 3, 2], [0, 2, 1]]);
        assert_eq!(mesh.faces(), fan(&cube_quads()));
    }
    // A hexagon and a triangle in one file.
    let hexagon: Vec<[f64; 3]> = (0..6)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::FRAC_PI_3;
            [a.cos(), a.sin(), 0.0]
        })
        .collect();
    let spec = PlySpec::new(hexagon, Some(vec![vec![0, 1, 2, 3, 4, 5], vec![5, 0, 2]]));
    for enc in ENCODINGS {
        let mesh = load_bytes(&dir, "hexagon.ply", &write_ply(&spec, enc));
        assert_eq!(
            mesh.faces(),
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5], [5, 0, 2]]
        );
    }
}

#[test]
fn ply_reads_normals_and_colors_and_skips_everything_else() {
    let dir = TempDir::new().unwrap();
    let normals: Vec<[f64; 3]> = cube_vertices()
        .iter()
        .map(|v| [2.0 * v[0] - 1.0, 2.0 * v[1] - 1.0, 2.0 * v[2] - 1.0])
        .collect();
    let colors: Vec<[u8; 3]> = (0..8u8).map(|i| [i * 30, 255 - i * 30, i]).collect();
    let mut spec = PlySpec::new(cube_vertices(), Some(cube_quads()));
    spec.normals = Some(normals.clone());
    spec.colors = Some(colors.clone());
    spec.extras = true;
    let expected_normals: Vec<Vector3<f64>> = normals.iter().map(|&n| Vector3::from(n)).collect();
    for enc in ENCODINGS {
        let mesh = load_bytes(&dir, "rich.ply", &write_ply(&spec, enc));
        assert_eq!(mesh.vertices(), points(&cube_vertices()), "{enc:?}");
        assert_eq!(mesh.faces(), fan(&cube_quads()), "{enc:?}");
        assert_eq!(mesh.normals(), Some(&expected_normals[..]), "{enc:?}");
        assert_eq!(mesh.colors(), Some(&colors[..]), "{enc:?}");
    }
    // Only the colours, no normals.
    spec.normals = None;
    let mesh = load_bytes(&dir, "colors.ply", &write_ply(&spec, Enc::Le));
    assert_eq!(mesh.normals(), None);
    assert_eq!(mesh.colors(), Some(&colors[..]));
}

#[test]
fn ply_accepts_every_scalar_type() {
    let dir = TempDir::new().unwrap();
    let coord_types = [
        "float", "double", "float32", "float64", "int", "short", "uchar", "char",
    ];
    let list_types = [
        ("uchar", "int"),
        ("uint8", "uint32"),
        ("ushort", "ushort"),
        ("int", "int"),
        ("char", "uchar"),
        ("uint", "short"),
        ("uchar", "uint"),
    ];
    for coord in coord_types {
        for (count, index) in list_types {
            for name in ["vertex_indices", "vertex_index"] {
                let mut spec = PlySpec::new(cube_vertices(), Some(cube_quads()));
                spec.coord_type = coord;
                spec.count_type = count;
                spec.index_type = index;
                spec.index_name = name;
                for enc in ENCODINGS {
                    let what = format!("{coord} / list {count} {index} {name} / {enc:?}");
                    let mesh = load_bytes(&dir, "types.ply", &write_ply(&spec, enc));
                    assert_eq!(mesh.vertices(), points(&cube_vertices()), "{what}");
                    assert_eq!(mesh.faces(), fan(&cube_quads()), "{what}");
                }
            }
        }
    }
}

#[test]
fn ply_float_colors_are_scaled_from_unit_range() {
    let dir = TempDir::new().unwrap();
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
               property double z\nproperty float red\nproperty float green\nproperty float blue\n\
               element face 1\nproperty list uchar int vertex_indices\nend_header\n\
               0 0 0 1 0.5 0\n1 0 0 0 0 0\n0 1 0 0.2 1 1\n3 0 1 2\n";
    let mesh = load_bytes(&dir, "floatcolor.ply", ply.as_bytes());
    assert_eq!(
        mesh.colors(),
        Some(&[[255, 128, 0], [0, 0, 0], [51, 255, 255]][..])
    );
}

#[test]
fn ply_without_faces_is_a_point_cloud() {
    let dir = TempDir::new().unwrap();
    let spec = PlySpec::new(cube_vertices(), None);
    for enc in ENCODINGS {
        let mesh = load_bytes(&dir, "cloud.ply", &write_ply(&spec, enc));
        assert!(mesh.is_point_cloud());
        assert_eq!(mesh.vertices(), points(&cube_vertices()));
    }
    // An empty face element is a point cloud as well.
    let spec = PlySpec::new(cube_vertices(), Some(vec![]));
    let mesh = load_bytes(&dir, "cloud0.ply", &write_ply(&spec, Enc::Ascii));
    assert!(mesh.is_point_cloud());
}

#[test]
fn ply_tolerates_crlf_and_blank_lines() {
    let dir = TempDir::new().unwrap();
    let spec = PlySpec::new(cube_vertices(), Some(cube_triangles()));
    let ascii = String::from_utf8(write_ply(&spec, Enc::Ascii)).unwrap();
    let crlf = ascii.replace('\n', "\r\n") + "\r\n\r\n";
    let mesh = load_bytes(&dir, "crlf.ply", crlf.as_bytes());
    assert_eq!(mesh.faces(), fan(&cube_quads()));
    // Binary body after a CRLF header.
    let le = write_ply(&spec, Enc::Le);
    let start = body_start(&le);
    let header = String::from_utf8(le[..start].to_vec())
        .unwrap()
        .replace('\n', "\r\n");
    let mut bytes = header.into_bytes();
    bytes.extend_from_slice(&le[start..]);
    let mesh = load_bytes(&dir, "crlf_bin.ply", &bytes);
    assert_eq!(mesh.vertices(), points(&cube_vertices()));
}

// ---------------------------------------------------------------------------------------------
// PLY errors

#[test]
fn truncated_ascii_ply() {
    let spec = PlySpec::new(cube_vertices(), Some(cube_triangles()));
    let ascii = write_ply(&spec, Enc::Ascii);
    let start = body_start(&ascii);
    let lines: Vec<&[u8]> = ascii[start..].split_inclusive(|&b| b == b'\n').collect();
    let cut = |n_lines: usize, extra: &[u8]| {
        let mut b = ascii[..start].to_vec();
        for l in &lines[..n_lines] {
            b.extend_from_slice(l);
        }
        b.extend_from_slice(extra);
        b
    };
    expect_failure(
        "t1.ply",
        cut(3, b""),
        is_truncated,
        "truncated file: expected 8 vertices, file ends after 3",
    );
    // A partial last line is truncation, not a malformed line.
    expect_failure(
        "t2.ply",
        cut(3, b"0 1"),
        is_truncated,
        "expected 8 vertices, file ends after 3",
    );
    expect_failure(
        "t3.ply",
        cut(8 + 5, b""),
        is_truncated,
        "expected 12 faces, file ends after 5",
    );
    expect_failure(
        "t4.ply",
        cut(8 + 5, b"3 1"),
        is_truncated,
        "expected 12 faces, file ends after 5",
    );
    expect_failure(
        "t5.ply",
        &ascii[..start],
        is_truncated,
        "expected 8 vertices, file ends after 0",
    );
}

#[test]
fn truncated_binary_ply() {
    let spec = PlySpec::new(cube_vertices(), Some(cube_triangles()));
    for enc in [Enc::Le, Enc::Be] {
        let bin = write_ply(&spec, enc);
        let start = body_start(&bin);
        // 12 bytes per vertex (3 floats), 13 per triangle (uchar + 3 ints).
        expect_failure(
            "b1.ply",
            &bin[..start + 12 * 3 + 5],
            is_truncated,
            "truncated file: expected 8 vertices, file ends after 3",
        );
        expect_failure(
            "b2.ply",
            &bin[..start + 12 * 8 + 13 * 5 + 2],
            is_truncated,
            "expected 12 faces, file ends after 5",
        );
        expect_failure(
            "b3.ply",
            &bin[..bin.len() - 1],
            is_truncated,
            "expected 12 faces, file ends after 11",
        );
    }
    // Truncation inside a skipped element names that element.
    let mut spec = PlySpec::new(cube_vertices(), Some(cube_triangles()));
    spec.extras = true;
    let bin = write_ply(&spec, Enc::Le);
    expect_failure(
        "b4.ply",
        &bin[..bin.len() - 1],
        is_truncated,
        "expected 1 'material' elements, file ends after 0",
    );
}

#[test]
fn ply_bad_headers() {
    let good = String::from_utf8(write_ply(
        &PlySpec::new(cube_vertices(), Some(cube_triangles())),
        Enc::Ascii,
    ))
    .unwrap();
    let cases: Vec<(String, &str)> = vec![
        (
            good.replacen("ply", "plx", 1),
            "bad header: missing 'ply' magic",
        ),
        (String::new(), "missing 'ply' magic"),
        (
            good.replace("format ascii 1.0", "format binary_middle_endian 1.0"),
            "line 2: unknown format 'binary_middle_endian'",
        ),
        (
            good.replace("property float x", "property float"),
            "line 4: expected 'property <type> <name>'",
        ),
        (
            good.replace("property float y", "property flaot y"),
            "line 5: unknown property type 'flaot'",
        ),
        (
            good.replace("property list uchar int", "property list float int"),
            "floating-point count type",
        ),
        (
            good.replace("element vertex 8", "element vertex abc"),
            "line 3: cannot parse element count 'abc'",
        ),
        (
            good.replace("element vertex 8", "element vertex -8"),
            "cannot parse element count '-8'",
        ),
        (
            good.replace("property float z\n", ""),
            "element vertex has no 'z' property",
        ),
        (
            good.replace("property float x", "property list uchar float x"),
            "vertex property 'x' is a list",
        ),
        (
            good.replace("vertex_indices", "corners"),
            "element face has no 'vertex_indices' list property",
        ),
        (good.replace("format ascii 1.0\n", ""), "no 'format' line"),
        (
            good.replace("element vertex 8", "element vertices 8"),
            "no 'element vertex' line",
        ),
        (
            good.replace("element face", "element vertex 0\nelement face"),
            "more than one 'element vertex'",
        ),
        (
            good.replace("element vertex 8", "property float w\nelement vertex 8"),
            "line 3: property line before any element line",
        ),
        (
            good.replace("element face", "elephant face"),
            "line 7: unexpected header line 'elephant face 12'",
        ),
    ];
    for (i, (bytes, needle)) in cases.into_iter().enumerate() {
        expect_failure(&format!("h{i}.ply"), bytes, is_bad_header, needle);
    }
    // Cut inside the header, at a line end and inside a line.
    let at_line_end = &good[..good.find("element face").unwrap()];
    expect_failure(
        "h_end.ply",
        at_line_end,
        is_truncated,
        "file ends inside the header (after line 6), before end_header",
    );
    expect_failure(
        "h_cut.ply",
        &good[..40],
        is_truncated,
        "file ends inside the header (line 4), before end_header",
    );
}

#[test]
fn ply_malformed_ascii_values_give_line_numbers() {
    let spec = PlySpec::new(cube_vertices(), Some(cube_triangles()));
    let ascii = String::from_utf8(write_ply(&spec, Enc::Ascii)).unwrap();
    let h = header_lines(ascii.as_bytes());
    let mut lines: Vec<String> = ascii.lines().map(str::to_owned).collect();
    // Vertex 5, the y value.
    lines[h + 5] = "1 abc 1".into();
    expect_failure(
        "m1.ply",
        lines.join("\n"),
        is_malformed,
        &format!(
            "line {}: cannot parse 'abc' as float in property 'y' (vertex 5)",
            h + 6
        ),
    );
    let mut lines: Vec<String> = ascii.lines().map(str::to_owned).collect();
    lines[h + 8 + 2] = "3 0 1.5 2".into();
    expect_failure(
        "m2.ply",
        lines.join("\n"),
        is_malformed,
        &format!("line {}: cannot parse '1.5' as integer", h + 8 + 3),
    );
    let mut lines: Vec<String> = ascii.lines().map(str::to_owned).collect();
    lines[h + 1] = "1 0 0 7".into();
    expect_failure(
        "m3.ply",
        lines.join("\n"),
        is_malformed,
        &format!("line {}: unexpected extra value '7'", h + 2),
    );
    let mut lines: Vec<String> = ascii.lines().map(str::to_owned).collect();
    lines[h + 1] = "1 0".into();
    expect_failure(
        "m4.ply",
        lines.join("\n"),
        is_malformed,
        &format!("line {}: too few values on the line", h + 2),
    );
    let mut lines: Vec<String> = ascii.lines().map(str::to_owned).collect();
    lines[h + 8] = "2 0 1".into();
    expect_failure(
        "m5.ply",
        lines.join("\n"),
        is_malformed,
        "face has 2 vertices, at least 3 needed (face 0)",
    );
}

#[test]
fn ply_face_index_out_of_range() {
    let mut faces = cube_triangles();
    faces[4] = vec![0, 1, 8];
    let spec = PlySpec::new(cube_vertices(), Some(faces));
    for enc in ENCODINGS {
        let p = expect_failure(
            "range.ply",
            write_ply(&spec, enc),
            is_out_of_range,
            "face 4 refers to vertex 8, but there are only 8 vertices",
        );
        assert_eq!(
            p,
            MeshProblem::FaceIndexOutOfRange {
                face: 4,
                index: 8,
                n_vertices: 8
            }
        );
    }
}

#[test]
fn ply_negative_face_index_does_not_wrap() {
    let mut faces = cube_triangles();
    faces[2] = vec![0, -1, 2];
    let spec = PlySpec::new(cube_vertices(), Some(faces));
    for enc in ENCODINGS {
        expect_failure(
            "neg.ply",
            write_ply(&spec, enc),
            is_out_of_range,
            "face 2 refers to vertex -1, but there are only 8 vertices",
        );
    }
    // An unsigned index type reads 0xFFFFFFFF as 4294967295, not -1.
    let mut faces = cube_triangles();
    faces[3] = vec![0, 1, u32::MAX as i64];
    let mut spec = PlySpec::new(cube_vertices(), Some(faces));
    spec.index_type = "uint";
    for enc in ENCODINGS {
        expect_failure(
            "uneg.ply",
            write_ply(&spec, enc),
            is_out_of_range,
            "face 3 refers to vertex 4294967295",
        );
    }
}

#[test]
fn ply_non_finite_coordinates() {
    for (k, bad) in [
        (2usize, f64::NAN),
        (6, f64::INFINITY),
        (7, f64::NEG_INFINITY),
    ] {
        let mut v = cube_vertices();
        v[k][1] = bad;
        let spec = PlySpec::new(v, Some(cube_triangles()));
        for enc in ENCODINGS {
            let p = expect_failure(
                "nan.ply",
                write_ply(&spec, enc),
                |p| matches!(p, MeshProblem::NonFinite { .. }),
                &format!("vertex {k} has a non-finite coordinate"),
            );
            assert_eq!(p, MeshProblem::NonFinite { vertex: k });
        }
    }
}

#[test]
fn empty_and_degenerate_inputs() {
    let no_vertices = |p: &MeshProblem| *p == MeshProblem::NoVertices;
    let spec = PlySpec::new(vec![], None);
    for enc in ENCODINGS {
        expect_failure(
            "empty.ply",
            write_ply(&spec, enc),
            no_vertices,
            "no vertices",
        );
    }
    let spec = PlySpec::new(vec![], Some(vec![]));
    expect_failure(
        "empty2.ply",
        write_ply(&spec, Enc::Le),
        no_vertices,
        "no vertices",
    );
    expect_failure("empty.obj", "# nothing here\n", no_vertices, "no vertices");
    expect_failure(
        "empty.pcd",
        pcd_header("ascii", 0, "x y z", "4 4 4", "F F F"),
        no_vertices,
        "no vertices",
    );

    // Distinct vertices, but every face degenerate.
    let line = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [3.0, 0.0, 0.0],
    ];
    let spec = PlySpec::new(
        line,
        Some(vec![vec![0, 1, 2], vec![1, 2, 3], vec![0, 0, 3]]),
    );
    for enc in ENCODINGS {
        expect_failure(
            "flat.ply",
            write_ply(&spec, enc),
            |p| *p == MeshProblem::ZeroArea,
            "zero-area mesh",
        );
    }
    // All points at one place.
    let spec = PlySpec::new(vec![[0.5, 0.5, 0.5]; 4], None);
    expect_failure(
        "dot.ply",
        write_ply(&spec, Enc::Ascii),
        |p| *p == MeshProblem::ZeroExtent,
        "all points coincide",
    );
}

#[test]
fn unsupported_extension_and_missing_files() {
    for name in ["model.stl", "model", "model.ply.bak"] {
        expect_failure(
            name,
            "solid x\n",
            |p| *p == MeshProblem::UnsupportedFormat,
            "unsupported file type",
        );
    }
    let dir = TempDir::new().unwrap();
    for name in ["missing.ply", "missing.obj", "missing.pcd", "missing.PLY"] {
        let path = dir.path().join(name);
        let (text, problem) = failure(&path);
        assert!(matches!(problem, MeshProblem::Io(_)), "{name}: {problem:?}");
        assert!(text.contains("cannot read file"), "{text}");
    }
}

#[test]
fn huge_header_counts_fail_fast_without_allocating() {
    let start = std::time::Instant::now();
    let counts = [usize::MAX, 1 << 40, 1_000_000_000_000];
    for count in counts {
        for enc in ["ascii", "binary_little_endian", "binary_big_endian"] {
            let ply = format!(
                "ply\nformat {enc} 1.0\nelement vertex {count}\nproperty float x\n\
                 property float y\nproperty float z\nelement face {count}\n\
                 property list uint uint vertex_indices\nend_header\n"
            );
            let mut bytes = ply.into_bytes();
            bytes.extend_from_slice(&[0u8; 64]);
            let r = Mesh::from_bytes(&bytes, Format::Ply, Path::new("huge.ply"));
            assert!(r.is_err(), "{enc}");
        }
        // A list with a huge count in a valid vertex set.
        let mut spec = PlySpec::new(cube_vertices(), Some(vec![vec![0, 1, 2]]));
        spec.count_type = "uint";
        let mut bin = write_ply(&spec, Enc::Le);
        let at = body_start(&bin) + 12 * 8;
        bin[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let r = Mesh::from_bytes(&bin, Format::Ply, Path::new("huge.ply"));
        assert!(
            matches!(
                r,
                Err(Error::Mesh {
                    problem: MeshProblem::Truncated(_),
                    ..
                })
            ),
            "{r:?}"
        );

        let pcd = pcd_header("binary", count, "x y z", "4 4 4", "F F F");
        let r = Mesh::from_bytes(pcd.as_bytes(), Format::Pcd, Path::new("huge.pcd"));
        assert!(r.is_err());
    }
    // A huge COUNT on a skipped field.
    for data in ["ascii", "binary"] {
        let pcd = format!(
            "VERSION 0.7\nFIELDS x y z pad\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 {}\n\
             WIDTH 1\nPOINTS 1\nDATA {data}\n1 2 3 4\n",
            usize::MAX / 2 + 1
        );
        let r = Mesh::from_bytes(pcd.as_bytes(), Format::Pcd, Path::new("count.pcd"));
        assert!(
            matches!(
                r,
                Err(Error::Mesh {
                    problem: MeshProblem::Truncated(_),
                    ..
                })
            ),
            "{r:?}"
        );
    }
    // Elements without properties cannot make the reader spin.
    let ply = format!(
        "ply\nformat binary_little_endian 1.0\nelement nothing {}\nelement vertex 0\n\
         property float x\nproperty float y\nproperty float z\nend_header\n",
        usize::MAX
    );
    // Parsed quickly, and then refused: no vertices.
    let r = Mesh::from_bytes(ply.as_bytes(), Format::Ply, Path::new("spin.ply"));
    assert!(
        matches!(
            r,
            Err(Error::Mesh {
                problem: MeshProblem::NoVertices,
                ..
            })
        ),
        "{r:?}"
    );
    assert!(
        start.elapsed().as_secs_f64() < 5.0,
        "took {:?}",
        start.elapsed()
    );
}

// ---------------------------------------------------------------------------------------------
// PCD

fn pcd_header(data: &str, points: usize, fields: &str, sizes: &str, types: &str) -> String {
    let n = fields.split_whitespace().count();
    let counts = vec!["1"; n].join(" ");
    format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\n\
         TYPE {types}\nCOUNT {counts}\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n\
         POINTS {points}\nDATA {data}\n"
    )
}

/// A PCD file and the points, normals and colours it should load to.
struct PcdSample {
    bytes: Vec<u8>,
    points: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    colors: Vec<[u8; 3]>,
}

/// An organised 3 × 3 cloud with normals, packed rgb, intensity and a 3-byte padding field;
/// point 4 is NaN (missing).
fn write_pcd(binary: bool) -> PcdSample {
    let mut out = String::from(
        "# .PCD v0.7\nVERSION .7\nFIELDS x y z normal_x normal_y normal_z rgb intensity _\n\
         SIZE 4 4 8 4 4 4 4 2 1\nTYPE F F F F F F F U U\nCOUNT 1 1 1 1 1 1 1 1 3\nWIDTH 3\n\
         HEIGHT 3\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 9\n",
    );
    out += if binary {
        "DATA binary\n"
    } else {
        "DATA ascii\n"
    };
    let mut bytes = out.into_bytes();
    let (mut pts, mut nrm, mut col) = (vec![], vec![], vec![]);
    for i in 0..9u8 {
        let f = f64::from(i);
        let nan = i == 4;
        let p = if nan { [f64::NAN; 3] } else { [f, 0.5 * f, -f] };
        let n = [0.0, 0.0, 1.0];
        let c = [i * 20, 100, 255 - i];
        let packed = f32::from_bits(u32::from_be_bytes([0, c[0], c[1], c[2]]));
        if !nan {
            pts.push(p);
            nrm.push(n);
            col.push(c);
        }
        if binary {
            bytes.extend_from_slice(&(p[0] as f32).to_le_bytes());
            bytes.extend_from_slice(&(p[1] as f32).to_le_bytes());
            bytes.extend_from_slice(&p[2].to_le_bytes());
            for v in n {
                bytes.extend_from_slice(&(v as f32).to_le_bytes());
            }
            bytes.extend_from_slice(&packed.to_le_bytes());
            bytes.extend_from_slice(&1000u16.to_le_bytes());
            bytes.extend_from_slice(&[9, 9, 9]);
        } else {
            let xyz = if nan {
                "nan nan nan".to_owned()
            } else {
                format!("{} {} {}", p[0], p[1], p[2])
            };
            bytes.extend_from_slice(
                format!("{xyz} {} {} {} {:e} 1000 9 9 9\n", n[0], n[1], n[2], packed).as_bytes(),
            );
        }
    }
    PcdSample {
        bytes,
        points: pts,
        normals: nrm,
        colors: col,
    }
}

#[test]
fn pcd_ascii_and_binary_round_trip() {
    let dir = TempDir::new().unwrap();
    for binary in [false, true] {
        let PcdSample {
            bytes,
            points: pts,
            normals: nrm,
            colors: col,
        } = write_pcd(binary);
        let mesh = load_bytes(&dir, "cloud.pcd", &bytes);
        assert!(mesh.is_point_cloud());
        assert_eq!(mesh.vertices().len(), 8, "the NaN point is dropped");
        assert_eq!(mesh.vertices(), points(&pts), "binary = {binary}");
        let nrm: Vec<Vector3<f64>> = nrm.iter().map(|&n| Vector3::from(n)).collect();
        assert_eq!(mesh.normals(), Some(&nrm[..]));
        assert_eq!(mesh.colors(), Some(&col[..]));
    }
    // x y z only, unorganised, ascii with integer-typed extra field.
    let mut pcd = pcd_header("ascii", 3, "x y z label", "4 4 4 4", "F F F I");
    pcd += "1 2 3 -7\n4 5 6 0\n-1 0 2.5 12\n";
    let mesh = load_bytes(&dir, "plain.pcd", pcd.as_bytes());
    assert_eq!(
        mesh.vertices(),
        points(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [-1.0, 0.0, 2.5]])
    );
    assert_eq!(mesh.normals(), None);
    assert_eq!(mesh.colors(), None);
}

#[test]
fn pcd_errors() {
    let ascii = write_pcd(false).bytes;
    let binary = write_pcd(true).bytes;
    let text = String::from_utf8(ascii.clone()).unwrap();
    expect_failure(
        "c.pcd",
        text.replace("DATA ascii", "DATA binary_compressed"),
        is_bad_header,
        "binary_compressed PCD is not supported",
    );
    expect_failure(
        "noz.pcd",
        pcd_header("ascii", 1, "x y", "4 4", "F F") + "1 2\n",
        is_bad_header,
        "no 'z' field",
    );
    expect_failure(
        "size.pcd",
        text.replace("SIZE 4 4 8", "SIZE 4 8"),
        is_bad_header,
        "SIZE has 8 entries but FIELDS has 9",
    );
    expect_failure(
        "type.pcd",
        text.replace("TYPE F F F", "TYPE F Q F"),
        is_bad_header,
        "line 5: unknown TYPE 'Q'",
    );
    expect_failure(
        "points.pcd",
        text.replace("POINTS 9", "POINTS 10"),
        is_bad_header,
        "POINTS 10 does not match WIDTH * HEIGHT = 9",
    );
    expect_failure(
        "data.pcd",
        text.replace("DATA ascii", "DATA hex"),
        is_bad_header,
        "unknown DATA type 'hex'",
    );
    expect_failure(
        "key.pcd",
        text.replace("VIEWPOINT", "VIEWPINT"),
        is_bad_header,
        "line 9: unknown header entry 'VIEWPINT'",
    );
    expect_failure(
        "hdr.pcd",
        &text[..60],
        is_truncated,
        "file ends inside the header",
    );
    // Body problems.
    // 4 + 4 + 8 + 3 * 4 + 4 + 2 + 3 bytes per point.
    let header_len = binary.len() - 9 * 37;
    expect_failure(
        "tb.pcd",
        &binary[..header_len + 37 * 4 + 10],
        is_truncated,
        "expected 9 points, file ends after 4",
    );
    let lines: Vec<&str> = text.lines().collect();
    expect_failure(
        "ta.pcd",
        lines[..11 + 6].join("\n"),
        is_truncated,
        "expected 9 points, file ends after 6",
    );
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[11 + 2] = bad[11 + 2].replacen("2 ", "two ", 1);
    expect_failure(
        "ma.pcd",
        bad.join("\n"),
        is_malformed,
        "line 14: cannot parse 'two' as float in field 'x' (point 2)",
    );
    // Only NaN points.
    let pcd = pcd_header("ascii", 2, "x y z", "4 4 4", "F F F") + "nan nan nan\nNaN 1 2\n";
    expect_failure(
        "nan.pcd",
        pcd,
        |p| *p == MeshProblem::NoVertices,
        "no vertices",
    );
    // Inf is an error, not a missing point.
    let pcd = pcd_header("ascii", 2, "x y z", "4 4 4", "F F F") + "1 2 3\ninf 1 2\n";
    expect_failure(
        "inf.pcd",
        pcd,
        |p| *p == MeshProblem::NonFinite { vertex: 1 },
        "vertex 1 has a non-finite coordinate",
    );
}

// ---------------------------------------------------------------------------------------------
// OBJ

const CUBE_OBJ: &str = "# cube in two objects\nmtllib does_not_exist.mtl\n\
v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 -1\nvn 0 0 1\n\
o bottom_top\nusemtl missing_material\nf 1/1/1 4/2/1 3/3/1 2/1/1\nf 5/1/2 6/2/2 7/3/2 8/1/2\n\
o sides\nf 1 2 6 5\nf 2 3 7 6\nf -6 -5 -1 -2\nf 4//1 1//1 5//1 8//1\nl 1 2\n";

#[test]
fn obj_merges_objects_triangulates_and_ignores_missing_materials() {
    let dir = TempDir::new().unwrap();
    let mesh = load_bytes(&dir, "cube.obj", CUBE_OBJ.as_bytes());
    assert_eq!(mesh.faces().len(), 12);
    assert!((mesh.surface_area() - 6.0).abs() < 1e-6);
    // Each object carries the vertices it uses: 8 + 8.
    assert_eq!(mesh.vertices().len(), 16);
    assert!(
        mesh.vertices()
            .iter()
            .all(|v| v.coords.iter().all(|&c| c == 0.0 || c == 1.0))
    );
    assert_eq!(mesh.source(), dir.path().join("cube.obj"));
}

#[test]
fn obj_without_faces_is_a_point_cloud() {
    let dir = TempDir::new().unwrap();
    let mesh = load_bytes(
        &dir,
        "cloud.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 2 0 2\nv 0 0 1 1 0 0\nvn 0 0 1\n",
    );
    assert!(mesh.is_point_cloud());
    assert_eq!(
        mesh.vertices(),
        points(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    );
}

#[test]
fn obj_errors() {
    let cube_v = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
    let p = expect_failure(
        "range.obj",
        format!("{cube_v}f 1 2 3\nf 1 2 9\n"),
        is_out_of_range,
        "line 10: face 2 refers to vertex 9, but there are only 8 vertices",
    );
    assert_eq!(
        p,
        MeshProblem::ObjFaceIndexOutOfRange {
            line: 10,
            face: 2,
            index: 9,
            n_vertices: 8
        }
    );
    expect_failure(
        "neg.obj",
        format!("{cube_v}f -9 1 2\n"),
        is_out_of_range,
        "line 9: face 1 refers to vertex -9, but there are only 8 vertices",
    );
    expect_failure(
        "zero.obj",
        format!("{cube_v}f 0 1 2\n"),
        is_malformed,
        "line 9: index 0 is invalid",
    );
    expect_failure(
        "vt.obj",
        format!("{cube_v}vt 0 0\nf 1/1 2/2 3/1\n"),
        is_malformed,
        "line 10: refers to texture coordinate 2, but there are only 1",
    );
    expect_failure(
        "v.obj",
        "v 0 0 0\nv 1 0 0\nv 1 abc 0\nf 1 2 3\n",
        is_malformed,
        "line 3: cannot parse 'abc' as a coordinate",
    );
    expect_failure(
        "w.obj",
        "v 0 0 0 0\n",
        is_malformed,
        "line 1: vertex has weight w = 0",
    );
    expect_failure(
        "vn.obj",
        format!("{cube_v}vn 1 0\n"),
        is_malformed,
        "line 9: a 'vn' line needs 3 numbers",
    );
    expect_failure(
        "f.obj",
        format!("{cube_v}f 1 2 x\n"),
        is_malformed,
        "line 9: cannot parse 'x' as a face vertex",
    );
    expect_failure(
        "f0.obj",
        format!("{cube_v}f\n"),
        is_malformed,
        "line 9: 'f' line without vertices",
    );
    expect_failure(
        "utf.obj",
        b"v 0 0 0\nv \xff 0 0\n",
        is_malformed,
        "line 2: not valid UTF-8",
    );
    expect_failure(
        "nan.obj",
        "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
        |p| matches!(p, MeshProblem::NonFinite { .. }),
        "non-finite coordinate",
    );
}

// ---------------------------------------------------------------------------------------------
// Robustness: random and damaged bytes never panic

fn samples() -> Vec<(Format, Vec<u8>)> {
    let mut spec = PlySpec::new(cube_vertices(), Some(cube_quads()));
    spec.extras = true;
    spec.colors = Some(vec![[1, 2, 3]; 8]);
    spec.normals = Some(cube_vertices());
    let mut out: Vec<(Format, Vec<u8>)> = ENCODINGS
        .iter()
        .map(|&e| (Format::Ply, write_ply(&spec, e)))
        .collect();
    spec.count_type = "uint";
    spec.index_type = "short";
    spec.coord_type = "double";
    out.push((Format::Ply, write_ply(&spec, Enc::Le)));
    out.push((Format::Pcd, write_pcd(false).bytes));
    out.push((Format::Pcd, write_pcd(true).bytes));
    out
}

fn parse_any(bytes: &[u8], format: Format) {
    // Whatever parses is valid: from_bytes validates.
    if let Ok(mesh) = Mesh::from_bytes(bytes, format, Path::new("fuzz")) {
        assert!(!mesh.vertices().is_empty());
    }
}

proptest! {
    // PROPTEST_CASES=100000 for a longer hunt.
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512)
    ))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..1024)) {
        parse_any(&bytes, Format::Ply);
        parse_any(&bytes, Format::Pcd);
        for prefix in [&b"ply\nformat ascii 1.0\n"[..], b"ply\nformat binary_big_endian 1.0\n",
                       b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"] {
            let mut b = prefix.to_vec();
            b.extend_from_slice(&bytes);
            parse_any(&b, Format::Ply);
            parse_any(&b, Format::Pcd);
        }
    }

    #[test]
    fn damaged_files_never_panic(
        which in 0..6usize,
        cut in any::<prop::sample::Index>(),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        truncate in any::<bool>(),
    ) {
        let (format, mut bytes) = samples().swap_remove(which);
        for (at, value) in flips {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len() + 1));
        }
        parse_any(&bytes, format);
    }

    #[test]
    fn damaged_headers_never_panic(
        which in 0..6usize,
        at in any::<prop::sample::Index>(),
        digits in "[0-9]{1,25}|-[0-9]{1,5}",
    ) {
        // Splice a random number into the header, where counts and sizes live.
        let (format, bytes) = samples().swap_remove(which);
        let header_end = bytes.windows(5).position(|w| w == b"\nDATA" || w == b"end_h").unwrap_or(0);
        let i = at.index(header_end.max(1));
        let mut b = bytes[..i].to_vec();
        b.extend_from_slice(digits.as_bytes());
        b.extend_from_slice(&bytes[i..]);
        parse_any(&b, format);
    }
}

// ---------------------------------------------------------------------------------------------
// Real data

fn shared_dir() -> PathBuf {
    let rel = std::env::var("GPSYM_SHARED").unwrap_or_else(|_| "../shared".into());
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel);
    assert!(
        dir.join("data").is_dir(),
        "shared data directory not found at {} (GPSYM_SHARED = {rel:?}, relative to the crate \
         root or absolute): it must hold data/tless/models and data/ycbv/models",
        dir.display()
    );
    dir
}

/// `element <name> <count>` from a PLY header.
fn header_count(ply: &[u8], name: &str) -> usize {
    let header = String::from_utf8_lossy(&ply[..body_start(ply)]).into_owned();
    header
        .lines()
        .find_map(|l| l.strip_prefix(&format!("element {name} ")))
        .map(|c| c.trim().parse().expect("count"))
        .unwrap_or_else(|| panic!("no element {name}"))
}

#[test]
fn all_tless_models_load() {
    let models = shared_dir().join("data/tless/models");
    for id in 1..=30 {
        let path = models.join(format!("obj_{id:06}.ply"));
        let bytes = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("T-LESS model {} is missing: {e}", path.display()));
        let start = std::time::Instant::now();
        let mesh = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let elapsed = start.elapsed();
        let (nv, nf) = (header_count(&bytes, "vertex"), header_count(&bytes, "face"));
        assert_eq!(mesh.vertices().len(), nv, "{}", path.display());
        // T-LESS faces are all triangles.
        assert_eq!(mesh.faces().len(), nf, "{}", path.display());
        assert_eq!(mesh.normals().map(<[_]>::len), Some(nv));
        assert_eq!(mesh.colors(), None);
        if id == 1 {
            assert_eq!((nv, nf), (42134, 84260));
            // Reported, not asserted (machines differ): `cargo test --release -- --nocapture`.
            let best = |f: &dyn Fn()| {
                (0..5)
                    .map(|_| {
                        let t = std::time::Instant::now();
                        f();
                        t.elapsed()
                    })
                    .min()
                    .unwrap_or_default()
            };
            let load = best(&|| drop(Mesh::load(&path).expect("loads")));
            let parse =
                best(&|| drop(Mesh::from_bytes(&bytes, Format::Ply, &path).expect("parses")));
            eprintln!(
                "obj_000001.ply: {nv} vertices, {nf} faces; first load {elapsed:?}, best of 5: \
                 load (read + parse + validate) {load:?}, parse {parse:?}"
            );
        }
    }
}

#[test]
fn all_ycbv_textured_objs_load() {
    let models = shared_dir().join("data/ycbv/models");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&models)
        .unwrap_or_else(|e| panic!("{}: {e}", models.display()))
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    assert_eq!(
        dirs.len(),
        21,
        "expected the 21 YCB-V objects in {}",
        models.display()
    );
    for dir in dirs {
        let path = dir.join("textured.obj");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let v_lines = text.lines().filter(|l| l.starts_with("v ")).count();
        let mesh = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        // Every position is used by some face, so none is dropped.
        assert_eq!(mesh.vertices().len(), v_lines, "{}", path.display());
        assert!(
            (8000..=8194).contains(&v_lines),
            "{}: {v_lines}",
            path.display()
        );
        assert_eq!(mesh.faces().len(), 16384, "{}", path.display());
        assert!(mesh.normals().is_some(), "{}", path.display());
        assert!(mesh.surface_area() > 0.0);
    }
}
