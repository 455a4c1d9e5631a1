"""autodt: automatic unpaired shape deformation transfer (Gao et al. 2018, VC-GAN).

The native library through its pybind11 module `_autodt`, plus a few conveniences in pure Python.
Arrays travel as buffers (array.array('f'), memoryview, NumPy arrays): Blender's Python has no NumPy.

    import array, autodt
    src = autodt.ShapeSet([array.array('f', coords0), ...], array.array('i', faces))
    autodt.train(src, tgt, "model", {"preset": "fast", "seed": 1}, progress=print)
    model = autodt.TransferModel.load("model")
    frames_on_target = model.transfer([array.array('f', frame0), ...])

Errors of the library arrive as autodt.Error (UsageError for bad arguments, Cancelled for a cancelled
call) with the library's one-line message.
"""

from ._autodt import *  # noqa: F401,F403  (the native API)
from ._autodt import CancelToken, Cancelled, Error, ShapeSet, UsageError  # noqa: F401

__all__ = [name for name in dir() if not name.startswith("_")]

#: Presets training understands (TrainOptions.preset).
PRESETS = ("fast", "paper", "tiny")

