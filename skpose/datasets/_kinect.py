"""Kinect v1 skeleton-tracker error simulator.

Turns ground-truth joints into what a Kinect v1 tracker reports: positions
in sensor space plus a per-joint confidence (1 tracked, 0 inferred). The
error is mostly systematic -- a function of the pose and of the view, the
inhomogeneous bias of Shen et al. (2012) -- with a smaller random part:

* **Occlusion.** A joint whose line of sight passes through a body part in
  front of it (capsules around the bones, :mod:`._occlusion`) is *inferred*:
  confidence 0 and a position pulled onto the occluding surface (depth biased
  toward the sensor) and toward the middle of the occluding part. The pull
  is low-pass filtered and a slow random drift added, so inferred joints
  wander smoothly instead of jumping from frame to frame.
* **Merged hands.** Hands closer than a hand's width cannot be told apart in
  depth: both are reported near one point, dominated by the hand nearer the
  sensor, so in side views the far hand takes the near hand's place.
* **Out of view and on the floor.** Joints outside the 57 x 43 degree field of
  view are inferred and clamped to its edge; feet touching the floor merge with
  it and are inferred too, reported too close to the ankle.
* **Definition offsets.** A tracker's joint centres are not a motion-capture
  system's (its hip centre sits higher, its hands further out, ...): fixed
  offsets in the body's frame, slightly different per sequence (clothing).
* **Surface push-back.** The tracker places a trunk joint a fixed depth
  behind the visible surface, which is right for a frontal chest but too
  shallow for the wider side view: trunk joints come out too close to the
  sensor in side views.
* **Noise.** Depth noise growing with distance (sigma_z = 1.6e-3 Z^2 m,
  Khoshelham & Elberink 2012) and 0.6-2 cm lateral jitter per joint, partly shared along each limb.
"""

from __future__ import annotations

import numpy as np

from .._params import POSITIVE, RANDOM_STATE, validate_args
from .._scale import scale_from_positions
from .._skeleton import KINECT20
from .._validation import check_groups, check_positions, flatten_skeleton, sequence_indices
from ._camera import FIELD_OF_VIEW, Camera
from ._curves import smooth_noise
from ._occlusion import BLOCKED, occlusion, visibility_strength
from ._rotations import unit
from ._seeding import seed_sequence

__all__ = ["simulate_kinect"]

_J = {name: i for i, name in enumerate(KINECT20.joint_names)}
_FEET = [_J["FootLeft"], _J["FootRight"]]
_ANKLES = [_J["AnkleLeft"], _J["AnkleRight"]]
_HANDS = [_J["HandLeft"], _J["HandRight"]]
_WRISTS = [_J["WristLeft"], _J["WristRight"]]


def _sided(table):
    """Per-joint vectors in the body frame (right, up, back), right side given, left mirrored."""
    out = np.zeros((KINECT20.n_joints, 3))
    for name, vec in table.items():
        vec = np.asarray(vec, dtype=np.float64)
        if name.endswith("*"):
            base = name[:-1]
            out[_J[base + "Right"]] = vec
            out[_J[base + "Left"]] = vec * np.array([-1.0, 1.0, 1.0])
        else:
            out[_J[name]] = vec
    return out


# Tracker joint centre minus motion-capture joint centre, metres for the 1.75 m
# template, in the trunk frame (right, up, back).
DEFINITION_OFFSETS = _sided({
    "HipCenter": (0.0, 0.03, 0.015),
    "Spine": (0.0, 0.03, 0.005),
    "ShoulderCenter": (0.0, 0.015, -0.005),
    "Head": (0.0, 0.02, -0.005),
    "Shoulder*": (-0.015, 0.015, 0.0),
    "Elbow*": (0.005, 0.0, 0.005),
    "Hand*": (0.0, -0.005, 0.0),
    "Hip*": (0.02, 0.025, 0.0),
    "Knee*": (0.0, 0.0, -0.015),
    "Ankle*": (0.0, 0.005, -0.005),
    "Foot*": (0.0, 0.015, 0.005),
})
# Along the bone into each hand (the tracker's hand is further out than mid-palm).
_HAND_REACH = 0.02
# Per-sequence spread of the definition offsets (clothing, body shape): in the
# trunk frame for trunk joints, along the bone for limb joints (a limb a little
# longer or shorter than the truth, which does not make the bone wobble).
_OFFSET_SPREAD = 0.015
_TRUNK_JOINT = np.isin(KINECT20.joint_names, [
    "HipCenter", "Spine", "ShoulderCenter", "Head", "ShoulderLeft", "ShoulderRight", "HipLeft", "HipRight",
])
_PARENT = KINECT20.parent_index

