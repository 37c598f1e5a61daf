"""PersonCalibration: a few seconds of one person's paired frames adapt a fitted corrector to them."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils._param_validation import HasMethods

from ._docs import fill_doc
from ._forest import default_estimator
from ._offset import known_mean
from ._params import SKELETON
from ._scale import scale_from_positions, world_unit
from ._skeleton import get_skeleton
from ._targets import SkeletonTargetTagsMixin
from ._validation import check_fitted, split_skeleton_rows, validate_skeleton_data

__all__ = ["PersonCalibration"]


@fill_doc
class PersonCalibration(SkeletonTargetTagsMixin, RegressorMixin, BaseEstimator):
    """A per-joint offset learned from one person's paired frames, added to a corrector's output.

    A real tracker misplaces each person's joints a little differently
    (clothing, body shape), and a model trained on other people cannot know
    how: on held-out subjects that part of the error stays. Given a few
    seconds of the new person's frames with ground truth (a marker system,
    or a calibration pose), ``fit`` measures the corrector's mean residual
    per joint coordinate, in units of the skeleton scale,
    :math:`\\delta = \\overline{(GT - CT) / \\lambda(ST)}`, and ``predict``
    returns :math:`CT + \\lambda(ST)\\, \\delta` (the offset follows the
    person's size as Eq. 6 does).

    Wrap an already fitted corrector in :class:`~sklearn.frozen.FrozenEstimator`
    so that ``fit`` only calibrates: ``PersonCalibration(FrozenEstimator(model))
    .fit(X_person, y_person)``. An unfrozen ``estimator`` is fitted on the same
    rows first (its in-sample residual, and so the offset, is then near 0).

    Parameters
    ----------
    estimator : skeleton corrector, default=None
        Anything whose ``predict`` returns corrected skeletons
        (:class:`OffsetForestRegressor`, :class:`CascadeRegressor`,
        :class:`TemporalSmoother`, ...). ``None`` means
        ``OffsetForestRegressor()``.
    %(skeleton)s

    Attributes
    ----------
    estimator_ : estimator
        The fitted (or frozen) corrector.
    offset_ : ndarray of shape (3 J,)
        :math:`\\delta`, the mean residual over the calibration frames in
        template units.
    skeleton_ : Skeleton
    n_features_in_ : int

    See Also
    --------
    sklearn.frozen.FrozenEstimator : Keeps a fitted model as it is.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.frozen import FrozenEstimator
    >>> from skpose import OffsetForestRegressor, PersonCalibration
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=6, n_subjects=3, random_state=0)
    >>> model = OffsetForestRegressor(10, random_state=0).fit(data.X[data.subject < 2], data.y[data.subject < 2])
    >>> new = data.subject == 2
    >>> first = new & (data.groups == data.groups[new][0])       # the new person's first take
    >>> calibrated = PersonCalibration(FrozenEstimator(model)).fit(data.X[first][:45], data.y[first][:45])
    >>> calibrated.offset_.shape
    (60,)
    >>> calibrated.predict(data.X[new & ~first]).shape
    (..., 60)
    """

    _parameter_constraints = {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "skeleton": SKELETON,
    }

    def __init__(self, estimator=None, *, skeleton="kinect20"):
        self.estimator = estimator
        self.skeleton = skeleton

    def _scale(self, X):
        return world_unit(scale_from_positions(split_skeleton_rows(X, self.skeleton_).positions, self.skeleton_))

    def fit(self, X, y, **fit_params):
        """Fit (or keep, when frozen) the corrector and measure its mean residual on these rows.

        Parameters
        ----------
        X : array-like of shape (n_samples, 3 J or 4 J)
            The person's tracked skeletons.
        y : array-like of shape (n_samples, 3 J)
            Their ground truth; NaN where a joint has none (that joint's
            offset is then measured on the frames that know it, or 0).
        **fit_params : dict
            Passed to the corrector's ``fit`` (e.g. ``groups``).

        Returns
        -------
        self : PersonCalibration
        """
        self._validate_params()
        sk = get_skeleton(self.skeleton)
        X, y = validate_skeleton_data(
            self, X, y, reset=True, skeleton=sk, multi_output=True, y_numeric=True, allow_nan_y=True
        )
        if y.ndim != 2 or y.shape[1] != sk.n_position_columns:
            raise ValueError(
                f"y has shape {y.shape}; expected (n_samples, {sk.n_position_columns}) "
                f"ground-truth joint positions of skeleton {sk.name!r}."
            )
        self.skeleton_ = sk
        self.estimator_ = clone(default_estimator(self.estimator)).fit(X, y, **fit_params)
        residual = (y - np.asarray(self.estimator_.predict(X), dtype=np.float64)) / self._scale(X)[:, None]
        self.offset_ = known_mean(residual)  # ground truth with gaps: a coordinate never known gets 0
        return self

    def predict(self, X, **predict_params):
        """The corrector's output plus :math:`\\lambda(ST)\\, \\delta`.

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)
        **predict_params : dict
            Passed to the corrector's ``predict`` (e.g. ``groups``).

        Returns
        -------
        y_pred : ndarray of shape (n_samples, 3 J)
        """
        check_fitted(self)
        X = validate_skeleton_data(self, X, reset=False, skeleton=self.skeleton_)
        pred = np.asarray(self.estimator_.predict(X, **predict_params), dtype=np.float64)
        return pred + self._scale(X)[:, None] * self.offset_
