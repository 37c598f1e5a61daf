"""Depth-tracker skeleton text files: MSR Action3D and the Kinect SDK text layout (read and write).

Both give ``X`` rows of 80 columns in Kinect skeleton space (see ``docs/readers.rst``);
the SDK text layout also holds other skeletons, ``1 + 3 J`` numbers a line.
"""

from __future__ import annotations

import os
import re

import numpy as np
from sklearn.utils import Bunch

from .._params import PATH, POSITIVE, SKELETON, validate_args
from .._skeleton import KINECT20, get_skeleton
from .._validation import flatten_skeleton, joint_arrays_to_rows
from ._read_text import file_error, parse_number_rows, read_lines, tracked_frames

__all__ = [
    "read_msr_action3d",
    "read_kinect_sdk_text",
    "write_kinect_sdk_text",
    "read_utkinect_labels",
    "MSR_JOINT_ORDER",
    "KinectTextRows",
]

#: Joint order inside each 20-line block of an MSR Action3D skeleton file.
MSR_JOINT_ORDER = (
    "ShoulderLeft",
    "ShoulderRight",
    "ShoulderCenter",
    "Spine",
    "HipLeft",
    "HipRight",
    "HipCenter",
    "ElbowLeft",
    "ElbowRight",
    "WristLeft",
    "WristRight",
    "HandLeft",
    "HandRight",
    "KneeLeft",
    "KneeRight",
    "AnkleLeft",
    "AnkleRight",
    "FootLeft",
    "FootRight",
    "Head",
)

_MSR_ACTIONS = (
    "high arm wave",
    "horizontal arm wave",
    "hammer",
    "hand catch",
    "forward punch",
    "high throw",
    "draw x",
    "draw tick",
    "draw circle",
    "hand clap",
    "two hand wave",
    "side-boxing",
    "bend",
    "forward kick",
    "side kick",
    "jogging",
    "tennis swing",
    "tennis serve",
    "golf swing",
    "pick up and throw",
)

_N = KINECT20.n_joints
_MSR_TO_KINECT = np.array([MSR_JOINT_ORDER.index(name) for name in KINECT20.joint_names])


@validate_args({"path": PATH})
def read_msr_action3d(path):
    """Read an MSR Action3D ``*_skeleton3D.txt`` file.

    The file holds ``x y z confidence`` lines, 20 lines a frame, in the MSR
    joint order (:data:`MSR_JOINT_ORDER`); the rows returned are reordered
    to ``KINECT20.joint_names``. Coordinates are already Kinect skeleton
    space (metres, y up, z away from the camera).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 80) positions then the file's confidences;
        ``tracked`` (n_frames,) False for frames the tracker lost (all
        positions 0, confidences 0); ``frame_ids`` (n_frames,) 0, 1, ...;
        ``time`` (n_frames,) seconds; ``frame_rate`` 15.0; ``joint_names``; ``filename``; ``action``,
        ``subject``, ``take`` (ints parsed from ``aAA_sSS_eEE`` in the file
        name, else None) and ``action_name``; ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For a malformed or truncated file, naming the file and line.

    Examples
    --------
    >>> import os, tempfile
    >>> from skpose.datasets import read_msr_action3d
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "a19_s01_e01_skeleton3D.txt")
    ...     with open(path, "w") as f:
    ...         _ = f.write("0.1 0.2 2.5 1.0\\n" * 40)   # two frames
    ...     data = read_msr_action3d(path)
    >>> data.X.shape, data.frame_rate, data.action_name
    ((2, 80), 15.0, 'golf swing')
    """
    lines, name = read_lines(path)
    values, line_numbers = parse_number_rows(lines, 4, name)
    if len(values) == 0:
        raise file_error(name, None, "no skeleton lines (empty file)")
    complete = len(values) // _N * _N
    if complete != len(values):
        raise file_error(
            name,
            line_numbers[complete],
            f"incomplete last frame: {len(values) - complete} of {_N} joint lines (file truncated?)",
        )
    _check_unit_interval(values[:, 3], line_numbers, name, "confidence")
    frames = values.reshape(-1, _N, 4)[:, _MSR_TO_KINECT]
    n = len(frames)
    action, subject, take = _msr_ids(name)
    return Bunch(
        X=flatten_skeleton(frames[..., :3], frames[..., 3]),
        tracked=tracked_frames(frames[..., :3]),
        frame_ids=np.arange(n),
        time=np.arange(n) / 15.0,
        frame_rate=15.0,
        joint_names=list(KINECT20.joint_names),
        skeleton=KINECT20.name,
        filename=name,
        action=action,
        subject=subject,
        take=take,
        action_name=_MSR_ACTIONS[action - 1] if action and action <= len(_MSR_ACTIONS) else None,
        DESCR=_MSR_DESCR,
    )