# Trunk cross-section half-width and half-depth; which joints sit on it.
_TRUNK_HALF_WIDTH, _TRUNK_HALF_DEPTH = 0.22, 0.10
# The pelvis and the shoulder girdle move as blocks, so their bones keep their length.
_PUSH_WEIGHT = np.array([
    {"HipCenter": 1.0, "Spine": 1.0, "ShoulderCenter": 0.8, "HipLeft": 1.0, "HipRight": 1.0,
     "ShoulderLeft": 0.8, "ShoulderRight": 0.8}.get(name, 0.0)
    for name in KINECT20.joint_names
])

# Lateral jitter of a tracked joint, metres.
_JITTER = np.array([
    0.006, 0.006, 0.006, 0.009,
    0.010, 0.013, 0.015, 0.020,
    0.010, 0.013, 0.015, 0.020,
    0.012, 0.013, 0.015, 0.019,
    0.012, 0.013, 0.015, 0.019,
])
_DEPTH_NOISE = 1.6e-3  # sigma_z = _DEPTH_NOISE * Z**2
# Frame-to-frame correlation of the noise (a Gaussian kernel, in frames).
_NOISE_SIGMA_FRAMES = 0.7
# Body parts whose joints share part of their noise, and the shared variance.
_PARTS = (
    ("HipCenter", "Spine", "ShoulderCenter", "Head"),
    ("ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft"),
    ("ShoulderRight", "ElbowRight", "WristRight", "HandRight"),
    ("HipLeft", "KneeLeft", "AnkleLeft", "FootLeft"),
    ("HipRight", "KneeRight", "AnkleRight", "FootRight"),
)
_PART_OF = np.array([next(k for k, part in enumerate(_PARTS) if name in part) for name in KINECT20.joint_names])
_NOISE_SHARED = 0.8
_DRIFT_SHARED = 0.85

# Occlusion pull: share of the way to the occluding surface (depth) and then
# toward the middle of the occluding part; per-sequence ranges.
_PULL_DEPTH = (0.85, 1.0)
_PULL_CENTRE = (0.4, 0.7)
# Band around each occluder where the view is partly spoiled (template metres).
_SOFT_MARGIN = 0.08
# Inferred joints follow their pull with this lag and wander by _DRIFT metres
# (per axis, over _DRIFT_SIGMA_S) while hidden.
_INFERRED_LAG_S = 0.12
_DRIFT = 0.12
_DRIFT_SIGMA_S = 0.5
# Hands closer than _MERGE_NEAR are one blob, farther than _MERGE_FAR two.
_MERGE_NEAR, _MERGE_FAR = 0.12, 0.22
# Limb confusion: twins closer than _OVERLAP_NEAR across the line of sight are
# fully confused, farther than _OVERLAP_FAR not at all; the far one must be at
# least _BEHIND deeper. Share of the pull, per sequence.
_PAIRS = np.array([[_J[f"{j}Left"], _J[f"{j}Right"]] for j in ("Elbow", "Wrist", "Hand", "Knee", "Ankle", "Foot")])
_OVERLAP_NEAR, _OVERLAP_FAR, _BEHIND = 0.06, 0.40, 0.05
_CONFUSION = (0.8, 1.0)
# Tracking states flicker near the occlusion threshold: noise on the penetration.
_FLICKER = 0.08
_FLICKER_SIGMA_FRAMES = 1.5
# Feet closer than this to the floor merge with it; share of the way to the ankle.
_FOOT_ON_FLOOR = 0.10
_FOOT_PULL = (0.2, 0.45)


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _trunk_frame(P):
    """Right, up and back unit vectors of the trunk in every frame."""
    right = unit(
        P[:, _J["ShoulderRight"]] - P[:, _J["ShoulderLeft"]] + P[:, _J["HipRight"]] - P[:, _J["HipLeft"]]
    )
    up = P[:, _J["ShoulderCenter"]] - P[:, _J["HipCenter"]]
    up = unit(up - np.sum(up * right, axis=-1, keepdims=True) * right)
    back = np.cross(right, up)
    return np.stack([right, up, back], axis=-2)  # (n, 3 axes, 3)


