//! Small shared helpers: atomic file writes, JSON files.

use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, then a rename,
/// so a reader never sees a half-written output.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let err = |e: std::io::Error| Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(err)?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    let tmp = dir.join(format!(".{file_name}.tmp-{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp).map_err(err)?;
        f.write_all(bytes).map_err(err)?;
        f.sync_all().map_err(err)?;
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })
}

/// Writes `value` as pretty JSON (with a final newline) to `path` atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut bytes = serde_json::to_vec_pretty(value).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}

/// Reads a JSON file; a parse failure is reported as `"{what}: {serde error}"`, naming the file.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| Error::File {
        path: path.to_path_buf(),
        message: format!("{what}: {e}"),
    })
}

/// A value for a human: tick labels, colour bars, report lines. It shows three significant
/// digits of `span` (the range the labels cover; the value itself when `span` is 0), and
/// switches to scientific notation below 10⁻³ or from 10⁶, so that a landscape whose values are
/// all about 10⁻⁷ does not read "0.000 … 0.000".
///
/// ```
/// use gpsym::util::format_value;
/// assert_eq!(format_value(12.3456, 40.0), "12.3");
/// assert_eq!(format_value(0.5, 1.0), "0.50");
/// assert_eq!(format_value(3.2e-7, 1e-7), "3.20e-7");
/// assert_eq!(format_value(0.0, 0.0), "0");
/// ```
pub fn format_value(value: f64, span: f64) -> String {
    let scale = if span.is_finite() && span > 0.0 {
        span
    } else {
        value.abs()
    };
    if !value.is_finite() || scale == 0.0 {
        return format!("{value}");
    }
    if !(1e-3..1e6).contains(&scale) {
        return format!("{value:.2e}");
    }
    let decimals = (2.0 - scale.log10().floor()).clamp(0.0, 6.0) as usize;
    format!("{value:.decimals$}")
}
