"""The panel's operators and handlers: Train (a background worker process polled by a timer), Cancel,
Load Model, Transfer (Bake), Remove Results, the live preview, and keeping the model in use and the
panel's message consistent through undo, redo, opening a file and changing the sets.

Where state lives: the model in use and the panel's message are scene properties, so undo and redo
restore them with the scene (a change made outside an operator, when training ends, gets an undo step
of its own); when undo or a file brings back settings without a model, the model saved for exactly
these sets and options is found again. Only the running job lives in Python (state.job)."""

import atexit
import os
import time

import bpy
from bpy.app.handlers import persistent

from . import native, pipeline, progress_text, scene_io
from .core import cache, point_caches, timings, worker_process
from .core.window_progress import WindowProgress
from .core.shapes import InputError, parse_overrides

POLL_INTERVAL_S = 0.2
#: How often the frame reader's and the transfer worker's progress is looked at (a look takes well
#: under a millisecond).
READ_POLL_INTERVAL_S = 0.1
#: The wait between two slices of writing a transfer's results into the scene: Blender handles its
#: events and redraws in between.
WRITE_POLL_INTERVAL_S = 0.01
READ_TO_TRAIN, READ_TO_LOOK_UP, READ_TO_TRANSFER = "train", "look up", "transfer"
#: Seconds after the last change of the sets before the saved model for them is looked up.
RECHECK_DELAY_S = 0.3


def _on_window_manager(name):
    """A call of the window manager's method `name` as it is when called (opening a file may replace
    the window manager's Python object), nothing when there is none."""
    def call(*args):
        wm = bpy.context.window_manager
        if wm is not None:
            getattr(wm, name)(*args)
    return call


class PanelState:
    """What is not saved with the file: the running job, its progress in the window manager, and the
    live preview's timings."""

    def __init__(self):
        # Training's progress as a whole, 0-100, while a job runs (the cursor shows it in Blender 3.4).
        self.window_progress = WindowProgress(_on_window_manager("progress_begin"),
                                              _on_window_manager("progress_update"),
                                              _on_window_manager("progress_end"))
        self.status_workspaces = set()  # names of the workspaces whose status bar shows training
        self.job = None          # core.worker_process.WorkerJob while training
        self.job_scene = ""      # scene whose settings started it
        self.reading = None      # core.frame_reading.ReadJob while the frame reader reads animated sets
        # What for: READ_TO_TRAIN or READ_TO_TRANSFER (each goes on when it is done), READ_TO_LOOK_UP.
        self.reading_for = ""
        self.reading_shown = None  # the frame count the panel shows
        self.transfer = None     # pipeline.TransferRun while a transfer runs in the background
        self.transfer_shown = None  # what of it the panel shows (see poll_transfer)
        self.after_undo_message = ""  # how a transfer that undo stopped ended (on_undo_redo_pre)
        # Animated sets the frame reader read, by FrameRequest.cache_key (object, frames); cleared when
        # the scene's data changes (on_depsgraph_update), after undo and redo and with another file.
        self.read_sets = {}
        # (source shapes, vertices, target shapes, vertices) of the sets last looked up, for the preset
        # hints (core/timings.py); None when not known.
        self.set_sizes = None
        self.job_run = None      # (preset, set sizes, time.monotonic() at its start) of the running job
        self.previewing = False  # inside the frame-change handler
        self.point_caches = set()  # point cache files written or played in this session (absolute paths)
        # (time.monotonic(), seconds, {step: seconds} as pipeline.preview returns) per previewed frame,
        # the last 1000.
        self.preview_seconds = []


state = PanelState()


#: What a message may offer to do: TRAIN_ANYWAY (a warning about the sets' poses) turns the Training
#: panel's Train into Train Anyway.
TRAIN_ANYWAY = "TRAIN_ANYWAY"


def set_message(level, text, scene=None, offer=""):
    """The panel's message (level "INFO", "WARNING" or "ERROR", "" to hide it), kept with the scene;
    `offer`: what the panel offers for it (TRAIN_ANYWAY)."""
    scene = scene or bpy.context.scene
    if scene is not None and hasattr(scene, "autodt"):
        scene.autodt.message_level, scene.autodt.message_text = level, text
        scene.autodt.message_offer = offer
    redraw()


def message(scene=None):
    scene = scene or bpy.context.scene
    settings = scene.autodt if scene is not None and hasattr(scene, "autodt") else None
    return (settings.message_level, settings.message_text) if settings else ("", "")