def _surface_push(P, frame, ray, scale):
    """Trunk joints come out too close to the sensor where the trunk looks wider than deep."""
    d_r = np.sum(ray * frame[:, None, 0], axis=-1)
    d_b = np.sum(ray * frame[:, None, 2], axis=-1)
    norm = np.sqrt(d_r**2 + d_b**2) + 1e-12
    apparent = np.sqrt((_TRUNK_HALF_WIDTH * d_r) ** 2 + (_TRUNK_HALF_DEPTH * d_b) ** 2) / norm
    return (_PUSH_WEIGHT * (_TRUNK_HALF_DEPTH - apparent) * scale[:, None])[..., None] * ray


def _lowpass(x, alpha):
    """Causal first-order smoothing along axis 0, starting from the first value."""
    from scipy.signal import lfilter  # here, not at import: scipy.signal costs ~70 ms

    y, _ = lfilter([alpha], [1.0, alpha - 1.0], x - x[:1], axis=0, zi=np.zeros((1,) + x.shape[1:]))
    return y + x[:1]


def _recording(seed, n_frames, frame_rate):
    """The random part of one recording: tracker quirks, drift and noise, from its own stream."""
    rng = np.random.default_rng(seed)
    J = KINECT20.n_joints
    return {
        "pull_depth": rng.uniform(*_PULL_DEPTH),
        "pull_centre": rng.uniform(*_PULL_CENTRE),
        "confusion": rng.uniform(*_CONFUSION),
        "foot_pull": rng.uniform(*_FOOT_PULL),
        "offsets": DEFINITION_OFFSETS + _OFFSET_SPREAD * rng.standard_normal((J, 3)) * _TRUNK_JOINT[:, None],
        "limb_offsets": _OFFSET_SPREAD * rng.standard_normal(J) * ~_TRUNK_JOINT,
        "drift": _part_noise(rng, n_frames, _DRIFT_SIGMA_S * frame_rate, _DRIFT_SHARED),
        "jitter": _part_noise(rng, n_frames, _NOISE_SIGMA_FRAMES, _NOISE_SHARED),
        "depth_noise": _part_noise(rng, n_frames, _NOISE_SIGMA_FRAMES, _NOISE_SHARED, axes=()),
        "flicker": smooth_noise(rng, n_frames, (J,), _FLICKER_SIGMA_FRAMES),
    }


def _per_row(draws, sequences, key, n):
    """Stack one per-recording draw into per-row arrays (scalars and tables repeat)."""
    first = np.asarray(draws[0][key])
    out = np.empty((n,) + (first.shape[1:] if key in _TIME_SERIES else first.shape))
    for d, rows in zip(draws, sequences):
        out[rows] = d[key]
    return out


_TIME_SERIES = frozenset(["drift", "jitter", "depth_noise", "flicker"])


def track(P, floor_normal, floor_offset, sequences, frame_rate, seeds):
    """Simulated tracker output for sensor-space ground truth ``P`` (n, 20, 3).

    ``sequences`` are the row indices of each recording, ``seeds`` one
    SeedSequence per recording, so a recording's output does not depend on
    the others.
    """
    n, J, _ = P.shape
    draws = [_recording(s, len(rows), frame_rate) for s, rows in zip(seeds, sequences)]
    row = lambda key: _per_row(draws, sequences, key, n)  # noqa: E731
    seq = np.empty(n, dtype=np.intp)
    for k, rows in enumerate(sequences):
        seq[rows] = k
    scale = np.array([np.mean(scale_from_positions(P[rows], KINECT20)) for rows in sequences])[seq]
    sc = scale[:, None, None]

    depth, soft, surface, centre = occlusion(P, scale, _SOFT_MARGIN)
    strength = visibility_strength(soft)
    ray = unit(P)
    frame = _trunk_frame(P)
    foot_height = np.einsum("nfd,nd->nf", P[:, _FEET], floor_normal[seq]) + floor_offset[seq, None]
    on_floor = foot_height < _FOOT_ON_FLOOR * scale[:, None]

    # Systematic errors of every joint.
    est = P + np.einsum("njc,ncd->njd", row("offsets"), frame) * sc
    est[:, 1:] += (row("limb_offsets")[:, 1:] * scale[:, None])[..., None] * unit(P[:, 1:] - P[:, _PARENT[1:]])
    est += _surface_push(P, frame, ray, scale)
    est[:, _HANDS] += _HAND_REACH * sc * unit(P[:, _HANDS] - P[:, _WRISTS])
    est[:, _FEET] += row("foot_pull")[:, None, None] * on_floor[..., None] * (P[:, _ANKLES] - P[:, _FEET])

    # Inferred joints: pulled onto the occluder, lagging behind and drifting;
    # far limbs overlapping near ones in the image are taken for them.
    pull = strength[..., None] * (
        row("pull_depth")[:, None, None] * (surface - P) + row("pull_centre")[:, None, None] * (centre - surface)
    )
    pull += _limb_confusion(P, scale) * row("confusion")[:, None, None]
    alpha = 1.0 - np.exp(-1.0 / (_INFERRED_LAG_S * frame_rate))
    drift = row("drift")
    for rows in sequences:
        hidden = _lowpass(strength[rows], alpha)[..., None]
        est[rows] += _lowpass(pull[rows], alpha) + _DRIFT * sc[rows] * hidden * drift[rows]

    # Noise: lateral jitter (more on inferred joints) and depth noise along the ray.
    sigma_lat = _JITTER * (1.0 + 1.5 * strength)
    est += sigma_lat[..., None] * row("jitter")
    est += (_DEPTH_NOISE * P[..., 2] ** 2 * row("depth_noise"))[..., None] * ray
    # One blob, one estimate: merged hands share their noise too.
    _merge_hands(est, P, strength, scale)

    # A clear line of sight is tracked; one that touches an occluder flickers
    # between tracked and inferred around the blocking threshold.
    inferred = (depth > 0) & (depth + _FLICKER * row("flicker") > BLOCKED)
    inferred[:, _FEET] |= on_floor
    inferred |= _clamp_to_view(est, P)
    return flatten_skeleton(est, np.where(inferred, 0.0, 1.0))


