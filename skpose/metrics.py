"""Error metrics of the paper (Sec. 4.1.1 and 4.2.1) and scikit-learn scorers for them.

All skeleton metrics take ``(n_frames, 3 J)`` rows (extra confidence columns
of a ``4 J`` row are ignored) or ``(n_frames, J, 3)`` arrays, in metres.
A joint that is NaN in ``y_true`` has no ground truth (a marker system that
gives only some joints, see :func:`skpose.datasets.pair_recordings`) and is
skipped; ``return_count=True`` also returns how many joint positions were scored.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import make_scorer

from ._docs import fill_doc
from ._params import SKELETON, validate_args
from ._skeleton import get_skeleton
from ._validation import check_groups, check_positions, sequence_indices

__all__ = [
    "sum_joint_errors",
    "mean_sum_joint_error",
    "per_joint_error",
    "mean_per_joint_position_error",
    "tag_rms_error",
    "bone_length_cv",
    "msje_scorer",
    "mpjpe_scorer",
    "tag_rms_scorer",
]

_PAIR_RULES = {"y_true": ["array-like"], "y_pred": ["array-like"], "skeleton": SKELETON}
_WEIGHTED_RULES = {**_PAIR_RULES, "sample_weight": ["array-like", None]}


def _pair(y_true, y_pred, skeleton):
    a = check_positions(y_true, skeleton, name="y_true")
    b = check_positions(y_pred, skeleton, name="y_pred")
    if a.shape != b.shape:
        raise ValueError(f"y_true has {a.shape[0]} frames but y_pred has {b.shape[0]}.")
    if a.shape[0] == 0:
        raise ValueError("Found empty input: at least one frame is needed.")
    if np.isinf(a).any() or np.isinf(b).any():
        raise ValueError("y_true and y_pred must not contain infinite positions.")
    known = np.all(np.isfinite(a), axis=-1)
    if not known.any():
        raise ValueError("y_true is NaN everywhere: no joint has ground truth to score against.")
    if not np.all(np.isfinite(b)[known]):
        raise ValueError("y_pred contains NaN positions where y_true is known.")
    return a, b


def _scored(y_true, y_pred, skeleton):
    """Per-joint errors (n_frames, J), NaN where ``y_true`` has no ground truth."""
    a, b = _pair(y_true, y_pred, skeleton)
    return np.sqrt(np.sum((a - b) ** 2, axis=-1))


def _frame_mean(values, sample_weight):
    """Weighted mean over the frames where ``values`` is known."""
    ok = np.isfinite(values)
    if sample_weight is not None:
        w = np.asarray(sample_weight, dtype=np.float64)
        if w.shape != values.shape:
            raise ValueError(f"sample_weight has shape {w.shape}; expected {values.shape}.")
        return float(np.average(values[ok], weights=w[ok]))
    return float(np.mean(values[ok]))


def _weighted_mean(values, sample_weight):
    if sample_weight is None:
        return float(np.mean(values))
    w = np.asarray(sample_weight, dtype=np.float64)
    if w.shape != values.shape:
        raise ValueError(f"sample_weight has shape {w.shape}; expected {values.shape}.")
    return float(np.average(values, weights=w))


@fill_doc
@validate_args(_PAIR_RULES)
def per_joint_error(y_true, y_pred, *, skeleton="kinect20"):
    """Euclidean error of every joint in every frame.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_frames, 3 J) or (n_frames, J, 3)
    %(skeleton)s

    Returns
    -------
    errors : ndarray of shape (n_frames, J)
        :math:`\\|z_j - x_j\\|_2` in metres; NaN where ``y_true`` is unknown.
    """
    return _scored(y_true, y_pred, skeleton)


@fill_doc
@validate_args(_PAIR_RULES)
def sum_joint_errors(y_true, y_pred, *, skeleton="kinect20"):
    """Per-frame sum of joint errors, sJE (paper Sec. 4.1.1).

    :math:`\\varepsilon = \\sum_j \\|z_j - x_j\\|_2`.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_frames, 3 J) or (n_frames, J, 3)
    %(skeleton)s

    Returns
    -------
    sje : ndarray of shape (n_frames,)
        Over the joints with ground truth; NaN for a frame without any.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.metrics import sum_joint_errors
    >>> gt = np.ones((1, 60)); ct = gt.copy(); ct[0, 0] += 0.3
    >>> sum_joint_errors(gt, ct)
    array([0.3])
    """
    errors = _scored(y_true, y_pred, skeleton)
    known = np.isfinite(errors)
    return np.where(known.any(axis=1), np.where(known, errors, 0.0).sum(axis=1), np.nan)


@fill_doc
@validate_args({**_WEIGHTED_RULES, "return_count": ["boolean"]})
def mean_sum_joint_error(y_true, y_pred, *, sample_weight=None, skeleton="kinect20", return_count=False):
    """Mean sJE over frames, msJE (paper Sec. 4.1.1), in metres.

    Joints without ground truth (NaN in ``y_true``) are left out of each
    frame's sum, frames without any are left out of the mean: compare msJE
    values only over the same joints.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_frames, 3 J) or (n_frames, J, 3)
    sample_weight : array-like of shape (n_frames,), default=None
    %(skeleton)s
    return_count : bool, default=False
        Also return the number of joint positions scored.

    Returns
    -------
    msje : float
    n_scored : int
        Only with ``return_count=True``.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.metrics import mean_sum_joint_error
    >>> gt = np.zeros((2, 60)); gt[:, 3:6] = np.nan     # joint 1 has no ground truth
    >>> pred = np.full((2, 60), 0.01)
    >>> msje, n = mean_sum_joint_error(gt, pred, return_count=True)
    >>> round(msje, 4), n                                 # 19 joints x 0.0173 m, 2 x 19 scored
    (0.3291, 38)
    """
    errors = _scored(y_true, y_pred, skeleton)
    known = np.isfinite(errors)
    sje = np.where(known.any(axis=1), np.where(known, errors, 0.0).sum(axis=1), np.nan)
    value = _frame_mean(sje, sample_weight)
    return (value, int(known.sum())) if return_count else value


@fill_doc
@validate_args({**_WEIGHTED_RULES, "return_count": ["boolean"]})
def mean_per_joint_position_error(y_true, y_pred, *, sample_weight=None, skeleton="kinect20", return_count=False):
    """Mean Euclidean error over all joints and frames (MPJPE), in metres.

    Equals msJE divided by the number of joints. Joints without ground truth
    (NaN in ``y_true``) are skipped: the mean is over the known joints, each
    frame weighted by ``sample_weight``.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_frames, 3 J) or (n_frames, J, 3)
    sample_weight : array-like of shape (n_frames,), default=None
    %(skeleton)s
    return_count : bool, default=False
        Also return the number of joint positions scored.

    Returns
    -------
    mpjpe : float
    n_scored : int
        Only with ``return_count=True``.
    """
    errors = _scored(y_true, y_pred, skeleton)
    known = np.isfinite(errors)
    w = np.ones(len(errors)) if sample_weight is None else np.asarray(sample_weight, dtype=np.float64)
    if w.shape != (len(errors),):
        raise ValueError(f"sample_weight has shape {w.shape}; expected ({len(errors)},).")
    weights = known * w[:, None]
    value = float(np.sum(np.where(known, errors, 0.0) * weights) / np.sum(weights))
    return (value, int(known.sum())) if return_count else value


@validate_args({"y_true": ["array-like"], "y_pred": ["array-like"], "sample_weight": ["array-like", None]})
def tag_rms_error(y_true, y_pred, *, sample_weight=None):
    """Root-mean-square tag error (paper Sec. 4.2.1).

    :math:`\\sqrt{\\sum_i (\\hat\\Upsilon_i - \\Upsilon_i)^2 / m}`.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_frames,)
    sample_weight : array-like of shape (n_frames,), default=None

    Returns
    -------
    rms : float

    Examples
    --------
    >>> from skpose.metrics import tag_rms_error
    >>> tag_rms_error([0.0, 0.5, 1.0], [0.1, 0.5, 0.9])
    0.0816...
    """
    a = np.asarray(y_true, dtype=np.float64).ravel()
    b = np.asarray(y_pred, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"y_true has {a.size} tags but y_pred has {b.size}.")
    if a.size == 0:
        raise ValueError("Found empty input: at least one tag is needed.")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("Tags must not contain NaN or infinite values.")
    return float(np.sqrt(_weighted_mean((a - b) ** 2, sample_weight)))


@fill_doc
@validate_args({"X": ["array-like"], "groups": ["array-like", None], "skeleton": SKELETON, "average": ["boolean"]})
def bone_length_cv(X, groups=None, *, skeleton="kinect20", average=True):
    """Coefficient of variation of bone lengths within each sequence.

    A real body's bones keep their length; a tracker's estimates do not. For
    each sequence and bone this is ``std(length) / mean(length)`` over frames.

    Parameters
    ----------
    X : array-like of shape (n_frames, 3 J), (n_frames, 4 J) or (n_frames, J, 3)
    groups : array-like of shape (n_frames,), default=None
        Sequence id of each row; ``None`` means one sequence.
    %(skeleton)s
    average : bool, default=True
        Return the mean over bones and sequences instead of the full table.

    Returns
    -------
    cv : float or ndarray of shape (n_sequences, J - 1)

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose.metrics import bone_length_cv
    >>> frames = np.stack([KINECT20.template, 1.1 * KINECT20.template])
    >>> round(bone_length_cv(frames), 4)
    0.0476
    """
    sk = get_skeleton(skeleton)
    pos = check_positions(X, sk, name="X")
    if pos.shape[0] == 0:
        raise ValueError("Found empty input: at least one frame is needed.")
    g = check_groups(groups, pos.shape[0])
    lengths = np.linalg.norm(pos[:, sk.bones] - pos[:, sk.parent_index[sk.bones]], axis=-1)
    table = []
    for rows in sequence_indices(g):
        seq = lengths[rows]
        mean = seq.mean(axis=0)
        table.append(np.divide(seq.std(axis=0), mean, out=np.zeros_like(mean), where=mean > 0))
    table = np.array(table)
    return float(table.mean()) if average else table


msje_scorer = make_scorer(mean_sum_joint_error, greater_is_better=False)
mpjpe_scorer = make_scorer(mean_per_joint_position_error, greater_is_better=False)
tag_rms_scorer = make_scorer(tag_rms_error, greater_is_better=False)
