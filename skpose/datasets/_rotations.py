"""Elementary rotation matrices, vectorised over frames.

The body frame is the template's: x toward the person's right, y up, z toward
their back (a person faces -z). The helpers take angles in degrees so the
keyframe tables can be read as a coach would describe a pose.
"""

from __future__ import annotations

import numpy as np

# Reflection through the body's sagittal plane: a left-side rotation is the
# right-side rotation seen in a mirror, M R M.
MIRROR = np.diag([-1.0, 1.0, 1.0])


def _axis_rotation(angle_deg, i, j):
    a = np.deg2rad(np.asarray(angle_deg, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle_deg):
    """Right-handed rotation about x; shape ``angle.shape + (3, 3)``."""
    return _axis_rotation(angle_deg, 1, 2)


def rot_y(angle_deg):
    """Right-handed rotation about y (vertical)."""
    return _axis_rotation(angle_deg, 2, 0)


def rot_z(angle_deg):
    """Right-handed rotation about z."""
    return _axis_rotation(angle_deg, 0, 1)


def mirrored(R):
    """The rotation ``R`` reflected through the sagittal plane (left side of the body)."""
    return MIRROR @ R @ MIRROR


def matmul(*mats):
    """Chain of frame-wise matrix products ``A @ B @ ...``."""
    out = mats[0]
    for m in mats[1:]:
        out = out @ m
    return out


def unit(v, axis=-1):
    """``v`` normalised along ``axis``; zero vectors stay zero."""
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-12)
