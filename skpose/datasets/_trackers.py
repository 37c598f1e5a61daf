"""Tracker profiles: what one skeleton tracker does differently from another, as data.

Two depth-camera trackers seeing the same person report different skeletons:
each has its own idea of where a joint sits (the Kinect SDK v1 puts the hips
14 cm apart, the MSR Action3D tracker 37 cm), holds bones more or less
steady, jitters more or less, and flags hidden joints its own way. A
:class:`TrackerProfile` collects those numbers; :func:`simulate_kinect` runs
the same error model (occlusion, limb confusion, merged hands, noise, see
:mod:`._kinect`) with the profile's values. ``docs/simulator.rst`` gives the
measurements each profile is calibrated to.

Offsets and spreads are metres for the 1.75 m template and scale with the
person. Per-joint tables name joints as in :data:`~skpose.KINECT20`; a name
ending in ``*`` stands for both sides, given for the right side (the left
one is mirrored).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._skeleton import KINECT20

__all__ = ["TrackerProfile", "TRACKERS", "check_tracker", "FRAMES"]

_J = {name: i for i, name in enumerate(KINECT20.joint_names)}

#: Body frames an offset can be given in (each axis: right, up, back), see ``_kinect.body_frames``.
FRAMES = ("thorax", "pelvis", "floor")


def sided(table, default=0.0, width=None):
    """Per-joint array from ``{name: value}``; ``Name*`` sets both sides (left mirrored in x)."""
    shape = (KINECT20.n_joints,) if width is None else (KINECT20.n_joints, width)
    out = np.full(shape, default, dtype=np.float64)
    for name, value in table.items():
        value = np.asarray(value, dtype=np.float64)
        if name.endswith("*"):
            base = name[:-1]
            out[_J[base + "Right"]] = value
            out[_J[base + "Left"]] = value * (np.array([-1.0, 1.0, 1.0]) if width == 3 else 1.0)
        else:
            out[_J[name]] = value
    return out


def _bones(table):
    """Per-bone array (bone k ends at joint ``KINECT20.bones[k]``) from ``{joint: value}``."""
    return sided(table)[KINECT20.bones]


@dataclass(frozen=True, eq=False)
class TrackerProfile:
    """The numbers that make one skeleton tracker's output its own.

    Attributes
    ----------
    name : str
        Registry name (``simulate_kinect(..., tracker=name)``).
    description : str
        What the profile is calibrated to.
    offsets : dict
        ``{frame: {joint: (right, up, back)}}``: where the tracker puts a
        joint relative to the anatomical (ground-truth) joint centre, in a
        body frame (:data:`FRAMES`): ``"thorax"`` (shoulder line and
        spine), ``"pelvis"`` (hip line and pelvis) or ``"floor"`` (up from
        the floor, right along the hips).
    depth_bias : dict
        ``{joint: metres}`` along the line of sight, deeper positive: how
        far behind the visible surface the tracker places a joint beyond
        where it should. The built-in profiles need none: the UTKinect
        knees and feet looked 9 cm too deep only while the sensor's
        downward tilt was taken for the tracker's (see
        :func:`~skpose.datasets.camera_tilt`).
    along_bone : dict
        ``{joint: metres}`` along the bone from the joint's parent: where the
        tracker puts a joint further out (or, negative, further in) along its
        limb (the SDK's hand joint sits 2 cm past mid-palm).
    person_spread : dict
        ``{joint: metres}``: per-person random shift of each joint (per axis,
        trunk frame): the same person is tracked the same way in every take.
    limb_spread : float
        Per-person random lengthening of each limb bone, along the bone.
    wander : dict
        ``{joint: metres}``: standard deviation per axis of a slowly varying
        error of the joint, tracked or not (the tracker's fit of a body-part
        region drifts as the pose and the clothing's folds change).
    wander_sigma_s : float
        Time scale of the wander, seconds.
    jitter : dict
        ``{joint: metres}``: lateral noise of a tracked joint.
    depth_noise : float
        Depth noise coefficient: :math:`\\sigma_z` = ``depth_noise * Z**2``.
    steady : dict
        ``{joint: factor}`` scaling both the jitter and the depth noise of a
        joint (default 1): a tracker that smooths a joint more than the
        others (the SDK's ankles jitter a third as much as its hip centre).
    noise_sigma_frames : float
        Frame-to-frame correlation of the noise (Gaussian kernel, frames).
    noise_shared : float
        Share of the noise variance common to the joints of one body part.
    inferred_drift : float
        Random wander of an inferred joint while it is hidden (per axis).
    pull_depth, pull_centre : (float, float)
        Per-recording ranges: share of the way an inferred joint is pulled
        to the occluding surface, then toward the occluding part's middle.
    confusion : (float, float)
        Per-recording range of the pull of a far limb onto its near twin.
    foot_pull : (float, float)
        Per-recording range of the share of the way from a foot on the
        floor to its ankle.
    held_bones : dict
        ``{joint: weight}``: how firmly the tracker holds the bone ending at
        ``joint`` at the person's length (1 fixed, 0 free): a tracker that
        fits a body model with fixed segments keeps them nearly constant.
        The person's length is the recording's median of the raw estimate.
    rigid_girdles : bool
        Whether the shoulders move rigidly with the shoulder centre and the
        hips with the hip centre, random errors included (a tracker fitting
        rigid shoulder and pelvis blocks: their bone directions hardly
        jitter).
    feet_follow_hips : float
        Share of the hips' turn (about the floor's normal, relative to the
        line between the feet) that the tracker gives the feet: a body model
        that orients its feet with its hips turns them as the golfer turns,
        though real feet stay planted.
    confidence : {"binary", "graded"}
        ``"binary"``: 1 tracked, 0 inferred (the Kinect SDK's tracking
        state). ``"graded"``: a value in [0, 1] per joint that wanders
        smoothly around a per-joint level and drops with occlusion, clipped
        to [0, 1] (the MSR Action3D files: many exact 0s and 1s, a fifth
        fractional).
    confidence_level : dict
        ``{joint: (mean, sd)}`` of the graded confidence before clipping.
    confidence_sigma_s : float
        Time scale of the graded confidence's wander, seconds.

    Examples
    --------
    >>> import dataclasses
    >>> from skpose.datasets import TRACKERS, TrackerProfile
    >>> sdk = TRACKERS["kinect-sdk-v1"]
    >>> sdk.confidence, TRACKERS["msr-action3d"].confidence
    ('binary', 'graded')
    >>> mine = dataclasses.replace(sdk, name="sdk-with-deep-feet", depth_bias={"Foot*": 0.05})
    >>> isinstance(mine, TrackerProfile), float(mine.depth_bias_table.max())
    (True, 0.05)
    """

    name: str
    description: str
    offsets: dict
    depth_bias: dict = field(default_factory=dict)
    along_bone: dict = field(default_factory=lambda: {"Hand*": 0.02})
    person_spread: dict = field(default_factory=dict)
    limb_spread: float = 0.015
    wander: dict = field(default_factory=dict)
    wander_sigma_s: float = 0.5
    jitter: dict = field(default_factory=dict)
    depth_noise: float = 1.6e-3
    steady: dict = field(default_factory=dict)
    noise_sigma_frames: float = 0.7
    noise_shared: float = 0.8
    inferred_drift: float = 0.12
    pull_depth: tuple = (0.85, 1.0)
    pull_centre: tuple = (0.4, 0.7)
    confusion: tuple = (0.8, 1.0)
    foot_pull: tuple = (0.2, 0.45)
    held_bones: dict = field(default_factory=dict)
    rigid_girdles: bool = False
    feet_follow_hips: float = 0.0
    confidence: str = "binary"
    confidence_level: dict = field(default_factory=dict)
    confidence_sigma_s: float = 0.4

    def __post_init__(self):
        if self.confidence not in ("binary", "graded"):
            raise ValueError(f"confidence must be 'binary' or 'graded', got {self.confidence!r}.")
        unknown = set(self.offsets) - set(FRAMES)
        if unknown:
            raise ValueError(f"Unknown offset frames {sorted(unknown)}; choose from {FRAMES}.")
        arrays = {
            "offset_table": np.stack([sided(self.offsets.get(f, {}), width=3) for f in FRAMES]),
            "depth_bias_table": sided(self.depth_bias),
            "along_table": sided(self.along_bone),
            "wander_table": sided(self.wander),
            "person_table": sided(self.person_spread),
            "jitter_table": sided(self.jitter),
            "steady_table": sided(self.steady, default=1.0),
            "held_table": _bones(self.held_bones),
            "confidence_table": sided(self.confidence_level, width=2) if self.confidence_level else
            np.tile([1.0, 0.0], (KINECT20.n_joints, 1)),
        }
        for key, value in arrays.items():
            value.setflags(write=False)
            object.__setattr__(self, key, value)

    def __repr__(self):
        return f"TrackerProfile({self.name!r})"


# Lateral jitter of a tracked joint (Kinect v1 class trackers), metres.
_JITTER = {
    "HipCenter": 0.006, "Spine": 0.006, "ShoulderCenter": 0.006, "Head": 0.009,
    "Shoulder*": 0.010, "Elbow*": 0.013, "Wrist*": 0.015, "Hand*": 0.020,
    "Hip*": 0.012, "Knee*": 0.013, "Ankle*": 0.015, "Foot*": 0.019,
}

KINECT_SDK_V1 = TrackerProfile(
    name="kinect-sdk-v1",
    description=(
        "Kinect for Windows SDK v1 skeleton tracking: joint placement against marker joint "
        "centres (lifting study) and against the UTKinect-Action3D recordings."
    ),
    offsets={
        "pelvis": {
            "HipCenter": (0.0, 0.067, 0.0),
            "Spine": (0.0, 0.072, 0.0),
            "Hip*": (-0.016, 0.045, 0.0),
        },
        "thorax": {
            "ShoulderCenter": (0.0, 0.013, -0.015),
            # In the thorax's own frame (no camera tilt in it): the UTKinect Head is
            # 12-15 degrees ahead of the thorax's up (4-5 cm) standing, walking and
            # throwing, a generated one 8-13 degrees behind it without this offset.
            "Head": (0.0, 0.02, -0.075),
            "Shoulder*": (0.0, -0.045, 0.0),
        },
        "floor": {
            "Ankle*": (0.0, 0.045, 0.0),
            "Foot*": (0.0, 0.015, 0.0),
        },
    },
    # The SDK smooths its output: little frame-to-frame noise, but an error that
    # wanders slowly and differs between people.
    jitter={k: 0.35 * v for k, v in _JITTER.items()},
    depth_noise=0.8e-3,
    # Its legs are steadier than its trunk: UTKinect's ankles move 0.9-1.1 cm from
    # one kept frame to the next (median second difference), its hip centre 1.6 cm.
    steady={"Ankle*": 0.3, "Foot*": 0.6, "Knee*": 0.7, "Hip*": 0.75, "Shoulder*": 0.8},
    wander={"HipCenter": 0.008, "Spine": 0.008, "ShoulderCenter": 0.01, "Head": 0.012,
            "Shoulder*": 0.015, "Elbow*": 0.025, "Wrist*": 0.025, "Hand*": 0.03,
            "Hip*": 0.012, "Knee*": 0.022, "Ankle*": 0.022, "Foot*": 0.015},
    wander_sigma_s=0.6,
    # People differ most in where their limb joints are found; the trunk joints'
    # placement varies little between the UTKinect subjects (hip centre height
    # 6.4-7.6 cm above the hips over the 20 files).
    person_spread={"HipCenter": 0.006, "Spine": 0.006, "ShoulderCenter": 0.008, "Head": 0.01,
                   "Shoulder*": 0.01, "Elbow*": 0.02, "Wrist*": 0.02, "Hand*": 0.025,
                   "Hip*": 0.006, "Knee*": 0.02, "Ankle*": 0.02, "Foot*": 0.02},
)

MSR_ACTION3D = TrackerProfile(
    name="msr-action3d",
    description=(
        "The MSR Action3D tracker (Shotton et al. 2011 on a Kinect-class depth camera, 15 fps): "
        "a fitted body model with fixed segments, wide hips and the hip centre behind them."
    ),
    offsets={
        "pelvis": {
            "HipCenter": (0.0, 0.02, 0.10),
            "Spine": (0.0, 0.16, 0.08),
            "Hip*": (0.115, 0.09, -0.03),
        },
        "thorax": {
            "ShoulderCenter": (0.0, -0.02, -0.10),
            "Head": (0.0, 0.0, -0.125),
            "Shoulder*": (0.0, -0.04, 0.0),
        },
        "floor": {
            "Knee*": (0.01, -0.03, -0.015),
            "Foot*": (0.0, 0.0, -0.10),
        },
    },
    # Its forearms are long and its hands short (the wrist 3.5 cm further out:
    # a 7 cm hand segment in every file).
    along_bone={"Wrist*": 0.035, "Hand*": -0.005},
    # Its fitted shoulder girdle and pelvis hardly jitter; its hands do, more than the SDK's.
    jitter={**_JITTER, "Shoulder*": 0.005, "Hip*": 0.005, "Knee*": 0.007, "Ankle*": 0.008, "Foot*": 0.008,
            "Wrist*": 0.02, "Hand*": 0.035},
    held_bones={
        "ShoulderCenter": 1.0, "Shoulder*": 1.0, "Hand*": 1.0, "Hip*": 1.0, "Ankle*": 1.0, "Foot*": 1.0,
        "Elbow*": 0.9, "Wrist*": 0.9, "Knee*": 0.85,
    },
    rigid_girdles=True,
    feet_follow_hips=0.8,
    # Its body model is fitted per person: hip widths of 28-44 cm between the five golfers.
    person_spread={"HipCenter": 0.01, "Spine": 0.015, "ShoulderCenter": 0.01, "Head": 0.015,
                   "Shoulder*": 0.01, "Hip*": 0.025},
    confidence="graded",
    # Fitted to the share of exact 0s and 1s per joint in the a19 golf files (left and
    # right pooled): the derived trunk joints and the feet are almost always 0, the
    # hands, hips and ankles often fractional.
    confidence_level={
        "HipCenter": (-0.7, 0.8), "Spine": (-0.75, 0.65), "ShoulderCenter": (-0.4, 0.5), "Head": (1.55, 0.8),
        "Shoulder*": (4.0, 2.0), "Elbow*": (4.0, 2.0), "Wrist*": (3.5, 2.0), "Hand*": (0.7, 0.8),
        "Hip*": (0.8, 0.7), "Knee*": (5.0, 3.0), "Ankle*": (1.3, 0.65), "Foot*": (-1.5, 0.9),
    },
)

#: The tracker profiles by name.
TRACKERS = {p.name: p for p in (KINECT_SDK_V1, MSR_ACTION3D)}


def check_tracker(tracker):
    """The :class:`TrackerProfile` for a name or a profile; a ValueError lists the known names."""
    if isinstance(tracker, TrackerProfile):
        return tracker
    if isinstance(tracker, str) and tracker in TRACKERS:
        return TRACKERS[tracker]
    raise ValueError(f"Unknown tracker {tracker!r}; choose one of {sorted(TRACKERS)} or pass a TrackerProfile.")
