"""Offset regression: the target transform of Eq. 3 and its inverse, Eq. 6.

:class:`OffsetRegressor` is a meta-estimator like scikit-learn's
``TransformedTargetRegressor``, except that the target transform depends on
``X``: the regressor learns :math:`D = (GT - ST) / \\lambda(ST)` and predictions
come back as :math:`CT = ST + \\lambda(ST) f(X)`.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.ensemble import RandomForestRegressor
from sklearn.pipeline import make_pipeline
from sklearn.utils._param_validation import HasMethods

from ._candidates import Candidates, candidate_source
from ._density import log_kernel_density
from ._mirror import mirror_skeletons
from ._docs import fill_doc
from ._normalizer import SkeletonNormalizer
from ._params import SKELETON
from ._scale import scale_from_positions, world_unit
from ._skeleton import get_skeleton
from ._state import DerivedStateMixin
from ._targets import (
    TARGET_CONSTRAINT,
    SkeletonTargetTagsMixin,
    check_positive_scale,
    decode_target,
    encode_target,
)
from ._validation import check_fitted, split_skeleton_rows, validate_skeleton_data

__all__ = ["OffsetRegressor"]


def fill_unknown_targets(D):
    """Targets with NaN (no ground truth) filled with each output's mean known value.

    Returns ``(D_filled, known)``, ``known`` None when nothing was missing.
    An output with no known value at all gets 0: for the offset target
    (Eq. 3), "no correction", so the model returns the tracker's position
    for a joint that never had ground truth. With the mean filled in, an
    unknown entry adds nothing to a squared-error split's impurity and pulls
    no prediction toward zero offset; the forest then recomputes its leaf
    means from the known entries only (:class:`OffsetForestRegressor`).
    """
    known = np.isfinite(D)
    if known.all():
        return D, None
    return np.where(known, D, known_mean(D)), known


def known_mean(D):
    """Each column's mean over its finite entries; 0 for a column with none."""
    known = np.isfinite(D)
    counts = known.sum(axis=0)
    return np.where(known, D, 0.0).sum(axis=0) / np.maximum(counts, 1)


class _SkeletonInput:
    """A validated batch: rows, the input scale and the offset reference."""

    __slots__ = ("X", "rows", "scale", "reference")

    def __init__(self, X, skeleton, scale=None):
        self.X = X
        self.rows = split_skeleton_rows(X, skeleton, allow_references=True)
        # a cascade's later layers pass the scale of layer 1: the same ST, computed once
        self.scale = scale_from_positions(self.rows.positions, skeleton) if scale is None else scale
        # A cascade's later layers append their current estimate CT^(i); offsets
        # are taken from it (Eq. 10), the scale always from ST.
        refs = self.rows.references
        self.reference = refs[-1] if refs else self.rows.positions

    def __len__(self):
        return self.X.shape[0]


