"""The candidate protocol: per-tree (or per-neighbour) predictions of a fitted model.

The temporal smoother needs, for every frame, the T candidates that form the
kernel density of Eq. 5/16 and the frame's scale (the bandwidth is
:math:`\\lambda_i h` for skeleton offsets, h otherwise).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.frozen import FrozenEstimator
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline
from sklearn.utils._param_validation import HasMethods
from sklearn.utils.validation import check_is_fitted

from ._leaves import LeafTable
from ._params import validate_args

__all__ = ["Candidates", "candidates", "candidate_source"]


class Candidates(NamedTuple):
    """Candidates of each frame and its scale.

    Attributes
    ----------
    values : ndarray of shape (n, K, n_outputs), or (n, K) for a single output
    scale : ndarray of shape (n,)
        :math:`\\lambda(ST)` for skeleton estimators, ones otherwise.
    """

    values: np.ndarray
    scale: np.ndarray


def _unwrap(estimator):
    # FrozenEstimator keeps the fitted model in .estimator and never refits it.
    while isinstance(estimator, FrozenEstimator):
        estimator = estimator.estimator
    return estimator


def _squeeze(values, n_outputs):
    return values[..., 0] if n_outputs == 1 else values


class _ForestSource:
    def __init__(self, forest):
        self.table = LeafTable(forest)

    def __call__(self, X):
        values = self.table.candidates(X)
        return Candidates(_squeeze(values, self.table.n_outputs), np.ones(values.shape[0]))


class _NeighborsSource:
    def __init__(self, knn):
        # scikit-learn keeps the training targets in the private _y; tests check
        # that the candidates' mean is the model's prediction.
        if not hasattr(knn, "_y"):
            raise TypeError(
                "This scikit-learn's KNeighborsRegressor keeps no training targets in '_y'; "
                "skpose cannot read its neighbours' targets as candidates."
            )
        self.knn = knn

    def __call__(self, X):
        # The paper's KNNS: an unweighted mixture over the k neighbours' targets.
        idx = self.knn.kneighbors(X, return_distance=False)
        values = np.asarray(self.knn._y)[idx]
        return Candidates(values, np.ones(values.shape[0]))


class _MethodSource:
    def __init__(self, estimator):
        self.estimator = estimator

    def __call__(self, X):
        return Candidates(*self.estimator.predict_candidates(X))


class _PipelineSource:
    def __init__(self, pipeline):
        self.head = pipeline[:-1]
        self.final = candidate_source(pipeline[-1])

    def __call__(self, X):
        return self.final(self.head.transform(X))


def candidate_source(estimator):
    """A callable ``X -> Candidates`` for a fitted estimator, with tables built once.

    Supported: skpose estimators with ``predict_candidates``; scikit-learn's
    ``RandomForestRegressor`` and ``ExtraTreesRegressor`` (one candidate per
    tree); ``KNeighborsRegressor`` (one per neighbour, uniform weights); a
    ``Pipeline`` ending in one of these; any of them inside ``FrozenEstimator``.
    """
    est = _unwrap(estimator)
    if hasattr(est, "predict_candidates"):
        check_is_fitted(est)
        return _MethodSource(est)
    if isinstance(est, Pipeline):
        return _PipelineSource(est)
    if isinstance(est, (RandomForestRegressor, ExtraTreesRegressor)):
        check_is_fitted(est)
        return _ForestSource(est)
    if isinstance(est, KNeighborsRegressor):
        check_is_fitted(est)
        return _NeighborsSource(est)
    raise TypeError(
        f"{type(est).__name__} does not provide candidates; use a skpose estimator, a "
        "RandomForestRegressor, ExtraTreesRegressor or KNeighborsRegressor (optionally at the "
        "end of a Pipeline or inside FrozenEstimator)."
    )


@validate_args({"estimator": [HasMethods(["fit", "predict"])], "X": ["array-like"]})
def candidates(estimator, X):
    """Per-tree or per-neighbour predictions of a fitted model, with the frame scale.

    Parameters
    ----------
    estimator : fitted estimator
        See :func:`candidate_source` for what is supported.
    X : array-like
        Input rows, as for ``estimator.predict``.

    Returns
    -------
    Candidates
        ``(values, scale)``: values of shape (n, K, n_outputs), or (n, K) for a
        single-output model; the mean over K is the model's prediction for
        forests and uniform k-NN.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.ensemble import RandomForestRegressor
    >>> from skpose import candidates
    >>> rng = np.random.default_rng(0)
    >>> X, y = rng.normal(size=(40, 3)), rng.uniform(size=40)
    >>> forest = RandomForestRegressor(n_estimators=7, random_state=0).fit(X, y)
    >>> values, scale = candidates(forest, X[:5])
    >>> values.shape
    (5, 7)
    >>> bool(np.allclose(values.mean(axis=1), forest.predict(X[:5]), atol=1e-6))
    True
    """
    return candidate_source(estimator)(X)
