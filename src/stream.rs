//! Dataset-scale runs on one machine: JSON Lines output streamed as each mesh finishes,
//! resumable after a kill, and deterministic shards for job arrays (Slurm, Kubernetes Jobs).
//!
//! Entry points: [`Shard`] (`--shard i/n`: [`Shard::select`] keeps every n-th of the sorted
//! inputs, starting at i), [`JsonlSink`] (`--jsonl FILE`, `--resume`), [`stream_jsonl`] (runs a
//! per-file job in parallel, one line per file, a failed file an error line) and
//! [`error_line`] (the error line's shape).
//!
//! Each line is one JSON object with a `source` field (the input file as given); an error line is
//! `{"source": ..., "error": ...}`. Lines are appended in completion order with one `write` each,
//! so a killed run leaves at most a torn last line, which [`JsonlSink::open`] with `resume`
//! removes before it continues.

use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;

/// A deterministic slice of the sorted inputs: shard `index` of `count` (0-based) takes the inputs
/// at positions `index`, `index + count`, … (round robin, so the shards get a similar mix of
/// large and small meshes whatever the sort order).
///
/// # Examples
///
/// ```
/// use gpsym::stream::Shard;
/// let s: Shard = "1/3".parse().unwrap();
/// assert_eq!(s.select(&[0, 1, 2, 3, 4, 5, 6]), vec![1, 4]);
/// assert!("3/3".parse::<Shard>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index, `< count`.
    pub index: usize,
    /// Number of shards, ≥ 1.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = Error;

    fn from_str(s: &str) -> Result<Shard> {
        let bad = |why: &str| Error::InvalidOption(format!("--shard {s}: {why}"));
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected i/n, e.g. 0/4"))?;
        let index: usize = i.trim().parse().map_err(|_| bad("i is not an integer"))?;
        let count: usize = n.trim().parse().map_err(|_| bad("n is not an integer"))?;
        if count == 0 {
            return Err(bad("n must be at least 1"));
        }
        if index >= count {
            return Err(bad("i must be below n (shards are numbered from 0)"));
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The shard's inputs, in their order (`sorted` should be sorted, as the CLI's inputs are).
    pub fn select<T: Clone>(&self, sorted: &[T]) -> Vec<T> {
        sorted
            .iter()
            .skip(self.index)
            .step_by(self.count)
            .cloned()
            .collect()
    }
}

/// A JSON Lines output file: one line per input, appended and written through as each input
/// finishes. Safe to share between threads.
#[derive(Debug)]
pub struct JsonlSink {
    path: PathBuf,
    file: Mutex<File>,
    done: HashSet<String>,
}

/// The error line of an input that failed: `{"source": ..., "error": ...}`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct ErrorLine {
    /// The input file.
    pub source: String,
    /// The error message (the CLI's).
    pub error: String,
}

/// The error line of `source` for `error`.
pub fn error_line(source: &Path, error: &Error) -> ErrorLine {
    ErrorLine {
        source: source.display().to_string(),
        error: error.to_string(),
    }
}

impl JsonlSink {
    /// Opens `path` for appending. Without `resume` the file must not exist or be empty (so a
    /// rerun never duplicates lines); with `resume` its complete lines are kept and their
    /// `source`s count as done, and a torn last line (a run killed mid-write) is cut off.
    pub fn open(path: &Path, resume: bool) -> Result<JsonlSink> {
        let ferr = |message: String| Error::File {
            path: path.to_path_buf(),
            message,
        };
        let existing = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(ferr(e.to_string())),
        };
        if !resume && !existing.is_empty() {
            return Err(ferr(
                "already exists and is not empty (pass --resume to continue it, or remove it)"
                    .into(),
            ));
        }
        // Everything after the last newline is a torn line.
        let complete = existing
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let done = done_sources(&existing[..complete]).map_err(|(line, m)| {
            ferr(format!("line {line}: {m} (not a gpsym JSON Lines file?)"))
        })?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| ferr(e.to_string()))?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| ferr(e.to_string()))?;
        if complete < existing.len() {
            file.set_len(complete as u64)
                .map_err(|e| ferr(format!("cannot cut the torn last line: {e}")))?;
        }
        Ok(JsonlSink {
            path: path.to_path_buf(),
            file: Mutex::new(file),
            done,
        })
    }

    /// True when `source` already has a line (from the run being resumed).
    pub fn is_done(&self, source: &Path) -> bool {
        self.done.contains(&source.display().to_string())
    }

    /// Number of inputs that already had a line when the file was opened.
    pub fn done_count(&self) -> usize {
        self.done.len()
    }

    /// Appends `value` as one line, with a single write so that a kill tears at most this line.
    pub fn write_line<T: Serialize>(&self, value: &T) -> Result<()> {
        let werr = |message: String| Error::Write {
            path: self.path.clone(),
            message,
        };
        let mut bytes = serde_json::to_vec(value).map_err(|e| werr(e.to_string()))?;
        bytes.push(b'\n');
        let mut file = self
            .file
            .lock()
            .map_err(|_| werr("a writer thread panicked".into()))?;
        file.write_all(&bytes).map_err(|e| werr(e.to_string()))?;
        file.flush().map_err(|e| werr(e.to_string()))
    }
}

