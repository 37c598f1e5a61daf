"""Training pairs from two recordings of one motion: a depth tracker and motion capture.

:func:`pair_recordings` lines up a tracker recording and a motion-capture
recording made at the same time -- different clocks and rates, different
coordinate frames, a marker system that gives only some joints -- and returns
``X`` and ``y`` for ``fit``, as the paper's training data were made (Sec. 4:
"motion capture ... as ground truth", recorded together with the Kinect).
Steps: the clock (:mod:`._clock`), resampling onto the tracker's timestamps,
the rigid registration (:mod:`._rigid`), optional per-joint surface offsets,
and marker-swap flags.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from numbers import Real

import numpy as np
from scipy.optimize import minimize
from sklearn.utils._param_validation import Interval

from .._params import PAIR, POSITIVE, SKELETON, check_pair, validate_args
from .._skeleton import Skeleton, get_skeleton, registered_skeletons
from ._clock import check_timestamps, estimate_clock, interpolate, motion_signal
from ._rigid import robust_rigid_fit, rotation_angle

__all__ = ["pair_recordings", "PairingReport", "default_joint_map"]

_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}

# Marker-system spellings of joint centres, by body part (normalised: lower case, letters and digits).
_PARTS = {
    "Shoulder": ("shoulder", "sho", "shoul", "shldr", "sjc"),
    "Elbow": ("elbow", "elb", "ejc"),
    "Wrist": ("wrist", "wri", "wrt", "wra", "wrb", "wjc"),
    "Hand": ("hand", "hnd", "fin"),
    "Hip": ("hip", "hjc", "femur"),
    "Knee": ("knee", "kne", "kjc"),
    "Ankle": ("ankle", "ank", "ajc"),
    "Foot": ("foot", "toe", "ftc"),
}
_SIDES = {"Left": ("l", "left", "lt"), "Right": ("r", "right", "rt")}
_CENTRE = {
    "HipCenter": ("pelvis", "hipcenter", "hipcentre", "root", "spinebase", "midhip", "pjc"),
    "SpineBase": ("pelvis", "hipcenter", "hipcentre", "root", "spinebase", "midhip", "pjc"),
    "Head": ("head", "headcenter", "headcentre", "hjchead"),
    "ShoulderCenter": ("shouldercenter", "shouldercentre", "thorax", "neck", "c7jc"),
    "SpineShoulder": ("spineshoulder", "shouldercenter", "shouldercentre", "thorax", "c7jc"),
}


def _nanmedian(a, axis=None):
    """``np.nanmedian`` that gives NaN for an all-NaN slice without a warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(a, axis=axis)


def _norm(name):
    return re.sub(r"[^a-z0-9]", "", str(name).lower())


def default_joint_map(names, skeleton="kinect20"):
    """Mocap names -> skeleton joints for the common joint-centre spellings among ``names``.

    ``LSHO``, ``LeftShoulder``, ``l_shoulder``, ``ShoulderLeft`` and
    ``LShoulder`` all map to ``ShoulderLeft``; ``PELVIS``/``root`` to the
    root; a skeleton's own joint names map to themselves. Names that match
    nothing are left out.

    Examples
    --------
    >>> from skpose.datasets import default_joint_map
    >>> default_joint_map(["LSHO", "r_elbow", "RightWrist", "LKNE", "CLUB"])
    {'LSHO': 'ShoulderLeft', 'r_elbow': 'ElbowRight', 'RightWrist': 'WristRight', 'LKNE': 'KneeLeft'}
    """
    sk = get_skeleton(skeleton)
    table = {}
    for joint in sk.joint_names:
        table.setdefault(_norm(joint), joint)
    for part, spellings in _PARTS.items():
        for side, prefixes in _SIDES.items():
            joint = part + side
            if joint not in sk.joint_names:
                continue
            for s in spellings:
                for p in prefixes:
                    table.setdefault(p + s, joint)
                    table.setdefault(s + p, joint)
    for joint, spellings in _CENTRE.items():
        if joint in sk.joint_names:
            for s in spellings:
                table.setdefault(s, joint)
    out, used = {}, set()
    for name in names:
        joint = table.get(_norm(name))
        if joint is not None and joint not in used:
            out[str(name)] = joint
            used.add(joint)
    return out


