"""CascadeRegressor: the regression cascade RFRC of Eq. 7-12."""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils._param_validation import HasMethods, Interval

from ._candidates import Candidates
from ._folds import out_of_fold_predict, sequence_cv
from ._forest import default_estimator, fold_estimator
from ._offset import _BaseOffsetRegressor, _SkeletonInput
from ._posetag import predicts_tag
from ._state import DerivedStateMixin
from ._targets import SkeletonTargetTagsMixin
from ._validation import check_fitted, check_groups, validate_skeleton_data
from ._verbose import VERBOSE, timed

__all__ = ["CascadeRegressor"]


def _mean_joint_error(y, pred):
    """Mean Euclidean joint error of (n, 3 J) rows, the score ``check_layers`` compares layers by."""
    d = (np.asarray(pred) - y).reshape(len(y), -1, 3)
    return float(np.sqrt(np.sum(d * d, axis=-1)).mean())


class CascadeRegressor(DerivedStateMixin, SkeletonTargetTagsMixin, RegressorMixin, BaseEstimator):
    """Cascaded offset regression, RFRC (Shen et al. 2012, Sec. 3.3.3).

    Layer 0 is Eq. 7-8: :math:`CT^{(1)} = ST + \\lambda(ST) f^{(0)}(H(ST))`. Layer
    i+1 sees :math:`(H(ST), H(CT^{(i)}))` and regresses the remaining offset
    :math:`D^{(i)} = (GT - CT^{(i)}) / \\lambda(ST)` (Eq. 9-10), giving
    :math:`CT^{(i+1)} = CT^{(i)} + \\lambda(ST) f^{(i)}` (Eq. 11), i.e.
    :math:`ST + \\lambda(ST) \\sum_i f^{(i)}` (Eq. 12). Each layer's input row is
    the skeleton row followed by the current estimate as a reference skeleton
    (see ``docs/data-format.rst``), so any skpose offset estimator can be a layer.

    A forest is nearly exact on its own training rows, so training layer i+1
    on layer i's in-sample predictions teaches it to correct errors that test
    data will not show. ``cv`` trains each later layer on out-of-fold
    predictions instead (stacking); with ``groups`` the folds keep sequences
    whole.

    Parameters
    ----------
    estimator : skpose offset estimator, default=None
        Cloned for every layer; ``None`` means ``OffsetForestRegressor()``.
    n_layers : int, default=2
        The paper's L.
    cv : int, cross-validation generator, iterable or None, default=None
        ``None`` trains on in-sample predictions, as the paper does. An int is
        the number of folds: ``GroupKFold`` when ``groups`` are given (at most
        one fold per sequence), else ``KFold`` over contiguous blocks of rows.
    learning_rate : float in (0, 1], default=1.0
        Shrinkage :math:`\\nu` of every later layer's correction,
        :math:`CT^{(i+1)} = CT^{(i)} + \\nu \\lambda(ST) f^{(i)}`; 1 is Eq. 11.
        Out-of-fold training learns real residuals, which a full step
        over-corrects on new sequences; ``cv=3, learning_rate=0.5`` is a good
        start.
    check_layers : bool, default=True
        With ``cv``: first fit the same cascade without the first fold of
        ``cv`` and score each of its stages on that held-out fold (mean joint
        error); then keep only the leading layers that each lowered that
        error, so the cascade cannot do worse out of fold than its first
        layer. The errors are kept in ``layer_errors_``. It costs one more
        cascade fit on ``(k - 1) / k`` of the data. Without ``cv`` there is
        nothing out of fold to judge by and every layer is kept.
    n_jobs : int, default=None
        Folds of the out-of-fold training (with ``cv``) fitted in parallel,
        through joblib: under ``joblib.parallel_config(backend="dask")`` they
        run on a Dask cluster (see :doc:`/guide/scaling`). ``None`` means 1
        unless in a joblib context. The model does not depend on it. The
        layers themselves are fitted one after another; a forest layer's trees
        follow its own ``n_jobs``.
    verbose : int, default=0
        Print the time of each layer's fit and out-of-fold predictions (the
        layers' own ``verbose`` is theirs to set).

    Attributes
    ----------
    estimators_ : list of estimators
        The fitted layers that were kept (at most ``n_layers``).
    layer_errors_ : ndarray of shape (n_layers,) or None
        With ``cv`` and ``check_layers``: the mean joint error (world units)
        on the first held-out fold after each layer of the probe cascade;
        ``len(estimators_)`` is the number of leading layers that each
        lowered it. ``None`` otherwise.
    n_features_in_ : int

    Examples
    --------
    >>> from skpose import CascadeRegressor, OffsetForestRegressor
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=4, random_state=0)
    >>> rfrc = CascadeRegressor(OffsetForestRegressor(n_estimators=10, random_state=0), cv=2)
    >>> rfrc.fit(data.X, data.y, groups=data.groups).predict(data.X[:2]).shape
    (2, 60)
    >>> [stage.shape for stage in rfrc.staged_predict(data.X[:2])]
    [(2, 60)]
    >>> bool(rfrc.layer_errors_[1] >= rfrc.layer_errors_[0])  # 4 takes: a second layer did not help
    True
    >>> unchecked = CascadeRegressor(OffsetForestRegressor(n_estimators=10, random_state=0), cv=2, check_layers=False)
    >>> len(unchecked.fit(data.X, data.y, groups=data.groups).estimators_)
    2
    """

    # files from before ``check_layers`` kept every layer
    _defaults_before_it_existed = {"check_layers": False}
    __metadata_request__fit = {"groups": True}

    _parameter_constraints = {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "n_layers": [Interval(Integral, 1, None, closed="left")],
        "cv": ["cv_object", None],
        "learning_rate": [Interval(Real, 0, 1, closed="right")],
        "check_layers": ["boolean"],
        "n_jobs": [Integral, None],
        "verbose": VERBOSE,
    }

    def __init__(
        self, estimator=None, n_layers=2, *, cv=None, learning_rate=1.0, check_layers=True, n_jobs=None, verbose=0
    ):
        self.estimator = estimator
        self.n_layers = n_layers
        self.cv = cv
        self.learning_rate = learning_rate
        self.check_layers = check_layers
        self.n_jobs = n_jobs
        self.verbose = verbose

    def _base(self):
        base = default_estimator(self.estimator)
        if not isinstance(base, _BaseOffsetRegressor):
            raise TypeError(
                "CascadeRegressor layers must be skpose offset estimators (OffsetForestRegressor, "
                f"OffsetRegressor, NearestExemplarRegressor), got {type(base).__name__}."
            )
        if predicts_tag(base):
            raise TypeError(
                f"CascadeRegressor layers pass on skeletons only, but {type(base).__name__} also predicts "
                "a tag; its tag_feature=True conditions the correction on the tag in one model."
            )
        return base

    @staticmethod
    def _layer_input(X, current):
        return X if current is None else np.hstack([X, current])

    def fit(self, X, y, groups=None):
        """Fit the layers one after another.

        Parameters
        ----------
        X : array-like of shape (n_samples, 80) or (n_samples, 60)
        y : array-like of shape (n_samples, 60)
        groups : array-like of shape (n_samples,), default=None
            Sequence ids, so that out-of-fold training keeps sequences whole.

        Returns
        -------
        self : CascadeRegressor
        """
        self._validate_params()
        base = self._base()
        X, y = validate_skeleton_data(
            self, X, y, reset=True, skeleton=base.skeleton, multi_output=True, y_numeric=True, allow_nan_y=True
        )
        if groups is not None:
            groups = check_groups(groups, X.shape[0])
        cv = None if self.cv is None else sequence_cv(self.cv, groups)
        n_layers = self.n_layers
        self.layer_errors_ = None
        if cv is not None and self.check_layers and n_layers > 1:
            self.layer_errors_ = self._probe(X, y, groups, cv)
            n_layers = 1
            while n_layers < self.n_layers and self.layer_errors_[n_layers] < self.layer_errors_[n_layers - 1]:
                n_layers += 1
        self.estimators_ = []
        current = None
        for layer in range(n_layers):
            Xi = self._layer_input(X, current)
            step_name = f"(layer {layer + 1} of {n_layers})"
            with timed("CascadeRegressor", f"{step_name} fit", self.verbose):
                est = clone(base).fit(Xi, y)
            self.estimators_.append(est)
            if layer + 1 < n_layers:
                what = "in-sample predictions" if cv is None else "out-of-fold predictions"
                with timed("CascadeRegressor", f"{step_name} {what}", self.verbose):
                    if cv is None:
                        step = est.predict(Xi)
                    else:
                        step = out_of_fold_predict(fold_estimator(base, len(X)), Xi, y, groups, cv,
                                                   n_jobs=self.n_jobs)
                current = self._shrink(current, step)
        return self

    def _probe(self, X, y, groups, cv):
        """Errors after each layer of the same cascade fitted without the first fold and scored on it.

        Not the layers' own out-of-fold predictions: those are made by models
        trained on other layers' out-of-fold inputs, and on the paper's data
        they call a second layer harmful that helps on new sequences. A whole
        cascade trained on the other folds and scored on held-out sequences
        repeats what fit and predict do, on less data.
        """
        train, held = next(iter(cv.split(X, y, groups)))
        # A splitter or a list of splits was made for the whole X (a list indexes it, a GroupKFold
        # may want more sequences than the subset has): on the subset, as many folds by sequence.
        inner = self.cv if isinstance(self.cv, Integral) else cv.get_n_splits(X, y, groups)
        probe = clone(self).set_params(cv=inner, check_layers=False, verbose=0,
                                       estimator=fold_estimator(self._base(), len(X)))
        with timed("CascadeRegressor", "(check_layers) fit without the first fold", self.verbose):
            probe.fit(X[train], y[train], groups=None if groups is None else groups[train])
        return np.array([_mean_joint_error(y[held], stage) for stage in probe.staged_predict(X[held])])

    def _shrink(self, current, step):
        # layer 0 takes its full prediction; later layers a fraction of their correction
        if current is None or self.learning_rate == 1.0:
            return step
        return current + self.learning_rate * (step - current)

    def _validated(self, X):
        check_fitted(self)
        return validate_skeleton_data(self, X, reset=False, skeleton=self.estimators_[0].skeleton_)

    def _layer_batch(self, X, current, scale):
        """Layer input of validated rows ``X`` (the layers skip validating it again), with ST's scale."""
        return _SkeletonInput(self._layer_input(X, current), self.estimators_[0].skeleton_, scale)

    def _run(self, X, layers, first=None):
        """CT of each layer in turn; ``first``, the first layer's batch when the caller made it."""
        current, scale = None, None
        for est in layers:
            batch = first if current is None and first is not None else self._layer_batch(X, current, scale)
            scale = batch.scale
            current = self._shrink(current, est._predict_batch(batch))
            yield current

    def staged_predict(self, X):
        """Yield :math:`CT^{(1)}, ..., CT^{(L)}` (Eq. 11).

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)

        Yields
        ------
        y_pred : ndarray of shape (n_samples, 60)
        """
        yield from self._run(self._validated(X), self.estimators_)

    def predict(self, X):
        """The cascade's output :math:`CT^{(L)}` (Eq. 12).

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)

        Returns
        -------
        y_pred : ndarray of shape (n_samples, 60)
        """
        for current in self.staged_predict(X):
            pass
        return current

    def predict_candidates(self, X):
        """The last layer's candidates on top of the earlier layers' output.

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)

        Returns
        -------
        values : ndarray of shape (n_samples, n_candidates, 60)
        scale : ndarray of shape (n_samples,)
        """
        X = self._validated(X)
        first = self._layer_batch(X, None, None)
        current = None
        for current in self._run(X, self.estimators_[:-1], first):
            pass
        last = first if current is None else self._layer_batch(X, current, first.scale)
        values, scale = self.estimators_[-1]._candidates_batch(last)
        if current is not None and self.learning_rate != 1.0:
            values = current[:, None, :] + self.learning_rate * (values - current[:, None, :])
        return Candidates(values, scale)
