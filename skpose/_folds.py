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

__all__ = ["sequence_cv", "out_of_fold_predict", "out_of_fold_apply"]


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


def _predict_rows(model, X):
    return np.asarray(model.predict(X), dtype=np.float64).reshape(X.shape[0], -1)


def _fit_apply(estimator, X, y, train, test, params, apply):
    # One fold, a joblib task. It takes the whole X and y with index arrays, not
    # X[train] copies: joblib's Dask backend sends an argument once per Parallel
    # call (or never, when the caller scattered it) only if every task gets the
    # very same object.
    model = estimator.fit(X[train], y[train], **params)
    return apply(model, X[test])


def out_of_fold_apply(estimator, X, y, groups, cv, fit_params=None, n_jobs=None, apply=_predict_rows):
    """``apply(model, X_test)`` of clones of ``estimator``, each on the rows its fit did not see.

    ``apply`` returns an array, or a tuple of arrays, with one row per test
    row; the result has the same structure, rows in input order. See
    :func:`out_of_fold_predict` for folds, parameters and parallelism.
    """
    fit_params = fit_params or {}
    n = X.shape[0]
    splits = list(cv.split(X, y, groups))

    def rows(train):
        return {k: (np.asarray(v)[train] if np.ndim(v) and len(v) == n else v) for k, v in fit_params.items()}

    parts = Parallel(n_jobs=n_jobs)(
        delayed(_fit_apply)(clone(estimator), X, y, train, test, rows(train), apply) for train, test in splits
    )
    single = not isinstance(parts[0], tuple)
    parts = [(p,) if single else p for p in parts]
    covered = np.zeros(n, dtype=bool)
    out = tuple(np.empty((n,) + np.shape(a)[1:]) for a in parts[0])
    for (_, test), part in zip(splits, parts):
        covered[test] = True
        for full, a in zip(out, part):
            full[test] = a
    if not covered.all():
        raise ValueError("cv must be a partition: every row needs an out-of-fold prediction.")
    return out[0] if single else out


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
    return out_of_fold_apply(estimator, X, y, groups, cv, fit_params, n_jobs)