@dataclass
class PairingReport:
    """What :func:`pair_recordings` did, and how well it fits.

    Attributes
    ----------
    offset, rate : float
        The clock: ``t_tracker = offset + rate * t_mocap`` (seconds).
    offset_frames : float
        ``offset`` in tracker frames.
    confidence : float
        Normalised correlation of the two motion signals at the clock found (1 = identical shape).
    margin : float
        ``confidence`` minus the best correlation at any other offset (0.5 s or more away):
        near 0 means another offset fits about as well (a repetitive motion; check the plot).
    rotation : ndarray of shape (3, 3)
    translation : ndarray of shape (3,)
        ``sensor = rotation @ mocap + translation`` (metres).
    rotation_deg : float
        Angle of ``rotation``.
    joint_map : dict
        Mocap name -> skeleton joint used.
    residual : dict
        Median distance (m) of each mapped joint to the tracker's, after the fit.
    trimmed_joints : list of str
        Joints the rigid fit ignored as systematically off.
    surface_offsets : dict
        Joint -> constant offset (m) in the segment's frame (``surface_offsets=True``).
    flagged_frames : ndarray of int
        Rows (of the returned arrays) where mocap segment lengths jump (marker swaps).
    rows : ndarray of int
        Tracker frames the returned rows come from (those inside the mocap's time span).
    signals : dict
        ``t``, ``tracker`` and ``mocap`` (the motion signal on the tracker's clock),
        for :func:`skpose.plotting.plot_pairing`.
    """

    offset: float
    rate: float
    offset_frames: float
    confidence: float
    margin: float
    rotation: np.ndarray
    translation: np.ndarray
    rotation_deg: float
    joint_map: dict
    residual: dict
    trimmed_joints: list
    surface_offsets: dict
    flagged_frames: np.ndarray
    rows: np.ndarray
    n_good: int
    signals: dict = field(default_factory=dict, repr=False)

    def summary(self):
        """A readable account of the pairing."""
        lines = [
            f"clock: t_tracker = {self.offset:+.4f} s + {self.rate:.5f} * t_mocap "
            f"({self.offset_frames:+.2f} tracker frames)",
            f"correlation of the motion signals: {self.confidence:.3f} (margin over the next best "
            f"offset {self.margin:.3f}{'; low, check the plot' if self.margin < 0.05 else ''})",
            f"rotation mocap -> sensor: {self.rotation_deg:.2f} deg, translation "
            f"({', '.join(f'{v:+.3f}' for v in self.translation)}) m",
            f"rows: {len(self.rows)} in the overlap, {self.n_good} good, {len(self.flagged_frames)} flagged "
            "as marker swaps",
            "median distance to the tracker's joint after the fit:",
        ]
        for joint, value in self.residual.items():
            mark = " (ignored by the fit)" if joint in self.trimmed_joints else ""
            lines.append(f"  {joint:16s}{100 * value:6.1f} cm{mark}")
        if self.surface_offsets:
            lines.append("surface offsets (segment frame, cm): " + ", ".join(
                f"{j} {np.linalg.norm(v) * 100:.1f}" for j, v in self.surface_offsets.items()))  # fmt: skip
        return "\n".join(lines)

    def __str__(self):
        return self.summary()


def _skeleton_for(n_joints):
    for sk in registered_skeletons().values():
        if sk.n_joints == n_joints:
            return sk
    raise ValueError(f"No registered skeleton has {n_joints} joints; pass skeleton=.")


def _get(obj, key):
    if isinstance(obj, dict):
        return obj.get(key)
    return getattr(obj, key, None)


