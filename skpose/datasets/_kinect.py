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
  view are inferred and kept within 8 degrees of its edge (extrapolated
  from the body, not pinned to the edge); feet touching the floor merge with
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
from .._bones import bone_lengths, project_to_lengths
from .._scale import scale_from_positions
from .._skeleton import KINECT20
from .._validation import check_groups, check_positions, flatten_skeleton, sequence_indices
from ._camera import FIELD_OF_VIEW, Camera
from ._curves import smooth_noise
from ._occlusion import BLOCKED, occlusion, visibility_strength
from ._rotations import unit
from ._seeding import seed_sequence
from ._trackers import TrackerProfile, check_tracker

__all__ = ["simulate_kinect"]

_J = {name: i for i, name in enumerate(KINECT20.joint_names)}
_FEET = [_J["FootLeft"], _J["FootRight"]]
_ANKLES = [_J["AnkleLeft"], _J["AnkleRight"]]
_HANDS = [_J["HandLeft"], _J["HandRight"]]
_WRISTS = [_J["WristLeft"], _J["WristRight"]]

# Trunk joints sit on the trunk; the other (limb) joints also get a per-person
# lengthening of their bone, which does not make the bone wobble.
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

# Body parts whose joints share part of their noise.
_PARTS = (
    ("HipCenter", "Spine", "ShoulderCenter", "Head"),
    ("ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft"),
    ("ShoulderRight", "ElbowRight", "WristRight", "HandRight"),
    ("HipLeft", "KneeLeft", "AnkleLeft", "FootLeft"),
    ("HipRight", "KneeRight", "AnkleRight", "FootRight"),
)
_PART_OF = np.array([next(k for k, part in enumerate(_PARTS) if name in part) for name in KINECT20.joint_names])
_DRIFT_SHARED = 0.85
# Blocks a model-fitting tracker moves rigidly: the shoulder girdle and the pelvis.
_GIRDLES = ((_J["ShoulderCenter"], [_J["ShoulderLeft"], _J["ShoulderRight"]]),
            (_J["HipCenter"], [_J["HipLeft"], _J["HipRight"]]))
_WANDER_SHARED = 0.8

# Band around each occluder where the view is partly spoiled (template metres).
_SOFT_MARGIN = 0.08
# Inferred joints follow their pull with this lag and drift over _DRIFT_SIGMA_S while hidden.
_INFERRED_LAG_S = 0.12
_DRIFT_SIGMA_S = 0.5
# Hands closer than _MERGE_NEAR are one blob, farther than _MERGE_FAR two.
_MERGE_NEAR, _MERGE_FAR = 0.12, 0.22
# Limb confusion: twins closer than _OVERLAP_NEAR across the line of sight are
# fully confused, farther than _OVERLAP_FAR not at all; the far one must be at
# least _BEHIND deeper.
_PAIRS = np.array([[_J[f"{j}Left"], _J[f"{j}Right"]] for j in ("Elbow", "Wrist", "Hand", "Knee", "Ankle", "Foot")])
_OVERLAP_NEAR, _OVERLAP_FAR, _BEHIND = 0.06, 0.40, 0.05
# Tracking states flicker near the occlusion threshold: noise on the penetration.
_FLICKER = 0.08
_FLICKER_SIGMA_FRAMES = 1.5
# Feet closer than this to the floor merge with it.
_FOOT_ON_FLOOR = 0.10
# How far past the field of view's edge a tracker still places a joint, degrees.
_BEYOND_VIEW = 8.0
# A graded confidence drops by this much (before clipping) for a fully hidden joint.
_GRADED_OCCLUSION = 3.0


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _orthonormal(right, up):
    """(right, up, back) unit axes from a right vector and an approximate up vector."""
    right = unit(right)
    up = unit(up - np.sum(up * right, axis=-1, keepdims=True) * right)
    return np.stack([right, up, np.cross(right, up)], axis=-2)  # (n, 3 axes, 3)


