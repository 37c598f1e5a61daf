"""Classic causal joint filters: the One Euro filter and the Kinect SDK's Holt filter.

Baselines for the learned temporal constraint. Both smooth each joint of a
skeleton stream, causally; they learn nothing. Given ``estimator``, they
smooth that model's corrected skeletons instead of the raw input. A causal
sequence model there (a :class:`~skpose.TemporalSmoother`) runs frame by frame
inside the filter, its state carried beside the filter's, so ``groups`` keeps
its sequences apart and ``stream()`` equals ``predict``.
"""

from __future__ import annotations

from numbers import Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils._param_validation import HasMethods, Interval
from sklearn.utils.validation import has_fit_parameter

from ._candidates import _unwrap
from ._causal import SequenceModelMixin
from ._docs import fill_doc
from ._params import SKELETON
from ._reduce import row_sum
from ._skeleton import get_skeleton
from ._validation import check_groups, split_skeleton_rows, validate_skeleton_data

__all__ = ["OneEuroFilter", "HoltFilter"]


class _JointFilter(SequenceModelMixin, RegressorMixin, BaseEstimator):
    """Fit/prepare shared by the joint filters; subclasses define _first/_step and _n_state."""

    _parameter_constraints = {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "skeleton": SKELETON,
    }

    def fit(self, X, y=None, groups=None):
        """Check the input layout (and fit ``estimator`` when given).

        Parameters
        ----------
        X : array-like of shape (n_samples, 80) or (n_samples, 60)
        y : array-like of shape (n_samples, 60), default=None
            Needed only when ``estimator`` is given.
        groups : array-like of shape (n_samples,), default=None
            Sequence id of each row, passed to ``estimator``'s ``fit`` when it
            takes one (a :class:`~skpose.TemporalSmoother`); otherwise unused.

        Returns
        -------
        self : object
        """
        self._validate_params()
        self.skeleton_ = get_skeleton(self.skeleton)
        if self.estimator is None:
            X = validate_skeleton_data(self, X, reset=True, skeleton=self.skeleton_)
            self.estimator_ = None
        else:
            if y is None:
                raise ValueError(f"{type(self).__name__} with an estimator needs y to fit it.")
            X, y = validate_skeleton_data(
                self, X, y, reset=True, skeleton=self.skeleton_, multi_output=True, y_numeric=True
            )
            check_groups(groups, X.shape[0])
            params = {} if groups is None or not has_fit_parameter(self.estimator, "groups") else {"groups": groups}
            self.estimator_ = clone(self.estimator).fit(X, y, **params)
            self._inner()  # an offline sequence model is refused here, not at the first predict
        self._single_output = False
        self.n_outputs_ = self.skeleton_.n_position_columns
        return self

    def _inner(self):
        """The fitted estimator when it is a causal sequence model (run frame by frame), else None."""
        inner = None if self.estimator_ is None else _unwrap(self.estimator_)
        if not isinstance(inner, SequenceModelMixin):
            return None
        if getattr(inner, "mode", "causal") != "causal":
            raise ValueError(
                f"{type(self).__name__} runs causally, frame by frame; its estimator has mode={inner.mode!r}, "
                "which looks at future frames. Use mode='causal', or filter the offline predictions yourself."
            )
        return inner

    def _validate_frames(self, X):
        return validate_skeleton_data(self, X, reset=False, skeleton=self.skeleton_)

    def _prepare(self, X):
        rows = split_skeleton_rows(X, self.skeleton_)
        conf = np.ascontiguousarray(rows.confidences)
        inner = self._inner()
        if inner is not None:
            # the sequence model's own per-row inputs; its outputs become the signal in _start/_next
            return (conf,) + tuple(inner._prepare(inner._check_frames(X)))
        signal = rows.positions.reshape(conf.shape[0], -1) if self.estimator_ is None else self.estimator_.predict(X)
        return self._signal(signal, conf), conf

    def _signal(self, values, conf):
        """Estimator outputs as (n, J, 3) joint positions, or a ValueError naming the width."""
        values = np.asarray(values, dtype=np.float64)
        n, J = conf.shape
        if values.ndim != 2 or values.shape[1] != 3 * J:
            raise ValueError(
                f"{type(self).__name__} smooths joint positions: its estimator must predict {3 * J} columns "
                f"(x, y, z of {J} joints), got shape {values.shape}."
            )
        return np.ascontiguousarray(values.reshape(n, J, 3))

    # The causal protocol: with a sequence model inside, each step first advances it, then the
    # filter on its output; the state is the filter's arrays, then the model's.
    def _start(self, inputs):
        inner = self._inner()
        if inner is None:
            return self._first(inputs)
        values, inner_state = inner._start(inputs[1:])
        out, state = self._first((self._signal(values, inputs[0]), inputs[0]))
        return out, state + tuple(inner_state)

    def _next(self, inputs, state):
        inner = self._inner()
        if inner is None:
            return self._step(inputs, state)
        k = self._n_state
        values, inner_state = inner._next(inputs[1:], state[k:])
        out, own = self._step((self._signal(values, inputs[0]), inputs[0]), state[:k])
        return out, own + tuple(inner_state)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = False
        tags.target_tags.multi_output = True
        return tags


