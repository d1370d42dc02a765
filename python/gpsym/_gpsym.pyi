"""Type stubs of the Rust extension ``gpsym._gpsym`` (use the ``gpsym`` package API instead)."""

from typing import List, Optional

import numpy as np
import numpy.typing as npt

__version__: str

class GpsymError(Exception): ...
class MeshError(GpsymError): ...
class FileError(GpsymError): ...
class WriteError(GpsymError): ...
class InvalidOptionError(GpsymError): ...
class AnalysisError(GpsymError): ...

class Analysis:
    @staticmethod
    def from_file(
        path: str,
        unit: Optional[str] = None,
        gp_style: str = "paper",
        gp_radius: Optional[float] = None,
        seed: int = 7,
        certify: Optional[bool] = None,
        certify_samples: int = 100000,
        explain: bool = False,
    ) -> "Analysis": ...
    @staticmethod
    def from_arrays(
        vertices: npt.NDArray[np.float64],
        faces: npt.NDArray[np.int64],
        source: str,
        unit: Optional[str] = None,
        gp_style: str = "paper",
        gp_radius: Optional[float] = None,
        seed: int = 7,
        certify: Optional[bool] = None,
        certify_samples: int = 100000,
        explain: bool = False,
    ) -> "Analysis": ...
    def to_json(self) -> str: ...
    def bop_entry_json(self) -> str: ...
    def rotation_group(self) -> npt.NDArray[np.float64]: ...
    def rotation_center(self) -> npt.NDArray[np.float64]: ...
    def gp_groups(self) -> List[npt.NDArray[np.float64]]: ...
    def surface_points(self, n: int = 1000, seed: int = 0xADD5) -> npt.NDArray[np.float64]: ...
    def validate_json(
        self, metric: str = "amgpd", samples: int = 100000, neighbours: int = 12, allow_coarse: bool = False
    ) -> str: ...

class ModelIndex:
    def __init__(self, points: npt.NDArray[np.float64]) -> None: ...
    @property
    def points(self) -> npt.NDArray[np.float64]: ...
    def __len__(self) -> int: ...

def gp_distance(
    analysis: Analysis,
    kind: str,
    r_est: npt.NDArray[np.float64],
    t_est: npt.NDArray[np.float64],
    r_gt: npt.NDArray[np.float64],
    t_gt: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]: ...
def point_distance(
    index: ModelIndex,
    kind: str,
    r_est: npt.NDArray[np.float64],
    t_est: npt.NDArray[np.float64],
    r_gt: npt.NDArray[np.float64],
    t_gt: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]: ...
def mssd(
    analysis: Analysis,
    index: ModelIndex,
    r_est: npt.NDArray[np.float64],
    t_est: npt.NDArray[np.float64],
    r_gt: npt.NDArray[np.float64],
    t_gt: npt.NDArray[np.float64],
    max_sym_disc_step: float = 0.01,
) -> npt.NDArray[np.float64]: ...
def models_info_json(paths: List[str], unit: Optional[str] = None, seed: int = 7) -> str: ...
def find_meshes(paths: List[str]) -> List[str]: ...
