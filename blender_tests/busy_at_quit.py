"""Child of test_ui_quit.py: `blender --factory-startup --python busy_at_quit.py -- MOMENT`, in a real
window. Opens the robots scene, chooses Xbot and "Ybot truth" as animated sets (the model lookup
starts reading their frames in the background), brings the add-on to MOMENT and quits Blender there
as a person would (wm.quit_blender):

- start      the frame reader just started
- mid-read   the reader has counted some frames
- new-file   File > New while the reader reads (load_pre stops it), then the quit
- training   Train has read the frames and started training

Prints "BUSY pids=... folders=..." naming the processes and folders that must be gone once it has
quit, and checks that the add-on runs no Python thread meanwhile (Blender's Python integration is
not thread safe; core/slices.py)."""

import os
import sys
import threading

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402
from ui_driver import check, wait_for  # noqa: E402

import bpy  # noqa: E402

MOMENT = sys.argv[sys.argv.index("--") + 1]
FRAMES = 60

bpy.ops.wm.open_mainfile(filepath=helpers.robots_scene_path())
helpers.enable_addon()
from autodt_blender import operators  # noqa: E402


def animated(spec, name):
    spec.kind, spec.object = "ANIMATION", bpy.data.objects[name]
    spec.use_scene_range = False
    spec.frame_start, spec.frame_end, spec.frame_step = 1, FRAMES, 1


def only_the_main_thread():
    check(threading.active_count() == 1, f"Python threads besides Blender's main one: {threading.enumerate()}")


def steps():
    s = bpy.context.scene.autodt
    s.preset, s.models_dir = "tiny", helpers.temp_dir()
    animated(s.source, "Xbot")
    animated(s.target, "Ybot truth")
    check((yield from wait_for(lambda: operators.state.reading is not None, 20, 0.05)), "no lookup read after the sets")
    reading = operators.state.reading
    busy = [reading.process.pid], [reading.folder]
    only_the_main_thread()
    if MOMENT == "mid-read":
        check((yield from wait_for(lambda: reading.done >= 5 or reading.finished, 120, 0.05)), "the reader counts no frames")
        check(not reading.finished, f"the reading ended before the quit: {reading.state} {reading.error}")
        only_the_main_thread()
    elif MOMENT == "new-file":
        yield from wait_for(lambda: reading.done >= 1, 60, 0.05)
        bpy.ops.wm.read_homefile(app_template="")
        yield 0.2
        check(reading.state == "cancelled" and reading.process.poll() is not None,
              f"File > New left the reader {reading.state}")
    elif MOMENT == "training":
        bpy.ops.autodt.train()
        check((yield from wait_for(lambda: operators.state.job is not None, 180, 0.05)),
              f"training did not start: {operators.message()}")
        job = operators.state.job
        yield from wait_for(lambda: job.process is not None or job.finished, 30, 0.05)
        check(not job.finished, f"training ended before the quit: {job.status.state} {job.status.error}")
        busy[0].append(job.process.pid)
        busy[1].append(job.folder)
        only_the_main_thread()
    print(f"BUSY pids={','.join(map(str, busy[0]))} folders={','.join(busy[1])}", flush=True)


ui.run(steps)