def redraw():
    """Redraws the panel (the 3D viewports' sidebars) and the status bar, not the viewports themselves:
    training redraws this every poll, and a viewport's redraw in software OpenGL took a second or more
    (it held back Cancel and every other click while training ran)."""
    wm = getattr(bpy.context, "window_manager", None)
    if wm is None:
        return
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                for region in area.regions:
                    if region.type == "UI":
                        region.tag_redraw()
            elif area.type == "STATUSBAR":
                area.tag_redraw()


def show_status(text):
    """Training's line in the status bar of every window (on the workspace each shows), or none.
    Blender sets a status text through the context's workspace, so a workspace left meanwhile is
    cleared when a window shows it again (_clear_left_status)."""
    wm = bpy.context.window_manager
    if wm is None or bpy.app.background:
        return
    for window in wm.windows:
        with bpy.context.temp_override(window=window, screen=window.screen):
            window.workspace.status_text_set(text)
        if text:
            state.status_workspaces.add(window.workspace.name)
        else:
            state.status_workspaces.discard(window.workspace.name)
    if not text and state.status_workspaces and not bpy.app.timers.is_registered(_clear_left_status):
        bpy.app.timers.register(_clear_left_status, first_interval=1.0, persistent=True)


def _clear_left_status():
    """Timer after training: clears the line on workspaces that were not shown when it ended."""
    if state.job is not None or not state.status_workspaces:
        return None
    show_status(None)
    return 1.0 if state.status_workspaces else None


def follow(job):
    """One look at a running job from the operator or the timer: the panel, the status bar and the
    window manager's progress."""
    job.poll()
    if not job.finished:
        show_status(progress_text.status_bar_line(job.status))
        state.window_progress.show(progress_text.overall_percent(job.status))
        redraw()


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


def _window_context():
    wm = bpy.context.window_manager
    window = wm.windows[0] if wm is not None and len(wm.windows) else None
    return {"window": window, "screen": window.screen} if window is not None else {}


def report_outside_operator(level, text):
    """An operator report (the Info log and the status bar) from a timer or handler."""
    with bpy.context.temp_override(**_window_context()):
        bpy.ops.autodt.report(level=level, text=text)


def push_undo(name):
    """An undo step for a change made outside an operator (training finished), so that undoing a later
    operator returns to a state that has it. Nothing in background mode, which has no undo."""
    if bpy.app.background:
        return
    try:
        with bpy.context.temp_override(**_window_context()):
            bpy.ops.ed.undo_push(message=name)
    except RuntimeError:
        pass


def start_training(context, anyway=False):
    """Starts what Train asks for the scene's settings: the frame reader when animated sets are not
    read yet (training follows when it is done, see poll_reading), else the worker, or reuses the model
    these inputs already trained. Returns (level, message). A set with too few different poses is a
    warning that stops here, unless `anyway`. Raises a user error."""
    settings = context.scene.autodt
    native.load()
    requests = frames_to_read(settings, context)
    if requests:
        if state.reading is None:
            start_reading(requests, context)
        state.reading_for = READ_TO_TRAIN
        names = " and ".join(f"'{r.object_name}'" for r in requests)
        return "INFO", f"Reading the frames of {names}; training starts after them"
    plan = pipeline.model_for(settings, context, known=state.read_sets)
    if plan.ready:
        settings.model_dir = plan.folder
        return "INFO", f"reused the model {model_name(plan.folder)}, already trained on these sets and options"
    warnings = pipeline.pose_warnings(settings, plan.source, plan.target, plan.options)
    if warnings and not anyway:
        return "WARNING", " ".join(f"{line}." for line in warnings)  # one sentence a set
    state.job = plan.start()
    state.job_scene = context.scene.name
    state.set_sizes = timings.sizes(plan.source, plan.target)
    state.job_run = (settings.preset, state.set_sizes, time.monotonic())
    return "INFO", f"training on {len(plan.source)} source and {len(plan.target)} target shapes in the background"


def frames_to_read(settings, context, roles=("source", "target")):
    """What the frame reader has to read for the sets of `roles` (pipeline.frames_to_read); nothing in
    background mode, where no timer runs to follow it and nothing waits for the main thread: the
    sets are read in this process then."""
    if bpy.app.background:
        return []
    return pipeline.frames_to_read(settings, context, state.read_sets, roles)


def start_reading(requests, context, purpose=READ_TO_TRAIN):
    state.reading = pipeline.start_reading(requests, context)
    state.reading_for, state.reading_shown = purpose, None
    if not bpy.app.timers.is_registered(poll_reading):
        bpy.app.timers.register(poll_reading, first_interval=READ_POLL_INTERVAL_S, persistent=True)


