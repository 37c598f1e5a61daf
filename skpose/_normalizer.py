"""SkeletonNormalizer: the translation- and scale-invariant features H(ST), paper Sec. 3.2."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.validation import check_is_fitted

from ._docs import fill_doc
from ._pairs import pair_columns, pair_feature_names, resolve_joint_pairs
from ._params import SKELETON, validate_args
from ._reduce import row_norm
from ._scale import scale_from_positions, world_unit
from ._skeleton import get_skeleton
from ._state import DerivedStateMixin
from ._validation import check_positions, split_skeleton_rows, validate_skeleton_data

__all__ = ["SkeletonNormalizer", "bone_directions", "SENSOR_FEATURES"]

#: The sensor-relative feature groups of :class:`SkeletonNormalizer`, with their columns.
SENSOR_FEATURES = {
    "field_of_view": ("sensor_azimuth", "sensor_elevation"),
    "distance": ("sensor_distance",),
    "facing": ("facing_sin", "facing_cos"),
    "size": ("body_scale",),
    "relative_depth": None,  # one column per non-root joint: "<joint>_rel_depth"
}
#: What ``sensor_features=True`` means.
DEFAULT_SENSOR_FEATURES = ("field_of_view", "distance", "facing", "size")


@fill_doc
@validate_args({"positions": ["array-like"], "skeleton": SKELETON})
def bone_directions(positions, skeleton="kinect20"):
    """Unit vectors ``r_j = (x_j - x_{j_o}) / ||x_j - x_{j_o}||`` for every non-root joint (Sec. 3.2).

    Parameters
    ----------
    positions : array-like of shape (n, J, 3)
        Joint positions.
    %(skeleton)s

    Returns
    -------
    directions : ndarray of shape (n, J - 1, 3)
        A zero-length bone gives the zero vector, never NaN.

    Examples
    --------
    >>> from skpose import KINECT20, bone_directions
    >>> r = bone_directions(KINECT20.template[None])
    >>> r.shape
    (1, 19, 3)
    >>> r[0, KINECT20.index("Spine") - 1].tolist()      # straight up from the hip centre
    [0.0, 1.0, 0.0]
    """
    sk = get_skeleton(skeleton)
    positions = check_positions(positions, sk, name="positions")
    return _directions(positions, sk)


def _directions(positions, sk):
    """:func:`bone_directions` on a validated (n, J, 3) array (the per-frame path)."""
    bones = sk.bones
    # np.take, not positions[:, bones]: several times faster on the strided row views
    vec = np.take(positions, bones, axis=1) - np.take(positions, sk.parent_index[bones], axis=1)
    norm = row_norm(vec)[..., None]
    # Bones shorter than this carry no direction (coincident joints, float noise).
    tiny = np.finfo(np.float64).tiny / np.finfo(np.float64).eps
    ok = norm > tiny
    if ok.all():  # the usual case, without the slower masked division
        return vec / norm
    return np.divide(vec, norm, out=np.zeros_like(vec), where=ok)


def _sensor_columns(positions, sk, groups):
    """The sensor-relative columns of ``groups`` for (n, J, 3) positions in sensor space."""
    hip = positions[:, 0]
    x, y, z = hip[:, 0], hip[:, 1], hip[:, 2]
    cols = []
    for group in groups:
        if group == "field_of_view":
            # angles off the optical axis: where in the image the person stands
            cols += [np.arctan2(x, z), np.arctan2(y, z)]
        elif group == "distance":
            cols.append(row_norm(hip))
        elif group == "facing":
            # the body's left-to-right axis (hips and shoulders) against the line of sight, in
            # the floor plane: sin > 0 when the right side is the farther one, cos = 1 facing the sensor
            pairs = np.asarray(sk.mirror_pairs[:2])
            across = (positions[:, pairs[:, 1]] - positions[:, pairs[:, 0]]).sum(axis=1)[:, [0, 2]]
            sight = np.stack([x, z], axis=1)
            across = across / np.maximum(row_norm(across), 1e-12)[:, None]
            sight = sight / np.maximum(row_norm(sight), 1e-12)[:, None]
            cols += [np.sum(across * sight, axis=1), across[:, 0] * sight[:, 1] - across[:, 1] * sight[:, 0]]
        elif group == "size":
            cols.append(scale_from_positions(positions, sk))
        else:  # "relative_depth"
            cols += list((positions[:, sk.bones, 2] - z[:, None]).T)
    return np.column_stack(cols) if cols else np.empty((positions.shape[0], 0))


def _check_sensor_features(value, sk):
    """The feature groups of ``sensor_features`` in a fixed order; a ValueError names a bad one."""
    if value is False or value is None:
        return ()
    if value is True:
        groups = DEFAULT_SENSOR_FEATURES
    else:
        groups = (value,) if isinstance(value, str) else tuple(value)
        unknown = [g for g in groups if g not in SENSOR_FEATURES]
        if unknown or not groups:
            raise ValueError(
                f"sensor_features must be True, False or names from {sorted(SENSOR_FEATURES)}, got {value!r}."
            )
    if "facing" in groups and len(sk.mirror_pairs) == 0:
        raise ValueError(f"sensor_features 'facing' needs left/right joint pairs; skeleton {sk.name!r} has none.")
    return tuple(g for g in SENSOR_FEATURES if g in groups)


@fill_doc
class SkeletonNormalizer(DerivedStateMixin, TransformerMixin, BaseEstimator):
    """Normalised skeleton coordinates H(ST) (Shen et al. 2012, Sec. 3.2).

    Each non-root joint ``j`` becomes the unit vector from its parent,
    :math:`r_j = (\\hat x_j - \\hat x_{j_o}) / \\|\\hat x_j - \\hat x_{j_o}\\|_2`,
    which removes global translation, body size and bone-length differences;
    the per-joint confidences :math:`c_j` follow. The root (``r_1 = 0``) is
    dropped. Reference skeletons appended to a row (as a regression cascade
    does, Eq. 9) get their own unit vectors after the first skeleton's.

    Parameters
    ----------
    %(skeleton)s
    include_confidence : bool, default=True
        Append the confidences of the first skeleton (ones for a 60-column
        input, which means "all joints tracked").
    sensor_features : bool, str or list of str, default=False
        Append where the first skeleton is relative to the sensor, in the
        sensor's frame (camera space, metres): ``"field_of_view"``, the
        hip centre's horizontal and vertical angle off the optical axis
        (``arctan(x / z)``, ``arctan(y / z)``); ``"distance"``, its distance
        from the sensor; ``"facing"``, the sine and cosine of the torso's yaw
        (the hip and shoulder lines) against the line of sight; ``"size"``,
        :math:`\\lambda(ST)` in world units (the person's size); and
        ``"relative_depth"``, every joint's depth minus the hip centre's.
        ``True`` means the first four. They break the translation and scale
        invariance of H(ST) on purpose: a real tracker's error depends on
        where the person stands, which way they face and how big they are
        (self-occlusion grows as a person turns side-on; depth noise grows
        with distance). They help when training and test data share the
        sensor's placement and people of similar sizes stand in similar places
        (a fixed installation); they hurt when the training set covers few
        placements and the test set is elsewhere, where the forest has to
        extrapolate. See :doc:`/results` for the measured effect.
    joint_pairs : bool, "auto" or list of (str, str), default=False
        Append, for each pair of joints ``(a, b)``, the vector from ``a`` to
        ``b`` and its length, divided by :math:`\\lambda(ST)` (so they keep
        the invariance of H(ST)), for every skeleton in the row: how far the
        hands are apart, how close each hand is to the head, the hip and
        shoulder centre, and the knees and ankles to each other. ``True``
        means :data:`skpose.DEFAULT_JOINT_PAIRS` (11 pairs, 44 columns a
        skeleton, in the skeleton's own joint names: the Kinect v2 and Azure
        Kinect skeletons have them too); ``"auto"`` the same on a skeleton
        that has all their joints and none on one that has not (a custom
        skeleton); a list of name pairs chooses others. A bone direction
        says nothing of where a hand is relative to the other hand, which a
        tree would have to build from a whole chain of bones; the tracker's
        worst errors (hands together, a hand before the body) depend on
        exactly that. :class:`OffsetForestRegressor` uses them by default
        from 2,000 training rows on (its ``joint_pairs="auto"``).

    Attributes
    ----------
    skeleton_ : Skeleton
        The resolved skeleton.
    n_features_in_ : int
        Number of input columns seen in :meth:`fit`.
    n_references_ : int
        Reference skeletons per row seen in :meth:`fit`.
    sensor_groups_ : tuple of str
        The sensor-relative feature groups appended, in column order.
    pair_index_ : ndarray of shape (n_pairs, 2)
        Joint indices of the ``joint_pairs``, in column order.
    feature_names_in_ : ndarray of shape (`n_features_in_`,)
        Input column names, when ``X`` had string column names.

    See Also
    --------
    skeleton_scale : The robust scale :math:`\\lambda(ST)` (Eq. 1-2).

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20, SkeletonNormalizer, flatten_skeleton
    >>> X = flatten_skeleton(KINECT20.template[None] + [0.0, 0.0, 2.5], np.ones((1, 20)))
    >>> H = SkeletonNormalizer().fit_transform(X)
    >>> H.shape
    (1, 77)
    >>> SkeletonNormalizer().fit(X).get_feature_names_out()[[18, 57]].tolist()
    ['HandLeft_dx', 'HipCenter_conf']
    >>> np.allclose(SkeletonNormalizer().fit_transform(2 * X[:, :60] + 1)[:, :57], H[:, :57])
    True
    >>> sensor = SkeletonNormalizer(sensor_features=True).fit(X)
    >>> sensor.get_feature_names_out()[77:].tolist()
    ['sensor_azimuth', 'sensor_elevation', 'sensor_distance', 'facing_sin', 'facing_cos', 'body_scale']
    >>> sensor.transform(X)[0, 77:].round(3).tolist()     # 2.5 m ahead, facing the sensor
    [0.0, 0.0, 2.5, 0.0, 1.0, 1.0]
    >>> hands = SkeletonNormalizer(joint_pairs=[("HandLeft", "HandRight")]).fit(X)
    >>> hands.get_feature_names_out()[77:].tolist()
    ['HandLeft-HandRight_dx', 'HandLeft-HandRight_dy', 'HandLeft-HandRight_dz', 'HandLeft-HandRight_dist']
    >>> hands.transform(X)[0, 77:].round(3).tolist()      # hands at the sides, lambda = 1 for the template
    [0.543, 0.0, 0.0, 0.543]
    """

    _parameter_constraints = {
        "skeleton": SKELETON,
        "include_confidence": ["boolean"],
        "sensor_features": ["boolean", str, list, tuple],
        "joint_pairs": ["boolean", StrOptions({"auto"}), list, tuple],
    }

    def __init__(self, skeleton="kinect20", include_confidence=True, sensor_features=False, joint_pairs=False):
        self.skeleton = skeleton
        self.include_confidence = include_confidence
        self.sensor_features = sensor_features
        self.joint_pairs = joint_pairs

    def _validate_rows(self, X, reset):
        X = validate_skeleton_data(self, X, reset=reset, skeleton=self.skeleton_, allow_references=True)
        return split_skeleton_rows(X, self.skeleton_, allow_references=True)

    def fit(self, X, y=None):
        """Check the column layout of ``X``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_columns)
            Skeleton rows: ``3 J`` or ``4 J`` columns, optionally followed by
            reference skeletons of ``3 J`` columns.
        y : None
            Ignored.

        Returns
        -------
        self : SkeletonNormalizer
        """
        self._validate_params()
        self.skeleton_ = get_skeleton(self.skeleton)
        self.sensor_groups_ = _check_sensor_features(self.sensor_features, self.skeleton_)
        self.pair_index_ = resolve_joint_pairs(self.joint_pairs, self.skeleton_)
        rows = self._validate_rows(X, reset=True)
        self.n_references_ = len(rows.references)
        return self

    def transform(self, X):
        """Compute H(ST) for each row.

        Parameters
        ----------
        X : array-like of shape (n_samples, `n_features_in_`)

        Returns
        -------
        H : ndarray of shape (n_samples, n_features_out)
            ``3 (J - 1)`` direction columns per skeleton in the row, then ``J``
            confidence columns if ``include_confidence``, then the
            ``sensor_features`` columns, then ``4 n_pairs`` ``joint_pairs``
            columns per skeleton in the row.
        """
        check_is_fitted(self)
        rows = self._validate_rows(X, reset=False)
        return self._features(rows)

    def _features(self, rows, scale=None):
        """H(ST) of split rows; ``scale``, lambda(ST) of the rows when the caller has it."""
        n = rows.positions.shape[0]
        blocks = [_directions(p, self.skeleton_).reshape(n, -1) for p in (rows.positions, *rows.references)]
        if self.include_confidence:
            blocks.append(np.asarray(rows.confidences, dtype=np.float64))
        groups = getattr(self, "sensor_groups_", ())
        if groups:
            blocks.append(_sensor_columns(rows.positions, self.skeleton_, groups))
        pairs = getattr(self, "pair_index_", None)
        if pairs is not None and len(pairs):
            # every skeleton of the row over the input's scale, the unit of the offsets (Eq. 3)
            if scale is None:
                scale = scale_from_positions(rows.positions, self.skeleton_)
            scale = world_unit(scale)
            blocks += [pair_columns(p, scale, pairs[:, 0], pairs[:, 1]) for p in (rows.positions, *rows.references)]
        return np.concatenate(blocks, axis=1)

    def get_feature_names_out(self, input_features=None):
        """Readable output names such as ``"ElbowLeft_dx"`` and ``"HandRight_conf"``.

        Parameters
        ----------
        input_features : None
            Ignored (the names come from the skeleton).

        Returns
        -------
        names : ndarray of str
        """
        check_is_fitted(self)
        sk = self.skeleton_
        names = []
        for k in range(1 + self.n_references_):
            prefix = "" if k == 0 else f"ref{k}_"
            names += [f"{prefix}{sk.joint_names[j]}_d{a}" for j in sk.bones for a in "xyz"]
        if self.include_confidence:
            names += [f"{name}_conf" for name in sk.joint_names]
        for group in getattr(self, "sensor_groups_", ()):
            cols = SENSOR_FEATURES[group]
            names += list(cols) if cols else [f"{sk.joint_names[j]}_rel_depth" for j in sk.bones]
        pairs = getattr(self, "pair_index_", None)
        if pairs is not None and len(pairs):
            for k in range(1 + self.n_references_):
                names += pair_feature_names(sk, pairs, "" if k == 0 else f"ref{k}_")
        return np.asarray(names, dtype=object)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags
