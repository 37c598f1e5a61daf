"""Readers for real skeleton and motion-capture recordings.

Tracker files (MSR Action3D, Kinect SDK text) give ``X`` rows of 80 columns;
motion capture (C3D, BVH) gives ground truth ``y`` of 60 columns placed in
the Kinect skeleton space of a virtual sensor. See ``docs/readers.rst``.
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np
from sklearn.utils import Bunch

from .._skeleton import KINECT20
from .._validation import flatten_skeleton
from . import _bvh, _gears
from ._c3d import load_c3d
from ._read_text import file_error, parse_number_rows, read_lines

__all__ = [
    "read_msr_action3d",
    "read_kinect_sdk_text",
    "read_utkinect_labels",
    "read_c3d",
    "read_bvh",
    "gears_joint_centers",
    "to_sensor_space",
    "resample",
    "MSR_JOINT_ORDER",
    "CMU_JOINT_MAP",
    "GEARS_REQUIRED_MARKERS",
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

CMU_JOINT_MAP = _bvh.CMU_JOINT_MAP
GEARS_REQUIRED_MARKERS = _gears.REQUIRED_MARKERS

_N = KINECT20.n_joints
_MSR_TO_KINECT = np.array([MSR_JOINT_ORDER.index(name) for name in KINECT20.joint_names])

_UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}

# Lab axes -> y-up axes, both right-handed.
_UP_ROTATION = {
    "y": np.eye(3),
    "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}


# --------------------------------------------------------------------------- tracker text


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
        tracked=_tracked(frames[..., :3]),
        frame_ids=np.arange(n),
        time=np.arange(n) / 15.0,
        frame_rate=15.0,
        joint_names=list(KINECT20.joint_names),
        filename=name,
        action=action,
        subject=subject,
        take=take,
        action_name=_MSR_ACTIONS[action - 1] if action and action <= len(_MSR_ACTIONS) else None,
        DESCR=_MSR_DESCR,
    )


def read_kinect_sdk_text(path, *, frame_rate=30.0):
    """Read a Kinect SDK v1 text skeleton file (UTKinect-Action3D ``joints_*.txt``).

    One line a frame: ``frame_id x1 y1 z1 ... x20 y20 z20``, metres, the
    Kinect SDK v1 joint order (= ``KINECT20.joint_names``). The files carry
    no tracking state, so every confidence is 1. Rows keep the file's order:
    frame ids may repeat (two skeletons for one id) or skip.

    Parameters
    ----------
    path : str or path-like
    frame_rate : float, default=30.0
        Rate of the frame-id clock, used for ``time = frame_ids / frame_rate``.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``X`` (n_frames, 80); ``tracked`` (n_frames,) False for all-zero
        frames; ``frame_ids`` (n_frames,) int; ``time``
        (n_frames,) seconds; ``frame_rate``; ``joint_names``; ``filename``;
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
    if not frame_rate > 0:
        raise ValueError(f"frame_rate must be positive, got {frame_rate!r}.")
    lines, name = read_lines(path)
    values, line_numbers = parse_number_rows(lines, 1 + 3 * _N, name)
    if len(values) == 0:
        raise file_error(name, None, "no skeleton lines (empty file)")
    ids = values[:, 0]
    bad = np.flatnonzero((ids != np.round(ids)) | (ids < 0))
    if bad.size:
        raise file_error(name, line_numbers[bad[0]], f"frame id {ids[bad[0]]:g} is not a whole number >= 0")
    positions = values[:, 1:].reshape(-1, _N, 3)
    ids = ids.astype(np.int64)
    match = re.search(r"(s\d+_e\d+)", os.path.basename(name))
    return Bunch(
        X=flatten_skeleton(positions, np.ones(positions.shape[:2])),
        tracked=_tracked(positions),
        frame_ids=ids,
        time=ids / float(frame_rate),
        frame_rate=float(frame_rate),
        joint_names=list(KINECT20.joint_names),
        filename=name,
        sequence=match.group(1) if match else None,
        DESCR=_KINECT_TEXT_DESCR,
    )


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


def _tracked(positions):
    """Frames with a skeleton: trackers write all-zero positions when they lost the person."""
    return ~np.all(positions == 0, axis=(1, 2))


def _check_unit_interval(values, line_numbers, name, what):
    bad = np.flatnonzero((values < 0) | (values > 1))
    if bad.size:
        raise file_error(name, line_numbers[bad[0]], f"{what} {values[bad[0]]:g} is outside [0, 1]")


