"""Joint centres of the KINECT20 skeleton from the GEARS golf marker set.

Every formula works in body-fixed frames built from the markers, so it does
not depend on how the laboratory axes are laid out. Joint centres are where
the Kinect tracker puts its joints: inside the body, at the joint's centre of
rotation, not on the skin. ``docs/readers.rst`` tabulates the formulas.
"""

from __future__ import annotations

import numpy as np

from .._skeleton import KINECT20

# Distance from a lateral epicondyle / malleolus marker to the joint centre
# along the flexion axis: half a typical adult male joint width (elbow 6.6 cm,
# knee 9.6 cm, ankle 7 cm) plus a 7 mm marker radius. Plug-in Gait asks for
# these widths to be measured on the subject; GEARS files carry none.
ELBOW_OFFSET = 0.040
KNEE_OFFSET = 0.055
ANKLE_OFFSET = 0.042

# Harrington et al. (2007), J. Biomech. 40:595-602, pelvis-width/depth
# regression of the hip joint centre (metres, origin mid-ASIS).
HARRINGTON = {"posterior": (0.24, 0.0099), "inferior": (0.30, 0.0109), "lateral": (0.33, 0.0073)}

# The functional hip fit may move the regression's estimate this far at most,
# and needs this many frames of knee motion.
FUNCTIONAL_TOLERANCE = 0.05
FUNCTIONAL_MIN_FRAMES = 30

DEFAULT_HAND_LENGTH = 0.08  # wrist to mid-palm, ~0.045 of stature

# (lateral, forward, up) of the shoulder centre from ShoulderBack when no
# frame shows ShoulderTop on either side: the left side's mean offset on the
# GEARS swing, rounded.
DEFAULT_SHOULDER_OFFSET = np.array([0.0, 0.07, 0.03])

SIDES = (("L", "Left", 1.0), ("R", "Right", -1.0))  # flexion signs of the elbows

GRIP_PREFIX = "Marker_3:"
PELVIS = ("WaistLeft", "WaistRight", "WaistLBack", "WaistRBack")
HEAD = ("HeadTop", "HeadFront", "HeadSide")

#: Labels without which no fallback can stand in.
REQUIRED_MARKERS = (
    *PELVIS,
    "BackTop",
    *HEAD,
    "LShoulderBack",
    "RShoulderBack",
    "LElbowOut",
    "RElbowOut",
    "LWristTop",
    "RWristTop",
    "LKneeOut",
    "RKneeOut",
    "LAnkleOut",
    "RAnkleOut",
    "LToeIn",
    "LToeOut",
    "RToeIn",
    "RToeOut",
)


def _unit(v):
    """Unit vectors along the last axis; zero or NaN vectors give NaN."""
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, v / norm, np.nan)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _reject(v, axis):
    """Component of ``v`` perpendicular to the unit vector ``axis``."""
    return v - _dot(v, axis)[..., None] * axis


def _nanmedian(values):
    """Median of the finite entries, or NaN when there are none (no warning)."""
    values = np.asarray(values, dtype=np.float64)
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else float("nan")


def _kabsch(source, target):
    """Rotations and translations with ``R @ source_k + t ~= target_k``, per frame.

    ``source``, ``target``: (n, k, 3). Returns R (n, 3, 3), t (n, 3).
    """
    sc, tc = source.mean(axis=1), target.mean(axis=1)
    h = np.einsum("nki,nkj->nij", source - sc[:, None], target - tc[:, None])
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(np.einsum("nji,nkj->nik", vt, u)))
    fix = np.ones((len(d), 3))
    fix[:, 2] = d
    rot = np.einsum("nji,nj,nkj->nik", vt, fix, u)
    return rot, tc - np.einsum("nij,nj->ni", rot, sc)


