"""How long the add-on holds Blender's main thread at robot size, in a real window (under xvfb-run):
the robots scene's shape keys (Xbot's 3 and Ybot's 3, 24,808 and 31,604 vertices) trained with the
tiny preset and the tests' short iteration counts, then Transfer of Xbot's dance, FRAMES frames read
by the frame reader, transferred by the transfer worker and written as shape keys onto Ybot.
ui_driver.MainThreadGaps times the main thread through training and through Transfer; the phases of
the transfer (reading, computing in the worker, writing the keys) are timed on their own. Prints one
line per phase.

    xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup --enable-event-simulate \
        --python blender_tests/bench_transfer_hold.py [-- FRAMES]"""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402
from ui_driver import check, wait_for  # noqa: E402

import bpy  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
FRAMES = int(args[0]) if args else 250
bpy.ops.wm.open_mainfile(filepath=helpers.robots_scene_path())
helpers.enable_addon()
from autodt_blender import operators  # noqa: E402


def report(what, gaps, seconds):
    print(f"{what}: {seconds:.1f} s at a load of {os.getloadavg()[0]:.1f}; the main thread's longest hold "
          f"{1000 * gaps.longest:.0f} ms, the most processor time in one {1000 * gaps.longest_cpu:.0f} ms; holds over "
          f"0.3 s or 0.1 processor seconds (seconds, processor seconds, when): "
          f"{[h for h in gaps.holds if h[0] > 0.3 or h[1] > 0.1]}", flush=True)


def steps():
    s = bpy.context.scene.autodt
    s.models_dir, s.preset, s.hyper = helpers.temp_dir(), "tiny", helpers.TRAIN_OVERRIDES
    s.source.kind, s.source.object = "SHAPE_KEYS", bpy.data.objects["Xbot"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Ybot"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Xbot"]
    s.animation.use_scene_range = False
    s.animation.frame_start, s.animation.frame_end, s.animation.frame_step = 1, FRAMES, 1
    yield 1.0
    gaps = ui.MainThreadGaps()
    gaps.start()
    started = time.monotonic()
    bpy.ops.autodt.train(anyway=True)  # 3 poses a side: fewer than the pose check asks for
    check((yield from wait_for(lambda: operators.state.job is None and s.model_dir, 1200)),
          f"training did not end with a model: {operators.message()}")
    took = time.monotonic() - started
    yield from gaps.settled()
    report("training (3 + 3 shapes, tiny, the tests' iterations)", gaps, took)
    gaps.start()
    started = time.monotonic()
    bpy.ops.autodt.transfer()
    phases = {}  # the transfer's phase -> time.monotonic() when it was first seen
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and not (operators.state.reading is None and operators.state.transfer is None
                                               and "shape keys" in operators.message()[1]):
        run = operators.state.transfer
        if run is not None:
            phases.setdefault(run.phase, time.monotonic())
        yield 0.05
    check("shape keys" in operators.message()[1], f"Transfer did not write: {operators.message()}")
    took = time.monotonic() - started
    yield from gaps.settled()
    report(f"Transfer of {FRAMES} frames (read, transferred, written)", gaps, took)
    computing, writing = phases.get("computing", started), phases.get("writing", started + took)
    print(f"   reading {computing - started:.2f} s, computing in the worker {writing - computing:.2f} s, writing the "
          f"keys {started + took - writing:.2f} s", flush=True)
    # What Blender's own drawing of this scene holds the main thread for, the add-on doing nothing: the
    # floor under any hold that ends in a redraw of the viewport.
    gaps.start()
    started = time.monotonic()
    for _ in range(5):
        ui.view3d()[0].tag_redraw()
        yield 1.0
    yield from gaps.settled()
    report("5 redraws of the 3D viewport alone", gaps, time.monotonic() - started)
    gaps.stop()


ui.run(steps, timeout_s=1800)
