"""Reader for Kinect v2 (SDK 2.0) text recordings: 25 joints x (position, orientation) a line.

The layout of the KERAAL data set's ``*-Kinect-*.txt`` files (``docs/readers.rst``).
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch

from .._params import PATH, POSITIVE, validate_args
from .._trackers import KINECT25
from .._validation import flatten_skeleton
from ._read_text import file_error, parse_number_rows, read_lines, tracked_frames

__all__ = ["read_kinect_v2_text", "KINECT_V2_JOINT_ORDER"]

#: The Kinect SDK 2.0 ``JointType`` order of the 25 joints (the order in files).
KINECT_V2_JOINT_ORDER = (
    "SpineBase", "SpineMid", "Neck", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)  # fmt: skip

_TO_SKELETON = np.array([KINECT_V2_JOINT_ORDER.index(name) for name in KINECT25.joint_names])
_PER_JOINT = 7  # x, y, z, then the orientation quaternion x, y, z, w


@validate_args({"path": PATH, "frame_rate": POSITIVE})
def read_kinect_v2_text(path, *, frame_rate=30.0):
    """Read a Kinect v2 text recording (KERAAL ``G3-Kinect-*.txt``).

    One line a frame, 175 numbers: for each of the 25 joints in the SDK's
    ``JointType`` order (:data:`KINECT_V2_JOINT_ORDER`) its position x, y, z
    in metres (camera space, the same axes as Kinect v1: y up, z away from
    the sensor) and its orientation quaternion x, y, z, w. The rows returned
    follow :data:`~skpose.KINECT25`'s column order (SpineShoulder moved
    before its children). The files hold neither timestamps nor tracking
    states: frames are numbered 0, 1, ... at ``frame_rate`` and every
    confidence is 1.

    Parameters
    ----------
    path : str or path-like
    frame_rate : float, default=30.0
        The sensor's frame rate, for ``time``.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 100) positions then confidences; ``orientations``
        (n_frames, 25, 4) quaternions (x, y, z, w; zeros for the end joints,
        which the SDK gives no orientation); ``tracked`` (n_frames,) False
        for all-zero frames; ``frame_ids``; ``time`` (seconds);
        ``frame_rate``; ``joint_names``; ``skeleton`` (``"kinect25"``);
        ``filename``; ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For a malformed file, naming the file and line.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from skpose import KINECT25
    >>> from skpose.datasets import KINECT_V2_JOINT_ORDER, read_kinect_v2_text
    >>> file_order = [KINECT25.index(name) for name in KINECT_V2_JOINT_ORDER]
    >>> pose = KINECT25.template[file_order] + [0.0, 0.0, 2.5]
    >>> line = " ".join(f"{v:.6f}" for joint in pose for v in (*joint, 0, 0, 0, 1))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "G3-Kinect-CTK.txt")
    ...     with open(path, "w") as f:
    ...         _ = f.write(line + "\\n" + line + "\\n")
    ...     data = read_kinect_v2_text(path)
    >>> data.X.shape, data.skeleton, data.joint_names[2]
    ((2, 100), 'kinect25', 'SpineShoulder')
    >>> bool(np.allclose(data.X[0, :75], (KINECT25.template + [0.0, 0.0, 2.5]).ravel()))
    True
    """
    lines, name = read_lines(path)
    values, _ = parse_number_rows(lines, _PER_JOINT * len(KINECT_V2_JOINT_ORDER), name)
    if len(values) == 0:
        raise file_error(name, None, "no skeleton lines (empty file)")
    frames = values.reshape(len(values), len(KINECT_V2_JOINT_ORDER), _PER_JOINT)[:, _TO_SKELETON]
    positions = frames[..., :3]
    n = len(frames)
    return Bunch(
        X=flatten_skeleton(positions, np.ones(positions.shape[:2])),
        orientations=np.ascontiguousarray(frames[..., 3:]),
        tracked=tracked_frames(positions),
        frame_ids=np.arange(n),
        time=np.arange(n) / float(frame_rate),
        frame_rate=float(frame_rate),
        joint_names=list(KINECT25.joint_names),
        skeleton=KINECT25.name,
        filename=name,
        DESCR=_DESCR,
    )


_DESCR = """Kinect v2 (SDK 2.0) text skeletons (KERAAL layout).

One line a frame: 25 joints x (x, y, z metres in camera space, orientation
quaternion x, y, z, w), SDK JointType order. X holds the positions in the
KINECT25 column order, then confidences of 1 (the file has no tracking
state); orientations holds the quaternions in the same joint order. No
timestamps: frames are numbered 0, 1, ... and time = frame / frame_rate.
"""
