"""Placing motion-capture joints in a virtual sensor's skeleton space, and resampling in time."""

from __future__ import annotations

from numbers import Real

import numpy as np
from sklearn.utils import Bunch
from sklearn.utils._param_validation import StrOptions

from .._params import POSITIVE, validate_args
from .._skeleton import KINECT20

__all__ = ["to_sensor_space", "resample", "UP_ROTATION", "PLACEMENT_PARAMS"]

_N = KINECT20.n_joints

# Lab axes -> y-up axes, both right-handed.
UP_ROTATION = {
    "y": np.eye(3),
    "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}

#: Rules of the arguments that place a virtual sensor (shared by the mocap readers).
PLACEMENT_PARAMS = {
    "view_angle": [Real],
    "distance": POSITIVE,
    "sensor_height": [Real],
    "floor": [Real, None],
    "up": [StrOptions(set(UP_ROTATION))],
    "facing": ["array-like", None],
}


@validate_args({"positions": ["array-like"], **PLACEMENT_PARAMS, "return_transform": ["boolean"]})
def to_sensor_space(
    positions,
    *,
    view_angle=0.0,
    distance=2.5,
    sensor_height=1.0,
    floor=0.0,
    up="y",
    facing=None,
    return_transform=False,
):
    """Place motion-capture joints in the Kinect skeleton space of a virtual sensor.

    One rigid transform for the whole sequence (the sensor does not move):

    1. rotate the laboratory frame so that ``up`` becomes +y;
    2. turn about y so that the person faces the sensor (faces -z), their
       facing direction taken from the mean over frames of the hip and
       shoulder left-to-right vectors, then turn them by ``view_angle``;
    3. shift so that the mean HipCenter is ``distance`` metres in front of
       the sensor (x = 0, z = distance) and the floor is at
       y = ``-sensor_height`` (a level sensor ``sensor_height`` above it).

    Parameters
    ----------
    positions : array-like of shape (n_frames, 60) or (n_frames, 20, 3)
        KINECT20 joints in metres in a right-handed laboratory frame; NaN
        joints are allowed (ignored when estimating the placement).
    view_angle : float, default=0.0
        Yaw of the person relative to facing the sensor, in degrees;
        positive turns them toward their own left (90: the sensor sees their
        right side).
    distance : float, default=2.5
        Metres from the sensor to the mean HipCenter, along z.
    sensor_height : float, default=1.0
        Height of the sensor above the floor, in metres.
    floor : float or None, default=0.0
        Floor height along ``up`` in the laboratory frame (metres); None
        takes the lowest joint of the sequence.
    up : {"y", "z"}, default="y"
        The laboratory's vertical axis.
    facing : array-like of shape (3,), default=None
        The person's forward direction in the laboratory frame; None
        estimates it from the hips and shoulders (an error if they are
        missing in every frame).
    return_transform : bool, default=False
        Also return the transform as a Bunch with ``rotation`` (3, 3) and
        ``translation`` (3,): ``sensor = rotation @ lab + translation``.

    Returns
    -------
    placed : ndarray, same shape as ``positions``
    transform : :class:`~sklearn.utils.Bunch`, only if ``return_transform``

    Examples
    --------
    The template faces the sensor already; turned away and lifted, it is
    put back in front of the sensor:

    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose.datasets import to_sensor_space
    >>> c, s = np.cos(2.0), np.sin(2.0)
    >>> yaw = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    >>> lab = (KINECT20.template @ yaw.T + [3.0, 1.0, -4.0])[None]
    >>> placed = to_sensor_space(lab, floor=None)
    >>> placed[0, KINECT20.index("HipCenter")].round(6).tolist()
    [0.0, -0.04075, 2.5]
    >>> bool(placed[0, KINECT20.index("HandLeft"), 0] < placed[0, KINECT20.index("HandRight"), 0])
    True
    """
    arr = np.asarray(positions, dtype=np.float64)
    pos = arr.reshape(arr.shape[0], -1, 3) if arr.ndim == 2 else arr
    if pos.ndim != 3 or pos.shape[1:] != (_N, 3):
        raise ValueError(f"positions must have shape (n_frames, 60) or (n_frames, 20, 3), got {arr.shape}.")
    upright = pos @ UP_ROTATION[up].T
    if facing is None:
        forward = _facing(upright)
    else:
        forward = UP_ROTATION[up] @ np.asarray(facing, dtype=np.float64).reshape(3)
        if np.hypot(forward[0], forward[2]) < 1e-9:
            raise ValueError(f"facing must have a horizontal component, got {facing!r}.")
    yaw = np.pi - _heading(forward) + np.deg2rad(view_angle)
    c, s = np.cos(yaw), np.sin(yaw)
    rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]) @ UP_ROTATION[up]
    turned = pos @ rotation.T
    hip = turned[:, KINECT20.index("HipCenter")]
    hip = hip[np.all(np.isfinite(hip), axis=1)]
    if hip.size == 0:
        raise ValueError("HipCenter is missing in every frame; cannot place the skeleton.")
    heights = turned[..., 1][np.isfinite(turned[..., 1])]
    floor_y = float(heights.min()) if floor is None else float(floor)
    translation = np.array([-hip[:, 0].mean(), -sensor_height - floor_y, distance - hip[:, 2].mean()])
    placed = (turned + translation).reshape(arr.shape)
    if return_transform:
        return placed, Bunch(rotation=rotation, translation=translation)
    return placed


