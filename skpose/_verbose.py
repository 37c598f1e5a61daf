"""Progress messages of long fits and predictions, scikit-learn style: ``verbose`` > 0, on stdout.

Lines look like scikit-learn's own (``Pipeline(verbose=True)``)::

    [CascadeRegressor] ........ (layer 1 of 2) fit, total=   3.2s
    [TemporalSmoother] ... predict: frame 2000 of 9180 (22%), 1.1 s elapsed, about 3.9 s left
"""

from __future__ import annotations

import time
from contextlib import contextmanager

__all__ = ["VERBOSE", "timed", "Progress"]

#: The rule of every ``verbose`` parameter (scikit-learn's: an int >= 0 or a bool).
VERBOSE = ["verbose"]
# Predictions with fewer frames than this finish too soon to need progress lines.
_PROGRESS_MIN_FRAMES = 2000


def _line(source, message):
    head = f"[{source}] "
    return head + "." * max(70 - len(head) - len(message) - 1, 1) + " " + message


def _seconds(s):
    return f"{s / 60:4.1f}min" if s > 60 else f"{s:6.1f}s"


@contextmanager
def timed(source, message, verbose):
    """Print ``[source] ... message, total=  1.2s`` after the block when ``verbose``."""
    start = time.perf_counter()
    yield
    if verbose:
        print(_line(source, f"{message}, total={_seconds(time.perf_counter() - start)}"), flush=True)


class Progress:
    """Progress of a long loop over ``total`` frames: a line per tenth, with the time left.

    Silent unless ``verbose`` and ``total`` is at least a few thousand frames.
    """

    def __init__(self, source, what, total, verbose):
        self.source, self.what, self.total = source, what, int(total)
        self.on = bool(verbose) and self.total >= _PROGRESS_MIN_FRAMES
        self.start = time.perf_counter()
        self.next = 0.1

    def update(self, done):
        """``done`` of ``total`` frames are finished."""
        if not self.on or done < self.next * self.total:
            return
        while self.next * self.total <= done:
            self.next += 0.1
        spent = time.perf_counter() - self.start
        left = spent * (self.total - done) / max(done, 1)
        print(_line(self.source, f"{self.what}: frame {done} of {self.total} ({100 * done / self.total:.0f}%), "
                                 f"{spent:.1f} s elapsed, about {left:.1f} s left"), flush=True)