@validate_args({"path": PATH, "frame_rate": POSITIVE, "skeleton": SKELETON})
def read_kinect_sdk_text(path, *, frame_rate=30.0, skeleton="kinect20"):
    """Read a Kinect SDK v1 text skeleton file (UTKinect-Action3D ``joints_*.txt``).

    One line a frame: ``frame_id x1 y1 z1 ... x20 y20 z20``, metres, the
    Kinect SDK v1 joint order (= ``KINECT20.joint_names``). The files carry
    no tracking state, so every confidence is 1. Rows keep the file's order:
    frame ids may repeat (two skeletons for one id) or skip. Files that
    :func:`write_kinect_sdk_text` wrote for another skeleton (``1 + 3 J``
    numbers a line, the skeleton's column order) read with ``skeleton=``.

    Parameters
    ----------
    path : str or path-like
    frame_rate : float, default=30.0
        Rate of the frame-id clock, used for ``time = frame_ids / frame_rate``.
    skeleton : str or Skeleton, default="kinect20"
        The joints of each line, in column order.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 4 J); ``tracked`` (n_frames,) False for all-zero
        frames; ``frame_ids`` (n_frames,) int; ``time``
        (n_frames,) seconds; ``frame_rate``; ``joint_names``; ``skeleton``
        (its name); ``filename``;
        ``sequence`` (``"s01_e01"`` from ``joints_s01_e01.txt``, else None),
        the key into :func:`read_utkinect_labels`; ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For a malformed or truncated file, naming the file and line.

    Examples
    --------
    >>> import os, tempfile
    >>> from skpose.datasets import read_kinect_sdk_text
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "joints_s01_e01.txt")
    ...     with open(path, "w") as f:
    ...         _ = f.write("190" + " 0.5 0.1 2.0" * 20 + "\\n")
    ...         _ = f.write("194" + " 0.5 0.1 2.0" * 20 + "\\n")
    ...     data = read_kinect_sdk_text(path)
    >>> data.X.shape, data.frame_ids.tolist(), data.sequence
    ((2, 80), [190, 194], 's01_e01')
    >>> float(data.X[:, 60:].min())   # no tracking state in the file
    1.0
    """
    sk = get_skeleton(skeleton)
    lines, name = read_lines(path)
    values, line_numbers = parse_number_rows(lines, 1 + 3 * sk.n_joints, name)
    if len(values) == 0:
        raise file_error(name, None, "no skeleton lines (empty file)")
    ids = values[:, 0]
    bad = np.flatnonzero((ids != np.round(ids)) | (ids < 0))
    if bad.size:
        raise file_error(name, line_numbers[bad[0]], f"frame id {ids[bad[0]]:g} is not a whole number >= 0")
    positions = values[:, 1:].reshape(-1, sk.n_joints, 3)
    ids = ids.astype(np.int64)
    match = re.search(r"(s\d+_e\d+)", os.path.basename(name))
    return Bunch(
        X=flatten_skeleton(positions, np.ones(positions.shape[:2])),
        tracked=tracked_frames(positions),
        frame_ids=ids,
        time=ids / float(frame_rate),
        frame_rate=float(frame_rate),
        joint_names=list(sk.joint_names),
        skeleton=sk.name,
        filename=name,
        sequence=match.group(1) if match else None,
        DESCR=_KINECT_TEXT_DESCR,
    )


class KinectTextRows:
    """Writes the Kinect SDK text layout block by block (:func:`write_kinect_sdk_text`, ``skpose correct``).

    Parameters
    ----------
    handle : text file
        Open for writing.
    skeleton : str or Skeleton
    decimals : int
        Digits after the decimal point (metres).
    """

    def __init__(self, handle, skeleton, decimals=6):
        self._handle = handle
        self._sk = get_skeleton(skeleton)
        self._fmt = " ".join(["%d"] + [f"%.{int(decimals)}f"] * self._sk.n_position_columns)

    def write(self, X, frame_ids):
        """Append rows: ``X`` positions (``3 J`` or ``4 J`` columns, or joint arrays), ``frame_ids``."""
        rows = np.asarray(joint_arrays_to_rows(X, self._sk), dtype=np.float64)
        p = self._sk.n_position_columns
        if rows.ndim != 2 or rows.shape[1] not in (p, p + self._sk.n_joints):
            raise ValueError(
                f"X has shape {rows.shape}; expected {p} or {p + self._sk.n_joints} columns "
                f"of {self._sk.name!r} skeleton rows."
            )
        ids = np.asarray(frame_ids)
        if ids.shape != (rows.shape[0],):
            raise ValueError(f"frame_ids has shape {ids.shape}; expected ({rows.shape[0]},), one id per row.")
        if ids.size and not (np.issubdtype(ids.dtype, np.number) and np.all(ids == np.round(ids))):
            raise ValueError("frame_ids must be whole numbers.")
        positions = np.nan_to_num(rows[:, :p], nan=0.0)  # the layout marks a missing joint with zeros
        block = np.column_stack([ids.astype(np.float64), positions])
        np.savetxt(self._handle, block, fmt=self._fmt)


