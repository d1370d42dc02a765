//! The symmetry test (placeholder while being written).
/// The test.
#[derive(Debug, Clone)]
pub struct SymmetryTest;
/// Statistics.
#[derive(Debug, Clone)]
pub struct TestStats;
