"""Mesh and point-cloud files (PLY, STL, OBJ; PLY, PCD), converted to metres."""
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["metres_per", "read_cloud", "read_mesh", "write_cloud", "write_mesh"]

def read_mesh(path: str, units: str = "m") -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """(V, F): vertices (N,3) float64 [m], faces (M,3) int32; `units` 'm' or 'mm'."""

def write_mesh(path: str, V: ArrayLike, F: ArrayLike, binary: bool = True, units: str = "m") -> None:
    """Writes V (N,3) [m] and F (M,3) integer atomically (.ply/.stl/.obj), in `units`."""

def read_cloud(path: str, units: str = "m") -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """(P, N): points (K,3) float64 [m] and normals (K,3) float64, or None (.ply/.pcd)."""

def write_cloud(
    path: str, P: ArrayLike, normals: ArrayLike | None = None, binary: bool = True, units: str = "m"
) -> None:
    """Writes points P (K,3) [m], with normals (K,3) when given, atomically (.ply/.pcd)."""

def metres_per(units: str) -> float:
    """Metres per file unit: 'm' -> 1.0, 'mm' -> 0.001."""