def _part_noise(rng, n_frames, sigma_frames, shared, axes=(3,)):
    """Unit-variance smooth noise per joint, partly shared by the joints of one body part.

    Depth noise and the tracker's errors are spatially correlated: joints of
    one limb move together, so bones wobble less than independent noise would make them.
    """
    own = smooth_noise(rng, n_frames, (KINECT20.n_joints, *axes), sigma_frames)
    part = smooth_noise(rng, n_frames, (len(_PARTS), *axes), sigma_frames)[:, _PART_OF]
    return np.sqrt(1.0 - shared) * own + np.sqrt(shared) * part


def _limb_confusion(P, scale):
    """Pull of a far limb joint onto its near twin where the two overlap in the image.

    In a side view the body-part classifier cannot tell the far arm or leg from
    the near one in front of it, so the far limb is reported on the near one.
    """
    out = np.zeros_like(P)
    left, right = P[:, _PAIRS[:, 0]], P[:, _PAIRS[:, 1]]
    diff = left - right
    ray = unit(left + right)
    along = np.sum(diff * ray, axis=-1)
    across = np.linalg.norm(diff - along[..., None] * ray, axis=-1)
    sc = scale[:, None]
    overlap = _smoothstep((_OVERLAP_FAR * sc - across) / ((_OVERLAP_FAR - _OVERLAP_NEAR) * sc))
    behind = _smoothstep((np.abs(along) - _BEHIND * sc) / (_BEHIND * 3.0 * sc))
    c = (overlap * behind)[..., None]
    left_far = (along > 0)[..., None]
    out[:, _PAIRS[:, 0]] = np.where(left_far, -c * diff, 0.0)
    out[:, _PAIRS[:, 1]] = np.where(left_far, 0.0, c * diff)
    return out


def _merge_hands(est, P, strength, scale):
    """Hands closer than a hand's width are reported near one point, the nearer hand's."""
    gap = np.linalg.norm(P[:, _HANDS[0]] - P[:, _HANDS[1]], axis=-1)
    near, far = _MERGE_NEAR * scale, _MERGE_FAR * scale
    w = _smoothstep((far - gap) / (far - near))[:, None]
    z = P[:, _HANDS, 2]
    seen = (1.0 - 0.9 * strength[:, _HANDS]) * np.exp(-(z - z.min(axis=1, keepdims=True)) / 0.08)
    seen = seen / seen.sum(axis=1, keepdims=True)
    for joints, amount in ((_HANDS, 0.9), (_WRISTS, 0.5)):
        blob = np.sum(seen[..., None] * est[:, joints], axis=1, keepdims=True)
        est[:, joints] += amount * w[..., None] * (blob - est[:, joints])


def _clamp_to_view(est, P):
    """Clamp estimates into the field of view; return which joints were outside it."""
    tan_h, tan_v = np.tan(np.deg2rad(np.array(FIELD_OF_VIEW) / 2.0))
    z = np.maximum(P[..., 2], 1e-6)
    outside = (np.abs(P[..., 0]) > tan_h * z) | (np.abs(P[..., 1]) > tan_v * z)
    ze = np.maximum(est[..., 2], 1e-6)
    est[..., 0] = np.clip(est[..., 0], -tan_h * ze, tan_h * ze)
    est[..., 1] = np.clip(est[..., 1], -tan_v * ze, tan_v * ze)
    return outside


