//! Meshes and point clouds: one [`Mesh`] type for every input format.
//!
//! Entry points:
//! - [`Mesh::load`]: read a `.ply` (ascii / binary little / big endian), `.obj` or `.pcd` file,
//!   validated (face indices, finite coordinates, non-empty, non-degenerate).
//! - [`Mesh::sample_surface`]: deterministic area-weighted surface samples (vertices for point clouds).
//! - [`Mesh::new`], [`Mesh::with_vertices`], [`Mesh::transformed`]: the other ways to a mesh,
//!   each validated the same way (a `Mesh`'s fields are private, so every `Mesh` is valid).
//! - [`Mesh::centroid`], [`Mesh::diameter`], [`Mesh::principal_axes`],
//!   [`Mesh::volume_properties`]: the shape quantities the symmetry analysis works from, exact
//!   (parry3d's convex hull, topology and mass properties; docs in `geometry.rs`).
//! - [`find_meshes`], [`scan_meshes`]: every mesh file under a directory, recursively, in sorted
//!   order, each file once (symlink loops are safe), non-regular files skipped and listed.
//! - [`shapes`] (toy assets, prisms, pyramids) and [`families`] (the symmetry study's shapes).
//! - [`perturb`]: perturbed copies (pose, subdivision, vertex noise, point clouds, units,
//!   decimation) for robustness suites.

pub mod families;
mod geometry;
mod obj;
mod pcd;
pub mod perturb;
mod ply;
pub mod shapes;

pub use geometry::{CentroidKind, PrincipalAxes, SurfaceSamples, VolumeProperties};

use crate::error::MeshProblem;
use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};

/// The largest coordinate magnitude a mesh may have: the analysis squares and sums lengths,
/// and (1e100)² summed over any realistic number of points stays far below f64's 1.8e308.
pub const MAX_COORDINATE: f64 = 1e100;