@validate_args({"path": PATH, "X": ["array-like"], "frame_ids": ["array-like", None], "skeleton": SKELETON})
def write_kinect_sdk_text(path, X, *, frame_ids=None, skeleton="kinect20"):
    """Write skeleton rows in the Kinect SDK text layout that :func:`read_kinect_sdk_text` reads.

    One line a frame: ``frame_id x1 y1 z1 ... xJ yJ zJ``, metres with six
    decimals (1 µm), joints in the skeleton's column order (for KINECT20 the
    UTKinect-Action3D files' order). The layout has no confidences (they are
    dropped) and marks a missing joint by zeros: NaN joints are written as
    ``0 0 0``, and a lost frame as a line of zeros.

    Parameters
    ----------
    path : str or path-like
    X : array-like of shape (n_frames, 3 J), (n_frames, 4 J) or (n_frames, J, 3 or 4)
    frame_ids : array-like of int of shape (n_frames,), default=None
        ``None`` numbers the frames 0, 1, ...
    skeleton : str or Skeleton, default="kinect20"

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose.datasets import read_kinect_sdk_text, write_kinect_sdk_text
    >>> X = np.repeat(KINECT20.template.reshape(1, 60) + [0.0, 0.0, 2.5] * 20, 3, axis=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "joints.txt")
    ...     write_kinect_sdk_text(path, X, frame_ids=[10, 12, 14])
    ...     back = read_kinect_sdk_text(path)
    >>> back.frame_ids.tolist(), bool(np.abs(back.X[:, :60] - X).max() < 1e-6)
    ([10, 12, 14], True)
    """
    rows = np.asarray(joint_arrays_to_rows(X, skeleton), dtype=np.float64)
    ids = np.arange(rows.shape[0]) if frame_ids is None else np.asarray(frame_ids)
    with open(path, "w", encoding="utf-8") as handle:
        KinectTextRows(handle, skeleton).write(rows, ids)


@validate_args({"path": PATH})
def read_utkinect_labels(path):
    """Read UTKinect-Action3D's ``actionLabel.txt``.

    The file lists each sequence name (``s01_e01``) followed by
    ``action: first_frame_id last_frame_id`` lines.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    labels : dict
        ``{sequence: {action: (first_id, last_id)}}``, ids as ints; an
        action written ``NaN NaN`` (not performed) maps to None.

    Examples
    --------
    >>> import os, tempfile
    >>> from skpose.datasets import read_utkinect_labels
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "actionLabel.txt")
    ...     with open(path, "w") as f:
    ...         _ = f.write("s01_e01\\nwalk: 252 390\\ncarry: NaN NaN\\n")
    ...     read_utkinect_labels(path)
    {'s01_e01': {'walk': (252, 390), 'carry': None}}
    """
    lines, name = read_lines(path)
    labels, current = {}, None
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text:
            continue
        if ":" not in text:
            if len(text.split()) != 1:
                raise file_error(
                    name, number, f"expected a sequence name or 'action: first last', got {text!r}"
                )
            current = labels.setdefault(text, {})
            continue
        if current is None:
            raise file_error(name, number, "action line before any sequence name")
        action, _, span = text.partition(":")
        current[action.strip()] = _label_span(span.split(), name, number)
    return labels


def _label_span(fields, name, number):
    if len(fields) != 2:
        raise file_error(name, number, f"expected 2 frame ids after ':', got {len(fields)}")
    if all(f.lower() == "nan" for f in fields):
        return None
    try:
        first, last = (int(f) for f in fields)
    except ValueError:
        raise file_error(name, number, f"frame ids must be whole numbers, got {' '.join(fields)!r}") from None
    return first, last


def _check_unit_interval(values, line_numbers, name, what):
    bad = np.flatnonzero((values < 0) | (values > 1))
    if bad.size:
        raise file_error(name, line_numbers[bad[0]], f"{what} {values[bad[0]]:g} is outside [0, 1]")


def _msr_ids(name):
    match = re.search(r"a(\d+)_s(\d+)_e(\d+)", os.path.basename(name))
    return tuple(int(g) for g in match.groups()) if match else (None, None, None)


_MSR_DESCR = """MSR Action3D skeleton (Li, Zhang & Liu, CVPR workshops 2010).

Skeletons tracked from depth maps (Shotton et al. 2011) at 15 frames per
second; 20 joints in metres in the camera's skeleton space. X holds the
positions reordered to the KINECT20 order, then the file's per-joint
confidences (0 and 1 mostly, some fractional values). Frames the tracker
lost hold zeros (tracked is False). No ground truth.
"""

_KINECT_TEXT_DESCR = """Kinect SDK v1 text skeletons (UTKinect-Action3D layout).

One line a frame, "frame_id x1 y1 z1 ... x20 y20 z20", metres, Kinect SDK v1
joint order. The file has no tracking state: every confidence in X is 1.
Frame ids count frames of the sensor's 30 fps clock; they can skip (rows are
sparser than 30 per second) and repeat (two skeletons for one id). Rows keep
the file's order; time = frame_ids / frame_rate.
"""

