"""Reading animated sets in a background Blender, so that Blender's own main thread never evaluates
hundreds of frames (2 x 250 frames of robots took it 31 s, with nothing on screen).

The host writes the animated objects (with what they depend on: their armature, its action) into
`objects.blend` in a read folder and the frames each set needs into `request.json`; the reader
(frame_reader.py, `blender --background --python frame_reader.py -- FOLDER`) evaluates every frame
once for all the sets that need it, prints one JSON object per line
({"event": "progress", "done", "total", "frame"}, then {"event": "done"} or {"event": "error",
"message"}) and writes each set as the training job folder holds one (job_folder.write_set) with its
digest and frames in `result.json`. The host polls without blocking (ReadJob.poll), and reads what the
reader wrote in slices, with no thread of its own; Cancel kills the reader at once (it has nothing to
keep). Needs no bpy.

    request.json   {"sets": [{"key": ..., "label": ..., "object": NAME, "frames": [...]}]}
    result.json    {KEY: {"label", "names", "frames", "digest"}}
"""

import json
import os
import shutil
import signal
import subprocess
import time

from . import job_folder, slices
from .pipe_lines import PipeLines
from .shapes import ShapeData
from .worker_process import signal_group

LIBRARY_NAME = "objects.blend"
REQUEST_NAME = "request.json"
RESULT_NAME = "result.json"
LOG_NAME = "reader.log"


class FrameRequest:
    """One animated set to read: `object` evaluated at `frames`; `label` names it in messages and
    `key` is where its data goes (the set's file prefix in the read folder)."""

    def __init__(self, key, label, object_name, frames):
        self.key, self.label, self.object_name, self.frames = key, label, object_name, list(frames)

    @property
    def cache_key(self):
        """What the host's cache of read sets keys it by: the object and its frames."""
        return self.object_name, tuple(self.frames)


def write_request(folder, requests):
    with open(os.path.join(folder, REQUEST_NAME), "w") as f:
        json.dump({"sets": [{"key": r.key, "label": r.label, "object": r.object_name, "frames": r.frames}
                            for r in requests]}, f)


def read_request(folder):
    with open(os.path.join(folder, REQUEST_NAME)) as f:
        return [FrameRequest(s["key"], s["label"], s["object"], s["frames"]) for s in json.load(f)["sets"]]


def frames_in_order(requests):
    """Every frame some request needs, once, in order (the reader evaluates each frame once)."""
    return sorted({frame for r in requests for frame in r.frames})


def write_result(folder, sets):
    """Writes the sets ({key: ShapeData}) the reader read, and result.json last (its presence means
    the sets are whole)."""
    described = {}
    for key, data in sets.items():
        description = job_folder.write_set(folder, key, data)
        described[key] = dict(description, frames=data.frames, digest=data.digest())
    tmp = os.path.join(folder, RESULT_NAME + ".tmp")
    with open(tmp, "w") as f:
        json.dump(described, f)
    os.replace(tmp, os.path.join(folder, RESULT_NAME))


def read_result_slices(folder):
    """Generator (core/slices.py): {key: ShapeData} as the reader wrote them, their digests given (not
    computed again here), a chunk of a file or a few shapes per step."""
    with open(os.path.join(folder, RESULT_NAME)) as f:
        described = json.load(f)
    sets = {}
    for key, description in described.items():
        data = yield from job_folder.read_set_slices(folder, key, description)
        sets[key] = ShapeData(data.label, data.names, data.shapes, data.faces, frames=description["frames"],
                              digest=description["digest"])
    return sets


class ReadJob:
    """A running frame reader for the read folder `folder` (request and library written): `command` is
    the Blender command line before the folder. state: "running", then "done" (`sets` holds the
    ShapeData by request key), "failed" (`error`) or "cancelled". The folder is removed once it ends.
    Everything happens in poll(), on the caller's thread: no thread of its own (core/slices.py)."""

    def __init__(self, folder, command, env=None, requests=()):
        self.folder = folder
        self.requests = list(requests)
        self.state = "running"
        self.error = ""
        self.sets = {}
        self.done, self.total, self.frame = 0, len(frames_in_order(self.requests)), None
        self.started = time.monotonic()
        self._first_frame_at = None  # when the first frame was read (the reader's start-up excluded)
        self._loading = None  # core.slices.Sliced reading what the reader wrote, once it has exited
        self._log_path = os.path.join(folder, LOG_NAME)
        self._log = open(self._log_path, "wb")
        self.process = subprocess.Popen(list(command) + [folder], stdout=subprocess.PIPE, stderr=self._log,
                                        stdin=subprocess.DEVNULL, env=env, start_new_session=True)
        self._output = PipeLines(self.process.stdout)

    @property
    def finished(self):
        return self.state != "running"

    def seconds_left(self):
        """The time left, from the pace of the frames read so far; None before two frames were read."""
        if self._first_frame_at is None or self.done < 2:
            return None
        pace = (time.monotonic() - self._first_frame_at) / (self.done - 1)
        return pace * (self.total - self.done)

    def poll(self):
        """Applies what the reader printed since the last call; once it has exited, reads what it wrote a
        slice per call (2 x 250 frames of robots are 170 MB, which took 2.8 s at once at a load of 7) and
        settles the job."""
        if self.state != "running":
            return self.state
        if self._loading is None:
            for raw in self._output.read():
                self._apply(raw.decode("utf-8", "replace"))
            code = self.process.poll() if self._output.ended else None
            if code is None:
                return self.state
            if self.error:
                self._settle("failed")
            elif code == 0 and os.path.exists(os.path.join(self.folder, RESULT_NAME)):
                self._loading = slices.Sliced(read_result_slices(self.folder))
            else:
                self.error = f"the frame reader ended unexpectedly (exit status {code}){self._log_tail()}"
                self._settle("failed")
        if self._loading is not None:
            try:
                if self._loading.advance():
                    self.sets = self._loading.result
                    self._settle("done")
            except (OSError, ValueError, KeyError) as error:
                self.error = f"cannot read the frames the reader wrote: {error}"
                self._settle("failed")
        return self.state

    def _apply(self, line):
        if not line.startswith('{"event"'):
            return  # Blender's own lines
        try:
            event = json.loads(line)
        except ValueError:
            return
        kind = event.get("event")
        if kind == "progress":
            self.done, self.total, self.frame = event["done"], event["total"], event["frame"]
            if self._first_frame_at is None:
                self._first_frame_at = time.monotonic()
        elif kind == "error":
            self.error = event.get("message", "reading the frames failed")

    def _log_tail(self):
        self._log.flush()
        try:
            with open(self._log_path, "rb") as f:
                lines = [l.strip() for l in f.read().decode("utf-8", "replace").splitlines() if l.strip()]
        except OSError:
            return ""
        return f": {lines[-1]}" if lines else ""

    def _settle(self, state):
        self.state = state
        self._log.close()
        self._output.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def cancel(self):
        """Stops the reader, or the reading of what it wrote, now; the job ends as cancelled."""
        if self.state != "running":
            return
        if self._loading is not None:
            self._loading.close()
        signal_group(self.process, signal.SIGKILL)
        self.process.wait()
        self._settle("cancelled")

    def wait(self, timeout=None, interval=0.05):
        """Polls until the reader ends (scripts and tests); returns the state."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() == "running":
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"frame reader {self.folder} still running after {timeout} s")
            time.sleep(interval)
        return self.state
