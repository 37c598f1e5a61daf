"""Self-occlusion of body joints seen from the sensor: the body as capsules around bones.

A joint is hidden when its line of sight from the sensor passes through a
body part that lies clearly in front of it. The trunk is three capsules (a
central one and one down each side, which give it its width), the head a
sphere, every limb segment a capsule; radii are for the 1.75 m template and
scale with the subject.
"""

from __future__ import annotations

import numpy as np

from .._skeleton import KINECT20

_J = {name: i for i, name in enumerate(KINECT20.joint_names)}


def _mix(**weights):
    w = np.zeros(KINECT20.n_joints)
    for name, value in weights.items():
        w[_J[name]] = value
    return w


def _capsules():
    caps = [
        (_mix(HipCenter=1), _mix(ShoulderCenter=1), 0.11),
        (_mix(Head=1), _mix(Head=1), 0.10),
        (_mix(ShoulderCenter=1), _mix(Head=1), 0.055),
    ]
    for side in ("Left", "Right"):
        caps += [
            (_mix(**{f"Shoulder{side}": 0.5, "ShoulderCenter": 0.5}), _mix(**{f"Hip{side}": 1}), 0.085),
            (_mix(ShoulderCenter=1), _mix(**{f"Shoulder{side}": 1}), 0.055),
            (_mix(**{f"Shoulder{side}": 1}), _mix(**{f"Elbow{side}": 1}), 0.045),
            (_mix(**{f"Elbow{side}": 1}), _mix(**{f"Wrist{side}": 1}), 0.037),
            # The hand extends past the Kinect hand joint (mid-palm) to the fingertips.
            (_mix(**{f"Wrist{side}": 1}), _mix(**{f"Hand{side}": 1.6, f"Wrist{side}": -0.6}), 0.042),
            (_mix(**{f"Hip{side}": 1}), _mix(**{f"Knee{side}": 1}), 0.075),
            (_mix(**{f"Knee{side}": 1}), _mix(**{f"Ankle{side}": 1}), 0.052),
            (_mix(**{f"Ankle{side}": 1}), _mix(**{f"Foot{side}": 1.3, f"Ankle{side}": -0.3}), 0.04),
        ]
    A = np.array([c[0] for c in caps])
    B = np.array([c[1] for c in caps])
    radius = np.array([c[2] for c in caps])
    # A capsule never hides a joint it is built on (the elbow inside the forearm's end).
    own = (np.abs(A) + np.abs(B)).T > 0
    return A, B, radius, own


CAPSULE_A, CAPSULE_B, CAPSULE_RADIUS, _OWN = _capsules()

# Half-thickness of the body at each joint: an occluder must lie in front of
# this surface, so trunk joints are not hidden by the trunk they sit inside.
JOINT_RADIUS = np.array([
    0.11, 0.11, 0.09, 0.10,
    0.06, 0.045, 0.037, 0.04,
    0.06, 0.045, 0.037, 0.04,
    0.08, 0.06, 0.05, 0.04,
    0.08, 0.06, 0.05, 0.04,
])

# Radius of the patch of body surface a tracker estimates each joint from. An
# occluder narrower than the patch hides only part of it (a hand in front of
# the pelvis leaves most of the hip region in view), so penetration is
# weighted by the covered share, min(1, occluder radius / patch radius).
REGION_RADIUS = np.array([
    0.12, 0.12, 0.10, 0.09,
    0.07, 0.05, 0.04, 0.05,
    0.07, 0.05, 0.04, 0.05,
    0.10, 0.06, 0.05, 0.05,
    0.10, 0.06, 0.05, 0.05,
])

_COVERAGE = np.minimum(1.0, CAPSULE_RADIUS[None, :] / REGION_RADIUS[:, None])

# Penetration (1 - distance / radius) above which a line of sight is blocked.
BLOCKED = 0.15
# Penetration at which the occlusion weight reaches 1 (the line of sight through the axis).
_FULL = 1.0


