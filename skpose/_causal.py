"""One driver for every causal sequence model: batch prediction and live streaming.

A causal model provides three methods over per-row inputs:

* ``_prepare(X) -> inputs``: a tuple of arrays, one row per frame;
* ``_start(inputs) -> (outputs, state)``: the first frame of sequences;
* ``_next(inputs, state) -> (outputs, state)``: a later frame, given the state
  left by the previous one (a tuple of arrays, one row per sequence).

:func:`run_causal` advances all sequences in lockstep (frame t of every
sequence at once, so numpy works on batches) and :class:`CausalStream` feeds
one frame at a time. Both call the same methods on the same rows, so a stream
reproduces ``predict`` exactly.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
from sklearn.utils.metadata_routing import _routing_enabled
from sklearn.utils.validation import validate_data

from ._skeleton import get_skeleton
from ._validation import (
    _plain_rows,
    check_fitted,
    check_groups,
    conform_skeleton_input,
    sequence_indices,
    skeleton_targets,
)
from .metrics import mean_sum_joint_error, tag_rms_error

__all__ = [
    "run_causal", "CausalStream", "SequenceModelMixin", "negated_error", "SequenceRoutingWarning",
    "warn_if_unrouted",
]


class SequenceRoutingWarning(UserWarning):
    """A sequence model was fitted or scored inside a search without ``groups``.

    Without metadata routing, ``GridSearchCV``, ``cross_validate`` and the like
    keep ``groups`` for their splitter and never pass it to the model, which
    then takes every training or test fold for one long sequence: the temporal
    term links the last frame of one sequence to the first of the next. The fix
    is ``sklearn.set_config(enable_metadata_routing=True)``; the warning is given
    once per process.
    """


_ROUTING_WARNED = False


def _inside_model_selection():
    """Whether a caller up the stack is scikit-learn's model selection (a search or cross-validation).

    Frames are walked by module name, so the check also holds in joblib workers,
    where ``_fit_and_score`` of ``sklearn.model_selection._validation`` is on the stack.
    """
    frame = sys._getframe(2)
    while frame is not None:
        if frame.f_globals.get("__name__", "").startswith("sklearn.model_selection"):
            return True
        frame = frame.f_back
    return False


def warn_if_unrouted(model, groups, what):
    """Warn once when ``model`` is fitted or used without ``groups`` in a search, routing off."""
    global _ROUTING_WARNED
    if _ROUTING_WARNED or groups is not None or _routing_enabled() or not _inside_model_selection():
        return
    _ROUTING_WARNED = True
    warnings.warn(
        f"{type(model).__name__}.{what} was called without groups inside a scikit-learn search or "
        "cross-validation while metadata routing is off: each fold is treated as one long sequence, "
        "joining the last frame of a sequence to the first of the next. Call "
        "sklearn.set_config(enable_metadata_routing=True) so that groups reaches the model "
        "(ignore this if the data are a single sequence).",
        SequenceRoutingWarning,
        stacklevel=3,
    )


def _take(inputs, rows):
    return tuple(a[rows] for a in inputs)


def run_causal(model, inputs, seqs, n_outputs, progress=None):
    """Outputs of ``model`` for every row, sequences given as lists of row indices.

    ``progress``, if given, is told after each step how many frames are done
    (see :class:`skpose._verbose.Progress`).
    """
    n = inputs[0].shape[0]
    out = np.empty((n, n_outputs))
    if not seqs:
        return out
    lengths = np.array([len(s) for s in seqs])
    table = np.full((len(seqs), lengths.max()), -1, dtype=np.intp)
    for k, s in enumerate(seqs):
        table[k, : len(s)] = s
    rows = table[:, 0]
    out[rows], state = model._start(_take(inputs, rows))
    done = rows.size
    for t in range(1, table.shape[1]):
        live = lengths > t
        rows = table[live, t]
        state = tuple(s[live[lengths > t - 1]] for s in state)
        out[rows], state = model._next(_take(inputs, rows), state)
        done += rows.size
        if progress is not None:
            progress.update(done)
    return out


class CausalStream:
    """Frame-by-frame use of a fitted causal model.

    Parameters
    ----------
    model : fitted causal model
        A :class:`TemporalSmoother` (causal mode) or a filter.

    Examples
    --------
    >>> from skpose import OneEuroFilter
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=1, random_state=0)
    >>> live = OneEuroFilter().fit(data.X).stream()
    >>> live.update(data.X[0]).shape
    (60,)
    >>> live.reset()
    """

    def __init__(self, model):
        self._model = model
        self._state = None

    def reset(self):
        """Start a new sequence."""
        self._state = None

    def update(self, frame):
        """The model's output for the next frame of the current sequence.

        Parameters
        ----------
        frame : array-like of shape (n_features,), (1, n_features), (J, 3) or (J, 4)
            One skeleton row, or one frame's joint array (positions, then
            confidence as a fourth channel).

        Returns
        -------
        output : ndarray of shape (n_outputs,), or float for a single output
        """
        row = np.asarray(frame, dtype=np.float64)
        if row.ndim == 1:
            row = row[None, :]
        elif row.ndim == 2 and row.shape[0] != 1 and row.shape[1] in (3, 4):
            row = row[None]  # one frame's (J, 3) or (J, 4) joint array
        if row.ndim not in (2, 3) or row.shape[0] != 1:
            raise ValueError(f"update() takes one frame, got shape {row.shape}; use predict for batches.")
        inputs = self._model._prepare(self._model._check_frames(row))
        if self._state is None:
            out, self._state = self._model._start(inputs)
        else:
            out, self._state = self._model._next(inputs, self._state)
        return self._model._format_stream(out)


class SequenceModelMixin:
    """``predict``/``score``/``stream`` with ``groups`` for causal sequence models.

    Subclasses set ``_single_output`` and ``n_outputs_`` in ``fit`` and
    implement the protocol above; ``_run`` may be overridden (offline modes).
    ``groups`` is requested by default for metadata routing.
    """

    __metadata_request__fit = {"groups": True}
    __metadata_request__predict = {"groups": True}
    __metadata_request__score = {"groups": True}

    def _check_frames(self, X):
        check_fitted(self)
        return self._validate_frames(X)

    def _validate_frames(self, X):
        # NaN and untracked joints are left to the wrapped skeleton estimator, which imputes them
        if _plain_rows(self, X):
            if np.isinf(X).any():
                raise ValueError("Input X contains infinity or a value too large for dtype('float64').")
            return X
        X = conform_skeleton_input(self, X, getattr(self, "_input_skeleton", None), reset=False)
        return validate_data(self, X, reset=False, dtype=np.float64, ensure_all_finite="allow-nan")

    def _run(self, inputs, groups):
        return run_causal(self, inputs, sequence_indices(groups), self.n_outputs_)

    def _format_stream(self, out):
        return float(out[0, 0]) if self._single_output else out[0].copy()

    def _score_skeleton(self):
        return getattr(self, "skeleton_", None)

    def predict(self, X, groups=None):
        """Causal predictions, rows in input order.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        groups : array-like of shape (n_samples,), default=None
            Sequence id of each row; rows of a sequence are in time order and
            sequences may be interleaved. ``None`` means one sequence.

        Returns
        -------
        y_pred : ndarray of shape (n_samples,) or (n_samples, n_outputs)
        """
        X = self._check_frames(X)
        g = check_groups(groups, X.shape[0])
        if X.shape[0] == 0:
            raise ValueError("Found array with 0 sample(s); predict needs at least one frame.")
        warn_if_unrouted(self, groups, "predict")
        out = self._run(self._prepare(X), g)
        return out[:, 0] if self._single_output else out

    def score(self, X, y, groups=None, sample_weight=None):
        """Negated error: -msJE (metres) for skeletons, -RMS for tags.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
        groups : array-like of shape (n_samples,), default=None
        sample_weight : array-like of shape (n_samples,), default=None

        Returns
        -------
        score : float
            Higher is better, so ``GridSearchCV(scoring=None)`` needs no scorer.
        """
        return negated_error(
            y, self.predict(X, groups=groups), self._score_skeleton(), sample_weight
        )

    def stream(self):
        """A live-input model: ``update(frame) -> output`` and ``reset()``.

        Returns
        -------
        CausalStream
            Gives exactly what :meth:`predict` gives for the same sequence.
        """
        check_fitted(self)
        return CausalStream(self)


def negated_error(y, y_pred, skeleton=None, sample_weight=None):
    """-RMS for one output, -msJE for skeleton rows, -RMSE over outputs otherwise."""
    y = np.asarray(skeleton_targets(y), dtype=np.float64)
    y_pred = np.asarray(y_pred, dtype=np.float64)
    if y.ndim == 1:
        return -tag_rms_error(y, y_pred, sample_weight=sample_weight)
    if skeleton is not None and y.shape[1] == get_skeleton(skeleton).n_position_columns:
        return -mean_sum_joint_error(y, y_pred, sample_weight=sample_weight, skeleton=skeleton)
    err = np.mean((y - y_pred) ** 2, axis=1)
    return -float(np.sqrt(np.average(err, weights=sample_weight)))
