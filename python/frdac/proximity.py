"""DIBS: the tool capsule against the deforming tissue mesh (docs/proximity.md)."""
from ._core import proximity as _m

__all__ = [name for name in dir(_m) if not name.startswith("_")]
globals().update({name: getattr(_m, name) for name in __all__})
