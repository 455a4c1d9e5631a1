"""Quitting Blender while the add-on is busy (run under xvfb-run by run.sh; skipped without the rigged
robots): a Blender window (busy_at_quit.py) is quit while the frame reader starts, while it reads,
after File > New stopped it, and while training runs, each twice. A frame reader's Python thread once
segfaulted Blender (the crash report's stack was that thread's, at queue.put); each quit must end
with exit status 0, no crash report, and no reader or worker process or read folder left behind."""

import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

MOMENTS = ("start", "mid-read", "new-file", "training")
REPEATS = 2
CHILD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "busy_at_quit.py")


def alive(pid):
    """True while the process exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def quit_while(moment):
    """Runs busy_at_quit.py at `moment`; returns the failure's description, or None."""
    # Its own temporary folder, where Blender writes a crash report (NAME.crash.txt).
    tmp = helpers.temp_dir()
    started = time.monotonic()
    run = subprocess.run([helpers.BLENDER, "--factory-startup", "--enable-event-simulate", "--python-exit-code", "1",
                          "--python", CHILD, "--", moment], capture_output=True, text=True, timeout=400,
                         env=dict(os.environ, TMPDIR=tmp))
    out = run.stdout + run.stderr
    print(f"quit while {moment}: exit status {run.returncode} after {time.monotonic() - started:.1f} s", flush=True)
    if run.returncode != 0 or "UI test: ok" not in out:
        return f"exit status {run.returncode}:\n{out[-3000:]}"
    reports = [os.path.join(tmp, name) for name in os.listdir(tmp) if name.endswith(".crash.txt")]
    if reports:
        with open(reports[0]) as f:
            return f"a crash report {reports[0]}:\n{f.read()}"
    busy = next(line for line in out.splitlines() if line.startswith("BUSY "))
    fields = dict(field.split("=", 1) for field in busy.split()[1:])
    deadline = time.monotonic() + 5  # a killed process may take a moment to go
    left = [int(p) for p in fields["pids"].split(",")]
    while left and time.monotonic() < deadline:
        left = [pid for pid in left if alive(pid)]
        time.sleep(0.1)
    if left:
        return f"processes left running: {left}"
    folders = [f for f in fields["folders"].split(",") if os.path.exists(f)]
    if folders:
        return f"folders left behind: {folders}"
    return None


def main():
    scene = helpers.robots_scene_path()
    if scene is None:
        print(f"SKIP test_ui_quit: needs the rigged robots in {os.path.abspath(helpers.RIGGED_DATA)}", flush=True)
        return 0
    failures = []
    for _ in range(REPEATS):
        for moment in MOMENTS:
            failure = quit_while(moment)
            if failure:
                failures.append(f"quit while {moment}: {failure}")
                print(failures[-1], flush=True)
    print(f"test_ui_quit: {len(MOMENTS) * REPEATS - len(failures)} of {len(MOMENTS) * REPEATS} quits clean", flush=True)
    return 1 if failures else 0


code = main()
sys.stdout.flush()
helpers._remove_temp_dirs()  # os._exit skips atexit
os._exit(code)
