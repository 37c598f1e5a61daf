"""Missing joints: what every skeleton estimator does with NaN coordinates.

A tracker may drop joints (NaN coordinates, or exactly (0, 0, 0), which
``_validation.mark_untracked_joints`` turns into NaN first). Every skpose
skeleton estimator treats such a joint as *inferred* (confidence 0, when the
row has confidence columns) and imputes its position before anything else:
the joint is placed at its parent plus the template bone, scaled by the
frame's scale and turned by the frame's yaw (the facing direction from the
hips or shoulders, the skeleton's ``mirror_pairs``), so the imputed joint
sits where the template pose would put it. Joints are imputed
in topological order, so a missing parent is imputed first; a missing root is
placed from its first present child. A frame with no joint left, or with
NaN in a confidence column, is an error: there is nothing to correct.
"""

from __future__ import annotations

import numpy as np

from ._skeleton import get_skeleton

__all__ = ["impute_missing_joints"]


def _nan_scale(positions, sk):
    """lambda(ST) over the stable bones whose both ends are present (plain mean; 1 if none)."""
    stable = sk.stable_indices
    vec = positions[:, stable] - positions[:, sk.parent_index[stable]]
    ratio = np.sqrt(np.sum(vec * vec, axis=-1)) / sk.template_bone_lengths[stable - 1]
    ok = np.isfinite(ratio)
    n_ok = ok.sum(axis=1)
    mean = np.where(ok, ratio, 0.0).sum(axis=1) / np.maximum(n_ok, 1)
    return np.where(n_ok > 0, mean, 1.0)


def _yaw(positions, sk):
    """Rotation about y taking the template's left-right axis to the frame's, per frame.

    The axis comes from the first of the skeleton's mirror pairs (hips, then
    shoulders or clavicles; :attr:`Skeleton.mirror_pairs`) whose both joints
    are present; a frame without one keeps the template's facing.
    """
    n = positions.shape[0]
    c, s = np.ones(n), np.zeros(n)
    done = np.zeros(n, dtype=bool)
    for l, r in sk.mirror_pairs:
        v = positions[:, r] - positions[:, l]
        t = sk.template[r] - sk.template[l]
        with np.errstate(invalid="ignore"):
            ok = ~done & np.isfinite(v).all(axis=1) & (np.hypot(v[:, 0], v[:, 2]) > 0)
        angle = np.arctan2(v[:, 2], v[:, 0]) - np.arctan2(t[2], t[0])
        # rotation about +y by -angle maps x toward z as the frame's axis does
        c = np.where(ok, np.cos(angle), c)
        s = np.where(ok, -np.sin(angle), s)
        done |= ok
        if done.all():
            break
    R = np.zeros((n, 3, 3))
    R[:, 0, 0], R[:, 0, 2], R[:, 1, 1], R[:, 2, 0], R[:, 2, 2] = c, s, 1.0, -s, c
    return R


def impute_missing_joints(X, skeleton, n_position_blocks=1):
    """Return ``X`` with NaN joints imputed and flagged, or ``X`` itself if none.

    Parameters
    ----------
    X : ndarray of shape (n, n_columns)
        Validated float rows (NaN allowed, inf not).
    skeleton : str or Skeleton
        The joint layout (resolved by :func:`~skpose.get_skeleton`).
    n_position_blocks : int, default=1
        How many leading skeletons (``3 J`` columns each, the first followed by
        ``J`` confidences when present) the row holds; reference skeletons are
        imputed too.

    Returns
    -------
    X : ndarray
        A copy when anything was imputed.
    """
    if not np.isnan(X).any():
        return X
    sk = get_skeleton(skeleton)
    J, p = sk.n_joints, sk.n_position_columns
    has_conf = (X.shape[1] - p * n_position_blocks) == J
    X = X.copy()
    if has_conf and np.isnan(X[:, p : p + J]).any():
        row = int(np.flatnonzero(np.isnan(X[:, p : p + J]).any(axis=1))[0])
        raise ValueError(f"X has NaN confidences (row {row}); only joint coordinates may be missing.")
    starts = [0] + [p + (J if has_conf else 0) + k * p for k in range(n_position_blocks - 1)]
    for block, start in enumerate(starts):
        pos = X[:, start : start + p].reshape(-1, J, 3)
        missing = np.isnan(pos).any(axis=2)
        if not missing.any():
            continue
        empty = np.flatnonzero(missing.all(axis=1))
        if empty.size:
            raise ValueError(
                f"{empty.size} row(s) of X have every joint missing (NaN, or at (0, 0, 0) as trackers "
                f"mark untracked joints), e.g. row {empty[0]}; these are lost frames with nothing to "
                "correct: drop them before predicting (a reader's `tracked` is False for them)."
            )
        pos[missing] = np.nan  # a joint is missing as a whole
        lam = _nan_scale(pos, sk)[:, None]
        R = _yaw(pos, sk)
        bone = sk.template - sk.template[np.maximum(sk.parent_index, 0)]
        root_missing = np.flatnonzero(missing[:, 0])
        for i in root_missing:
            child = next(j for j in range(1, J) if not missing[i, j])
            # walk up from the present joint to the root along template bones
            offset, j = np.zeros(3), child
            while j != 0:
                offset += bone[j]
                j = sk.parents[j]
            pos[i, 0] = pos[i, child] - lam[i, 0] * (R[i] @ offset)
        for j in range(1, J):
            rows = np.flatnonzero(missing[:, j])
            if rows.size:
                turned = np.einsum("nab,b->na", R[rows], bone[j])
                pos[rows, j] = pos[rows, sk.parents[j]] + lam[rows] * turned
        X[:, start : start + p] = pos.reshape(-1, p)
        if has_conf and block == 0:
            X[:, p : p + J][missing] = 0.0
    return X
