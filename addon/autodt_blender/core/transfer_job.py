"""The transfer folder: how the panel hands a transfer to the transfer worker (transfer_worker.py),
so that the native transfer of a whole animation (12 s for 250 frames of robots) runs outside
Blender's main thread. The host writes the animation and what to do with it; the worker writes the
results where the spec says, outside the folder (core.worker_process.WorkerJob removes the folder as
soon as the worker ends, and the host then still reads them). Nothing here starts or watches a
process. Needs no bpy.

    transfer.json   {"model_dir", "root_motion", "threads",
                     "result": where the worker writes the results as .npy (float32 [N, V, 3]),
                               or null,
                     "point_cache": where it writes them as a PC2 file instead, or null}
    animation.npy   float32 [N, V, 3] coordinates of the animation's frames, in time order
"""

import json
import os

from . import job_folder, npy, slices

SPEC_NAME = "transfer.json"
ANIMATION_NAME = "animation.npy"


def write_transfer_slices(folder, frames, vertex_count, model_dir, root_motion, threads, result=None,
                          point_cache=None):
    """Generator (core/slices.py): writes the transfer folder (created if needed), a frame per step,
    transfer.json last. `frames`: array('f') of #V*3 coordinates each. One of `result` and
    `point_cache` names where the worker puts the results."""
    if (result is None) == (point_cache is None):
        raise ValueError("a transfer writes either a result file or a point cache")
    os.makedirs(folder, exist_ok=True)
    yield from npy.write_slices(os.path.join(folder, ANIMATION_NAME), frames, "f", (len(frames), vertex_count, 3))
    spec = {"model_dir": os.path.abspath(model_dir), "root_motion": bool(root_motion), "threads": int(threads),
            "result": result, "point_cache": point_cache}
    job_folder.write_spec(os.path.join(folder, SPEC_NAME), spec)


def read_transfer(folder):
    """(spec dict, the frames as array('f') each); OSError, ValueError or KeyError when damaged."""
    with open(os.path.join(folder, SPEC_NAME)) as f:
        spec = json.load(f)
    frames, _ = slices.finish(npy.read_rows_slices(os.path.join(folder, ANIMATION_NAME)))
    return spec, frames
