"""The lines a child process prints on a pipe, read without blocking and without a thread (Blender's
Python must run no thread of its own: core/slices.py says why). Needs no bpy."""

import os

#: Bytes one os.read takes from the pipe.
_READ_BYTES = 1 << 16


class PipeLines:
    """Reads the pipe `pipe` (a subprocess.Popen's stdout) as it fills; `ended` once the child closed it."""

    def __init__(self, pipe):
        self._pipe = pipe
        self._fd = pipe.fileno()
        os.set_blocking(self._fd, False)
        self._partial = b""  # a line whose end has not come yet
        self.ended = False

    def read(self):
        """The whole lines (bytes, without their newline) printed since the last call; at the end of the
        pipe, its last line even without a newline."""
        chunks = [self._partial]
        while not self.ended:
            try:
                chunk = os.read(self._fd, _READ_BYTES)
            except BlockingIOError:
                break
            if not chunk:
                self.ended = True
            chunks.append(chunk)
        lines = b"".join(chunks).split(b"\n")
        self._partial = lines.pop()
        if self.ended and self._partial:
            lines.append(self._partial)
            self._partial = b""
        return lines

    def close(self):
        self._pipe.close()
