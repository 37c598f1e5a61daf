"""How a real sensor was tilted, from the skeletons it recorded, and the same frames seen level.

A sensor that looks down sees an upright person leaning toward it: every
bone direction is turned by the tilt. A tracker profile must not absorb
that turn (it belongs to the camera, not to the tracker), so real files are
levelled before a profile is calibrated to them, and the generator draws
its own sensor tilts (``make_swings(camera_tilt_range=...)``).
"""

from __future__ import annotations

import numpy as np
from numbers import Real
from sklearn.utils import Bunch

from .._params import SKELETON, validate_args
from .._skeleton import get_skeleton
from .._validation import check_positions

__all__ = ["camera_tilt", "level_sensor"]


def _joint(P, sk, name):
    try:
        return P[:, sk.index(name)]
    except ValueError as err:
        raise ValueError(f"camera_tilt needs the joint {name!r}: {err}") from None


@validate_args({"X": ["array-like"], "frames": ["array-like", None], "skeleton": SKELETON})
def camera_tilt(X, *, frames=None, skeleton="kinect20"):
    """Estimate the sensor's tilt and roll from frames of a person standing upright.

    An upright person's head is above the middle of their ankles, so the
    direction from the mid-ankle point to the Head, seen by the sensor, is
    the floor's normal turned by the sensor's tilt; its median over the
    frames gives the tilt (in the y-z plane) and the roll (in the x-y
    plane). Standing people sway and lean by a degree or two; over a few
    seconds of standing the estimate agrees within about 2 degrees with the
    slope of the hip centre's height against depth while the person walks
    (the UTKinect files: medians 9.1 and 8.5 degrees down).

    Parameters
    ----------
    X : array-like of shape (n_frames, 60), (n_frames, 80) or (n_frames, 20, 3)
        Skeleton rows in sensor space (y up, z into the scene).
    frames : array-like of bool or int, default=None
        The rows in which the person stands upright (a boolean mask or row
        indices); ``None`` uses every row.
    skeleton : str or Skeleton, default="kinect20"
        Must have the joints Head, AnkleLeft and AnkleRight.

    Returns
    -------
    tilt : :class:`~sklearn.utils.Bunch`
        ``tilt``: upward pitch of the sensor in degrees, as
        :attr:`Camera.tilt` (negative: it looks down); ``roll``: the
        upright's lean toward the sensor's +x, degrees; ``up``: the unit
        upright in sensor space; ``n_frames``: frames used.

    See Also
    --------
    level_sensor : The frames as a level sensor would see them.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose.datasets import Camera, camera_tilt
    >>> standing = KINECT20.template + np.array([0.0, 1.04, 0.0])
    >>> seen = Camera(tilt=-9.0, height=1.3).to_sensor(standing)[None]
    >>> t = camera_tilt(seen)
    >>> round(t.tilt, 3), round(t.roll, 3)
    (-9.0, 0.0)
    """
    sk = get_skeleton(skeleton)
    P = check_positions(X, sk, name="X")
    if frames is not None:
        P = P[np.asarray(frames)]
    if P.shape[0] == 0:
        raise ValueError("No frames to estimate the tilt from: X (or the selected frames) is empty.")
    up = _joint(P, sk, "Head") - 0.5 * (_joint(P, sk, "AnkleLeft") + _joint(P, sk, "AnkleRight"))
    ok = np.all(np.isfinite(up), axis=1)
    if not np.any(ok):
        raise ValueError("Head or the ankles are missing in every frame: the tilt cannot be estimated.")
    up = up[ok]
    tilt = float(np.median(np.degrees(np.arctan2(up[:, 2], up[:, 1]))))
    roll = float(np.median(np.degrees(np.arctan2(up[:, 0], up[:, 1]))))
    return Bunch(tilt=tilt, roll=roll, up=_upright(tilt, roll), n_frames=int(ok.sum()))


def _upright(tilt, roll):
    u = np.array([np.tan(np.radians(roll)), 1.0, np.tan(np.radians(tilt))])
    return u / np.linalg.norm(u)


def _rotation_to_y(u):
    """The smallest rotation taking the unit vector ``u`` to +y (Rodrigues' formula)."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(u, y)
    s, c = np.linalg.norm(axis), float(u @ y)
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * K @ K


@validate_args({"X": ["array-like"], "tilt": [Real], "roll": [Real], "skeleton": SKELETON})
def level_sensor(X, tilt, roll=0.0, *, skeleton="kinect20"):
    """The frames as a level sensor at the same place would see them (the tilt and roll undone).

    Parameters
    ----------
    X : array-like of shape (n_frames, 60), (n_frames, 80) or (n_frames, 20, 3)
        Skeleton rows in sensor space; confidence columns are kept as they are.
    tilt, roll : float
        The sensor's tilt and roll in degrees, as :func:`camera_tilt` returns them.
    skeleton : str or Skeleton, default="kinect20"

    Returns
    -------
    levelled : ndarray, same shape as ``X``
        Joint positions rotated about the sensor so that the estimated
        upright becomes +y.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose.datasets import Camera, level_sensor
    >>> standing = KINECT20.template + np.array([0.0, 1.04, 0.0])
    >>> tilted, level = Camera(tilt=-9.0).to_sensor(standing), Camera().to_sensor(standing)
    >>> back = level_sensor(tilted[None], -9.0)[0]
    >>> np.allclose(back, level)
    True
    """
    sk = get_skeleton(skeleton)
    arr = np.asarray(X, dtype=np.float64)
    P = check_positions(arr, sk, name="X")
    R = _rotation_to_y(_upright(float(tilt), float(roll)))
    out = arr.copy()
    n = sk.n_joints * 3
    if arr.ndim == 3:
        return P @ R.T
    out[:, :n] = (P @ R.T).reshape(len(P), n)
    return out