def fill_rigid(markers, names):
    """Fill gaps of markers on one rigid body from its other visible markers.

    The cluster's shape is the mean over frames where all of ``names`` are
    visible (after aligning those frames); a frame with at least three
    visible markers of the cluster gets its missing ones by a least-squares
    rigid fit (Kabsch) of that shape. Frames with fewer stay NaN.

    Parameters
    ----------
    markers : dict of str to ndarray of shape (n_frames, 3)
        Modified in place: filled positions replace NaN.
    names : sequence of str
        Labels of markers on one rigid body.

    Returns
    -------
    filled : dict of str to ndarray of shape (n_frames,) of bool
        Frames where each marker was filled.
    """
    cloud = np.stack([markers[n] for n in names], axis=1)  # (n, k, 3)
    visible = np.all(np.isfinite(cloud), axis=2)
    filled = {n: np.zeros(len(cloud), dtype=bool) for n in names}
    complete = np.flatnonzero(visible.all(axis=1))
    if complete.size == 0 or len(names) < 4:
        return filled
    first = np.repeat(cloud[complete[:1]], complete.size, axis=0)
    rot, shift = _kabsch(cloud[complete], first)
    aligned = np.einsum("nij,nkj->nki", rot, cloud[complete]) + shift[:, None]
    shape = aligned.mean(axis=0)
    needs = np.flatnonzero(~visible.all(axis=1) & (visible.sum(axis=1) >= 3))
    for pattern in np.unique(visible[needs], axis=0):
        frames = needs[np.all(visible[needs] == pattern, axis=1)]
        src = np.repeat(shape[None, pattern], frames.size, axis=0)
        rot, shift = _kabsch(src, cloud[frames][:, pattern])
        guess = np.einsum("nij,kj->nki", rot, shape[~pattern]) + shift[:, None]
        for slot, k in enumerate(np.flatnonzero(~pattern)):
            markers[names[k]][frames] = guess[:, slot]
            filled[names[k]][frames] = True
    return filled


def chord_joint_centre(proximal, distal, marker, offset, flexion_sign):
    """Joint centre ``offset`` medial of a lateral epicondyle marker.

    The flexion axis ``a`` (unit, pointing laterally) is perpendicular to the
    proximal-distal chord and the marker lies ``offset`` along it from the
    joint centre, so ``(marker - proximal) . a = offset``. That leaves two
    mirror solutions about the marker's own direction from the chord; they
    coincide for a straight limb (where a flexion-plane normal would be
    undefined), and for a bent limb the one whose flexion direction is
    anatomical is kept: ``flexion_sign`` is the sign of
    ``((proximal - centre) x (distal - centre)) . a``.

    Parameters
    ----------
    proximal, distal, marker : ndarray of shape (n, 3)
    offset : float
    flexion_sign : {+1, -1}

    Returns
    -------
    centre : ndarray of shape (n, 3)
    """
    axis = _unit(distal - proximal)
    v = _reject(marker - proximal, axis)
    rho = np.linalg.norm(v, axis=-1)
    v_hat = _unit(v)
    with np.errstate(invalid="ignore"):
        cos_phi = np.clip(offset / rho, -1.0, 1.0)
    sin_phi = np.sqrt(1.0 - cos_phi**2)[..., None]
    w = np.cross(axis, v_hat)
    best = None
    for sign in (1.0, -1.0):
        a = cos_phi[..., None] * v_hat + sign * sin_phi * w
        centre = marker - offset * a
        normal = np.cross(proximal - centre, distal - centre)
        good = flexion_sign * _dot(normal, a) >= 0
        best = centre if best is None else np.where(good[..., None], centre, best)
    return best


def _head_centre(top, front, side, neck):
    """Head centre as the apex of the trirectangular tetrahedron on the head markers.

    Vertex, forehead and temple markers sit roughly 90 degrees apart around
    the head centre, so their pairwise distances are ``R * sqrt(2)`` and the
    centre lies ``R / sqrt(3)`` behind their centroid along the normal of
    their plane, on the side of the neck.
    """
    pairs = [np.linalg.norm(a - b, axis=-1) for a, b in ((top, front), (top, side), (front, side))]
    radius = _nanmedian(np.mean(pairs, axis=0)) / np.sqrt(2.0)
    centroid = (top + front + side) / 3.0
    normal = _unit(np.cross(front - top, side - top))
    outward = np.where((_dot(normal, neck - centroid) > 0)[..., None], -normal, normal)
    return centroid - radius / np.sqrt(3.0) * outward


