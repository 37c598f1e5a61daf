"""The golf swing: address, takeaway, top of backswing, downswing, impact, front swing, finish.

Right-handed golfer in the body frame: the ball lies in front (-z), the target
to the golfer's left (-x). Angles follow the usual coaching descriptions of a
full driver swing (e.g. shoulders about 90 degrees and hips about 45 degrees
turned at the top, hips about 40 degrees open and shoulders nearly square at
impact, chest facing past the target at the finish with the trail heel up).

Golfers differ (per golfer, less between one golfer's takes): backswing and
follow-through length (from a half, practice-like swing to a long one),
swing plane, stance width, posture (from a nearly upright stance, as people
swinging without a club stand in the MSR Action3D recordings, to a deep
address), knee flex, tempo, and the grip (some swing with the hands apart).
A third of them mime the swing without a club (the ``MIMED`` keyframes) and
some do something in between. A take may start standing upright, arms hanging, step into
the address, and relax back to standing after the finish (the action's
``"stand"`` and ``"relax"`` keyframes, tags 0 and 1).
"""

from __future__ import annotations

import numpy as np

from ._keyframes import Action, build_table, channel, jitter_table, with_approach

_KEYFRAMES = (
    ("address", 0.0, {}),
    ("takeaway", 0.2, {
        "pelvis_turn": 12, "trunk_turn": 30, "pelvis_x": 0.015,
        "l_sh_plane": 40, "l_sh_elev": 45, "l_wrist_dev": 35, "l_clav_prot": 18,
        "l_knee": 22, "l_knee_out": -6,
    }),
    ("top", 0.5, {
        "pelvis_turn": 42, "trunk_turn": 48, "pelvis_x": 0.03, "trunk_side": -2,
        "l_sh_plane": 62, "l_sh_elev": 92, "l_sh_rot": 10, "l_elbow": 8, "l_wrist_dev": 80,
        "l_wrist_flex": 10, "l_clav_prot": 25, "l_clav_elev": 8,
        "l_knee": 28, "l_knee_out": -15, "l_heel": 5, "r_knee": 18,
    }),
    ("downswing", 0.7, {
        "pelvis_turn": 8, "trunk_turn": 48, "pelvis_x": -0.03, "trunk_side": 10,
        "l_sh_plane": 48, "l_sh_elev": 72, "l_sh_rot": 5, "l_elbow": 4, "l_wrist_dev": 85,
        "l_clav_prot": 20, "l_clav_elev": 3,
        "l_knee": 20, "l_knee_out": -5, "l_heel": 0, "r_knee": 24, "r_knee_out": -10,
    }),
    ("impact", 0.8, {
        "pelvis_turn": -38, "trunk_turn": 32, "pelvis_x": -0.06, "trunk_side": 20, "pelvis_tilt": 20,
        "l_sh_plane": 14, "l_sh_elev": 38, "l_sh_rot": 0, "l_elbow": 0, "l_wrist_dev": 10,
        "l_wrist_flex": 20, "l_clav_prot": 12, "l_clav_elev": 0,
        "l_knee": 10, "l_knee_out": 0, "r_knee": 30, "r_knee_out": -22, "r_heel": 12,
    }),
    ("front swing", 0.95, {
        "pelvis_turn": -72, "trunk_turn": -12, "pelvis_x": -0.09, "trunk_side": 16, "pelvis_tilt": 14,
        "trunk_flex": 10, "neck_flex": 12,
        "l_sh_plane": -5, "l_sh_elev": 72, "l_sh_rot": -20, "l_elbow": 25, "l_wrist_dev": 55,
        "l_wrist_flex": 0, "l_clav_elev": 10,
        "l_knee": 6, "r_knee": 38, "r_knee_out": -32, "r_heel": 45, "r_toe_out": 0,
    }),
    ("finish", 1.0, {
        "pelvis_turn": -92, "trunk_turn": -22, "pelvis_x": -0.10, "trunk_side": 14, "pelvis_tilt": 6,
        "trunk_flex": 0, "neck_flex": 0,
        "l_sh_plane": -40, "l_sh_elev": 125, "l_sh_rot": -30, "l_elbow": 100, "l_wrist_dev": 40,
        "l_clav_elev": 15, "l_clav_prot": 5,
        "l_knee": 5, "l_toe_out": 28, "r_knee": 42, "r_knee_out": -42, "r_heel": 68, "r_toe_out": -15,
    }),
)

