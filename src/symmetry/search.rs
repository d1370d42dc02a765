//! The axis × order search (placeholder while being written).
use super::{Category, SymmetrySet};
use crate::mesh::Mesh;
use crate::Result;
use nalgebra::{Point3, Unit, Vector3};

/// Options of [`analyze`].
#[derive(Debug, Clone)]
pub struct AnalysisOptions {
    /// Orders above this count as continuous (paper's ρ).
    pub rho: u32,
}
impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions { rho: 6 }
    }
}
/// One symmetry axis line.
#[derive(Debug, Clone)]
pub struct SymmetryAxis {
    /// Unit direction.
    pub axis: Unit<Vector3<f64>>,
    /// A point on the axis line.
    pub point: Point3<f64>,
    /// Measured order, `None` for a truly continuous axis.
    pub order: Option<u32>,
    /// Treated as continuous (order > ρ or truly continuous).
    pub continuous: bool,
    /// Residual distance at the symmetry.
    pub residual: f64,
}
/// The result of [`analyze`].
#[derive(Debug, Clone)]
pub struct SymmetryAnalysis {
    /// Centroid.
    pub centroid: Point3<f64>,
    /// Diameter.
    pub diameter: f64,
    /// Axes.
    pub axes: Vec<SymmetryAxis>,
    /// Category.
    pub category: Category,
    /// Symmetry set.
    pub set: SymmetrySet,
}
/// Analyzes a mesh.
pub fn analyze(_mesh: &Mesh, _opts: &AnalysisOptions) -> Result<SymmetryAnalysis> {
    Err(crate::Error::Analysis("not yet".into()))
}
