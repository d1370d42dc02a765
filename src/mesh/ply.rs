//! (being written)
use super::Mesh;
use crate::error::MeshProblem;
pub(crate) fn parse_ply(_bytes: &[u8]) -> Result<Mesh, MeshProblem> {
    Err(MeshProblem::UnsupportedFormat)
}
