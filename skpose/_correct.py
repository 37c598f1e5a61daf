"""Correcting a whole recording frame by frame: the engine of ``skpose correct`` and ``skpose demo``.

A recording (a reader's Bunch) is cut into runs of tracked frames and runs of
lost frames (the tracker lost the person: every joint zero or missing).
Tracked runs go through the model: a causal sequence model (a
:class:`TemporalSmoother`, a filter) frame by frame through its ``stream()``,
restarted at the start of every run; an offline smoother one run at a time;
a per-frame model in chunks. Lost frames are not given to the model: they
are written as lost rows, all joints ``0`` (the trackers' own mark, so that
every reader reads them back as lost) and tag NaN. Output rows keep the
input's frame ids and times, one output row per input row.
"""

from __future__ import annotations

import numpy as np

from .datasets._csv import CsvRows
from .datasets._tracker_text import KinectTextRows

__all__ = ["OUTPUT_FORMATS", "RecordingWriter", "correct_recording"]

#: Output format name -> file extension.
OUTPUT_FORMATS = {"csv": ".csv", "kinect-text": ".txt"}
_CHUNK = 256


def _runs(tracked):
    """``(start, stop, is_tracked)`` of the maximal runs of equal ``tracked`` values."""
    tracked = np.asarray(tracked, dtype=bool)
    edges = np.flatnonzero(np.diff(tracked.astype(np.int8))) + 1
    bounds = np.concatenate([[0], edges, [tracked.size]])
    return [(int(a), int(b), bool(tracked[a])) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


class _Runner:
    """One estimator's outputs over consecutive blocks of one run of frames."""

    def __init__(self, estimator, skeleton):
        self.estimator = estimator
        causal = hasattr(estimator, "stream") and getattr(estimator, "mode", "causal") == "causal"
        self.stream = estimator.stream() if causal else None
        # offline smoothers look at the whole run; per-frame models take any chunk
        self.whole_runs = hasattr(estimator, "stream") and not causal
        # a model fitted on positions only is given positions only (no warning about confidences)
        p = skeleton.n_position_columns
        self.columns = slice(0, p) if getattr(estimator, "n_features_in_", None) == p else slice(None)

    def restart(self):
        if self.stream is not None:
            self.stream.reset()

    def __call__(self, X):
        X = X[:, self.columns]
        if self.stream is not None:
            return np.array([self.stream.update(x) for x in X])
        return np.asarray(self.estimator.predict(X), dtype=np.float64)


def correct_recording(model, data, write, progress=None, chunk=_CHUNK):
    """Correct every tracked frame of ``data`` with ``model`` and hand the rows to ``write``.

    Parameters
    ----------
    model : Bunch
        As :func:`skpose.load_model` returns: ``corrector``, ``tagger``, ``skeleton``.
    data : Bunch
        A reader's output: ``X`` and ``tracked``.
    write : callable
        ``write(rows, positions, tags)`` for each block: ``rows`` a slice of
        the recording, ``positions`` (m, 3 J), ``tags`` (m,) or None.
    progress : ProgressBar, default=None
    chunk : int, default=256
        Frames a block.

    Returns
    -------
    n_lost : int
        Frames written as lost.
    """
    sk = model.skeleton
    X = np.asarray(data.X, dtype=np.float64)
    runners = [_Runner(model.corrector, sk)] + ([_Runner(model.tagger, sk)] if model.tagger is not None else [])
    n_lost = 0
    for start, stop, tracked in _runs(data.tracked):
        for runner in runners:
            runner.restart()
        step = stop - start if any(r.whole_runs for r in runners) and tracked else chunk
        for lo in range(start, stop, step):
            hi = min(lo + step, stop)
            if tracked:
                outputs = [runner(X[lo:hi]) for runner in runners]
            else:
                outputs = [np.zeros((hi - lo, sk.n_position_columns)), np.full(hi - lo, np.nan)][: len(runners)]
                n_lost += hi - lo
            write(slice(lo, hi), outputs[0], outputs[1] if len(outputs) > 1 else None)
            if progress is not None:
                progress.update(hi - lo)
    return n_lost


class RecordingWriter:
    """Writes the corrected rows of one recording, in ``"csv"`` or ``"kinect-text"`` (a context manager).

    The CSV file has ``frame``, ``time`` (when the recording has times), the
    joint positions and ``tag`` (when ``tags``); the Kinect text layout has
    frame ids and positions only.
    """

    def __init__(self, path, fmt, skeleton, data, *, tags):
        if fmt not in OUTPUT_FORMATS:
            raise ValueError(f"Unknown output format {fmt!r}; known: {sorted(OUTPUT_FORMATS)}.")
        self._data = data
        self._time = data.get("time")
        self._handle = open(path, "w", encoding="utf-8", newline="\n")
        if fmt == "csv":
            self._rows = CsvRows(self._handle, skeleton, frame_ids=True, time=self._time is not None, tags=tags)
        else:
            self._rows = KinectTextRows(self._handle, skeleton)
        self._csv = fmt == "csv"

    def __call__(self, rows, positions, tags):
        frame_ids = np.asarray(self._data.frame_ids)[rows]
        if not self._csv:
            self._rows.write(positions, frame_ids)
            return
        time = None if self._time is None else np.asarray(self._time)[rows]
        self._rows.write(positions, frame_ids=frame_ids, time=time, tags=tags)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._handle.close()
