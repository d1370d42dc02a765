//! `gpsym._gpsym`: the Rust half of the Python package (PyO3, abi3). The Python layer
//! (`python/gpsym/__init__.py`) normalises arrays and turns the JSON reports into dicts; this
//! module does the work, with the GIL released around every analysis, validation and batch of
//! distances.
//!
//! Entry points: [`Analysis`] (`from_file`, `from_arrays`, `to_json`, arrays of the rotation
//! group and the GP), [`ModelIndex`] (model points with their k-d tree, for ADD / ADD-S / MSSD),
//! [`gp_distance`], [`point_distance`], [`mssd`], [`models_info_json`], the exception classes.

use gpsym::bop::ModelsInfo;
use gpsym::gp::{GpOptions, GpStyle};
use gpsym::mesh::Mesh;
use gpsym::report::{analyze_file, analyze_mesh, Analysed, ReportOptions, Unit};
use gpsym::symmetry::AnalysisOptions;
use gpsym::validate::{LossKind, ValidationOptions};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

create_exception!(
    _gpsym,
    GpsymError,
    PyException,
    "Base class of every gpsym error."
);
create_exception!(
    _gpsym,
    MeshError,
    GpsymError,
    "A mesh or point-cloud file (or array) cannot be used; the message names the file."
);
create_exception!(
    _gpsym,
    FileError,
    GpsymError,
    "Another input file cannot be read or parsed."
);
create_exception!(
    _gpsym,
    WriteError,
    GpsymError,
    "An output cannot be written."
);
create_exception!(
    _gpsym,
    InvalidOptionError,
    GpsymError,
    "An option or argument is out of range."
);
create_exception!(
    _gpsym,
    AnalysisError,
    GpsymError,
    "The analysis found an inconsistency it cannot resolve."
);

/// The Python exception of a library error, with the CLI's message.
fn py_err(e: gpsym::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        gpsym::Error::Mesh { .. } => MeshError::new_err(msg),
        gpsym::Error::File { .. } | gpsym::Error::IdCollision { .. } => FileError::new_err(msg),
        gpsym::Error::Write { .. } => WriteError::new_err(msg),
        gpsym::Error::InvalidOption(_) => InvalidOptionError::new_err(msg),
        gpsym::Error::Analysis(_) | gpsym::Error::Training(_) => AnalysisError::new_err(msg),
    }
}

fn invalid(msg: String) -> PyErr {
    InvalidOptionError::new_err(msg)
}

fn report_options(
    unit: Option<&str>,
    gp_style: &str,
    gp_radius: Option<f64>,
    seed: u64,
    explain: bool,
) -> PyResult<ReportOptions> {
    // The CLI's `--unit`: mm, cm, m, in, or millimetres per mesh unit.
    let unit = unit
        .map(|u| u.parse::<Unit>())
        .transpose()
        .map_err(py_err)?;
    Ok(ReportOptions {
        analysis: AnalysisOptions {
            seed,
            explain,
            ..AnalysisOptions::default()
        },
        gp: GpOptions {
            style: gp_style_of(gp_style)?,
            radius: gp_radius,
            ..GpOptions::default()
        },
        unit,
    })
}

fn gp_style_of(gp_style: &str) -> PyResult<GpStyle> {
    match gp_style {
        "paper" => Ok(GpStyle::Paper),
        "es6d" => Ok(GpStyle::Es6d),
        s => Err(invalid(format!(
            "gp_style {s:?}: expected \"paper\" or \"es6d\""
        ))),
    }
}

/// The CLI's certificate (`analyze --certify`; on by default for the paper style): the
/// emitted loss validated over `samples` rotations, with the GSD fallback, put in the report.
fn certify_into(
    an: &mut Analysed,
    certify: Option<bool>,
    gp_style: &str,
    samples: usize,
) -> gpsym::Result<()> {
    let style = match gp_style {
        "es6d" => GpStyle::Es6d,
        _ => GpStyle::Paper,
    };
    if certify.unwrap_or(style == GpStyle::Paper) {
        gpsym::validate::attach_certificate(an, style, samples)?;
    }
    Ok(())
}

/// One analysed mesh: the report, the symmetry analysis and the mesh itself.
#[pyclass(frozen, module = "gpsym._gpsym")]
struct Analysis {
    inner: Arc<Analysed>,
    /// The style its GP was built in (the certificate names it).
    style: GpStyle,
}