def _msr_ids(name):
    match = re.search(r"a(\d+)_s(\d+)_e(\d+)", os.path.basename(name))
    return tuple(int(g) for g in match.groups()) if match else (None, None, None)


# --------------------------------------------------------------------------- motion capture


def read_c3d(
    path,
    *,
    marker_set="gears",
    frame_rate=None,
    view_angle=0.0,
    distance=2.5,
    sensor_height=1.0,
    floor=0.0,
    up="y",
    facing=None,
    hip="functional",
):
    """Read a C3D motion-capture file; map GEARS markers to KINECT20 ground truth.

    Needs the optional dependency ``c3d`` (``pip install 'skpose[c3d]'``).
    Markers whose residual is negative (not reconstructed) become NaN. With
    ``marker_set="gears"`` the joint centres of :func:`gears_joint_centers`
    are placed in the Kinect skeleton space of a virtual sensor by
    :func:`to_sensor_space`.

    Parameters
    ----------
    path : str or path-like
    marker_set : {"gears"} or None, default="gears"
        None reads the markers only (no ``y``).
    frame_rate : float, default=None
        Resample every per-frame array to this rate (linear interpolation,
        :func:`resample`), e.g. 30 for a Kinect; None keeps the file's rate.
    view_angle, distance, sensor_height, floor, up, facing
        Placement of the virtual sensor, see :func:`to_sensor_space`.
        ``floor`` is the laboratory's floor height in metres (0 for most
        systems, GEARS included).
    hip : {"functional", "harrington"}, default="functional"
        Hip joint centre method (:func:`gears_joint_centers`).

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``markers`` (n_frames, n_markers, 3) metres, laboratory frame, NaN
        where missing; ``marker_names``; ``frame_rate``; ``original_frame_rate``;
        ``time``; ``filename``; ``DESCR``. With a marker set also: ``y``
        (n_frames, 60) in Kinect skeleton space; ``missing`` (n_frames, 20)
        joints that could not be computed (NaN in ``y``); ``fallback``
        (n_frames, 20) joints from a fallback formula; ``joints_lab``
        (n_frames, 20, 3) laboratory frame; ``transform`` with ``rotation``
        (3, 3) and ``translation`` (3,), ``sensor = rotation @ lab + translation``;
        ``joint_names``.

    Raises
    ------
    ImportError
        If the ``c3d`` package is not installed.
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For an unreadable or truncated file, or when markers the marker set
        needs are absent (the message lists them).

    Examples
    --------
    A two-marker file written with the ``c3d`` package:

    >>> import os, tempfile, warnings
    >>> import numpy as np, c3d
    >>> from skpose.datasets import read_c3d
    >>> writer = c3d.Writer(point_rate=100.0, point_scale=-1.0, point_units="mm  ")
    >>> writer.set_point_labels(["A", "B"])
    >>> points = np.zeros((2, 5), np.float32)
    >>> points[:, :3] = [[1000.0, 2000.0, 3000.0], [0.0, 0.0, 0.0]]
    >>> points[1, 3] = -1.0                      # B not reconstructed
    >>> writer.add_frames([(points.copy(), np.zeros((0, 0)))] * 3)
    >>> with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")         # c3d: "No analog data found"
    ...     path = os.path.join(tmp, "two.c3d")
    ...     with open(path, "wb") as f:
    ...         writer.write(f)
    ...     data = read_c3d(path, marker_set=None)
    >>> data.markers.shape, data.marker_names, data.frame_rate
    ((3, 2, 3), ['A', 'B'], 100.0)
    >>> data.markers[0].tolist()                 # metres; missing -> NaN
    [[1.0, 2.0, 3.0], [nan, nan, nan]]

    The GEARS swing of ``../shared/data`` as 30 fps ground truth:

    >>> golf = read_c3d("tour_average_driver.c3d", frame_rate=30)  # doctest: +SKIP
    >>> golf.y.shape                                               # doctest: +SKIP
    (55, 60)
    """
    if marker_set not in ("gears", None):
        raise ValueError(f"marker_set must be 'gears' or None, got {marker_set!r}.")
    _check_hip(hip)
    markers, labels, rate = load_c3d(path)
    name = os.fspath(path)
    extra = {"markers": markers}
    static = {"marker_names": labels, "filename": name, "DESCR": _C3D_DESCR}
    if marker_set is None:
        return _bunch_at_rate(extra, rate, frame_rate, static)
    try:
        joints = gears_joint_centers(markers, labels, hip=hip)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    placement = dict(
        view_angle=view_angle,
        distance=distance,
        sensor_height=sensor_height,
        floor=floor,
        up=up,
        facing=facing,
    )
    return _mocap_bunch(joints.joints, joints.fallback, rate, frame_rate, placement, extra, static)


