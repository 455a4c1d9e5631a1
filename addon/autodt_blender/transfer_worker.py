"""The transfer worker: `python -m autodt_blender.transfer_worker FOLDER` (the Python Blender embeds,
or any of the same version), or `blender -b --python transfer_worker.py -- FOLDER`.

Reads the transfer folder (core/transfer_job.py), loads the model, transfers every frame and writes
the results where the spec says; prints one JSON object per line on stdout as the training worker
does (core.worker_process.JobStatus reads them): {"event": "progress", "stage": "loading"}, then
{"event": "progress", "stage": "transferring", "iteration": frames done, "total": N, "eta_s": seconds
left} after each piece of 16 frames the native transfer finishes, then {"event": "done",
"result": {"frames": N, "digest": ...}} or {"event": "error", "message": ...}. Exit status 0 done, 1
failed. It keeps nothing worth a clean stop: SIGTERM ends it at once. Needs no bpy.
"""

import json
import os
import sys

if __package__ in (None, ""):  # run as a script (by Blender): make the package importable
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from autodt_blender import native  # noqa: E402
    from autodt_blender.core import npy, point_caches, slices, transfer_job  # noqa: E402
else:
    from . import native
    from .core import npy, point_caches, slices, transfer_job

EXIT_OK, EXIT_FAILED = 0, 1


def emit(event, **fields):
    sys.stdout.write(json.dumps(dict(event=event, **fields)) + "\n")
    sys.stdout.flush()


def transfer(folder):
    spec, frames = transfer_job.read_transfer(folder)
    emit("progress", stage="loading")
    model = native.load_model(spec["model_dir"])
    emit("progress", stage="transferring", iteration=0, total=len(frames))

    def progress(event):
        emit("progress", stage="transferring", iteration=event["iteration"], total=event["total"],
             eta_s=event["eta_s"])

    results = native.transfer(model, frames, root_motion=spec["root_motion"], threads=spec["threads"],
                              progress=progress)
    if spec["point_cache"]:
        point_caches.write_pc2(spec["point_cache"], results)
    else:
        slices.finish(npy.write_slices(spec["result"], results, "f", (len(results), len(results[0]) // 3, 3)))
    return {"frames": len(results), "digest": point_caches.content_digest(results)}


def main(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else argv
    if len(args) != 1:
        emit("error", message="usage: python -m autodt_blender.transfer_worker TRANSFER_FOLDER")
        return EXIT_FAILED
    try:
        result = transfer(args[0])
    except Exception as error:  # noqa: B902 - reported to the host, never lost
        emit("error", message=str(error) if isinstance(error, _user_errors()) else f"{type(error).__name__}: {error}")
        return EXIT_FAILED
    emit("done", result=result)
    return EXIT_OK


def _user_errors():
    """The exceptions whose message says what is wrong as it is (a damaged folder, the model's own)."""
    try:
        return (OSError, ValueError, KeyError, native.NativeUnavailable) + native.errors()
    except native.NativeUnavailable:
        return OSError, ValueError, KeyError, native.NativeUnavailable


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
