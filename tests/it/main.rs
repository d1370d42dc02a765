//! gpsym's integration tests, one test binary: every module links the same dependency graph
//! once (ten separate binaries each linked rerun, burn and wgpu with all features).
//!
//! The real-data modules read `../shared` (or `$GPSYM_SHARED`) and fail loudly without it.

mod common;

mod analyze_real;
mod analyze_toys;
#[cfg(all(feature = "cli", feature = "plot"))]
mod batch_cli;
mod cat2_gp;
#[cfg(all(feature = "cli", feature = "plot"))]
mod certified;
#[cfg(all(feature = "cli", feature = "plot"))]
mod explain;
#[cfg(all(feature = "cli", feature = "plot"))]
mod first_hour;
mod fuzz_parsers;
mod high_orders;
mod hostile;
mod mesh_io;
mod perturb;
mod render_synth;
mod symmetry_study;
#[cfg(feature = "train")]
mod train;
#[cfg(feature = "wgpu")]
mod train_wgpu;
mod validate_real;
