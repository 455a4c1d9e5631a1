"""The panel in a real Blender window at 1600 x 1000, default sidebar width (run under xvfb-run by
run.sh), every button pressed as a person does (found on screen, clicked; ui_driver.press): the
sidebar tab, Train through the background worker with its progress in the panel, the status bar and
the window manager, Cancel, training to the end reported in the Info log, Transfer, Ctrl-Z and
Ctrl-Shift-Z pressed as keys (the model and the message follow undo and redo), Remove Results, the
point-cache output, Preview while the animation plays (Space), Bake, a file reopened finding its
model, a changed option forgetting it, a long message and Dismiss. Screenshots of each state go to
build/blender_tests/shots/ for a person to look at."""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402
from ui_driver import check, screenshot, settings  # noqa: E402

import bpy  # noqa: E402

helpers.open_sample_scene()
helpers.enable_addon()
from autodt_blender import operators, scene_io  # noqa: E402
from autodt_blender.core import point_caches  # noqa: E402

MODELS = helpers.temp_dir()
TRAIN, CANCEL, TRANSFER = "bpy.ops.autodt.train()", "bpy.ops.autodt.cancel()", "bpy.ops.autodt.transfer()"
REMOVE, DISMISS = "bpy.ops.autodt.remove_results()", "bpy.ops.autodt.dismiss()"
PREVIEW = 'bpy.data.scenes["Scene"].autodt.live_preview'  # Bake is Transfer's button while it is on


def configure():
    s = settings()
    s.source.kind, s.source.object = "SHAPE_KEYS", bpy.data.objects["Tube"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Bar"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Tube"]
    s.preset = "tiny"
    s.models_dir = MODELS


def result_keys():
    keys = bpy.data.objects["Bar"].data.shape_keys.key_blocks
    return [k for k in keys if k.name.startswith("autodt ") and k.name != scene_io.PREVIEW_KEY]


def evaluated_coords(obj):
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    try:
        return list(scene_io.coordinates(mesh.vertices))
    finally:
        evaluated.to_mesh_clear()


def largest_difference(a, b):
    return max(abs(x - y) for x, y in zip(a, b))


def transfer():
    """Generator: presses Transfer (Bake while previewing) and waits until it has written: the
    animation's frames are read in the background first when they are not read yet (undo forgets them)."""
    operators.set_message("", "")
    yield from ui.press(TRANSFER)
    written = lambda: operators.message()[1].startswith("wrote")  # noqa: E731
    deadline = time.monotonic() + 60
    while not written() and time.monotonic() < deadline:
        yield 0.1
    check(written(), f"Transfer did not write: {operators.message()}")
    check(bpy.ops.autodt.transfer.poll(), "Transfer stays disabled after it wrote")