def poll_reading():
    """Timer that follows the frame reader: the panel and the status bar show its count; when it is
    done, the sets it read are kept and what it read for goes on (training, or the model lookup)."""
    job = state.reading
    if job is None:
        return None
    job.poll()
    if not job.finished:
        if job.done != state.reading_shown:  # a redraw only when the count moved
            state.reading_shown = job.done
            if state.reading_for != READ_TO_LOOK_UP:
                show_status(progress_text.reading_status_line(job))
            redraw()
        return READ_POLL_INTERVAL_S
    state.reading = None
    if state.reading_for != READ_TO_LOOK_UP:
        show_status(None)
    if job.state == "done":
        for request in job.requests:
            state.read_sets[request.cache_key] = job.sets[request.key]
        if state.reading_for == READ_TO_TRAIN:
            _train_after_reading()
        elif state.reading_for == READ_TO_TRANSFER:
            _transfer_after_reading()
        else:
            refresh_model(bpy.context.scene)
    elif job.state == "failed" and state.reading_for != READ_TO_LOOK_UP:
        set_message("ERROR", f"Reading the animated sets failed: {job.error}")
        report_outside_operator("ERROR", f"Reading the animated sets failed: {job.error}")
    redraw()
    return None


def _train_after_reading():
    """Train's second half once the frame reader is done (from its timer, outside any operator)."""
    try:
        level, text = start_training(bpy.context)
    except user_errors() as error:
        level, text = "ERROR", str(error)
    show_message(level, text)
    report_outside_operator(level, text)
    if state.job is not None and not bpy.app.timers.is_registered(poll_job):
        bpy.app.timers.register(poll_job, first_interval=POLL_INTERVAL_S, persistent=True)


def show_message(level, text):
    """The panel's message for an operator report's level: a warning offers Train Anyway."""
    set_message("ERROR" if level == "ERROR" else level, text, offer=TRAIN_ANYWAY if level == "WARNING" else "")


def poll_job():
    """Timer that follows a job when no Train operator does (background mode, or after another file was
    opened during training): applies the worker's progress; returns None (stop) once it has finished."""
    job = state.job
    if job is None:
        return None
    follow(job)
    if not job.finished:
        return POLL_INTERVAL_S
    level, text = finish_job(job)
    report_outside_operator(level, text)
    push_undo("AutoDT training")
    return None


def finish_job(job):
    """Records how the job ended: the model in use and the panel's message. Returns the report (level,
    text). The job folder is already gone (worker_process removes it)."""
    status = job.status
    run, state.job, state.job_run = state.job_run, None, None
    show_status(None)
    state.window_progress.end()
    scene = bpy.data.scenes.get(state.job_scene) or bpy.context.scene
    if status.state == "done":
        scene.autodt.model_dir = job.model_dir
        # A training resumed after Cancel ran only its later stages: its time is not the preset's.
        if run is not None and "vae_source" in (status.result or {}).get("stages_run", ()):
            preset, size, started = run
            try:
                timings.record(os.path.dirname(job.model_dir), preset, size, time.monotonic() - started)
            except OSError:
                pass  # the hint stays an estimate
        level, text = "INFO", f"Training finished: the model {model_name(job.model_dir)} is ready"
    elif status.state == "cancelled":
        level, text = "WARNING", "Training cancelled; the finished stages are kept and the next Train goes on " \
                                 "from them"
    else:
        level, text = "ERROR", f"Training failed: {status.error}"
    set_message("ERROR" if level == "ERROR" else "INFO", text, scene)
    return level, text


def model_name(folder):
    """How the panel and its messages name a model folder (core/cache.py)."""
    return cache.model_name(folder)


def sets_changed(context, animation_only=False):
    """Update callback of the sets and options: what the panel said of the earlier ones goes at once
    (its message, a model of the models folder shown as ready, a lookup reading their frames); the
    saved model for the new ones is looked up a moment later. A change of the animation alone
    (`animation_only`) changes no model: only the message goes."""
    scene = context.scene
    settings = scene.autodt
    if state.job is None and (state.reading is None or looking_up()):
        if settings.message_text:
            set_message("", "", scene)
        if animation_only:
            return
        if _in_models_folder(settings, settings.model_dir):
            settings.model_dir = ""
    if state.reading is not None and state.reading_for == READ_TO_LOOK_UP:
        state.reading.cancel()
        state.reading = None
    if bpy.app.timers.is_registered(_recheck):
        bpy.app.timers.unregister(_recheck)
    bpy.app.timers.register(_recheck, first_interval=RECHECK_DELAY_S)


def _in_models_folder(settings, folder):
    """True for a model folder of the models folder (found for the sets, not loaded from elsewhere),
    and for one that is gone."""
    if not folder:
        return False
    path = os.path.abspath(bpy.path.abspath(folder))
    return not os.path.isdir(path) or os.path.dirname(path) == os.path.abspath(
        pipeline.models_dir(settings, bpy.context))


