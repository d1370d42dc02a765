//! A proptest fuzz harness of the mesh parsers, on stable (the libFuzzer targets in `fuzz/`
//! need nightly): random bytes, and valid PLY (ascii and binary), PCD and OBJ files with bytes
//! flipped, cut or inserted. Any input must give a mesh or an error naming the file, never a
//! panic; whatever parses must validate or fail cleanly.
//!
//! Cases per target: `GPSYM_FUZZ_CASES` (default 256, what CI runs).

use gpsym::mesh::{Format, Mesh, shapes};
use proptest::prelude::*;
use std::path::Path;

fn cases() -> u32 {
    std::env::var("GPSYM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A small valid mesh in each format.
fn seeds() -> Vec<(Format, Vec<u8>)> {
    let mesh = shapes::cuboid(2.0, 3.0, 4.0, 1);
    let ascii = mesh.to_ply_ascii().into_bytes();
    let mut binary = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.vertices().len(),
        mesh.faces().len()
    )
    .into_bytes();
    for v in mesh.vertices() {
        for c in [v.x, v.y, v.z] {
            binary.extend_from_slice(&(c as f32).to_le_bytes());
        }
    }
    for f in mesh.faces() {
        binary.push(3);
        for i in f {
            binary.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    let mut pcd = format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA ascii\n",
        n = mesh.vertices().len()
    );
    let mut obj = String::new();
    for v in mesh.vertices() {
        pcd.push_str(&format!("{} {} {}\n", v.x, v.y, v.z));
        obj.push_str(&format!("v {} {} {}\n", v.x, v.y, v.z));
    }
    for f in mesh.faces() {
        obj.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    vec![
        (Format::Ply, ascii),
        (Format::Ply, binary),
        (Format::Pcd, pcd.into_bytes()),
        (Format::Obj, obj.into_bytes()),
    ]
}

/// An edit of a seed file.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the byte at (position mod len).
    Set(usize, u8),
    /// Cut the file at (position mod len).
    Cut(usize),
    /// Insert bytes at (position mod len).
    Insert(usize, Vec<u8>),
    /// Replace a decimal digit run with a huge or negative number.
    Number(usize, &'static str),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Edit::Set(p, b)),
        any::<usize>().prop_map(Edit::Cut),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..16)
        )
            .prop_map(|(p, b)| Edit::Insert(p, b)),
        (
            any::<usize>(),
            prop::sample::select(vec![
                "-1",
                "4294967295",
                "1000000000000",
                "1e308",
                "nan",
                "-0",
                "99999999999999999999"
            ])
        )
            .prop_map(|(p, s)| Edit::Number(p, s)),
    ]
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        if bytes.is_empty() {
            break;
        }
        let at = |p: usize| p % bytes.len();
        match e {
            Edit::Set(p, b) => {
                let i = at(*p);
                bytes[i] = *b;
            }
            Edit::Cut(p) => bytes.truncate(at(*p)),
            Edit::Insert(p, b) => {
                let i = at(*p);
                bytes.splice(i..i, b.iter().copied());
            }
            Edit::Number(p, s) => {
                let start = at(*p);
                if let Some(off) = bytes[start..].iter().position(u8::is_ascii_digit) {
                    let i = start + off;
                    let end = bytes[i..]
                        .iter()
                        .position(|c| !c.is_ascii_digit())
                        .map_or(bytes.len(), |k| i + k);
                    bytes.splice(i..end, s.bytes());
                }
            }
        }
    }
    bytes
}

/// Parses (and validates what parses); an error must name the file.
fn parse(format: Format, bytes: &[u8], dir: &Path) {
    let name = match format {
        Format::Ply => "fuzz.ply",
        Format::Pcd => "fuzz.pcd",
        Format::Obj => "fuzz.obj",
    };
    let path = dir.join(name);
    let result = match format {
        Format::Obj => {
            std::fs::write(&path, bytes).expect("write the case");
            Mesh::load(&path)
        }
        _ => Mesh::from_bytes(bytes, format, &path),
    };
    if let Err(e) = result {
        assert!(
            e.to_string().contains(name),
            "error without the file name: {e}"
        );
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn fuzz_parsers_random_bytes_never_panic(
        format in prop::sample::select(vec![Format::Ply, Format::Pcd, Format::Obj]),
        header in prop::sample::select(vec!["", "ply\n", "ply\nformat ascii 1.0\n", "# .PCD v0.7\n", "v "]),
        body in proptest::collection::vec(any::<u8>(), 0..512),
    ) {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut bytes = header.as_bytes().to_vec();
        bytes.extend(body);
        parse(format, &bytes, dir.path());
    }

    #[test]
    fn fuzz_parsers_edited_valid_files_never_panic(
        seed in 0usize..4,
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let dir = tempfile::tempdir().expect("tempdir");
        let (format, bytes) = seeds().swap_remove(seed);
        parse(format, &apply(bytes, &edits), dir.path());
    }
}

#[test]
fn fuzz_seeds_parse_unedited() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (format, bytes) in seeds() {
        let path = dir.path().join(match format {
            Format::Ply => "s.ply",
            Format::Pcd => "s.pcd",
            Format::Obj => "s.obj",
        });
        std::fs::write(&path, &bytes).expect("write");
        let m = Mesh::load(&path).unwrap_or_else(|e| panic!("seed {format:?}: {e}"));
        let expected = shapes::cuboid(2.0, 3.0, 4.0, 1).vertices().len();
        assert_eq!(m.vertices().len(), expected, "{format:?}");
    }
}