def _trunk_frame(P):
    """Right, up and back unit vectors of the trunk in every frame."""
    right = P[:, _J["ShoulderRight"]] - P[:, _J["ShoulderLeft"]] + P[:, _J["HipRight"]] - P[:, _J["HipLeft"]]
    return _orthonormal(right, P[:, _J["ShoulderCenter"]] - P[:, _J["HipCenter"]])


def body_frames(P, floor_normal):
    """The frames of :data:`~._trackers.FRAMES` in every frame: (n, 3 frames, 3 axes, 3).

    Thorax: the shoulder line and the spine above the Spine joint; pelvis:
    the hip line and the pelvis's own up (HipCenter to Spine); floor: up
    from the floor, right along the hip line.
    """
    pelvis_right = P[:, _J["HipRight"]] - P[:, _J["HipLeft"]]
    thorax = _orthonormal(P[:, _J["ShoulderRight"]] - P[:, _J["ShoulderLeft"]],
                          P[:, _J["ShoulderCenter"]] - P[:, _J["Spine"]])
    pelvis = _orthonormal(pelvis_right, P[:, _J["Spine"]] - P[:, _J["HipCenter"]])
    up = np.broadcast_to(floor_normal, pelvis_right.shape)
    floor = _orthonormal(pelvis_right - np.sum(pelvis_right * up, axis=-1, keepdims=True) * up, up)
    return np.stack([thorax, pelvis, floor], axis=1)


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


def _person(seed, profile):
    """How the tracker sees one person (body shape, clothing): the same in every take.

    Every joint is shifted in the trunk frame, and each limb bone lengthened
    or shortened along itself.
    """
    rng = np.random.default_rng(seed)
    J = KINECT20.n_joints
    return {
        "offsets": profile.person_table[:, None] * rng.standard_normal((J, 3)),
        "limb_offsets": profile.limb_spread * rng.standard_normal(J) * ~_TRUNK_JOINT,
    }


def _recording(seed, n_frames, frame_rate, profile):
    """The random part of one recording: tracker quirks, drift and noise, from its own stream."""
    rng = np.random.default_rng(seed)
    J = KINECT20.n_joints
    return {
        "pull_depth": rng.uniform(*profile.pull_depth),
        "pull_centre": rng.uniform(*profile.pull_centre),
        "confusion": rng.uniform(*profile.confusion),
        "foot_pull": rng.uniform(*profile.foot_pull),
        "drift": _part_noise(rng, n_frames, _DRIFT_SIGMA_S * frame_rate, _DRIFT_SHARED),
        "jitter": _part_noise(rng, n_frames, profile.noise_sigma_frames, profile.noise_shared),
        "depth_noise": _part_noise(rng, n_frames, profile.noise_sigma_frames, profile.noise_shared, axes=()),
        "flicker": smooth_noise(rng, n_frames, (J,), _FLICKER_SIGMA_FRAMES),
        "wander": _part_noise(rng, n_frames, profile.wander_sigma_s * frame_rate, _WANDER_SHARED),
        "level": smooth_noise(rng, n_frames, (J,), profile.confidence_sigma_s * frame_rate),
    }


def _per_row(draws, sequences, key, n):
    """Stack one per-recording draw into per-row arrays (scalars and tables repeat)."""
    first = np.asarray(draws[0][key])
    out = np.empty((n,) + (first.shape[1:] if key in _TIME_SERIES else first.shape))
    for d, rows in zip(draws, sequences):
        out[rows] = d[key]
    return out


_TIME_SERIES = frozenset(["drift", "jitter", "depth_noise", "flicker", "wander", "level"])


