"""PoseTagRegressor: one forest for the corrected skeleton and the pose tag (Eq. 3-6 and 16 together).

The paper fits two forests on the same features H(ST): one on the offsets D
(Eq. 3-5), one on the tag (Eq. 16). Here one forest regresses both, so every
leaf holds a joint exemplar (offset, tag) of the same training frames, and
:class:`~skpose.TemporalSmoother` can minimise one energy over both
(Eq. 13-15 with 17-18). The journal version of the paper also conditions the
correction on the tag; ``tag_feature=True`` does that by giving the trees an
out-of-fold predicted tag as one more feature.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.utils._param_validation import Interval, StrOptions

from ._candidates import _unwrap
from ._docs import fill_doc
from ._folds import out_of_fold_predict, sequence_cv
from ._forest import _FOREST_PARAMS, OffsetForestRegressor, make_forest
from ._validation import check_groups

__all__ = ["PoseTagRegressor", "predicts_tag"]


def predicts_tag(estimator):
    """Whether ``estimator`` (seen through ``FrozenEstimator``) predicts the skeleton and a tag together.

    Such a model says where its tag column is (``tag_index_``, a property of
    its class, so this holds before it is fitted too).
    """
    return getattr(type(_unwrap(estimator)), "tag_index_", None) is not None


@fill_doc
class PoseTagRegressor(OffsetForestRegressor):
    """One forest for pose correction and tagging: targets ``3 J`` offsets and the tag.

    ``fit(X, y)`` takes ``y`` of shape ``(n, 3 J + 1)``: the ground-truth
    skeleton GT, then the tag in [0, 1]. The skeleton part becomes the
    normalised offsets :math:`D = (GT - ST) / \\lambda(ST)` (Eq. 3), the tag
    :math:`\\Upsilon` stays a tag, multiplied by ``tag_weight`` so that it
    counts in the squared-error splits (Eq. 4) beside the offsets; one forest
    is grown on :math:`H(ST) \\to (D, w \\Upsilon)`. Each leaf then holds a
    joint candidate, the offset and the tag of the same exemplars, and
    ``predict`` returns :math:`CT = ST + \\lambda(ST) f_D(H(ST))` (Eq. 6)
    followed by the tag :math:`f_\\Upsilon(H(ST))`, clipped to [0, 1].
    Under :class:`TemporalSmoother` the candidates form the joint density of
    Eq. 5 and Eq. 16 (bandwidths :math:`\\lambda h_D` and :math:`h_\\Upsilon`),
    and one causal energy (Eq. 14 and 18) is minimised over both.

    Parameters
    ----------
    n_estimators : int, default=50
        Number of trees T.
    tag_weight : float or "balanced", default=0.3
        Factor on the tag column of the forest's target (offsets are in units
        of :math:`\\lambda(ST)`, the tag in [0, 1]). A small weight gives the
        offsets' forest with the tags riding along, a large one the tag
        forest with the offsets riding along. ``"balanced"`` makes the tag's
        variance equal to the sum of the offsets' variances over the training
        rows (a weight of about 1.4 on the generated golf swings), so that
        both weigh alike in every split: the best tags, at 3-7 % more msJE
        than RFR on the generated paper splits. The default 0.3 keeps the
        msJE within 1 % of RFR's there with a tag RMS below the paper's tag
        forest's (``docs/results.rst``, "One model for pose and tag").
    tag_feature : bool, default=False
        Condition the correction on the tag (the journal version of the
        paper): a first forest predicts the tag from H(ST), and the joint
        forest splits on H(ST) and that predicted tag. The joint forest is
        trained on out-of-fold predicted tags (folds by sequence with
        ``groups``), since a forest is nearly exact on its own training rows.
    cv : int, cross-validation generator or iterable, default=3
        Folds of those out-of-fold tags (``tag_feature=True`` only); an int
        means that many folds by sequence, see :class:`CascadeRegressor`.
    joint_pairs : bool or list of (str, str), default=False
        Also split on the joint-pair vectors and lengths, as
        :class:`OffsetForestRegressor` does by default. Off here until
        measured on the joint model's tags.
    mirror : bool, default=False
        Also learn from mirror images of the training pairs, as
        :class:`OffsetForestRegressor` does by default. Off here: the mirror
        image of a swing is another-handed swing, whose stages look like
        other stages of the original (a backswing like a follow-through), so
        the images teach the tag the wrong stage: trained on 8 generated
        swings (20 trees), the tag RMS on 4 new ones is 0.39 without images,
        0.49 with them, 0.45 for a constant tag (``tests/test_mirror.py``).
    criterion, max_depth, min_samples_split, min_samples_leaf, max_features, max_samples, bootstrap, ensemble, \