def _pelvis(m, method="functional"):
    """Hip centre, hip joints {"L", "R"} and the pelvis axes (left, forward, up).

    Harrington's regression gives each hip joint in the pelvis frame; with
    ``method="functional"`` it is refined to the pelvis-fixed point whose
    distance to the knee marker varies least over the recording (the centre
    of the femur's rotation), kept only when within ``FUNCTIONAL_TOLERANCE``
    of the regression so that a recording with little hip motion cannot
    drag it away.
    """
    front = (m["WaistLeft"] + m["WaistRight"]) / 2.0
    back = (m["WaistLBack"] + m["WaistRBack"]) / 2.0
    left = _unit(m["WaistLeft"] - m["WaistRight"])
    forward = _unit(_reject(front - back, left))
    up = np.cross(forward, left)
    axes = (left, forward, up)
    width = _nanmedian(np.linalg.norm(m["WaistLeft"] - m["WaistRight"], axis=-1))
    depth = _nanmedian(np.linalg.norm(front - back, axis=-1))
    (kx, cx), (ky, cy), (kz, cz) = (HARRINGTON[k] for k in ("posterior", "inferior", "lateral"))
    hips = {}
    for s, side in (("L", 1.0), ("R", -1.0)):
        local = np.array([side * (kz * width + cz), -(kx * depth + cx), -(ky * width + cy)])
        if method == "functional":
            local = _functional_centre(local, _to_local(m[f"{s}KneeOut"] - front, axes))
        hips[s] = front + _from_local(np.broadcast_to(local, front.shape), axes)
    centre = sum(m[k] for k in PELVIS) / 4.0
    return centre, hips, axes


def _functional_centre(guess, knee):
    """Least-squares centre of the knee marker's path in the pelvis frame.

    ``guess``: (3,) starting point; ``knee``: (n, 3) local knee-marker
    positions. Returns the refined centre, or ``guess`` when the fit has
    too few frames, fails or moves further than ``FUNCTIONAL_TOLERANCE``.
    """
    from scipy.optimize import least_squares

    knee = knee[np.all(np.isfinite(knee), axis=1)]
    if not (len(knee) >= FUNCTIONAL_MIN_FRAMES and np.all(np.isfinite(guess))):
        return guess

    def spread(c):
        d = np.linalg.norm(knee - c, axis=1)
        return d - d.mean()

    fit = least_squares(spread, guess)
    if fit.success and np.linalg.norm(fit.x - guess) <= FUNCTIONAL_TOLERANCE:
        return fit.x
    return guess


def _trunk_axes(m):
    """Thorax axes (left, forward, up) from the back and shoulder-back markers."""
    up = _unit(m["BackTop"] - (m["WaistLBack"] + m["WaistRBack"]) / 2.0)
    left = _unit(_reject(m["LShoulderBack"] - m["RShoulderBack"], up))
    return left, np.cross(left, up), up


def _to_local(v, axes):
    return np.stack([_dot(v, a) for a in axes], axis=-1)


def _from_local(c, axes):
    return sum(c[..., k, None] * a for k, a in enumerate(axes))


def _shoulders(m, axes):
    """Glenohumeral centres: midway between the ShoulderTop and ShoulderBack markers.

    The two markers bracket the humeral head from above-front and behind;
    on the GEARS swing their midpoint keeps the upper-arm length steadier
    than Rab et al.'s (2002) "17 % of the shoulder width below the acromion"
    (length CV 0.017 vs 0.029), which assumes a marker on the acromion.

    Where ShoulderTop is missing, the centre follows ShoulderBack with the
    trunk-frame offset it had in the visible frames ("pattern fill":
    offsets interpolated between the edges of each gap, so the joint does
    not jump where the marker reappears). A side never visible borrows the
    other side's mirrored mean offset.

    Returns the centres and, per side, the frames that used the fallback.
    """
    mirror = {"L": np.array([1.0, 1.0, 1.0]), "R": np.array([-1.0, 1.0, 1.0])}
    local, visible = {}, {}
    for s in "LR":
        primary = (m[f"{s}ShoulderTop"] + m[f"{s}ShoulderBack"]) / 2.0
        local[s] = _to_local(primary - m[f"{s}ShoulderBack"], axes) * mirror[s]
        visible[s] = np.all(np.isfinite(local[s]), axis=1)
    out, fell_back = {}, {}
    for s, other in (("L", "R"), ("R", "L")):
        if visible[s].any():
            offset = _pattern_fill(local[s], visible[s])
        elif visible[other].any():
            offset = np.broadcast_to(local[other][visible[other]].mean(axis=0), local[s].shape)
        else:
            offset = np.broadcast_to(DEFAULT_SHOULDER_OFFSET, local[s].shape)
        out[s] = m[f"{s}ShoulderBack"] + _from_local(offset * mirror[s], axes)
        fell_back[s] = ~visible[s] & np.all(np.isfinite(out[s]), axis=1)
    return out, fell_back


