"""The overhand football throw: ready, wind-up, stride, release, follow-through, finish.

Right-handed thrower in the body frame, throwing forward (-z, toward the
sensor in a frontal view, as a player throws at the screen): the body turns
side-on with the ball drawn back behind the head, strides with the left foot,
whips the arm over the shoulder and follows through across the body
(after the usual phases of an overhand throw: wind-up, stride, arm cocking,
acceleration, deceleration).
"""

from __future__ import annotations

import numpy as np

from ._keyframes import Action, build_table, channel, jitter_table

_READY = {
    "pelvis_tilt": 4, "trunk_flex": 4, "neck_flex": 5,
    "l_foot_x": 0.15, "r_foot_x": 0.15, "l_toe_out": 10, "r_toe_out": 15,
    "l_knee": 12, "r_knee": 12,
    "l_sh_plane": 30, "l_sh_elev": 35, "l_sh_rot": 25, "l_elbow": 100,
    "r_sh_plane": 30, "r_sh_elev": 35, "r_sh_rot": 25, "r_elbow": 100,
}

_KEYFRAMES = (
    ("ready", 0.0, {}),
    ("wind-up", 0.35, {
        "pelvis_turn": 50, "trunk_turn": 35, "pelvis_x": 0.05, "trunk_side": 5,
        "r_sh_plane": -100, "r_sh_elev": 85, "r_sh_rot": -10, "r_elbow": 95, "r_clav_elev": 5,
        "l_sh_plane": -75, "l_sh_elev": 80, "l_sh_rot": 0, "l_elbow": 25,
        "l_foot_z": 0.10, "l_foot_y": 0.06, "l_knee": 25, "r_knee": 20, "r_toe_out": 40,
    }),
    ("stride", 0.55, {
        "pelvis_turn": 35, "trunk_turn": 45, "pelvis_x": 0.0, "pelvis_back": -0.20, "trunk_side": 0,
        "r_sh_plane": -105, "r_sh_elev": 90, "r_sh_rot": -45, "r_elbow": 95,
        "l_sh_plane": -65, "l_sh_elev": 70, "l_elbow": 35,
        "l_foot_z": 0.45, "l_foot_x": 0.12, "l_foot_y": 0.0, "l_toe_out": 15, "l_knee": 22, "r_knee": 22,
    }),
    ("release", 0.75, {
        "pelvis_turn": -10, "trunk_turn": -20, "trunk_flex": 15, "pelvis_back": -0.30, "trunk_side": -10,
        "r_sh_plane": -30, "r_sh_elev": 135, "r_sh_rot": -20, "r_elbow": 25, "r_clav_elev": 10,
        "l_sh_plane": -20, "l_sh_elev": 35, "l_elbow": 80,
        "l_knee": 15, "r_knee": 25, "r_heel": 30,
    }),
    ("follow-through", 0.95, {
        "pelvis_turn": -35, "trunk_turn": -20, "trunk_flex": 35, "pelvis_back": -0.33, "trunk_side": -5,
        "r_sh_plane": 60, "r_sh_elev": 55, "r_sh_rot": 30, "r_elbow": 20, "r_clav_elev": 0,
        "r_clav_prot": 20,
        "l_sh_plane": -10, "l_sh_elev": 20, "l_elbow": 60,
        "l_knee": 25, "r_knee": 40, "r_heel": 60,
    }),
    ("finish", 1.0, {
        "pelvis_turn": -25, "trunk_turn": -5, "trunk_flex": 15, "pelvis_back": -0.30, "trunk_side": 0,
        "r_sh_plane": 30, "r_sh_elev": 30, "r_sh_rot": 10, "r_elbow": 30, "r_clav_prot": 5,
        "l_sh_plane": 0, "l_sh_elev": 20, "l_elbow": 40,
        "l_knee": 15, "r_knee": 30, "r_heel": 40,
    }),
)

NAMES = tuple(k[0] for k in _KEYFRAMES)
TAGS = np.array([k[1] for k in _KEYFRAMES])
TABLE = build_table(_READY, [k[2] for k in _KEYFRAMES])

# Typical phase durations in seconds (wind-up is slow, the arm action fast).
_DURATIONS = np.array([0.60, 0.32, 0.18, 0.22, 0.45])


def sample_tempo(rng, variation="wide"):
    """Per-thrower speed: whole throws from about 1.3 to 2.2 s."""
    return {"speed": rng.uniform(0.75, 1.2)}


def sample_durations(rng, tempo):
    """Seconds between the six keyframes for one throw."""
    return _DURATIONS * tempo["speed"] * rng.uniform(0.85, 1.15, size=_DURATIONS.size)


def vary(table, rng, amount=1.0, variation="wide"):
    """Stride length, turn, arm slot and stance of one thrower (or one take)."""
    t = table.copy()
    stride = NAMES.index("stride")
    t[:, channel("l_foot_z")] *= 1.0 + amount * rng.uniform(-0.25, 0.2)
    turn = 1.0 + amount * rng.uniform(-0.15, 0.1)
    for c in ("pelvis_turn", "trunk_turn"):
        t[1:stride + 1, channel(c)] *= turn
    slot = amount * rng.uniform(-12.0, 12.0)
    t[stride:, channel("r_sh_elev")] += slot
    width = 1.0 + amount * rng.uniform(-0.2, 0.2)
    t[:, channel("r_foot_x")] *= width
    return jitter_table(t, rng, degrees=3.0 * amount, metres=0.01 * amount)


THROW = Action(
    name="throw",
    keyframe_names=NAMES,
    tags=TAGS,
    table=TABLE,
    sample_durations=sample_durations,
    sample_tempo=sample_tempo,
    vary=vary,
    grip=None,
)
