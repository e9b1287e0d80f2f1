"""DIBS: the tool capsule against the deforming tissue mesh (docs/proximity.md)."""
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Model", "QueryResult", "brute_force"]

class QueryResult:
    """One capsule query's answer (lengths in metres, the model's frame)."""

    @property
    def status(self) -> str:
        """ok | none_in_range | empty_model | invalid_input."""

    @property
    def d_min(self) -> float:
        """Clearance from the capsule surface to the mesh [m] (< 0: overlap)."""

    @property
    def d_axis(self) -> float:
        """Distance from the capsule axis to the mesh [m]."""

    @property
    def point_tool(self) -> NDArray[np.float64]:
        """Closest point on the capsule surface, (3,) float64."""

    @property
    def point_tissue(self) -> NDArray[np.float64]:
        """Closest point on the mesh, (3,) float64."""

    @property
    def point_axis(self) -> NDArray[np.float64]:
        """Closest point on the capsule axis, (3,) float64."""

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit vector tool -> tissue, (3,) float64."""

    @property
    def barycentric(self) -> NDArray[np.float64]:
        """Barycentric coordinates of point_tissue on `triangle`, (3,) float64."""

    @property
    def triangle(self) -> int:
        """Index of the closest triangle (-1 when none)."""

    @property
    def segment_param(self) -> float:
        """t in [0, 1]: point_axis = p0 + t (p1 - p0)."""

    @property
    def flags(self) -> int:
        """QueryFlag bits (docs/proximity.md)."""

    @property
    def snapshot_version(self) -> int:
        """Model version the query read."""

    @property
    def nodes_visited(self) -> int:
        """Hierarchy nodes visited."""

    @property
    def exact_tests(self) -> int:
        """Exact segment-triangle evaluations."""

class Model:
    """A deforming tissue mesh prepared for DIBS queries: build once, update(V) per frame."""

    def __init__(self, V: ArrayLike, F: ArrayLike, mode: str = "certified") -> None:
        """V (N,3) float64 [m], F (M,3) integer; mode certified | implicit | refit."""

    def update(self, V: ArrayLike) -> dict[str, Any]:
        """New positions V (N,3) [m], same count and order; {version, max_kappa, ...}."""

    def update_pose(self, s: float, R: ArrayLike, t: ArrayLike) -> dict[str, Any]:
        """Publishes 'mesh = s R base + t': R (3,3) rotation, t (3,) [m]."""

    def rebuild(self) -> dict[str, Any]:
        """Rebuilds the hierarchy from the current base positions."""

    def query(self, p0: ArrayLike, p1: ArrayLike, radius: float, max_clearance: float = ...) -> QueryResult:
        """The capsule {segment [p0, p1] (3,) each, radius [m]} against the mesh (max_clearance inf)."""

    @overload
    def query_many(
        self,
        P0: ArrayLike,
        P1: ArrayLike,
        radius: ArrayLike,
        max_clearance: float = ...,
        return_points: Literal[False] = False,
    ) -> NDArray[np.float64]:
        """d_min (K,) float64 of K capsules P0, P1 (K,3), radius scalar or (K,)."""

    @overload
    def query_many(
        self, P0: ArrayLike, P1: ArrayLike, radius: ArrayLike, max_clearance: float, return_points: Literal[True]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(d_min (K,), point_tool (K,3), point_tissue (K,3)), float64."""

    @overload
    def query_many(
        self,
        P0: ArrayLike,
        P1: ArrayLike,
        radius: ArrayLike,
        max_clearance: float = ...,
        *,
        return_points: Literal[True],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(d_min (K,), point_tool (K,3), point_tissue (K,3)), float64."""

    @overload
    def query_many(
        self,
        P0: ArrayLike,
        P1: ArrayLike,
        radius: ArrayLike,
        max_clearance: float = ...,
        return_points: bool = False,
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """d_min (K,), or (d_min (K,), point_tool (K,3), point_tissue (K,3)) with return_points."""

    def reset_warm_start(self) -> None:
        """Forgets query()'s warm-start state."""

    @property
    def version(self) -> int:
        """Published model version."""

    @property
    def num_vertices(self) -> int:
        """N, the build mesh's vertex count."""

    @property
    def num_triangles(self) -> int:
        """M, the build mesh's triangle count."""

def brute_force(V: ArrayLike, F: ArrayLike, p0: ArrayLike, p1: ArrayLike, radius: float) -> QueryResult:
    """Reference exhaustive query: V (N,3) [m], F (M,3), capsule p0, p1 (3,), radius [m]."""
