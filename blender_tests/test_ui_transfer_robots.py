"""Transfer in the background at robot size, in a real Blender window (run under xvfb-run by run.sh):
the robots scene made from ../shared/data/rigged (skipped with a message when it is absent), a model
trained on Xbot's and Ybot's shape keys (24,808 and 31,604 vertices), then Xbot's dance, 250 frames
read by the frame reader, transferred onto Ybot as shape keys.

- The Transfer panel and the status bar show the worker's steps with the time left; Cancel Transfer
  while it computes stops the worker within a second.
- Cancel Transfer while the keys are written stops within a second and takes them away: Ybot is as
  it was (its mesh, keys and coordinates).
- Transfer to the end: 250 keys, one undo step (Ctrl-Z gives Ybot back as it was). Blender's main
  thread is timed through it (ui_driver.MainThreadGaps), with no screenshot meanwhile (Blender works
  on a screenshot's image for a few seconds in threads of its own, which the main thread waits for).
Screenshots in build/blender_tests/shots/3[4-7]_robots_*.png."""

import hashlib
import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402
from ui_driver import check, screenshot, settings, wait_for  # noqa: E402

import bpy  # noqa: E402

SCENE = helpers.robots_scene_path()
if SCENE is None:
    print(f"SKIP test_ui_transfer_robots: needs the rigged robots in {os.path.abspath(helpers.RIGGED_DATA)}",
          flush=True)
    sys.stdout.flush()
    os._exit(0)

bpy.ops.wm.open_mainfile(filepath=SCENE)
helpers.enable_addon()
from autodt_blender import operators, progress_text, scene_io  # noqa: E402

FRAMES = 250
TRANSFER, CANCEL_TRANSFER = "bpy.ops.autodt.transfer()", "bpy.ops.autodt.cancel_transfer()"
#: The issue's target: the add-on never holds Blender's main thread longer than this. Checked as the
#: main thread's processor time in a hold, as test_ui_rigged does: on the shared 2-core machine a hold's
#: length adds the wait for a core and Blender's own redraw of the viewport (0.2-0.4 s alone at robot
#: size, software OpenGL), both printed.
LONGEST_HOLD_S = 0.5


def ybot():
    """What a cancelled transfer must leave as it was: Ybot's mesh, its keys with a digest of their
    coordinates, and the objects and meshes there are."""
    mesh = bpy.data.objects["Ybot"].data
    keys = [(kb.name, hashlib.sha256(scene_io.coordinates(kb.data).tobytes()).hexdigest())
            for kb in mesh.shape_keys.key_blocks]
    return mesh.name, keys, len(bpy.data.objects), len(bpy.data.meshes)


def result_count():
    return sum(1 for name, _ in ybot()[1] if name.startswith("autodt "))


def cancel_within_a_second(run, x, y):
    """Generator: clicks Cancel Transfer at (x, y); checks that the transfer stopped within a second and
    left Ybot as it was; returns the message."""
    return (yield from ui.cancel_transfer(run, x, y, lambda: ybot() == BEFORE[0]))


BEFORE = []


