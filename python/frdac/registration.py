"""AC generation: FPFH, the TEASER-style robust solve with scale, affine refinement, tracking.

``register`` runs one registration (the study tracker's first round, docs/registration.md) and
returns one dict; ``Tracker`` follows a stream of clouds with the correspondences reused.
"""
import json as _json

import numpy as _np

from ._core import registration as _m

Tracker = _m.Tracker

__all__ = ["register", "Tracker"]


def register(source, target, scale=True, affine=False, *, correspondences=False, source_normals=None,
             voxel=0.0, length_scale=0.0, normal_radius=0.0, fpfh_radius=0.0, noise_bound=0.0,
             scale_min=0.1, scale_max=10.0, model_views=26, viewpoint=(0.0, 0.0, 0.0), seed=1):
    """Registers ``source`` (N,3) to ``target`` (K,3), both float64 metres.

    The source plays the model's role (the whole surface), the target the camera's (a partial view
    seen from ``viewpoint``, in the target frame). ``scale`` estimates the scale within
    [scale_min, scale_max]; ``affine`` adds the guarded 12-dof refinement. ``voxel`` [m] grid-
    downsamples both sides (0 = none). ``length_scale`` [m] scales every length of the study's
    tracker (0 = the study's, a 6 mm grid: normals 0.02, FPFH 0.06, bound 0.004, for a tissue
    scene of ~0.1 m); radii and ``noise_bound`` [m] given explicitly override it.
    ``correspondences``: source[i] corresponds to target[i] (TEASER++'s convention) and only the
    robust solver runs. ``model_views`` 26 = source features per virtual view, 0 = on the whole cloud.

    Returns a dict: ``ok``, ``status``, ``reason``, ``T_target_source`` (4x4 list),
    ``scale``, ``rotation_quat_wxyz``, ``translation_m``, ``correspondences``, ``inliers``,
    ``fitness`` (share of source points within the noise bound of the target after alignment),
    ``rmse_m``, ``timing_ms`` {normals, fpfh, matching, solve, refine, total} and ``parameters``.
    A failure (too few points, no consensus, a degenerate cloud) is ``ok: False`` with the
    reason; bad arrays or parameters raise ValueError.
    """
    out = _m._register_json(source, target, source_normals, bool(scale), bool(affine), bool(correspondences),
                            float(voxel), float(length_scale), float(normal_radius), float(fpfh_radius),
                            float(noise_bound), float(scale_min), float(scale_max), int(model_views),
                            _np.asarray(viewpoint, dtype=float), int(seed))
    return _json.loads(out)