def _recheck():
    refresh_model(bpy.context.scene)
    return None


def looking_up():
    """True while the frame reader reads animated sets to find their model."""
    return state.reading is not None and state.reading_for == READ_TO_LOOK_UP


def refresh_model(scene):
    """Makes the model in use the one saved for exactly the scene's sets and options when there is one;
    forgets a model of the models folder that is not (it was trained for other sets or options). A model
    loaded from elsewhere (Load Model) is kept. Animated sets not read yet are first read by the frame
    reader in the background (no lookup in background mode, which has no panel to show it). Returns
    the model folder in use."""
    if scene is None or not hasattr(scene, "autodt"):
        return ""
    settings = scene.autodt
    try:
        requests = pipeline.frames_to_read(settings, bpy.context, state.read_sets)
    except InputError:
        requests = []  # sets that cannot train: saved_model says there is none
    if requests:
        if state.reading is None and state.job is None and not bpy.app.background:
            try:
                start_reading(requests, bpy.context, READ_TO_LOOK_UP)
            except (OSError, RuntimeError) as error:
                set_message("ERROR", f"cannot start reading the animated sets: {error}", scene)
        redraw()
        return settings.model_dir
    plan = pipeline.saved_model(settings, bpy.context, state.read_sets)
    state.set_sizes = timings.sizes(plan.source, plan.target) if plan is not None else None
    found = plan.folder if plan is not None and plan.ready else ""
    current = settings.model_dir
    if found:
        if found != current:
            settings.model_dir = found
    elif _in_models_folder(settings, current) and not (state.job is not None and state.job.model_dir == current):
        settings.model_dir = ""
    redraw()
    return settings.model_dir


def sync_point_caches():
    """Keeps the point cache files in step with the modifiers that play them (core/point_caches.py)
    after a transfer, Remove Results, undo, redo and opening a file. Returns the files moved away."""
    played = scene_io.played_point_caches()
    state.point_caches |= played
    try:
        return point_caches.reconcile(state.point_caches, played)
    except OSError as error:
        set_message("ERROR", f"cannot move a point cache file: {error}")
        return []


@persistent
def on_load_pre(*_):
    """Leaving a file saved as it is: no undo step can want the removed point caches any more (a file
    with unsaved changes keeps them: its saved state may play them, and opening it brings them back)."""
    if not bpy.data.is_dirty:
        try:
            point_caches.purge(state.point_caches, scene_io.played_point_caches())
        except OSError:
            pass  # they stay in their removed folder
    state.point_caches.clear()
    state.read_sets.clear()
    if state.reading is not None:  # it reads the objects of the file being left
        state.reading.cancel()
        state.reading = None
        show_status(None)
    if state.transfer is not None:  # it writes onto an object of the file being left
        cancel_transfer()


@persistent
def on_load(*_):
    for scene in bpy.data.scenes:
        if hasattr(scene, "autodt"):
            scene.autodt.message_level = scene.autodt.message_text = ""
            if scene.autodt.live_preview:
                scene.autodt.live_preview = False
    sync_point_caches()
    refresh_model(bpy.context.scene)


@persistent
def on_undo_redo_pre(*_):
    """Undo and redo bring back other objects than those a running transfer writes on: it stops first,
    taking away what it wrote."""
    if state.transfer is not None:
        state.after_undo_message = cancel_transfer()  # said once the undo has restored the panel's message


@persistent
def on_undo_redo(*_):
    """After undo or redo the settings are the restored ones: find their model when it has none; the
    point cache files follow the restored modifiers."""
    state.read_sets.clear()
    sync_point_caches()
    if state.after_undo_message:
        set_message("INFO", state.after_undo_message)
        report_outside_operator("WARNING", state.after_undo_message)
        state.after_undo_message = ""
    scene = bpy.context.scene
    if scene is not None and hasattr(scene, "autodt") and not scene.autodt.model_dir:
        refresh_model(scene)


#: Data-blocks whose change can change an animated set's frames.
_ANIMATED_DATA = ("Object", "Mesh", "Key", "Armature", "Action", "Curve", "Lattice")


@persistent
def on_depsgraph_update(scene, depsgraph):
    """Forgets the animated sets read when the scene's data changes (not for a change of the result
    object alone: transfers and the live preview write there). A frame change is no such update."""
    if not state.read_sets:
        return
    result = scene_io.result_object(scene.autodt) if hasattr(scene, "autodt") else None
    ignored = {result.name, result.data.name} if result is not None and result.type == "MESH" else set()
    if result is not None and result.type == "MESH" and result.data.shape_keys is not None:
        ignored.add(result.data.shape_keys.name)
    for update in depsgraph.updates:
        id_data = update.id.original if update.id is not None else None
        if (id_data is not None and type(id_data).__name__ in _ANIMATED_DATA and id_data.name not in ignored
                and (update.is_updated_geometry or update.is_updated_transform or isinstance(id_data, bpy.types.Action))):
            state.read_sets.clear()
            return


