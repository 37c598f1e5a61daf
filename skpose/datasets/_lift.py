"""The floor-to-waist box lift: stand, reach, grasp, lift-off, rise, hold.

A symmetric two-handed lift of a box from the floor in front of the feet to
waist height, the task of the NIOSH lifting equation (Waters et al. 1993),
which needs the hands' and the ankles' positions at the origin (the grasp at
the floor) and at the destination (the box held at the waist). The performer
starts upright with the box on the floor in front, bends down and reaches for
it, grasps it with both hands on its sides (``grip="box"``: the hands are on
the box, symmetric about the body's midline, from the grasp on), lifts it and
stands up holding it at the waist. The feet stay planted throughout.

Two styles, chosen per performer: the **stoop** (knees nearly straight, the
trunk bent toward horizontal) and the **squat** (knees deeply bent, the trunk
more upright, the hips pushed back), and performers in between (a semi-squat).
The tag is the lift's progress: 0 standing before it, 0.35 at the grasp, 1
holding the box at the waist.
"""

from __future__ import annotations

import numpy as np

from ._keyframes import STAND, Action, build_table, channel, jitter_table

# Box handles (metres, 1.75 m performer, scaled): a box on the floor is grasped on
# its sides 0.2 m up, 0.42 m in front of the stance centre, and carried to the
# waist close to the body. Its width is drawn per take (not scaled: an object).
_WIDTH = (0.30, 0.40)

_STAND = {
    **STAND,
    "l_foot_x": 0.13, "r_foot_x": 0.13, "l_toe_out": 12, "r_toe_out": 12,
    "box_y": 0.2, "box_z": 0.42, "box_width": 0.35, "hold": 0.0,
}

_STOOP = (
    ("stand", 0.0, {}),
    ("reach", 0.2, {
        "pelvis_tilt": 45, "trunk_flex": 20, "neck_flex": -5, "pelvis_back": 0.10,
        "l_knee": 15, "r_knee": 15, "hold": 0.4,
        "l_sh_plane": 30, "l_sh_elev": 40, "r_sh_plane": 30, "r_sh_elev": 40,
    }),
    ("grasp", 0.35, {
        "pelvis_tilt": 82, "trunk_flex": 40, "neck_flex": -25, "pelvis_back": 0.18,
        "l_knee": 35, "r_knee": 35, "hold": 1.0,
    }),
    ("lift-off", 0.55, {
        "pelvis_tilt": 75, "trunk_flex": 32, "neck_flex": -20, "pelvis_back": 0.16,
        "l_knee": 30, "r_knee": 30, "box_y": 0.36, "box_z": 0.42,
    }),
    ("rise", 0.8, {
        "pelvis_tilt": 45, "trunk_flex": 15, "neck_flex": -5, "pelvis_back": 0.08,
        "l_knee": 15, "r_knee": 15, "box_y": 0.66, "box_z": 0.36,
    }),
    ("hold", 1.0, {
        "pelvis_tilt": 4, "trunk_flex": -2, "neck_flex": 5, "pelvis_back": 0.0,
        "l_knee": 5, "r_knee": 5, "box_y": 0.95, "box_z": 0.28,
    }),
)

# The squat differs in the bent keyframes only: knees bent, trunk more upright,
# hips lower and further back; the box a little closer.
_SQUAT_CHANGES = {
    "reach": {"pelvis_tilt": 25, "trunk_flex": 20, "pelvis_back": 0.10, "l_knee": 65, "r_knee": 65},
    "grasp": {"pelvis_tilt": 40, "trunk_flex": 32, "neck_flex": -10, "pelvis_back": 0.24,
              "l_knee": 118, "r_knee": 118, "box_z": 0.38},
    "lift-off": {"pelvis_tilt": 36, "trunk_flex": 28, "neck_flex": -8, "pelvis_back": 0.22,
                 "l_knee": 100, "r_knee": 100, "box_z": 0.38},
    "rise": {"pelvis_tilt": 24, "trunk_flex": 14, "pelvis_back": 0.14, "l_knee": 62, "r_knee": 62, "box_z": 0.33},
}

NAMES = tuple(k[0] for k in _STOOP)
TAGS = np.array([k[1] for k in _STOOP])
STOOP = build_table(_STAND, [k[2] for k in _STOOP])
SQUAT = build_table(_STAND, [{**k[2], **_SQUAT_CHANGES.get(k[0], {})} for k in _STOOP])

# Arm channels: what the arms do before the hands reach the box (the box holds them after).
_ARMS = [channel(f"{s}_{c}") for s in "lr" for c in ("sh_plane", "sh_elev", "elbow")]
_ASYMMETRIC = [channel(c) for c in (
    "pelvis_turn", "pelvis_side", "pelvis_x", "trunk_side", "trunk_turn", "neck_side", "neck_turn",
)]


def sample_tempo(rng, variation="wide"):
    """Per-performer speed: whole lifts from about 2 to 3.5 s."""
    return {"speed": rng.uniform(0.8, 1.4)}


def sample_durations(rng, tempo):
    """Seconds between the six keyframes of one lift."""
    base = np.array([0.6, 0.5, 0.35, 0.55, 0.6])
    return base * tempo["speed"] * rng.uniform(0.85, 1.15, size=base.size)


def vary(table, rng, amount=1.0, variation="wide"):
    """Style (``amount=1``: a new performer picks stoop, squat or in between), stance, box and reach."""
    t = table.copy()
    if amount >= 1.0:
        style = rng.choice([0.0, 1.0, rng.uniform(0.3, 0.7)], p=[0.4, 0.4, 0.2])
        t = t + style * (SQUAT - STOOP)
    # Stance width and toe-out hold for the whole lift (the feet stay planted).
    t[:, channel("l_foot_x")] *= 1.0 + amount * rng.uniform(-0.2, 0.35)
    t[:, channel("r_foot_x")] = t[:, channel("l_foot_x")]
    t[:, channel("r_toe_out")] = t[:, channel("l_toe_out")] = t[0, channel("l_toe_out")] + amount * rng.uniform(-8, 10)
    # The box: its width, how far in front it stands, how high its handles are.
    t[:, channel("box_width")] = rng.uniform(*_WIDTH)
    t[:, channel("box_z")] += amount * rng.uniform(-0.04, 0.04)
    t[:3, channel("box_y")] += amount * rng.uniform(-0.04, 0.04)  # the box waits on the floor
    t[-1, channel("box_y")] += amount * rng.uniform(-0.08, 0.05)
    t = jitter_table(t, rng, degrees=3.0 * amount, metres=0.0)
    # A symmetric lift: no turn or side bend, the right arm mirroring the left.
    t[:, _ASYMMETRIC] = 0.0
    t[:, _ARMS[3:]] = t[:, _ARMS[:3]]
    return t


LIFT = Action(
    name="lift",
    keyframe_names=NAMES,
    tags=TAGS,
    table=STOOP,
    sample_durations=sample_durations,
    sample_tempo=sample_tempo,
    vary=vary,
    grip="box",
)
