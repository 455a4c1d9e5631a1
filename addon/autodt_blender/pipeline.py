"""Train and transfer steps shared by the panel's operators and the headless batch script: gather the
sets the scene settings name, resolve the training configuration, find or train the model for them,
write the result (bpy, no UI)."""

import hashlib
import os
import shutil
import tempfile
import time

import bpy

from . import native, preferences, scene_io
from .core import cache, frame_reading, job_folder, pose_check, worker_process
from .core.shapes import InputError, check_against_model, check_set, parse_overrides

_models = {}  # model folder -> (modification time, TransferModel)
_infos = {}  # manifest path -> (modification time, model info dict or None)
_python = []  # the worker's interpreter, found once ("" when there is none)


def threads(settings, context):
    return settings.threads or preferences.threads(context)


def resolve_options(settings, context):
    """The training configuration of the settings, resolved once (preset, seed, threads and the
    overrides): the dict the cache key and the worker both use. Raises InputError for bad syntax and
    the native UsageError for an unknown key or a value out of range."""
    options = {"preset": settings.preset, "seed": settings.seed, "threads": threads(settings, context)}
    overrides = parse_overrides(settings.hyper)
    for key in overrides.keys() & options.keys():
        raise InputError(f"hyperparameters: '{key}' is an option of its own (Seed, Threads, Preset), "
                         f"not an override")
    options.update(overrides)
    return native.resolve_options(options)


def models_dir(settings, context):
    if settings.models_dir:
        return bpy.path.abspath(settings.models_dir)
    return preferences.models_dir(context)


#: The settings' three sets: (role, the name of its spec in the settings, label).
SETS = (("source", "source", "source set"), ("target", "target", "target set"), ("animation", "animation", "animation"))


def frames_to_read(settings, context, known, roles=("source", "target")):
    """The frame-reader requests (core.frame_reading.FrameRequest) for the settings' animated sets of
    `roles` that `known` ({FrameRequest.cache_key: ShapeData}, what the reader read) lacks. Raises
    InputError for an animated set without a mesh object or frames."""
    requests = []
    for key, name, label in SETS:
        spec = getattr(settings, name)
        if key not in roles or spec.kind != "ANIMATION":
            continue
        obj, frames = scene_io.animated_mesh(spec, label), scene_io.frame_range(spec, context.scene)
        if not frames:
            raise InputError(f"{label}: the frame range is empty")
        request = frame_reading.FrameRequest(key, label, obj.name, frames)
        if request.cache_key not in known:
            requests.append(request)
    return requests


def start_reading(requests, context):
    """Starts the frame reader for the requests in a background Blender; returns its
    core.frame_reading.ReadJob. Blender's main thread only writes the objects into the read folder."""
    folder = tempfile.mkdtemp(prefix="autodt-read-")
    try:
        objects = [bpy.data.objects[r.object_name] for r in requests]
        scene_io.write_library(objects, os.path.join(folder, frame_reading.LIBRARY_NAME))
        frame_reading.write_request(folder, requests)
        script = os.path.join(native.ADDON_DIR, "frame_reader.py")
        command = [bpy.app.binary_path, "--background", "--factory-startup", "--python", script, "--"]
        return frame_reading.ReadJob(folder, command, worker_process.worker_env(os.path.dirname(native.ADDON_DIR)),
                                     requests=requests)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise


def training_sets(settings, context, known=None):
    """The checked source and target ShapeData; raises InputError (also for one set given as both).
    An animated set comes from `known` (see frames_to_read) when it is there, else is read here, frame
    by frame (what a script does; the panel reads it in the frame reader first)."""
    if _same_set(settings):
        raise InputError(f"the source and target sets are the same ({scene_io.describe(settings.source)}); "
                         f"choose two different characters")
    sets = []
    for spec, label in ((settings.source, "source set"), (settings.target, "target set")):
        data = read_set(spec, label, context, known)
        check_set(data)
        sets.append(data)
    return tuple(sets)


def read_set(spec, label, context, known=None):
    """The set's ShapeData: from `known` (see frames_to_read) for an animated set read already, else
    read here."""
    if spec.kind == "ANIMATION" and known:
        obj = scene_io.animated_mesh(spec, label)
        data = known.get((obj.name, tuple(scene_io.frame_range(spec, context.scene))))
        if data is not None:
            return data
    return scene_io.read_set(spec, label, context)


def pose_warnings(settings, source, target, options):
    """The lines of core.pose_check for the two sets (none when each has the poses the options need)."""
    needed = pose_check.needed_poses(options)
    lines = []
    for spec, data, role in ((settings.source, source, "source set"), (settings.target, target, "target set")):
        animated = spec.kind == "ANIMATION"
        span = scene_io.animation_span(spec.object) if animated else None
        if span is not None and span[0] <= data.frames[0] and data.frames[-1] <= span[1]:
            span = None  # the frames lie inside the animation: where it stops moving is what to say
        line = pose_check.pose_warning(data, needed, role, spec.object.name if animated else None, span)
        if line:
            lines.append(line)
    return lines