def track(P, floor_normal, floor_offset, sequences, frame_rate, seeds, profile, person_seeds=None):
    """Simulated tracker output for sensor-space ground truth ``P`` (n, 20, 3).

    ``sequences`` are the row indices of each recording, ``seeds`` one
    SeedSequence per recording, so a recording's output does not depend on
    the others; ``person_seeds`` (one per recording, default: derived from
    ``seeds``) say who is filmed -- recordings of one person share them, and
    with them how the tracker misplaces that person's joints.
    """
    n, J, _ = P.shape
    if person_seeds is None:
        person_seeds = [np.random.SeedSequence(s.entropy, spawn_key=s.spawn_key + (0,)) for s in seeds]
    draws = [
        {**_recording(s, len(rows), frame_rate, profile), **_person(ps, profile)}
        for s, ps, rows in zip(seeds, person_seeds, sequences)
    ]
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
    frames = body_frames(P, floor_normal[seq])
    foot_height = np.einsum("nfd,nd->nf", P[:, _FEET], floor_normal[seq]) + floor_offset[seq, None]
    on_floor = foot_height < _FOOT_ON_FLOOR * scale[:, None]

    # Systematic errors of every joint: the tracker's joint definitions, then the person's.
    est = P + np.einsum("fjc,nfcd->njd", profile.offset_table, frames) * sc
    est += np.einsum("njc,ncd->njd", row("offsets"), frame) * sc
    est[:, 1:] += (row("limb_offsets")[:, 1:] * scale[:, None])[..., None] * unit(P[:, 1:] - P[:, _PARENT[1:]])
    est += (profile.depth_bias_table * scale[:, None])[..., None] * ray
    est += _surface_push(P, frame, ray, scale)
    est[:, 1:] += (profile.along_table[1:] * scale[:, None])[..., None] * unit(P[:, 1:] - P[:, _PARENT[1:]])
    est[:, _FEET] += row("foot_pull")[:, None, None] * on_floor[..., None] * (P[:, _ANKLES] - P[:, _FEET])
    if profile.feet_follow_hips:
        turn = _turn_with_hips(P, floor_normal[seq], profile.feet_follow_hips)
        est[:, _FEET] = est[:, _ANKLES] + (turn @ (est[:, _FEET] - est[:, _ANKLES])[..., None])[..., 0]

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
        est[rows] += _lowpass(pull[rows], alpha) + profile.inferred_drift * sc[rows] * hidden * drift[rows]

    # Slow wander of every joint, then noise: lateral jitter (more on inferred
    # joints) and depth noise along the ray.
    systematic = est.copy() if profile.rigid_girdles else None
    est += (profile.wander_table * scale[:, None])[..., None] * row("wander")
    sigma_lat = profile.jitter_table * (1.0 + 1.5 * strength)
    est += (profile.steady_table * sigma_lat)[..., None] * row("jitter")
    est += (profile.steady_table * profile.depth_noise * P[..., 2] ** 2 * row("depth_noise"))[..., None] * ray
    # One blob, one estimate: merged hands share their noise too.
    _merge_hands(est, P, strength, scale)
    if profile.rigid_girdles:
        for anchor, joints in _GIRDLES:
            est[:, joints] = est[:, [anchor]] + systematic[:, joints] - systematic[:, [anchor]]
    outside = _clamp_to_view(est, P)
    if np.any(profile.held_table > 0):
        for rows in sequences:
            est[rows] = _hold_bones(est[rows], profile.held_table)

    # A clear line of sight is tracked; one that touches an occluder flickers
    # between tracked and inferred around the blocking threshold.
    inferred = (depth > 0) & (depth + _FLICKER * row("flicker") > BLOCKED)
    inferred[:, _FEET] |= on_floor
    if profile.confidence == "graded":
        level = profile.confidence_table[:, 0] + profile.confidence_table[:, 1] * row("level")
        conf = np.clip(level - _GRADED_OCCLUSION * strength, 0.0, 1.0)
        conf[outside] = 0.0
    else:
        conf = np.where(inferred | outside, 0.0, 1.0)
    return flatten_skeleton(est, conf)