def _pattern_fill(values, ok):
    """Rows not ``ok`` linearly interpolated between the neighbouring ``ok`` rows.

    Before the first and after the last ``ok`` row the edge value is held.
    """
    idx = np.flatnonzero(ok)
    missing = np.flatnonzero(~ok)
    out = np.array(values, dtype=np.float64)
    for c in range(out.shape[1]):
        out[missing, c] = np.interp(missing, idx, out[idx, c])
    return out


def _keep_length(joint, anchor, fell_back):
    """Give fallback frames of ``joint`` the bone length ``|joint - anchor|`` of the others.

    The length is pattern-filled like the offsets (held from, or
    interpolated between, the nearest frames that did not fall back), so the
    bone stays rigid through a gap and the joint does not jump at its edges.
    """
    lengths = np.linalg.norm(joint - anchor, axis=1)
    good = ~fell_back & np.isfinite(lengths)
    if not good.any() or not fell_back.any():
        return joint
    target = _pattern_fill(lengths[:, None], good)[:, 0]
    out = joint.copy()
    out[fell_back] = anchor[fell_back] + target[fell_back, None] * _unit(joint[fell_back] - anchor[fell_back])
    return out


def _grip_axis(m, names):
    """The grip cluster's two farthest-apart markers define the shaft line."""
    grip = [n for n in names if n.startswith(GRIP_PREFIX)]
    if len(grip) < 2:
        return None
    best, pair = -1.0, None
    for i, a in enumerate(grip):
        for b in grip[i + 1 :]:
            d = _nanmedian(np.linalg.norm(m[a] - m[b], axis=-1))
            if np.isfinite(d) and d > best:
                best, pair = d, (a, b)
    return None if pair is None else (m[pair[0]], _unit(m[pair[1]] - m[pair[0]]))


def _hand(m, s, grip, elbow, wrist):
    """Point of the club shaft nearest to the wrist, pattern-filled in the forearm frame.

    The palm wraps the grip, so the shaft passes through the hand. Where the
    grip is not seen, the hand keeps the forearm-frame offset from the wrist
    that it had at the edges of the gap (interpolated between them); with no
    grip at all, the forearm is extended by ``DEFAULT_HAND_LENGTH``.
    """
    shaft = _grip_axis(m, grip)
    if shaft is None:
        on_grip = np.full_like(wrist, np.nan)
    else:
        point, direction = shaft
        on_grip = point + _dot(wrist - point, direction)[:, None] * direction
    along = _unit(wrist - elbow)
    side = _unit(_reject(m[f"{s}ElbowOut"] - elbow, along))
    axes = (along, side, np.cross(along, side))
    local = _to_local(on_grip - wrist, axes)
    seen = np.all(np.isfinite(local), axis=1)
    if seen.any():
        local = _pattern_fill(local, seen)
    else:
        local = np.broadcast_to([DEFAULT_HAND_LENGTH, 0.0, 0.0], local.shape)
    hand = np.where(seen[:, None], on_grip, wrist + _from_local(local, axes))
    return hand, ~seen & np.all(np.isfinite(hand), axis=1)


