"""Column layout of skeleton rows and the checks every estimator shares.

A row holds ``3 J`` joint positions (joint-major ``x0, y0, z0, x1, ...``),
optionally followed by ``J`` confidences in [0, 1], optionally followed by
reference skeletons of ``3 J`` positions each (the current estimates that a
regression cascade feeds to its later layers, Eq. 9-10).
"""

from __future__ import annotations

import warnings
import weakref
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
    "joint_arrays_to_rows",
    "skeleton_targets",
    "conform_columns",
    "conform_skeleton_input",
    "mark_untracked_joints",
    "check_lost_frames",
    "skeleton_of",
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
    """Validate joint positions: ``(n, J, 3)`` or ``(n, J, 4)`` arrays, or flat ``(n, 3J|4J)`` rows.

    A fourth channel or confidence columns are dropped; a lost frame (every
    joint at exactly (0, 0, 0)) raises. Returns a float64 (n, J, 3) array.
    """
    sk = get_skeleton(skeleton)
    arr = np.asarray(positions, dtype=np.float64)
    if arr.ndim == 3:
        if arr.shape[1:] not in ((sk.n_joints, 3), (sk.n_joints, 4)):
            raise ValueError(
                f"{name} has shape {arr.shape}; expected (n_frames, {sk.n_joints}, 3) positions or "
                f"(n_frames, {sk.n_joints}, 4) positions and confidence."
            )
        arr = arr[..., :3]
    else:
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2:
            raise ValueError(f"{name} must be 2-D rows or (n, J, 3), got shape {arr.shape}.")
        skeleton_layout(arr.shape[1], sk)  # raises for a wrong column count
        arr = arr[:, : sk.n_position_columns].reshape(arr.shape[0], sk.n_joints, 3)
    check_lost_frames(arr, name=name)
    return arr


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
    estimator, X, y="no_validation", *, reset, skeleton, allow_references=False, allow_nan_y=False, **kwargs
):
    """``validate_data`` for skeleton rows: layout, confidences and missing joints.

    The forgiving-input rules below apply first (joint arrays, 3 J / 4 J
    columns after fitting, untracked (0, 0, 0) joints); then NaN joint
    coordinates are imputed and flagged (see :mod:`skpose._missing`);
    infinite values, NaN targets, lost frames and malformed rows raise ValueError.

    Returns ``X`` (imputed, float64), or ``(X, y)`` when ``y`` is given (a
    ``y`` of None then raises scikit-learn's "requires y" error).
    ``allow_nan_y`` lets NaN through in ``y`` (ground truth with gaps);
    infinity is still refused.
    """
    from sklearn.utils.validation import validate_data

    from ._missing import impute_missing_joints

    kwargs.setdefault("dtype", np.float64)
    only_X = isinstance(y, str) and y == "no_validation"
    finite = False
    if only_X and not reset and _plain_rows(estimator, X):
        # The checks validate_data would run on a plain float64 array, without
        # its overhead (it dominates the latency of a streamed frame); one pass
        # tells both "no infinity" and "no NaN to impute".
        finite = bool(np.isfinite(X).all())
        if not finite and np.isinf(X).any():
            raise ValueError("Input X contains infinity or a value too large for dtype('float64').")
    elif only_X:
        X = conform_skeleton_input(estimator, X, skeleton, reset=reset)
        X = validate_data(estimator, X, reset=reset, ensure_all_finite="allow-nan", **kwargs)
    else:
        X = conform_skeleton_input(estimator, X, skeleton, reset=reset)
        y = skeleton_targets(y)
        if allow_nan_y and y is not None:
            from sklearn.utils import check_array, check_consistent_length

            X = validate_data(estimator, X, reset=reset, ensure_all_finite="allow-nan", dtype=kwargs["dtype"])
            y = check_array(y, ensure_all_finite="allow-nan", ensure_2d=False, dtype=np.float64, input_name="y")
            check_consistent_length(X, y)
            if y.size and not np.isfinite(y).any():
                raise ValueError("y is NaN everywhere: no ground truth to learn from.")
        else:
            X, y = validate_data(estimator, X, y, reset=reset, ensure_all_finite="allow-nan", **kwargs)
    has_conf, n_refs = skeleton_layout(X.shape[1], skeleton, allow_references=allow_references)
    marked = mark_untracked_joints(X, skeleton)
    if marked is not X or not finite:
        X = impute_missing_joints(marked, skeleton, n_position_blocks=1 + n_refs)
    split_skeleton_rows(X, skeleton, allow_references=allow_references)  # confidence range
    return X if only_X else (X, y)


# --------------------------------------------------------------------------
# Forgiving input: the rules of docs/data-format.rst ("Forgiving input"), in
# one place. validate_skeleton_data applies them for every skeleton estimator;
# meta-estimators that wrap one (TemporalSmoother) call conform_skeleton_input.
# --------------------------------------------------------------------------

# Estimators that already said they ignore confidence columns (one warning each).
_WARNED_CONFIDENCES = weakref.WeakSet()


def _ndim(X):
    """Dimensions of an array or nested list; None for anything else (validate_data judges it)."""
    ndim = getattr(X, "ndim", None)
    if ndim is None and isinstance(X, (list, tuple)):
        try:
            ndim = np.ndim(X)
        except ValueError:  # ragged nested lists
            return None
    return ndim


