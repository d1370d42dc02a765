//! # gpsym — rotational symmetry of rigid objects for 6D pose estimation
//!
//! gpsym turns the symmetry machinery of ES6D (Mo et al., CVPR 2022) into a library and a CLI.
//! The modules follow the data's path:
//!
//! ```text
//! mesh file ─► mesh ─► symmetry ─► gp ─► metric ─► so3 / landscape ─► report / plot
//! ```
//!
//! - [`mesh`]: PLY / OBJ / PCD loading with validation, area-weighted sampling, centroid, diameter.
//! - [`symmetry`]: the axis × order search, the robust symmetry test, group closure, the category.
//! - [`gp`]: grouped primitives per category (paper style and ES6D-compatible style).
//! - [`metric`]: AGPD, MGPD, ADD, ADD-S, MSSD, rotation / translation error.
//! - [`so3`]: super-Fibonacci and Hopf-grid samplers, covering radius, neighbour graph.
//! - [`landscape`]: a distance over SO(3), greedy descent, minima and their classification.
//! - [`bop`]: BOP `models_info.json` symmetries.
//! - [`report`]: the JSON report of `gpsym analyze`.
//! - [`render`]: CPU rasteriser for synthetic RGB-D images with instance masks.
//! - [`data`]: ES6D training crops from BOP scenes, and their augmentation.
//! - [`synth`]: the synthetic BOP dataset generator of `gpsym synth`.
//! - `train` (feature `train`, GPUs with `wgpu`): the XYZNet trainer, its losses and evaluation.
//! - `viz` (feature `rerun`): rerun recordings (`.rrd` or a live viewer) of analyses and
//!   validations, with a blueprint.
#![deny(missing_docs)]
// Library code returns errors; unit tests (cfg(test)) may unwrap.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod bop;
pub mod data;
pub mod error;
pub mod gp;
pub mod landscape;
pub mod mesh;
pub mod metric;
pub mod plot;
pub mod render;
pub mod report;
pub mod so3;
pub mod symmetry;
pub mod synth;
#[cfg(feature = "train")]
pub mod train;
pub mod util;
pub mod validate;
#[cfg(feature = "rerun")]
pub mod viz;

pub use error::{Error, Result};
