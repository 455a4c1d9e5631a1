"""Work done on Blender's main thread in slices between redraws, instead of in a Python thread.

Blender's Python integration is not thread safe: a Python thread still running while Blender goes on
(its drawing, file loading, quitting) ends in random crashes (Blender's API documentation, "Strange
errors when using the threading module"; a frame reader's thread segfaulted Blender once in three CI
runs of test_ui_rigged). Long work is therefore a generator whose every `yield` is a point where it
may pause; a timer or a poll advances it for a few milliseconds at a time (Sliced), and a script runs
it to its end (finish). Needs no bpy.
"""

import time

#: The most seconds of work one advance does: the main thread stays free for redraws and clicks.
SLICE_S = 0.04
#: What a step yields to end its slice at once: the step before or after it is long, and shares its
#: slice with nothing else.
END_SLICE = object()


class Sliced:
    """A generator of steps advanced a slice at a time; `done` once it has returned, `result` what it
    returned. An exception in a step propagates from advance()."""

    def __init__(self, steps):
        self._steps = steps
        self.done = False
        self.result = None

    def advance(self, seconds=SLICE_S):
        """Runs steps until the generator returns (True) or `seconds` have passed (False)."""
        deadline = time.perf_counter() + seconds
        while not self.done:
            try:
                step = next(self._steps)
            except StopIteration as end:
                self.done, self.result = True, end.value
                break
            if step is END_SLICE or time.perf_counter() >= deadline:
                break
        return self.done

    def close(self):
        """Abandons the work where it stands (the generator's `finally` blocks run)."""
        self._steps.close()


def finish(steps):
    """Runs the generator `steps` to its end at once; returns what it returned."""
    while True:
        try:
            next(steps)
        except StopIteration as end:
            return end.value