_ADDRESS = {
    "hold": 1.0,
    "grip_gap": 0.09,  # mid-palm to mid-palm along the shaft, lead hand above the trail hand
    "pelvis_tilt": 22, "trunk_flex": 16, "trunk_side": 8, "neck_flex": 22, "pelvis_back": 0.12,
    "l_sh_plane": 18, "l_sh_elev": 40, "l_elbow": 4, "l_wrist_flex": 25, "l_wrist_dev": 5,
    "l_clav_prot": 12, "r_clav_prot": 16, "r_clav_elev": -5,
    "l_foot_x": 0.23, "r_foot_x": 0.23, "l_toe_out": 22, "r_toe_out": 10,
    "l_knee": 20, "r_knee": 20,
}

# A swing mimed without a club, as in the MSR Action3D recordings: standing nearly
# upright, the arms straight and swung out to the side at chest height, hips and
# shoulders turning together (no coil), the trunk bending forward during the swing
# rather than at the address, a low follow-through.
_MIMED_ADDRESS = {
    "hold": 1.0, "grip_gap": 0.09,
    "pelvis_tilt": 5, "trunk_flex": 3, "neck_flex": 15,
    "l_sh_plane": 45, "l_sh_elev": 25, "l_clav_prot": 8, "r_clav_prot": 8,
    "l_foot_x": 0.13, "r_foot_x": 0.13, "l_toe_out": 12, "r_toe_out": 10,
    "l_knee": 6, "r_knee": 6,
}
_MIMED = (
    {},
    {"pelvis_turn": 18, "trunk_turn": 4, "pelvis_tilt": 10, "l_sh_plane": 55, "l_sh_elev": 45},
    {"pelvis_turn": 40, "trunk_turn": 6, "pelvis_tilt": 15, "trunk_flex": 12,
     "l_sh_plane": 55, "l_sh_elev": 82, "l_wrist_dev": 10},
    {"pelvis_turn": 15, "trunk_turn": 5, "pelvis_tilt": 18, "l_sh_plane": 45, "l_sh_elev": 55},
    {"pelvis_turn": 0, "trunk_turn": 0, "pelvis_tilt": 18, "l_sh_plane": 35, "l_sh_elev": 38, "l_wrist_dev": 0},
    {"pelvis_turn": -22, "trunk_turn": -3, "pelvis_tilt": 10, "trunk_flex": 6, "l_sh_plane": -5, "l_sh_elev": 45},
    {"pelvis_turn": -30, "trunk_turn": -3, "pelvis_tilt": 5, "trunk_flex": 3, "l_sh_plane": -15, "l_sh_elev": 50,
     "l_elbow": 5},
)

