"""autodt: automatic unpaired shape deformation transfer (Gao et al. 2018, VC-GAN).

The native library through its pybind11 module `_autodt`, plus a few conveniences in pure Python.
Arrays travel as buffers (array.array('f'), memoryview, NumPy arrays): Blender's Python has no NumPy.

    import array, autodt
    src = autodt.ShapeSet([array.array('f', coords0), ...], array.array('i', faces))
    autodt.train(src, tgt, "model", {"preset": "fast", "seed": 1}, progress=print)
    model = autodt.TransferModel.load("model")
    frames_on_target = model.transfer([array.array('f', frame0), ...])

Errors of the library arrive as autodt.Error (UsageError for bad arguments, Cancelled for a cancelled
call) with the library's one-line message; out of memory as MemoryError ("out of memory while ...").
"""

import os as _os
import resource as _resource

# Under an address-space limit (ulimit -v), OpenBLAS (OpenMP build) maps a 128 MB buffer per thread
# when it loads and retries forever when a map fails: it gets one thread whatever was set (it sizes
# its buffers by OMP_NUM_THREADS too), set before the native module loads it (an OpenBLAS that NumPy
# loaded earlier keeps its own setting). The calls still take their own thread counts.
if _resource.getrlimit(_resource.RLIMIT_AS)[0] != _resource.RLIM_INFINITY:
    _os.environ["OPENBLAS_NUM_THREADS"] = "1"
    _os.environ["OMP_NUM_THREADS"] = "1"

from ._autodt import *  # noqa: F401,F403,E402  (the native API)
from ._autodt import CancelToken, Cancelled, Error, ShapeSet, UsageError  # noqa: F401,E402

__all__ = [name for name in dir() if not name.startswith("_")]

#: Presets training understands (TrainOptions.preset).
PRESETS = ("fast", "paper", "tiny")

