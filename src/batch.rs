//! Batches that survive a bad file: every input gets an [`Outcome`], a failed one becomes an
//! [`ErrorEntry`] in the JSON and a line in the summary, and the rest goes on.
//!
//! Entry points: [`load_all`], [`analyze_loaded`] (the two parallel stages of `gpsym analyze`
//! and `gpsym validate`), [`Entry`] (one JSON array element: a report or an error),
//! [`first_error`] (`--fail-fast`), [`failure_summary`].

use crate::mesh::Mesh;
use crate::report::{Analysed, ReportOptions, analyze_mesh};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// What became of one input of a batch.
#[derive(Debug)]
pub struct Outcome<T> {
    /// The input file.
    pub path: PathBuf,
    /// Its result.
    pub result: Result<T>,
}

/// The JSON entry of an input that failed, in place of its report (docs/report-schema.md).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ErrorEntry {
    /// The input file.
    pub source: String,
    /// What went wrong (the same text as on stderr).
    pub error: String,
}

impl ErrorEntry {
    /// The entry of `path`'s `error`.
    pub fn new(path: &std::path::Path, error: &Error) -> ErrorEntry {
        ErrorEntry {
            source: path.display().to_string(),
            error: error.to_string(),
        }
    }
}

/// One element of a batch's JSON array: the report, or the error of its input.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum Entry<'a, T: Serialize> {
    /// A report.
    Report(&'a T),
    /// An input that failed.
    Error(ErrorEntry),
}

/// Loads every file in parallel (results in input order), calling `tick` once per file; the
/// second element is the load time in milliseconds.
pub fn load_all(files: &[PathBuf], tick: &(dyn Fn() + Sync)) -> Vec<Outcome<(Mesh, f64)>> {
    files
        .par_iter()
        .map(|f| {
            let t = Instant::now();
            let result = Mesh::load(f).map(|m| (m, t.elapsed().as_secs_f64() * 1e3));
            tick();
            Outcome {
                path: f.clone(),
                result,
            }
        })
        .collect()
}

/// Analyses the loaded meshes in parallel (failed loads pass through), calling `tick` once per
/// input.
pub fn analyze_loaded(
    loaded: Vec<Outcome<(Mesh, f64)>>,
    opts: &ReportOptions,
    tick: &(dyn Fn() + Sync),
) -> Vec<Outcome<Analysed>> {
    loaded
        .into_par_iter()
        .map(|o| {
            let result = o.result.and_then(|(m, t)| analyze_mesh(m, opts, t));
            tick();
            Outcome {
                path: o.path,
                result,
            }
        })
        .collect()
}

/// The first failed outcome's error, if any, taking it out (for `--fail-fast`).
pub fn first_error<T>(outcomes: &mut Vec<Outcome<T>>) -> Option<Error> {
    let i = outcomes.iter().position(|o| o.result.is_err())?;
    outcomes.remove(i).result.err()
}

/// The failure summary of a batch, one line per failed input after a count line; `None` when
/// nothing failed.
///
/// # Examples
///
/// ```
/// use gpsym::batch::{failure_summary, ErrorEntry};
/// let failed = vec![ErrorEntry { source: "a.ply".into(), error: "a.ply: no vertices".into() }];
/// let text = failure_summary(&failed, 3).unwrap();
/// assert!(text.starts_with("1 of 3 inputs failed"));
/// assert!(failure_summary(&[], 3).is_none());
/// ```
pub fn failure_summary(failed: &[ErrorEntry], total: usize) -> Option<String> {
    if failed.is_empty() {
        return None;
    }
    let mut text = format!("{} of {total} inputs failed:", failed.len());
    for f in failed {
        text.push_str(&format!("\n  {}", f.error));
    }
    Some(text)
}
