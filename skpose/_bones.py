"""Bone lengths held fixed: a person's bones do not change length within a sequence.

Corrected (or tracked) skeletons are estimated joint by joint, so their bones
stretch and shrink from frame to frame, which no body does. :func:`project_to_lengths`
puts every bone of a frame at a given length: it walks the kinematic tree from
the root and places each joint at that length from its parent's new position,
toward the joint's own estimate (``method="tree"``), or first shares each
bone's length change between its two ends (``method="balanced"``), so that
a change near the root does not carry every joint below it along. :class:`RunningLengths`
estimates a person's lengths causally, as the running mean of the lengths
seen so far in the sequence, so a live stream can use it; :class:`TrackerLengths`
averages the tracker's own lengths instead (steady from the first frame) and
rescales them by ratios learned from training pairs (:func:`length_ratios`).

All per-frame arithmetic reduces rows of contiguous arrays (:mod:`skpose._reduce`),
so a frame gets the same bits alone (streaming) as in a batch.
"""

from __future__ import annotations

import numpy as np

from ._offset import known_mean
from ._reduce import row_sum
from ._skeleton import get_skeleton

__all__ = ["bone_lengths", "project_to_lengths", "RunningLengths", "TrackerLengths", "length_ratios", "length_keeper"]

# Bones shorter than this carry no direction (coincident joints, float noise).
_TINY = np.finfo(np.float64).tiny / np.finfo(np.float64).eps


def _bone_vectors(positions, sk):
    return positions[:, sk.bones] - positions[:, sk.parent_index[sk.bones]]


def bone_lengths(positions, skeleton):
    """Length of every bone (joint ``bones[k]`` to its parent) in every frame.

    Parameters
    ----------
    positions : ndarray of shape (n, J, 3)
    skeleton : str or Skeleton

    Returns
    -------
    lengths : ndarray of shape (n, J - 1)
    """
    sk = get_skeleton(skeleton)
    vec = _bone_vectors(positions, sk)
    return np.sqrt(row_sum(vec * vec))


def project_to_lengths(positions, lengths, skeleton, method="tree", n_iter=20):
    """Each frame with its bones set to ``lengths``.

    ``method="tree"`` walks the tree from the root: each joint is placed at
    its parent's new position plus the target length along the direction from
    there to the joint's own estimate, so a joint moves only as much as its
    bone's length change and its parent's move require; the root stays, and
    every change is carried down to the joints below it.
    ``method="balanced"`` first runs ``n_iter`` sweeps over the bones that
    move both ends of each bone by half its length error, along the bone
    (position-based dynamics: the frame keeps its place, no end is favoured),
    then the tree walk makes the lengths exact (it then moves joints only by
    what the sweeps left). On corrected skeletons whose errors are spread over
    all joints, balanced moves them less far from where they should be
    (``docs/results.rst``, "Per-subject calibration").

    Parameters
    ----------
    positions : ndarray of shape (n, J, 3)
    lengths : ndarray of shape (n, J - 1) or (J - 1,)
        Target length of bone ``k`` (joint ``skeleton.bones[k]`` to its parent).
    skeleton : str or Skeleton
    method : {"tree", "balanced"}, default="tree"
    n_iter : int, default=20
        Sweeps of ``"balanced"``.

    Returns
    -------
    projected : ndarray of shape (n, J, 3)
        A joint on its parent's new position takes the template's direction.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose._bones import bone_lengths, project_to_lengths
    >>> rng = np.random.default_rng(0)
    >>> noisy = KINECT20.template + 0.02 * rng.standard_normal((3, 20, 3))
    >>> fixed = project_to_lengths(noisy, KINECT20.template_bone_lengths, KINECT20)
    >>> bool(np.allclose(bone_lengths(fixed, KINECT20), KINECT20.template_bone_lengths))
    True
    >>> balanced = project_to_lengths(noisy, KINECT20.template_bone_lengths, KINECT20, method="balanced")
    >>> bool(np.allclose(bone_lengths(balanced, KINECT20), KINECT20.template_bone_lengths))
    True
    """
    sk = get_skeleton(skeleton)
    pos = np.asarray(positions, dtype=np.float64)
    target = np.broadcast_to(np.asarray(lengths, dtype=np.float64), (pos.shape[0], sk.n_bones))
    if method == "balanced":
        pos = _share_length_errors(pos, target, sk, n_iter)
    elif method != "tree":
        raise ValueError(f"method must be 'tree' or 'balanced', got {method!r}.")
    template = sk.template[sk.bones] - sk.template[sk.parent_index[sk.bones]]
    template = template / np.maximum(sk.template_bone_lengths, _TINY)[:, None]
    out = np.empty_like(pos)
    out[:, 0] = pos[:, 0]
    parents = sk.parent_index
    for k, j in enumerate(sk.bones):
        # From the parent's new place toward the joint's own estimate: the joint
        # moves no further than the length change (and its parent's move) asks.
        vec = pos[:, j] - out[:, parents[j]]
        norm = np.sqrt(row_sum(vec * vec))
        safe = norm > _TINY
        unit = np.where(safe[:, None], vec / np.where(safe, norm, 1.0)[:, None], template[k])
        out[:, j] = out[:, parents[j]] + target[:, k, None] * unit
    return out


