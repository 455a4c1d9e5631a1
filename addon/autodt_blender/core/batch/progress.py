"""Task progress through files: a running task writes `<progress dir>/<task>.json` (where it runs,
its stage, iteration and time left; at most once a second and at each stage) and the runner reads
them to show what runs. Files on the shared path work the same for a local cluster and a farm,
and need no connection back from the workers."""

import json
import os
import socket
import time

#: Seconds between two writes of one task's progress (stage changes are written at once).
WRITE_INTERVAL_S = 1.0


def file_name(task_id):
    return task_id.replace("->", "-to-").replace("/", "--") + ".json"


class Reporter:
    """Writes one task's progress file."""

    def __init__(self, folder, task_id, kind):
        self.path = os.path.join(folder, file_name(task_id))
        self.state = {"id": task_id, "kind": kind, "host": socket.gethostname(), "pid": os.getpid(),
                      "state": "running", "stage": "", "iteration": 0, "total": 0, "eta_s": -1.0,
                      "error": "", "started": time.time()}
        self.written = 0.0
        os.makedirs(folder, exist_ok=True)
        self._write()

    def update(self, **fields):
        stage_changed = fields.get("stage", self.state["stage"]) != self.state["stage"]
        self.state.update(fields)
        if stage_changed or time.monotonic() - self.written >= WRITE_INTERVAL_S:
            self._write()

    def event(self, event):
        """A JSON line of the CLI (`train --json` progress events)."""
        if event.get("event") == "progress" and "iteration" in event:
            self.update(stage=event.get("stage", ""), iteration=event.get("iteration", 0),
                        total=event.get("total", 0), eta_s=event.get("eta_s", -1.0))

    def finish(self, state, error=""):
        self.state.update(state=state, error=error)
        self._write()

    def _write(self):
        self.state["updated"] = time.time()
        tmp = f"{self.path}.tmp{os.getpid()}"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(self.state, f)
        os.replace(tmp, self.path)
        self.written = time.monotonic()


def read(folder, task_id):
    """The last progress a task wrote, or None."""
    try:
        with open(os.path.join(folder, file_name(task_id)), encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def clear(folder):
    """Removes the progress files of an earlier run (a stopped batch leaves them saying running)."""
    if os.path.isdir(folder):
        for name in os.listdir(folder):
            if name.endswith(".json") or ".json.tmp" in name:
                os.remove(os.path.join(folder, name))


def describe(state):
    """"tube->bar: simnet 40% (12 s left) on host:pid" for a running task's progress."""
    where = f"{state.get('host', '?')}:{state.get('pid', '?')}"
    stage = state.get("stage") or "starting"
    total, iteration = state.get("total", 0), state.get("iteration", 0)
    part = f" {100 * iteration // total}%" if total else ""
    eta = state.get("eta_s", -1.0)
    left = f", {eta:.0f} s left" if total and eta is not None and eta >= 0 else ""
    return f"{state['id']}: {stage}{part}{left} on {where}"
