//! Rotational symmetry analysis: ES6D's Steps 1–3, done robustly.
//!
//! Entry points:
//! - [`analyze`]: mesh in, [`SymmetryAnalysis`] out (axes with order / continuity, the group,
//!   the paper's [`Category`]).
//! - [`explain`]: every decision's checks and margins ([`RotationEvidence`]).
//! - [`SymmetrySet`]: the set of rotations (about the centroid) that leave the object unchanged,
//!   with membership and distance queries, as the landscape validation needs them.

mod category;
pub mod explain;
mod grid;
mod local;
pub mod refine;
mod search;
mod set;
pub mod test;

pub use category::Category;
pub use explain::{CriterionCheck, RotationEvidence};
pub use search::{
    analyze, close_group, close_group_by, AnalysisOptions, SymmetryAnalysis, SymmetryAxis,
    SymmetryCriteria, DEFAULT_MAX_ORDER, MAX_ORDER_LIMIT,
};
pub use set::SymmetrySet;
pub use test::{SlipShares, SymmetryTest, TestStats};
