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

impl GroupedPrimitives {
    /// The ideal category-2 GP of an `order`-fold axis along z through the origin: `order`
    /// auxiliary points on the unit circle and the axis tip at `tip_over_ring` up the axis
    /// (metric MGPD), with its symmetry set C_order. The object of the proportion study in
    /// docs/validation.md (`examples/cat2_proportions.rs`, `tests/cat2_gp.rs`).
    ///
    /// ```
    /// let (gp, set) = gpsym::gp::GroupedPrimitives::ideal_discrete(4, 1.0);
    /// assert_eq!(gp.groups.iter().map(|g| g.len()).collect::<Vec<_>>(), vec![1, 1, 4]);
    /// assert_eq!(set.discrete.len(), 4);
    /// ```
    pub fn ideal_discrete(
        order: u32,
        tip_over_ring: f64,
    ) -> (GroupedPrimitives, crate::symmetry::SymmetrySet) {
        Self::ideal_discrete_with_ring_height(order, tip_over_ring, 0.0)
    }

    /// [`ideal_discrete`](Self::ideal_discrete) with the ring lifted `ring_height_over_radius`
    /// (in ring radii) along the axis, off the plane through the centroid where gpsym's own
    /// GPs put it. A tip as long as the ring is safe in that plane for every order, not off
    /// it: at height 1 the 3-fold GP has three incorrect MGPD minima, half-turns about axes
    /// perpendicular to the symmetry axis (docs/validation.md).
    ///
    /// ```
    /// let (gp, _) = gpsym::gp::GroupedPrimitives::ideal_discrete_with_ring_height(3, 1.0, 0.5);
    /// assert!(gp.groups[2].iter().all(|p| p.z == 0.5));
    /// ```
    pub fn ideal_discrete_with_ring_height(
        order: u32,
        tip_over_ring: f64,
        ring_height_over_radius: f64,
    ) -> (GroupedPrimitives, crate::symmetry::SymmetrySet) {
        use std::f64::consts::TAU;
        let turn = |k: u32| TAU * k as f64 / order.max(1) as f64;
        let c = Point3::origin();
        let ring = (0..order)
            .map(|k| Point3::new(turn(k).cos(), turn(k).sin(), ring_height_over_radius))
            .collect();
        let gp = GroupedPrimitives {
            metric: GpMetric::Mgpd,
            groups: vec![vec![c], vec![Point3::new(0.0, 0.0, tip_over_ring)], ring],
        };
        let set = crate::symmetry::SymmetrySet {
            center: c,
            discrete: (0..order.max(1))
                .map(|k| {
                    nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), turn(k))
                })
                .collect(),
            continuous_axis: None,
            spherical: false,
        };
        (gp, set)
    }
}
