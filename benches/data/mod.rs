//! The real data the benches read: `../shared` (or `GPSYM_SHARED`) from the repository root.

use gpsym::mesh::Mesh;
use std::path::PathBuf;

/// T-LESS model `id` from the shared data; panics with the file and the problem when it is missing.
pub fn tless(id: u32) -> Mesh {
    let shared = std::env::var("GPSYM_SHARED").unwrap_or_else(|_| "../shared".into());
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(shared)
        .join(format!("data/tless/models/obj_{id:06}.ply"));
    Mesh::load(&p).unwrap_or_else(|e| panic!("{e}"))
}