def _tracker_arrays(tracker, skeleton):
    """(timestamps, positions (n, J, 3), confidences (n, J), skeleton) from a recording or a tuple."""
    if isinstance(tracker, (tuple, list)):
        if len(tracker) not in (2, 3):
            raise TypeError("tracker must be a recording (read_recording) or (timestamps, positions[, confidences]).")
        t, pos = tracker[0], np.asarray(tracker[1], dtype=np.float64)
        conf = None if len(tracker) == 2 else np.asarray(tracker[2], dtype=np.float64)
        name = None
    else:
        X, t = _get(tracker, "X"), _get(tracker, "time")
        if X is None or t is None:
            raise TypeError("tracker must have 'X' and 'time' (a read_recording result) or be a tuple "
                            "(timestamps, positions[, confidences]).")  # fmt: skip
        pos, conf, name = np.asarray(X, dtype=np.float64), None, _get(tracker, "skeleton")
    t = check_timestamps(t, "tracker")
    if pos.ndim == 3:
        if pos.shape[2] == 4:
            pos, conf = pos[..., :3], pos[..., 3] if conf is None else conf
        n_joints = pos.shape[1]
    elif pos.ndim == 2:
        sk = get_skeleton(skeleton if skeleton is not None else name) if (skeleton or name) else None
        n_joints = sk.n_joints if sk is not None else (pos.shape[1] // 4 if pos.shape[1] % 4 == 0 and
                                                         pos.shape[1] // 4 in (20, 25, 32) else pos.shape[1] // 3)  # fmt: skip
        if pos.shape[1] == 4 * n_joints:
            conf = pos[:, 3 * n_joints :] if conf is None else conf
            pos = pos[:, : 3 * n_joints]
        if pos.shape[1] != 3 * n_joints:
            raise ValueError(f"tracker positions have {pos.shape[1]} columns; expected 3 J or 4 J.")
        pos = pos.reshape(len(pos), n_joints, 3)
    else:
        raise ValueError(f"tracker positions must be (n, J, 3) or (n, 3 J | 4 J) rows, got shape {pos.shape}.")
    if len(pos) != len(t):
        raise ValueError(f"tracker has {len(t)} timestamps but {len(pos)} frames.")
    if skeleton is None:
        skeleton = name if name is not None else _skeleton_for(n_joints)
    sk = get_skeleton(skeleton)
    if sk.n_joints != pos.shape[1]:
        raise ValueError(f"tracker has {pos.shape[1]} joints but skeleton {sk.name!r} has {sk.n_joints}.")
    conf = np.ones(pos.shape[:2]) if conf is None else np.asarray(conf, dtype=np.float64).reshape(pos.shape[:2])
    pos = pos.copy()
    pos[np.all(pos == 0.0, axis=2)] = np.nan  # a tracker's (0, 0, 0) means "not tracked"
    return t, pos, conf, sk


def _mocap_arrays(mocap):
    """(timestamps, names, positions (n, K, 3)) from a reader's Bunch or a tuple."""
    if isinstance(mocap, (tuple, list)):
        if len(mocap) == 2 and isinstance(mocap[1], dict):
            t, table = mocap
            names = list(table)
            pos = np.stack([np.asarray(table[n], dtype=np.float64) for n in names], axis=1) if names else None
        elif len(mocap) == 3:
            t, pos, names = mocap[0], np.asarray(mocap[1], dtype=np.float64), list(mocap[2])
        else:
            raise TypeError("mocap must be a reader's result, (timestamps, {name: (n, 3)}) or "
                            "(timestamps, positions (n, K, 3), names).")  # fmt: skip
    else:
        t = _get(mocap, "time")
        if _get(mocap, "joints_lab") is not None:
            pos, names = np.asarray(_get(mocap, "joints_lab"), dtype=np.float64), list(_get(mocap, "joint_names"))
        elif _get(mocap, "markers") is not None:
            pos, names = np.asarray(_get(mocap, "markers"), dtype=np.float64), list(_get(mocap, "marker_names"))
        else:
            raise TypeError("mocap must have 'time' and 'joints_lab' or 'markers' (read_c3d, read_bvh), or be a "
                            "tuple (timestamps, {name: (n, 3)}).")  # fmt: skip
    t = check_timestamps(t, "mocap")
    if pos is None or pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[1] != len(names):
        raise ValueError("mocap positions must be (n_frames, n_names, 3), one (n_frames, 3) array a name.")
    if len(pos) != len(t):
        raise ValueError(f"mocap has {len(t)} timestamps but {len(pos)} frames.")
    return t, names, pos


def _segment_frames(pos, sk, joints):
    """An orthonormal frame (n, K, 3, 3) for each joint's segment: the bone to it, then the body's left-right."""
    parents = np.array(sk.parents)
    pairs = sk.mirror_pairs
    across = pos[:, pairs[0, 1]] - pos[:, pairs[0, 0]] if len(pairs) else np.tile([1.0, 0, 0], (len(pos), 1))
    frames = np.full((len(pos), len(joints), 3, 3), np.nan)
    for k, j in enumerate(joints):
        if parents[j] >= 0:
            e1 = pos[:, j] - pos[:, parents[j]]
        else:
            child = int(np.flatnonzero(parents == j)[0])
            e1 = pos[:, child] - pos[:, j]
        e1 = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
        e2 = across - np.sum(across * e1, axis=1, keepdims=True) * e1
        e2 = e2 / np.linalg.norm(e2, axis=1, keepdims=True)
        frames[:, k] = np.stack([e1, e2, np.cross(e1, e2)], axis=2)
    return frames


def _swap_frames(t_m, mocap, sk, joints, tolerance):
    """Mocap frames where a segment length (between mapped joints along the tree) is far from its median."""
    parents = sk.parents
    index = {j: k for k, j in enumerate(joints)}
    bad = np.zeros(len(t_m), dtype=bool)
    for k, j in enumerate(joints):
        p = parents[j]
        while p >= 0 and p not in index:
            p = parents[p]
        if p < 0:
            continue
        length = np.linalg.norm(mocap[:, k] - mocap[:, index[p]], axis=1)
        med = _nanmedian(length)
        spread = 1.4826 * _nanmedian(np.abs(length - med))
        with np.errstate(invalid="ignore"):
            bad |= np.abs(length - med) > max(tolerance, 6.0 * spread)
    return bad


@validate_args({
    "tracker": "no_validation", "mocap": "no_validation", "joint_map": [dict, None],
    "skeleton": SKELETON + [None], "mocap_units": [Real, str], "rate_range": PAIR,
    "max_offset": POSITIVE + [None], "min_overlap": [Interval(Real, 0, 1, closed="right")],
    "vertical_only": ["boolean"], "up": [Interval(Real, 0, 2, closed="both")],
    "surface_offsets": ["boolean"], "trim": [Interval(Real, 0, 0.9, closed="both")],
    "swap_tolerance": POSITIVE, "refine": ["boolean"],
})  # fmt: skip
def pair_recordings(
    tracker,
    mocap,
    *,
    joint_map=None,
    skeleton=None,
    mocap_units="m",
    rate_range=(0.98, 1.02),
    max_offset=None,
    min_overlap=0.5,
    vertical_only=False,
    up=1,
    surface_offsets=False,
    trim=0.2,
    swap_tolerance=0.05,
    refine=True,
):
    """Pair a tracker recording with motion capture of the same motion: ``X``, ``y`` for ``fit``.

    1. **Clock.** The overall joint speed of the mapped joints is computed in
       both recordings (it does not depend on the coordinate frame); its
       normalised cross-correlation over a grid of rate ratios gives
       ``t_tracker = offset + rate * t_mocap`` to a tracker frame, refined
       below a frame by a continuous search (``refine`` then also minimises
       the joints' distance after registration).
    2. **Resampling.** The mocap is interpolated linearly at the tracker's
       timestamps; rows outside the mocap's time span are dropped (never
       extrapolated).
    3. **Registration.** A rigid transform, mocap lab frame to the tracker's
       sensor space, by Kabsch's method with trimming: the worst ``trim``
       of the points and joints that sit systematically off are left out,
       and the rotation is fitted to each joint's motion about its mean, so
       a tracker's constant per-joint bias (knees placed deeper, say) does
       not tilt it. ``y`` is the mocap in sensor space, NaN for joints
       without a counterpart.
    4. **Checks.** Frames whose mocap segment lengths jump (marker swaps)
       are flagged; rows without at least 3 known joints, flagged rows and
       rows whose fit is far worse than typical are ``False`` in ``good``.

    Parameters
    ----------
    tracker : Bunch or tuple
        A tracker recording (:func:`read_recording`: ``X`` and ``time``), or
        ``(timestamps, positions)`` / ``(timestamps, positions,
        confidences)`` with positions ``(n, J, 3)`` or rows ``(n, 3 J | 4 J)``.
    mocap : Bunch or tuple
        Motion capture: a :func:`read_c3d` / :func:`read_bvh` result (its
        ``joints_lab`` with ``joint_names``, or ``markers`` with
        ``marker_names``, and ``time``), ``(timestamps, {name: (n, 3)})`` or
        ``(timestamps, positions (n, K, 3), names)``, on its own clock and in
        its own frame.
    joint_map : dict, default=None
        Mocap name -> skeleton joint. None: :func:`default_joint_map` of the
        mocap's names.
    skeleton : str or Skeleton, default=None
        The tracker's skeleton; None: the recording's, or the registered one
        with that many joints.
    mocap_units : {"m", "cm", "mm"} or float, default="m"
        The mocap's length unit (or metres per unit).
    rate_range : (float, float), default=(0.98, 1.02)
        Rate ratios ``rate`` searched (the mocap's clock against the tracker's).
        Widen it when a rate is only known roughly.
    max_offset : float, default=None
        Largest clock offset searched, seconds; None: any that leaves
        ``min_overlap`` in common.
    min_overlap : float, default=0.5
        Least time in common, as a fraction of the shorter recording.
    vertical_only : bool, default=False
        Rotate about the vertical only (both frames level, axis ``up``).
    up : {0, 1, 2}, default=1
        The vertical axis of both frames when ``vertical_only`` (1: y up, as Kinect).
    surface_offsets : bool, default=False
        The mocap gives body-surface targets, not joint centres: estimate one
        constant offset a joint in its segment's frame (the bone to the joint
        and the body's left-right direction, from the tracker) and add it to ``y``.
        The offset is measured against the tracker, so it absorbs the
        tracker's average error of that joint, too.
    trim : float, default=0.2
        Fraction of points left out of each refit of the registration.
    swap_tolerance : float, default=0.05
        Metres a mocap segment length may stray from its median (or six
        robust spreads, if more) before the frame is flagged.
    refine : bool, default=True
        Refine the clock by the joints' distance after registration.

    Returns
    -------
    X : ndarray of shape (n_rows, 4 J)
        Tracker rows (positions then confidences) inside the mocap's span.
    y : ndarray of shape (n_rows, 3 J)
        Ground truth in the tracker's sensor space; NaN for unmapped joints
        and where the mocap lost a joint.
    good : ndarray of shape (n_rows,) of bool
        Rows fit for training.
    report : PairingReport
        The clock, the transform, residuals and flags; ``print(report)``.

    Raises
    ------
    ValueError
        Timestamps not increasing, no overlap in time, fewer than 3 mapped
        joints, a joint map naming an unknown joint or mocap name, a mocap
        whose mapped joints are all NaN.

    Examples
    --------
    The same motion seen by a tracker (30 Hz) and, 1.5 s later on its own
    clock, by a 120 Hz mocap in a frame turned 40 degrees. Both clocks run at
    the same rate here, so ``rate_range=(1, 1)``:

    >>> import numpy as np
    >>> from skpose.datasets import make_swings, pair_recordings
    >>> swing = make_swings(n_sequences=1, random_state=0)
    >>> t = np.arange(len(swing.X)) / 30.0
    >>> truth = swing.y.reshape(-1, 20, 3)
    >>> t_m = np.arange(0.0, t[-1], 1 / 120.0)
    >>> c, s = np.cos(np.radians(40)), np.sin(np.radians(40))
    >>> lab = np.stack([np.interp(t_m, t, truth[:, j, a]) for j in range(20) for a in range(3)], 1)
    >>> lab = lab.reshape(-1, 20, 3) @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]).T
    >>> names = ["ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight",
    ...          "WristRight", "HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight"]
    >>> from skpose import KINECT20
    >>> mocap = (t_m - 1.5, {n: lab[:, KINECT20.index(n)] for n in names})
    >>> X, y, good, report = pair_recordings((t, swing.X), mocap, rate_range=(1, 1))
    >>> X.shape, y.shape
    ((..., 80), (..., 60))
    >>> abs(report.offset - 1.5) < 1 / 30      # within a tracker frame
    True
    >>> round(report.rotation_deg)
    38

    The rotation is 2 degrees off, not for want of data: with the exact
    skeleton as the tracker it comes out at 40.0. One 9-second swing is
    short, and the simulated tracker's errors depend on the pose, so they
    tilt the fit; over ten such swings the error ranged from 2 to 14 degrees.
    Longer recordings with varied poses pin it down
    (``benchmarks/paired.py``: four swings a session).

    >>> int(np.isfinite(y[0]).sum())      # 12 joints x 3 known, the rest NaN
    36
    """
    t_a, pos_a, conf_a, sk = _tracker_arrays(tracker, skeleton)
    t_b, names, pos_b = _mocap_arrays(mocap)
    scale = _UNITS.get(mocap_units) if isinstance(mocap_units, str) else float(mocap_units)
    if scale is None:
        raise ValueError(f"Unknown mocap_units {mocap_units!r}; use 'm', 'cm', 'mm' or metres per unit.")
    pos_b = pos_b * scale
    lo, hi = check_pair(rate_range, "rate_range", low=1e-6)

    if joint_map is None:
        joint_map = default_joint_map(names, sk)
    unknown_joints = sorted({str(j) for j in joint_map.values()} - set(sk.joint_names))
    if unknown_joints:
        raise ValueError(f"joint_map names joints {unknown_joints} that skeleton {sk.name!r} does not have; "
                         f"its joints are {list(sk.joint_names)}.")  # fmt: skip
    unknown_names = sorted(set(map(str, joint_map)) - set(map(str, names)))
    if unknown_names:
        raise ValueError(f"joint_map names mocap joints {unknown_names} that the mocap does not have; "
                         f"it has {names}.")  # fmt: skip
    if len(set(joint_map.values())) != len(joint_map):
        raise ValueError("joint_map maps two mocap names onto the same skeleton joint.")
    if len(joint_map) < 3:
        raise ValueError(
            f"Only {len(joint_map)} mocap joints are mapped to skeleton joints ({joint_map}); a rigid "
            "registration needs at least 3. Pass joint_map={mocap name: skeleton joint}."
        )
    order = sorted(joint_map, key=lambda n: sk.index(joint_map[n]))
    joints = [sk.index(joint_map[n]) for n in order]
    m = pos_b[:, [names.index(n) for n in order]]
    if not np.isfinite(m).any():
        raise ValueError("Every mapped mocap joint is NaN in every frame: nothing to pair.")
    a = pos_a[:, joints]
    # an inferred joint (confidence 0) is often far off, in a pose-dependent way: no say in the fit
    c = conf_a[:, joints]
    if not np.isfinite(a).any():
        raise ValueError("The tracker has none of the mapped joints in any frame.")

    dt = float(np.median(np.diff(t_a)))
    sigma = 1.5 * dt
    s_a, s_b = motion_signal(t_a, a, sigma), motion_signal(t_b, m, sigma)
    clock = estimate_clock(t_a, s_a, t_b, s_b, rate_range=(lo, hi), max_offset=max_offset, min_overlap=min_overlap)
    offset, rate = clock.offset, clock.rate

    up_vec = np.eye(3)[int(up)] if vertical_only else None

    def resampled(off, r):
        t_m = (t_a - off) / r
        rows = np.flatnonzero((t_m >= t_b[0] - 1e-9) & (t_m <= t_b[-1] + 1e-9))
        return rows, interpolate(t_b, m, t_m[rows])

    def fit(off, r):
        rows, mm = resampled(off, r)
        if len(rows) < 4:
            raise ValueError("The recordings do not overlap in time once their clocks are aligned.")
        return rows, mm, robust_rigid_fit(mm, a[rows], weights=c[rows], trim=trim, up=up_vec)

    rows, mm, rigid = fit(offset, rate)
    if refine:
        w_joint = rigid.weights.sum(axis=0) > 0

        def cost(q):
            off, r = offset + q[0] * dt, rate * (1 + q[1] * 1e-4)
            if not lo - 1e-12 <= r <= hi + 1e-12:
                return np.inf
            rr, m2 = resampled(off, r)
            if len(rr) < 0.5 * len(rows):
                return np.inf
            res = np.linalg.norm(a[rr][:, w_joint] - (m2[:, w_joint] @ rigid.rotation.T + rigid.translation), axis=2)
            res = res[np.isfinite(res)]
            return float(np.mean(np.sort(res)[: max(1, int((1 - trim) * res.size))])) if res.size else np.inf

        fixed_rate = hi <= lo
        q0 = np.zeros(1 if fixed_rate else 2)
        f = (lambda q: cost([q[0], 0.0])) if fixed_rate else cost
        res = minimize(f, q0, method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-8, "maxiter": 300})
        if res.fun < f(q0):
            offset = offset + res.x[0] * dt
            rate = rate if fixed_rate else rate * (1 + res.x[1] * 1e-4)
            rows, mm, rigid = fit(offset, rate)

    R, tr = rigid.rotation, rigid.translation
    y_known = mm @ R.T + tr
    offsets = {}
    if surface_offsets:
        for _ in range(3):
            frames = _segment_frames(pos_a[rows], sk, joints)
            delta = a[rows] - y_known  # sensor space, joint centre minus target
            local = np.einsum("fkcd,fkc->fkd", frames, delta)  # in the segment's frame
            d = _nanmedian(local, axis=0)
            shift = np.einsum("fkcd,kd->fkc", frames, d)
            shift = np.where(np.isfinite(shift), shift, d @ np.eye(3))  # frame lost: keep its typical size
            rigid = robust_rigid_fit(mm + shift @ R, a[rows], weights=c[rows], trim=trim, up=up_vec)
            R, tr = rigid.rotation, rigid.translation
            y_known = mm @ R.T + tr + shift
        offsets = {sk.joint_names[j]: d[k] for k, j in enumerate(joints)}

    n_rows = len(rows)
    y = np.full((n_rows, sk.n_joints, 3), np.nan)
    y[:, joints] = y_known
    X = np.concatenate([np.where(np.isfinite(pos_a[rows]), pos_a[rows], 0.0).reshape(n_rows, -1), conf_a[rows]],
                       axis=1)  # fmt: skip
    X[:, : 3 * sk.n_joints][~np.isfinite(pos_a[rows]).reshape(n_rows, -1)] = np.nan

    swap_native = _swap_frames(t_b, m, sk, joints, swap_tolerance)
    t_m = (t_a[rows] - offset) / rate
    i = np.clip(np.searchsorted(t_b, t_m, side="right") - 1, 0, len(t_b) - 2)
    flagged = swap_native[i] | swap_native[i + 1]
    residual = np.linalg.norm(a[rows] - y_known, axis=2)
    frame_res = _nanmedian(np.where(np.isfinite(residual), residual, np.nan), axis=1) if n_rows else np.zeros(0)
    typical = _nanmedian(frame_res)
    n_known = np.isfinite(y_known).all(axis=2).sum(axis=1)
    with np.errstate(invalid="ignore"):
        good = (n_known >= 3) & ~flagged & ~(frame_res > 3.0 * typical) & np.isfinite(frame_res)

    trimmed = [sk.joint_names[j] for k, j in enumerate(joints) if rigid.weights[:, k].sum() == 0]
    per_joint = {sk.joint_names[j]: float(_nanmedian(residual[:, k])) for k, j in enumerate(joints)}
    t_grid = t_a[rows]
    report = PairingReport(
        offset=float(offset),
        rate=float(rate),
        offset_frames=float(offset / dt),
        confidence=clock.confidence,
        margin=clock.margin,
        rotation=R,
        translation=tr,
        rotation_deg=rotation_angle(R),
        joint_map={n: joint_map[n] for n in order},
        residual=per_joint,
        trimmed_joints=trimmed,
        surface_offsets=offsets,
        flagged_frames=np.flatnonzero(flagged),
        rows=rows,
        n_good=int(good.sum()),
        signals={"t": t_a, "tracker": s_a, "mocap": interpolate(t_b, s_b, (t_a - offset) / rate),
                 "t_rows": t_grid, "residual": frame_res},  # fmt: skip
    )
    return X, y.reshape(n_rows, -1), good, report
