"""Train and transfer steps shared by the panel's operators and the headless batch script: gather the
sets the scene settings name, resolve the training configuration, find or train the model for them,
write the result (bpy, no UI)."""

import os
import shutil
import tempfile
import time

import bpy

from . import native, preferences, scene_io
from .core import (cache, frame_reading, job_folder, npy, point_caches, pose_check, slices, transfer_job,
                   worker_process)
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
        """Starts training into `folder` in the worker process; returns the core.worker_process.WorkerJob.
        The job folder is removed when the job ends; a failed job's log is kept beside the models."""
        job_dir = tempfile.mkdtemp(prefix="autodt-job-")
        try:
            command, env = worker_command()
            keep_log = os.path.join(os.path.dirname(self.folder), "logs", os.path.basename(self.folder) + ".log")
            # Written a slice per poll: Blender's main thread goes on meanwhile.
            return worker_process.WorkerJob(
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


def worker_command(module="worker"):
    """How to start the worker `module` (worker: training, transfer_worker): (command prefix,
    environment). A Python of Blender's version, else Blender itself in background mode."""
    if not _python:
        _python.append(worker_process.find_python() or "")
    addon_parent = os.path.dirname(native.ADDON_DIR)
    if _python[0]:
        return worker_process.worker_command(_python[0], module), worker_process.worker_env(addon_parent)
    script = os.path.join(native.ADDON_DIR, f"{module}.py")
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


class TransferInputs:
    """What a transfer works on, checked before anything runs and taken from the settings once: a
    change of the settings while it runs in the background changes nothing of it."""

    def __init__(self, settings, context, model_dir, animation, target):
        self.model_dir = model_dir
        self.animation = animation  # ShapeData
        self.frames = animation.frames or [context.scene.frame_start + i for i in range(len(animation))]
        self.tag = scene_io.describe(settings.animation)
        self.target_name = target.name
        self.scene_name = context.scene.name
        self.result_mode, self.keep_copies = settings.result_mode, settings.keep_copies
        self.root_motion, self.threads = settings.root_motion, threads(settings, context)
        # Where the point cache goes (made here: a folder that cannot be made fails before any work).
        self.point_cache_folder = None
        if settings.output_kind == "POINT_CACHE":
            self.point_cache_folder = cache_dir(settings, context)
            os.makedirs(self.point_cache_folder, exist_ok=True)

    def staged_point_cache(self):
        """A new empty file in the point cache folder, where the results are written before they have
        their name (which holds their digest: see write_transfer_slices)."""
        handle, path = tempfile.mkstemp(prefix=".autodt-", suffix=".pc2.part", dir=self.point_cache_folder)
        os.close(handle)
        return path


def transfer_inputs(settings, context, model_folder_path, known=None, info=None):
    """The settings' TransferInputs; raises InputError (OSError for a point cache folder that cannot be
    made). `known`: animated sets read already (see frames_to_read); `info`: the model's info when it
    is loaded, else it is read from its folder without loading it."""
    if not model_folder_path:
        raise InputError("no model: train one or load a trained model first")
    folder = os.path.abspath(bpy.path.abspath(model_folder_path))
    target = scene_io.result_object(settings)
    if target is None:
        raise InputError("choose the target object that receives the result")
    if target.type != "MESH":
        raise InputError(f"'{target.name}' is not a mesh")
    info = info or model_info(folder)
    if info is None:
        raise InputError(f"there is no trained model in '{folder}': train one or load a trained model first")
    animation = read_set(settings.animation, "animation", context, known)
    check_set(animation, min_shapes=1)
    check_against_model(info, source=animation, target_vertices=len(target.data.vertices), target_name=target.name)
    return TransferInputs(settings, context, folder, animation, target)


def transfer(settings, context, model_folder_path, progress=None, known=None):
    """Transfers the settings' animation onto the result object (or a copy) in this process, at once
    (scripts, background mode; the panel transfers in the background: TransferRun). Returns (object,
    key names, or [the point cache's path]). `known`: animated sets read already (see
    frames_to_read). Raises InputError, OSError or the native error; the scene is only changed once
    everything has succeeded."""
    if not model_folder_path:
        raise InputError("no model: train one or load a trained model first")
    model = load_model(model_folder_path)
    inputs = transfer_inputs(settings, context, model_folder_path, known, info=model.info)
    if progress:
        progress(f"transferring {len(inputs.animation)} frames")
    results = native.transfer(model, inputs.animation.shapes, root_motion=inputs.root_motion, threads=inputs.threads)
    if inputs.point_cache_folder is None:
        return slices.finish(write_transfer_slices(settings, context, inputs, rows=iter(results)))
    staged = inputs.staged_point_cache()
    try:
        point_caches.write_pc2(staged, results)
        return slices.finish(write_transfer_slices(settings, context, inputs,
                                                   point_cache=(staged, point_caches.content_digest(results))))
    finally:
        if os.path.exists(staged):
            os.remove(staged)


def write_transfer_slices(settings, context, inputs, rows=None, point_cache=None):
    """Generator (core/slices.py): writes a transfer's results into the scene: `rows`, an iterator of
    the results (array('f') each), as shape keys (scene_io.write_result_slices), or `point_cache`,
    (the PC2 file at its staged path, the results' digest), played by a Mesh Cache modifier. Returns
    (object, key names or [the point cache's path]). Closed (Cancel) before its last shape key is in,
    or failing, it leaves the scene as it was: a copy made for the result is deleted again. InputError
    when the result object is gone."""
    target = bpy.data.objects.get(inputs.target_name)
    if target is None or target.type != "MESH":
        raise InputError(f"the result object '{inputs.target_name}' is gone")
    copy_before, made = settings.result_copy, None
    obj = target
    if inputs.result_mode == "COPY":
        obj = None if inputs.keep_copies else remembered_copy(settings, context.scene)
        if obj is None or len(obj.data.vertices) != len(target.data.vertices):
            obj = made = scene_io.make_copy(target, context)
        settings.result_copy = obj
    # A copy the last Transfer made holds that result only: the new one replaces all of it.
    replace_every_result = obj is not target and made is None
    try:
        if point_cache is None:
            names = yield from scene_io.write_result_slices(obj, rows, inputs.frames, inputs.tag,
                                                            replace_every_result=replace_every_result)
            return obj, names
        staged, digest = point_cache
        if replace_every_result:
            scene_io.remove_results(obj)
        path = os.path.join(inputs.point_cache_folder,
                            f"{cache.clean_name(obj.name)}-{cache.clean_name(inputs.tag)}-{digest}.pc2")
        os.replace(staged, path)
        scene_io.play_point_cache(obj, path, inputs.frames, inputs.tag)
        return obj, [path]
    except BaseException:
        if made is not None:
            scene_io.remove_copy(made)
            settings.result_copy = copy_before
        raise


class TransferRun:
    """A transfer in the background (the panel's Transfer): the transfer worker (transfer_worker.py)
    computes every frame in a core.worker_process.WorkerJob, its folder written a slice per poll; then
    the results go into the scene a slice per poll (write_transfer_slices). `phase`: "computing",
    "writing", then "done" (`result`: what write_transfer_slices returns), "failed" (`error`) or
    "cancelled". `written`: the results taken into the scene so far, of `total`. Everything happens in
    poll(), on the caller's thread."""

    def __init__(self, settings, context, inputs):
        self.inputs = inputs
        self.total = len(inputs.animation)
        self.phase, self.error, self.result, self.written = "computing", "", None, 0
        self._writer = None
        self._results_dir = tempfile.mkdtemp(prefix="autodt-results-")
        self._staged = None
        job_dir = tempfile.mkdtemp(prefix="autodt-transfer-")
        try:
            if inputs.point_cache_folder is not None:
                self._staged = inputs.staged_point_cache()
            result = None if self._staged else os.path.join(self._results_dir, "result.npy")
            command, env = worker_command("transfer_worker")
            self.job = worker_process.WorkerJob(
                job_dir, command, env, model_dir=inputs.model_dir, what="transfer",
                prepare=transfer_job.write_transfer_slices(
                    job_dir, inputs.animation.shapes, inputs.animation.vertex_count, inputs.model_dir,
                    inputs.root_motion, inputs.threads, result=result, point_cache=self._staged))
        except BaseException:
            shutil.rmtree(job_dir, ignore_errors=True)
            self._remove_files()
            raise

    @property
    def finished(self):
        return self.phase in ("done", "failed", "cancelled")

    @property
    def finishing(self):
        """True once every result is in the scene and the earlier result makes way, or the point cache is
        put in place (one step): too late to cancel."""
        return self.phase == "writing" and (self._staged is not None or self.written >= self.total)

    @property
    def can_cancel(self):
        return self.phase == "computing" or (self.phase == "writing" and not self.finishing)

    def poll(self):
        """A look at the worker, or a slice of writing the results; returns the phase."""
        if self.phase == "computing":
            status = self.job.poll()
            if not self.job.finished:
                return self.phase
            if status.state != "done":
                self.error = status.error
                return self._end("failed" if status.state == "failed" else "cancelled")
            try:
                self._start_writing(status.result)
            except (InputError, OSError, ValueError) as error:
                self.error = str(error)
                return self._end("failed")
        if self.phase == "writing":
            try:
                if self._writer.advance():
                    self.result = self._writer.result
                    return self._end("done")
            except (InputError, OSError, ValueError, ReferenceError) as error:
                self.error = f"cannot write the result: {error}"
                return self._end("failed")
        return self.phase

    def _start_writing(self, result):
        scene = bpy.data.scenes.get(self.inputs.scene_name)
        if scene is None:
            raise InputError(f"the scene '{self.inputs.scene_name}' is gone")
        if self._staged is not None:
            writer = write_transfer_slices(scene.autodt, bpy.context, self.inputs,
                                           point_cache=(self._staged, result["digest"]))
        else:
            _, rows = npy.each_row(os.path.join(self._results_dir, "result.npy"))
            writer = write_transfer_slices(scene.autodt, bpy.context, self.inputs, rows=self._counted(rows))
        self._writer = slices.Sliced(writer)
        self.phase = "writing"

    def _counted(self, rows):
        for row in rows:
            self.written += 1
            yield row

    def cancel(self):
        """Stops the worker, or the writing (its keys taken away again), now; nothing once finishing."""
        if self.phase == "computing":
            self.job.kill()
            self._end("cancelled")
        elif self.phase == "writing" and not self.finishing:
            self._writer.close()
            self._end("cancelled")

    def stop_process(self):
        """Stops the worker and removes the files, touching no bpy (Blender quitting)."""
        if self.phase == "computing":
            self.job.kill()
        self._remove_files()

    def _end(self, phase):
        self.phase = phase
        self._remove_files()
        return phase

    def _remove_files(self):
        shutil.rmtree(self._results_dir, ignore_errors=True)
        if self._staged is not None and os.path.exists(self._staged):
            os.remove(self._staged)


def start_transfer(settings, context, known=None):
    """Starts the settings' transfer in the background; returns its TransferRun. Raises InputError or
    OSError before anything runs."""
    return TransferRun(settings, context, transfer_inputs(settings, context, settings.model_dir, known))


def remembered_copy(settings, scene):
    """The copy the last Transfer On a Copy made of the result object, while it is in the scene."""
    copy = settings.result_copy
    target = scene_io.result_object(settings)
    if copy is None or target is None or scene.objects.get(copy.name) != copy:
        return None
    return copy if copy.get(scene_io.COPY_OF) == target.name else None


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
