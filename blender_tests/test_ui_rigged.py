"""Rigged characters in the panel, in a real Blender window (run under xvfb-run by run.sh): the robots
scene made from ../shared/data/rigged (skipped with a message when it is absent), Xbot dancing on its
rig as the animated source and the hidden "Ybot truth" on its own rig as the animated target, 250
frames each (24.8k and 31.6k vertices).

- The model lookup starts reading their frames in the background as soon as the sets are chosen;
  Train takes that reading over, the panel and the status bar count the frames with the time left,
  Cancel stops it mid-read. Read again to the end, training starts on 250 + 250 shapes (cancelled at
  once). Blender's main thread is timed throughout (ui_driver.MainThreadGaps); the add-on runs no
  Python thread meanwhile (core/slices.py).
- Frames past the end of Xbot's action: Train warns, naming the object and the frames its animation
  covers, and offers Train Anyway.
- A result object with its own armature ("Ybot truth"): the Transfer panel says so; Mute It (one undo
  step) and Use Point Cache.
Screenshots in build/blender_tests/shots/2*_rigged_*.png."""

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
    print(f"SKIP test_ui_rigged: needs the rigged robots in {os.path.abspath(helpers.RIGGED_DATA)}", flush=True)
    sys.stdout.flush()
    os._exit(0)

bpy.ops.wm.open_mainfile(filepath=SCENE)
helpers.enable_addon()
from autodt_blender import operators, progress_text, scene_io  # noqa: E402
from autodt_blender import ui as panel  # noqa: E402

MODELS = helpers.temp_dir()
FRAMES = 250
TRAIN, CANCEL = "bpy.ops.autodt.train()", "bpy.ops.autodt.cancel()"
TRAIN_ANYWAY = "bpy.ops.autodt.train(anyway=True)"
MUTE, POINT_CACHE = "bpy.ops.autodt.mute_deformers()", "bpy.ops.autodt.use_point_cache()"
#: The issue's target: the add-on never holds Blender's main thread longer than this while reading or training.
LONGEST_HOLD_S = 0.5


def animated(spec, name, first, last):
    spec.kind, spec.object = "ANIMATION", bpy.data.objects[name]
    spec.use_scene_range = False
    spec.frame_start, spec.frame_end, spec.frame_step = first, last, 1