def _turn_with_hips(P, up, share):
    """Rotation (n, 1, 3, 3) about the floor normal by ``share`` of the hips' turn from the feet's line."""
    def flat(v):
        return unit(v - np.sum(v * up, axis=-1, keepdims=True) * up)
    hips = flat(P[:, _J["HipRight"]] - P[:, _J["HipLeft"]])
    feet = flat(P[:, _ANKLES[1]] - P[:, _ANKLES[0]])
    angle = share * np.arctan2(np.sum(np.cross(feet, hips) * up, axis=-1), np.sum(feet * hips, axis=-1))
    # Rodrigues' formula about the unit normal.
    K = np.zeros(up.shape[:1] + (3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -up[:, 2], up[:, 1], -up[:, 0]
    K = K - np.swapaxes(K, 1, 2)
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    return (np.eye(3) + s * K + (1.0 - c) * K @ K)[:, None]


def _hold_bones(est, weights):
    """A model-fitting tracker: bones pulled toward the recording's median length by ``weights``."""
    lengths = bone_lengths(est, KINECT20)
    held = np.median(lengths, axis=0)
    return project_to_lengths(est, weights * held + (1.0 - weights) * lengths, KINECT20)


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
    """Clamp estimates to a little past the field of view; return which joints were outside it.

    A tracker extrapolates a joint it cannot see from the rest of the body
    rather than pinning it to the image edge: the real UTKinect and MSR
    Action3D files report feet up to 5.5 degrees below the depth image's
    lower edge. Estimates are kept within _BEYOND_VIEW degrees of it.
    """
    half_h, half_v = np.array(FIELD_OF_VIEW) / 2.0
    tan_h, tan_v = np.tan(np.deg2rad([half_h, half_v]))
    z = np.maximum(P[..., 2], 1e-6)
    outside = (np.abs(P[..., 0]) > tan_h * z) | (np.abs(P[..., 1]) > tan_v * z)
    far_h, far_v = np.tan(np.deg2rad([half_h + _BEYOND_VIEW, half_v + _BEYOND_VIEW]))
    ze = np.maximum(est[..., 2], 1e-6)
    est[..., 0] = np.clip(est[..., 0], -far_h * ze, far_h * ze)
    est[..., 1] = np.clip(est[..., 1], -far_v * ze, far_v * ze)
    return outside


@validate_args({
    "gt": ["array-like"],
    "camera": [Camera, list, tuple, None],
    "groups": ["array-like", None],
    "frame_rate": POSITIVE,
    "tracker": [str, TrackerProfile],
    "random_state": RANDOM_STATE,
})
def simulate_kinect(gt, camera, *, groups=None, frame_rate=30.0, tracker="kinect-sdk-v1", random_state=None):
    """Simulate what a Kinect v1 class skeleton tracker reports for ground-truth motion.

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
    tracker : {"kinect-sdk-v1", "msr-action3d"} or TrackerProfile, default="kinect-sdk-v1"
        Which tracker to imitate: where it puts each joint, how steady it
        holds the bones, its noise and its confidences (see
        :data:`~skpose.datasets.TRACKERS` and the simulator documentation).
        ``"kinect-sdk-v1"`` is the Kinect for Windows SDK v1 (as in
        UTKinect-Action3D); ``"msr-action3d"`` the tracker of the MSR
        Action3D recordings, a fitted body model with fixed segments.
    random_state : int, RandomState instance, Generator or None, default=None
        Seed of the random part of the error. The same seed gives
        bit-identical output.

    Returns
    -------
    X : ndarray of shape (n_frames, 80)
        Simulated tracker rows in sensor space: 20 joint positions then 20
        confidences (``"kinect-sdk-v1"``: 1 tracked, 0 inferred;
        ``"msr-action3d"``: graded in [0, 1]). The matching ground truth in
        sensor space is ``camera.to_sensor(gt)``. Each sequence is taken to
        be another person.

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
    profile = check_tracker(tracker)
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
    return track(sensor, normals, offsets, sequences, frame_rate, seeds, profile)
