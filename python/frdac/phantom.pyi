"""The in-silico aorta phantom and its respiratory deformation (docs/phantom.md)."""
from typing import Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Deformation", "generate"]

@overload
def generate(
    triangles: int = 122806, seed: int = 0, labels: Literal[False] = False
) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """(V, F): vertices (N,3) float64 [m], faces (M,3) int32."""

@overload
def generate(
    triangles: int, seed: int, labels: Literal[True]
) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.uint8]]:
    """(V, F, labels): vertices (N,3) float64 [m], faces (M,3) int32, labels (N,) uint8."""

@overload
def generate(
    triangles: int = 122806, seed: int = 0, *, labels: Literal[True]
) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.uint8]]:
    """(V, F, labels): vertices (N,3) float64 [m], faces (M,3) int32, labels (N,) uint8."""

@overload
def generate(
    triangles: int = 122806, seed: int = 0, labels: bool = False
) -> (
    tuple[NDArray[np.float64], NDArray[np.int32]]
    | tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.uint8]]
):
    """(V, F) or, with labels, (V, F, labels): (N,3) float64 [m], (M,3) int32, (N,) uint8."""

class Deformation:
    """The respiratory deformation of a rest mesh (V (N,3), F (M,3)): vertices_at(t) -> (N,3)."""

    def __init__(
        self,
        V: ArrayLike,
        F: ArrayLike,
        labels: ArrayLike | None = None,
        level: str = "slow",
        seed: int = 0,
        amplitude: float = -1.0,
        frequency: float = -1.0,
        profile: str = "sine",
        phase: float = 0.0,
    ) -> None:
        """V (N,3) [m], F (M,3) integer, labels (N,) uint8 or None; level static|slow|fast|..."""

    def vertices_at(self, t: float) -> NDArray[np.float64]:
        """Vertex positions [m] at time t [s], (N,3) float64, the rest mesh's order."""

    def level_at(self, t: float) -> str:
        """The level active at t [s] (differs only for mixed)."""

    def scale_at(self, t: float) -> float:
        """The displacement scale c(t) in [0, 1]."""

    @property
    def amplitude(self) -> float:
        """The amplitude A [m] in use."""

    @property
    def weights(self) -> NDArray[np.float64]:
        """Per-vertex displacement weights, (N,) float64."""