class _BaseOffsetRegressor(DerivedStateMixin, SkeletonTargetTagsMixin, RegressorMixin, BaseEstimator):
    """Shared fit/predict/candidates of the estimators that regress skeleton targets.

    Subclasses provide the target kind and how the normalised target is regressed,
    and extend :attr:`_parameter_constraints`.
    """

    _parameter_constraints = {"skeleton": SKELETON}
    _derived_attributes = ("_source",)
    # subclasses that learn from mirror images take ``mirror`` as a parameter
    mirror = False

    def _target_kind(self):
        return self.target

    # -- the regression of the normalised target; subclasses may specialise --
    def _make_regressor(self):
        raise NotImplementedError

    def _fit_regressor(self, batch, D, known=None):
        # ``known`` (NaN ground truth) is not used here: ``D`` arrives filled with
        # each output's mean known target (see ``fill_unknown_targets``)
        self.regressor_ = self._make_regressor().fit(batch.X, D)
        self._rebuild_derived()

    def _rebuild_derived(self):
        if not hasattr(self, "regressor_"):
            return
        try:
            self._source = candidate_source(self.regressor_)
        except TypeError:
            self._source = None  # e.g. SVR: its prediction is its only candidate

    def _regress(self, batch):
        return self.regressor_.predict(batch.X)

    def _regress_candidates(self, batch):
        if self._source is None:
            return np.asarray(self._regress(batch))[:, None, :]
        values = self._source(batch.X).values
        return values.reshape(values.shape[0], values.shape[1], -1)

    # -- public API --
    def fit(self, X, y):
        """Fit the regressor on normalised targets.

        Parameters
        ----------
        X : array-like of shape (n_samples, 80) or (n_samples, 60)
            Input skeletons ST (see ``docs/data-format.rst``).
        y : array-like of shape (n_samples, 60)
            Ground-truth skeletons GT, same joint layout. NaN marks a joint
            without ground truth (a marker system that gives only some
            joints): it is learnt from the rows that know it, see
            :func:`fill_unknown_targets`.

        Returns
        -------
        self : object
        """
        self._validate_params()
        sk = get_skeleton(self.skeleton)
        X, y = validate_skeleton_data(
            self, X, y, reset=True, skeleton=sk, allow_references=True, multi_output=True, y_numeric=True, allow_nan_y=True
        )
        y, extra = self._split_targets(y, sk)
        if self.mirror:
            X, y, extra = self._with_mirror_images(X, y, extra, sk)
        batch = _SkeletonInput(X, sk)
        check_positive_scale(batch.scale, "input skeletons (X rows)")
        truth = y.reshape(len(batch), sk.n_joints, 3)
        unknown = ~np.isfinite(truth)
        kind = self._target_kind()
        if unknown.any() and kind != "offset":
            # hip-centred targets and lambda(GT) need whole skeletons: the tracker's
            # joint stands in for an unknown one, whose target is then refilled below
            truth = np.where(unknown, batch.rows.positions, truth)
        D = encode_target(kind, truth, batch.reference, batch.scale, sk).reshape(len(batch), -1)
        if unknown.any():
            D[unknown.reshape(len(batch), -1)] = np.nan
        D, known = fill_unknown_targets(D)
        D, known = self._with_extra_targets(D, known, extra)
        self.skeleton_ = sk
        # a joint no row knows: predicted as the tracker gave it, whatever the target kind
        # (a filled 0 is "no correction" only for offsets; for hip-centred or exemplar
        # targets it would put the joint at the hip or at an exemplar's tracker joint)
        self.unknown_joints_ = ~np.isfinite(y.reshape(len(batch), sk.n_joints, 3)).all(axis=2).any(axis=0)
        self._fit_regressor(batch, D, known)
        return self

    def _split_targets(self, y, sk):
        """The ground-truth joint positions of ``y`` and any further target columns (none here)."""
        if y.ndim != 2 or y.shape[1] != sk.n_position_columns:
            raise ValueError(
                f"y has shape {y.shape}; expected (n_samples, {sk.n_position_columns}) "
                f"ground-truth joint positions of skeleton {sk.name!r}."
            )
        return y, None

    def _with_mirror_images(self, X, y, extra, sk):
        """The training rows and, after them, their mirror images (``mirror=True``; see ``_mirror``)."""
        extra = None if extra is None else np.concatenate([extra, extra])
        return np.vstack([X, mirror_skeletons(X, sk)]), np.vstack([y, mirror_skeletons(y, sk)]), extra

    def _with_extra_targets(self, D, known, extra):
        """The regressed targets: the encoded skeleton ``D``, and what ``_split_targets`` set aside."""
        return D, known

    def _batch(self, X):
        check_fitted(self)
        X = validate_skeleton_data(self, X, reset=False, skeleton=self.skeleton_, allow_references=True)
        return _SkeletonInput(X, self.skeleton_)

    def _decode(self, batch, values):
        sk = self.skeleton_
        n = len(batch)
        shaped = values.reshape((n,) + values.shape[1:-1] + (sk.n_joints, 3))
        out = decode_target(
            self._target_kind(), shaped, batch.reference, batch.rows.positions, batch.scale
        )
        never = getattr(self, "unknown_joints_", None)  # None: a model saved before it existed
        if never is not None and never.any():
            tracker = batch.rows.positions[:, never].reshape((n,) + (1,) * (shaped.ndim - 3) + (-1, 3))
            out[..., never, :] = tracker
        return out.reshape(values.shape[:-1] + (sk.n_position_columns,))

    def predict(self, X):
        """Corrected skeletons :math:`CT = ST + \\lambda(ST) f(H(ST))` (Eq. 6).

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)

        Returns
        -------
        y_pred : ndarray of shape (n_samples, 60)
        """
        return self._predict_batch(self._batch(X))

    def _predict_batch(self, batch):
        """:meth:`predict` of a validated batch (a cascade's layers: the cascade validated the rows)."""
        return self._decode(batch, np.asarray(self._regress(batch), dtype=np.float64))

    def predict_candidates(self, X):
        """Every candidate (tree leaf / neighbour) mapped to skeleton space.

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)

        Returns
        -------
        values : ndarray of shape (n_samples, n_candidates, 60)
            :math:`ST + \\lambda(ST) F_t(H(ST))` for every candidate t.
        scale : ndarray of shape (n_samples,)
            :math:`\\lambda(ST)`, the factor from normalised to world units.
        """
        return self._candidates_batch(self._batch(X))

    def _candidates_batch(self, batch):
        """:meth:`predict_candidates` of a validated batch."""
        return Candidates(self._decode(batch, np.asarray(self._regress_candidates(batch))), batch.scale)

    def log_density(self, X, y_candidate, bandwidth):
        """Log of the kernel density of Eq. 5 at ``y_candidate``.

        :math:`\\log P_{H(ST)}(D)` with :math:`D = (y - ST) / \\lambda(ST)`, i.e.
        a Gaussian kernel of world-space bandwidth :math:`\\lambda(ST) h_D`
        around every candidate, computed with log-sum-exp.

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)
        y_candidate : array-like of shape (n_samples, 60) or (n_samples, Q, 60)
            Skeletons at which to evaluate the density of each frame.
        bandwidth : float
            :math:`h_D`, in normalised (template) units.

        Returns
        -------
        log_p : ndarray of shape (n_samples,) or (n_samples, Q)
        """
        values, scale = self.predict_candidates(X)
        q = np.asarray(y_candidate, dtype=np.float64)
        if q.shape[0] != values.shape[0] or q.shape[-1] != values.shape[-1]:
            raise ValueError(
                f"y_candidate has shape {q.shape}; expected ({values.shape[0]}, [Q,] {values.shape[-1]})."
            )
        # A degenerate input skeleton has zero scale: give it unit bandwidth, not 0.
        return log_kernel_density(q, values, world_unit(scale) * float(bandwidth))