NAMES = ("stand",) + tuple(k[0] for k in _KEYFRAMES) + ("relax",)
TAGS = np.array([0.0] + [k[1] for k in _KEYFRAMES] + [1.0])
TABLE = with_approach(build_table(_ADDRESS, [k[2] for k in _KEYFRAMES]))
MIMED = with_approach(build_table(_MIMED_ADDRESS, _MIMED))
# How much golfers differ, per variation: "wide" covers people in front of a
# depth camera (the MSR Action3D golfers: mimed, half and practice swings, any
# stance), "paper" golfers with a driver, as in the paper's data (Shen et al.
# 2012). Ranges are for a new golfer (amount=1); uniform draws.
VARIATION = {
    "wide": {
        # (mix toward MIMED, probability); None: in between
        "styles": ((0.0, 0.5), (1.0, 0.35), (None, 0.15)),
        "total": (1.0, 3.0), "ratio": (2.4, 3.4), "follow_time": (0.7, 1.2),
        "length": (-0.6, 0.1), "arm_length": (-0.35, 0.1), "follow": (-0.1, 0.2),
        "posture": (-0.65, 0.15), "look_down": (-5.0, 20.0), "keep_eye": (0.5, 0.9),
        "apart": 0.4, "hip_share": (-0.15, 0.3), "arm_height": (-20.0, 10.0), "plane": (-30.0, 12.0),
        "stance": (-0.55, 0.12), "knee": (-8.0, 5.0), "jitter": 3.5,
    },
    "paper": {
        "styles": ((0.0, 1.0),),
        "total": (1.5, 3.0), "ratio": (2.6, 3.4), "follow_time": (0.8, 1.2),
        "length": (-0.25, 0.1), "arm_length": None, "follow": None,
        "posture": (0.0, 0.0), "look_down": (0.0, 0.0), "keep_eye": (0.0, 0.0),
        "apart": 0.0, "hip_share": (0.0, 0.0), "arm_height": (0.0, 0.0), "plane": (-12.0, 12.0),
        "stance": (-0.15, 0.12), "knee": (-5.0, 5.0), "jitter": 2.5,
    },
}


# Channels that a longer or shorter backswing scales (relative to address): the
# body's turn, and separately the lead arm's swing (people swinging without a
# club turn little but still swing the arms up to shoulder height).
_BACKSWING = [channel(c) for c in ("pelvis_turn", "trunk_turn", "l_knee_out")]
_ARM_SWING = [channel(c) for c in ("l_sh_plane", "l_sh_elev", "l_wrist_dev")]
# Channels that a shorter follow-through scales (relative to impact).
_FOLLOW = [channel(c) for c in (
    "pelvis_turn", "trunk_turn", "l_sh_plane", "l_sh_elev", "l_sh_rot", "l_elbow", "l_wrist_dev",
    "l_clav_elev", "r_knee", "r_knee_out", "r_heel",
)]
# Forward lean of the address posture, scaled per golfer (the head still looks at the ball).
_POSTURE = [channel(c) for c in ("pelvis_tilt", "trunk_flex", "pelvis_back")]
# A golfer who swings with the hands apart holds them this far apart along the "shaft".
_APART_GAP = (0.2, 0.5)


def sample_tempo(rng, variation="wide"):
    """Per-golfer timing: total swing 1-3 s (``"paper"``: 1.5-3 s), backswing:downswing about 3:1."""
    v = VARIATION[variation]
    return {
        "total": rng.uniform(*v["total"]),
        "ratio": rng.uniform(*v["ratio"]),
        "follow": rng.uniform(*v["follow_time"]),
        "approach": rng.uniform(0.4, 1.2),
        "relax": rng.uniform(0.4, 1.2),
    }


def sample_durations(rng, tempo):
    """Seconds between the nine keyframes for one swing of a golfer with ``tempo``."""
    total = tempo["total"] * rng.uniform(0.95, 1.05)
    ratio = tempo["ratio"] * rng.uniform(0.95, 1.05)
    backswing = total / (1.0 + 1.0 / ratio + tempo["follow"])
    downswing = backswing / ratio
    follow = total - backswing - downswing
    take = rng.uniform(0.3, 0.4)
    down = rng.uniform(0.5, 0.6)
    front = rng.uniform(0.3, 0.4)
    return np.array([
        tempo["approach"] * rng.uniform(0.85, 1.15),
        take * backswing, (1 - take) * backswing,
        down * downswing, (1 - down) * downswing,
        front * follow, (1 - front) * follow,
        tempo["relax"] * rng.uniform(0.85, 1.15),
    ])