def _facing(upright):
    """Mean horizontal facing direction of y-up KINECT20 frames (n, 20, 3)."""
    j = KINECT20.index
    across = (upright[:, j("HipLeft")] - upright[:, j("HipRight")]) + (
        upright[:, j("ShoulderLeft")] - upright[:, j("ShoulderRight")]
    )
    across = across[np.all(np.isfinite(across), axis=1)]
    if across.size == 0:
        raise ValueError(
            "Hips and shoulders are missing in every frame; cannot estimate the facing "
            "direction (give facing=...)."
        )
    left = across.mean(axis=0)
    # left = up x forward, so forward = left x up; only its horizontal part matters.
    forward = np.cross(left, [0.0, 1.0, 0.0])
    if np.hypot(forward[0], forward[2]) < 1e-9:
        raise ValueError("The hips and shoulders line up vertically; cannot estimate the facing direction.")
    return forward


def _heading(v):
    """Angle of a horizontal direction about +y, 0 along +z (R_y(a) adds a)."""
    return np.arctan2(v[0], v[2])


@validate_args({"values": ["array-like"], "frame_rate": POSITIVE, "new_frame_rate": POSITIVE})
def resample(values, frame_rate, new_frame_rate):
    """Resample a per-frame array to another frame rate by linear interpolation.

    Frames are at ``k / frame_rate`` seconds; the output has frames at
    ``k / new_frame_rate`` for as long as the input lasts. A value next to
    a NaN neighbour is NaN (unless it falls exactly on a sample); boolean
    arrays (masks) are True where any contributing sample is True.

    Parameters
    ----------
    values : array-like of shape (n_frames, ...)
    frame_rate, new_frame_rate : float
        Frames per second, positive.

    Returns
    -------
    resampled : ndarray of shape (n_new_frames, ...)

    Examples
    --------
    >>> from skpose.datasets import resample
    >>> resample([0.0, 1.0, 2.0, 3.0], 4.0, 6.0).tolist()
    [0.0, 0.6666666666666666, 1.3333333333333333, 2.0, 2.6666666666666665]
    """
    arr = np.asarray(values)
    n = arr.shape[0]
    if n < 2:
        return arr.copy()
    # Times in units of input frames. Rates read from files are rounded (a
    # "Frame Time: 0.033333"), so a last output frame up to 1e-3 input frames
    # past the end is kept rather than lost.
    m = int(np.floor((n - 1) * new_frame_rate / frame_rate + 1e-3)) + 1
    t = np.arange(m) * (frame_rate / new_frame_rate)
    i = np.minimum(np.floor(t + 1e-9).astype(np.intp), n - 2)
    w = np.clip(t - i, 0.0, 1.0).reshape((m,) + (1,) * (arr.ndim - 1))
    w = np.where(w < 1e-9, 0.0, w)
    if arr.dtype == bool:
        return (arr[i] & (w < 1)) | (arr[i + 1] & (w > 0))
    with np.errstate(invalid="ignore"):
        mixed = (1.0 - w) * arr[i] + w * arr[i + 1]
    return np.where(w == 0, arr[i], mixed)