#[pymethods]
impl Analysis {
    /// Loads and analyses a mesh file (.ply, .obj, .pcd).
    #[staticmethod]
    #[pyo3(signature = (path, unit=None, gp_style="paper", gp_radius=None, seed=7, certify=None, certify_samples=100_000, explain=false))]
    #[allow(clippy::too_many_arguments)]
    fn from_file(
        py: Python<'_>,
        path: PathBuf,
        unit: Option<&str>,
        gp_style: &str,
        gp_radius: Option<f64>,
        seed: u64,
        certify: Option<bool>,
        certify_samples: usize,
        explain: bool,
    ) -> PyResult<Analysis> {
        let opts = report_options(unit, gp_style, gp_radius, seed, explain)?;
        let an = py
            .detach(|| {
                let mut an = analyze_file(&path, &opts)?;
                certify_into(&mut an, certify, gp_style, certify_samples)?;
                Ok::<_, gpsym::Error>(an)
            })
            .map_err(py_err)?;
        Ok(Analysis {
            inner: Arc::new(an),
            style: opts.gp.style,
        })
    }

    /// Analyses a mesh given as arrays: vertices (n, 3) float64, faces (m, 3) int64 or an
    /// empty (0, 3) array for a point cloud.
    #[staticmethod]
    #[pyo3(signature = (vertices, faces, source, unit=None, gp_style="paper", gp_radius=None, seed=7, certify=None, certify_samples=100_000, explain=false))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f64>,
        faces: PyReadonlyArray2<'_, i64>,
        source: String,
        unit: Option<&str>,
        gp_style: &str,
        gp_radius: Option<f64>,
        seed: u64,
        certify: Option<bool>,
        certify_samples: usize,
        explain: bool,
    ) -> PyResult<Analysis> {
        let opts = report_options(unit, gp_style, gp_radius, seed, explain)?;
        let v = vertices.as_array();
        let f = faces.as_array();
        if v.ncols() != 3 || f.ncols() != 3 {
            return Err(invalid(format!(
                "{source}: vertices must be (n, 3) and faces (m, 3); got {:?} and {:?}",
                v.shape(),
                f.shape()
            )));
        }
        let verts: Vec<Point3<f64>> = v
            .rows()
            .into_iter()
            .map(|r| Point3::new(r[0], r[1], r[2]))
            .collect();
        let mut tris = Vec::with_capacity(f.nrows());
        for (i, r) in f.rows().into_iter().enumerate() {
            let mut t = [0u32; 3];
            for k in 0..3 {
                t[k] = u32::try_from(r[k]).map_err(|_| {
                    py_err(gpsym::Error::mesh(
                        &source,
                        gpsym::error::MeshProblem::FaceIndexOutOfRange {
                            face: i,
                            index: r[k],
                            n_vertices: verts.len(),
                        },
                    ))
                })?;
            }
            tris.push(t);
        }
        let an = py
            .detach(|| {
                let mesh = Mesh::new(source.as_str(), verts, tris)?;
                let mut an = analyze_mesh(mesh, &opts, 0.0)?;
                certify_into(&mut an, certify, gp_style, certify_samples)?;
                Ok::<_, gpsym::Error>(an)
            })
            .map_err(py_err)?;
        Ok(Analysis {
            inner: Arc::new(an),
            style: opts.gp.style,
        })
    }

    /// The report as JSON text (docs/report-schema.md, the CLI's `--json`).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.report).map_err(|e| invalid(e.to_string()))
    }

    /// The BOP models_info.json entry of this object (mm) as JSON text.
    fn bop_entry_json(&self) -> PyResult<String> {
        let info = ModelsInfo::from_reports(&[(
            self.inner.report.clone(),
            self.inner.mesh.bounding_box(),
        )])
        .map_err(py_err)?;
        let entry = info.objects.values().next();
        serde_json::to_string(&entry).map_err(|e| invalid(e.to_string()))
    }

    /// The finite rotation group about the rotation centre, identity first, as (N, 3, 3).
    fn rotation_group<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let g = &self.inner.symmetry.group;
        let mut out = Array3::<f64>::zeros((g.len(), 3, 3));
        for (n, q) in g.iter().enumerate() {
            let m = q.to_rotation_matrix();
            for i in 0..3 {
                for j in 0..3 {
                    out[[n, i, j]] = m[(i, j)];
                }
            }
        }
        out.into_pyarray(py)
    }

    /// The rotation centre (model frame and unit) the group and the distances use.
    fn rotation_center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let c = self.inner.symmetry.set.center;
        Array1::from(vec![c.x, c.y, c.z]).into_pyarray(py)
    }

    /// The grouped primitives: one (k, 3) array per group, group 0 the centroid.
    fn gp_groups<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        self.inner
            .report
            .gp
            .groups
            .iter()
            .map(|g| points_array(g).into_pyarray(py))
            .collect()
    }

    /// `n` area-weighted surface samples (the points `gpsym validate` uses for ADD / ADD-S).
    #[pyo3(signature = (n=1000, seed=0xadd5))]
    fn surface_points<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> Bound<'py, PyArray2<f64>> {
        let inner = Arc::clone(&self.inner);
        let pts = py.detach(move || inner.mesh.sample_surface(n, seed).points);
        points_array(&pts).into_pyarray(py)
    }

    /// The validation report of `metric` ("amgpd", "agpd", "gsd", "adds", "add") as JSON text.
    /// A sample set too coarse for the object's symmetries is an error, as in the CLI, unless
    /// `allow_coarse`.
    #[pyo3(signature = (metric="amgpd", samples=100_000, neighbours=12, allow_coarse=false))]
    fn validate_json(
        &self,
        py: Python<'_>,
        metric: &str,
        samples: usize,
        neighbours: usize,
        allow_coarse: bool,
    ) -> PyResult<String> {
        use gpsym::validate::{
            certify_validated, check_sample_budget, check_sampling, validate_object_on, SampleSet,
        };
        // "certified": the CLI's `validate --metric certified`, the loss the certificate names
        // (validated on A(M)GPD's options, as there).
        let certified = metric == "certified";
        let loss = match metric {
            "amgpd" | "certified" => LossKind::Amgpd,
            "agpd" => LossKind::Agpd,
            "gsd" => LossKind::Gsd,
            "adds" => LossKind::Adds,
            "add" => LossKind::Add,
            m => {
                return Err(invalid(format!(
                    "metric {m:?}: expected \"amgpd\", \"agpd\", \"gsd\", \"certified\", \"adds\" or \"add\""
                )))
            }
        };
        check_sample_budget(samples, neighbours).map_err(py_err)?;
        let opts = ValidationOptions {
            samples,
            neighbours,
            ..ValidationOptions::for_loss(loss)
        };
        let inner = Arc::clone(&self.inner);
        let style = self.style;
        let v = py
            .detach(move || {
                let set = SampleSet::new(opts.samples, opts.neighbours);
                if !allow_coarse {
                    check_sampling(&inner, &opts, &set)?;
                }
                if certified {
                    return Ok(certify_validated(&inner, style, &opts, &set)?.validation);
                }
                validate_object_on(&inner, loss, &opts, &set)
            })
            .map_err(py_err)?;
        serde_json::to_string(&v.report).map_err(|e| invalid(e.to_string()))
    }
}

