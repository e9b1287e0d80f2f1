"""Mesh and point-cloud files (PLY, STL, OBJ; PLY, PCD), converted to metres."""
from ._core import io as _m

__all__ = [name for name in dir(_m) if not name.startswith("_")]
globals().update({name: getattr(_m, name) for name in __all__})
