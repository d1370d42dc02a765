//! Library error type. Every error that concerns a file names that file.

use std::path::PathBuf;

/// What went wrong while reading or validating a mesh / point-cloud file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshProblem {
    /// The file could not be read at all.
    #[error("cannot read file: {0}")]
    Io(String),
    /// The file extension is not one gpsym reads.
    #[error("unsupported file type (expected .ply, .obj or .pcd)")]
    UnsupportedFormat,
    /// The header is malformed or lacks required entries.
    #[error("bad header: {0}")]
    BadHeader(String),
    /// The body ends before everything the header announced was read.
    #[error("truncated file: {0}")]
    Truncated(String),
    /// A value in the body could not be parsed.
    #[error("malformed data: {0}")]
    Malformed(String),
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {n_vertices} vertices")]
    FaceIndexOutOfRange {
        /// 0-based face index.
        face: usize,
        /// The offending vertex index.
        index: i64,
        /// Number of vertices in the file.
        n_vertices: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate (NaN or inf)")]
    NonFinite {
        /// 0-based vertex index.
        vertex: usize,
    },
    /// A vertex coordinate is too large for the analysis, which squares lengths (and sums the
    /// squares): beyond [`MAX_COORDINATE`](crate::mesh::MAX_COORDINATE) they could overflow.
    #[error(
        "vertex {vertex} has a coordinate of magnitude {value:e}, above the limit 1e100 (gpsym squares and sums lengths, which would overflow f64; rescale the model)"
    )]
    CoordinateTooLarge {
        /// 0-based vertex index.
        vertex: usize,
        /// The coordinate's magnitude.
        value: f64,
    },
    /// An OBJ face refers to a vertex that does not exist; `index` is the file's own (1-based,
    /// or negative = relative) index.
    #[error(
        "line {line}: face {face} refers to vertex {index}, but there are only {n_vertices} vertices (OBJ counts from 1)"
    )]
    ObjFaceIndexOutOfRange {
        /// 1-based line number.
        line: usize,
        /// 1-based count of the `f` lines up to this one.
        face: usize,
        /// The index as the file writes it.
        index: i64,
        /// Number of vertices in the file.
        n_vertices: usize,
    },
    /// No vertices at all.
    #[error("no vertices")]
    NoVertices,
    /// All faces are degenerate (total surface area is zero).
    #[error("zero-area mesh: every face is degenerate")]
    ZeroArea,
    /// All points coincide (zero extent).
    #[error("degenerate geometry: all points coincide")]
    ZeroExtent,
}

/// The error type of the gpsym library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A mesh or point-cloud file could not be used.
    #[error("{}: {problem}", path.display())]
    Mesh {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: MeshProblem,
    },
    /// Any other file could not be read or parsed (JSON annotations, datasets).
    #[error("{}: {message}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An output could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The output path.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Two inputs would get the same object id in a `models_info.json`.
    #[error("object id {id} would be given to both {} and {} (ids come from obj_NNNNNN file names, else the 1-based position in the sorted inputs; rename one, or analyse them in separate runs)", first.display(), second.display())]
    IdCollision {
        /// The object id.
        id: u32,
        /// The file that got it first.
        first: PathBuf,
        /// The other file.
        second: PathBuf,
    },
    /// An option or argument is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The analysis found an inconsistency it cannot resolve.
    #[error("analysis failed: {0}")]
    Analysis(String),
    /// Training or inference cannot go on (a non-finite loss, an unusable checkpoint, no data).
    #[error("training: {0}")]
    Training(String),
}

impl Error {
    /// Shorthand for a mesh error.
    pub fn mesh(path: impl Into<PathBuf>, problem: MeshProblem) -> Self {
        Error::Mesh {
            path: path.into(),
            problem,
        }
    }
}

/// Result alias for the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;