def _same_set(settings):
    a, b = settings.source, settings.target
    if a.kind == "OBJECTS" or b.kind == "OBJECTS":
        return a.kind == b.kind and a.collection is not None and a.collection == b.collection
    return a.object is not None and a.object == b.object


def model_folder(settings, context, source, target, options):
    """The folder under the models folder for these sets and resolved options (the same inputs, the same
    one), named after the sets and the preset. The key holds every resolved hyperparameter, so a model
    trained under other preset defaults (an earlier autodt) is trained again rather than reused."""
    key = cache.model_key(source, target, options)
    return cache.model_folder(models_dir(settings, context), scene_io.describe(settings.source),
                              scene_io.describe(settings.target), options["preset"], key)


class ModelPlan:
    """The model for a pair of sets and one configuration: `folder`, and `ready` when a trained model is
    there (else start() trains it). source/target/options are None for an explicit folder that already
    holds a model."""

    def __init__(self, folder, source=None, target=None, options=None, ready=False):
        self.folder, self.source, self.target, self.options, self.ready = folder, source, target, options, ready

    def start(self, on_event=None):
        """Starts training into `folder` in the worker process; returns the core.worker_process.TrainJob.
        The job folder is removed when the job ends; a failed job's log is kept beside the models."""
        job_dir = tempfile.mkdtemp(prefix="autodt-job-")
        try:
            command, env = worker_command()
            keep_log = os.path.join(os.path.dirname(self.folder), "logs", os.path.basename(self.folder) + ".log")
            # Written a slice per poll: Blender's main thread goes on meanwhile.
            return worker_process.TrainJob(
                job_dir, command, env, on_event=on_event, keep_log=keep_log, model_dir=os.path.abspath(self.folder),
                prepare=job_folder.write_job_slices(job_dir, self.source, self.target, self.folder, self.options,
                                                    resume=True))
        except BaseException:
            shutil.rmtree(job_dir, ignore_errors=True)
            raise


def model_for(settings, context, folder=None, known=None):
    """The model for the settings' sets and options: reuse it when it is trained, else a plan to train
    it (ModelPlan.start). `folder`: an explicit model folder instead of the cached one for these inputs;
    `known`: animated sets read already (see training_sets). Raises InputError or the native UsageError
    (the configuration)."""
    if folder:
        folder = os.path.abspath(bpy.path.abspath(folder))
        if try_load_model(folder) is not None:
            return ModelPlan(folder, ready=True)
    source, target = training_sets(settings, context, known)
    options = resolve_options(settings, context)
    folder = folder or model_folder(settings, context, source, target, options)
    return ModelPlan(folder, source, target, options, ready=try_load_model(folder) is not None)


def saved_model(settings, context, known):
    """The ModelPlan for exactly the settings' sets and options (`ready` when a model is trained for
    them), None when they cannot train. Animated sets must be in `known` (frames_to_read says which
    are not)."""
    try:
        return model_for(settings, context, known=known)
    except (InputError,) + native.errors():
        return None


def worker_command():
    """How to start the worker: (command prefix, environment). A Python of Blender's version, else
    Blender itself in background mode."""
    if not _python:
        _python.append(worker_process.find_python() or "")
    addon_parent = os.path.dirname(native.ADDON_DIR)
    if _python[0]:
        return worker_process.worker_command(_python[0]), worker_process.worker_env(addon_parent)
    script = os.path.join(native.ADDON_DIR, "worker.py")
    return ([bpy.app.binary_path, "--background", "--factory-startup", "--python-exit-code", "1", "--python", script,
             "--"], worker_process.worker_env(addon_parent))


def use_python(python):
    """Sets the worker's interpreter ("" for Blender itself); returns the previous choice (tests)."""
    previous = _python[0] if _python else None
    _python[:] = [python] if python is not None else []
    return previous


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


def model_info(folder):
    """What the model in folder says of itself (autodt.read_model_info: the chosen method, each
    candidate's error), read again only when its manifest changes; None when there is no model."""
    path = os.path.join(os.path.abspath(bpy.path.abspath(folder)), "manifest.json")
    try:
        stamp = os.path.getmtime(path)
    except OSError:
        return None
    cached = _infos.get(path)
    if cached and cached[0] == stamp:
        return cached[1]
    try:
        info = native.load().read_model_info(os.path.dirname(path))
    except (native.NativeUnavailable, *native.errors()):
        info = None
    _infos[path] = (stamp, info)
    return info


def try_load_model(folder):
    """The model in folder, or None when there is none that transfer can use."""
    if not os.path.isdir(folder):
        return None
    try:
        return load_model(folder)
    except native.errors():
        return None


