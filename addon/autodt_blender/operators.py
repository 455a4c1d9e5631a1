"""The panel's operators: Train (a background worker process polled by a timer), Cancel, Load Model,
Transfer (one undo step). Problems become a message in the panel and an operator report."""

import atexit
import os
import shutil
import tempfile

import bpy

from . import native, pipeline
from .core import job as jobs
from .core.shapes import InputError

POLL_INTERVAL_S = 0.2


class PanelState:
    """What the panel shows that is not saved with the file."""

    def __init__(self):
        self.job = None          # core.job.TrainJob while training
        self.job_scene = ""      # scene whose settings started it
        self.message = ("", "")  # (level "INFO"/"ERROR", text)
        self.python = None       # interpreter for the worker, found once


state = PanelState()


def set_message(level, text):
    state.message = (level, text)
    redraw()


def redraw():
    wm = getattr(bpy.context, "window_manager", None)
    if wm is None:
        return
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def user_errors():
    """Exceptions whose message is meant for the user."""
    try:
        return (InputError, native.NativeUnavailable) + native.errors()
    except native.NativeUnavailable:
        return (InputError, native.NativeUnavailable)


def fail(operator, error):
    text = str(error)
    set_message("ERROR", text)
    operator.report({"ERROR"}, text)
    return {"CANCELLED"}


def worker_command():
    """How to start the worker: a Python of Blender's version, else Blender itself in background."""
    if state.python is None:
        state.python = jobs.find_python() or ""
    addon_parent = os.path.dirname(native.ADDON_DIR)
    if state.python:
        return jobs.worker_command(state.python), jobs.worker_env(addon_parent)
    script = os.path.join(native.ADDON_DIR, "worker.py")
    return ([bpy.app.binary_path, "--background", "--factory-startup", "--python-exit-code", "1", "--python", script,
             "--"], jobs.worker_env(addon_parent))


def start_training(context):
    """Starts the worker for the scene's settings, or reuses the model these inputs already trained.
    Returns a message. Raises a user error."""
    settings = context.scene.autodt
    native.load()
    source, target = pipeline.training_sets(settings, context)
    options = pipeline.training_options(settings, context)
    folder = pipeline.model_folder(settings, context, source, target, options)
    if pipeline.try_load_model(folder) is not None:
        settings.model_dir = folder
        return f"reused the model already trained on these sets and options: {folder}"
    job_dir = tempfile.mkdtemp(prefix="autodt-job-")
    jobs.write_job(job_dir, source, target, folder, options, resume=True)
    command, env = worker_command()
    state.job = jobs.TrainJob(job_dir, command, env)
    state.job_scene = context.scene.name
    context.window_manager.autodt.progress = 0.0
    # Persistent: the job goes on (and reports) when another file is opened meanwhile.
    bpy.app.timers.register(poll_job, first_interval=POLL_INTERVAL_S, persistent=True)
    return f"training {len(source)} source and {len(target)} target shapes in the background"


def poll_job():
    """Timer: applies the worker's progress; returns None (stop) once the job has finished."""
    job = state.job
    if job is None:
        return None
    status = job.poll()
    wm = bpy.context.window_manager
    if wm is not None:
        wm.autodt.progress = 100.0 * status.fraction
    if not job.finished:
        redraw()
        return POLL_INTERVAL_S
    finish_job(job)
    return None


def finish_job(job):
    status = job.status
    state.job = None
    scene = bpy.data.scenes.get(state.job_scene)
    if status.state == "done":
        if scene is not None:
            scene.autodt.model_dir = job.model_dir
        set_message("INFO", f"trained: {job.model_dir}")
        shutil.rmtree(job.folder, ignore_errors=True)
    elif status.state == "cancelled":
        set_message("INFO", "training cancelled; stages that had finished are kept and resume next time")
        shutil.rmtree(job.folder, ignore_errors=True)
    else:
        set_message("ERROR", status.error)


class AUTODT_OT_train(bpy.types.Operator):
    """Train a model from the source and target sets in a background process"""
    bl_idname = "autodt.train"
    bl_label = "Train"

    @classmethod
    def poll(cls, context):
        return state.job is None

    def execute(self, context):
        try:
            text = start_training(context)
        except user_errors() as error:
            return fail(self, error)
        set_message("INFO", text)
        self.report({"INFO"}, text)
        return {"FINISHED"}


class AUTODT_OT_cancel(bpy.types.Operator):
    """Stop training (finished stages are kept and resumed next time)"""
    bl_idname = "autodt.cancel"
    bl_label = "Cancel"

    @classmethod
    def poll(cls, context):
        return state.job is not None

    def execute(self, context):
        state.job.cancel()
        set_message("INFO", "cancelling...")
        return {"FINISHED"}


class AUTODT_OT_load_model(bpy.types.Operator):
    """Use a trained model folder for transfer"""
    bl_idname = "autodt.load_model"
    bl_label = "Load Model"

    directory: bpy.props.StringProperty(subtype="DIR_PATH")

    def invoke(self, context, event):
        self.directory = pipeline.models_dir(context.scene.autodt, context) + os.sep
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        folder = bpy.path.abspath(self.directory).rstrip(os.sep)
        try:
            model = pipeline.load_model(folder)
        except user_errors() as error:
            return fail(self, error)
        context.scene.autodt.model_dir = folder
        info = model.info
        text = (f"loaded {os.path.basename(folder)}: source {info['source_vertices']} vertices, "
                f"target {info['target_vertices']} vertices")
        set_message("INFO", text)
        self.report({"INFO"}, text)
        return {"FINISHED"}


class AUTODT_OT_transfer(bpy.types.Operator):
    """Transfer the animation onto the target: one shape key per frame, keyed to show on its frame"""
    bl_idname = "autodt.transfer"
    bl_label = "Transfer"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = context.scene.autodt
        try:
            obj, names = pipeline.transfer(settings, context, settings.model_dir)
        except user_errors() as error:
            return fail(self, error)
        text = f"wrote {len(names)} shape keys to '{obj.name}'"
        set_message("INFO", text)
        self.report({"INFO"}, text)
        return {"FINISHED"}


class AUTODT_OT_dismiss(bpy.types.Operator):
    """Hide this message"""
    bl_idname = "autodt.dismiss"
    bl_label = "Dismiss"

    def execute(self, context):
        set_message("", "")
        return {"FINISHED"}


classes = (AUTODT_OT_train, AUTODT_OT_cancel, AUTODT_OT_load_model, AUTODT_OT_transfer, AUTODT_OT_dismiss)


def stop_job():
    """Cancels a running job and waits for its worker to end (add-on disabled, Blender quitting)."""
    if state.job is not None:
        state.job.cancel()
        try:
            state.job.wait(timeout=jobs.CANCEL_GRACE_S + 2)
        except TimeoutError:
            state.job.process.kill()
        state.job = None


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    atexit.register(stop_job)


def unregister():
    atexit.unregister(stop_job)
    if bpy.app.timers.is_registered(poll_job):
        bpy.app.timers.unregister(poll_job)
    stop_job()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
