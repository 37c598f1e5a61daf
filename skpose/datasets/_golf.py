"""The golf swing: address, takeaway, top of backswing, downswing, impact, front swing, finish.

Right-handed golfer in the body frame: the ball lies in front (-z), the target
to the golfer's left (-x). Angles follow the usual coaching descriptions of a
full driver swing (e.g. shoulders about 90 degrees and hips about 45 degrees
turned at the top, hips about 40 degrees open and shoulders nearly square at
impact, chest facing past the target at the finish with the trail heel up).
"""

from __future__ import annotations

import numpy as np

from ._keyframes import Action, build_table, channel, jitter_table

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
    "pelvis_tilt": 22, "trunk_flex": 16, "trunk_side": 8, "neck_flex": 22, "pelvis_back": 0.12,
    "l_sh_plane": 18, "l_sh_elev": 40, "l_elbow": 4, "l_wrist_flex": 25, "l_wrist_dev": 5,
    "l_clav_prot": 12, "r_clav_prot": 16, "r_clav_elev": -5,
    "l_foot_x": 0.23, "r_foot_x": 0.23, "l_toe_out": 22, "r_toe_out": 10,
    "l_knee": 20, "r_knee": 20,
}

NAMES = tuple(k[0] for k in _KEYFRAMES)
TAGS = np.array([k[1] for k in _KEYFRAMES])
TABLE = build_table(_ADDRESS, [k[2] for k in _KEYFRAMES])

# Channels that a longer or shorter backswing scales (relative to address).
_BACKSWING = [channel(c) for c in (
    "pelvis_turn", "trunk_turn", "l_sh_plane", "l_sh_elev", "l_wrist_dev", "l_knee_out",
)]


def sample_tempo(rng):
    """Per-golfer timing: total swing 1.5-3 s, backswing:downswing about 3:1."""
    return {
        "total": rng.uniform(1.5, 3.0),
        "ratio": rng.uniform(2.6, 3.4),
        "follow": rng.uniform(0.8, 1.2),
    }


def sample_durations(rng, tempo):
    """Seconds between the seven keyframes for one swing of a golfer with ``tempo``."""
    total = tempo["total"] * rng.uniform(0.95, 1.05)
    ratio = tempo["ratio"] * rng.uniform(0.95, 1.05)
    backswing = total / (1.0 + 1.0 / ratio + tempo["follow"])
    downswing = backswing / ratio
    follow = total - backswing - downswing
    take = rng.uniform(0.3, 0.4)
    down = rng.uniform(0.5, 0.6)
    front = rng.uniform(0.3, 0.4)
    return np.array([
        take * backswing, (1 - take) * backswing,
        down * downswing, (1 - down) * downswing,
        front * follow, (1 - front) * follow,
    ])


def vary(table, rng, amount=1.0):
    """Stance, posture, swing plane and backswing length of one golfer (or one take)."""
    t = table.copy()
    top, down = NAMES.index("top"), NAMES.index("downswing")
    # Backswing length: from a three-quarter swing to a long, past-parallel one.
    length = 1.0 + amount * rng.uniform(-0.25, 0.1)
    for k, share in ((top, 1.0), (down, 0.6)):
        t[k, _BACKSWING] = t[0, _BACKSWING] + (1 + share * (length - 1)) * (t[k, _BACKSWING] - t[0, _BACKSWING])
    # Swing plane: flatter (arm more across the chest) or more upright (arm higher).
    plane = amount * rng.uniform(-12.0, 12.0)
    t[top:down + 1, channel("l_sh_plane")] += plane
    t[top:down + 1, channel("l_sh_elev")] -= 0.6 * plane
    # Stance width and posture hold for the whole swing.
    t[:, channel("l_foot_x")] *= 1.0 + amount * rng.uniform(-0.15, 0.12)
    t[:, channel("r_foot_x")] = t[:, channel("l_foot_x")]
    t[:, channel("pelvis_tilt")] += amount * rng.uniform(-5.0, 5.0)
    t[:, channel("l_knee")] += amount * rng.uniform(-5.0, 5.0)
    t[:, channel("r_knee")] += amount * rng.uniform(-5.0, 5.0)
    return jitter_table(t, rng, degrees=2.5 * amount, metres=0.01 * amount)


GOLF = Action(
    name="golf",
    keyframe_names=NAMES,
    tags=TAGS,
    table=TABLE,
    sample_durations=sample_durations,
    sample_tempo=sample_tempo,
    vary=vary,
    grip=True,
)
