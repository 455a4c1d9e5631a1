"""Train and transfer steps shared by the panel's operators and the headless batch script: gather the
sets the scene settings name, check them, pick the model folder, write the result (bpy, no UI)."""

import os

import bpy

from . import native, preferences, scene_io
from .core import cache
from .core.shapes import InputError, check_against_model, check_set, parse_overrides

_models = {}  # model folder -> (modification time, TransferModel)


def threads(settings, context):
    return settings.threads or preferences.threads(context)


def training_options(settings, context):
    options = {"preset": settings.preset, "seed": settings.seed, "threads": threads(settings, context)}
    overrides = parse_overrides(settings.hyper)
    known = native.preset_options(settings.preset)
    for key in overrides:
        if key not in known or key in ("preset", "seed", "threads", "semantic_pairs"):
            raise InputError(f"unknown hyperparameter '{key}' (see autodt train --list-params)")
    options.update(overrides)
    return options


def models_dir(settings, context):
    if settings.models_dir:
        return bpy.path.abspath(settings.models_dir)
    return preferences.models_dir(context)


def training_sets(settings, context):
    """The checked source and target ShapeData; raises InputError."""
    source = scene_io.read_set(settings.source, "source set", context)
    check_set(source)
    target = scene_io.read_set(settings.target, "target set", context)
    check_set(target)
    return source, target


def model_folder(settings, context, source, target, options):
    """The folder under the models folder for these sets and options (the same inputs, the same one).
    The key holds every hyperparameter the preset resolves to, so a model trained under other preset
    defaults (an earlier autodt) is trained again rather than reused."""
    resolved = dict(native.preset_options(options["preset"]))
    resolved.update(options)
    key = cache.model_key(source, target, resolved)
    return cache.model_folder(models_dir(settings, context), scene_io.describe(settings.source),
                              scene_io.describe(settings.target), key)


def load_model(folder):
    """The TransferModel in folder, loaded once and reused while the folder is unchanged. Raises the
    native error (a missing folder, an unfinished or unknown model)."""
    folder = os.path.abspath(bpy.path.abspath(folder))
    try:
        stamp = max(os.path.getmtime(os.path.join(folder, name)) for name in os.listdir(folder))
    except (OSError, ValueError):
        stamp = None
    cached = _models.get(folder)
    if cached and cached[0] == stamp and stamp is not None:
        return cached[1]
    model = native.load_model(folder)
    _models[folder] = (stamp, model)
    return model


def try_load_model(folder):
    """The model in folder, or None when there is none that transfer can use."""
    if not os.path.isdir(folder):
        return None
    try:
        return load_model(folder)
    except native.errors():
        return None


def transfer(settings, context, model_folder_path, progress=None):
    """Transfers the settings' animation onto the result object (or a copy). Returns (object, key names).
    Raises InputError or the native error; the scene is only changed once everything has succeeded."""
    if not model_folder_path:
        raise InputError("no model: train one or load a trained model first")
    model = load_model(model_folder_path)
    info = model.info
    target = scene_io.result_object(settings)
    if target is None:
        raise InputError("choose the target object that receives the result")
    if target.type != "MESH":
        raise InputError(f"'{target.name}' is not a mesh")
    animation = scene_io.read_set(settings.animation, "animation", context)
    check_set(animation, min_shapes=1)
    check_against_model(info, source=animation, target_vertices=len(target.data.vertices), target_name=target.name)
    if progress:
        progress(f"transferring {len(animation)} frames")
    results = native.transfer(model, animation.shapes, root_motion=settings.root_motion,
                              threads=threads(settings, context))
    frames = animation.frames or [context.scene.frame_start + i for i in range(len(animation))]
    if settings.result_mode == "COPY":
        target = scene_io.make_copy(target, context)
    tag = scene_io.describe(settings.animation)
    names = scene_io.write_result(target, results, frames, tag)
    return target, names