@persistent
def on_frame_change(scene, depsgraph=None):
    """The live preview: the result object shows the current frame's transfer."""
    settings = getattr(scene, "autodt", None)
    if settings is None or not settings.live_preview or state.previewing:
        return
    state.previewing = True
    started = time.perf_counter()
    steps = {}
    try:
        steps = pipeline.preview(settings, scene, depsgraph or bpy.context.evaluated_depsgraph_get())
    except user_errors() as error:
        settings.live_preview = False
        set_message("ERROR", str(error), scene)
    finally:
        state.previewing = False
    state.preview_seconds.append((time.monotonic(), time.perf_counter() - started, steps))
    del state.preview_seconds[:-1000]
    redraw()  # the message box names the frame


def preview_toggled(settings, context):
    """Update callback of Live Preview: on, hide earlier results and show this frame; off, remove the
    preview and show the results again."""
    target = scene_io.result_object(settings)
    if target is None or target.type != "MESH":
        if settings.live_preview:
            set_message("ERROR", "live preview: choose the mesh object that receives the result")
        return
    scene_io.set_results_muted(target, settings.live_preview)
    if settings.live_preview:
        set_message("", "")  # the box says which frame is previewed instead
        on_frame_change(settings.id_data, context.evaluated_depsgraph_get())
    else:
        scene_io.remove_preview(target)