def vary(table, rng, amount=1.0, variation="wide"):
    """Style, stance, posture, grip, swing plane and swing length of one golfer (``amount=1``) or one take."""
    v = VARIATION[variation]
    t = table.copy()
    if amount >= 1.0:  # a new golfer: with a club, miming, or in between
        styles = v["styles"]
        k = rng.choice(len(styles), p=[p for _, p in styles])
        mix = styles[k][0] if styles[k][0] is not None else rng.uniform(0.3, 0.7)
        t = t + mix * (MIMED - TABLE)
    address, top, down = NAMES.index("address"), NAMES.index("top"), NAMES.index("downswing")
    impact, finish = NAMES.index("impact"), NAMES.index("finish")
    swing = slice(address, finish + 1)
    # Backswing length: from a half (practice) swing to a long, past-parallel one,
    # and a follow-through that is cut short in proportion.
    length = 1.0 + amount * rng.uniform(*v["length"])
    arm_length = length if v["arm_length"] is None else 1.0 + amount * rng.uniform(*v["arm_length"])
    for channels, scale in ((_BACKSWING, length), (_ARM_SWING, arm_length)):
        for k, share in ((top, 1.0), (down, 0.6)):
            t[k, channels] = t[address, channels] + (1 + share * (scale - 1)) * (
                t[k, channels] - t[address, channels])
    follow = 1.0 if v["follow"] is None else min(1.0, length + amount * rng.uniform(*v["follow"]))
    for k in range(impact + 1, finish + 1):
        t[k, _FOLLOW] = t[impact, _FOLLOW] + follow * (t[k, _FOLLOW] - t[impact, _FOLLOW])
    # Posture: from nearly upright to a deep address, held through the swing.
    t[swing, _POSTURE] *= 1.0 + amount * rng.uniform(*v["posture"])
    # The head stays on the ball while the shoulders turn, looking down at it.
    t[swing, channel("neck_flex")] += amount * rng.uniform(*v["look_down"])
    keep_eye = amount * rng.uniform(*v["keep_eye"])
    turn = t[:, channel("pelvis_turn")] + t[:, channel("trunk_turn")]
    t[address:impact + 1, channel("neck_turn")] -= keep_eye * turn[address:impact + 1]
    if amount >= 1.0 and rng.uniform() < v["apart"]:
        t[:, channel("grip_gap")] = rng.uniform(*_APART_GAP)
        t[:, channel("grip_bar")] = rng.uniform(0.5, 1.0)
    # How the turn splits between hips and shoulders (without a club people
    # turn the hips nearly as much as the shoulders), and how high the lead arm goes.
    split = amount * rng.uniform(*v["hip_share"])
    arm = amount * rng.uniform(*v["arm_height"])
    for k in (top, down):
        total = t[k, channel("pelvis_turn")] + t[k, channel("trunk_turn")]
        t[k, channel("pelvis_turn")] += split * total
        t[k, channel("trunk_turn")] -= split * total
        t[k, channel("l_sh_elev")] += arm
    # Swing plane: flatter (arm more across the chest) or more upright (arm higher).
    plane = amount * rng.uniform(*v["plane"])
    t[top:down + 1, channel("l_sh_plane")] += plane
    t[top:down + 1, channel("l_sh_elev")] -= 0.6 * plane
    # Stance width and posture hold for the whole swing ("wide": from nearly feet
    # together, as people swinging without a club stand, to wider than the shoulders).
    t[:, channel("l_foot_x")] *= 1.0 + amount * rng.uniform(*v["stance"])
    t[:, channel("r_foot_x")] = t[:, channel("l_foot_x")]
    t[swing, channel("pelvis_tilt")] += amount * rng.uniform(-5.0, 5.0)
    t[swing, channel("l_knee")] += amount * rng.uniform(*v["knee"])
    t[swing, channel("r_knee")] += amount * rng.uniform(*v["knee"])
    t = jitter_table(t, rng, degrees=v["jitter"] * amount, metres=0.01 * amount)
    t[-1] = t[0]  # relaxing back to the stance the golfer started from
    return t


GOLF = Action(
    name="golf",
    keyframe_names=NAMES,
    tags=TAGS,
    table=TABLE,
    sample_durations=sample_durations,
    sample_tempo=sample_tempo,
    vary=vary,
    grip="club",
    approach=True,
)