@validate_args({
    "gt": ["array-like"],
    "camera": [Camera, list, tuple, None],
    "groups": ["array-like", None],
    "frame_rate": POSITIVE,
    "random_state": RANDOM_STATE,
})
def simulate_kinect(gt, camera, *, groups=None, frame_rate=30.0, random_state=None):
    """Simulate what a Kinect v1 skeleton tracker reports for ground-truth motion.

    Parameters
    ----------
    gt : array-like of shape (n_frames, 60) or (n_frames, 20, 3)
        Ground-truth joints in the person's world frame (floor at ``y = 0``,
        see :class:`Camera`), rows of a sequence in time order.
    camera : Camera, sequence of Camera, or None
        The sensor placement: one for all rows, or one per sequence (in order
        of first appearance in ``groups``). ``None`` means ``gt`` is already
        in sensor space; the floor is then taken just below the lowest foot.
    groups : array-like of shape (n_frames,), default=None
        Sequence id of each row; temporal effects (the drift of inferred
        joints) never cross sequences. ``None`` means one sequence.
    frame_rate : float, default=30.0
        Frames per second, for the time constants of the temporal effects.
    random_state : int, RandomState instance, Generator or None, default=None
        Seed of the random part of the error. The same seed gives
        bit-identical output.

    Returns
    -------
    X : ndarray of shape (n_frames, 80)
        Simulated tracker rows in sensor space: 20 joint positions then 20
        confidences (1 tracked, 0 inferred). The matching ground truth in
        sensor space is ``camera.to_sensor(gt)``.

    See Also
    --------
    make_swings : Ground-truth actions with their simulated tracker output.

    Notes
    -----
    The error model and its calibration (about 11.5 cm mean per-joint error
    over the paper-sized correction set, frontal views well under and side
    views well over it) are described in the simulator documentation page.

    Examples
    --------
    >>> import numpy as np
    >>> from skpose import KINECT20
    >>> from skpose.datasets import Camera, simulate_kinect
    >>> standing = KINECT20.template + np.array([0.0, 1.04, 0.0])   # feet on the floor
    >>> gt = np.repeat(standing[None], 30, axis=0)
    >>> side = simulate_kinect(gt, Camera(view_angle=90.0), random_state=0)
    >>> side.shape
    (30, 80)
    >>> int(side[0, 60 + KINECT20.index("ElbowLeft")])    # the far elbow is hidden: inferred
    0
    >>> int(side[0, 60 + KINECT20.index("ElbowRight")])   # the near one is tracked
    1
    """
    P = check_positions(gt, KINECT20, name="gt")
    n = P.shape[0]
    if n == 0:
        raise ValueError("gt is empty: at least one frame is needed.")
    if not np.all(np.isfinite(P)):
        raise ValueError("gt contains NaN or infinite joint positions.")
    frame_rate = float(frame_rate)
    sequences = sequence_indices(check_groups(groups, n))
    if camera is None:
        cameras = [None] * len(sequences)
    elif isinstance(camera, Camera):
        cameras = [camera] * len(sequences)
    else:
        cameras = list(camera)
        if not all(isinstance(c, Camera) for c in cameras):
            raise TypeError("camera must be a Camera, a sequence of Camera objects, or None.")
        if len(cameras) != len(sequences):
            raise ValueError(
                f"Got {len(cameras)} cameras for {len(sequences)} sequences; give one camera per "
                "sequence (in order of first appearance in groups) or a single Camera."
            )
    sensor = np.empty_like(P)
    normals = np.empty((len(sequences), 3))
    offsets = np.empty(len(sequences))
    for k, (rows, cam) in enumerate(zip(sequences, cameras)):
        if cam is None:
            sensor[rows] = P[rows]
            normals[k] = (0.0, 1.0, 0.0)
            offsets[k] = 0.04 * np.mean(scale_from_positions(P[rows], KINECT20)) - P[rows][:, _FEET, 1].min()
        else:
            sensor[rows] = cam.to_sensor(P[rows])
            normals[k], offsets[k] = cam.floor
    if np.any(sensor[..., 2] <= 0):
        raise ValueError("Some joints are at or behind the sensor plane (z <= 0); check the camera.")
    seeds = seed_sequence(random_state).spawn(len(sequences))
    return track(sensor, normals, offsets, sequences, frame_rate, seeds)
