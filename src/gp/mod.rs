//! Grouped primitives (GP): the supplement's per-category construction.
//!
//! Entry points: [`GroupedPrimitives::build`] (paper style or ES6D-compatible style),
//! [`GpMetric`] (AGPD or MGPD, the distance the GP is evaluated with).

mod build;

pub use build::{GpOptions, GpStyle};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// Which grouped-primitive distance an object uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GpMetric {
    /// Average grouped-primitive distance (categories 0, 1, 3, 4, 5).
    #[serde(rename = "AGPD")]
    Agpd,
    /// Maximum grouped-primitive distance (category 2).
    #[serde(rename = "MGPD")]
    Mgpd,
}

/// Grouped primitives in the model frame: absolute points (centroid + primitive), group 0 is the
/// centroid alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupedPrimitives {
    /// The distance to evaluate them with.
    pub metric: GpMetric,
    /// The groups; group 0 = `[centroid]`.
    pub groups: Vec<Vec<Point3<f64>>>,
}
