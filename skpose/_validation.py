"""Column layout of skeleton rows and the checks every estimator shares.

A row holds ``3 J`` joint positions (joint-major ``x0, y0, z0, x1, ...``),
optionally followed by ``J`` confidences in [0, 1], optionally followed by
reference skeletons of ``3 J`` positions each (the current estimates that a
regression cascade feeds to its later layers, Eq. 9-10).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._docs import fill_doc
from ._params import SKELETON, validate_args
from ._skeleton import get_skeleton

__all__ = [
    "SkeletonRows",
    "check_fitted",
    "validate_skeleton_data",
    "skeleton_layout",
    "split_skeleton_rows",
    "flatten_skeleton",
    "unflatten_skeleton",
    "check_positions",
    "check_groups",
    "sequence_indices",
]


class SkeletonRows(NamedTuple):
    """A batch of skeleton rows split into arrays.

    positions : ndarray (n, J, 3); confidences : ndarray (n, J);
    references : tuple of ndarray (n, J, 3); has_confidence : bool.
    """

    positions: np.ndarray
    confidences: np.ndarray
    references: tuple
    has_confidence: bool


def skeleton_layout(n_columns, skeleton, *, allow_references=False):
    """Return ``(has_confidence, n_references)`` for a row of ``n_columns`` columns.

    Raises a ValueError naming the expected column counts otherwise.
    """
    sk = get_skeleton(skeleton)
    p, c = sk.n_position_columns, sk.n_columns
    if n_columns == p:
        return False, 0
    if n_columns == c:
        return True, 0
    if allow_references and n_columns > c:
        if n_columns % p == 0:
            return False, n_columns // p - 1
        if (n_columns - c) % p == 0:
            return True, (n_columns - c) // p
    extra = f", optionally followed by reference skeletons of {p} columns" if allow_references else ""
    hint = ""
    if n_columns % 3 == 0 and n_columns != p and not allow_references:
        hint = f" ({n_columns // 3} joints given; skeleton {sk.name!r} has {sk.n_joints})"
    raise ValueError(
        f"X has {n_columns} columns, but a {sk.name!r} skeleton row needs {p} columns "
        f"(joint positions) or {c} columns (positions then per-joint confidences){extra}{hint}."
    )


def split_skeleton_rows(X, skeleton, *, allow_references=False, check_confidence=True):
    """Split a 2-D float array of skeleton rows into positions, confidences and references.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_columns)
        Already validated numeric array.
    skeleton : str or Skeleton
        The joint layout (resolved by :func:`~skpose.get_skeleton`).
    allow_references : bool, default=False
        Accept reference skeletons appended after the first skeleton.
    check_confidence : bool, default=True
        Raise if a confidence lies outside [0, 1].

    Returns
    -------
    SkeletonRows
        Positions are views into ``X`` when possible; confidences of a
        position-only row are ones ("all joints tracked").
    """
    sk = get_skeleton(skeleton)
    X = np.asarray(X)
    if X.ndim != 2:
        raise ValueError(f"Expected a 2-D array of skeleton rows, got shape {X.shape}.")
    has_conf, n_refs = skeleton_layout(X.shape[1], sk, allow_references=allow_references)
    J, p = sk.n_joints, sk.n_position_columns
    n = X.shape[0]
    positions = X[:, :p].reshape(n, J, 3)
    start = p
    if has_conf:
        confidences = X[:, p : p + J]
        start = p + J
        if check_confidence:
            bad = (confidences < 0) | (confidences > 1)
            if np.any(bad):
                row, joint = np.argwhere(bad)[0]
                raise ValueError(
                    f"Confidences (columns {p}-{p + J - 1}) must lie in [0, 1]; found "
                    f"{float(confidences[row, joint]):g} in row {row} for joint {sk.joint_names[joint]} "
                    f"({int(bad.sum())} value(s) out of range)."
                )
    else:
        confidences = np.ones((n, J), dtype=X.dtype)
    references = tuple(
        X[:, start + k * p : start + (k + 1) * p].reshape(n, J, 3) for k in range(n_refs)
    )
    return SkeletonRows(positions, confidences, references, has_conf)


def check_positions(positions, skeleton, *, name="positions"):
    """Validate an array of joint positions of shape (n, J, 3) or a flat (n, 3J|4J) array.

    Returns the positions as a float64 (n, J, 3) array.
    """
    sk = get_skeleton(skeleton)
    arr = np.asarray(positions, dtype=np.float64)
    if arr.ndim == 3:
        if arr.shape[1:] != (sk.n_joints, 3):
            raise ValueError(
                f"{name} has shape {arr.shape}; expected (n_frames, {sk.n_joints}, 3)."
            )
        return arr
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D rows or (n, J, 3), got shape {arr.shape}.")
    skeleton_layout(arr.shape[1], sk)  # raises for a wrong column count
    return arr[:, : sk.n_position_columns].reshape(arr.shape[0], sk.n_joints, 3)


@fill_doc
@validate_args({"X": ["array-like"], "skeleton": SKELETON})
def unflatten_skeleton(X, skeleton="kinect20"):
    """Turn flat skeleton rows into ``(positions, confidences)`` arrays.

    Parameters
    ----------
    X : array-like of shape (n_frames, 60) or (n_frames, 80)
        Flat rows (see :doc:`/data-format`).
    %(skeleton)s

    Returns
    -------
    positions : ndarray of shape (n_frames, n_joints, 3)
    confidences : ndarray of shape (n_frames, n_joints)
        Ones when ``X`` has no confidence columns.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20, flatten_skeleton, unflatten_skeleton
    >>> X = flatten_skeleton(KINECT20.template[None], np.ones((1, 20)))
    >>> X.shape
    (1, 80)
    >>> pos, conf = unflatten_skeleton(X)
    >>> pos.shape, conf.shape
    ((1, 20, 3), (1, 20))
    """
    arr = np.asarray(X, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    rows = split_skeleton_rows(arr, skeleton)
    return rows.positions.copy(), np.array(rows.confidences, dtype=np.float64)


@validate_args({"positions": ["array-like"], "confidences": ["array-like", None]})
def flatten_skeleton(positions, confidences=None):
    """Turn ``(n, J, 3)`` positions (and ``(n, J)`` confidences) into flat rows.

    Parameters
    ----------
    positions : array-like of shape (n_frames, n_joints, 3)
    confidences : array-like of shape (n_frames, n_joints), default=None
        When given, appended after the positions (``4 J`` columns in all).

    Returns
    -------
    X : ndarray of shape (n_frames, 3 J) or (n_frames, 4 J)
    """
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise ValueError(f"positions must have shape (n_frames, n_joints, 3), got {pos.shape}.")
    flat = pos.reshape(pos.shape[0], -1)
    if confidences is None:
        return flat.copy()
    conf = np.asarray(confidences, dtype=np.float64)
    if conf.shape != pos.shape[:2]:
        raise ValueError(f"confidences must have shape {pos.shape[:2]}, got {conf.shape}.")
    return np.hstack([flat, conf])


def check_groups(groups, n_samples):
    """Validate a per-row sequence id array; ``None`` means one sequence."""
    if groups is None:
        return np.zeros(n_samples, dtype=np.intp)
    g = np.asarray(groups)
    if g.ndim != 1:
        raise ValueError(f"groups must be 1-D (one sequence id per row), got shape {g.shape}.")
    if g.shape[0] != n_samples:
        raise ValueError(
            f"groups has {g.shape[0]} entries but X has {n_samples} rows; give one sequence id per row."
        )
    if g.dtype.kind == "f" and not np.all(np.isfinite(g)):
        raise ValueError("groups contains NaN or infinite sequence ids.")
    return g


def sequence_indices(groups):
    """Row indices of each sequence, in order of first appearance.

    Rows of one sequence keep their order (time order); sequences may be
    interleaved with each other.
    """
    g = np.asarray(groups)
    if g.size == 0:
        return []
    _, first, inverse = np.unique(g, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rows = np.argsort(inverse.ravel(), kind="stable")
    counts = np.bincount(inverse.ravel(), minlength=len(first))
    split = np.split(rows, np.cumsum(counts)[:-1])
    return [split[k] for k in order]


def check_fitted(estimator):
    """``check_is_fitted`` with a fast path: a fitted skpose estimator has ``n_features_in_``.

    scikit-learn's check inspects every attribute; on a streamed frame it runs
    once per nested model, so the common case skips it.
    """
    if "n_features_in_" not in vars(estimator):
        from sklearn.utils.validation import check_is_fitted

        check_is_fitted(estimator)


def _plain_rows(estimator, X):
    return (
        type(X) is np.ndarray
        and X.dtype == np.float64
        and X.ndim == 2
        and X.shape[0] > 0
        and X.shape[1] == getattr(estimator, "n_features_in_", -1)
        and not hasattr(estimator, "feature_names_in_")
    )


def validate_skeleton_data(
    estimator, X, y="no_validation", *, reset, skeleton, allow_references=False, **kwargs
):
    """``validate_data`` for skeleton rows: layout, confidences and missing joints.

    NaN joint coordinates are imputed and flagged (see :mod:`skpose._missing`);
    infinite values, NaN targets and malformed rows raise ValueError.

    Returns ``X`` (imputed, float64), or ``(X, y)`` when ``y`` is given (a
    ``y`` of None then raises scikit-learn's "requires y" error).
    """
    from sklearn.utils.validation import validate_data

    from ._missing import impute_missing_joints

    kwargs.setdefault("dtype", np.float64)
    only_X = isinstance(y, str) and y == "no_validation"
    if only_X and not reset and _plain_rows(estimator, X):
        # The checks validate_data would run on a plain float64 array, without
        # its overhead (it dominates the latency of a streamed frame).
        if np.isinf(X).any():
            raise ValueError("Input X contains infinity or a value too large for dtype('float64').")
    elif only_X:
        X = validate_data(estimator, X, reset=reset, ensure_all_finite="allow-nan", **kwargs)
    else:
        X, y = validate_data(estimator, X, y, reset=reset, ensure_all_finite="allow-nan", **kwargs)
    has_conf, n_refs = skeleton_layout(X.shape[1], skeleton, allow_references=allow_references)
    X = impute_missing_joints(X, skeleton, n_position_blocks=1 + n_refs)
    split_skeleton_rows(X, skeleton, allow_references=allow_references)  # confidence range
    return X if only_X else (X, y)
