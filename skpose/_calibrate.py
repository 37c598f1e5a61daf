"""PersonCalibration: a few seconds of one person's frames (paired, or tracked alone) adapt a fitted corrector to them."""

from __future__ import annotations

import inspect

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.frozen import FrozenEstimator
from sklearn.utils._param_validation import HasMethods, StrOptions

from ._bones import bone_lengths, project_to_lengths
from ._docs import fill_doc
from ._forest import default_estimator
from ._offset import known_mean
from ._params import SKELETON
from ._scale import scale_from_positions, world_unit
from ._skeleton import get_skeleton
from ._targets import SkeletonTargetTagsMixin
from ._validation import (
    check_fitted,
    conform_skeleton_input,
    mark_untracked_joints,
    split_skeleton_rows,
    validate_skeleton_data,
)

__all__ = ["PersonCalibration"]


#: Where ``fit`` takes the person's bone lengths from.
_SOURCES = ("free", "corrected", "tracked", "ground-truth")


def _tracked_joints(X, sk):
    """Joints the tracker tracked in each raw row, ``(n, J)``: present (not NaN, not (0, 0, 0)) and confidence > 0."""
    X = np.asarray(conform_skeleton_input(None, X, sk, reset=True), dtype=np.float64)
    rows = split_skeleton_rows(mark_untracked_joints(X, sk), sk, check_confidence=False)
    return ~np.isnan(rows.positions).any(axis=2) & (rows.confidences > 0)


def _takes_groups(estimator):
    """Whether ``estimator.predict`` takes ``groups`` (a sequence model, frozen or not)."""
    return "groups" in inspect.signature(estimator.predict).parameters


def _median_lengths(positions, known, sk):
    """Per bone, the median length over the frames whose both ends are ``known``.

    A bone never known at both ends takes the median over every frame where
    its length is finite (a tracker's inferred joints are still placed
    somewhere near), and NaN where there is none.
    """
    lengths = bone_lengths(positions, sk)
    finite = np.isfinite(lengths)
    both = known[:, sk.bones] & known[:, sk.parent_index[sk.bones]] & finite
    use = np.where(both.any(axis=0), both, finite)
    out = np.full(sk.n_bones, np.nan)
    seen = use.any(axis=0)
    out[seen] = np.nanmedian(np.where(use, lengths, np.nan)[:, seen], axis=0)
    return out


