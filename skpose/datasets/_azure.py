"""Reader for the JSON files of the Azure Kinect Body Tracking SDK's offline processor.

The layout (``docs/readers.rst``), as written by the SDK sample
``body-tracking-samples/offline_processor``::

    {"k4abt_sdk_version": "1.1.2", "source_file": "take.mkv",
     "joint_names": ["PELVIS", "SPINE_NAVEL", ...],        # the 32 joints, SDK order
     "bone_list": [["SPINE_CHEST", "SPINE_NAVEL"], ...],
     "frames": [{"frame_id": 0, "timestamp_usec": 0, "num_bodies": 1,
                 "bodies": [{"body_id": 1,
                             "joint_positions": [[x, y, z], ...],        # millimetres
                             "joint_orientations": [[w, x, y, z], ...],
                             "joint_confidences": [2, 2, 1, ...]}]}]}   # optional

``joint_confidences`` (``k4abt_joint_confidence_level_t`` as 0-3, or the names
NONE, LOW, MEDIUM, HIGH) is not written by the SDK's own sample but by
variants of it; without it every joint counts as tracked.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from numbers import Integral

import numpy as np
from sklearn.utils import Bunch

from .._params import PATH, validate_args
from .._trackers import AZURE32
from .._validation import flatten_skeleton
from ._read_text import file_error, frame_rate_from, tracked_frames

__all__ = ["read_azure_kinect_json", "AZURE_CONFIDENCE_LEVELS"]

#: The SDK's joint confidence levels, ``k4abt_joint_confidence_level_t``.
AZURE_CONFIDENCE_LEVELS = ("NONE", "LOW", "MEDIUM", "HIGH")
# Depth camera axes (x right, y down, z forward, mm) to Kinect skeleton space (x to the sensor's
# left, y up, z forward, m): a half turn about z, so no mirror.
_TO_SKELETON_SPACE = np.array([-1.0, -1.0, 1.0]) / 1000.0
_TRACKED_FROM = AZURE_CONFIDENCE_LEVELS.index("MEDIUM")


@validate_args({"path": PATH, "body_id": [Integral, None]})
def read_azure_kinect_json(path, *, body_id=None):
    """Read the body-tracking JSON of the Azure Kinect offline processor.

    Every frame lists the bodies tracked in it; one body is read: ``body_id``,
    or by default the body present in most frames (the first seen on a tie).
    Frames without that body are lost frames (all zeros, ``tracked`` False).
    Positions are converted from the depth camera's millimetres (x right, y
    down, z forward) to Kinect skeleton space in metres (x to the sensor's
    left, y up, z forward; a half turn about z). Joints follow the SDK order,
    which is :data:`~skpose.AZURE32`'s (a ``joint_names`` list in the file,
    when present, is used to map them).

    Confidences: a joint whose confidence level is MEDIUM or HIGH is tracked
    (1); LOW (occluded, predicted) and NONE (out of range) are inferred (0).
    Without ``joint_confidences`` every joint is 1.

    Parameters
    ----------
    path : str or path-like
    body_id : int, default=None
        The body to read; ``None`` takes the most frequent one.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 128) positions then confidences; ``tracked``
        (n_frames,); ``confidence_levels`` (n_frames, 32) int, -1 where the
        file has none; ``body_id`` (the body read); ``body_ids`` (every id in
        the file, by frequency); ``frame_ids``; ``time`` (seconds, from
        ``timestamp_usec``, or None); ``frame_rate`` (from the timestamps, or
        None); ``joint_names``; ``skeleton`` (``"azure32"``); ``filename``;
        ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For invalid JSON (naming the line) or a frame that does not follow
        the layout (naming the frame), or an unknown ``body_id``.

    Examples
    --------
    >>> import json, os, tempfile
    >>> import numpy as np
    >>> from skpose import AZURE32
    >>> from skpose.datasets import read_azure_kinect_json
    >>> pose_mm = (AZURE32.template + [0.0, 0.0, 2.5]) * [-1000.0, -1000.0, 1000.0]
    >>> body = {"body_id": 3, "joint_positions": pose_mm.tolist()}
    >>> frames = [{"frame_id": k, "timestamp_usec": 33333 * k, "bodies": [body]} for k in range(3)]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "take.json")
    ...     with open(path, "w") as f:
    ...         json.dump({"joint_names": list(AZURE32.joint_names), "frames": frames}, f)
    ...     data = read_azure_kinect_json(path)
    >>> data.X.shape, data.body_id, round(data.frame_rate, 1)
    ((3, 128), 3, 30.0)
    >>> bool(np.allclose(data.X[0, :96], (AZURE32.template + [0.0, 0.0, 2.5]).ravel()))
    True
    """
    name = os.fspath(path)
    with open(path, encoding="utf-8-sig", errors="replace") as handle:
        text = handle.read()
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise file_error(name, exc.lineno, f"not valid JSON: {exc.msg} (column {exc.colno})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("frames"), list):
        raise file_error(name, None, "expected a JSON object with a 'frames' list (the Azure Kinect offline "
                         "processor's output)")  # fmt: skip
    order = _joint_order(doc.get("joint_names"), name)
    frames = doc["frames"]
    bodies = [_bodies(frame, k, name) for k, frame in enumerate(frames)]
    counts = Counter(b for frame_bodies in bodies for b in frame_bodies)
    ids = [b for b, _ in counts.most_common()]  # most_common keeps first-seen order on ties
    if body_id is None:
        chosen = ids[0] if ids else None
    elif body_id in counts:
        chosen = int(body_id)
    else:
        raise ValueError(f"{name}: no body with body_id {body_id}; the file has {ids or 'no bodies'}.")
    n, J = len(frames), AZURE32.n_joints
    positions = np.zeros((n, J, 3))
    levels = np.full((n, J), -1, dtype=np.int64)
    for k, frame_bodies in enumerate(bodies):
        body = frame_bodies.get(chosen)
        if body is not None:
            positions[k], levels[k] = _body_arrays(body, order, _where(frames[k], k, name))
    positions *= _TO_SKELETON_SPACE
    tracked = tracked_frames(positions)
    confidences = np.where(levels >= 0, (levels >= _TRACKED_FROM).astype(float), 1.0)
    confidences[~tracked] = 0.0
    time = _times(frames)
    return Bunch(
        X=flatten_skeleton(positions, confidences),
        tracked=tracked,
        confidence_levels=levels,
        body_id=chosen,
        body_ids=ids,
        frame_ids=np.array([frame.get("frame_id", k) for k, frame in enumerate(frames)], dtype=np.int64),
        time=time,
        frame_rate=frame_rate_from(time),
        joint_names=list(AZURE32.joint_names),
        skeleton=AZURE32.name,
        filename=name,
        DESCR=_DESCR,
    )


def _joint_order(names, filename):
    """Index into the file's joint list of each AZURE32 joint."""
    if names is None:
        return np.arange(AZURE32.n_joints)
    if not isinstance(names, list) or sorted(map(str, names)) != sorted(AZURE32.joint_names):
        raise file_error(filename, None, f"'joint_names' must list the {AZURE32.n_joints} Azure Kinect joints "
                         f"(PELVIS, SPINE_NAVEL, ...), got {names!r:.120}")  # fmt: skip
    names = [str(n) for n in names]
    return np.array([names.index(joint) for joint in AZURE32.joint_names])


