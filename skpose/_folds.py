"""Folds over sequences and out-of-fold predictions, for the models that train on their own residuals.

A forest is nearly exact on its training rows, so a cascade's later layers
(Eq. 9-11) and the smoother's automatic bandwidth need predictions for rows
the predicting model has not seen. Folds keep whole sequences together when
sequence ids are given: neighbouring frames of one take are near copies.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import clone
from sklearn.model_selection import GroupKFold, KFold, check_cv
from sklearn.utils.parallel import Parallel, delayed

__all__ = ["sequence_cv", "fit_on_folds", "out_of_fold_predict"]


def sequence_cv(cv, groups):
    """A splitter for ``cv``: an int means that many folds by sequence.

    With at least two sequences an int gives ``GroupKFold`` (at most one fold
    per sequence); otherwise ``KFold`` over contiguous blocks of rows, i.e.
    parts of one sequence in time. Any other ``cv`` goes through
    :func:`sklearn.model_selection.check_cv`.
    """
    if isinstance(cv, Integral):
        n_groups = 0 if groups is None else np.unique(groups).size
        return GroupKFold(min(cv, n_groups)) if n_groups >= 2 else KFold(cv)
    return check_cv(cv)


def _fit_predict(estimator, X, y, train, test, params):
    # One fold, a joblib task. It takes the whole X and y with index arrays, not
    # X[train] copies: joblib's Dask backend sends an argument once per Parallel
    # call (or never, when the caller scattered it) only if every task gets the
    # very same object.
    model = estimator.fit(X[train], y[train], **params)
    return np.asarray(model.predict(X[test]), dtype=np.float64).reshape(len(test), -1)


def _fit_rows(estimator, X, y, train, params):
    return estimator.fit(X[train], y[train], **params)


def _rows_of(fit_params, n, train):
    return {k: (np.asarray(v)[train] if np.ndim(v) and len(v) == n else v) for k, v in fit_params.items()}


def fit_on_folds(estimator, X, y, splits, fit_params=None, n_jobs=None):
    """A fitted clone of ``estimator`` per ``(train, test)`` split, on its train rows (through joblib).

    Per-row entries of ``fit_params`` are split with the rows, as in
    :func:`out_of_fold_predict`.
    """
    fit_params = fit_params or {}
    n = X.shape[0]
    return Parallel(n_jobs=n_jobs)(
        delayed(_fit_rows)(clone(estimator), X, y, train, _rows_of(fit_params, n, train)) for train, _ in splits
    )


def out_of_fold_predict(estimator, X, y, groups, cv, fit_params=None, n_jobs=None):
    """Predictions of clones of ``estimator``, each for the rows its fit did not see.

    Not ``cross_val_predict``: it must work the same with metadata routing on
    or off, and ``groups`` here are the caller's, not routed. Per-row entries
    of ``fit_params`` (arrays as long as ``X``) are split with the rows. The
    folds are fitted through joblib, so ``n_jobs`` and
    ``joblib.parallel_config`` (e.g. ``backend="dask"``) apply; every fold fits
    its own clone, so the result depends on neither.

    Returns
    -------
    pred : ndarray of shape (n_samples, n_outputs)
    """
    fit_params = fit_params or {}
    n = X.shape[0]
    splits = list(cv.split(X, y, groups))

    def rows(train):
        return {k: (np.asarray(v)[train] if np.ndim(v) and len(v) == n else v) for k, v in fit_params.items()}

    preds = Parallel(n_jobs=n_jobs)(
        delayed(_fit_predict)(clone(estimator), X, y, train, test, rows(train)) for train, test in splits
    )
    out = np.full((n, int(np.prod(y.shape[1:], dtype=int))), np.nan)
    for (_, test), pred in zip(splits, preds):
        out[test] = pred
    if np.isnan(out).any():
        raise ValueError("cv must be a partition: every row needs an out-of-fold prediction.")
    return out
