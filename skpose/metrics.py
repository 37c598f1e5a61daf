"""Error metrics of the paper (Sec. 4.1.1 and 4.2.1) and scikit-learn scorers for them.

All skeleton metrics take ``(n_frames, 3 J)`` rows (extra confidence columns
of a ``4 J`` row are ignored) or ``(n_frames, J, 3)`` arrays, in metres.
A joint that is NaN in ``y_true`` has no ground truth (a marker system that
gives only some joints, see :func:`skpose.datasets.pair_recordings`) and is
skipped; ``return_count=True`` also returns how many joint positions were scored.

The motion metrics (:func:`acceleration_error`, :func:`jitter`,
:func:`lag_frames`) take skeletons or tags (``(n_frames,)``) and a ``groups``
array: finite differences are taken within each sequence, never across the
boundary between two sequences. Their scorers (``*_scorer``) pass ``groups``
to ``predict`` as well, when it is routed (``sklearn.set_config(
enable_metadata_routing=True)``).
"""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.metrics import make_scorer
from sklearn.utils._param_validation import Interval
from sklearn.utils.metadata_routing import MetadataRequest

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
    "acceleration_error",
    "jitter",
    "lag_frames",
    "msje_scorer",
    "mpjpe_scorer",
    "tag_rms_scorer",
    "acceleration_error_scorer",
    "jitter_scorer",
    "lag_scorer",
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


def _motion(values, skeleton, name, allow_nan=False):
    """Skeleton rows/arrays as (n, J, 3) positions, tags (n,) or (n, 1) as (n, 1, 1).

    ``allow_nan``: ground truth with gaps (NaN joints are skipped by the caller).
    """
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 1 or (arr.ndim == 2 and arr.shape[1] == 1):
        arr = arr.reshape(-1, 1, 1)
    else:
        arr = check_positions(arr, skeleton, name=name)
    if arr.shape[0] == 0:
        raise ValueError(f"Found empty {name}: at least one frame is needed.")
    if np.any(np.isinf(arr)) or (not allow_nan and np.any(np.isnan(arr))):
        raise ValueError(f"{name} must not contain NaN or infinite values.")
    return arr


def _motion_pair(y_true, y_pred, skeleton):
    a, b = _motion(y_true, skeleton, "y_true", allow_nan=True), _motion(y_pred, skeleton, "y_pred")
    if a.shape != b.shape:
        raise ValueError(f"y_true has shape {a.shape} but y_pred has {b.shape} (frames, joints, axes).")
    if not np.any(np.isfinite(a)):
        raise ValueError("y_true has no known joint (all NaN): there is nothing to compare with.")
    return a, b


def _sequences(groups, n, order, what):
    """Rows of each sequence long enough for differences of ``order``; raises if there is none."""
    seqs = [rows for rows in sequence_indices(check_groups(groups, n)) if rows.size > order]
    if not seqs:
        raise ValueError(f"{what} needs a sequence of at least {order + 1} frames; the longest is shorter.")
    return seqs


def _difference_norms(arr, seqs, order):
    """``||Δ^order a||`` of every joint, within each sequence, pooled: (frames, J)."""
    return np.concatenate([np.linalg.norm(np.diff(arr[rows], n=order, axis=0), axis=-1) for rows in seqs])


_MOTION_RULES = {"groups": ["array-like", None], "skeleton": SKELETON}


@fill_doc
@validate_args({**_PAIR_RULES, **_MOTION_RULES})
def acceleration_error(y_true, y_pred, *, groups=None, skeleton="kinect20"):
    """Mean acceleration error: :math:`\\|\\Delta^2 \\hat y - \\Delta^2 y\\|` per joint and frame.

    The usual smoothness error of pose estimation papers, in units per
    frame squared (metres for skeletons): second differences of the output
    against those of the ground truth, within each sequence.

    Parameters
    ----------
    %(motion_pair)s
    groups : array-like of shape (n_frames,), default=None
        Sequence id of each row (rows of a sequence in time order); ``None``
        means one sequence. Sequences of fewer than 3 frames are skipped.
    %(skeleton)s

    Returns
    -------
    error : float

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.metrics import acceleration_error
    >>> t = np.arange(10.0)
    >>> acceleration_error(t**2, 0.5 * t**2)  # second differences 2 and 1
    1.0
    """
    a, b = _motion_pair(y_true, y_pred, skeleton)
    seqs = _sequences(groups, a.shape[0], 2, "acceleration_error")
    norms = _difference_norms(b - a, seqs, 2)
    if not np.any(np.isfinite(norms)):
        raise ValueError("acceleration_error: no joint is known in 3 consecutive frames of y_true.")
    return float(np.nanmean(norms))  # joints without ground truth (NaN) are skipped


@fill_doc
@validate_args({"y_pred": ["array-like"], **_MOTION_RULES})
def jitter(y_pred, *, groups=None, skeleton="kinect20"):
    """Mean jerk of the output, :math:`\\|\\Delta^3 \\hat y\\|` per joint and frame.

    Needs no ground truth: it measures how much an output shakes (its third
    differences, within each sequence; units per frame cubed).

    Parameters
    ----------
    y_pred : array-like of shape (n_frames,), (n_frames, 3 J) or (n_frames, J, 3)
    groups : array-like of shape (n_frames,), default=None
        Sequence id of each row; sequences of fewer than 4 frames are skipped.
    %(skeleton)s

    Returns
    -------
    jitter : float

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.metrics import jitter
    >>> t = np.arange(10.0)
    >>> jitter(t**3)  # third differences of t^3 are 6
    6.0
    """
    b = _motion(y_pred, skeleton, "y_pred")
    seqs = _sequences(groups, b.shape[0], 3, "jitter")
    return float(np.mean(_difference_norms(b, seqs, 3)))


