//! Rotational symmetry analysis: ES6D's Steps 1–3, done robustly.
//!
//! Entry points:
//! - [`analyze`]: mesh in, [`SymmetryAnalysis`] out (axes with order / continuity, the group,
//!   the paper's [`Category`]).
//! - [`explain`]: every decision's checks and margins ([`RotationEvidence`]).
//! - [`SymmetrySet`]: the set of rotations (about the centroid) that leave the object unchanged,
//!   with membership and distance queries, as the landscape validation needs them.
//!
//! The files, in the order a mesh goes through them:
//! - `test.rs`: the distances of a moved surface and their statistics ([`SymmetryTest`],
//!   [`TestStats`]), over the nearest-point grid of `grid.rs` and the local surface estimates
//!   (normals, surface noise) of `local.rs`.
//! - `calibration.rs`: how far those distances fall short on a noisy surface, measured on the
//!   input, and the calibration the statistics apply ([`DistanceCalibration`]).
//! - `criteria.rs`: when those statistics make a symmetry ([`SymmetryCriteria`]), and the early
//!   exit of a test whose failure is certain.
//! - `analysis.rs`: [`analyze`] and its options and result types; the state every step below
//!   shares, with its statistics.
//! - `search.rs`: the candidate axes, their screening, and the refinement of each seed's axis
//!   line (with [`refine`]).
//! - `order.rs`: the order decision on a refined line: continuous or the finite order n.
//! - `closure.rs`: the group closure ([`close_group`]), the axes, the [`Category`] (`category.rs`)
//!   and the [`SymmetrySet`] (`set.rs`).
//! - `evidence.rs` / `explain.rs`: with `--explain`, the checks and margins of every decision.

mod analysis;
mod calibration;
mod category;
mod closure;
mod criteria;
mod evidence;
pub mod explain;
mod grid;
mod local;
mod order;
pub mod refine;
mod search;
mod set;
pub mod test;

pub use analysis::{
    AnalysisOptions, DEFAULT_MAX_ORDER, MAX_ORDER_LIMIT, SymmetryAnalysis, SymmetryAxis,
    analysis_floor, analyze,
};
pub use calibration::DistanceCalibration;
pub use category::Category;
pub use closure::{close_group, close_group_by};
pub use criteria::SymmetryCriteria;
pub use explain::{CriterionCheck, RotationEvidence};
pub use set::SymmetrySet;
pub use test::{SlipShares, SymmetryTest, TestStats};
