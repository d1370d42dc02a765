//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The shared data directory: `$GPSYM_SHARED` (absolute, or relative to the crate root), else
/// `../shared`. Fails loudly when absent: tests on real data never skip silently.
pub fn shared_dir() -> PathBuf {
    let rel = std::env::var("GPSYM_SHARED").unwrap_or_else(|_| "../shared".into());
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel);
    assert!(
        dir.join("data").is_dir(),
        "shared data directory not found at {} (GPSYM_SHARED = {rel:?}): it must hold data/tless/models and data/ycbv/models",
        dir.display()
    );
    dir
}

/// The T-LESS models directory.
pub fn tless_models() -> PathBuf {
    shared_dir().join("data/tless/models")
}

/// The YCB-V models directory.
pub fn ycbv_models() -> PathBuf {
    shared_dir().join("data/ycbv/models")
}