def _flat(positions):
    return positions.reshape(positions.shape[0], -1)


@fill_doc
class OneEuroFilter(_JointFilter):
    """The One Euro filter (Casiez, Roussel & Vogel, CHI 2012) on every coordinate.

    An adaptive low-pass filter: the cutoff frequency grows with the filtered
    speed, :math:`f_c = f_{min} + \\beta |\\dot{\\hat x}|`, so slow motion is
    smoothed hard (little jitter) and fast motion lags little.

    Parameters
    ----------
    min_cutoff : float, default=1.0
        Minimum cutoff frequency :math:`f_{min}` in Hz.
    beta : float, default=0.007
        Speed coefficient, in Hz per (m/s).
    d_cutoff : float, default=1.0
        Cutoff frequency of the speed estimate, in Hz.
    frame_rate : float, default=30.0
        Frames per second of the input.
    estimator : estimator, default=None
        When given, filter its predictions instead of the raw skeleton.
    %(skeleton)s

    Attributes
    ----------
    estimator_ : estimator or None
    skeleton_ : Skeleton
    n_features_in_ : int

    Examples
    --------
    >>> from skpose import OneEuroFilter
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=2, random_state=0)
    >>> OneEuroFilter().fit(data.X).predict(data.X, groups=data.groups).shape
    (..., 60)
    """

    _parameter_constraints = {
        **_JointFilter._parameter_constraints,
        "min_cutoff": [Interval(Real, 0, None, closed="neither")],
        "beta": [Interval(Real, 0, None, closed="left")],
        "d_cutoff": [Interval(Real, 0, None, closed="neither")],
        "frame_rate": [Interval(Real, 0, None, closed="neither")],
    }

    def __init__(
        self, min_cutoff=1.0, beta=0.007, d_cutoff=1.0, frame_rate=30.0, *, estimator=None, skeleton="kinect20"
    ):
        self.min_cutoff = min_cutoff
        self.beta = beta
        self.d_cutoff = d_cutoff
        self.frame_rate = frame_rate
        self.estimator = estimator
        self.skeleton = skeleton

    def _smoothing(self, cutoff):
        r = 2.0 * np.pi * cutoff / self.frame_rate
        return r / (r + 1.0)

    _n_state = 2

    def _first(self, inputs):
        x = inputs[0]
        return _flat(x), (x, np.zeros_like(x))

    def _step(self, inputs, state):
        x = inputs[0]
        x_prev, dx_prev = state
        a_d = self._smoothing(self.d_cutoff)
        dx = a_d * (x - x_prev) * self.frame_rate + (1.0 - a_d) * dx_prev
        a = self._smoothing(self.min_cutoff + self.beta * np.abs(dx))
        x_hat = a * x + (1.0 - a) * x_prev
        return _flat(x_hat), (x_hat, dx)


