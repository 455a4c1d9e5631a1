"""The training worker: `python -m autodt_blender.worker JOB_FOLDER` (the Python Blender embeds, or
any of the same version), or `blender -b --python worker.py -- JOB_FOLDER`.

Reads the job folder (see core/job_folder.py), trains, and prints one JSON object per line on stdout:
{"event": "progress", stage, iteration, total, losses, elapsed_s, eta_s, message}, then one of
{"event": "done", "result": {...}}, {"event": "cancelled"}, {"event": "error", "message": ...}.
Exit status 0 done, 1 failed, 3 cancelled. SIGTERM or SIGINT cancel at the next training iteration.
Needs no bpy.
"""

import json
import os
import signal
import sys
import threading

if __package__ in (None, ""):  # run as a script (by Blender): make the package importable
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from autodt_blender import native  # noqa: E402
    from autodt_blender.core import job_folder  # noqa: E402
else:
    from . import native
    from .core import job_folder

EXIT_OK, EXIT_FAILED, EXIT_CANCELLED = 0, 1, 3

_print_lock = threading.Lock()


def emit(event, **fields):
    with _print_lock:
        sys.stdout.write(json.dumps(dict(event=event, **fields)) + "\n")
        sys.stdout.flush()


def main(argv):
    args = [a for a in argv if a != "--"]
    if "--" in argv:
        args = argv[argv.index("--") + 1:]
    if len(args) != 1:
        sys.stderr.write("usage: python -m autodt_blender.worker JOB_FOLDER\n")
        return 2
    try:
        spec, source, target = job_folder.read_job(args[0])
        token = native.cancel_token()
    except native.NativeUnavailable as error:
        emit("error", message=str(error))
        return EXIT_FAILED
    except (OSError, ValueError, KeyError) as error:
        emit("error", message=f"cannot read training job {args[0]}: {error}")
        return EXIT_FAILED

    # Training runs in a thread so that this (main) thread receives signals at once and cancels.
    outcome = {}

    def run():
        try:
            outcome["result"] = native.train(
                source, target, spec["model_dir"], spec["options"],
                progress=lambda e: emit("progress", **e), cancel=token, resume=spec.get("resume", True))
        except BaseException as error:  # noqa: B902 - reported to the host, never lost
            outcome["error"] = error

    def on_signal(signum, frame):
        token.cancel()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    thread = threading.Thread(target=run)
    thread.start()
    while thread.is_alive():
        thread.join(0.1)

    error = outcome.get("error")
    if error is None:
        emit("done", result=outcome["result"], model_dir=spec["model_dir"])
        return EXIT_OK
    m = native.load()
    if isinstance(error, m.Cancelled) or token.cancelled:
        emit("cancelled")
        return EXIT_CANCELLED
    if isinstance(error, m.Error):
        emit("error", message=str(error))
    else:
        emit("error", message=f"{type(error).__name__}: {error}")
    return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