@fill_doc
class OffsetRegressor(_BaseOffsetRegressor):
    """Regress skeleton offsets with any scikit-learn regressor (Eq. 3 and 6).

    ``fit(X, y)`` computes :math:`D = (GT - ST) / \\lambda(ST)` (Eq. 3) and fits
    ``regressor`` on the raw skeleton rows ``X`` — so ``regressor`` usually is a
    Pipeline that starts with :class:`SkeletonNormalizer`. ``predict(X)`` returns
    the corrected skeleton :math:`CT = ST + \\lambda(ST) f(X)` (Eq. 6).

    Parameters
    ----------
    regressor : estimator, default=None
        Multi-output regressor on skeleton rows. ``None`` means
        ``make_pipeline(SkeletonNormalizer(), RandomForestRegressor(n_estimators=50,
        min_samples_leaf=5))``, the paper's RFR.
    target : {"offset", "absolute", "exemplar"}, default="offset"
        ``"offset"`` is Eq. 3. ``"absolute"`` is the paper's RFRA: the target is
        the hip-centred GT divided by :math:`\\lambda(GT)`; the prediction is
        rescaled by :math:`\\lambda(ST)` and moved to the ST hip centre.
        ``"exemplar"`` divides the hip-centred GT by :math:`\\lambda(ST)` instead
        (the K-SYS scaling).
    mirror : bool, default=False
        Also learn from the mirror image of every training pair
        (:func:`~skpose.mirror_skeletons`); see :class:`OffsetForestRegressor`,
        where it is the default. Off here, so the baselines stay the paper's.
    %(skeleton)s

    Attributes
    ----------
    regressor_ : estimator
        The fitted clone of ``regressor``.
    skeleton_ : Skeleton
    unknown_joints_ : ndarray of shape (n_joints,) of bool
        Joints without ground truth in any training row (NaN in ``y``);
        predicted as the tracker gave them.
    n_features_in_ : int

    See Also
    --------
    OffsetForestRegressor : The paper's RFR with a leaf-value table.

    Examples
    --------
    >>> from sklearn.neighbors import KNeighborsRegressor
    >>> from sklearn.pipeline import make_pipeline
    >>> from skpose import OffsetRegressor, SkeletonNormalizer
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=3, random_state=0)
    >>> model = OffsetRegressor(make_pipeline(SkeletonNormalizer(), KNeighborsRegressor(5)))
    >>> model.fit(data.X, data.y).predict(data.X[:2]).shape
    (2, 60)
    """

    _parameter_constraints = {
        **_BaseOffsetRegressor._parameter_constraints,
        "regressor": [HasMethods(["fit", "predict"]), None],
        "target": TARGET_CONSTRAINT,
        "mirror": ["boolean"],
    }

    def __init__(self, regressor=None, *, target="offset", mirror=False, skeleton="kinect20"):
        self.regressor = regressor
        self.target = target
        self.mirror = mirror
        self.skeleton = skeleton

    def _make_regressor(self):
        if self.regressor is not None:
            return clone(self.regressor)
        return make_pipeline(
            SkeletonNormalizer(skeleton=self.skeleton),
            RandomForestRegressor(n_estimators=50, min_samples_leaf=5),
        )
