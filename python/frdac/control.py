"""AC enforcement: the dissipative controller and the virtual surgeon (docs/control.md)."""
from ._core import control as _m

__all__ = [name for name in dir(_m) if not name.startswith("_")]
globals().update({name: getattr(_m, name) for name in __all__})