def _share_length_errors(pos, target, sk, n_iter):
    """``n_iter`` sweeps moving both ends of every bone by half its length error (a copy of ``pos``)."""
    x = np.array(pos, dtype=np.float64)
    parents = sk.parent_index
    for _ in range(int(n_iter)):
        for k, j in enumerate(sk.bones):
            vec = x[:, j] - x[:, parents[j]]
            norm = np.sqrt(row_sum(vec * vec))
            # a bone with no direction is left to the tree walk (the template's direction)
            half = np.where(norm > _TINY, 0.5 * (norm - target[:, k]) / np.where(norm > _TINY, norm, 1.0), 0.0)
            step = half[:, None] * vec
            x[:, j] -= step
            x[:, parents[j]] += step
    return x


class RunningLengths:
    """Causal estimate of a person's bone lengths: the running mean over the sequence so far.

    The state of a sequence is the sum of the lengths seen and their count
    (arrays with one row per sequence), so several sequences advance in
    lockstep and a stream carries the same state as a batch.

    Parameters
    ----------
    skeleton : str or Skeleton

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose._bones import RunningLengths, bone_lengths
    >>> keep = RunningLengths(KINECT20)
    >>> frames = KINECT20.template[None] * np.array([1.0, 1.2, 0.8])[:, None, None]
    >>> out, state = keep.start(frames[:1])
    >>> for t in (1, 2):
    ...     out, state = keep.next(frames[t:t + 1], state)
    >>> bool(np.allclose(bone_lengths(out, KINECT20), KINECT20.template_bone_lengths))
    True
    """

    def __init__(self, skeleton):
        self.skeleton = get_skeleton(skeleton)

    def start(self, positions):
        """The first frames of sequences, ``(n, J, 3)``: returns ``(projected, state)``."""
        lengths = bone_lengths(positions, self.skeleton)
        return self._project(positions, lengths, np.ones((len(positions), 1)))

    def next(self, positions, state):
        """Later frames, given the ``state`` left by the previous ones."""
        total, count = state
        lengths = bone_lengths(positions, self.skeleton)
        return self._project(positions, total + lengths, count + 1.0)

    def _project(self, positions, total, count):
        return project_to_lengths(positions, total / count, self.skeleton), (total, count)

    #: whether ``update`` needs the input's bone lengths of the frame (``observed``)
    needs_input = False

    def update(self, rows, state=None, observed=None):
        """Flat skeleton rows ``(n, 3 J)`` of one frame per sequence -> ``(rows, state)``.

        ``state=None`` starts the sequences; the state is a tuple of arrays
        with one row per sequence, as :mod:`skpose._causal` carries it.
        ``observed`` (the input's bone lengths) is unused here.
        """
        positions = rows.reshape(len(rows), self.skeleton.n_joints, 3)
        out, state = self.start(positions) if state is None else self.next(positions, state)
        return out.reshape(rows.shape), state

    def project_sequence(self, rows, observed=None):
        """A whole sequence's flat rows onto its mean bone lengths (for offline use)."""
        positions = rows.reshape(len(rows), self.skeleton.n_joints, 3)
        mean = bone_lengths(positions, self.skeleton).mean(axis=0)
        return project_to_lengths(positions, mean, self.skeleton).reshape(rows.shape)


