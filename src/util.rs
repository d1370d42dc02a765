//! Small shared helpers: safe output writes, JSON files.
//!
//! Entry points: [`write_atomic`] (every output file of gpsym goes through it),
//! [`write_json_atomic`], [`read_json`], [`ensure_parent_dir`], [`available_memory_bytes`],
//! [`format_value`] (numbers for humans).
//!
//! What an output path may be (docs/guarantees.md):
//! - a regular file, or a path that does not exist yet: replaced atomically (a temporary file
//!   in the same directory, then a rename), keeping the old file's permissions;
//! - a symlink: resolved, and its target written as above (the link stays a link);
//! - a character device (`/dev/null`) or a FIFO: written through, never replaced;
//! - `/dev/stdout`, `/dev/stderr` (and their `/dev/fd`, `/proc/self/fd` spellings): the
//!   process's own stream;
//! - anything else (a directory, a block device, a socket, a dangling symlink): an error.

use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where the bytes of an output go.
enum Target {
    /// Replace this regular (or new) file atomically.
    Replace(PathBuf),
    /// Open the existing file and write through it (a character device or a FIFO).
    WriteThrough,
    /// The process's standard output.
    Stdout,
    /// The process's standard error.
    Stderr,
}

/// The process's own streams under the names Linux gives them.
fn standard_stream(path: &Path) -> Option<Target> {
    let s = path.to_str()?;
    match s {
        "/dev/stdout" | "/dev/fd/1" | "/proc/self/fd/1" => Some(Target::Stdout),
        "/dev/stderr" | "/dev/fd/2" | "/proc/self/fd/2" => Some(Target::Stderr),
        _ => None,
    }
}

fn write_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// What to do with `path`: decided from what it is now, following symlinks.
fn target_of(path: &Path) -> Result<Target> {
    if let Some(t) = standard_stream(path) {
        return Ok(t);
    }
    let link = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        // A new path; under a file (NotADirectory) the parent check below says so clearly.
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(Target::Replace(path.to_path_buf()));
        }
        Err(e) => return Err(write_error(path, e.to_string())),
    };
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && link.file_type().is_symlink() => {
            return Err(write_error(
                path,
                "a symlink to a file that does not exist (gpsym writes through symlinks only to existing files)",
            ));
        }
        Err(e) => return Err(write_error(path, e.to_string())),
    };
    let ft = meta.file_type();
    if ft.is_file() {
        if link.file_type().is_symlink() {
            // Replace the link's target, not the link (which would leave the target stale).
            let real = std::fs::canonicalize(path).map_err(|e| write_error(path, e.to_string()))?;
            return Ok(Target::Replace(real));
        }
        return Ok(Target::Replace(path.to_path_buf()));
    }
    match special_kind(&ft) {
        SpecialKind::WriteThrough => Ok(Target::WriteThrough),
        SpecialKind::Refused(what) => Err(write_error(
            path,
            format!(
                "{what}; gpsym writes only to regular files, character devices (/dev/null) and FIFOs"
            ),
        )),
    }
}

/// What a path that is not a regular file is, for writing.
enum SpecialKind {
    /// A character device or FIFO: written through.
    WriteThrough,
    /// Anything else: refused, with what it is.
    Refused(&'static str),
}

#[cfg(unix)]
fn special_kind(ft: &std::fs::FileType) -> SpecialKind {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_char_device() || ft.is_fifo() {
        SpecialKind::WriteThrough
    } else if ft.is_dir() {
        SpecialKind::Refused("a directory")
    } else if ft.is_block_device() {
        SpecialKind::Refused("a block device")
    } else if ft.is_socket() {
        SpecialKind::Refused("a socket")
    } else {
        SpecialKind::Refused("not a regular file")
    }
}

#[cfg(not(unix))]
fn special_kind(ft: &std::fs::FileType) -> SpecialKind {
    if ft.is_dir() {
        SpecialKind::Refused("a directory")
    } else {
        SpecialKind::Refused("not a regular file")
    }
}

/// Creates the directory `dir` (and its parents), with a clear error when an ancestor is a
/// file: `create_dir_all` would only say "File exists" or "Not a directory".
pub fn ensure_parent_dir(dir: &Path) -> Result<()> {
    if dir.as_os_str().is_empty() {
        return Ok(());
    }
    for ancestor in dir.ancestors().filter(|a| !a.as_os_str().is_empty()) {
        match std::fs::metadata(ancestor) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => {
                return Err(write_error(
                    dir,
                    format!(
                        "{} is a file, not a directory, so nothing can be created under it",
                        ancestor.display()
                    ),
                ));
            }
            Err(_) => continue,
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e.to_string()))
}

/// Writes `bytes` to `path` without ever replacing what is not a regular file: a regular or
/// new file is written atomically (a temporary file in the same directory, then a rename, so a
/// reader never sees a half-written output), a symlink's target likewise, a character device
/// or FIFO is written through, `/dev/stdout` is standard output. Directories, block devices,
/// sockets and dangling symlinks are refused (see the module docs).
///
/// # Examples
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let out = dir.path().join("sub/report.json");
/// gpsym::util::write_atomic(&out, b"{}\n").unwrap();
/// assert_eq!(std::fs::read(&out).unwrap(), b"{}\n");
/// gpsym::util::write_atomic(std::path::Path::new("/dev/null"), b"gone").unwrap();
/// assert!(gpsym::util::write_atomic(dir.path(), b"x").is_err()); // a directory
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let err = |e: std::io::Error| write_error(path, e.to_string());
    match target_of(path)? {
        Target::Stdout => {
            let mut out = std::io::stdout().lock();
            match out.write_all(bytes).and_then(|_| out.flush()) {
                // The reader has gone (`| head`): like Unix tools, stop writing, quietly.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                r => r.map_err(err),
            }
        }
        Target::Stderr => std::io::stderr().lock().write_all(bytes).map_err(err),
        Target::WriteThrough => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(err)?;
            f.write_all(bytes).map_err(err)
        }
        Target::Replace(real) => replace_file(path, &real, bytes),
    }
}

/// The atomic temp + rename write of `real` (`shown` is the path the user gave).
fn replace_file(shown: &Path, real: &Path, bytes: &[u8]) -> Result<()> {
    let err = |e: std::io::Error| write_error(shown, e.to_string());
    let dir = match real.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    ensure_parent_dir(&dir).map_err(|e| match e {
        Error::Write { message, .. } => write_error(shown, message),
        other => other,
    })?;
    let file_name = real
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    // Unique per process and call: parallel writers never share a temporary file.
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let serial = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{file_name}.tmp-{}-{serial}", std::process::id()));
    let old_permissions = std::fs::metadata(real).ok().map(|m| m.permissions());
    let written = (|| {
        // create_new: never follow or truncate something an attacker placed at the temp name.
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        if let Some(p) = old_permissions {
            f.set_permissions(p)?;
        }
        f.sync_all()?;
        std::fs::rename(&tmp, real)
    })();
    written.map_err(|e| {
        if let Err(cleanup) = std::fs::remove_file(&tmp) {
            // Nothing to clean up when the temporary file was never created.
            if cleanup.kind() != std::io::ErrorKind::NotFound {
                return write_error(
                    shown,
                    format!(
                        "{e} (and the temporary {} remains: {cleanup})",
                        tmp.display()
                    ),
                );
            }
        }
        err(e)
    })
}

/// Writes `value` as pretty JSON (with a final newline) to `path` ([`write_atomic`]).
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

/// The memory the system can still give this process (Linux `MemAvailable`), in bytes; `None`
/// where it cannot be read. Used to refuse work that would not fit before allocating it.
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_ascii_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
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