/// The `source` of every line; `Err((1-based line, problem))` for a line that is not a JSON
/// object with a string `source`.
fn done_sources(complete: &[u8]) -> std::result::Result<HashSet<String>, (usize, String)> {
    let mut done = HashSet::new();
    for (i, line) in complete.split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let v: serde_json::Value =
            serde_json::from_slice(line).map_err(|e| (i + 1, e.to_string()))?;
        let source = v
            .get("source")
            .and_then(|s| s.as_str())
            .ok_or((i + 1, "no \"source\" field".to_string()))?;
        done.insert(source.to_string());
    }
    Ok(done)
}

/// What a [`stream_jsonl`] run did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamSummary {
    /// Lines written for inputs that succeeded.
    pub written: usize,
    /// Error lines written.
    pub errors: usize,
    /// Inputs skipped because they already had a line.
    pub skipped: usize,
}

/// Runs `job` on every input without a line yet, in parallel, and appends one line per input as
/// it finishes: the job's value, or an [`ErrorLine`] when it fails. Only a failure to write the
/// output ends the run early. Returns the counts and `keep` of each successful value (what the
/// caller needs to summarise the run, so that 10⁵ full reports are never held at once).
pub fn stream_jsonl<T, K, F, G>(
    files: &[PathBuf],
    sink: &JsonlSink,
    job: F,
    keep: G,
) -> Result<(StreamSummary, Vec<K>)>
where
    T: Serialize,
    K: Send,
    F: Fn(&Path) -> Result<T> + Sync,
    G: Fn(&T) -> K + Sync,
{
    let todo: Vec<&PathBuf> = files.iter().filter(|f| !sink.is_done(f)).collect();
    let skipped = files.len() - todo.len();
    let outcomes: Vec<Option<K>> = todo
        .par_iter()
        .map(|f| match job(f) {
            Ok(v) => sink.write_line(&v).map(|()| Some(keep(&v))),
            Err(e) => sink.write_line(&error_line(f, &e)).map(|()| None),
        })
        .collect::<Result<_>>()?;
    let errors = outcomes.iter().filter(|o| o.is_none()).count();
    let kept: Vec<K> = outcomes.into_iter().flatten().collect();
    Ok((
        StreamSummary {
            written: kept.len(),
            errors,
            skipped,
        },
        kept,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_inputs() {
        let items: Vec<usize> = (0..17).collect();
        let mut union: Vec<usize> = (0..5)
            .flat_map(|i| Shard { index: i, count: 5 }.select(&items))
            .collect();
        union.sort();
        assert_eq!(union, items);
    }

    #[test]
    fn shard_parse_rejects_bad_specs() {
        for bad in ["", "1", "a/2", "1/0", "2/2", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(
            " 2 / 4 ".trim().parse::<Shard>().ok(),
            Some(Shard { index: 2, count: 4 })
        );
    }

    fn tmp_file(text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("out.jsonl");
        std::fs::write(&path, text).expect("write");
        (dir, path)
    }

    #[test]
    fn resume_cuts_a_torn_last_line_and_keeps_complete_ones() {
        let (_dir, path) = tmp_file("{\"source\":\"a.ply\",\"x\":1}\n{\"source\":\"b.p");
        let sink = JsonlSink::open(&path, true).expect("open");
        assert!(sink.is_done(Path::new("a.ply")));
        assert!(!sink.is_done(Path::new("b.ply")));
        sink.write_line(&ErrorLine {
            source: "b.ply".into(),
            error: "bad".into(),
        })
        .expect("write");
        drop(sink);
        let text = std::fs::read_to_string(&path).expect("read");
        assert_eq!(
            text,
            "{\"source\":\"a.ply\",\"x\":1}\n{\"source\":\"b.ply\",\"error\":\"bad\"}\n"
        );
    }

    #[test]
    fn open_without_resume_refuses_a_non_empty_file() {
        let (_dir, path) = tmp_file("{\"source\":\"a.ply\"}\n");
        let err = JsonlSink::open(&path, false).expect_err("must refuse");
        assert!(err.to_string().contains("--resume"), "{err}");
    }

    #[test]
    fn resume_rejects_a_corrupt_complete_line() {
        let (_dir, path) = tmp_file("{\"source\":\"a.ply\"}\nnot json\n");
        let err = JsonlSink::open(&path, true).expect_err("must refuse");
        assert!(err.to_string().contains("line 2"), "{err}");
    }
}
