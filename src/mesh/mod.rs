//! Meshes and point clouds: one [`Mesh`] type for every input format.
//!
//! Entry points:
//! - [`Mesh::load`]: read a `.ply` (ascii / binary little / big endian), `.obj` or `.pcd` file,
//!   validated (face indices, finite coordinates, non-empty, non-degenerate).
//! - [`Mesh::sample_surface`]: deterministic area-weighted surface samples (vertices for point clouds).
//! - [`Mesh::centroid`], [`Mesh::diameter`], [`Mesh::principal_axes`]: the shape quantities the
//!   symmetry analysis works from.
//! - [`find_meshes`]: every mesh file under a directory, recursively, in sorted order.
//! - [`shapes`] (toy assets, prisms, pyramids) and [`families`] (the symmetry study's shapes).

pub mod families;
mod geometry;
mod obj;
mod pcd;
mod ply;
pub mod shapes;

pub use geometry::{CentroidKind, PrincipalAxes, SurfaceSamples};

use crate::error::MeshProblem;
use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};

/// A triangle mesh, or a point cloud when `faces` is empty.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// The file it was read from (or a label for generated meshes).
    pub source: PathBuf,
    /// Vertex positions, in the file's unit.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex indices (polygons are fan-triangulated on load). Empty for point clouds.
    pub faces: Vec<[u32; 3]>,
    /// Per-vertex normals, when the file has them.
    pub normals: Option<Vec<Vector3<f64>>>,
    /// Per-vertex colours, when the file has them.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// The mesh file formats gpsym reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Stanford PLY, ascii or binary.
    Ply,
    /// Wavefront OBJ.
    Obj,
    /// Point Cloud Library PCD, ascii or binary.
    Pcd,
}

impl Format {
    /// The format a path's extension names, if gpsym reads it.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "ply" => Some(Format::Ply),
            "obj" => Some(Format::Obj),
            "pcd" => Some(Format::Pcd),
            _ => None,
        }
    }
}

impl Mesh {
    /// Builds a mesh from vertices and triangles and validates it.
    pub fn new(
        source: impl Into<PathBuf>,
        vertices: Vec<Point3<f64>>,
        faces: Vec<[u32; 3]>,
    ) -> Result<Mesh> {
        let mesh = Mesh {
            source: source.into(),
            vertices,
            faces,
            normals: None,
            colors: None,
        };
        mesh.validate()?;
        Ok(mesh)
    }

    /// Reads and validates a mesh or point-cloud file; the format comes from the extension.
    pub fn load(path: impl AsRef<Path>) -> Result<Mesh> {
        let path = path.as_ref();
        let format = Format::from_path(path)
            .ok_or_else(|| Error::mesh(path, MeshProblem::UnsupportedFormat))?;
        let mesh = match format {
            Format::Obj => obj::read_obj(path)?,
            Format::Ply | Format::Pcd => {
                let bytes = std::fs::read(path)
                    .map_err(|e| Error::mesh(path, MeshProblem::Io(e.to_string())))?;
                Mesh::from_bytes(&bytes, format, path)?
            }
        };
        mesh.validate()?;
        Ok(mesh)
    }

    /// Parses PLY or PCD bytes (not validated beyond what parsing needs; see [`Mesh::validate`]).
    /// `path` is only used in error messages.
    pub fn from_bytes(bytes: &[u8], format: Format, path: &Path) -> Result<Mesh> {
        let parsed = match format {
            Format::Ply => ply::parse_ply(bytes),
            Format::Pcd => pcd::parse_pcd(bytes),
            Format::Obj => Err(MeshProblem::UnsupportedFormat),
        };
        let mut mesh = parsed.map_err(|p| Error::mesh(path, p))?;
        mesh.source = path.to_path_buf();
        Ok(mesh)
    }

    /// True when the mesh has no faces (a point cloud).
    pub fn is_point_cloud(&self) -> bool {
        self.faces.is_empty()
    }

    /// Checks the invariants every analysis relies on: at least one vertex, finite coordinates,
    /// face indices in range, non-zero extent and (for meshes) non-zero surface area.
    pub fn validate(&self) -> Result<()> {
        let fail = |p| Err(Error::mesh(&self.source, p));
        if self.vertices.is_empty() {
            return fail(MeshProblem::NoVertices);
        }
        if let Some(vertex) = self
            .vertices
            .iter()
            .position(|v| !v.coords.iter().all(|c| c.is_finite()))
        {
            return fail(MeshProblem::NonFinite { vertex });
        }
        let n = self.vertices.len();
        for (face, f) in self.faces.iter().enumerate() {
            if let Some(&index) = f.iter().find(|&&i| i as usize >= n) {
                return fail(MeshProblem::FaceIndexOutOfRange {
                    face,
                    index: index as i64,
                    n_vertices: n,
                });
            }
        }
        let first = self.vertices[0];
        if self.vertices.iter().all(|v| (v - first).norm() == 0.0) {
            return fail(MeshProblem::ZeroExtent);
        }
        if !self.faces.is_empty() && self.surface_area() <= 0.0 {
            return fail(MeshProblem::ZeroArea);
        }
        Ok(())
    }

    /// The vertices of face `f`.
    #[inline]
    pub fn triangle(&self, f: &[u32; 3]) -> [Point3<f64>; 3] {
        [
            self.vertices[f[0] as usize],
            self.vertices[f[1] as usize],
            self.vertices[f[2] as usize],
        ]
    }

    /// Total surface area (0 for point clouds).
    pub fn surface_area(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = self.triangle(f);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }

    /// The mesh with every vertex mapped by `iso` (normals rotated).
    pub fn transformed(&self, iso: &nalgebra::Isometry3<f64>) -> Mesh {
        Mesh {
            source: self.source.clone(),
            vertices: self.vertices.iter().map(|v| iso * v).collect(),
            faces: self.faces.clone(),
            normals: self
                .normals
                .as_ref()
                .map(|ns| ns.iter().map(|n| iso.rotation * n).collect()),
            colors: self.colors.clone(),
        }
    }
}

/// Every mesh file (`.ply`, `.obj`, `.pcd`) under `path`, recursively, sorted; `path` itself
/// when it is a file. Errors name the path when it does not exist or holds no mesh.
pub fn find_meshes(path: &Path) -> Result<Vec<PathBuf>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if meta.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut out = Vec::new();
    let mut stack = vec![path.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries = std::fs::read_dir(&dir).map_err(|e| Error::File {
            path: dir.clone(),
            message: e.to_string(),
        })?;
        for entry in entries.flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if Format::from_path(&p).is_some() {
                out.push(p);
            }
        }
    }
    out.sort();
    if out.is_empty() {
        return Err(Error::File {
            path: path.to_path_buf(),
            message: "no mesh files (.ply, .obj, .pcd) found in this directory".into(),
        });
    }
    Ok(out)
}
