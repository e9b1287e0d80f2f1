"""AC generation: FPFH, the TEASER-style robust solve with scale, affine refinement, tracking."""
from typing import Any

from numpy.typing import ArrayLike

__all__ = ["register", "Tracker"]

def register(
    source: ArrayLike,
    target: ArrayLike,
    scale: bool = True,
    affine: bool = False,
    *,
    correspondences: bool = False,
    source_normals: ArrayLike | None = None,
    voxel: float = 0.0,
    length_scale: float = 0.0,
    normal_radius: float = 0.0,
    fpfh_radius: float = 0.0,
    noise_bound: float = 0.0,
    scale_min: float = 0.1,
    scale_max: float = 10.0,
    model_views: int = 26,
    viewpoint: ArrayLike = (0.0, 0.0, 0.0),
    seed: int = 1,
) -> dict[str, Any]:
    """Registers source (N,3) to target (K,3) [m], normals (N,3), viewpoint (3,); a result dict."""

class Tracker:
    """Keeps a model (N,3) registered to a stream of camera clouds (K,3)."""

    def __init__(
        self,
        model: ArrayLike,
        normals: ArrayLike | None = None,
        reuse_correspondences: bool = True,
        affine: bool = True,
        noise_bound: float = 0.0,
    ) -> None:
        """model (N,3) float64 [m] with optional normals (N,3); noise_bound [m] 0 = the study's."""

    def update(self, points: ArrayLike) -> dict[str, Any]:
        """Registers one camera cloud (K,3) [m]; a dict with status, T_camera_model (4,4), ..."""

    def reset(self) -> None:
        """Forgets the model pose (the next update runs the global round)."""

    def request_reextraction(self) -> None:
        """Forces feature re-extraction on the next update."""

    @property
    def model_features_ms(self) -> float:
        """Time spent on the model's FPFH [ms]."""

    @property
    def num_model_features(self) -> int:
        """Number of model FPFH features."""
