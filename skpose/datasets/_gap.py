"""How far generated tracker output is from a real tracker's: the gap report.

A model trained on generated skeletons can only be trusted on real ones if
the real frames look like generated frames to it: in the normalised
coordinates H(ST) the model sees (bone directions, Shen et al. 2012,
Sec. 3.2), every real frame should have a generated frame nearby, about as
near as a new generated performer's frames are to the rest. Besides that
nearest-neighbour test the report puts the tracker's own habits side by side:
where it puts the trunk joints, how long its bones are and how steady, and
how much its joints jitter from frame to frame.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch

from .._normalizer import bone_directions
from .._params import SKELETON, validate_args
from .._skeleton import KINECT20, get_skeleton
from .._validation import check_groups, check_positions, sequence_indices

__all__ = ["tracker_gap", "tracker_geometry"]

# Rows of the query block in the brute-force neighbour search (memory ~ rows x reference rows).
_CHUNK = 1024


def _directions(X, skeleton, name):
    pos = check_positions(X, skeleton, name=name)
    if pos.shape[0] == 0:
        raise ValueError(f"{name} is empty: at least one frame is needed.")
    if not np.all(np.isfinite(pos)):
        raise ValueError(f"{name} contains NaN or infinite joint positions.")
    return pos, bone_directions(pos, skeleton)


def nearest_frames(queries, references, query_groups=None, reference_groups=None):
    """Nearest reference row of every query row (Euclidean), optionally from another group.

    Brute force in blocks, exact. With groups, a query never takes a
    reference of its own group.

    Returns
    -------
    distance : ndarray of shape (n_queries,)
    index : ndarray of shape (n_queries,)
    """
    Q = np.asarray(queries, dtype=np.float64)
    R = np.asarray(references, dtype=np.float64)
    r2 = np.sum(R * R, axis=1)
    dist = np.empty(len(Q))
    index = np.empty(len(Q), dtype=np.intp)
    for start in range(0, len(Q), _CHUNK):
        q = Q[start : start + _CHUNK]
        d2 = np.sum(q * q, axis=1)[:, None] + r2[None, :] - 2.0 * q @ R.T
        if query_groups is not None:
            d2[query_groups[start : start + _CHUNK, None] == reference_groups[None, :]] = np.inf
        k = np.argmin(d2, axis=1)
        index[start : start + _CHUNK] = k
        dist[start : start + _CHUNK] = np.sqrt(np.maximum(d2[np.arange(len(q)), k], 0.0))
    if not np.all(np.isfinite(dist)):
        raise ValueError("A single group: no frame of another group to compare with.")
    return dist, index


def _lengths(pos, sk):
    vec = pos[:, sk.bones] - pos[:, sk.parent_index[sk.bones]]
    return np.linalg.norm(vec, axis=-1)


def _cv(lengths, groups):
    table = []
    for rows in sequence_indices(groups):
        seq = lengths[rows]
        mean = seq.mean(axis=0)
        table.append(np.divide(seq.std(axis=0), mean, out=np.zeros_like(mean), where=mean > 0))
    return np.mean(table, axis=0)


def _jitter(pos, groups):
    """Median size of the second difference of each joint over consecutive rows of a sequence."""
    parts = [np.diff(pos[rows], n=2, axis=0) for rows in sequence_indices(groups) if len(rows) > 2]
    if not parts:
        return np.full(pos.shape[1], np.nan)
    return np.median(np.linalg.norm(np.concatenate(parts), axis=-1), axis=0)


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


#: The measures of :func:`tracker_geometry`, in metres.
GEOMETRY = (
    "hip width",
    "shoulder width",
    "hip centre above hips",
    "hip centre behind hips",
    "shoulder centre above shoulders",
    "shoulder centre behind shoulders",
)


@validate_args({"X": ["array-like"], "skeleton": SKELETON})
def tracker_geometry(X, *, skeleton="kinect20"):
    """Where a tracker puts its trunk joints: widths and the centre joints' placement.

    Medians over frames, in metres, in the body's own frame: *right* along
    the hip and shoulder lines, *up* from the mid-hip point to the
    mid-shoulder point, *behind* away from the chest. These are the
    measures that tell two trackers' joint definitions apart (the MSR
    Action3D tracker puts the hips 37 cm apart and the hip centre 11 cm
    behind them, the Kinect SDK v1 14 cm apart and 7 cm above them).

    Parameters
    ----------
    X : array-like of shape (n_frames, 60), (n_frames, 80) or (n_frames, 20, 3)
        Skeleton rows of a KINECT20-layout tracker.
    skeleton : str or Skeleton, default="kinect20"
        Must have the KINECT20 joint names.

    Returns
    -------
    geometry : dict
        :data:`GEOMETRY` name -> median value in metres.

    Examples
    --------
    >>> from skpose import KINECT20
    >>> from skpose.datasets import tracker_geometry
    >>> g = tracker_geometry(KINECT20.template[None])
    >>> round(g["hip width"], 3), round(g["hip centre above hips"], 3)
    (0.17, 0.06)
    """
    sk = get_skeleton(skeleton)
    P = check_positions(X, sk, name="X")
    if P.shape[0] == 0:
        raise ValueError("X is empty: at least one frame is needed.")
    try:
        J = {name: P[:, sk.index(name)] for name in KINECT20.joint_names}
    except ValueError as err:
        raise ValueError(f"tracker_geometry needs the KINECT20 joints: {err}") from None
    mid_hip = 0.5 * (J["HipLeft"] + J["HipRight"])
    mid_sh = 0.5 * (J["ShoulderLeft"] + J["ShoulderRight"])
    right = _unit(J["HipRight"] - J["HipLeft"] + J["ShoulderRight"] - J["ShoulderLeft"])
    up = mid_sh - mid_hip
    up = _unit(up - np.sum(up * right, axis=-1, keepdims=True) * right)
    back = np.cross(right, up)
    hc, sc = J["HipCenter"] - mid_hip, J["ShoulderCenter"] - mid_sh
    values = (
        np.linalg.norm(J["HipRight"] - J["HipLeft"], axis=-1),
        np.linalg.norm(J["ShoulderRight"] - J["ShoulderLeft"], axis=-1),
        np.sum(hc * up, axis=-1),
        np.sum(hc * back, axis=-1),
        np.sum(sc * up, axis=-1),
        np.sum(sc * back, axis=-1),
    )
    return {name: float(np.median(v)) for name, v in zip(GEOMETRY, values)}


@validate_args({
    "real_X": ["array-like"],
    "generated_X": ["array-like"],
    "generated_groups": ["array-like"],
    "generated_subjects": ["array-like", None],
    "real_groups": ["array-like", None],
    "skeleton": SKELETON,
})
def tracker_gap(
    real_X, generated_X, *, generated_groups, generated_subjects=None, real_groups=None, skeleton="kinect20"
):
    """Compare generated tracker output with a real tracker's: nearest neighbours, bones, jitter.

    Every frame is taken to the normalised coordinates a model sees, the
    unit bone directions of H(ST) (:func:`skpose.bone_directions`; the
    confidences are left out, because trackers report them differently).

    * **Nearest-neighbour ratio.** The median distance from a real frame to
      its nearest generated frame, over the median distance from a generated
      frame to its nearest generated frame *of another performer*
      (``generated_subjects``, e.g. ``make_swings(...).subject``): a real
      frame's neighbour is always another person, so a generated frame's
      must be too, or a performer's own near-identical takes would make the
      generated set look denser than it is to a newcomer. Without
      ``generated_subjects`` every sequence counts as its own performer,
      which is stricter (a smaller denominator, a larger ratio). A ratio of
      1 means real frames are as well covered as a new generated performer's.
    * **Direction gap per bone.** For each real frame and its nearest
      generated frame, the angle between their directions of one bone;
      the median over real frames, in degrees.
    * **Bone lengths** (mean over frames, metres) and their steadiness (the
      coefficient of variation within a sequence, averaged over
      sequences), real and generated side by side.
    * **Jitter**: the median size of each joint's second difference
      between consecutive rows of a sequence, metres. It depends on the
      frame rate, so compare data sampled at the same rate.
    * **Geometry**: :func:`tracker_geometry` of both.

    Parameters
    ----------
    real_X : array-like of shape (n_real, 60), (n_real, 80) or (n_real, 20, 3)
        Real tracker frames (drop frames the tracker lost, ``.tracked``).
    generated_X : array-like of shape (n_generated, 60), (n_generated, 80) or (n_generated, 20, 3)
        Generated tracker frames, e.g. ``make_swings(...).X``.
    generated_groups : array-like of shape (n_generated,)
        Sequence id of each generated row (rows of a sequence in time order).
    generated_subjects : array-like of shape (n_generated,), default=None
        Performer id of each generated row, at least two; ``None`` means
        ``generated_groups``.
    real_groups : array-like of shape (n_real,), default=None
        Sequence id of each real row; ``None`` means one sequence.
    skeleton : str or Skeleton, default="kinect20"

    Returns
    -------
    gap : :class:`~sklearn.utils.Bunch`
        ``bones`` (names of the joint each bone leads to) and ``joints``;
        ``angle_gap`` (n_bones,) degrees; ``nn_real``, ``nn_generated`` and
        ``nn_ratio``; ``nearest`` (n_real,) row of each real frame's nearest
        generated frame; ``length_real``, ``length_generated``, ``cv_real``,
        ``cv_generated`` (n_bones,); ``jitter_real``, ``jitter_generated``
        (n_joints,); ``geometry_real``, ``geometry_generated`` (dicts);
        ``n_real``, ``n_generated``.

    See Also
    --------
    tracker_geometry : The trunk-joint placement on its own.

    Examples
    --------
    >>> from skpose.datasets import make_swings, tracker_gap
    >>> a = make_swings(4, n_subjects=2, hold_before=0.3, hold_after=0.3, random_state=0)
    >>> b = make_swings(2, hold_before=0.3, hold_after=0.3, random_state=1)
    >>> gap = tracker_gap(b.X, a.X, generated_groups=a.groups, generated_subjects=a.subject,
    ...                   real_groups=b.groups)
    >>> gap.angle_gap.shape, gap.jitter_real.shape
    ((19,), (20,))
    >>> bool(gap.nn_ratio > 0)
    True
    """
    sk = get_skeleton(skeleton)
    real, d_real = _directions(real_X, sk, "real_X")
    gen, d_gen = _directions(generated_X, sk, "generated_X")
    g_gen = check_groups(generated_groups, gen.shape[0])
    who = g_gen if generated_subjects is None else check_groups(generated_subjects, gen.shape[0])
    g_real = check_groups(real_groups, real.shape[0])
    if np.unique(who).size < 2:
        raise ValueError(
            "The generated frames need at least two performers (generated_subjects, or sequences in "
            "generated_groups): a generated frame's nearest neighbour is taken from another one."
        )
    H_real = d_real.reshape(len(real), -1)
    H_gen = d_gen.reshape(len(gen), -1)
    nn_real, nearest = nearest_frames(H_real, H_gen)
    nn_gen, _ = nearest_frames(H_gen, H_gen, who, who)
    cos = np.clip(np.sum(d_real * d_gen[nearest], axis=-1), -1.0, 1.0)
    L_real, L_gen = _lengths(real, sk), _lengths(gen, sk)
    med_real, med_gen = float(np.median(nn_real)), float(np.median(nn_gen))
    return Bunch(
        bones=tuple(sk.joint_names[j] for j in sk.bones),
        joints=sk.joint_names,
        angle_gap=np.degrees(np.median(np.arccos(cos), axis=0)),
        nn_real=med_real,
        nn_generated=med_gen,
        nn_ratio=med_real / med_gen if med_gen > 0 else float("inf"),
        nearest=nearest,
        length_real=L_real.mean(axis=0),
        length_generated=L_gen.mean(axis=0),
        cv_real=_cv(L_real, g_real),
        cv_generated=_cv(L_gen, g_gen),
        jitter_real=_jitter(real, g_real),
        jitter_generated=_jitter(gen, g_gen),
        geometry_real=tracker_geometry(real, skeleton=sk),
        geometry_generated=tracker_geometry(gen, skeleton=sk),
        n_real=int(len(real)),
        n_generated=int(len(gen)),
    )