class AUTODT_OT_train(bpy.types.Operator):
    """Train a model from the source and target sets in the background (Blender stays usable); when one was
    already trained for exactly these sets and options it is used at once"""
    bl_idname = "autodt.train"
    bl_label = "Train"
    # A modal operator while the job runs, as Blender's long jobs are: its end is an operator report
    # (the Info log, the status bar) and one undo step that holds the new model.
    bl_options = {"REGISTER", "UNDO"}

    anyway: bpy.props.BoolProperty(
        name="Anyway", default=False, options={"SKIP_SAVE"},
        description="Train even when a set has fewer different poses than training needs")

    @classmethod
    def poll(cls, context):
        return state.job is None and (state.reading is None or looking_up())

    def execute(self, context):
        try:
            level, text = start_training(context, anyway=self.anyway)
        except user_errors() as error:
            return fail(self, error)
        show_message(level, text)
        self.report({level}, text)
        if state.job is None:
            return {"FINISHED"}
        if bpy.app.background or context.window is None:  # no events: the caller polls, or a timer does
            bpy.app.timers.register(poll_job, first_interval=POLL_INTERVAL_S, persistent=True)
            return {"FINISHED"}
        self._timer = context.window_manager.event_timer_add(POLL_INTERVAL_S, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        job = state.job
        if job is None:
            self._stop_timer(context)
            return {"CANCELLED"}
        follow(job)
        if not job.finished:
            return {"PASS_THROUGH"}
        done = job.status.state == "done"
        level, text = finish_job(job)
        self._stop_timer(context)
        self.report({level}, text)
        return {"FINISHED"} if done else {"CANCELLED"}

    def cancel(self, context):
        """The window dropped this operator (another file was opened): a timer follows the job instead.
        The progress is ended here, in the window it was begun in; the timer's first look begins it
        again in the window the file brought."""
        self._stop_timer(context)
        state.window_progress.end()
        if state.job is not None and not bpy.app.timers.is_registered(poll_job):
            bpy.app.timers.register(poll_job, first_interval=POLL_INTERVAL_S, persistent=True)

    def _stop_timer(self, context):
        timer = getattr(self, "_timer", None)
        if timer is not None:
            context.window_manager.event_timer_remove(timer)
            self._timer = None


class AUTODT_OT_cancel(bpy.types.Operator):
    """Stop reading the animated sets, or training (the stages that finished are kept and the next Train goes on
    from them)"""
    bl_idname = "autodt.cancel"
    bl_label = "Cancel"

    @classmethod
    def poll(cls, context):
        return state.reading is not None or (state.job is not None and not state.job.cancel_requested)

    def execute(self, context):
        if state.reading is not None:
            reading, state.reading = state.reading, None
            reading.cancel()
            show_status(None)
            if reading.done < reading.total:
                text = f"Reading cancelled at frame {reading.done} of {reading.total}"
            else:  # the reader had read every frame; Blender was taking them in
                text = f"Reading cancelled after all {reading.total} frames were read, before they were taken in; " \
                       f"nothing was kept"
            set_message("INFO", text)
            self.report({"WARNING"}, text)
            return {"FINISHED"}
        state.job.cancel()
        set_message("INFO", "Cancelling training...")
        return {"FINISHED"}


class AUTODT_OT_load_model(bpy.types.Operator):
    """Choose a trained model folder to transfer with"""
    bl_idname = "autodt.load_model"
    bl_label = "Load Model"
    bl_options = {"REGISTER", "UNDO"}

    directory: bpy.props.StringProperty(subtype="DIR_PATH", description="The trained model's folder")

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
        text = (f"loaded {model_name(folder)}: source {info['source_vertices']} vertices, "
                f"target {info['target_vertices']} vertices")
        set_message("INFO", text)
        self.report({"INFO"}, text)
        return {"FINISHED"}


def _written_text(obj, written, point_cache):
    if point_cache:
        return f"wrote the point cache {os.path.basename(written[0])} and a Mesh Cache modifier on '{obj.name}'"
    return f"wrote {len(written)} shape keys to '{obj.name}'"


def run_transfer(context):
    """Transfers the settings' animation at once, in this process (background mode, where no timer runs to
    follow a transfer worker). Returns (level, message)."""
    settings = context.scene.autodt
    try:
        obj, written = pipeline.transfer(settings, context, settings.model_dir, known=state.read_sets)
    except user_errors() as error:
        return "ERROR", str(error)
    except OSError as error:
        return "ERROR", f"cannot write the result: {error}"
    if settings.output_kind == "POINT_CACHE":
        state.point_caches.add(os.path.normpath(written[0]))
        sync_point_caches()  # the file of a result it replaced goes
    return "INFO", _written_text(obj, written, settings.output_kind == "POINT_CACHE")


def start_transfer(context):
    """Starts the settings' transfer in the background (the animation read already); a timer follows it
    (poll_transfer). Returns (level, message)."""
    settings = context.scene.autodt
    try:
        run = pipeline.start_transfer(settings, context, known=state.read_sets)
    except user_errors() as error:
        return "ERROR", str(error)
    except OSError as error:
        return "ERROR", f"cannot start the transfer: {error}"
    state.transfer, state.transfer_shown = run, None
    if not bpy.app.timers.is_registered(poll_transfer):
        bpy.app.timers.register(poll_transfer, first_interval=READ_POLL_INTERVAL_S, persistent=True)
    return "INFO", f"Transferring {run.total} frames onto '{run.inputs.target_name}' in the background"


def poll_transfer():
    """Timer that follows the transfer: the panel and the status bar show how far it is; when it is done,
    its message, report and undo step."""
    run = state.transfer
    if run is None:
        return None
    run.poll()
    if not run.finished:
        shown = progress_text.transfer_status_line(run)
        if shown != state.transfer_shown:  # a redraw only when what is shown moved
            state.transfer_shown = shown
            show_status(shown)
            redraw()
        return WRITE_POLL_INTERVAL_S if run.phase == "writing" else READ_POLL_INTERVAL_S
    state.transfer = None
    show_status(None)
    scene = bpy.data.scenes.get(run.inputs.scene_name) or bpy.context.scene
    if run.phase == "done":
        obj, written = run.result
        point_cache = run.inputs.point_cache_folder is not None
        if point_cache:
            state.point_caches.add(os.path.normpath(written[0]))
            sync_point_caches()  # the file of a result it replaced goes
        level, text = "INFO", _written_text(obj, written, point_cache)
    else:  # a cancel says so itself (AUTODT_OT_cancel_transfer)
        level, text = "ERROR", f"Transfer failed: {run.error}"
    set_message(level, text, scene)
    report_outside_operator(level, text)
    if run.phase == "done":
        # In a moment of its own, after Blender has shown the new result: together they held the main
        # thread 1.2 s (0.58 s of processor time) for 250 keys of a 31k-vertex robot.
        bpy.app.timers.register(_push_transfer_undo, first_interval=WRITE_POLL_INTERVAL_S)
    redraw()
    return None


def _push_transfer_undo():
    push_undo("AutoDT Transfer")
    return None


def cancel_transfer():
    """Cancels the running transfer now; returns the message saying where it stopped."""
    run, state.transfer = state.transfer, None
    written = run.written
    computing = run.phase == "computing"
    run.cancel()
    show_status(None)
    if computing:
        return f"Transfer cancelled while the {run.total} frames were computed; nothing was written"
    return (f"Transfer cancelled at shape key {written} of {run.total}; the keys written were removed, "
            f"the result object is as it was")


def _transfer_after_reading():
    """Transfer's second half once the frame reader has read an animated animation (from its timer)."""
    level, text = start_transfer(bpy.context)
    set_message(level, text)
    report_outside_operator(level, text)


class AUTODT_OT_transfer(bpy.types.Operator):
    """Transfer the whole animation onto the result object: one shape key per frame, or one point cache
    file (see Output). It runs in the background (an animated object's frames are read first); Blender
    stays usable. Ends the live preview. One undo step"""
    bl_idname = "autodt.transfer"
    bl_label = "Transfer"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return state.transfer is None and (state.reading is None or state.reading_for == READ_TO_LOOK_UP)

    def execute(self, context):
        settings = context.scene.autodt
        if settings.live_preview:
            settings.live_preview = False
        if bpy.app.background:  # no timer runs: the transfer is done here and now
            level, text = run_transfer(context)
            if level == "ERROR":
                return fail(self, text)
            set_message(level, text)
            self.report({level}, text)
            return {"FINISHED"}
        try:
            requests = frames_to_read(settings, context, roles=("animation",))
            if requests:
                if state.reading is not None:  # a lookup: the transfer goes first
                    state.reading.cancel()
                    state.reading = None
                start_reading(requests, context, READ_TO_TRANSFER)
        except user_errors() as error:
            return fail(self, error)
        if requests:
            level, text = "INFO", f"Reading the frames of '{requests[0].object_name}'; the transfer follows"
        else:
            level, text = start_transfer(context)
            if level == "ERROR":
                return fail(self, text)
        set_message(level, text)
        self.report({level}, text)
        # Nothing changed yet: no undo step of its own (the transfer pushes one when it has written), so
        # that Ctrl-Z after it goes back to before the Transfer.
        return {"CANCELLED"}


class AUTODT_OT_cancel_transfer(bpy.types.Operator):
    """Stop the transfer: nothing it wrote stays, the result object is left as it was"""
    bl_idname = "autodt.cancel_transfer"
    bl_label = "Cancel"

    @classmethod
    def poll(cls, context):
        return state.transfer is not None and state.transfer.can_cancel

    def execute(self, context):
        text = cancel_transfer()
        set_message("INFO", text)
        self.report({"WARNING"}, text)
        return {"FINISHED"}


class AUTODT_OT_remove_results(bpy.types.Operator):
    """Remove Results: remove what AutoDT wrote on the result object (its shape keys with their animation,
    its Mesh Cache modifiers; the object's own shape keys stay), or On a Copy delete the copy the last
    Transfer made. One undo step"""
    bl_idname = "autodt.remove_results"
    bl_label = "Remove Results"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if state.transfer is not None:  # it is writing there
            return False
        settings = context.scene.autodt
        obj = pipeline.results_object(settings, context.scene)
        if settings.result_mode == "COPY":
            return obj is not None
        return obj is not None and obj.type == "MESH" and any(scene_io.result_names(obj))

    def execute(self, context):
        settings = context.scene.autodt
        if settings.live_preview:
            settings.live_preview = False
        obj = pipeline.results_object(settings, context.scene)
        state.point_caches |= scene_io.played_point_caches()
        if settings.result_mode == "COPY":
            name = obj.name
            scene_io.remove_copy(obj)
            settings.result_copy = None
            moved = sync_point_caches()
            text = f"deleted the copy '{name}' with its result"
        else:
            keys, modifiers = scene_io.remove_results(obj)
            moved = sync_point_caches()
            parts = [f"{keys} shape keys"] if keys else []
            parts += [f"{modifiers} Mesh Cache modifier{'s' if modifiers > 1 else ''}"] if modifiers else []
            text = f"removed {' and '.join(parts)} from '{obj.name}'"
        if moved:
            text += f"; {'their files' if len(moved) > 1 else 'its file'} moved to '{point_caches.REMOVED_FOLDER}'"
        set_message("INFO", text)
        self.report({"INFO"}, text)
        return {"FINISHED"}


class AUTODT_OT_mute_deformers(bpy.types.Operator):
    """Turn off the result object's own armature and other modifiers that would move the result again (its
    own animation then no longer moves it). One undo step"""
    bl_idname = "autodt.mute_deformers"
    bl_label = "Mute Them"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return bool(scene_io.moving_modifiers(_deformed_object(context)))

    def execute(self, context):
        obj = _deformed_object(context)
        names = scene_io.moving_modifiers(obj)
        scene_io.mute_modifiers(obj, names)
        text = f"turned off {', '.join(repr(n) for n in names)} on '{obj.name}': it no longer moves the result"
        set_message("INFO", text)
        self.report({"INFO"}, text)
        return {"FINISHED"}


class AUTODT_OT_use_point_cache(bpy.types.Operator):
    """Write the result as a point cache played after the object's own modifiers, which it then replaces"""
    bl_idname = "autodt.use_point_cache"
    bl_label = "Use Point Cache"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        context.scene.autodt.output_kind = "POINT_CACHE"
        text = "the result goes into a point cache played after the object's own modifiers: press Transfer"
        set_message("INFO", text)
        return {"FINISHED"}


def _deformed_object(context):
    """The object a shape-key result lands on, whose own modifiers may move it again: the remembered
    copy On a Copy (a new copy has the target's modifiers), else the result object."""
    settings = context.scene.autodt
    return pipeline.results_object(settings, context.scene) or scene_io.result_object(settings)


class AUTODT_OT_add_override(bpy.types.Operator):
    """Add this setting to the overrides with the preset's value, to edit there"""
    bl_idname = "autodt.add_override"
    bl_label = "Add Override"
    bl_options = {"REGISTER", "UNDO", "INTERNAL"}

    key: bpy.props.StringProperty(name="Key", description="The setting's key")
    value: bpy.props.StringProperty(name="Value", description="Its value in the current preset")
    meaning: bpy.props.StringProperty(name="Meaning", description="What it does")

    @classmethod
    def description(cls, context, properties):
        return f"{properties.meaning} (preset: {properties.value}). Click to add {properties.key}=" \
               f"{properties.value} to the overrides"

    def execute(self, context):
        settings = context.scene.autodt
        try:
            overrides = parse_overrides(settings.hyper)
        except InputError as error:
            return fail(self, error)
        if self.key not in overrides:
            settings.hyper = (settings.hyper.strip() + f" {self.key}={self.value}").strip()
        return {"FINISHED"}


class AUTODT_OT_dismiss(bpy.types.Operator):
    """Hide this message"""
    bl_idname = "autodt.dismiss"
    bl_label = "Dismiss"

    def execute(self, context):
        set_message("", "")
        return {"FINISHED"}


class AUTODT_OT_show_message(bpy.types.Operator):
    """Show the whole message"""
    bl_idname = "autodt.show_message"
    bl_label = "Whole Message"

    def invoke(self, context, event):
        return context.window_manager.invoke_popup(self, width=int(420 * context.preferences.system.ui_scale))

    def draw(self, context):
        from . import ui  # registered after this module
        ui.wrapped(self.layout, context, message(context.scene)[1], width=400 * context.preferences.system.ui_scale)

    def execute(self, context):
        return {"FINISHED"}


class AUTODT_OT_report(bpy.types.Operator):
    """Put a message in the Info log (how the end of training is reported)"""
    bl_idname = "autodt.report"
    bl_label = "AutoDT Report"
    bl_options = {"INTERNAL"}

    level: bpy.props.StringProperty(default="INFO")
    text: bpy.props.StringProperty()

    def execute(self, context):
        self.report({self.level}, self.text)
        return {"FINISHED"}


classes = (AUTODT_OT_train, AUTODT_OT_cancel, AUTODT_OT_load_model, AUTODT_OT_transfer, AUTODT_OT_cancel_transfer,
           AUTODT_OT_remove_results, AUTODT_OT_mute_deformers, AUTODT_OT_use_point_cache, AUTODT_OT_add_override,
           AUTODT_OT_dismiss, AUTODT_OT_show_message, AUTODT_OT_report)

_handlers = (("load_pre", on_load_pre), ("load_post", on_load), ("undo_pre", on_undo_redo_pre),
             ("redo_pre", on_undo_redo_pre), ("undo_post", on_undo_redo), ("redo_post", on_undo_redo),
             ("frame_change_post", on_frame_change),
             ("depsgraph_update_post", on_depsgraph_update))


def stop_job():
    """Stops a running job, transfer or frame reader and waits for its process to end (add-on disabled,
    Blender quitting; touches no bpy: at exit the window manager may be gone)."""
    if state.reading is not None:
        state.reading.cancel()
        state.reading = None
    if state.transfer is not None:
        state.transfer.stop_process()
        state.transfer = None
    if state.job is not None:
        state.job.cancel()
        try:
            state.job.wait(timeout=worker_process.CANCEL_GRACE_S + 2)
        except TimeoutError:
            state.job.kill()
        state.job = None


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    for name, handler in _handlers:
        getattr(bpy.app.handlers, name).append(handler)
    atexit.register(stop_job)


def unregister():
    atexit.unregister(stop_job)
    for name, handler in _handlers:
        handlers = getattr(bpy.app.handlers, name)
        if handler in handlers:
            handlers.remove(handler)
    for timer in (poll_job, poll_reading, poll_transfer, _push_transfer_undo, _recheck, _clear_left_status):
        if bpy.app.timers.is_registered(timer):
            bpy.app.timers.unregister(timer)
    state.window_progress.end()
    stop_job()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