fn points_array(points: &[Point3<f64>]) -> Array2<f64> {
    let mut out = Array2::<f64>::zeros((points.len(), 3));
    for (i, p) in points.iter().enumerate() {
        out[[i, 0]] = p.x;
        out[[i, 1]] = p.y;
        out[[i, 2]] = p.z;
    }
    out
}

/// Model points with their nearest-point k-d tree, built once for many poses.
#[pyclass(frozen, module = "gpsym._gpsym")]
struct ModelIndex {
    inner: Arc<gpsym::metric::ModelIndex>,
}

#[pymethods]
impl ModelIndex {
    /// Indexes model points (n, 3), in the model unit.
    #[new]
    fn new(py: Python<'_>, points: PyReadonlyArray2<'_, f64>) -> PyResult<ModelIndex> {
        let p = points.as_array();
        if p.ncols() != 3 || p.nrows() == 0 {
            return Err(invalid(format!(
                "model points must be a non-empty (n, 3) array; got {:?}",
                p.shape()
            )));
        }
        if p.iter().any(|x| !x.is_finite()) {
            return Err(invalid("model points must be finite".into()));
        }
        let pts: Vec<Point3<f64>> = p
            .rows()
            .into_iter()
            .map(|r| Point3::new(r[0], r[1], r[2]))
            .collect();
        let inner = py.detach(move || gpsym::metric::ModelIndex::new(pts));
        Ok(ModelIndex {
            inner: Arc::new(inner),
        })
    }

    /// The indexed points (n, 3).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_array(self.inner.points()).into_pyarray(py)
    }

    fn __len__(&self) -> usize {
        self.inner.points().len()
    }
}