def gears_joint_centers(markers, marker_names=None, *, hip="functional"):
    """KINECT20 joint centres from the GEARS golf marker set.

    Each joint's formula is tabulated in ``docs/readers.rst``. In short:
    pelvis markers give HipCenter (their centroid) and the hip joints
    (Harrington et al. 2007 regression, refined functionally); the knee,
    elbow and ankle centres lie a half joint width medial of the lateral
    markers; shoulders lie midway between ShoulderTop and ShoulderBack;
    Head is the corner of the right angle the three head markers span
    around the skull's centre; Hand is the point of the club shaft nearest
    to the wrist. Gaps in the pelvis markers are filled by a rigid-body fit;
    a missing ShoulderTop or club grip is replaced by pattern filling from
    neighbouring markers (flagged in ``fallback``). Joints that still lack
    markers are NaN.

    Parameters
    ----------
    markers : dict or array-like of shape (n_frames, n_markers, 3)
        A dict maps labels to (n_frames, 3) trajectories. Metres, NaN where
        missing.
    marker_names : sequence of str, default=None
        Labels of the markers when ``markers`` is an array.
    hip : {"functional", "harrington"}, default="functional"
        ``"harrington"``: the Harrington et al. (2007) regression on pelvis
        width and depth. ``"functional"``: that estimate refined to the
        pelvis-fixed point whose distance to the knee marker varies least,
        kept only within 5 cm of the regression.

    Returns
    -------
    result : :class:`~sklearn.utils.Bunch`
        ``joints`` (n_frames, 20, 3) in the markers' frame; ``missing``
        (n_frames, 20); ``fallback`` (n_frames, 20); ``joint_names``.

    Raises
    ------
    ValueError
        When labels in :data:`GEARS_REQUIRED_MARKERS` are absent (listed in
        the message).

    Examples
    --------
    >>> from skpose.datasets import gears_joint_centers, GEARS_REQUIRED_MARKERS
    >>> try:
    ...     gears_joint_centers({"HeadTop": [[0.0, 1.7, 0.0]]})
    ... except ValueError as exc:
    ...     print(str(exc)[:62])
    the GEARS marker set needs markers that are missing: WaistLeft
    """
    _check_hip(hip)
    table = _marker_table(markers, marker_names)
    absent = [label for label in GEARS_REQUIRED_MARKERS if label not in table]
    if absent:
        raise ValueError(f"the GEARS marker set needs markers that are missing: {', '.join(absent)}")
    for optional in ("LShoulderTop", "RShoulderTop"):
        table.setdefault(optional, np.full_like(table["BackTop"], np.nan))
    positions, fallback = _gears.gears_joints(table, hip=hip)
    return Bunch(
        joints=positions,
        missing=~np.all(np.isfinite(positions), axis=2),
        fallback=fallback,
        joint_names=list(KINECT20.joint_names),
    )


def _check_hip(hip):
    if hip not in ("functional", "harrington"):
        raise ValueError(f"hip must be 'functional' or 'harrington', got {hip!r}.")


def _marker_table(markers, marker_names):
    if isinstance(markers, dict):
        table = {str(k): np.asarray(v, dtype=np.float64) for k, v in markers.items()}
    else:
        arr = np.asarray(markers, dtype=np.float64)
        if arr.ndim != 3 or arr.shape[2] != 3:
            raise ValueError(f"markers must have shape (n_frames, n_markers, 3), got {arr.shape}.")
        if marker_names is None or len(marker_names) != arr.shape[1]:
            raise ValueError("marker_names must give one label per marker column.")
        table = {}
        for k, label in enumerate(marker_names):
            table.setdefault(str(label), arr[:, k])  # a repeated label: the first one counts
    shapes = {v.shape for v in table.values()}
    if len(shapes) != 1 or len(next(iter(shapes))) != 2 or next(iter(shapes))[1] != 3:
        raise ValueError(f"every marker must have shape (n_frames, 3); got shapes {sorted(shapes)}.")
    return table


