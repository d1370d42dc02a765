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
//! Every PNG is drawn in memory and written with [`crate::util::write_atomic`]: atomically
//! for regular files, never replacing what is not one.

mod colormap;
mod sweep;
#[cfg(test)]
mod tests;
mod validation;

pub use colormap::viridis;
pub use sweep::{plot_sweep, plot_sweep_labeled};
pub use validation::{
    ValidationPlot, expected_rotation_vectors, plot_validation, plot_validation_report,
};

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};

use crate::{Error, Result};

/// Boxed drawing error of the plotting closures.
type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws a `size` PNG with `draw` in memory, encodes it and writes it with
/// [`write_atomic`](crate::util::write_atomic) (atomic for regular files, written through to
/// devices and FIFOs, never replacing a non-file).
fn render_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<()>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
{
    let err = |message: String| Error::Write {
        path: path.to_path_buf(),
        message,
    };
    let (w, h) = (size.0 as usize, size.1 as usize);
    let mut rgb = vec![0u8; w * h * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)
            .and_then(|_| root.present().map_err(|e| e.into()))
            .map_err(|e| err(e.to_string()))?;
    }
    let mut png_bytes = Vec::with_capacity(rgb.len() / 4 + 1024);
    {
        let mut enc = png::Encoder::new(&mut png_bytes, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| err(e.to_string()))?;
        writer.finish().map_err(|e| err(e.to_string()))?;
    }
    crate::util::write_atomic(path, &png_bytes)
}