def _where(frame, k, filename):
    frame_id = frame.get("frame_id") if isinstance(frame, dict) else None
    return f"{filename}, frame {k}" + (f" (frame_id {frame_id})" if frame_id is not None else "")


def _bodies(frame, k, filename):
    """``{body_id: body}`` of one frame."""
    if not isinstance(frame, dict) or not isinstance(frame.get("bodies", []), list):
        raise ValueError(f"{_where(frame, k, filename)}: a frame must be an object with a 'bodies' list.")
    found = {}
    for body in frame.get("bodies", []):
        if not isinstance(body, dict) or not isinstance(body.get("body_id"), int):
            raise ValueError(f"{_where(frame, k, filename)}: every body needs an integer 'body_id'.")
        found[body["body_id"]] = body
    return found


def _body_arrays(body, order, where):
    J = AZURE32.n_joints
    try:
        raw = np.array(body["joint_positions"], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{where}, body {body['body_id']}: 'joint_positions' must be {J} [x, y, z] lists.") from None
    if raw.shape != (J, 3) or not np.all(np.isfinite(raw)):
        raise ValueError(
            f"{where}, body {body['body_id']}: 'joint_positions' has shape {raw.shape}; expected {J} finite "
            "[x, y, z] positions (millimetres)."
        )
    levels = np.full(J, -1, dtype=np.int64)
    if "joint_confidences" in body:
        levels = _levels(body["joint_confidences"], f"{where}, body {body['body_id']}")
    return raw[order], levels[order]


def _levels(values, where):
    J = AZURE32.n_joints
    out = []
    for v in values if isinstance(values, list) else [None]:
        if isinstance(v, str) and v.upper() in AZURE_CONFIDENCE_LEVELS:
            out.append(AZURE_CONFIDENCE_LEVELS.index(v.upper()))
        elif isinstance(v, int) and 0 <= v < len(AZURE_CONFIDENCE_LEVELS):
            out.append(v)
        else:
            out = None
            break
    if out is None or len(out) != J:
        raise ValueError(
            f"{where}: 'joint_confidences' must be {J} confidence levels, 0-3 or "
            f"{'/'.join(AZURE_CONFIDENCE_LEVELS)}."
        )
    return np.array(out, dtype=np.int64)


def _times(frames):
    stamps = [frame.get("timestamp_usec") for frame in frames]
    if not stamps or any(not isinstance(t, (int, float)) for t in stamps):
        return None
    return np.asarray(stamps, dtype=np.float64) / 1e6


_DESCR = """Azure Kinect Body Tracking JSON (the SDK's offline processor).

One body of the file (the most frequent, or body_id): 32 joints in the
SDK's order (AZURE32), converted from the depth camera's millimetres to
Kinect skeleton space in metres. Confidence 1 for MEDIUM/HIGH joints, 0 for
LOW/NONE (1 everywhere when the file has no joint_confidences). Frames
without the body are all zeros (tracked is False).
"""