@fill_doc
class PersonCalibration(SkeletonTargetTagsMixin, RegressorMixin, BaseEstimator):
    """A person's own offset and bone lengths, learned from a few seconds of their frames, applied to a corrector.

    A real tracker misplaces each person's joints a little differently
    (clothing, body shape), and a model trained on other people cannot know
    how: on held-out subjects that part of the error stays. Two things of a
    person can be learned from a few seconds of their frames:

    * **A per-joint offset, from paired frames.** Given ground truth ``y``
      (a marker system, or a calibration pose), ``fit`` measures the
      corrector's mean residual per joint coordinate, in units of the
      skeleton scale, :math:`\\delta = \\overline{(GT - CT) / \\lambda(ST)}`,
      and ``predict`` returns :math:`CT + \\lambda(ST)\\, \\delta` (the offset
      follows the person's size as Eq. 6 does).
    * **Bone lengths, from tracked frames alone.** ``fit(X)`` with no ``y``
      estimates the person's bone lengths, per bone the median over the
      frames where the tracker tracked both of its ends, and ``predict``
      puts every corrected frame's bones at those lengths
      (:func:`~skpose._bones.project_to_lengths`: a body whose bones do not
      stretch from frame to frame). ``bone_lengths`` says whose lengths;
      with paired frames the offset and the lengths combine (offset first).

    On held-out subjects of generated pairs with a real tracker's error
    (``docs/results.rst``, "Per-subject calibration"), ten seconds of a
    person's frames lower the default forest's limb-joint error by 3.1 %
    from tracked frames alone, by 17.3 % from paired frames (offset and
    lengths, the default; 11.1 % for the offset alone, ``bone_lengths="free"``).
    Calibrate on frames facing the sensor.

    Wrap an already fitted corrector in :class:`~sklearn.frozen.FrozenEstimator`
    so that ``fit`` only calibrates: ``PersonCalibration(FrozenEstimator(model))
    .fit(X_person, y_person)``, or ``.fit(X_person)`` without ground truth.
    An unfrozen ``estimator`` is fitted on the same rows first (its in-sample
    residual, and so the offset, is then near 0; it needs ``y``).

    Parameters
    ----------
    estimator : skeleton corrector, default=None
        Anything whose ``predict`` returns corrected skeletons
        (:class:`OffsetForestRegressor`, :class:`CascadeRegressor`,
        :class:`TemporalSmoother`, ...). ``None`` means
        ``OffsetForestRegressor()``.
    bone_lengths : {"corrected", "free", "tracked", "ground-truth"}, default="corrected"
        Where the person's bone lengths come from:

        - ``"corrected"``: the corrector's output on the calibration frames
          (the lengths it corrects towards, so the least biased estimate
          without ground truth; see ``docs/results.rst``, "Per-subject
          calibration");
        - ``"tracked"``: the tracker's own lengths (steady, but a tracker
          places joints where markers would not: its hips are narrower);
        - ``"ground-truth"``: the lengths of ``y`` (needs ``y``);
        - ``"free"``: no lengths, the output's bones stay as the corrector
          gives them (the offset alone; needs ``y``).

        The default takes the lengths with or without ``y``: with paired
        frames, offset and lengths together lower the error on held-out
        subjects by 17.3 % where the offset alone gives 11.1 %
        (``docs/results.rst``, "Per-subject calibration").

        Each is the per-bone median over the frames where the tracker tracked
        both ends of the bone (for ``"ground-truth"``: where ``y`` knows
        both); a bone never tracked at both ends takes the median over
        all the frames where its length is known (the tracker's inferred
        joints), and a bone with none keeps the corrector's length.
    projection : {"balanced", "tree"}, default="balanced"
        How ``predict`` puts the bones at their lengths
        (:func:`~skpose._bones.project_to_lengths`): ``"balanced"`` shares
        each bone's length change between its two ends, ``"tree"`` keeps the
        hip centre and carries every change down the tree (as
        ``TemporalSmoother(bone_lengths="sequence")`` does). Balanced is the
        more accurate on held-out subjects (``docs/results.rst``,
        "Per-subject calibration": -3.1 % against +1.8 % from tracked frames
        alone); its 20 sweeps cost about 8 ms a call when frames come one at
        a time (the tree walk 0.4 ms), little per frame in a batch.
    %(skeleton)s

    Attributes
    ----------
    estimator_ : estimator
        The fitted (or frozen) corrector.
    offset_ : ndarray of shape (3 J,)
        :math:`\\delta`, the mean residual over the calibration frames in
        template units; zeros when ``fit`` had no ``y``.
    bone_lengths_ : ndarray of shape (J - 1,) or None
        The person's length of bone ``k`` (joint ``skeleton.bones[k]`` to its
        parent), in the units of ``X``; NaN for a bone that keeps the
        corrector's length; None when ``bone_lengths="free"``.
    skeleton_ : Skeleton
    n_features_in_ : int

    See Also
    --------
    sklearn.frozen.FrozenEstimator : Keeps a fitted model as it is.
    TemporalSmoother : ``bone_lengths="sequence"`` holds lengths within a sequence, estimated causally.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.frozen import FrozenEstimator
    >>> from skpose import OffsetForestRegressor, PersonCalibration
    >>> from skpose._bones import bone_lengths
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

    Without ground truth, the first 45 tracked frames give the person's bone
    lengths, which every corrected frame then has:

    >>> lengths = PersonCalibration(FrozenEstimator(model)).fit(data.X[first][:45])
    >>> lengths.bone_lengths_.shape
    (19,)
    >>> out = lengths.predict(data.X[new & ~first]).reshape(-1, 20, 3)
    >>> bool(np.allclose(bone_lengths(out, "kinect20"), lengths.bone_lengths_))
    True
    """

    _parameter_constraints = {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "bone_lengths": [StrOptions(set(_SOURCES))],
        "projection": [StrOptions({"balanced", "tree"})],
        "skeleton": SKELETON,
    }

    def __init__(self, estimator=None, *, bone_lengths="corrected", projection="balanced", skeleton="kinect20"):
        self.estimator = estimator
        self.bone_lengths = bone_lengths
        self.projection = projection
        self.skeleton = skeleton

    def _scale(self, X):
        return world_unit(scale_from_positions(split_skeleton_rows(X, self.skeleton_).positions, self.skeleton_))

    def fit(self, X, y=None, **fit_params):
        """Fit (or keep, when frozen) the corrector and learn the person's offset and/or bone lengths.

        Parameters
        ----------
        X : array-like of shape (n_samples, 3 J or 4 J)
            The person's tracked skeletons (one take, or a few seconds of it).
        y : array-like of shape (n_samples, 3 J), default=None
            Their ground truth; NaN where a joint has none (that joint's
            offset is then measured on the frames that know it, or 0).
            None: tracked frames alone, no offset (``offset_`` is 0), bone
            lengths only.
        **fit_params : dict
            Passed to the corrector's ``fit`` (e.g. ``groups``); ``groups``
            also reaches the corrector's ``predict`` on these rows when it
            takes them (a :class:`TemporalSmoother`: calibration frames of
            several takes are then smoothed take by take).

        Returns
        -------
        self : PersonCalibration
        """
        self._validate_params()
        sk = get_skeleton(self.skeleton)
        source = self.bone_lengths
        if y is None and source in ("free", "ground-truth"):
            raise ValueError(
                f"bone_lengths={self.bone_lengths!r} needs ground truth y: without y, PersonCalibration "
                "learns bone lengths only (bone_lengths='corrected' or 'tracked')."
            )
        estimator = clone(default_estimator(self.estimator))
        if y is None and not isinstance(estimator, FrozenEstimator):
            raise ValueError(
                "An unfrozen corrector requires y to be passed, but the target y is None: to calibrate "
                "from tracked frames alone, wrap an already fitted corrector in sklearn.frozen.FrozenEstimator."
            )
        raw = X
        if y is None:
            X = validate_skeleton_data(self, X, reset=True, skeleton=sk)
        else:
            X, y = validate_skeleton_data(
                self, X, y, reset=True, skeleton=sk, multi_output=True, y_numeric=True, allow_nan_y=True
            )
            if y.ndim != 2 or y.shape[1] != sk.n_position_columns:
                raise ValueError(
                    f"y has shape {y.shape}; expected (n_samples, {sk.n_position_columns}) "
                    f"ground-truth joint positions of skeleton {sk.name!r}."
                )
        tracked = _tracked_joints(raw, sk)  # after validation: it refuses what is not skeleton rows
        self.skeleton_ = sk
        self.estimator_ = estimator.fit(X, y, **fit_params)
        # a sequence model's calibration output follows the takes given to fit, not one long sequence
        takes = {"groups": fit_params["groups"]} if "groups" in fit_params and _takes_groups(self.estimator_) else {}
        pred = np.asarray(self.estimator_.predict(X, **takes), dtype=np.float64)
        scale = self._scale(X)[:, None]
        if y is None:
            self.offset_ = np.zeros(sk.n_position_columns)
        else:
            # ground truth with gaps: a coordinate never known gets 0
            self.offset_ = known_mean((y - pred) / scale)
        shape = (len(X), sk.n_joints, 3)
        if source == "free":
            self.bone_lengths_ = None
        elif source == "tracked":
            self.bone_lengths_ = _median_lengths(X[:, : sk.n_position_columns].reshape(shape), tracked, sk)
        elif source == "corrected":
            # the offset is part of what predict outputs, so its lengths are measured with it
            out = pred + scale * self.offset_
            self.bone_lengths_ = _median_lengths(out.reshape(shape), tracked, sk)
        else:
            # the ground truth knows a joint whether or not the tracker tracked it
            self.bone_lengths_ = _median_lengths(y.reshape(shape), ~np.isnan(y.reshape(shape)).any(axis=2), sk)
        return self

    def predict(self, X, **predict_params):
        """The corrector's output plus :math:`\\lambda(ST)\\, \\delta`, its bones at ``bone_lengths_``.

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
        pred = pred + self._scale(X)[:, None] * self.offset_
        if self.bone_lengths_ is None:
            return pred
        sk = self.skeleton_
        positions = pred.reshape(len(pred), sk.n_joints, 3)
        # a bone the calibration never saw tracked keeps the corrector's length
        target = np.where(np.isnan(self.bone_lengths_), bone_lengths(positions, sk), self.bone_lengths_)
        return project_to_lengths(positions, target, sk, method=self.projection).reshape(pred.shape)
