"""A one-line progress bar for the command line, drawn only on a terminal."""

from __future__ import annotations

import sys
import time

__all__ = ["ProgressBar"]


class ProgressBar:
    """``label [#####.....]  45%  1234/2750 frames`` on ``stream``, redrawn at most ten times a second.

    Nothing is written unless ``stream`` is a terminal: piped or redirected
    output stays clean.
    """

    def __init__(self, total, label, stream=None, width=30):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.total, self.label, self.width = max(int(total), 1), label, width
        self.done = 0
        self._last = 0.0

    def update(self, n):
        """Count ``n`` more frames done."""
        self.done += n
        now = time.perf_counter()
        if self.enabled and (now - self._last >= 0.1 or self.done >= self.total):
            self._last = now
            filled = self.width * self.done // self.total
            bar = "#" * filled + "." * (self.width - filled)
            self.stream.write(f"\r{self.label} [{bar}] {100 * self.done // self.total:3d}%  {self.done}/{self.total} frames")
            self.stream.flush()

    def close(self):
        """End the bar's line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