def transfer(settings, context, model_folder_path, progress=None, known=None):
    """Transfers the settings' animation onto the result object (or a copy). Returns (object, key names).
    `known`: animated sets read already (see frames_to_read). Raises InputError or the native error;
    the scene is only changed once everything has succeeded."""
    if not model_folder_path:
        raise InputError("no model: train one or load a trained model first")
    model = load_model(model_folder_path)
    info = model.info
    target = scene_io.result_object(settings)
    if target is None:
        raise InputError("choose the target object that receives the result")
    if target.type != "MESH":
        raise InputError(f"'{target.name}' is not a mesh")
    animation = read_set(settings.animation, "animation", context, known)
    check_set(animation, min_shapes=1)
    check_against_model(info, source=animation, target_vertices=len(target.data.vertices), target_name=target.name)
    if progress:
        progress(f"transferring {len(animation)} frames")
    results = native.transfer(model, animation.shapes, root_motion=settings.root_motion,
                              threads=threads(settings, context))
    frames = animation.frames or [context.scene.frame_start + i for i in range(len(animation))]
    tag = scene_io.describe(settings.animation)
    if settings.output_kind == "POINT_CACHE":
        folder = cache_dir(settings, context)
        os.makedirs(folder, exist_ok=True)
        if settings.result_mode == "COPY":
            target = _copy_for_result(settings, context, target)
        # Named after its content too: undo can bring back a modifier that plays an earlier result,
        # whose file must still be that result's (see core/point_caches.py).
        digest = hashlib.sha256(b"".join(r.tobytes() for r in results)).hexdigest()[:10]
        path = os.path.join(folder, f"{cache.clean_name(target.name)}-{cache.clean_name(tag)}-{digest}.pc2")
        scene_io.write_point_cache(target, results, frames, tag, path)
        return target, [path]
    if settings.result_mode == "COPY":
        target = _copy_for_result(settings, context, target)
    names = scene_io.write_result(target, results, frames, tag)
    return target, names


def remembered_copy(settings, scene):
    """The copy the last Transfer On a Copy made of the result object, while it is in the scene."""
    copy = settings.result_copy
    target = scene_io.result_object(settings)
    if copy is None or target is None or scene.objects.get(copy.name) != copy:
        return None
    return copy if copy.get(scene_io.COPY_OF) == target.name else None


def _copy_for_result(settings, context, target):
    """The copy that receives a result On a Copy: the one made last, its earlier result removed, or
    (none yet, or New Copy Each Time) a new one; remembered for the next Transfer and Remove."""
    copy = None if settings.keep_copies else remembered_copy(settings, context.scene)
    if copy is not None and len(copy.data.vertices) == len(target.data.vertices):
        scene_io.remove_results(copy)
    else:
        copy = scene_io.make_copy(target, context)
    settings.result_copy = copy
    return copy


def results_object(settings, scene):
    """The object whose results Remove takes away and the panel describes: the remembered copy On a
    Copy, else the result object."""
    if settings.result_mode == "COPY":
        return remembered_copy(settings, scene)
    return scene_io.result_object(settings)


def cache_dir(settings, context):
    """Where point caches go: the chosen folder, else autodt_cache beside the .blend file, else (an
    unsaved file) point_caches in the models folder."""
    if settings.cache_dir:
        return bpy.path.abspath(settings.cache_dir)
    if bpy.data.filepath:
        return os.path.join(os.path.dirname(bpy.data.filepath), "autodt_cache")
    return os.path.join(models_dir(settings, context), "point_caches")


def preview(settings, scene, depsgraph):
    """Live preview of the current frame: transfers the animation's shape at this frame and shows it on
    the result object (no keys written). Returns the seconds its steps took: {"read": the animation's
    shape, "transfer", "show": the result written into the preview key}, {} when there was nothing to
    show at this frame. Raises InputError or the native error."""
    if not settings.model_dir:
        raise InputError("live preview needs a model: train one or load a trained model first")
    model = load_model(settings.model_dir)
    target = scene_io.result_object(settings)
    if target is None or target.type != "MESH":
        raise InputError("live preview: choose the mesh object that receives the result")
    started = time.perf_counter()
    coords = scene_io.current_shape(settings.animation, scene, depsgraph)
    if coords is None:
        return {}
    read = time.perf_counter()
    info = model.info
    if len(coords) // 3 != info["source_vertices"] or len(target.data.vertices) != info["target_vertices"]:
        raise InputError(f"live preview: the model was trained for other meshes (source {info['source_vertices']}, "
                         f"target {info['target_vertices']} vertices)")
    # One thread: a single frame gains nothing from more, and on busy cores their start-up and
    # synchronisation made a frame ten times slower (16 ms on one thread, 150-180 ms on two, 530 -> 254
    # vertices, 2 loaded cores).
    (result,) = native.transfer(model, [coords], root_motion=settings.root_motion, threads=1)
    transferred = time.perf_counter()
    scene_io.show_preview(target, result)
    return {"read": read - started, "transfer": transferred - read, "show": time.perf_counter() - transferred}
