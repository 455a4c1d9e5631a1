"""Running a job in a worker process and watching it: a training job (a job folder, see job_folder.py,
run by worker.py) or a transfer (core/transfer_job.py, run by transfer_worker.py).

The host starts the worker (`python -m autodt_blender.worker FOLDER`, see worker.py) and polls it
without blocking: the worker prints one JSON object per line on stdout, poll() reads what came (no
thread: core/slices.py says why) and applies it to a JobStatus. An error or crash in the worker only
ends the job; the host's process (Blender) and scene are never touched. cancel() asks the worker to
stop (SIGTERM: it cancels training at the next iteration) and kills it when it has not stopped within
a grace period; kill() stops it at once. Once the job has ended, its folder is removed whatever the outcome; the log of a
failed job is first copied to `keep_log` when one is given.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

from . import job_folder, slices
from .pipe_lines import PipeLines

#: Seconds between SIGTERM and SIGKILL when cancelling.
CANCEL_GRACE_S = 1.5
#: Steps that report progress under a name of their own from inside a stage: the pose correspondence
#: and each set's pose distances (while preparing, and in the similarity stage), direct transfer's
#: errors, the light field's distances. Their events count for the stage they run in (a
#: "correspondence" stage read as none: 0% and no stage line).
SUBSTEPS = {"correspondence", "pose_distances", "direct_errors", "lfd_distances"}


def signal_group(process, sig):
    """Sends `sig` to the process group a child was started in (start_new_session), unless it ended."""
    if process.poll() is None:
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:  # it ended between the poll and the signal
            pass


class JobStatus:
    """What the worker said so far: state is "running", "done", "failed" or "cancelled"."""

    def __init__(self):
        self.state = "running"
        self.stage = ""
        self.iteration = 0
        self.total = 0
        self.losses = {}
        self.elapsed_s = 0.0
        self.eta_s = -1.0
        self.messages = []   # log lines of the worker (e.g. augmentation), without repeats
        self.message_stage = ""  # the stage of the last message
        self.error = ""
        self.result = None
        self.stage_started = {}  # stage -> time.monotonic() of its first event
        self.stage_seconds = {}  # finished stage -> its duration as seen here

    @property
    def fraction(self):
        return min(1.0, self.iteration / self.total) if self.total > 0 else 0.0

    def apply(self, event):
        kind = event.get("event")
        if kind == "progress":
            stage = event.get("stage", self.stage)
            if stage in SUBSTEPS and self.stage:
                stage = self.stage
            if stage != self.stage:
                now = time.monotonic()
                if self.stage in self.stage_started:
                    self.stage_seconds[self.stage] = now - self.stage_started[self.stage]
                self.stage_started.setdefault(stage, now)
                self.losses = {}
                self.iteration, self.total = 0, 0
            self.stage = stage
            if event.get("message"):
                # A note carries no counts: the stage's last ones stay (a stage may end on a note).
                self._message(event["message"])
                return
            self.iteration = event.get("iteration", 0)
            self.total = event.get("total", 0)
            self.losses = event.get("losses", {}) or self.losses
            self.elapsed_s = event.get("elapsed_s", 0.0)
            self.eta_s = event.get("eta_s", -1.0)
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


class WorkerJob:
    """A running worker process for the job folder `folder`. `command` is the interpreter part of the
    command line (see worker_command); the folder is appended. `what` names the job in its messages
    ("training", "transfer"). `on_event(dict)`, when given, sees every
    event poll() applies. `keep_log`: where the log of a failed job is copied before the folder goes.
    `prepare`: a generator (core/slices.py) that writes the job folder (for `model_dir`), advanced a
    slice per poll() before the worker starts (`process` is None until then): 2 x 250 frames of robots
    are 170 MB to write, which Blender's main thread should not do at once. Everything happens in
    poll(), on the caller's thread: no thread of its own (core/slices.py says why)."""

    def __init__(self, folder, command, env=None, on_event=None, keep_log=None, prepare=None, model_dir=None,
                 what="training"):
        self.folder = folder
        self.what = what
        self.on_event = on_event
        self.keep_log = keep_log
        self.model_dir = model_dir or job_folder.read_model_dir(folder)
        self.status = JobStatus()
        self._command, self._env = list(command) + [folder], env
        self._log_path = os.path.join(folder, job_folder.LOG_NAME)
        self._log = open(self._log_path, "wb")
        self._cancel_requested_at = None
        self._settled = False
        self._start_error = ""
        self._preparing = slices.Sliced(prepare) if prepare is not None else None
        self.process = None
        self._output = None  # core.pipe_lines.PipeLines of the worker's stdout
        if self._preparing is None:
            self._start()

    def _start(self):
        self.process = subprocess.Popen(self._command, stdout=subprocess.PIPE, stderr=self._log,
                                        stdin=subprocess.DEVNULL, env=self._env, start_new_session=True)
        self._output = PipeLines(self.process.stdout)

    def _prepare(self):
        """A slice of writing the job folder; starts the worker once it is written. False while it is not."""
        try:
            if not self._preparing.advance():
                return False
        except (OSError, ValueError) as error:
            self._start_error = f"cannot start the {self.what}: {error}"
            self._settle(None)
            return False
        self._preparing = None
        try:
            self._start()
        except OSError as error:
            self._start_error = f"cannot start the {self.what}: {error}"
            self._settle(None)
            return False
        return True

    @property
    def finished(self):
        """True once the worker has exited and the final state is known."""
        return self._settled

    @property
    def cancel_requested(self):
        return self._cancel_requested_at is not None

    def poll(self):
        """Writes a slice of the job folder while it is not written; then applies every line the worker
        printed since the last call. Returns the status. When the worker has exited, the final state is
        settled (a crash without a final line becomes "failed")."""
        if self._settled:
            return self.status
        if self._preparing is not None:
            if self._cancel_requested_at is not None:
                self._stop_preparing()
                return self.status
            if not self._prepare():
                return self.status
        for raw in self._output.read():
            try:
                event = json.loads(raw.decode("utf-8", "replace"))
            except ValueError:
                self.status.messages.append(raw.decode("utf-8", "replace").rstrip())
                continue
            self.status.apply(event)
            if self.on_event is not None:
                self.on_event(event)
        process = self.process
        if self._cancel_requested_at is not None and process.poll() is None:
            if time.monotonic() - self._cancel_requested_at > CANCEL_GRACE_S:
                process.kill()
        if self._output.ended and process.poll() is not None:
            self._settle(process.returncode)
        return self.status

    def _stop_preparing(self):
        """Cancel while the job folder is written: no worker starts."""
        self._preparing.close()
        self._preparing = None
        self._settle(None)

    def _settle(self, code):
        self._settled = True
        self._log.close()
        if self._output is not None:
            self._output.close()
        if self.status.state == "running":
            if self._start_error:
                self.status.state, self.status.error = "failed", self._start_error
            elif self._cancel_requested_at is not None:
                self.status.state = "cancelled"
            else:
                self.status.state = "failed"
                self.status.error = f"the {self.what} process ended unexpectedly (exit status {code})"
        elif self.status.state == "done" and code != 0:
            self.status.state = "failed"
            self.status.error = f"the {self.what} process exited with status {code}"
        if self.status.state == "failed":
            tail = self._log_tail()
            if tail and tail not in self.status.error:
                self.status.error += f": {tail}"
            kept = self._keep_log()
            if kept:
                self.status.error += f" (log: {kept})"
        shutil.rmtree(self.folder, ignore_errors=True)

    def _log_tail(self):
        try:
            with open(self._log_path, "rb") as f:
                lines = [l for l in f.read().decode("utf-8", "replace").splitlines() if l.strip()]
            return lines[-1].strip() if lines else ""
        except OSError:
            return ""

    def _keep_log(self):
        if not self.keep_log or not os.path.isfile(self._log_path) or os.path.getsize(self._log_path) == 0:
            return ""
        try:
            os.makedirs(os.path.dirname(self.keep_log), exist_ok=True)
            shutil.copyfile(self._log_path, self.keep_log)
            return self.keep_log
        except OSError:
            return ""

    def cancel(self):
        """Asks the worker to stop (not to start, while its job folder is written); poll() kills it
        after CANCEL_GRACE_S seconds if it has not."""
        if self._cancel_requested_at is None:
            self._cancel_requested_at = time.monotonic()
        if self.process is not None:
            signal_group(self.process, signal.SIGTERM)

    def kill(self):
        """Stops the worker now (SIGKILL), settles the job as cancelled and removes its folder."""
        if self._cancel_requested_at is None:
            self._cancel_requested_at = time.monotonic()
        if self._settled:
            return
        if self._preparing is not None:
            self._stop_preparing()
            return
        signal_group(self.process, signal.SIGKILL)
        self.process.wait()
        self.poll()
        if not self._settled:
            self._settle(self.process.returncode)

    def wait(self, timeout=None, interval=0.05):
        """Polls until the job finishes (for scripts and tests); returns the status."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            self.poll()
            if self.finished:
                return self.status
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"{self.what} job {self.folder} still running after {timeout} s")
            time.sleep(interval)


def worker_command(python, module="worker"):
    """The command line prefix that runs the worker `module` (worker, transfer_worker) with interpreter
    `python` (the job folder follows). PYTHONPATH must contain the folder above the add-on package (see
    worker_env)."""
    return [python, "-s", "-m", f"autodt_blender.{module}"]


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
