"""The window manager's progress for a training job (in Blender 3.4 the mouse cursor turns into a
four-digit number while it is shown): begun once, updated only when the value changes, ended once,
whoever ends it. The three calls are given (wm.progress_begin, progress_update, progress_end in the
add-on), so this runs and is tested without Blender; `value` is what was last shown, None while not
shown."""


class WindowProgress:
    def __init__(self, begin, update, end, low=0, high=100):
        self._begin, self._update, self._end = begin, update, end
        self.low, self.high = low, high
        self.value = None

    @property
    def shown(self):
        return self.value is not None

    def show(self, value):
        """Shows value (clamped to low..high), beginning the progress when it is not shown."""
        value = min(self.high, max(self.low, value))
        if self.value is None:
            self._begin(self.low, self.high)
        if value != self.value:
            self._update(value)
        self.value = value

    def end(self):
        """Ends the progress if it is shown; safe to call again."""
        if self.value is not None:
            self.value = None
            self._end()