def steps():
    gaps = ui.MainThreadGaps()
    gaps.start()
    s = settings()
    s.preset, s.models_dir = "tiny", MODELS
    animated(s.source, "Xbot", 1, FRAMES)
    animated(s.target, "Ybot truth", 1, FRAMES)
    bpy.context.view_layer.objects.active = None  # no Item tab: AutoDT is the sidebar's third tab
    yield from ui.open_sidebar_tab()

    # Choosing the sets starts the model lookup, which reads their frames in the background.
    check((yield from wait_for(lambda: operators.state.reading is not None, 10)), "no lookup read after the sets")
    check(operators.looking_up(), f"the reading is not a lookup: {operators.state.reading_for}")
    check(panel.message_now(bpy.context)[1].startswith("Looking for a model of these sets"),
          f"the message box while looking up: {panel.message_now(bpy.context)}")
    yield 1.0
    screenshot("20_rigged_looking_up.png")

    # Train takes the reading over: the panel and the status bar count the frames.
    yield from ui.press(TRAIN)
    reading = operators.state.reading
    check(reading is not None and operators.state.reading_for == operators.READ_TO_TRAIN,
          f"Train did not take the reading over: {operators.message()}")
    check(not reading.finished, f"the reading ended early: {reading.state} {reading.error}")
    check((yield from wait_for(lambda: reading.done >= 40 or reading.finished, 120)),
          "the reader counts no frames")
    check(not reading.finished, f"the reading ended early: {reading.state} {reading.error}")
    check(threading.active_count() == 1, f"Python threads while reading: {threading.enumerate()}")
    yield 0.3
    screenshot("21_rigged_reading.png")
    screenshot("21_rigged_reading_statusbar.png", crop="statusbar")
    line = progress_text.reading_status_line(reading)
    check(line.startswith("AutoDT: reading frame ") and f" of {FRAMES}, " in line and "left" in line,
          f"status line while reading: {line}")
    x, y = yield from ui.find_button(CANCEL, near=TRAIN)
    pressed = yield from ui.click(x, y)
    check((yield from wait_for(lambda: operators.state.reading is None, 5, 0.02)), "Cancel did not stop the reading")
    took = time.monotonic() - pressed
    check(reading.state == "cancelled" and reading.process.poll() is not None, f"reader after Cancel: {reading.state}")
    check(not os.path.exists(reading.folder), "the read folder stayed after Cancel")
    level, text = operators.message()
    check(text.startswith("Reading cancelled at frame ") and text.endswith(f" of {FRAMES}"), f"after Cancel: {text}")
    print(f"cancel mid-read: stopped {took:.2f} s after the click, at frame {reading.done} of {FRAMES}", flush=True)
    yield 0.5
    screenshot("22_rigged_read_cancelled.png")

    # Read again to the end: training starts on every frame; the main thread stays free meanwhile.
    gaps.start()
    yield from ui.press(TRAIN, near=CANCEL)
    reading = operators.state.reading
    check(reading is not None, f"Train did not read again: {operators.message()}")
    started = time.monotonic()
    check((yield from wait_for(lambda: operators.state.reading is None, 400, 0.2)), "the reading did not end")
    read_s = time.monotonic() - started
    check(reading.state == "done", f"reading: {reading.state} {reading.error}")
    check((yield from wait_for(lambda: operators.state.job is not None, 5)), f"no training: {operators.message()}")
    level, text = operators.message()
    check(text == f"training on {FRAMES} source and {FRAMES} target shapes in the background", f"message: {text}")
    yield from gaps.settled()
    read_hold, read_hold_cpu, holds = gaps.longest, gaps.longest_cpu, [h for h in gaps.holds if h[0] > 0.3 or h[1] > 0.1]
    check(threading.active_count() == 1, f"Python threads while training: {threading.enumerate()}")
    yield 1.0
    screenshot("23_rigged_training.png")
    yield from ui.press(CANCEL)
    check((yield from wait_for(lambda: operators.state.job is None, 10)), "training did not stop")
    print(f"read 2 x {FRAMES} frames (24808 and 31604 vertices) in {read_s:.1f} s at a load of "
          f"{os.getloadavg()[0]:.1f}; the main thread's longest hold {1000 * read_hold:.0f} ms, the most processor "
          f"time in one {1000 * read_hold_cpu:.0f} ms; holds over 0.3 s or 0.1 processor seconds (seconds, processor "
          f"seconds, when): {holds}",
          flush=True)
    # Processor time: on the shared 2-core machine a hold's length is mostly the wait for a core.
    check(read_hold_cpu < LONGEST_HOLD_S, f"the main thread worked {read_hold_cpu:.2f} s at once while reading and "
                                          f"starting training")

    # Frames past the end of Xbot's action: one pose; Train warns and offers Train Anyway.
    animated(s.source, "Xbot", 400, 420)
    check((yield from wait_for(lambda: operators.state.reading is None and ("Xbot", tuple(range(400, 421)))
                               in operators.state.read_sets, 60)), "the lookup did not read frames 400-420")
    yield from ui.press(TRAIN)
    check((yield from wait_for(lambda: operators.message()[0] == "WARNING", 30)), f"no warning: {operators.message()}")
    check(operators.state.job is None, "training started despite the warning")
    text = operators.message()[1]
    check(text.startswith("source set: 'Xbot' shows only 1 different pose in frames 400-420 (training needs at "
                          "least 5): its animation covers frames 0-335 only"), f"warning: {text}")
    yield 0.5
    yield from ui.find_button(TRAIN_ANYWAY)
    screenshot("24_rigged_pose_warning.png")

    # A result object with its own armature: the Transfer panel says so and offers the fixes.
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Ybot"]
    s.result_object = bpy.data.objects["Ybot truth"]
    operators.push_undo("the sets chosen")  # as the panel's fields would: Ctrl-Z below undoes Mute only
    truth = bpy.data.objects["Ybot truth"]
    check(scene_io.moving_modifiers(truth) == ["Armature"], f"moving modifiers: {scene_io.moving_modifiers(truth)}")
    yield 0.5
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("25_rigged_deformers.png")
    ui.scroll_sidebar(-20)
    yield 0.3
    yield from ui.press(MUTE)
    check(not truth.modifiers["Armature"].show_viewport, f"Mute did not mute the armature: {operators.message()}")
    check(operators.message()[1] == "turned off 'Armature' on 'Ybot truth': it no longer moves the result",
          f"after Mute: {operators.message()}")
    ui.key("Z", ctrl=True)
    yield 0.5
    truth = bpy.data.objects["Ybot truth"]
    check(truth.modifiers["Armature"].show_viewport, "Ctrl-Z did not bring the armature back")
    check(settings().result_object == truth, "Ctrl-Z undid more than Mute")
    yield from ui.press(POINT_CACHE)
    check(settings().output_kind == "POINT_CACHE", "Use Point Cache did not switch the output")
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("26_rigged_point_cache.png")
    gaps.stop()


ui.run(steps)
