"""Transfer in the background, in a real Blender window (run under xvfb-run by run.sh), at the sample
scene: Transfer pressed as a person does starts the transfer worker, the Transfer panel and the status
bar show how far it is, the result arrives as one undo step (Ctrl-Z and Ctrl-Shift-Z pressed as keys),
Cancel Transfer pressed while the worker computes a long animation stops it within a second and leaves
the result object as it was. Blender's main thread is timed through the first transfer (ui_driver.MainThreadGaps),
with no screenshot meanwhile: Blender works on a screenshot's image for a few seconds after it, in
threads of its own that the main thread waits for (0.5-0.9 s holds with 0.01 s of the main thread's
processor time, measured). The add-on runs no Python thread meanwhile. Screenshots in
build/blender_tests/shots/3*_transfer_*.png (the progress in the panel: test_ui_transfer_robots.py); the robots at 250 frames are test_ui_transfer_robots.py."""

import os
import sys
import threading

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402
from ui_driver import check, screenshot, settings, wait_for  # noqa: E402

import bpy  # noqa: E402

helpers.open_sample_scene()
helpers.enable_addon()
from autodt_blender import operators, progress_text, scene_io  # noqa: E402

TRANSFER, CANCEL_TRANSFER = "bpy.ops.autodt.transfer()", "bpy.ops.autodt.cancel_transfer()"
#: The issue's target: the add-on never holds Blender's main thread longer than this. Checked as the main
#: thread's processor time in a hold: the hold's length on the shared 2-core machine adds the wait for a
#: core and Blender's own drawing of the result (a redraw of the viewport alone holds it 0.2-0.3 s at a
#: load of 2.5, software OpenGL), both printed.
LONGEST_HOLD_S = 0.5
#: Frames of the animation whose transfer is cancelled (the Tube keeps its last pose after frame 48):
#: 2000 were computed in 2 s, sooner than Cancel Transfer was found and pressed.
LONG_ANIMATION = 6000


def bar_keys():
    """(mesh name, [(key name, coordinates)]) of the result object: what a cancelled transfer keeps."""
    mesh = bpy.data.objects["Bar"].data
    blocks = mesh.shape_keys.key_blocks if mesh.shape_keys else []
    return mesh.name, [(kb.name, list(scene_io.coordinates(kb.data))) for kb in blocks]


def result_count():
    return sum(1 for name, _ in bar_keys()[1] if name.startswith("autodt "))


def steps():
    s = settings()
    s.source.kind, s.source.object = "SHAPE_KEYS", bpy.data.objects["Tube"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Bar"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Tube"]
    s.preset, s.models_dir, s.hyper = "tiny", helpers.temp_dir(), helpers.TRAIN_OVERRIDES
    yield from ui.open_sidebar_tab()
    bpy.ops.autodt.train()
    check((yield from wait_for(lambda: operators.state.job is None and s.model_dir, 300)),
          f"training did not end with a model: {operators.message()}")
    yield 0.5
    before = bar_keys()

    # Transfer: the worker computes, the panel and the status bar say so, the keys arrive.
    gaps = ui.MainThreadGaps()
    gaps.start()
    yield from ui.press(TRANSFER)  # the Tube's frames are read first (by the frame reader)
    check((yield from wait_for(lambda: operators.state.transfer is not None, 60, 0.02)),
          f"Transfer did not start in the background: {operators.message()}")
    run = operators.state.transfer
    check(operators.message()[1] == f"Transferring {helpers.FRAMES} frames onto 'Bar' in the background",
          f"message: {operators.message()}")
    check(threading.active_count() == 1, f"Python threads while transferring: {threading.enumerate()}")
    line = progress_text.transfer_status_line(run)
    check(line.startswith("AutoDT: ") and "frame" in line, f"status line while transferring: {line}")
    check((yield from wait_for(lambda: operators.state.transfer is None, 120)), "the transfer did not end")
    check(run.phase == "done", f"transfer: {run.phase} {run.error}")
    check(operators.message()[1] == f"wrote {helpers.FRAMES} shape keys to 'Bar'", f"message: {operators.message()}")
    check(result_count() == helpers.FRAMES, f"{result_count()} result keys on Bar")
    check(not [o for o in bpy.data.objects if o.name.endswith("(autodt writing)")], "the writing object stayed")
    check(not os.path.exists(run.job.folder), "the transfer folder stayed")
    yield from gaps.settled()
    print(f"transfer of {helpers.FRAMES} frames at the sample scene: the main thread's longest hold "
          f"{1000 * gaps.longest:.0f} ms, the most processor time in one {1000 * gaps.longest_cpu:.0f} ms, at a load "
          f"of {os.getloadavg()[0]:.1f}; holds over 0.1 s: {gaps.holds}", flush=True)
    check(gaps.longest_cpu < LONGEST_HOLD_S, f"the main thread worked {gaps.longest_cpu:.2f} s at once while "
                                             f"transferring")
    gaps.stop()
    yield 0.5
    screenshot("30_transfer_done.png")

    # One undo step: Ctrl-Z takes the whole result away, Ctrl-Shift-Z brings it back.
    written = bar_keys()
    ui.key("Z", ctrl=True)
    yield 1.0
    check(bar_keys() == before, f"Ctrl-Z left {result_count()} result keys")
    ui.key("Z", ctrl=True, shift=True)
    yield 1.0
    check(bar_keys() == written, f"Ctrl-Shift-Z brought back {result_count()} result keys")

    # Cancel while the worker computes (a long animation: the sample scene's 48 frames are computed in
    # a moment): it stops within a second; the earlier result stays as it was.
    animation = settings().animation  # undo and redo replaced the scene's data: `s` is gone
    animation.use_scene_range = False
    animation.frame_start, animation.frame_end, animation.frame_step = 1, LONG_ANIMATION, 1
    ui.scroll_sidebar(20)  # the Transfer panel's end, where Transfer and then Cancel Transfer are
    yield 0.5
    yield from ui.press(TRANSFER)  # its frames are read first
    check((yield from wait_for(lambda: operators.state.transfer is not None, 120, 0.02)),
          f"Transfer did not start: {operators.message()}")
    run = operators.state.transfer
    ui.scroll_sidebar(20)
    x, y = yield from ui.find_button(CANCEL_TRANSFER, near=TRANSFER)
    check(run.phase == "computing", f"the transfer was {run.phase} before Cancel could be pressed")
    text = yield from ui.cancel_transfer(run, x, y, lambda: bar_keys() == written)
    check(text == f"Transfer cancelled while the {LONG_ANIMATION} frames were computed; nothing was written",
          f"after Cancel: {text}")
    yield 0.5
    screenshot("31_transfer_cancelled.png")


ui.run(steps)
