"""gpsym: rotational symmetry, grouped primitives and symmetry-aware pose distances for 6D pose
estimation (ES6D, CVPR 2022), from Python.

Entry points:

- :func:`analyze` / :func:`analyze_arrays` -> the report dict (the CLI's ``--json`` schema,
  docs/report-schema.md); :class:`Analysis` for typed access (category, symmetries, rotation
  group (N, 3, 3), GP groups, BOP entry);
- distances, batched, BOP conventions (R (N, 3, 3) or (3, 3), t (N, 3) or (3,), model unit):
  :func:`agpd`, :func:`mgpd`, :func:`amgpd`, :func:`add`, :func:`adds`, :func:`mssd`, with a
  reusable :class:`ModelIndex` for the point-based ones;
- :func:`validate` -> the validation report dict; :func:`models_info` -> BOP models_info dict;
- exceptions :class:`GpsymError` and its subclasses :class:`MeshError`, :class:`FileError`,
  :class:`WriteError`, :class:`InvalidOptionError`, :class:`AnalysisError`;
- :mod:`gpsym.torch`: ``AMGPDLoss``, a differentiable PyTorch A(M)GPD (torch optional).

The Rust work runs with the GIL released, so threads (or Ray workers) run analyses in parallel.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _gpsym
from ._gpsym import (
    AnalysisError,
    FileError,
    GpsymError,
    InvalidOptionError,
    MeshError,
    WriteError,
)

__version__ = _gpsym.__version__

__all__ = [
    "Analysis",
    "ModelIndex",
    "analyze",
    "analyze_arrays",
    "agpd",
    "mgpd",
    "amgpd",
    "add",
    "adds",
    "mssd",
    "validate",
    "models_info",
    "find_meshes",
    "GpsymError",
    "MeshError",
    "FileError",
    "WriteError",
    "InvalidOptionError",
    "AnalysisError",
]

PathLike = Union[str, "os.PathLike[str]"]


class Analysis:
    """One analysed mesh: the report plus typed access to its parts.

    Build it with :meth:`from_file` or :meth:`from_arrays`; :meth:`to_dict` is the CLI's
    ``--json`` report.
    """

    __slots__ = ("_inner", "_report")

    def __init__(self, inner: "_gpsym.Analysis") -> None:
        self._inner = inner
        self._report: Dict[str, Any] = json.loads(inner.to_json())

    @classmethod
    def from_file(
        cls,
        path: PathLike,
        *,
        unit: Optional[str] = None,
        gp_style: str = "paper",
        gp_radius: Optional[float] = None,
        seed: int = 7,
        certify: Optional[bool] = None,
        certify_samples: int = 100_000,
        explain: bool = False,
    ) -> "Analysis":
        """Loads and analyses a .ply / .obj / .pcd file. ``unit`` is the CLI's ``--unit``: "mm",
        "cm", "m", "in" or millimetres per unit as a string ("25.4"); None guesses it from the
        size. ``certify`` (None: on for the paper style, as in the CLI) validates the emitted
        loss over ``certify_samples`` rotations and puts the certificate in the report.
        ``explain`` adds ``symmetry_evidence`` and ``near_symmetries`` (``gpsym analyze
        --explain``: every criterion's value, bound and margin)."""
        return cls(
            _gpsym.Analysis.from_file(
                os.fspath(path), unit, gp_style, gp_radius, seed, certify, certify_samples, explain
            )
        )

    @classmethod
    def from_arrays(
        cls,
        vertices: Any,
        faces: Any = None,
        *,
        unit: Optional[str] = None,
        source: str = "<array>",
        gp_style: str = "paper",
        gp_radius: Optional[float] = None,
        seed: int = 7,
        certify: Optional[bool] = None,
        certify_samples: int = 100_000,
        explain: bool = False,
    ) -> "Analysis":
        """Analyses a mesh given as arrays: vertices (n, 3), faces (m, 3) vertex indices, or None
        for a point cloud; the options are those of :meth:`from_file`."""
        v = np.ascontiguousarray(vertices, dtype=np.float64)
        f = (
            np.zeros((0, 3), dtype=np.int64)
            if faces is None
            else np.ascontiguousarray(faces, dtype=np.int64)
        )
        if v.ndim != 2 or f.ndim != 2:
            raise InvalidOptionError(
                f"{source}: vertices must be (n, 3) and faces (m, 3); got {v.shape} and {f.shape}"
            )
        return cls(
            _gpsym.Analysis.from_arrays(
                v, f, source, unit, gp_style, gp_radius, seed, certify, certify_samples, explain
            )
        )

    def to_dict(self) -> Dict[str, Any]:
        """The report (docs/report-schema.md), a fresh copy."""
        return json.loads(json.dumps(self._report))

    @property
    def source(self) -> str:
        """The input file (or the ``source`` label of arrays)."""
        return self._report["source"]

    @property
    def category(self) -> int:
        """The paper's category 0-5 (0 = asymmetric)."""
        return int(self._report["category"])

    @property
    def category_name(self) -> str:
        """The category's name."""
        return self._report["category_name"]

    @property
    def unit(self) -> str:
        """"mm" or "m": the unit of every length (the BOP entry is always mm)."""
        return self._report["unit"]

    @property
    def diameter(self) -> float:
        """Largest vertex distance (model unit)."""
        return float(self._report["diameter"])

    @property
    def symmetries(self) -> List[Dict[str, Any]]:
        """One dict per axis line: axis, point, order (None = truly continuous), continuous,
        residual."""
        return [dict(s) for s in self._report["symmetries"]]

    @property
    def rotation_group(self) -> np.ndarray:
        """The finite rotation group about :attr:`rotation_center`, identity first, (N, 3, 3)."""
        return self._inner.rotation_group()

    @property
    def rotation_center(self) -> np.ndarray:
        """The rotation centre (3,), model frame and unit."""
        return self._inner.rotation_center()

    @property
    def gp_metric(self) -> str:
        """"AGPD" or "MGPD": the distance the grouped primitives are meant for."""
        return self._report["gp"]["metric"]

    @property
    def gp_groups(self) -> List[np.ndarray]:
        """The grouped primitives: one (k, 3) array per group, group 0 the centroid."""
        return self._inner.gp_groups()

    @property
    def bop(self) -> Dict[str, Any]:
        """This object's BOP models_info.json entry (mm): diameter, bounding box, symmetries."""
        return json.loads(self._inner.bop_entry_json())

    def surface_points(self, n: int = 1000, seed: int = 0xADD5) -> np.ndarray:
        """``n`` area-weighted surface samples (n, 3), deterministic for a seed."""
        return self._inner.surface_points(n, seed)

    def model_index(self, n: int = 1000, seed: int = 0xADD5) -> "ModelIndex":
        """A :class:`ModelIndex` over ``n`` surface samples, for :func:`add`, :func:`adds`,
        :func:`mssd`."""
        return ModelIndex(self.surface_points(n, seed))

    def __repr__(self) -> str:
        return (
            f"Analysis(source={self.source!r}, category={self.category}, "
            f"gp_metric={self.gp_metric!r})"
        )


class ModelIndex:
    """Model points (n, 3) with their k-d tree, built once and reused for many poses by
    :func:`add`, :func:`adds` and :func:`mssd`."""

    __slots__ = ("_inner",)

    def __init__(self, points: Any) -> None:
        p = np.ascontiguousarray(points, dtype=np.float64)
        if p.ndim != 2:
            raise InvalidOptionError(f"model points must be (n, 3); got {p.shape}")
        self._inner = _gpsym.ModelIndex(p)

    @property
    def points(self) -> np.ndarray:
        """The indexed points (n, 3)."""
        return self._inner.points

    def __len__(self) -> int:
        return len(self._inner)


def _poses(R_est: Any, t_est: Any, R_gt: Any, t_gt: Any):
    """Broadcasts (3, 3) / (N, 3, 3) rotations and (3,) / (N, 3) translations to N pairs."""
    arrs = []
    for name, a, tail in (
        ("R_est", R_est, (3, 3)),
        ("t_est", t_est, (3,)),
        ("R_gt", R_gt, (3, 3)),
        ("t_gt", t_gt, (3,)),
    ):
        x = np.asarray(a, dtype=np.float64)
        if x.shape == tail:
            x = x[None]
        if x.ndim != len(tail) + 1 or x.shape[1:] != tail:
            raise InvalidOptionError(
                f"{name} must have shape {tail} or (N, {', '.join(map(str, tail))}); got {x.shape}"
            )
        arrs.append(x)
    n = max(x.shape[0] for x in arrs)
    out = []
    for name, x in zip(("R_est", "t_est", "R_gt", "t_gt"), arrs):
        if x.shape[0] not in (1, n):
            raise InvalidOptionError(f"{name} has {x.shape[0]} poses, the others {n}")
        out.append(np.ascontiguousarray(np.broadcast_to(x, (n,) + x.shape[1:])))
    return out


def _gp_distance(kind: str, gp: Analysis, R_est, t_est, R_gt, t_gt) -> np.ndarray:
    if not isinstance(gp, Analysis):
        raise TypeError(f"{kind}: the first argument must be a gpsym.Analysis, not {type(gp)}")
    return _gpsym.gp_distance(gp._inner, kind, *_poses(R_est, t_est, R_gt, t_gt))


def agpd(gp: Analysis, R_est, t_est, R_gt, t_gt) -> np.ndarray:
    """AGPD (paper Eq. 4) on ``gp``'s grouped primitives for N poses; (N,) in the model unit."""
    return _gp_distance("agpd", gp, R_est, t_est, R_gt, t_gt)


def mgpd(gp: Analysis, R_est, t_est, R_gt, t_gt) -> np.ndarray:
    """MGPD (paper Eq. 5) on ``gp``'s grouped primitives for N poses; (N,) in the model unit."""
    return _gp_distance("mgpd", gp, R_est, t_est, R_gt, t_gt)


def amgpd(gp: Analysis, R_est, t_est, R_gt, t_gt) -> np.ndarray:
    """The object's own A(M)GPD (MGPD for category 2, AGPD otherwise) for N poses."""
    return _gp_distance("amgpd", gp, R_est, t_est, R_gt, t_gt)


def _index(model: Any) -> ModelIndex:
    if isinstance(model, ModelIndex):
        return model
    if isinstance(model, Analysis):
        return model.model_index()
    return ModelIndex(model)


def add(model: Any, R_est, t_est, R_gt, t_gt) -> np.ndarray:
    """ADD (BOP ``add``) for N poses. ``model`` is a :class:`ModelIndex`, an (n, 3) point array
    or an :class:`Analysis` (1000 surface samples)."""
    return _gpsym.point_distance(_index(model)._inner, "add", *_poses(R_est, t_est, R_gt, t_gt))


def adds(model: Any, R_est, t_est, R_gt, t_gt) -> np.ndarray:
    """ADD-S (BOP ``adi``: GT -> estimate) for N poses; pass a :class:`ModelIndex` to reuse the
    k-d tree across calls."""
    return _gpsym.point_distance(_index(model)._inner, "adds", *_poses(R_est, t_est, R_gt, t_gt))


def mssd(
    analysis: Analysis,
    R_est,
    t_est,
    R_gt,
    t_gt,
    *,
    index: Optional[ModelIndex] = None,
    max_sym_disc_step: float = 0.01,
) -> np.ndarray:
    """MSSD (BOP ``mssd``) over the analysis's symmetries, on ``index`` (default: 1000 surface
    samples of the analysis); continuous axes are discretised in ``max_sym_disc_step`` rad."""
    if not isinstance(analysis, Analysis):
        raise TypeError(f"mssd: the first argument must be a gpsym.Analysis, not {type(analysis)}")
    idx = index if index is not None else analysis.model_index()
    return _gpsym.mssd(
        analysis._inner, idx._inner, *_poses(R_est, t_est, R_gt, t_gt), max_sym_disc_step
    )


def analyze(
    path: PathLike,
    *,
    unit: Optional[str] = None,
    gp_style: str = "paper",
    gp_radius: Optional[float] = None,
    seed: int = 7,
    certify: Optional[bool] = None,
    certify_samples: int = 100_000,
    explain: bool = False,
) -> Dict[str, Any]:
    """The report of one mesh file as a dict, exactly the CLI's ``gpsym analyze --json`` (its
    certificate included; options as :meth:`Analysis.from_file`)."""
    return Analysis.from_file(
        path,
        unit=unit,
        gp_style=gp_style,
        gp_radius=gp_radius,
        seed=seed,
        certify=certify,
        certify_samples=certify_samples,
        explain=explain,
    ).to_dict()


def analyze_arrays(
    vertices: Any,
    faces: Any = None,
    *,
    unit: Optional[str] = None,
    source: str = "<array>",
    gp_style: str = "paper",
    gp_radius: Optional[float] = None,
    seed: int = 7,
    certify: Optional[bool] = None,
    certify_samples: int = 100_000,
    explain: bool = False,
) -> Dict[str, Any]:
    """The report of a mesh given as arrays (faces None = a point cloud) as a dict."""
    return Analysis.from_arrays(
        vertices,
        faces,
        unit=unit,
        source=source,
        gp_style=gp_style,
        gp_radius=gp_radius,
        seed=seed,
        certify=certify,
        certify_samples=certify_samples,
        explain=explain,
    ).to_dict()


def validate(
    path_or_analysis: Union[PathLike, Analysis],
    *,
    metric: str = "amgpd",
    samples: int = 100_000,
    neighbours: int = 12,
    allow_coarse: bool = False,
) -> Dict[str, Any]:
    """The validation report (``gpsym validate --json``, one object) of a loss over SO(3):
    metric "amgpd", "agpd", "gsd", "adds" or "add", or "certified" (the loss the certificate
    names: the object's A(M)GPD when its landscape has only correct minima, else GSD; the report
    carries the certificate). A sample count too coarse for the object's
    symmetries raises :class:`InvalidOptionError`, as the CLI refuses it, unless
    ``allow_coarse``."""
    a = (
        path_or_analysis
        if isinstance(path_or_analysis, Analysis)
        else Analysis.from_file(path_or_analysis)
    )
    return json.loads(a._inner.validate_json(metric, samples, neighbours, allow_coarse))


def models_info(paths: Union[PathLike, Sequence[PathLike]], *, unit: Optional[str] = None) -> Dict[str, Any]:
    """The BOP models_info.json (object id string -> entry, mm) of mesh files and directories,
    as ``gpsym analyze PATHS --models-info`` writes it: ids from ``obj_NNNNNN`` names, else
    1-based positions in the sorted inputs."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return json.loads(_gpsym.models_info_json([os.fspath(p) for p in paths], unit))


def find_meshes(paths: Union[PathLike, Sequence[PathLike]]) -> List[str]:
    """The mesh files (.ply, .obj, .pcd) the CLI would analyse for ``paths``: directories
    searched recursively, sorted, no duplicates."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return _gpsym.find_meshes([os.fspath(p) for p in paths])