def joint_arrays_to_rows(X, skeleton):
    """Flat rows from ``(n, J, 3)`` positions or ``(n, J, 4)`` positions and confidence.

    Anything that is not three-dimensional is returned unchanged.
    """
    if _ndim(X) != 3:
        return X
    arr = np.asarray(X)
    sk = get_skeleton(skeleton)
    n, J, k = arr.shape
    if J != sk.n_joints or k not in (3, 4):
        raise ValueError(
            f"X has shape {arr.shape}; joint arrays must be (n_frames, {sk.n_joints}, 3) positions or "
            f"(n_frames, {sk.n_joints}, 4) positions and confidence for skeleton {sk.name!r}."
        )
    rows = arr[..., :3].reshape(n, 3 * J)
    return np.concatenate([rows, arr[..., 3]], axis=1) if k == 4 else rows


def skeleton_targets(y):
    """Ground-truth skeletons as rows: ``(n, J, 3)`` becomes ``(n, 3 J)``; other ``y`` unchanged."""
    if _ndim(y) != 3:
        return y
    arr = np.asarray(y)
    if arr.shape[2] != 3:
        raise ValueError(f"y has shape {arr.shape}; ground-truth joint arrays must be (n_frames, n_joints, 3).")
    return arr.reshape(arr.shape[0], -1)


def conform_columns(estimator, X, skeleton):
    """``X`` with the column layout the fitted ``estimator`` saw: positions only, or with confidences.

    ``3 J`` columns after fitting on ``4 J`` get confidence 1 ("all joints
    tracked"); ``4 J`` after ``3 J`` lose their confidences, with a warning
    the first time for each estimator. Other mismatches and DataFrames are
    returned unchanged (``validate_data`` reports them).
    """
    n_fit = getattr(estimator, "n_features_in_", None)
    shape = getattr(X, "shape", None)
    if n_fit is None or shape is None or len(shape) != 2 or shape[1] == n_fit or hasattr(X, "columns"):
        return X
    sk = get_skeleton(skeleton)
    try:
        fit_conf, fit_refs = skeleton_layout(n_fit, sk, allow_references=True)
        has_conf, refs = skeleton_layout(shape[1], sk, allow_references=True)
    except ValueError:
        return X
    if refs != fit_refs or has_conf == fit_conf:
        return X
    arr = np.asarray(X)
    p, J = sk.n_position_columns, sk.n_joints
    if fit_conf:
        return np.concatenate([arr[:, :p], np.ones((arr.shape[0], J)), arr[:, p:]], axis=1)
    if estimator not in _WARNED_CONFIDENCES:
        _WARNED_CONFIDENCES.add(estimator)
        warnings.warn(
            f"{type(estimator).__name__} was fitted on {n_fit}-column rows (joint positions only); "
            f"the {J} confidence columns of X are ignored.",
            UserWarning,
            stacklevel=4,
        )
    return np.concatenate([arr[:, :p], arr[:, p + J :]], axis=1)


def conform_skeleton_input(estimator, X, skeleton, *, reset):
    """Joint arrays to rows and, after fitting, 3 J / 4 J columns to the fitted layout.

    ``skeleton=None`` (an estimator that does not take skeleton rows) returns ``X``.
    """
    if skeleton is None:
        return X
    X = joint_arrays_to_rows(X, skeleton)
    return X if reset else conform_columns(estimator, X, skeleton)


def mark_untracked_joints(X, skeleton):
    """Joints of the first skeleton at exactly (0, 0, 0) become NaN: trackers' mark of an untracked joint.

    Returns ``X`` itself when there is none (one pass over the positions), a copy otherwise.
    """
    sk = get_skeleton(skeleton)
    p = sk.n_position_columns
    if X[:, :p].all():  # no coordinate is exactly 0: the common case
        return X
    untracked = ~X[:, :p].reshape(-1, sk.n_joints, 3).any(axis=2)
    if not untracked.any():
        return X
    X = np.array(X, dtype=np.float64)
    rows, joints = np.nonzero(untracked)
    for axis in range(3):
        X[rows, 3 * joints + axis] = np.nan
    return X


def check_lost_frames(positions, *, name="X"):
    """Raise for a frame whose every joint is at exactly (0, 0, 0): the tracker lost the person."""
    lost = np.flatnonzero(~positions.reshape(positions.shape[0], -1).any(axis=1)) if positions.size else []
    if len(lost):
        raise ValueError(
            f"{len(lost)} row(s) of {name} are lost frames, every joint at (0, 0, 0), e.g. row {lost[0]}; "
            "there is no skeleton to use: drop lost frames first (a reader's `tracked` is False for them)."
        )


def skeleton_of(estimator):
    """The :class:`~skpose.Skeleton` whose rows ``estimator`` takes, or None.

    The fitted ``skeleton_``, else the ``skeleton`` parameter of the estimator,
    of a Pipeline's first step, or the nearest one among the nested parameters
    of a meta-estimator.
    """
    fitted = getattr(estimator, "skeleton_", None)
    if fitted is not None:
        return get_skeleton(fitted)
    steps = getattr(estimator, "steps", None)
    if isinstance(steps, list) and steps:
        return skeleton_of(steps[0][1])
    if not hasattr(estimator, "get_params"):
        return None
    params = estimator.get_params(deep=True)
    keys = sorted((k for k in params if k.rsplit("__", 1)[-1] == "skeleton"), key=lambda k: k.count("__"))
    return get_skeleton(params[keys[0]]) if keys else None
