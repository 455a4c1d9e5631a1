"""A training job run in a separate worker process, fed through a job folder.

The host (the add-on, or a test) writes both sets and the options into a fresh folder, starts the
worker (`python -m autodt_blender.worker FOLDER`, see worker.py) and polls it without blocking: the
worker prints one JSON object per line on stdout, a reader thread queues them, poll() applies them to
a JobStatus. An error or crash in the worker only ends the job; Blender's process and scene are never
touched. cancel() asks the worker to stop (SIGTERM: it cancels training at the next iteration) and kills
it when it has not stopped within a grace period.

Job folder:
    job.json                   {"model_dir", "options", "resume", "source": {...}, "target": {...}}
    source.npy, target.npy     float32 [N, V, 3] coordinates
    source_faces.npy, ...      int32 [F, 3] triangles
    worker.log                 the worker's stderr
"""

import array
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time

from . import npy
from .shapes import ShapeData

#: Seconds between SIGTERM and SIGKILL when cancelling.
CANCEL_GRACE_S = 1.5

STAGE_TITLES = {
    "prepare": "Preparing (ACAP features)",
    "lfd": "Light field descriptors",
    "vae_source": "Source VAE",
    "vae_target": "Target VAE",
    "simnet": "SimNet",
    "cyclegan": "CycleGAN",
}


