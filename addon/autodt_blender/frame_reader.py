"""The frame reader: `blender --background --factory-startup --python frame_reader.py -- READ_FOLDER`.

Appends the objects of READ_FOLDER/objects.blend into an empty scene, evaluates each frame that
request.json asks for once (scene_io.read_animations, as the add-on reads an animated set in its own
process), prints a JSON line per frame and writes the sets with their digests (core/frame_reading.py
describes the folder). Exit status 0 done, 1 failed (after an {"event": "error"} line).
"""

import json
import os
import shutil
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from autodt_blender import scene_io  # noqa: E402
from autodt_blender.core import frame_reading  # noqa: E402
from autodt_blender.core.shapes import InputError  # noqa: E402


def emit(event, **fields):
    sys.stdout.write(json.dumps(dict(event=event, **fields)) + "\n")
    sys.stdout.flush()


def read(folder):
    requests = frame_reading.read_request(folder)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with bpy.data.libraries.load(os.path.join(folder, frame_reading.LIBRARY_NAME)) as (source, loaded):
        loaded.objects = list(source.objects)
    scene = bpy.context.scene
    for obj in loaded.objects:  # the rigs too: an object outside the scene is not evaluated
        scene.collection.objects.link(obj)
    objects = {obj.name: obj for obj in loaded.objects}
    missing = [r.object_name for r in requests if r.object_name not in objects]
    if missing:
        raise InputError(f"the frame reader found no object '{missing[0]}' in what it was given")
    sets = scene_io.read_animations([(objects[r.object_name], r.frames, r.label) for r in requests], bpy.context,
                                    on_frame=lambda done, total, frame: emit("progress", done=done, total=total,
                                                                             frame=frame))
    frame_reading.write_result(folder, {r.key: data for r, data in zip(requests, sets)})


def main():
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(args) != 1:
        emit("error", message="usage: blender --background --python frame_reader.py -- READ_FOLDER")
        return 1
    try:
        read(args[0])
    except (InputError, OSError, ValueError, KeyError, RuntimeError) as error:
        emit("error", message=str(error))
        return 1
    emit("done")
    return 0


code = main()
sys.stdout.flush()
# Blender would go on and exit with 0 whatever happened; os._exit skips its cleanup, so its session's
# temporary folder goes here.
shutil.rmtree(bpy.app.tempdir, ignore_errors=True)
os._exit(code)
