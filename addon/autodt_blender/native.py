"""The one add-on module that imports the native library (the `autodt` package with its compiled
`_autodt` module). Everything else reaches native code through here, and a missing or mismatched
build becomes a NativeUnavailable whose message says how to fix it. Needs no bpy (the training worker
imports it too)."""

import glob
import importlib
import os
import sys

ADDON_DIR = os.path.dirname(os.path.abspath(__file__))
#: Where package-addon.sh puts the `autodt` package (with _autodt*.so) inside the add-on.
VENDORED_DIR = os.path.join(ADDON_DIR, "autodt")

FIX_COMMAND = "bash scripts/build.sh && bash scripts/install-addon.sh"


class NativeUnavailable(Exception):
    """The native module cannot be imported; str() is the message for the user, with the fix."""


_module = None
_failure = None


def _diagnose(error):
    tag = f"cpython-{sys.version_info[0]}{sys.version_info[1]}"
    built = sorted(os.path.basename(p) for p in glob.glob(os.path.join(VENDORED_DIR, "_autodt*.so")))
    python = f"Python {sys.version_info[0]}.{sys.version_info[1]}"
    if not os.path.isdir(VENDORED_DIR):
        return (f"the autodt native module is missing from the add-on ({VENDORED_DIR}); build and install it "
                f"with: {FIX_COMMAND}")
    if built and not any(tag in name for name in built):
        return (f"the autodt native module was built for another Python ({', '.join(built)}) but Blender runs "
                f"{python}; rebuild it for this Python with: bash scripts/build.sh "
                f"-DAUTODT_PYTHON_EXECUTABLE={_python_hint()} && bash scripts/install-addon.sh")
    if not built:
        return (f"the autodt native module (_autodt*.so) is missing from {VENDORED_DIR}; build and install it "
                f"with: {FIX_COMMAND}")
    return (f"the autodt native module in {VENDORED_DIR} failed to load ({error}); rebuild and reinstall it "
            f"with: {FIX_COMMAND}")


def _python_hint():
    return os.path.join(sys.base_prefix, "bin", f"python{sys.version_info[0]}.{sys.version_info[1]}")


def load():
    """The native `autodt` package; raises NativeUnavailable with the fix when it cannot be imported."""
    global _module, _failure
    if _module is not None:
        return _module
    if _failure is not None:
        raise NativeUnavailable(_failure)
    try:
        _module = importlib.import_module(__package__ + ".autodt")
    except ImportError as error:
        _failure = _diagnose(error)
        raise NativeUnavailable(_failure) from None
    return _module


def problem():
    """The message explaining why the native module is unavailable, or "" when it loads."""
    try:
        load()
        return ""
    except NativeUnavailable as error:
        return str(error)


def errors():
    """The exception classes native calls raise with a message meant for the user."""
    return (load().Error,)


def shape_set(data, min_shapes=2):
    """A native ShapeSet of a core.shapes.ShapeData."""
    return load().ShapeSet(data.shapes, data.faces, names=data.names, min_shapes=min_shapes)


def cancel_token():
    return load().CancelToken()


def preset_options(preset):
    return load().preset_options(preset)


def resolve_options(options):
    """The whole training configuration for `options` ({"preset", "seed", "threads", KEY: value}): every
    key resolved from the preset and the overrides, typed and range-checked (autodt.resolve_options).
    This is the one place the add-on resolves a configuration; the result goes unchanged to the cache
    key and the worker. Raises the module's UsageError naming the key and its allowed range."""
    return load().resolve_options(dict(options))


def parameters():
    """The parameter table: [{key, meaning, type, min, max, allowed, fast, paper, tiny}]."""
    return list(load().parameters())


def train(source, target, model_dir, options, progress=None, cancel=None, resume=True):
    """Trains ShapeData `source` -> `target` into model_dir (blocking; GIL released while training)."""
    m = load()
    return m.train(shape_set(source), shape_set(target), model_dir, options, progress=progress, cancel=cancel,
                   resume=resume)


def load_model(model_dir):
    return load().TransferModel.load(model_dir)


def transfer(model, frames, root_motion=True, threads=0, progress=None):
    """The target's coordinates (array('f') each) for animation frames (array('f') each); progress(event)
    after each piece of 16 frames ({stage: "transfer", iteration: frames done, total, eta_s})."""
    return model.transfer(frames, root_motion=root_motion, threads=threads, progress=progress)