def steps():
    configure()
    yield from ui.open_sidebar_tab()
    screenshot("01_idle.png")
    from autodt_blender import ui as panel
    _, _, sidebar = ui.view3d()
    print(f"sidebar {sidebar.width} px, ui scale {bpy.context.preferences.system.ui_scale}, "
          f"'wrote 48 shape keys' {panel._text_width('wrote 48 shape keys'):.0f} px", flush=True)

    # Train, watch the progress arrive in the panel and the status bar, cancel.
    settings().hyper = "vae.iterations=100000"  # long: this run is cancelled
    yield from ui.press(TRAIN)
    job = operators.state.job
    check(job is not None, f"no job after Train: {operators.message()}")
    while job.status.stage in ("", "prepare") and not job.finished:
        yield 0.1
    check(not job.finished, f"training ended before its second stage: {job.status.state} {job.status.error}")
    yield 1.0
    shown = operators.state.window_progress.value
    check(shown is not None and shown >= 20, f"the window manager's progress at stage 2 of 6: {shown}")
    screenshot("02_training.png")
    screenshot("02_training_statusbar.png", crop="statusbar")
    # Another workspace shows the same line (a poll later).
    layout = ui.window().workspace
    ui.window().workspace = bpy.data.workspaces["Animation"]
    yield 1.0
    screenshot("02_training_animation_workspace.png", crop=None)
    ui.window().workspace = layout
    yield 0.5
    x, y = yield from ui.find_button(CANCEL)
    cancel_at = yield from ui.click(x, y)
    exited = None
    while operators.state.job is not None:
        if exited is None and job.process.poll() is not None:
            exited = time.monotonic() - cancel_at
        yield 0.05
    took = time.monotonic() - cancel_at
    exited = took if exited is None else exited  # it exited and was settled between two looks
    print(f"cancel took {took:.2f} s, the worker exited after {exited} s (load: {os.getloadavg()[0]:.1f})",
          flush=True)
    # Measured from the press: 0.45-0.75 s at a load of 4 (the worker stops within 0.3 s; the timer
    # polls every 0.2 s). A redraw in software OpenGL on a loaded machine can hold the timers back.
    check(exited < 3.0, f"the worker ran {exited:.1f} s after Cancel")
    check(took < 4.0, f"cancel took {took:.1f} s")
    check(job.status.state == "cancelled", f"state after cancel: {job.status.state}")
    check(not os.path.exists(job.folder), "the job folder stayed")
    check(not operators.state.window_progress.shown, "the window manager's progress stayed after Cancel")
    log = yield from ui.info_log()
    check("Training cancelled" in log, f"the cancel is not in the Info log: {log!r}")
    yield 0.3
    screenshot("03_cancelled.png")

    # Train to the end: reported in the Info log, the model ready.
    settings().hyper = helpers.TRAIN_OVERRIDES
    yield from ui.press(TRAIN)
    check(operators.state.job is not None, f"Train did not start again: {operators.message()}")
    while operators.state.job is not None:
        yield 0.2
    model = settings().model_dir
    check(model, f"no model after training: {operators.message()}")
    check(not operators.state.window_progress.shown, "the window manager's progress stayed after training")
    log = yield from ui.info_log()
    check("Training finished: the model Tube to Bar, Tiny is ready" in log,
          f"the end of training is not in the Info log: {log!r}")
    yield 0.3
    screenshot("04_trained.png")

    # Transfer (one undo step), then Ctrl-Z and Ctrl-Shift-Z as keys.
    yield from transfer()
    check(len(result_keys()) == helpers.FRAMES, f"expected a result key per frame: {operators.message()}")
    bpy.context.scene.frame_set(20)
    frame20 = list(scene_io.coordinates(result_keys()[19].data))
    yield 0.5
    screenshot("05_transferred.png")
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("05_transferred_scrolled.png")
    ui.scroll_sidebar(-20)
    ui.key("Z", ctrl=True)
    yield 1.0  # the panels slide into place after the message's change
    check(len(result_keys()) == 0, f"after Ctrl-Z the Bar still has {len(result_keys())} result keys")
    check(settings().model_dir == model, f"Ctrl-Z forgot the model: '{settings().model_dir}'")
    check(operators.message()[1].startswith("Training finished"), f"message after undo: {operators.message()}")
    screenshot("06_undone.png")
    ui.key("Z", ctrl=True, shift=True)
    yield 0.5
    check(len(result_keys()) == helpers.FRAMES, "Ctrl-Shift-Z did not bring the result back")
    check(operators.message()[1] == f"wrote {helpers.FRAMES} shape keys to 'Bar'", f"after redo: {operators.message()}")

    # Remove Results: one undo step.
    yield from ui.press(REMOVE)
    check(len(result_keys()) == 0, f"Remove Results left keys: {operators.message()}")
    check(len(bpy.data.objects["Bar"].data.shape_keys.key_blocks) == helpers.SHAPES, "Remove Results took own keys")
    ui.key("Z", ctrl=True)
    yield 0.5
    check(len(result_keys()) == helpers.FRAMES, "undo of Remove Results did not restore the keys")
    yield from ui.press(REMOVE)
    check(len(result_keys()) == 0, "Remove Results after undo left keys")

    # Point cache: one .pc2 file and a Mesh Cache modifier that plays the same result.
    settings().output_kind = "POINT_CACHE"
    yield from transfer()
    bar = bpy.data.objects["Bar"]
    modifier = bar.modifiers.get("AutoDT Tube")
    check(modifier is not None and modifier.type == "MESH_CACHE", "no Mesh Cache modifier")
    check(os.path.isfile(bpy.path.abspath(modifier.filepath)), f"no point cache file {modifier.filepath}")
    check(len(result_keys()) == 0, "the point cache also wrote keys")
    bpy.context.scene.frame_set(20)
    difference = largest_difference(evaluated_coords(bar), frame20)
    check(difference < 1e-4, f"the point cache at frame 20 differs from the shape key result by {difference}")
    yield 0.5
    screenshot("07_point_cache.png")
    cache_file = scene_io.point_cache_path(bar, modifier)
    removed_file = point_caches.removed_path(cache_file)
    yield from ui.press(REMOVE)
    check(not bar.modifiers, "Remove Results left the modifier")
    check(not os.path.exists(cache_file) and os.path.isfile(removed_file),
          f"Remove Results did not move the point cache aside: {operators.message()}")
    # The file follows the modifier through undo and redo.
    ui.key("Z", ctrl=True)
    yield 0.5
    bar = bpy.data.objects["Bar"]
    check(bar.modifiers.get("AutoDT Tube") is not None and os.path.isfile(cache_file),
          "undo of Remove Results did not bring back the modifier and its point cache")
    ui.key("Z", ctrl=True, shift=True)
    yield 0.5
    bar = bpy.data.objects["Bar"]
    check(not bar.modifiers and not os.path.exists(cache_file) and os.path.isfile(removed_file),
          "redo of Remove Results left the modifier or its point cache")
    settings().output_kind = "SHAPE_KEYS"

    # Live preview: the result follows the current frame without keys, also while playing.
    yield from ui.press(PREVIEW)
    check(settings().live_preview, f"Preview did not turn on: {operators.message()}")
    bpy.context.scene.frame_set(20)
    preview = bar.data.shape_keys.key_blocks.get(scene_io.PREVIEW_KEY)
    check(preview is not None, "no preview")
    difference = largest_difference(scene_io.coordinates(preview.data), frame20)
    check(difference < 1e-4, f"the preview at frame 20 differs from the transfer by {difference}")
    check(len(result_keys()) == 0, "the preview wrote keys")
    operators.state.preview_seconds.clear()
    first = bpy.context.scene.frame_current
    bpy.context.scene.sync_mode = "NONE"  # every frame: Xvfb has no audio device to sync to
    ui.key("SPACE")  # play
    played_from = time.monotonic()
    yield 0.5
    check(bpy.context.screen.is_animation_playing, "Space did not start playback")
    # Software GL under Xvfb redraws slowly: wait for a few frames rather than a fixed time.
    while len(operators.state.preview_seconds) < 5 and time.monotonic() - played_from < 60:
        yield 0.2
    ui.key("SPACE")  # stop (the frame stays)
    played = time.monotonic() - played_from
    frames = len(operators.state.preview_seconds)
    check(settings().live_preview, f"the preview went off: {operators.message()}")
    check(frames >= 5, f"only {frames} previewed frames in {played:.1f} s of playback (frame {first} -> "
                       f"{bpy.context.scene.frame_current})")
    mean_ms = 1000 * sum(s for _, s, _ in operators.state.preview_seconds) / frames
    print(f"live preview while playing ({len(bar.data.vertices)} vertices): {frames / played:.1f} fps, "
          f"{mean_ms:.1f} ms per frame in the handler", flush=True)
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("08_preview.png")
    ui.scroll_sidebar(-20)
    yield 0.3
    yield from transfer()  # the button reads Bake
    check(not settings().live_preview and bar.data.shape_keys.key_blocks.get(scene_io.PREVIEW_KEY) is None,
          "Bake left the preview on")
    check(len(result_keys()) == helpers.FRAMES, "Bake did not write the keys")

    # A new session: the saved file has no model recorded, opening it finds the one for these sets.
    settings().model_dir = ""
    path = os.path.join(MODELS, "reopened.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    yield 1.0  # the window's screen is rebuilt after the load; touching it before crashes Blender 3.4
    yield from ui.open_sidebar_tab()
    check(settings().model_dir == model, f"reopening did not find the model: '{settings().model_dir}'")
    screenshot("09_reopened.png")

    # Another seed has no model: the panel says so; back to the trained seed finds it again.
    def wait_for(condition, seconds=30):
        deadline = time.monotonic() + seconds
        while not condition() and time.monotonic() < deadline:
            yield 0.2

    settings().seed = 7
    yield from wait_for(lambda: settings().model_dir == "")
    check(settings().model_dir == "", "a model for another seed is still shown as ready")
    screenshot("10_other_seed.png")
    settings().seed = 0
    yield from wait_for(lambda: settings().model_dir == model)
    check(settings().model_dir == model, "the model was not found again")

    # The Advanced panel (closed by default) and its list of settings, opened by clicks on their headers.
    yield 0.5
    yield from ui.click(*ui.last_panel_header())
    ui.scroll_sidebar(40)  # to the end: its last child's header is the sidebar's lowest row
    yield 0.5
    yield from ui.click(*ui.bottom_of_sidebar())
    yield 0.5
    screenshot("12_advanced.png")
    ui.scroll_sidebar(40)
    yield 0.5
    screenshot("12_advanced_scrolled.png")
    ui.scroll_sidebar(-40)

    # A long message wraps to the sidebar and keeps Dismiss on its first line.
    operators.set_message("ERROR", "the model was trained for other meshes: its source has 530 vertices but the "
                                   "animation ('Bar') ('Basis') has 254; choose the animation of the source "
                                   "character or train a model for these characters")
    yield 0.5
    screenshot("11_long_error.png")
    yield from ui.press(DISMISS)
    check(operators.message() == ("", ""), f"Dismiss left the message: {operators.message()}")
    yield 0.5  # the panels slide up into the message's place
    screenshot("13_dismissed.png")


ui.run(steps)