def read_bvh(
    path,
    *,
    units="cm",
    joint_map=None,
    frame_rate=None,
    view_angle=0.0,
    distance=2.5,
    sensor_height=1.0,
    floor=0.0,
    up="y",
    facing=None,
):
    """Read a BVH motion file as KINECT20 ground truth.

    The HIERARCHY (ROOT, JOINT, End Site, OFFSET, CHANNELS in any order) is
    parsed and the MOTION frames are run through forward kinematics (see
    ``docs/readers.rst``); joint positions are then picked by name
    (:data:`CMU_JOINT_MAP`) and placed in the Kinect skeleton space of a
    virtual sensor by :func:`to_sensor_space`.

    Parameters
    ----------
    path : str or path-like
    units : {"cm", "m", "mm", "in"} or float, default="cm"
        Length unit of the file's offsets and positions, or metres per unit.
        A rest skeleton outside 0.3-3 m tall triggers a warning.
    joint_map : dict, default=None
        Overrides of :data:`CMU_JOINT_MAP`: KINECT20 joint name -> BVH joint
        name, or a sequence of names tried in order; ``"A+B"`` is the
        midpoint of joints A and B, an End Site is ``"<parent>_End"`` and
        None leaves the joint unmapped. Matching ignores case and a
        ``namespace:`` prefix.
    frame_rate : float, default=None
        Resample to this rate (linear interpolation); None keeps the file's.
    view_angle, distance, sensor_height, floor, up, facing
        Placement of the virtual sensor, see :func:`to_sensor_space`.
        ``floor`` is in metres, after unit conversion.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        ``y`` (n_frames, 60) in Kinect skeleton space; ``missing``
        (n_frames, 20) unmapped joints; ``fallback`` (all False);
        ``joints_lab`` (n_frames, 20, 3) metres in the file's axes;
        ``bvh_positions`` (n_frames, n_bvh_joints, 3) metres, End Sites
        included; ``bvh_joint_names``; ``bvh_parents``; ``joint_sources``
        (which BVH name each KINECT20 joint came from); ``frame_rate``;
        ``original_frame_rate``; ``time``; ``transform``; ``joint_names``;
        ``filename``; ``DESCR``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        For a syntax error or truncated file, naming the file and line.

    Examples
    --------
    A hips-to-spine chain, 1 m tall, rotated 90 degrees about x in frame 2.
    It has no shoulders to tell where it faces, so ``facing`` says it:

    >>> import os, tempfile
    >>> from skpose.datasets import read_bvh
    >>> text = '''HIERARCHY
    ... ROOT Hips
    ... {
    ...   OFFSET 0 0 0
    ...   CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    ...   JOINT Spine
    ...   {
    ...     OFFSET 0 100 0
    ...     CHANNELS 3 Zrotation Xrotation Yrotation
    ...     End Site
    ...     {
    ...       OFFSET 0 10 0
    ...     }
    ...   }
    ... }
    ... MOTION
    ... Frames: 2
    ... Frame Time: 0.1
    ... 0 90 0 0 0 0 0 0 0
    ... 0 90 0 0 90 0 0 0 0
    ... '''
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "chain.bvh")
    ...     with open(path, "w") as f:
    ...         _ = f.write(text)
    ...     data = read_bvh(path, facing=[0, 0, -1])
    >>> data.frame_rate, data.bvh_joint_names
    (10.0, ['Hips', 'Spine', 'Spine_End'])
    >>> data.bvh_positions[1, 1].round(6).tolist()   # (0, 0.9, 0) + 1 m turned onto +z
    [0.0, 0.9, 1.0]
    >>> int(data.missing.sum(axis=1)[0])              # only HipCenter and Spine mapped
    18
    """
    scale = _unit_scale(units)
    lines, name = read_lines(path)
    joints, motion, frame_time = _bvh.parse_bvh(lines, name)
    positions = _bvh.forward_kinematics(joints, motion) * scale
    bvh_names = [j.name for j in joints]
    _warn_implausible_height(joints, scale, up, name)
    mapping = dict(CMU_JOINT_MAP)
    mapping.update(joint_map or {})
    kinect, sources = _bvh.map_joints(positions, bvh_names, mapping)
    extra = {"bvh_positions": positions}
    static = {
        "bvh_joint_names": bvh_names,
        "bvh_parents": [j.parent for j in joints],
        "joint_sources": sources,
        "filename": name,
        "DESCR": _BVH_DESCR,
    }
    placement = dict(
        view_angle=view_angle,
        distance=distance,
        sensor_height=sensor_height,
        floor=floor,
        up=up,
        facing=facing,
    )
    fallback = np.zeros(kinect.shape[:2], dtype=bool)
    return _mocap_bunch(kinect, fallback, 1.0 / frame_time, frame_rate, placement, extra, static)


