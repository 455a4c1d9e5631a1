"""The two kinds of task, as a worker runs them: each runs the `autodt` CLI in a subprocess (its own
thread count, its own memory, a crash of native code ends the task and not the worker) and returns
a plain dict: {"id", "ok", "error", ...}. A bad input is not an exception: the task returns ok False
with the CLI's one-line error, so the rest of the batch goes on. Exceptions are for faults.

A worker that dies takes its CLI process with it (PR_SET_PDEATHSIG), so a retried training never
races the lost one, and a training holds a lock on its model folder (`<model>.lock`, flock) for the
same reason across tasks that map to one folder. Training resumes a model folder that has a
manifest (`train --resume`: the finished stages are kept, the same seed and threads give the same
model bit for bit), so a lost worker costs the unfinished stage and nothing else.
"""

import ctypes
import fcntl
import json
import os
import shutil
import signal
import socket
import subprocess
import threading
import time

from . import progress

_PR_SET_PDEATHSIG = 1


def run_training(task, progress_dir):
    """Trains (or resumes, or finds finished) the task's model; writes its record. Returns
    {"id", "ok", "error", "method", "seconds", "stages_run", "resumed"}."""
    report = progress.Reporter(progress_dir, task.id, "training")
    started = time.monotonic()
    os.makedirs(os.path.dirname(task.model), exist_ok=True)
    with open(task.model + ".lock", "w") as lock:
        report.update(stage="waiting for the model folder's lock")
        fcntl.flock(lock, fcntl.LOCK_EX)
        resume = os.path.isfile(os.path.join(task.model, "manifest.json"))
        command = [task.cli, "train", *task.train_args, "--model", task.model, "--json"] + (["--resume"] if resume else [])
        report.update(stage="resuming" if resume else "starting")
        code, done, error = _run_cli(command, task.threads, report, keep_fds=(lock.fileno(),))
    if code != 0:
        report.finish("failed", error)
        return {"id": task.id, "ok": False, "error": error}
    result = {"id": task.id, "ok": True, "error": "", "key": task.key, "model": task.model,
              "method": done.get("transfer_method", ""), "seconds": round(time.monotonic() - started, 3),
              "stages_run": done.get("stages_run", []), "resumed": resume, "host": socket.gethostname()}
    _write_json(task.record, result)
    report.finish("done")
    return result


def run_transfer(task, training, progress_dir):
    """Transfers the task's animation with its pair's model (training: run_training's dict) into
    task.output, replacing an earlier result whole; writes its record last. Returns {"id", "ok",
    "error", "frames", "method", "seconds"}; not run when the training failed."""
    if not training.get("ok"):
        return {"id": task.id, "ok": False, "skipped": True, "error": f"not run: the training of {task.pair} failed"}
    report = progress.Reporter(progress_dir, task.id, "transfer")
    started = time.monotonic()
    staging = task.output + ".partial"
    shutil.rmtree(staging, ignore_errors=True)
    command = [task.cli, "transfer", "--model", task.model, "--input", task.input, "--output", staging,
               "--threads", str(task.threads), "--json"]
    report.update(stage="transferring")
    code, done, error = _run_cli(command, task.threads, report)
    if code != 0:
        shutil.rmtree(staging, ignore_errors=True)
        report.finish("failed", error)
        return {"id": task.id, "ok": False, "error": error}
    # The record goes first and comes back last: output and record always agree.
    if os.path.exists(task.record):
        os.remove(task.record)
    shutil.rmtree(task.output, ignore_errors=True)
    os.replace(staging, task.output)
    result = {"id": task.id, "ok": True, "error": "", "model_key": task.model_key, "digest": task.digest,
              "frames": done.get("frames", 0), "method": done.get("method", ""),
              "ms_per_frame": done.get("ms_per_frame", 0.0), "seconds": round(time.monotonic() - started, 3)}
    _write_json(task.record, result)
    report.finish("done")
    return result


def _run_cli(command, threads, report, keep_fds=()):
    """Runs the CLI with --json, passing its progress to report. Returns (exit status, the last JSON
    object it printed, the one-line error: its last stderr line, or how it died)."""
    try:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   env=cli_environment(threads), pass_fds=keep_fds, preexec_fn=_die_with_parent)
    except OSError as error:
        return 1, {}, f"cannot run {command[0]}: {error.strerror}"
    errors = []
    reader = threading.Thread(target=lambda: errors.extend(process.stderr), daemon=True)
    reader.start()
    last = {}
    for line in process.stdout:
        try:
            event = json.loads(line)
        except ValueError:
            continue
        if isinstance(event, dict):
            last = event
            report.event(event)
    code = process.wait()
    reader.join()
    lines = [e.strip() for e in errors if e.strip()]
    if code < 0:
        return code, last, f"{os.path.basename(command[0])} {command[1]} was killed by signal {-code} ({signal.Signals(-code).name})"
    return code, last, (lines[-1] if lines else f"{command[1]} failed with exit status {code}")


def cli_environment(threads):
    """The CLI's environment, the same wherever the task runs. Dask's nanny sets the thread counts of
    OpenMP and the BLAS libraries to 1 for its workers, a shell may set them to anything: the task's
    --threads is what counts, so they are set to it. It also sets MALLOC_TRIM_THRESHOLD_=65536 for
    the workers' own memory, which in the CLI returns libtorch's freed buffers to the system at every
    iteration (the bars, tiny preset: 41 -> 85 s, system time 1.6 -> 12.7 s): not passed on."""
    env = dict(os.environ)
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[name] = str(threads)
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    env.setdefault("OMP_WAIT_POLICY", "passive")
    return env


def _die_with_parent():
    """In the child before exec: SIGKILL when the worker that started it dies."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def _write_json(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)
