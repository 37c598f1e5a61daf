"""Joint-pair features: where the hands, knees and feet are relative to each other and to the trunk.

H(ST) (Sec. 3.2) holds each bone's direction. How far the two hands are apart,
or how close a hand is to the head, is a sum over a whole chain of bones, which
a tree can only approximate with many splits. Those relations are what the
tracker's worst errors depend on: the hands together on a golf club, a hand in
front of the face or the hip, knees and feet that cross in a side view. Each
pair ``(a, b)`` adds the vector from joint ``a`` to joint ``b`` and its length,
both divided by :math:`\\lambda(ST)` (Eq. 1-2) so that the features keep the
translation and scale invariance of H(ST).
"""

from __future__ import annotations

import numpy as np

from ._reduce import row_norm

__all__ = ["AUTO_PAIRS_MIN_ROWS", "DEFAULT_JOINT_PAIRS", "resolve_joint_pairs", "pair_columns", "pair_feature_names"]

#: Fewest training rows for which the offset forests' ``joint_pairs="auto"`` uses the pairs:
#: measured on generated golf swings (20 trees), they cost 1.7 % at 1,738 rows and gained
#: 1.6 % at 3,430; on real-tracker-like lifts they gained 2.6 % at about 2,600.
AUTO_PAIRS_MIN_ROWS = 2000

#: What ``joint_pairs=True`` means: the end effectors against their twins and the
#: hands against the trunk. Closed under left-right mirroring, so that a mirror
#: image (:func:`~skpose.mirror_skeletons`) has the same features, swapped.
DEFAULT_JOINT_PAIRS = (
    ("HandLeft", "HandRight"),
    ("WristLeft", "WristRight"),
    ("ElbowLeft", "ElbowRight"),
    ("KneeLeft", "KneeRight"),
    ("AnkleLeft", "AnkleRight"),
    ("HandLeft", "Head"),
    ("HandRight", "Head"),
    ("HandLeft", "HipCenter"),
    ("HandRight", "HipCenter"),
    ("HandLeft", "ShoulderCenter"),
    ("HandRight", "ShoulderCenter"),
)
# the other built-in skeletons' names for the trunk joints of the default pairs (Kinect v2,
# Azure Kinect); Azure spells the limbs HAND_LEFT etc., found by _azure_name
_ALIASES = {"HipCenter": ("HipCenter", "SpineBase", "PELVIS"),
            "ShoulderCenter": ("ShoulderCenter", "SpineShoulder", "NECK")}


def _azure_name(name):
    """``"HandLeft"`` as the Azure Kinect spells it, ``"HAND_LEFT"``."""
    for side in ("Left", "Right"):
        if name.endswith(side):
            return f"{name[:-len(side)].upper()}_{side.upper()}"
    return name.upper()


def _index(sk, name, default):
    candidates = (*_ALIASES.get(name, (name,)), _azure_name(name)) if default else (name,)
    for candidate in candidates:
        if candidate in sk.joint_names:
            return sk.joint_names.index(candidate)
    return None


def resolve_joint_pairs(value, sk):
    """``joint_pairs`` as an (n_pairs, 2) array of joint indices; a ValueError names a bad pair.

    ``False``/``None`` gives no pairs; ``True`` the :data:`DEFAULT_JOINT_PAIRS`
    (in the skeleton's own names: the Kinect v2 and Azure Kinect skeletons
    have them all); ``"auto"`` the same when the skeleton has all their
    joints and no pairs otherwise (a custom skeleton); otherwise a sequence
    of ``(name, name)`` pairs of distinct joints of ``sk``.
    """
    if value is False or value is None:
        return np.empty((0, 2), dtype=np.intp)
    if isinstance(value, str) and value == "auto":
        pairs = [[_index(sk, name, True) for name in pair] for pair in DEFAULT_JOINT_PAIRS]
        if any(i is None for pair in pairs for i in pair):
            return np.empty((0, 2), dtype=np.intp)
        return np.asarray(pairs, dtype=np.intp)
    default = value is True
    pairs = DEFAULT_JOINT_PAIRS if default else value
    if isinstance(pairs, str) or not len(pairs):
        raise ValueError(f"joint_pairs must be True, False, 'auto' or a list of (joint, joint) name pairs, "
                         f"got {value!r}.")
    out = []
    for pair in pairs:
        if not isinstance(pair, (tuple, list)) or len(pair) != 2 or not all(isinstance(n, str) for n in pair):
            raise ValueError(f"joint_pairs must hold (joint, joint) name pairs, got {pair!r}.")
        index = [_index(sk, name, default) for name in pair]
        missing = [name for name, i in zip(pair, index) if i is None]
        if missing:
            hint = " (pass the pairs by name for this skeleton)" if default else ""
            raise ValueError(f"joint_pairs: skeleton {sk.name!r} has no joint {missing[0]!r}{hint}; "
                             f"its joints are {list(sk.joint_names)}.")
        if index[0] == index[1]:
            raise ValueError(f"joint_pairs: {pair!r} pairs a joint with itself.")
        out.append(index)
    return np.asarray(out, dtype=np.intp)


def pair_columns(positions, scale, first, second):
    """(n, 4 n_pairs) features: per pair the vector ``x_b - x_a`` over ``scale``, then its length.

    ``first`` and ``second`` are the pairs' joint indices (the columns of
    :func:`resolve_joint_pairs`'s array).
    """
    n = positions.shape[0]
    vec = np.take(positions, second, axis=1) - np.take(positions, first, axis=1)
    vec /= scale[:, None, None]
    return np.concatenate((vec.reshape(n, -1), row_norm(vec)), axis=1)


def pair_feature_names(sk, pairs, prefix=""):
    """Column names of :func:`pair_columns`, e.g. ``"HandLeft-HandRight_dx"`` and ``"..._dist"``."""
    labels = [f"{prefix}{sk.joint_names[a]}-{sk.joint_names[b]}" for a, b in pairs]
    return [f"{label}_d{axis}" for label in labels for axis in "xyz"] + [f"{label}_dist" for label in labels]
