//! Fuzzes the PCD reader: any bytes must give a mesh or an error, never a panic, a hang or a
//! huge allocation. Parsing validates, so whatever parses is a valid mesh.
#![no_main]

use gpsym::mesh::{Format, Mesh};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    // from_bytes validates (the face indices included): whatever parses is a valid mesh.
    if let Ok(mesh) = Mesh::from_bytes(data, Format::Pcd, Path::new("fuzz.pcd")) {
        assert!(!mesh.vertices().is_empty());
    }
});