def gears_joints(markers, *, hip="functional"):
    """KINECT20 joint centres from GEARS markers, in the markers' frame.

    Parameters
    ----------
    markers : dict of str to ndarray of shape (n_frames, 3)
        Metres; NaN where a marker is missing.
    hip : {"functional", "harrington"}, default="functional"
        Hip joint centre method, see :func:`_pelvis`.

    Returns
    -------
    positions : ndarray of shape (n_frames, 20, 3)
        NaN where a joint cannot be computed.
    fallback : ndarray of shape (n_frames, 20) of bool
        Joints computed with a fallback formula, from gap-filled markers, or
        from a joint that was.
    """
    m = {k: np.array(v, dtype=np.float64) for k, v in markers.items()}
    grip = [k for k in m if k.startswith(GRIP_PREFIX)]
    pelvis_filled = _any_filled(fill_rigid(m, PELVIS))

    centre, hips, _ = _pelvis(m, hip)
    shoulders, shoulder_fb = _shoulders(m, _trunk_axes(m))
    joints, fb = {}, {}
    for s, side, sign in SIDES:
        arm, arm_fb = _arm(m, s, sign, shoulders[s], shoulder_fb[s], grip)
        leg = _leg(m, s, sign, hips[s])
        joints.update({f"{name}{side}": v for name, v in {**arm, **leg}.items()})
        fb.update({f"{name}{side}": v for name, v in arm_fb.items()})
        fb.update({f"{name}{side}": pelvis_filled for name in ("Hip", "Knee")})
    shoulder_centre = (joints["ShoulderLeft"] + joints["ShoulderRight"]) / 2.0
    joints.update(
        HipCenter=centre,
        Spine=centre + _template_spine_ratio() * (shoulder_centre - centre),
        ShoulderCenter=shoulder_centre,
        Head=_head_centre(m["HeadTop"], m["HeadFront"], m["HeadSide"], m["BackTop"]),
    )
    trunk_fb = shoulder_fb["L"] | shoulder_fb["R"]
    fb.update(HipCenter=pelvis_filled, Spine=pelvis_filled | trunk_fb, ShoulderCenter=trunk_fb)
    positions = np.stack([joints[name] for name in KINECT20.joint_names], axis=1)
    n = positions.shape[0]
    fallback = np.stack([np.broadcast_to(fb.get(name, False), (n,)) for name in KINECT20.joint_names], axis=1)
    return positions, fallback & np.all(np.isfinite(positions), axis=2)


def _any_filled(filled):
    return np.any(list(filled.values()), axis=0) if filled else False


def _arm(m, s, sign, shoulder, shoulder_fb, grip):
    """Shoulder, elbow, wrist and hand of side ``s`` and their fallback masks."""
    wrist = m[f"{s}WristTop"]
    elbow = chord_joint_centre(shoulder, wrist, m[f"{s}ElbowOut"], ELBOW_OFFSET, sign)
    shoulder = _keep_length(shoulder, elbow, shoulder_fb)
    elbow = chord_joint_centre(shoulder, wrist, m[f"{s}ElbowOut"], ELBOW_OFFSET, sign)
    hand, hand_fb = _hand(m, s, grip, elbow, wrist)
    joints = {"Shoulder": shoulder, "Elbow": elbow, "Wrist": wrist, "Hand": hand}
    return joints, {"Shoulder": shoulder_fb, "Elbow": shoulder_fb, "Hand": hand_fb}


def _leg(m, s, sign, hip):
    """Hip, knee, ankle and foot of side ``s``."""
    ankle = _ankle(m, s)
    knee = chord_joint_centre(hip, ankle, m[f"{s}KneeOut"], KNEE_OFFSET, -sign)
    foot = (m[f"{s}ToeIn"] + m[f"{s}ToeOut"]) / 2.0
    return {"Hip": hip, "Knee": knee, "Ankle": ankle, "Foot": foot}


def _ankle(m, s):
    """Ankle centre medial of the malleolus, along the forefoot's medial direction."""
    shank = _unit(m[f"{s}AnkleOut"] - m[f"{s}KneeOut"])
    medial = _unit(_reject(m[f"{s}ToeIn"] - m[f"{s}ToeOut"], shank))
    return m[f"{s}AnkleOut"] + ANKLE_OFFSET * medial


def _template_spine_ratio():
    """Where the template puts Spine on the HipCenter-ShoulderCenter segment."""
    t = KINECT20.template
    hc, sp, sc = (t[KINECT20.index(k)] for k in ("HipCenter", "Spine", "ShoulderCenter"))
    return float(_dot(sp - hc, sc - hc) / _dot(sc - hc, sc - hc))
