"""Readers for motion capture: C3D (with the GEARS golf marker set) and BVH.

Both give ground truth ``y`` of 60 columns placed in the Kinect skeleton space
of a virtual sensor (:func:`~skpose.datasets.to_sensor_space`); see ``docs/readers.rst``.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
from sklearn.utils import Bunch
from sklearn.utils._param_validation import StrOptions

from .._params import PATH, POSITIVE, validate_args
from .._skeleton import KINECT20
from .._validation import flatten_skeleton
from . import _bvh, _gears
from ._c3d import load_c3d
from ._placement import PLACEMENT_PARAMS, UP_ROTATION, resample, to_sensor_space
from ._read_text import read_lines

__all__ = ["read_c3d", "read_bvh", "gears_joint_centers", "CMU_JOINT_MAP", "GEARS_REQUIRED_MARKERS"]

CMU_JOINT_MAP = _bvh.CMU_JOINT_MAP
GEARS_REQUIRED_MARKERS = _gears.REQUIRED_MARKERS

_UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}

_HIP = [StrOptions({"functional", "harrington"})]


@validate_args({
    "path": PATH,
    "marker_set": [StrOptions({"gears"}), None],
    "frame_rate": POSITIVE + [None],
    "hip": _HIP,
    **PLACEMENT_PARAMS,
})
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


@validate_args({"markers": [dict, "array-like"], "marker_names": ["array-like", None], "hip": _HIP})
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


@validate_args({
    "path": PATH,
    "units": [StrOptions(set(_UNIT_SCALE)), *POSITIVE],
    "joint_map": [dict, None],
    "frame_rate": POSITIVE + [None],
    **PLACEMENT_PARAMS,
})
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
    return _UNIT_SCALE[units] if isinstance(units, str) else float(units)


def _warn_implausible_height(joints, scale, up, name):
    """Warn when the rest pose's extent along ``up`` is not a human's (wrong ``units``?)."""
    rest = np.zeros((len(joints), 3))
    for k, joint in enumerate(joints):
        rest[k] = joint.offset if joint.parent < 0 else rest[joint.parent] + joint.offset
    heights = (rest * scale) @ UP_ROTATION[up][1]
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
