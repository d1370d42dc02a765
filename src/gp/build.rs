//! GP construction (placeholder while being written).
/// Style.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpStyle {
    /// Paper.
    Paper,
    /// ES6D code.
    Es6d,
}
/// Options.
#[derive(Debug, Clone)]
pub struct GpOptions;
