//! Pose distances: the grouped-primitive distances of ES6D and the BOP point-based errors.
//!
//! Poses are `nalgebra::Isometry3<f64>` mapping model coordinates to camera coordinates;
//! `gt` is the ground truth T̂, `est` the estimate Ṫ. Distances are in the unit of the points.
//!
//! Entry points:
//! - grouped primitives (reference doc §1.4): [`agpd`], [`mgpd`], [`amgpd`] (dispatch on
//!   [`GroupedPrimitives::metric`](crate::gp::GroupedPrimitives));
//! - BOP / PoseCNN errors (§5.2, §6.3): [`add`], [`adds`] (BOP `adi` direction, GT → estimate),
//!   [`adds_directed`] (either direction; the ES6D evaluator's is estimate → GT), [`ModelIndex`]
//!   (the model points' k-d tree, reused over many poses), [`mssd`],
//!   [`rotation_error_rad`], [`translation_error`];
//! - symmetry sets for MSSD (§6.2): [`bop_symmetry_transforms`] (bop_toolkit
//!   `get_symmetry_transformations`), [`discrete_symmetry_isometry`], [`nearest_rotation`];
//! - batched forms for the SO(3) landscape, evaluating the identity ground truth against many
//!   estimates "rotation R about a centre c" (x ↦ R·(x − c) + c, see [`rotation_about`]):
//!   [`amgpd_batch`] / [`agpd_batch`] / [`mgpd_batch`], [`add_batch`], [`adds_batch`],
//!   [`mssd_batch`] (f32 internally, f64 results, rayon-parallel, deterministic);
//! - the group symmetric distance GSD (only correct minima by construction): [`GroupDistance`]
//!   ([`GroupDistance::distance`], [`GroupDistance::batch`]), [`min_frobenius_sq_about_axis`].

mod bop_symmetries;
mod gp;
mod group;
mod nearest_grid;
mod points;

pub use bop_symmetries::{bop_symmetry_transforms, discrete_symmetry_isometry, nearest_rotation};
pub use gp::{agpd, agpd_batch, amgpd, amgpd_batch, mgpd, mgpd_batch, rotation_about};
pub use group::{GSD_NAME, GroupDistance, min_frobenius_sq_about_axis};
pub use points::{
    ModelIndex, add, add_batch, adds, adds_batch, adds_directed, mssd, mssd_batch,
    rotation_error_rad, translation_error,
};