@fill_doc
class HoltFilter(_JointFilter):
    """The Kinect SDK v1 joint filter: Holt double exponential smoothing.

    Per joint, as in the SDK's ``NUI_TRANSFORM_SMOOTH_PARAMETERS`` and its
    joint-filter sample: a jitter filter (moves smaller than
    ``jitter_radius`` are damped in proportion), then Holt smoothing of level
    and trend, a forecast ``prediction`` frames ahead, and a clamp so the
    output stays within ``max_deviation_radius`` of the raw input. Inferred
    joints (confidence below 0.5) use twice the jitter and deviation radii.

    Parameters
    ----------
    smoothing : float in [0, 1), default=0.5
    correction : float in [0, 1], default=0.5
    prediction : float >= 0, default=0.5
        Frames to predict ahead.
    jitter_radius : float, default=0.05
        Metres.
    max_deviation_radius : float, default=0.04
        Metres.
    estimator : estimator, default=None
        When given, filter its predictions instead of the raw skeleton.
    %(skeleton)s

    Attributes
    ----------
    estimator_ : estimator or None
    skeleton_ : Skeleton
    n_features_in_ : int

    Examples
    --------
    >>> from skpose import HoltFilter
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=2, random_state=0)
    >>> HoltFilter().fit(data.X).predict(data.X, groups=data.groups).shape
    (..., 60)
    """

    _parameter_constraints = {
        **_JointFilter._parameter_constraints,
        "smoothing": [Interval(Real, 0, 1, closed="left")],
        "correction": [Interval(Real, 0, 1, closed="both")],
        "prediction": [Interval(Real, 0, None, closed="left")],
        "jitter_radius": [Interval(Real, 0, None, closed="neither")],
        "max_deviation_radius": [Interval(Real, 0, None, closed="neither")],
    }

    def __init__(
        self,
        smoothing=0.5,
        correction=0.5,
        prediction=0.5,
        jitter_radius=0.05,
        max_deviation_radius=0.04,
        *,
        estimator=None,
        skeleton="kinect20",
    ):
        self.smoothing = smoothing
        self.correction = correction
        self.prediction = prediction
        self.jitter_radius = jitter_radius
        self.max_deviation_radius = max_deviation_radius
        self.estimator = estimator
        self.skeleton = skeleton

    def _radii(self, conf):
        factor = np.where(conf < 0.5, 2.0, 1.0)[..., None]
        return self.jitter_radius * factor, self.max_deviation_radius * factor

    def _clamp(self, predicted, raw, max_dev):
        dist = np.sqrt(row_sum((predicted - raw) ** 2))[..., None]
        w = np.where(dist > max_dev, max_dev / np.where(dist > 0, dist, 1.0), 1.0)
        return raw + w * (predicted - raw)

    _n_state = 4

    def _first(self, inputs):
        raw = inputs[0]
        zeros = np.zeros_like(raw)
        # state: last raw, level, trend, frames seen
        return _flat(raw), (raw, raw, zeros, np.ones(raw.shape[0]))

    def _step(self, inputs, state):
        raw, conf = inputs
        raw_prev, level_prev, trend_prev, seen = state
        jitter, max_dev = self._radii(conf)
        second = (seen == 1)[:, None, None]
        # from the third frame: jitter filter, then Holt's level and trend
        dist = np.sqrt(row_sum((raw - level_prev) ** 2))[..., None]
        ratio = np.minimum(dist / jitter, 1.0)
        dejittered = ratio * raw + (1.0 - ratio) * level_prev
        level = (1.0 - self.smoothing) * dejittered + self.smoothing * (level_prev + trend_prev)
        # the SDK starts the level at the mean of the first two raw frames
        level = np.where(second, 0.5 * (raw + raw_prev), level)
        trend = self.correction * (level - level_prev) + (1.0 - self.correction) * trend_prev
        out = self._clamp(level + self.prediction * trend, raw, max_dev)
        return _flat(out), (raw, level, trend, seen + 1)
