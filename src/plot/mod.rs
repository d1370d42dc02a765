//! PNG figures of the landscape validation (paper Figs. 1 and 4 style), drawn with plotters.
//!
//! Entry points:
//! - [`plot_validation`] with [`ValidationPlot`] (or the one-call
//!   [`plot_validation_report`]): three panels side by side, 1800×600 — (a) the grouped
//!   primitives in the model frame, (b) the landscape: samples at their rotation vectors in the
//!   ball of radius π coloured by value (viridis, darker = smaller), (c) the same ball with the
//!   minima (green = correct, red = incorrect) and the symmetry set (small hollow circles);
//! - [`plot_sweep`] / [`plot_sweep_labeled`]: distance against the rotation angle 0–360° about
//!   one axis, several curves with a legend (paper Fig. 1);
//! - [`expected_rotation_vectors`]: the symmetry set as points in the rotation-vector ball;
//! - [`viridis`]: the colormap.
//!
//! Every PNG is written atomically: it is drawn into a temporary file in the target directory,
//! then renamed over the target.

mod colormap;
mod sweep;
#[cfg(test)]
mod tests;
mod validation;

pub use colormap::viridis;
pub use sweep::{plot_sweep, plot_sweep_labeled};
pub use validation::{
    expected_rotation_vectors, plot_validation, plot_validation_report, ValidationPlot,
};

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};

use crate::{Error, Result};

/// Boxed drawing error of the plotting closures.
type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws a `size` PNG with `draw` into a temporary file next to `path`, then renames it to
/// `path`.
fn render_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<()>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
{
    let err = |message: String| Error::Write {
        path: path.to_path_buf(),
        message,
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| err(e.to_string()))?;
    let stem = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plot".to_string());
    // The extension must stay .png: the bitmap encoder picks the format from it.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let serial = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{stem}.tmp-{}-{serial}.png", std::process::id()));
    let drawn = {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        draw(&root).and_then(|_| root.present().map_err(|e| e.into()))
    };
    if let Err(e) = drawn {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e.to_string()));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e.to_string())
    })
}
