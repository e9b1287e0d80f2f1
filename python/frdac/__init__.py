"""frdac: forbidden-region dynamic active constraints for robot-assisted surgery.

The Python API over the C++ library (docs/python.md). Arrays are NumPy: vertices and points
float64 (N, 3) in metres, faces int32 (M, 3). Submodules, in the order of the data flow:

- ``frdac.io``: mesh and cloud files (PLY, STL, OBJ, PCD), units;
- ``frdac.phantom``: the aorta phantom and its respiratory deformation;
- ``frdac.registration``: ``register`` (one registration) and ``Tracker`` (a stream);
- ``frdac.proximity``: the DIBS ``Model`` and the capsule query;
- ``frdac.control``: the dissipative controller and the virtual surgeon;
- ``frdac.study``: run the in-silico study and get its summary.

Errors are Python exceptions carrying the C++ message: ValueError for bad input (a NaN, a wrong
shape, an invalid parameter), OSError for files.
"""
from . import _core
from . import io, phantom, registration, proximity, control, study

__version__ = _core.__version__
__all__ = ["io", "phantom", "registration", "proximity", "control", "study", "__version__"]
