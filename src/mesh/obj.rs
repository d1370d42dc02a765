//! (being written)
use super::Mesh;
use crate::Result;
use std::path::Path;
pub(crate) fn read_obj(path: &Path) -> Result<Mesh> {
    Err(crate::Error::mesh(path, crate::error::MeshProblem::UnsupportedFormat))
}
