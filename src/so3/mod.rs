//! SO(3) and S² sampling, distances and neighbourhoods.
//!
//! Rotations are `nalgebra::UnitQuaternion<f64>`; q and −q are the same rotation throughout.
//!
//! Entry points:
//! - samplers: [`super_fibonacci`] (Alexa, CVPR 2022; any N, deterministic, rayon) and
//!   [`hopf_grid`] (Yershova et al. 2010 incremental Hopf grid on HEALPix, 72·8^L rotations,
//!   hierarchical order); [`fibonacci_sphere`] and [`healpix_centres`] for directions on S²;
//! - geometry: [`rotation_vector`] (θ·e, θ ∈ [0, π]), [`from_rotation_vector`],
//!   [`geodesic_angle`] (2·acos|⟨q1, q2⟩|);
//! - quality: [`covering_radius_deg`] (k-d tree estimate with local refinement) and
//!   [`covering_radius_lower_bound_deg`] (the (θ − sin θ)/π = 1.43/N bound, solved numerically);
//! - neighbourhoods: [`Neighbours::build`] — the k nearest other samples under the geodesic
//!   metric, for greedy descent on an SO(3) landscape.

mod covering;
mod healpix;
pub(crate) mod kdtree;
mod neighbours;
mod qtree;
mod rotation;
mod sampling;
mod sphere;

pub use covering::{COVERING_THICKNESS_R3, covering_radius_deg, covering_radius_lower_bound_deg};
pub use healpix::{HealpixOrdering, healpix_centres};
pub use neighbours::Neighbours;
pub use rotation::{from_rotation_vector, geodesic_angle, rotation_vector};
pub use sampling::{
    SUPER_FIBONACCI_PHI, SUPER_FIBONACCI_PSI, hopf_grid, hopf_grid_len, super_fibonacci,
};
pub use sphere::fibonacci_sphere;