/// Poses from (N, 3, 3) rotations and (N, 3) translations; each R must be a rotation within
/// 1e-4 (it is then projected onto SO(3)).
fn poses(
    what: &str,
    r: &PyReadonlyArray3<'_, f64>,
    t: &PyReadonlyArray2<'_, f64>,
) -> PyResult<Vec<Isometry3<f64>>> {
    let r = r.as_array();
    let t = t.as_array();
    if r.shape()[1..] != [3, 3] || t.ncols() != 3 || r.shape()[0] != t.nrows() {
        return Err(invalid(format!(
            "{what}: R must be (N, 3, 3) and t (N, 3); got {:?} and {:?}",
            r.shape(),
            t.shape()
        )));
    }
    let mut out = Vec::with_capacity(t.nrows());
    for n in 0..t.nrows() {
        let m = Matrix3::from_fn(|i, j| r[[n, i, j]]);
        let off = (m.transpose() * m - Matrix3::identity()).abs().max();
        if !(off < 1e-4 && m.determinant() > 0.0) || t.row(n).iter().any(|x| !x.is_finite()) {
            return Err(invalid(format!(
                "{what}[{n}]: R is not a rotation matrix (max |RᵀR − I| = {off:.2e}, det = {:.4}) or t is not finite",
                m.determinant()
            )));
        }
        let rot = gpsym::metric::nearest_rotation(&m)
            .ok_or_else(|| invalid(format!("{what}[{n}]: R is not a rotation matrix")))?;
        out.push(Isometry3::from_parts(
            Translation3::from(Vector3::new(t[[n, 0]], t[[n, 1]], t[[n, 2]])),
            UnitQuaternion::from_rotation_matrix(&rot),
        ));
    }
    Ok(out)
}

type PoseArgs<'a, 'py> = (
    &'a PyReadonlyArray3<'py, f64>,
    &'a PyReadonlyArray2<'py, f64>,
    &'a PyReadonlyArray3<'py, f64>,
    &'a PyReadonlyArray2<'py, f64>,
);

/// Estimated and ground-truth poses, pairwise (the Python layer broadcasts).
/// Estimated and ground-truth poses, pairwise.
type PosePairs = (Vec<Isometry3<f64>>, Vec<Isometry3<f64>>);

fn pose_pairs(a: PoseArgs<'_, '_>) -> PyResult<PosePairs> {
    let est = poses("R_est/t_est", a.0, a.1)?;
    let gt = poses("R_gt/t_gt", a.2, a.3)?;
    if est.len() != gt.len() {
        return Err(invalid(format!(
            "{} estimated poses but {} ground-truth poses",
            est.len(),
            gt.len()
        )));
    }
    Ok((est, gt))
}

/// `kind` ("agpd", "mgpd", "amgpd") of each (est, gt) pair on the analysis's GP.
#[pyfunction]
#[pyo3(signature = (analysis, kind, r_est, t_est, r_gt, t_gt))]
fn gp_distance<'py>(
    py: Python<'py>,
    analysis: PyRef<'py, Analysis>,
    kind: &str,
    r_est: PyReadonlyArray3<'py, f64>,
    t_est: PyReadonlyArray2<'py, f64>,
    r_gt: PyReadonlyArray3<'py, f64>,
    t_gt: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let f = match kind {
        "agpd" => gpsym::metric::agpd,
        "mgpd" => gpsym::metric::mgpd,
        "amgpd" => gpsym::metric::amgpd,
        k => return Err(invalid(format!("unknown GP distance {k:?}"))),
    };
    let (est, gt) = pose_pairs((&r_est, &t_est, &r_gt, &t_gt))?;
    let inner = Arc::clone(&analysis.inner);
    let d: Vec<f64> = py.detach(move || {
        use rayon::prelude::*;
        let gp = &inner.report.gp;
        est.par_iter().zip(&gt).map(|(e, g)| f(gp, g, e)).collect()
    });
    Ok(Array1::from(d).into_pyarray(py))
}

/// `kind` ("add", "adds") of each (est, gt) pair on the indexed points.
#[pyfunction]
#[pyo3(signature = (index, kind, r_est, t_est, r_gt, t_gt))]
fn point_distance<'py>(
    py: Python<'py>,
    index: PyRef<'py, ModelIndex>,
    kind: &str,
    r_est: PyReadonlyArray3<'py, f64>,
    t_est: PyReadonlyArray2<'py, f64>,
    r_gt: PyReadonlyArray3<'py, f64>,
    t_gt: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let adds = match kind {
        "add" => false,
        "adds" => true,
        k => return Err(invalid(format!("unknown point distance {k:?}"))),
    };
    let (est, gt) = pose_pairs((&r_est, &t_est, &r_gt, &t_gt))?;
    let inner = Arc::clone(&index.inner);
    let d: Vec<f64> = py.detach(move || {
        use rayon::prelude::*;
        est.par_iter()
            .zip(&gt)
            .map(|(e, g)| {
                if adds {
                    inner.adds(g, e)
                } else {
                    gpsym::metric::add(inner.points(), g, e)
                }
            })
            .collect()
    });
    Ok(Array1::from(d).into_pyarray(py))
}