/// A triangle mesh, or a point cloud when it has no faces.
///
/// Every `Mesh` outside this module is valid (parse, don't validate): its constructors
/// ([`Mesh::new`], [`Mesh::load`], [`Mesh::from_bytes`], [`Mesh::with_vertices`]) check at least
/// one vertex, finite coordinates below [`MAX_COORDINATE`], face indices in range, a non-zero
/// extent and (with faces) a non-zero area, and its fields are private, so no analysis meets an
/// empty or inconsistent mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    source: PathBuf,
    vertices: Vec<Point3<f64>>,
    faces: Vec<[u32; 3]>,
    normals: Option<Vec<Vector3<f64>>>,
    colors: Option<Vec<[u8; 3]>>,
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
        let mesh = Mesh::from_parts(source, vertices, faces);
        mesh.validate()?;
        Ok(mesh)
    }

    /// A mesh of `vertices` and `faces` without normals or colours, not validated: for the
    /// crate's generators and perturbations, whose meshes are consistent by construction
    /// ([`Mesh::new`] validates).
    pub(crate) fn from_parts(
        source: impl Into<PathBuf>,
        vertices: Vec<Point3<f64>>,
        faces: Vec<[u32; 3]>,
    ) -> Mesh {
        Mesh {
            source: source.into(),
            vertices,
            faces,
            normals: None,
            colors: None,
        }
    }

    /// The file it was read from (or a label for generated meshes).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// Vertex positions, in the file's unit.
    pub fn vertices(&self) -> &[Point3<f64>] {
        &self.vertices
    }

    /// Triangles as vertex indices (polygons are fan-triangulated on load). Empty for point
    /// clouds.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Per-vertex normals, when the file has them.
    pub fn normals(&self) -> Option<&[Vector3<f64>]> {
        self.normals.as_deref()
    }

    /// Per-vertex colours, when the file has them.
    pub fn colors(&self) -> Option<&[[u8; 3]]> {
        self.colors.as_deref()
    }

    /// The same mesh under another source label.
    pub fn with_source(mut self, source: impl Into<PathBuf>) -> Mesh {
        self.source = source.into();
        self
    }

    /// The same faces over new vertex positions (one per vertex, in order; normals are kept
    /// only when the positions are a rigid motion of the old ones, so they are dropped here),
    /// validated.
    pub fn with_vertices(&self, vertices: Vec<Point3<f64>>) -> Result<Mesh> {
        if vertices.len() != self.vertices.len() {
            return Err(Error::mesh(
                &self.source,
                MeshProblem::Io(format!(
                    "{} new vertex positions for {} vertices",
                    vertices.len(),
                    self.vertices.len()
                )),
            ));
        }
        let mesh = Mesh {
            source: self.source.clone(),
            vertices,
            faces: self.faces.clone(),
            normals: None,
            colors: self.colors.clone(),
        };
        mesh.validate()?;
        Ok(mesh)
    }

    /// Reads and validates a mesh or point-cloud file; the format comes from the extension.
    pub fn load(path: impl AsRef<Path>) -> Result<Mesh> {
        let path = path.as_ref();
        let format = Format::from_path(path)
            .ok_or_else(|| Error::mesh(path, MeshProblem::UnsupportedFormat))?;
        check_regular_file(path)?;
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

    /// Parses and validates PLY or PCD bytes. `path` is only used in error messages.
    pub fn from_bytes(bytes: &[u8], format: Format, path: &Path) -> Result<Mesh> {
        let parsed = match format {
            Format::Ply => ply::parse_ply(bytes),
            Format::Pcd => pcd::parse_pcd(bytes),
            Format::Obj => Err(MeshProblem::UnsupportedFormat),
        };
        let mut mesh = parsed.map_err(|p| Error::mesh(path, p))?;
        mesh.source = path.to_path_buf();
        mesh.validate()?;
        Ok(mesh)
    }

    /// True when the mesh has no faces (a point cloud).
    pub fn is_point_cloud(&self) -> bool {
        self.faces.is_empty()
    }

    /// Checks the invariants every analysis relies on: at least one vertex, finite coordinates,
    /// face indices in range, non-zero extent and (for meshes) non-zero surface area.
    fn validate(&self) -> Result<()> {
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
        if let Some((vertex, value)) = self.vertices.iter().enumerate().find_map(|(i, v)| {
            let m = v.coords.amax();
            (m > MAX_COORDINATE).then_some((i, m))
        }) {
            return fail(MeshProblem::CoordinateTooLarge { vertex, value });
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
        self.face_areas().iter().sum()
    }

    /// The mesh with every vertex mapped by `iso` (normals rotated), validated: an isometry
    /// with a non-finite or huge translation is an error, not a mesh.
    pub fn transformed(&self, iso: &nalgebra::Isometry3<f64>) -> Result<Mesh> {
        let moved = self.moved_by(iso);
        moved.validate()?;
        Ok(moved)
    }

    /// [`Mesh::transformed`] without the check, for the crate's generators.
    pub(crate) fn moved_by(&self, iso: &nalgebra::Isometry3<f64>) -> Mesh {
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

/// A path that is neither a regular file nor a directory (a FIFO, a socket, a device, a
/// dangling symlink), as a walk met it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedPath {
    /// The path.
    pub path: PathBuf,
    /// What it is ("a FIFO", "a dangling symlink", ...).
    pub what: String,
}

/// The outcome of [`scan_meshes`]: the mesh files found, and what was skipped.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshScan {
    /// Mesh files, sorted, each real file once (the first of its names in sorted order).
    pub files: Vec<PathBuf>,
    /// Entries with a mesh extension that are not regular files, sorted: never opened (a FIFO
    /// would block `open()` forever).
    pub skipped: Vec<SkippedPath>,
}

/// What a non-regular, non-directory file type is, in words.
fn kind_of(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_socket() {
            return "a socket";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
    }
    if ft.is_symlink() {
        return "a dangling symlink";
    }
    "not a regular file"
}

/// Checks that `path` is a regular file before it is opened (opening a FIFO blocks).
pub(crate) fn check_regular_file(path: &Path) -> Result<()> {
    let meta =
        std::fs::metadata(path).map_err(|e| Error::mesh(path, MeshProblem::Io(e.to_string())))?;
    if meta.is_file() {
        return Ok(());
    }
    let what = if meta.is_dir() {
        "a directory"
    } else {
        kind_of(&meta.file_type())
    };
    Err(Error::mesh(
        path,
        MeshProblem::Io(format!("{what}, not a regular file")),
    ))
}

/// Every mesh file (`.ply`, `.obj`, `.pcd`) under `path`, recursively, sorted; `path` itself
/// when it is a file ([`scan_meshes`] without the list of skipped entries).
pub fn find_meshes(path: &Path) -> Result<Vec<PathBuf>> {
    scan_meshes(&[path.to_path_buf()]).map(|s| s.files)
}

/// Every mesh file under `paths` (files are taken as they are, directories searched
/// recursively), sorted, each real file once. The walk follows symlinks but enters each
/// directory once (a visited set of canonical paths: a link to `.` or `..` neither repeats nor
/// loops), and never opens an entry that is not a regular file: those with a mesh extension are
/// listed in [`MeshScan::skipped`]. Errors name the path when it does not exist, is neither a
/// file nor a directory (a FIFO), or a directory holds no mesh.
///
/// # Examples
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// std::fs::write(dir.path().join("a.ply"), "ply").unwrap();
/// std::os::unix::fs::symlink(".", dir.path().join("self")).unwrap();
/// let scan = gpsym::mesh::scan_meshes(&[dir.path().to_path_buf()]).unwrap();
/// assert_eq!(scan.files, vec![dir.path().join("a.ply")]);
/// ```
pub fn scan_meshes(paths: &[PathBuf]) -> Result<MeshScan> {
    let mut scan = MeshScan::default();
    let mut visited_dirs = std::collections::HashSet::new();
    let mut seen_files = std::collections::HashSet::new();
    for path in paths {
        let file_err = |message: String| Error::File {
            path: path.to_path_buf(),
            message,
        };
        // A mesh-named path that cannot be read fails as `Mesh::load` would, with its message.
        let meta = std::fs::metadata(path).map_err(|e| match Format::from_path(path) {
            Some(_) => Error::mesh(path, MeshProblem::Io(e.to_string())),
            None => file_err(e.to_string()),
        })?;
        if meta.is_file() {
            let real = std::fs::canonicalize(path).map_err(|e| file_err(e.to_string()))?;
            if seen_files.insert(real) {
                scan.files.push(path.to_path_buf());
            }
            continue;
        }
        if !meta.is_dir() {
            return Err(file_err(format!(
                "{}: neither a mesh file nor a directory",
                kind_of(&meta.file_type())
            )));
        }
        let real = std::fs::canonicalize(path).map_err(|e| file_err(e.to_string()))?;
        if visited_dirs.contains(&real) {
            continue; // given twice, or inside a directory given before
        }
        let found = walk_dir(path, &mut visited_dirs, &mut seen_files, &mut scan)?;
        if found == 0 {
            return Err(file_err(
                "no mesh files (.ply, .obj, .pcd) found in this directory".into(),
            ));
        }
    }
    scan.files.sort();
    scan.skipped.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(scan)
}

/// Depth-first walk of `root` in sorted order (so which name a file reached twice keeps does
/// not depend on the order the file system lists entries in). Returns the number of regular
/// mesh files met, repeats included.
fn walk_dir(
    root: &Path,
    visited_dirs: &mut std::collections::HashSet<PathBuf>,
    seen_files: &mut std::collections::HashSet<PathBuf>,
    scan: &mut MeshScan,
) -> Result<usize> {
    let mut found = 0;
    let io_err = |path: &Path, e: std::io::Error| Error::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let real = std::fs::canonicalize(&dir).map_err(|e| io_err(&dir, e))?;
        if !visited_dirs.insert(real) {
            continue;
        }
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(|e| io_err(&dir, e))?
            .map(|e| e.map(|e| e.path()))
            .collect::<std::io::Result<_>>()
            .map_err(|e| io_err(&dir, e))?;
        entries.sort();
        let mut subdirs = Vec::new();
        for p in entries {
            // Follows symlinks; a dangling one has no target to stat.
            let ft = match std::fs::metadata(&p) {
                Ok(m) => m.file_type(),
                Err(_) => std::fs::symlink_metadata(&p)
                    .map_err(|e| io_err(&p, e))?
                    .file_type(),
            };
            if ft.is_dir() {
                subdirs.push(p);
            } else if Format::from_path(&p).is_none() {
                continue;
            } else if ft.is_file() {
                found += 1;
                let real = std::fs::canonicalize(&p).map_err(|e| io_err(&p, e))?;
                if seen_files.insert(real) {
                    scan.files.push(p);
                }
            } else {
                scan.skipped.push(SkippedPath {
                    path: p,
                    what: kind_of(&ft).to_string(),
                });
            }
        }
        stack.extend(subdirs.into_iter().rev());
    }
    Ok(found)
}