include_confidence, sensor_features, target, n_jobs, random_state, verbose
        As for :class:`OffsetForestRegressor` (the defaults are the same).
    %(skeleton)s

    Attributes
    ----------
    forest_ : RandomForestRegressor or ExtraTreesRegressor
        The joint forest.
    tag_weight_ : float
        The factor used on the tag column.
    tagger_ : RandomForestRegressor or ExtraTreesRegressor or None
        With ``tag_feature``: the forest H(ST) -> tag whose prediction is the
        joint forest's extra feature.
    tag_index_ : int
        The tag's column in ``predict``'s output (``3 J``).
    normalizer_, leaf_table_, skeleton_, unknown_joints_, n_features_in_, feature_importances_
        As for :class:`OffsetForestRegressor`.

    See Also
    --------
    OffsetForestRegressor : The skeleton part alone (RFR).
    skpose.baselines.rfr_tagger : The tag part alone.
    TemporalSmoother : RFRT over pose and tag together.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import PoseTagRegressor, TemporalSmoother
    >>> from skpose.datasets import make_swings
    >>> data = make_swings(n_sequences=4, random_state=0)
    >>> y = np.column_stack([data.y, data.tags])
    >>> model = PoseTagRegressor(n_estimators=10, random_state=0).fit(data.X, y)
    >>> pred = model.predict(data.X[:3])
    >>> pred.shape, model.tag_index_
    ((3, 61), 60)
    >>> bool(np.all((pred[:, 60] >= 0) & (pred[:, 60] <= 1)))
    True
    >>> rfrt = TemporalSmoother(model, bandwidth=0.3, tag_bandwidth=0.1)
    >>> rfrt.fit(data.X, y, groups=data.groups).predict(data.X, groups=data.groups).shape
    (..., 61)
    """

    __metadata_request__fit = {"groups": True}

    _parameter_constraints = {
        **OffsetForestRegressor._parameter_constraints,
        "tag_weight": [Interval(Real, 0, None, closed="neither"), StrOptions({"balanced"})],
        "tag_feature": ["boolean"],
        "cv": ["cv_object"],
    }

    def __init__(
        self,
        n_estimators=50,
        *,
        tag_weight=0.3,
        tag_feature=False,
        cv=3,
        criterion="squared_error",
        max_depth=None,
        min_samples_split=2,
        min_samples_leaf=5,
        max_features=0.5,
        max_samples=None,
        bootstrap=True,
        ensemble="extra-trees",
        include_confidence=True,
        sensor_features=False,
        joint_pairs=False,
        mirror=False,
        target="offset",
        skeleton="kinect20",
        n_jobs=None,
        random_state=None,
        verbose=0,
    ):
        super().__init__(
            n_estimators, criterion=criterion, max_depth=max_depth, min_samples_split=min_samples_split,
            min_samples_leaf=min_samples_leaf, max_features=max_features, max_samples=max_samples,
            bootstrap=bootstrap, ensemble=ensemble, include_confidence=include_confidence,
            sensor_features=sensor_features, joint_pairs=joint_pairs, mirror=mirror, target=target, skeleton=skeleton, n_jobs=n_jobs,
            random_state=random_state, verbose=verbose,
        )
        self.tag_weight = tag_weight
        self.tag_feature = tag_feature
        self.cv = cv

    def fit(self, X, y, groups=None):
        """Fit the joint forest on skeleton offsets and the tag.

        Parameters
        ----------
        X : array-like of shape (n_samples, 80) or (n_samples, 60)
            Input skeletons ST.
        y : array-like of shape (n_samples, 61)
            Ground-truth skeletons GT (``3 J`` columns, NaN where a joint has
            no ground truth), then the tag in [0, 1] (finite).
        groups : array-like of shape (n_samples,), default=None
            Sequence ids, so that the out-of-fold tags of ``tag_feature``
            keep sequences whole; not used otherwise.

        Returns
        -------
        self : PoseTagRegressor
        """
        self._fit_groups = None if groups is None else check_groups(groups, np.shape(X)[0])
        try:
            return super().fit(X, y)
        finally:
            del self._fit_groups

    def _split_targets(self, y, sk):
        p = sk.n_position_columns
        if y.ndim != 2 or y.shape[1] != p + 1:
            raise ValueError(
                f"y has shape {y.shape}; PoseTagRegressor expects (n_samples, {p + 1}): the {p} "
                f"ground-truth joint positions of skeleton {sk.name!r}, then the tag."
            )
        tag = y[:, p]
        if not np.all(np.isfinite(tag)) or np.any((tag < 0) | (tag > 1)):
            raise ValueError(f"the tag (column {p} of y) must be finite and in [0, 1].")
        return y[:, :p], tag

    def _with_mirror_images(self, X, y, extra, sk):
        # a mirror image belongs to its sequence: the out-of-fold tags keep both in one fold
        if self._fit_groups is not None:
            self._fit_groups = np.concatenate([self._fit_groups, self._fit_groups])
        return super()._with_mirror_images(X, y, extra, sk)

    def _with_extra_targets(self, D, known, tag):
        if self.tag_weight == "balanced":
            spread = float(np.sum(np.var(D, axis=0)))
            self.tag_weight_ = float(np.sqrt(spread / np.var(tag))) if spread > 0 and np.var(tag) > 0 else 1.0
        else:
            self.tag_weight_ = float(self.tag_weight)
        D = np.column_stack([D, self.tag_weight_ * tag])
        if known is not None:
            known = np.column_stack([known, np.ones(len(D), dtype=bool)])
        return D, known

    # -- the trees' features: H(ST), and with tag_feature the predicted tag --
    def _tagger_forest(self):
        return make_forest(self.ensemble, **{k: getattr(self, k) for k in _FOREST_PARAMS})

    def _training_features(self, batch, D):
        features = self._normalised_features(batch)
        self.tagger_ = None
        if not self.tag_feature:
            return features
        tag = D[:, -1]
        groups = self._fit_groups
        cv = sequence_cv(self.cv, groups)
        oof = out_of_fold_predict(self._tagger_forest(), features, tag, groups, cv)[:, 0]
        self.tagger_ = self._tagger_forest().fit(features, tag)
        return np.column_stack([features, oof])

    def _normalised_features(self, batch):
        return super()._features(batch)

    def _features(self, batch):
        features = self._normalised_features(batch)
        if getattr(self, "tagger_", None) is None:
            return features
        return np.column_stack([features, self.tagger_.predict(features)])

    # -- outputs: the corrected skeleton, then the tag --
    @property
    def tag_index_(self):
        return self.skeleton_.n_position_columns

    def _decode(self, batch, values):
        skeleton = super()._decode(batch, values[..., :-1])
        tag = np.clip(values[..., -1:] / self.tag_weight_, 0.0, 1.0)
        return np.concatenate([skeleton, tag], axis=-1)

    def log_density(self, X, y_candidate, bandwidth):
        """Not defined for the joint model: its outputs have two units; use :class:`TemporalSmoother`."""
        raise NotImplementedError(
            "PoseTagRegressor.log_density is not defined (skeleton and tag have different bandwidths); "
            "TemporalSmoother(PoseTagRegressor(...), tag_bandwidth=...) uses the joint density."
        )