/// MSSD of each (est, gt) pair on the indexed points, over the analysis's symmetries (BOP
/// `get_symmetry_transformations`, continuous axes in `max_sym_disc_step` radian steps).
#[pyfunction]
#[pyo3(signature = (analysis, index, r_est, t_est, r_gt, t_gt, max_sym_disc_step=0.01))]
#[allow(clippy::too_many_arguments)]
fn mssd<'py>(
    py: Python<'py>,
    analysis: PyRef<'py, Analysis>,
    index: PyRef<'py, ModelIndex>,
    r_est: PyReadonlyArray3<'py, f64>,
    t_est: PyReadonlyArray2<'py, f64>,
    r_gt: PyReadonlyArray3<'py, f64>,
    t_gt: PyReadonlyArray2<'py, f64>,
    max_sym_disc_step: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (est, gt) = pose_pairs((&r_est, &t_est, &r_gt, &t_gt))?;
    let an = Arc::clone(&analysis.inner);
    let idx = Arc::clone(&index.inner);
    let d: Vec<f64> = py.detach(move || {
        use rayon::prelude::*;
        let syms = model_unit_symmetries(&an, max_sym_disc_step);
        est.par_iter()
            .zip(&gt)
            .map(|(e, g)| gpsym::metric::mssd(idx.points(), &syms, g, e))
            .collect()
    });
    Ok(Array1::from(d).into_pyarray(py))
}

/// The report's BOP symmetries (translations in mm) as isometries in the model unit.
fn model_unit_symmetries(an: &Analysed, step_rad: f64) -> Vec<Isometry3<f64>> {
    let per_mm = 1.0 / an.report.unit.to_mm();
    let discrete: Vec<[f64; 16]> = an
        .report
        .bop
        .symmetries_discrete
        .iter()
        .map(|m| {
            let mut m = *m;
            for k in [3, 7, 11] {
                m[k] *= per_mm;
            }
            m
        })
        .collect();
    let continuous: Vec<(Vector3<f64>, Vector3<f64>)> = an
        .report
        .bop
        .symmetries_continuous
        .iter()
        .map(|c| (Vector3::from(c.axis), Vector3::from(c.offset) * per_mm))
        .collect();
    gpsym::metric::bop_symmetry_transforms(&discrete, &continuous, step_rad)
}

/// The CLI's inputs: every mesh file under `paths` (directories searched recursively), sorted,
/// without duplicates.
fn collect_inputs(paths: &[PathBuf]) -> gpsym::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in paths {
        files.extend(gpsym::mesh::find_meshes(p)?);
    }
    files.sort();
    files.dedup();
    Ok(files)
}

/// The mesh files the CLI would analyse for `paths`, sorted.
#[pyfunction]
fn find_meshes(paths: Vec<PathBuf>) -> PyResult<Vec<String>> {
    let files = collect_inputs(&paths).map_err(py_err)?;
    Ok(files.iter().map(|p| p.display().to_string()).collect())
}

/// The BOP models_info.json of the meshes under `paths` (analysed in parallel) as JSON text.
#[pyfunction]
#[pyo3(signature = (paths, unit=None, seed=7))]
fn models_info_json(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    unit: Option<&str>,
    seed: u64,
) -> PyResult<String> {
    let opts = report_options(unit, "paper", None, seed, false)?;
    let info = py
        .detach(move || {
            use rayon::prelude::*;
            let files = collect_inputs(&paths)?;
            let reports = files
                .par_iter()
                .map(|p| analyze_file(p, &opts).map(|a| (a.report, a.mesh.bounding_box())))
                .collect::<gpsym::Result<Vec<_>>>()?;
            ModelsInfo::from_reports(&reports)
        })
        .map_err(py_err)?;
    Ok(info.to_json())
}

/// The gpsym extension module.
#[pymodule]
fn _gpsym(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Analysis>()?;
    m.add_class::<ModelIndex>()?;
    m.add_function(wrap_pyfunction!(gp_distance, m)?)?;
    m.add_function(wrap_pyfunction!(point_distance, m)?)?;
    m.add_function(wrap_pyfunction!(mssd, m)?)?;
    m.add_function(wrap_pyfunction!(models_info_json, m)?)?;
    m.add_function(wrap_pyfunction!(find_meshes, m)?)?;
    m.add("GpsymError", py.get_type::<GpsymError>())?;
    m.add("MeshError", py.get_type::<MeshError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("WriteError", py.get_type::<WriteError>())?;
    m.add("InvalidOptionError", py.get_type::<InvalidOptionError>())?;
    m.add("AnalysisError", py.get_type::<AnalysisError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