def steps():
    s = settings()
    s.models_dir, s.preset, s.hyper = helpers.temp_dir(), "tiny", helpers.TRAIN_OVERRIDES
    s.source.kind, s.source.object = "SHAPE_KEYS", bpy.data.objects["Xbot"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Ybot"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Xbot"]
    s.animation.use_scene_range = False
    s.animation.frame_start, s.animation.frame_end, s.animation.frame_step = 1, FRAMES, 1
    bpy.context.view_layer.objects.active = None  # no Item tab: AutoDT is the sidebar's third tab
    yield from ui.open_sidebar_tab()
    bpy.ops.autodt.train(anyway=True)  # 3 poses a side: fewer than the pose check asks for
    check((yield from wait_for(lambda: operators.state.job is None and s.model_dir, 1200)),
          f"training did not end with a model: {operators.message()}")
    BEFORE.append(ybot())
    ui.scroll_sidebar(20)  # the Transfer panel's end, where Transfer and then Cancel Transfer are
    yield 0.5

    # The worker's steps in the panel and the status bar; Cancel while it computes.
    yield from ui.press(TRANSFER)  # Xbot's frames are read first
    check((yield from wait_for(lambda: operators.state.transfer is not None, 300, 0.02)),
          f"Transfer did not start in the background: {operators.message()}")
    run = operators.state.transfer
    check(operators.message()[1] == f"Transferring {FRAMES} frames onto 'Ybot' in the background",
          f"message: {operators.message()}")
    check((yield from wait_for(lambda: run.job.status.stage == "transferring" or run.finished, 120, 0.05)),
          "the worker did not start transferring")
    check(run.phase == "computing", f"the transfer was {run.phase} {run.error}")
    check(threading.active_count() == 1, f"Python threads while transferring: {threading.enumerate()}")
    # The native transfer counts the frames it finished, a piece of 16 at a time, with the time left.
    check((yield from wait_for(lambda: run.job.status.iteration > 0 or run.phase != "computing", 120, 0.05)),
          "the worker counted no frame")
    check(run.phase == "computing", f"the transfer was {run.phase} before it counted a frame")
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("34_robots_transferring.png")
    screenshot("34_robots_transferring_statusbar.png", crop="statusbar")
    done = run.job.status.iteration
    what, left = progress_text.transfer_lines(run)
    check(done % 16 == 0 and 0 < done < FRAMES, f"frames counted: {done}")
    check(what == f"Frame {done} of {FRAMES}" and (left.startswith("About ") or left == "Almost done"),
          f"the Transfer box: {what} / {left}")
    line = progress_text.transfer_status_line(run)
    check(line.startswith(f"AutoDT: transferring frame {done} of {FRAMES}"), f"status line: {line}")
    x, y = yield from ui.find_button(CANCEL_TRANSFER, near=TRANSFER)
    check(run.phase == "computing", f"the transfer was {run.phase} before Cancel could be pressed")
    text = yield from cancel_within_a_second(run, x, y)
    check(text == f"Transfer cancelled while the {FRAMES} frames were computed; nothing was written", text)
    yield 0.5
    screenshot("35_robots_cancelled_computing.png")

    # Cancel while the keys are written: they go again.
    yield from ui.press(TRANSFER, near=CANCEL_TRANSFER)
    check((yield from wait_for(lambda: operators.state.transfer is not None, 300, 0.02)),
          f"Transfer did not start: {operators.message()}")
    run = operators.state.transfer
    x, y = yield from ui.find_button(CANCEL_TRANSFER, near=TRANSFER)  # while the worker computes
    check((yield from wait_for(lambda: run.written >= 40 or run.finished, 300, 0.02)), "no key was written")
    check(run.phase == "writing" and not run.finishing, f"the transfer was {run.phase} before Cancel was pressed")
    text = yield from cancel_within_a_second(run, x, y)
    check(text.startswith("Transfer cancelled at shape key ") and text.endswith(
        f" of {FRAMES}; the keys written were removed, the result object is as it was"), text)
    yield 0.5
    screenshot("36_robots_cancelled_writing.png")
    yield 5.0  # Blender is done with the screenshot's image

    # To the end, the main thread timed: 250 keys, one undo step.
    gaps = ui.MainThreadGaps()
    gaps.start()
    started = time.monotonic()
    yield from ui.press(TRANSFER, near=CANCEL_TRANSFER)
    check((yield from wait_for(lambda: operators.state.transfer is None and operators.message()[1].startswith("wrote"),
                               600)), f"Transfer did not write: {operators.message()}")
    took = time.monotonic() - started
    yield from gaps.settled()
    print(f"transfer of {FRAMES} frames at robot size: {took:.1f} s, the main thread's longest hold "
          f"{1000 * gaps.longest:.0f} ms, the most processor time in one {1000 * gaps.longest_cpu:.0f} ms, at a load "
          f"of {os.getloadavg()[0]:.1f}; holds over 0.3 s or 0.1 processor seconds: "
          f"{[h for h in gaps.holds if h[0] > 0.3 or h[1] > 0.1]}", flush=True)
    gaps.stop()
    check(operators.message()[1] == f"wrote {FRAMES} shape keys to 'Ybot'", f"message: {operators.message()}")
    check(result_count() == FRAMES, f"{result_count()} result keys on Ybot")
    check(ybot()[0] == BEFORE[0][0] and ybot()[2:] == BEFORE[0][2:], "the transfer left another mesh or object")
    check(gaps.longest_cpu < LONGEST_HOLD_S, f"the main thread worked {gaps.longest_cpu:.2f} s at once")
    yield 0.5
    screenshot("37_robots_transferred.png")
    ui.key("Z", ctrl=True)
    yield 2.0
    check(ybot() == BEFORE[0], f"Ctrl-Z left {result_count()} result keys on Ybot")


ui.run(steps, timeout_s=1500)