def write_set(folder, prefix, data):
    shapes = array.array("f")
    for shape in data.shapes:
        shapes.extend(shape)
    npy.write(os.path.join(folder, f"{prefix}.npy"), shapes, (len(data.shapes), data.vertex_count, 3))
    npy.write(os.path.join(folder, f"{prefix}_faces.npy"), data.faces, (len(data.faces) // 3, 3))
    return {"label": data.label, "names": data.names}


def read_set(folder, prefix, description):
    coords, shape = npy.read(os.path.join(folder, f"{prefix}.npy"))
    faces, _ = npy.read(os.path.join(folder, f"{prefix}_faces.npy"))
    n, v = shape[0], shape[1]
    shapes = [coords[i * v * 3:(i + 1) * v * 3] for i in range(n)]
    return ShapeData(description["label"], description["names"], shapes, faces)


def write_job(folder, source, target, model_dir, options, resume=True):
    """Writes a job folder (created if needed) for training `source` -> `target` into model_dir."""
    os.makedirs(folder, exist_ok=True)
    spec = {
        "model_dir": os.path.abspath(model_dir),
        "options": options,
        "resume": resume,
        "source": write_set(folder, "source", source),
        "target": write_set(folder, "target", target),
    }
    tmp = os.path.join(folder, "job.json.tmp")
    with open(tmp, "w") as f:
        json.dump(spec, f, indent=1)
    os.replace(tmp, os.path.join(folder, "job.json"))


def read_job(folder):
    with open(os.path.join(folder, "job.json")) as f:
        spec = json.load(f)
    return spec, read_set(folder, "source", spec["source"]), read_set(folder, "target", spec["target"])


def format_duration(seconds):
    if seconds is None or seconds < 0:
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class JobStatus:
    """What the panel shows: state is "running", "done", "failed" or "cancelled"."""

    def __init__(self):
        self.state = "running"
        self.stage = ""
        self.iteration = 0
        self.total = 0
        self.losses = {}
        self.elapsed_s = 0.0
        self.eta_s = -1.0
        self.stage_eta = {}
        self.messages = []   # log lines of the worker (e.g. augmentation), without repeats
        self.message_stage = ""  # the stage of the last message
        self.error = ""
        self.result = None

    @property
    def fraction(self):
        return min(1.0, self.iteration / self.total) if self.total > 0 else 0.0

    @property
    def stage_title(self):
        return STAGE_TITLES.get(self.stage, self.stage or "Starting")

    def apply(self, event):
        kind = event.get("event")
        if kind == "progress":
            self.stage = event.get("stage", self.stage)
            self.iteration = event.get("iteration", 0)
            self.total = event.get("total", 0)
            self.losses = event.get("losses", {}) or self.losses
            self.elapsed_s = event.get("elapsed_s", 0.0)
            self.eta_s = event.get("eta_s", -1.0)
            if event.get("message"):
                self._message(event["message"])
        elif kind == "log":
            self._message(event.get("message", ""))
        elif kind == "done":
            self.state = "done"
            self.result = event.get("result")
        elif kind == "cancelled":
            self.state = "cancelled"
        elif kind == "error":
            self.state = "failed"
            self.error = event.get("message", "training failed")

    def _message(self, text):
        if not self.messages or self.messages[-1] != text:
            self.messages.append(text)
        self.message_stage = self.stage

    @property
    def stage_message(self):
        """The last message if it belongs to the current stage, else ""."""
        return self.messages[-1] if self.messages and self.message_stage == self.stage else ""

    def summary(self):
        """One line: stage, iteration/total, time left."""
        if self.total > 0:
            text = f"{self.stage_title}: {self.iteration}/{self.total}"
        else:
            text = self.stage_title
        if self.eta_s is not None and self.eta_s >= 0:
            text += f", {format_duration(self.eta_s)} left"
        return text

    def losses_text(self, limit=4):
        return "  ".join(f"{k} {v:.4g}" for k, v in list(sorted(self.losses.items()))[:limit])


class TrainJob:
    """A running worker process. `command` is the interpreter part of the command line (see
    worker_command); the job folder is appended. `on_event(dict)`, when given, sees every event
    poll() applies (the batch script prints them)."""

    def __init__(self, folder, command, env=None, on_event=None):
        self.folder = folder
        self.on_event = on_event
        self.model_dir = read_job_model_dir(folder)
        self.status = JobStatus()
        self._lines = queue.Queue()
        self._log = open(os.path.join(folder, "worker.log"), "wb")
        self._cancel_requested_at = None
        self._settled = False
        self.process = subprocess.Popen(
            list(command) + [folder], stdout=subprocess.PIPE, stderr=self._log, stdin=subprocess.DEVNULL,
            env=env, start_new_session=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for raw in self.process.stdout:
            self._lines.put(raw)
        self._lines.put(None)

    @property
    def finished(self):
        """True once the worker has exited and the final state is known."""
        return self._settled

    def poll(self):
        """Applies every line the worker printed since the last call; returns the status. When the worker
        has exited, the final state is settled (a crash without a final line becomes "failed")."""
        eof = False
        while True:
            try:
                raw = self._lines.get_nowait()
            except queue.Empty:
                break
            if raw is None:
                eof = True
                break
            try:
                event = json.loads(raw.decode("utf-8", "replace"))
            except ValueError:
                self.status.messages.append(raw.decode("utf-8", "replace").rstrip())
                continue
            self.status.apply(event)
            if self.on_event is not None:
                self.on_event(event)
        if self._cancel_requested_at is not None and self.process.poll() is None:
            if time.monotonic() - self._cancel_requested_at > CANCEL_GRACE_S:
                self.process.kill()
        if not self._settled and (eof or (self.process.poll() is not None and self._lines.empty()
                                          and not self._reader.is_alive())):
            self._settle(self.process.wait())
        return self.status

    def _settle(self, code):
        self._settled = True
        self._log.close()
        if self.status.state == "running":
            if self._cancel_requested_at is not None:
                self.status.state = "cancelled"
            else:
                self.status.state = "failed"
                self.status.error = (f"the training process ended unexpectedly (exit status {code}); "
                                     f"see {os.path.join(self.folder, 'worker.log')}" + self._log_tail())
        elif self.status.state == "done" and code != 0:
            self.status.state = "failed"
            self.status.error = f"the training process exited with status {code}"

    def _log_tail(self):
        try:
            with open(os.path.join(self.folder, "worker.log"), "rb") as f:
                lines = [l for l in f.read().decode("utf-8", "replace").splitlines() if l.strip()]
            return f": {lines[-1].strip()}" if lines else ""
        except OSError:
            return ""

    def cancel(self):
        """Asks the worker to stop; poll() kills it after CANCEL_GRACE_S seconds if it has not."""
        if self.process.poll() is None:
            self._cancel_requested_at = time.monotonic()
            try:
                os.killpg(self.process.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass

    def wait(self, timeout=None, interval=0.05):
        """Polls until the job finishes (for scripts and tests); returns the status."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            self.poll()
            if self.finished:
                return self.status
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"training job {self.folder} still running after {timeout} s")
            time.sleep(interval)


def read_job_model_dir(folder):
    with open(os.path.join(folder, "job.json")) as f:
        return json.load(f)["model_dir"]


def worker_command(python):
    """The command line prefix that runs the worker with interpreter `python` (the job folder follows).
    PYTHONPATH must contain the folder above the add-on package (see worker_env)."""
    return [python, "-s", "-m", "autodt_blender.worker"]


def worker_env(addon_parent):
    env = dict(os.environ)
    env["PYTHONPATH"] = addon_parent + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["PYTHONUNBUFFERED"] = "1"
    # Spinning OpenMP threads slow training down several times whenever Blender shares the cores.
    env.setdefault("OMP_WAIT_POLICY", "passive")
    return env


def find_python(version=None, candidates=None):
    """An interpreter of this Python major.minor version (default: the running one's), whose ABI the
    native module built for this Python matches: sys.executable is not reliable inside Blender (it may
    name a python found on PATH). Returns None when there is none."""
    version = tuple(version or sys.version_info[:2])[:2]
    if candidates is None:
        major, minor = version[0], version[1]
        candidates = [os.path.join(sys.base_prefix, "bin", f"python{major}.{minor}"),
                      os.path.join(sys.base_prefix, "bin", f"python{major}"),
                      sys.executable, f"/usr/bin/python{major}.{minor}"]
    for candidate in candidates:
        if not candidate or not os.path.isfile(candidate) or not os.access(candidate, os.X_OK):
            continue
        try:
            out = subprocess.run([candidate, "-s", "-c", "import sys; print(*sys.version_info[:2])"],
                                 capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if out.returncode == 0 and tuple(int(x) for x in out.stdout.split()) == version:
            return candidate
    return None
