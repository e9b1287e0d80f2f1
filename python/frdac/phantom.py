"""The in-silico aorta phantom and its respiratory deformation (docs/phantom.md)."""
from ._core import phantom as _m

__all__ = [name for name in dir(_m) if not name.startswith("_")]
globals().update({name: getattr(_m, name) for name in __all__})
