"""LogisticLinkRegressor: linear regression through a logistic link, for targets in [0, 1]."""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit, log_expit
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import _check_sample_weight, check_is_fitted, validate_data

__all__ = ["LogisticLinkRegressor"]


class LogisticLinkRegressor(RegressorMixin, BaseEstimator):
    """Logistic regression for continuous targets in [0, 1] (the paper's LR baseline).

    Fits :math:`\\hat y = \\sigma(X w + b)` by minimising the cross-entropy of
    the soft labels, :math:`-\\sum_i y_i \\log \\hat y_i + (1 - y_i) \\log (1 - \\hat y_i)`,
    plus an L2 penalty :math:`\\tfrac{\\alpha}{2} \\|w\\|^2`, with L-BFGS. This is the
    binomial GLM with a logit link; its predictions always lie strictly inside
    (0, 1), as tags must (Sec. 4.2.2).

    Parameters
    ----------
    bounds : tuple (low, high) or None, default=(0.0, 1.0)
        Range of the targets, mapped onto the (0, 1) of the logistic function.
        ``None`` takes the range of the training targets.
    alpha : float, default=1e-3
        L2 penalty on the weights (not the intercept), per sample.
    fit_intercept : bool, default=True
    max_iter : int, default=500
    tol : float, default=1e-8

    Attributes
    ----------
    coef_ : ndarray of shape (n_features,)
    intercept_ : float
    bounds_ : tuple of float
        The target range used.
    n_iter_ : int
    n_features_in_ : int

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.baselines import LogisticLinkRegressor
    >>> X = np.linspace(-3, 3, 50)[:, None]
    >>> model = LogisticLinkRegressor(alpha=0.0).fit(X, 1 / (1 + np.exp(-2 * X[:, 0])))
    >>> round(float(model.coef_[0]), 2)
    2.0
    """

    _parameter_constraints = {
        "bounds": [tuple, None],
        "alpha": [Interval(Real, 0, None, closed="left")],
        "fit_intercept": ["boolean"],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
    }

    def __init__(self, bounds=(0.0, 1.0), *, alpha=1e-3, fit_intercept=True, max_iter=500, tol=1e-8):
        self.bounds = bounds
        self.alpha = alpha
        self.fit_intercept = fit_intercept
        self.max_iter = max_iter
        self.tol = tol

    def fit(self, X, y, sample_weight=None):
        """Fit by penalised cross-entropy.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
            Targets in [0, 1].
        sample_weight : array-like of shape (n_samples,), default=None

        Returns
        -------
        self : LogisticLinkRegressor
        """
        self._validate_params()
        shape = np.asarray(y).shape
        if len(shape) == 2 and shape[1] > 1:
            # a tagger: several columns are most likely skeleton targets given by mistake
            raise ValueError(
                f"y has shape {shape}: LogisticLinkRegressor is a tagger, one tag in [0, 1] a frame; "
                f"{shape[1]} columns look like skeletons (joint positions), which a correction model takes."
            )
        X, y = validate_data(self, X, y, y_numeric=True, dtype=np.float64)
        low, high = (float(np.min(y)), float(np.max(y))) if self.bounds is None else map(float, self.bounds)
        if not high > low:
            high = low + 1.0  # constant targets: any positive width maps them to one point
        if np.any((y < low) | (y > high)):
            raise ValueError(f"LogisticLinkRegressor needs targets inside bounds=({low:g}, {high:g}).")
        self.bounds_ = (low, high)
        y = (y - low) / (high - low)
        n, p = X.shape
        w = _check_sample_weight(sample_weight, X, ensure_non_negative=True)
        if not w.sum() > 0:
            raise ValueError("Sample weights must contain at least one non-zero number.")
        w = w / w.sum()

        def loss(theta):
            coef, b = theta[:p], (theta[p] if self.fit_intercept else 0.0)
            z = X @ coef + b
            value = -np.sum(w * (y * log_expit(z) + (1 - y) * log_expit(-z)))
            value += 0.5 * self.alpha * coef @ coef
            r = w * (expit(z) - y)
            grad = np.concatenate([X.T @ r + self.alpha * coef, [r.sum()] if self.fit_intercept else []])
            return value, grad

        theta0 = np.zeros(p + int(self.fit_intercept))
        res = minimize(
            loss, theta0, jac=True, method="L-BFGS-B",
            options={"maxiter": self.max_iter, "gtol": self.tol, "ftol": self.tol},
        )
        self.coef_ = res.x[:p]
        self.intercept_ = float(res.x[p]) if self.fit_intercept else 0.0
        self.n_iter_ = max(int(res.nit), 1)
        return self

    def predict(self, X):
        """Predicted targets, strictly inside (0, 1).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
            Strictly inside ``bounds_``.
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        low, high = self.bounds_
        return low + (high - low) * expit(X @ self.coef_ + self.intercept_)