def _unit_scale(units):
    if isinstance(units, str):
        if units not in _UNIT_SCALE:
            raise ValueError(f"units must be one of {sorted(_UNIT_SCALE)} or metres per unit, got {units!r}.")
        return _UNIT_SCALE[units]
    scale = float(units)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"units as a number is metres per unit and must be positive, got {units!r}.")
    return scale


def _warn_implausible_height(joints, scale, up, name):
    """Warn when the rest pose's extent along ``up`` is not a human's (wrong ``units``?)."""
    rest = np.zeros((len(joints), 3))
    for k, joint in enumerate(joints):
        rest[k] = joint.offset if joint.parent < 0 else rest[joint.parent] + joint.offset
    heights = (rest * scale) @ _UP_ROTATION[up][1]
    extent = float(heights.max() - heights.min())
    if len(joints) > 4 and not 0.3 <= extent <= 3.0:
        warnings.warn(
            f"{name}: the rest skeleton is {extent:.3g} m tall with units={scale:g} m per unit; "
            "check the units argument.",
            UserWarning,
            stacklevel=3,
        )


def _mocap_bunch(joints_lab, fallback, rate, frame_rate, placement, extra, static):
    """Resample, place in sensor space and assemble the ground-truth Bunch."""
    per_frame = {"joints_lab": joints_lab, "fallback": fallback, **extra}
    bunch = _bunch_at_rate(per_frame, rate, frame_rate, static)
    positions, transform = to_sensor_space(bunch.joints_lab, return_transform=True, **placement)
    bunch.update(
        y=flatten_skeleton(positions),
        missing=~np.all(np.isfinite(positions), axis=2),
        transform=transform,
        joint_names=list(KINECT20.joint_names),
    )
    bunch.fallback &= ~bunch.missing
    return bunch


def _bunch_at_rate(per_frame, rate, frame_rate, static):
    if frame_rate is not None:
        per_frame = {k: resample(v, rate, frame_rate) for k, v in per_frame.items()}
    new_rate = float(rate if frame_rate is None else frame_rate)
    n = len(next(iter(per_frame.values())))
    return Bunch(
        **per_frame,
        **static,
        frame_rate=new_rate,
        original_frame_rate=float(rate),
        time=np.arange(n) / new_rate,
    )


# --------------------------------------------------------------------------- placement, resampling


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
    if up not in _UP_ROTATION:
        raise ValueError(f"up must be one of {sorted(_UP_ROTATION)}, got {up!r}.")
    arr = np.asarray(positions, dtype=np.float64)
    pos = arr.reshape(arr.shape[0], -1, 3) if arr.ndim == 2 else arr
    if pos.ndim != 3 or pos.shape[1:] != (_N, 3):
        raise ValueError(f"positions must have shape (n_frames, 60) or (n_frames, 20, 3), got {arr.shape}.")
    upright = pos @ _UP_ROTATION[up].T
    if facing is None:
        forward = _facing(upright)
    else:
        forward = _UP_ROTATION[up] @ np.asarray(facing, dtype=np.float64).reshape(3)
        if np.hypot(forward[0], forward[2]) < 1e-9:
            raise ValueError(f"facing must have a horizontal component, got {facing!r}.")
    yaw = np.pi - _heading(forward) + np.deg2rad(view_angle)
    c, s = np.cos(yaw), np.sin(yaw)
    rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]) @ _UP_ROTATION[up]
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
    if not (frame_rate > 0 and new_frame_rate > 0):
        raise ValueError(f"frame rates must be positive, got {frame_rate} and {new_frame_rate}.")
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


# --------------------------------------------------------------------------- descriptions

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

_C3D_DESCR = """Optical motion capture read from C3D.

markers: laboratory frame, metres, NaN where the file's residual is negative.
With the GEARS marker set, y holds KINECT20 joint centres estimated from the
markers (see docs/readers.rst), placed in the Kinect skeleton space of a
virtual sensor (transform); missing flags joints that could not be computed,
fallback those estimated with a fallback formula.
"""

_BVH_DESCR = """Motion read from BVH, by forward kinematics of the hierarchy.

y holds the KINECT20 joints picked by name (joint_sources), placed in the
Kinect skeleton space of a virtual sensor (transform); missing flags joints
the joint map could not find.
"""