@fill_doc
@validate_args(
    {**_PAIR_RULES, **_MOTION_RULES, "max_lag": [Interval(Integral, 1, None, closed="left")]}
)
def lag_frames(y_true, y_pred, *, groups=None, skeleton="kinect20", max_lag=10):
    """Time shift, in frames, that best aligns the output's motion with the ground truth's.

    For every whole shift :math:`s` in ``[-max_lag, max_lag]`` the velocities
    are compared, :math:`E(s) = \\operatorname{mean}_t \\|\\Delta \\hat y_t -
    \\Delta y_{t-s}\\|^2` over the frames where both exist (within each
    sequence, all joints); the best shift is refined to a fraction of a frame
    by the vertex of the parabola through it and its two neighbours.
    Velocities make the measure blind to a constant offset. Positive: the
    output trails the ground truth (``y_pred[t] ~ y_true[t - lag]``).

    Parameters
    ----------
    %(motion_pair)s
    groups : array-like of shape (n_frames,), default=None
        Sequence id of each row; ``None`` means one sequence.
    %(skeleton)s
    max_lag : int, default=10
        Largest shift searched, either way; a result of ``±max_lag`` means the
        search hit its edge.

    Returns
    -------
    lag : float

    Examples
    --------
    >>> import numpy as np
    >>> from skpose.metrics import lag_frames
    >>> t = np.arange(200.0)
    >>> round(lag_frames(np.sin(t / 8), np.sin((t - 2.5) / 8)), 3)
    2.5
    """
    a, b = _motion_pair(y_true, y_pred, skeleton)
    seqs = _sequences(groups, a.shape[0], 2, "lag_frames")
    va = [np.diff(a[rows], axis=0) for rows in seqs]
    vb = [np.diff(b[rows], axis=0) for rows in seqs]
    if not any(np.any(np.nan_to_num(v) != 0) for v in va):
        raise ValueError("lag_frames: y_true does not move, so no time shift aligns anything.")
    shifts = np.arange(-max_lag, max_lag + 1)
    total = np.zeros(shifts.size)
    count = np.zeros(shifts.size)
    for u, v in zip(va, vb):
        m = u.shape[0]
        for k, s in enumerate(shifts):
            if abs(s) >= m:
                continue
            d = v[s:] - u[: m - s] if s >= 0 else v[: m + s] - u[-s:]
            # per known joint velocity: joints without ground truth (NaN) are skipped
            total[k] += np.nansum(d * d)
            count[k] += np.count_nonzero(np.isfinite(d[..., 0]))
    E = np.divide(total, count, out=np.full(shifts.size, np.inf), where=count > 0)
    k = int(np.argmin(E))
    lag = float(shifts[k])
    if 0 < k < shifts.size - 1 and np.isfinite(E[k - 1]) and np.isfinite(E[k + 1]):
        curve = E[k - 1] - 2.0 * E[k] + E[k + 1]
        if curve > 0:
            lag += 0.5 * (E[k - 1] - E[k + 1]) / curve
    return float(lag)


class _SequenceScorer:
    """A scorer that keeps sequences apart: ``groups`` goes to ``predict`` and to the metric.

    ``groups`` is requested for metadata routing, so inside ``GridSearchCV``
    (with routing on) each test sequence is predicted and scored on its own.
    """

    def __init__(self, metric, sign, needs_truth=True, transform=None):
        self._metric = metric
        self._sign = sign
        self._needs_truth = needs_truth
        self._transform = transform

    def __call__(self, estimator, X, y_true, groups=None):
        params = {} if groups is None else {"groups": groups}
        y_pred = estimator.predict(X, **params)
        skeleton = _estimator_skeleton(estimator)
        args = (y_true, y_pred) if self._needs_truth else (y_pred,)
        value = self._metric(*args, groups=groups, skeleton=skeleton)
        if self._transform is not None:
            value = self._transform(value)
        return self._sign * value

    def get_metadata_routing(self):
        """The scorer's metadata request: ``groups`` for ``score``.

        Returns
        -------
        request : MetadataRequest
        """
        request = MetadataRequest(owner=repr(self))
        request.score.add_request(param="groups", alias=True)
        return request

    def __repr__(self):
        return f"make_sequence_scorer({self._metric.__name__}, sign={self._sign})"


def _estimator_skeleton(estimator):
    """The skeleton a fitted model scores with (sequence models say it), else Kinect's 20 joints."""
    found = estimator._score_skeleton() if hasattr(estimator, "_score_skeleton") else None
    if found is None:
        found = getattr(estimator, "skeleton_", None)
    return "kinect20" if found is None else found


msje_scorer = make_scorer(mean_sum_joint_error, greater_is_better=False)
mpjpe_scorer = make_scorer(mean_per_joint_position_error, greater_is_better=False)
tag_rms_scorer = make_scorer(tag_rms_error, greater_is_better=False)
acceleration_error_scorer = _SequenceScorer(acceleration_error, -1)
jitter_scorer = _SequenceScorer(jitter, -1, needs_truth=False)
lag_scorer = _SequenceScorer(lag_frames, -1, transform=abs)