def _ray_capsule(P, A, B):
    """Closest points between rays sensor->P and capsule axes A->B (Ericson 2005, 5.1.9).

    Shapes broadcast: P (n, J, 1, 3), A and B (n, 1, C, 3). Returns ``s`` (ray
    parameter, 1 at the joint), the two closest points and their distance.
    """
    d1 = P
    d2 = B - A
    r = -A
    a = np.sum(d1 * d1, axis=-1)
    e = np.sum(d2 * d2, axis=-1)
    f = np.sum(d2 * r, axis=-1)
    c = np.sum(d1 * r, axis=-1)
    b = np.sum(d1 * d2, axis=-1)
    sphere = e < 1e-12
    e_safe = np.where(sphere, 1.0, e)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e_safe
        s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    s = np.where(sphere, np.clip(-c / a, 0.0, 1.0), s)
    t = np.where(sphere, 0.0, t)
    p_ray = s[..., None] * d1
    p_axis = A + t[..., None] * d2
    return s, p_ray, p_axis, np.linalg.norm(p_ray - p_axis, axis=-1)


def occlusion(P, scale, margin=0.0, chunk=1024):
    """How much each joint is hidden, and by what surface.

    Parameters
    ----------
    P : ndarray of shape (n, 20, 3)
        Ground-truth joints in sensor space (sensor at the origin).
    scale : ndarray of shape (n,)
        Body size relative to the template (scales every radius).
    margin : float, default=0.0
        Width of the band around each occluder (template metres) in which a
        line of sight is partly spoiled: depth pixels at a silhouette's edge
        mix the two surfaces and the body-part labels there are unreliable.

    Returns
    -------
    depth : ndarray of shape (n, 20)
        Largest penetration ``1 - distance / radius`` of the line of sight
        into an occluder in front of the joint, from 0 (clear) to 1 (through
        the occluder's axis).
    soft : ndarray of shape (n, 20)
        The same for the occluders widened by ``margin``.
    surface : ndarray of shape (n, 20, 3)
        Where the line of sight enters the (widened) occluder: what the sensor sees.
    centre : ndarray of shape (n, 20, 3)
        The occluder's front surface over its axis: the visible body part.
    """
    n = P.shape[0]
    depth = np.zeros((n, KINECT20.n_joints))
    soft = np.zeros((n, KINECT20.n_joints))
    surface = P.copy()
    centre = P.copy()
    for start in range(0, n, chunk):
        sl = slice(start, min(start + chunk, n))
        p = P[sl]
        sc = scale[sl, None, None]
        A = np.einsum("cj,njk->nck", CAPSULE_A, p)[:, None]
        B = np.einsum("cj,njk->nck", CAPSULE_B, p)[:, None]
        s, p_ray, p_axis, dist = _ray_capsule(p[:, :, None], A, B)
        radius = CAPSULE_RADIUS * sc
        wide = radius + margin * sc
        ray_len = np.linalg.norm(p, axis=-1)[..., None]
        valid = ((1.0 - s) * ray_len > radius + JOINT_RADIUS[:, None] * sc) & ~_OWN[None]
        covered = _COVERAGE[None]
        depth[sl] = np.clip(np.where(valid, covered * (1.0 - dist / radius), 0.0).max(axis=-1), 0.0, 1.0)
        pen = np.where(valid, covered * (1.0 - dist / wide), 0.0)
        k = np.argmax(pen, axis=-1)[..., None]
        best = np.take_along_axis(pen, k, axis=-1)[..., 0]
        soft[sl] = np.clip(best, 0.0, 1.0)
        u = p / ray_len
        w_k = np.take_along_axis(np.broadcast_to(wide, pen.shape), k, axis=-1)
        d_k = np.take_along_axis(dist, k, axis=-1)
        ray_k = np.take_along_axis(p_ray, k[..., None], axis=2)[:, :, 0]
        axis_k = np.take_along_axis(p_axis, k[..., None], axis=2)[:, :, 0]
        entry = np.sqrt(np.clip(w_k * w_k - d_k * d_k, 0.0, None))
        hidden = (best > 0)[..., None]
        surface[sl] = np.where(hidden, ray_k - entry * u, p)
        centre[sl] = np.where(hidden, axis_k - w_k * u, p)
    return depth, soft, surface, centre


def visibility_strength(depth):
    """Smooth 0-1 occlusion weight from the penetration depth (1 when clearly hidden)."""
    x = np.clip(depth / _FULL, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)
