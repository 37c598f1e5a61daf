"""Robust rigid registration of two point sets (Kabsch with trimming).

Used to express motion capture in a tracker's sensor space. A tracker's
errors are not noise around the truth: whole joints sit a few centimetres off
(a knee placed on the skin, a hidden wrist), and a marker swap throws single
frames. Plain least squares lets either tilt the rotation; here points whose
residual is in the worst ``trim`` fraction, and whole joints whose typical
residual is far above the others', get no weight, and the fit is repeated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RigidFit", "kabsch", "robust_rigid_fit", "rotation_angle"]


@dataclass(frozen=True)
class RigidFit:
    """``dst ~ rotation @ src + translation``; per-point weights the fit ended with."""

    rotation: np.ndarray
    translation: np.ndarray
    weights: np.ndarray  # (n_frames, n_joints), 0 for trimmed points and NaN pairs
    residual: np.ndarray  # (n_frames, n_joints) distance after the fit, NaN where unknown


def _nanmedian(a, axis=None):
    """``np.nanmedian`` that gives NaN for an all-NaN slice without a warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(a, axis=axis)


def rotation_angle(R):
    """Angle of a rotation matrix, degrees."""
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))


def kabsch(src, dst, w, *, up=None, centre=True):
    """Weighted least-squares rotation and translation (Kabsch 1976) of point rows ``src`` onto ``dst``.

    ``up`` (a unit vector) restricts the rotation to turns about it.
    ``centre=False`` takes the points as already centred (no translation).
    """
    w = w / w.sum()
    cs = w @ src if centre else np.zeros(3)
    cd = w @ dst if centre else np.zeros(3)
    a, b = src - cs, dst - cd
    if up is None:
        H = (a * w[:, None]).T @ b
        U, _, Vt = np.linalg.svd(H)
        d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
        R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    else:
        # turn about ``up`` only: the best angle in the plane normal to it
        u = up / np.linalg.norm(up)
        ah, bh = a - np.outer(a @ u, u), b - np.outer(b @ u, u)
        s = np.sum(w * (np.cross(ah, bh) @ u))
        c = np.sum(w * np.sum(ah * bh, axis=1))
        theta = np.arctan2(s, c)
        K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        R = np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K
    return R, cd - R @ cs


def robust_rigid_fit(src, dst, *, weights=None, trim=0.2, joint_outlier=2.5, up=None, joint_bias=True, joint_weights=False, n_iter=8):
    """Rigid transform of ``src`` (n_frames, n_joints, 3) onto ``dst`` robust to outlier joints and frames.

    Parameters
    ----------
    src, dst : ndarray of shape (n_frames, n_joints, 3)
        Corresponding points, NaN where unknown.
    weights : ndarray of shape (n_frames, n_joints), default=None
        Prior weight of each point (a tracker's confidence: an inferred joint
        is often far off, in a way that depends on the pose).
    trim : float
        Fraction of the points with the largest residuals left out of each refit.
    joint_outlier : float
        A joint whose median residual exceeds this many times the median of
        all joints' medians is left out entirely (a systematically misplaced joint).
    up : ndarray of shape (3,), default=None
        Rotate about this axis only.
    joint_bias : bool
        Also fit the rotation to each joint's motion about its own mean, so a
        constant offset of a joint (the tracker's placement of a knee, say)
        cannot tilt it; the translation is then the median of the joints'
        mean offsets.
    joint_weights : bool
        Weight each joint by the inverse square of its typical residual.
    """
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    known = np.all(np.isfinite(src), axis=2) & np.all(np.isfinite(dst), axis=2)
    if known.sum() < 3:
        raise ValueError("Fewer than 3 corresponding points are known: no rigid fit is possible.")
    prior = known.astype(np.float64)
    if weights is not None:
        prior = prior * np.where(np.isfinite(weights), np.clip(weights, 0.0, None), 0.0)
        if prior.sum() < 3:
            prior = known.astype(np.float64)
    finite = known
    known = known & (prior > 0)
    w = prior.copy()
    s0, d0 = np.where(finite[..., None], src, 0.0), np.where(finite[..., None], dst, 0.0)
    R, t = np.eye(3), np.zeros(3)
    for it in range(n_iter):
        centred = joint_bias and it > 0
        R, t = _fit_once(s0, d0, w, up, centred)
        diff = d0 - (s0 @ R.T + t)
        if centred:
            # judge each point by its distance after its joint's constant offset is removed
            wj = np.maximum(w.sum(axis=0), 1e-12)
            diff = diff - np.einsum("fj,fjc->jc", w, diff) / wj[:, None]
        res = np.linalg.norm(diff, axis=2)
        res[~known] = np.nan
        w = prior.copy()
        if trim > 0:
            cut = np.nanquantile(res, 1.0 - trim)
            w[res > cut] = 0.0
        per_joint = _nanmedian(np.where(known, res, np.nan), axis=0)
        ok_joint = np.isfinite(per_joint)
        if joint_outlier and ok_joint.sum() > 3:
            typical = np.median(per_joint[ok_joint])
            bad = per_joint > joint_outlier * typical
            # never drop so many joints that the fit becomes degenerate
            if (ok_joint & ~bad).sum() >= 3:
                w[:, bad] = 0.0
        if joint_weights and ok_joint.any():
            # inverse-variance weight per joint: a joint the tracker places loosely counts less
            scale = np.where(ok_joint, per_joint, np.inf)
            w *= (np.median(per_joint[ok_joint]) / np.maximum(scale, 1e-6)) ** 2
        if w.sum() < 3:
            w = prior.copy()
    R, t = _fit_once(s0, d0, w, up, joint_bias)
    res = np.linalg.norm(d0 - (s0 @ R.T + t), axis=2)
    res[~finite] = np.nan
    return RigidFit(R, t, w, res)


def _fit_once(s0, d0, w, up, joint_bias):
    flat_w = w.ravel()
    if not joint_bias:
        return kabsch(s0.reshape(-1, 3), d0.reshape(-1, 3), flat_w, up=up)
    # rotation from each joint's motion about its own weighted mean
    wj = w.sum(axis=0)
    use = wj > 0
    ms = np.einsum("fj,fjc->jc", w, s0)[use] / wj[use, None]
    md = np.einsum("fj,fjc->jc", w, d0)[use] / wj[use, None]
    cs = s0[:, use] - ms
    cd = d0[:, use] - md
    R, _ = kabsch(cs.reshape(-1, 3), cd.reshape(-1, 3), w[:, use].ravel(), up=up, centre=False)
    t = np.median(md - ms @ R.T, axis=0)
    return R, t