def length_ratios(tracked, truth, skeleton):
    """Per bone, the median true length over the median tracked length, from paired frames.

    A tracker places joints where a body's joint centres are not (the MSR
    tracker's hip centre sits behind the hips, the SDK's hips are narrow), so
    its bone lengths are steady but off by a factor of their own. Bones with
    no finite pair (or a zero tracked median) get 1.

    Parameters
    ----------
    tracked, truth : ndarray of shape (n, J, 3)
        The tracker's and the ground truth's joints, frame for frame; NaN for
        unknown joints.
    skeleton : str or Skeleton

    Returns
    -------
    ratios : ndarray of shape (J - 1,)
    """
    sk = get_skeleton(skeleton)
    a, b = bone_lengths(tracked, sk), bone_lengths(truth, sk)
    both = np.isfinite(a) & np.isfinite(b)
    ratios = np.ones(sk.n_bones)
    for k in np.flatnonzero(both.any(axis=0)):
        low = np.median(a[both[:, k], k])
        if low > _TINY:
            ratios[k] = np.median(b[both[:, k], k]) / low
    return ratios


class TrackerLengths(RunningLengths):
    """Causal estimate of a person's bone lengths from the tracker's own: their running mean, rescaled.

    A real tracker holds each bone nearly fixed (bone-length CV 0.01-0.03 on
    the MSR and UTKinect files) but at lengths of its own; the corrected
    skeleton's bones vary far more, so the running mean of the corrected
    lengths (:class:`RunningLengths`) still drifts through a take. Here the
    running mean is of the *input's* lengths, each bone times ``ratios``
    (:func:`length_ratios` of the training pairs). Lengths unknown in a frame
    (NaN joints) are left out of the mean; a bone not yet seen keeps the
    corrected frame's own length.

    Parameters
    ----------
    skeleton : str or Skeleton
    ratios : array-like of shape (J - 1,)

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose._bones import TrackerLengths, bone_lengths
    >>> keep = TrackerLengths(KINECT20, np.full(19, 2.0))
    >>> corrected = KINECT20.template[None].reshape(1, -1) * 1.3
    >>> out, state = keep.update(corrected, None, observed=KINECT20.template_bone_lengths[None])
    >>> bool(np.allclose(bone_lengths(out.reshape(1, 20, 3), KINECT20), 2 * KINECT20.template_bone_lengths))
    True
    """

    needs_input = True

    def __init__(self, skeleton, ratios):
        super().__init__(skeleton)
        self.ratios = np.asarray(ratios, dtype=np.float64)

    def update(self, rows, state=None, observed=None):
        positions = rows.reshape(len(rows), self.skeleton.n_joints, 3)
        seen = np.isfinite(observed)
        value = np.where(seen, observed, 0.0)
        total, count = (value, seen.astype(np.float64)) if state is None else (state[0] + value, state[1] + seen)
        mean = total / np.maximum(count, 1.0)
        target = np.where(count > 0, mean * self.ratios, bone_lengths(positions, self.skeleton))
        return project_to_lengths(positions, target, self.skeleton).reshape(rows.shape), (total, count)

    def project_sequence(self, rows, observed=None):
        """A whole sequence's flat rows onto its mean input lengths, rescaled (for offline use)."""
        positions = rows.reshape(len(rows), self.skeleton.n_joints, 3)
        own = bone_lengths(positions, self.skeleton).mean(axis=0)
        target = np.where(np.isfinite(observed).any(axis=0), known_mean(observed) * self.ratios, own)
        return project_to_lengths(positions, target, self.skeleton).reshape(rows.shape)


def length_keeper(option, n_outputs, skeleton, ratios=None):
    """The length keeper for ``bone_lengths=option`` of a model with ``n_outputs`` outputs.

    ``"free"`` gives None (outputs untouched); ``"sequence"`` a
    :class:`RunningLengths`, ``"tracker"`` a :class:`TrackerLengths` with
    ``ratios``. Both need skeleton rows (``3 J`` outputs) and raise a
    ValueError otherwise.
    """
    if option == "free":
        return None
    sk = get_skeleton(skeleton)
    if n_outputs != sk.n_position_columns:
        raise ValueError(
            f"bone_lengths={option!r} needs skeleton outputs ({sk.n_position_columns} columns for "
            f"{sk.name!r}), got {n_outputs}; use bone_lengths='free' for tags and other targets."
        )
    return RunningLengths(sk) if option == "sequence" else TrackerLengths(sk, ratios)
