"""frdac: forbidden-region dynamic active constraints (typed interface; see __init__.py)."""
from . import control as control
from . import io as io
from . import phantom as phantom
from . import proximity as proximity
from . import registration as registration
from . import study as study

__version__: str
__all__ = ["io", "phantom", "registration", "proximity", "control", "study", "__version__"]
