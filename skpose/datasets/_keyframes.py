"""Actions as keyframed joint-angle curves, and their synthesis into channel curves over time.

An :class:`Action` is a table of keyframes (a pose plus its tag) over the rig
channels, a sampler for the durations between keyframes, and a function that
varies the keyframes per subject and per sequence (swing plane, backswing
length, stance, ...). Synthesis interpolates the keyframes in time with a
monotone cubic, holds the first and last pose before and after the action,
and adds slow postural sway, so the ground truth moves continuously and
the tag rises monotonically from 0 to 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ._curves import hermite_keyframes, smooth_noise
from ._rig import CHANNELS, LENGTH_CHANNELS, STILL_CHANNELS

_INDEX = {c: i for i, c in enumerate(CHANNELS)}


@dataclass(frozen=True)
class Action:
    """A keyframed action.

    Attributes
    ----------
    name : str
    keyframe_names : tuple of str
    tags : ndarray of shape (n_keys,)
        Increasing stage values, 0 for the first keyframe and 1 for the last.
    table : ndarray of shape (n_keys, n_channels)
        Channel values of each keyframe for a right-handed performer.
    sample_durations : callable
        ``sample_durations(rng, tempo)`` -> seconds between consecutive
        keyframes; ``tempo`` is a dict of subject-level timing draws.
    sample_tempo : callable
        ``sample_tempo(rng, variation)`` -> dict of per-subject timing preferences.
    vary : callable
        ``vary(table, rng, amount, variation)`` -> a varied copy of the table;
        ``amount`` is 1 for a new subject and smaller for another take of the
        same one; ``variation`` is ``"wide"`` or ``"paper"`` (how much
        performers differ; actions without the distinction ignore it).
    grip : str or None
        What the hands hold: ``"club"`` (golf: the trail hand on the shaft
        below the lead hand), ``"box"`` (both hands on the sides of a box)
        or None (free arms).
    approach : bool
        Whether the first and the last keyframe are a standing approach and
        a relaxation back to standing (``"stand"`` and ``"relax"``), which a
        take may leave out (:func:`trim_approach`).
    """

    name: str
    keyframe_names: tuple
    tags: np.ndarray
    table: np.ndarray
    sample_durations: Callable
    sample_tempo: Callable
    vary: Callable
    grip: str | None = None
    approach: bool = False

    def key(self, name):
        """Row of keyframe ``name`` in :attr:`table`."""
        return self.keyframe_names.index(name)


def channel(name):
    """Column of channel ``name``; an unknown name is a bug in a keyframe table."""
    try:
        return _INDEX[name]
    except KeyError:
        raise KeyError(f"Unknown rig channel {name!r}.") from None


def build_table(base, keyframes):
    """Stack keyframe dicts (each overriding the previous keyframe) into a table.

    Each keyframe inherits the values of the one before it, so a table only
    lists what changes from pose to pose.
    """
    row = np.zeros(len(CHANNELS))
    for name, value in base.items():
        row[channel(name)] = value
    rows = []
    for overrides in keyframes:
        row = row.copy()
        for name, value in overrides.items():
            row[channel(name)] = value
        rows.append(row)
    return np.array(rows)


# Foot placement is set by the keyframes alone: planted feet neither sway nor
# get jittered, so they never slide.
_PLANTED = ("foot_", "toe_out", "heel")
# Slow postural sway: standard deviation (degrees or metres) and time scale.
_SWAY_DEG = 0.8
_SWAY_M = 0.004
_SWAY_SIGMA_S = 0.35


def _is_planted(name):
    return name in STILL_CHANNELS or any(part in name for part in _PLANTED)


def _per_channel(degrees, metres):
    return np.array([
        0.0 if _is_planted(c) else metres if c in LENGTH_CHANNELS else degrees for c in CHANNELS
    ])


# Standing upright, arms hanging a little in front of the thighs, knees soft: how
# a performer waits before an action and relaxes after it.
STAND = {
    "pelvis_tilt": 3, "neck_flex": 3, "l_knee": 5, "r_knee": 5,
    "l_sh_plane": 20, "l_sh_elev": 4, "l_elbow": 8, "r_sh_plane": 20, "r_sh_elev": 4, "r_elbow": 8,
}


def standing_row(row):
    """The :data:`STAND` pose on the feet (and with the objects) of keyframe ``row``."""
    out = np.zeros(len(CHANNELS))
    keep = [i for i, c in enumerate(CHANNELS) if (_is_planted(c) and c != "hold") or c.startswith(("grip_", "box_"))]
    out[keep] = row[keep]
    for name, value in STAND.items():
        out[channel(name)] = value
    return out


def with_approach(table):
    """``table`` between a standing first keyframe and a standing last one (``Action.approach``)."""
    stand = standing_row(table[0])
    return np.vstack([stand, table, stand])


def jitter_table(table, rng, degrees, metres):
    """Independent Gaussian jitter on every keyframe value (a performer's idiosyncrasy)."""
    return table + rng.standard_normal(table.shape) * _per_channel(degrees, metres)


def action_frames(durations, frame_rate):
    """Frames from the first to the last keyframe (at least one per segment)."""
    return max(int(round(float(np.sum(durations)) * frame_rate)), len(durations))


def trim_approach(table, durations, tags):
    """A take without the standing approach and relaxation: first and last keyframes dropped."""
    return table[1:-1], durations[1:-1], tags[1:-1]


def synthesize(table, tags, durations, n_before, n_after, frame_rate, rng):
    """Channel curves and tags of one sequence.

    ``tags`` gives the tag of each keyframe (row of ``table``).

    The action starts at frame ``n_before`` (after a held first pose) and its
    last keyframe is frame ``n_before + n_action``, followed by ``n_after``
    frames of the held last pose, so ``n_frames = n_before + n_action + 1 + n_after``
    with ``n_action = action_frames(durations, frame_rate)``.

    Returns
    -------
    channels : dict of str -> ndarray of shape (n_frames,)
    tags : ndarray of shape (n_frames,)
    """
    durations = np.asarray(durations, dtype=np.float64)
    n_action = action_frames(durations, frame_rate)
    # Stretch the segments so the last keyframe falls exactly on a frame.
    durations = durations * (n_action / frame_rate) / durations.sum()
    t_keys = n_before / frame_rate + np.concatenate([[0.0], np.cumsum(durations)])
    n_frames = n_before + n_action + 1 + n_after
    t = np.arange(n_frames) / frame_rate
    curves = hermite_keyframes(t_keys, table, t)
    tags = np.clip(hermite_keyframes(t_keys, np.asarray(tags, dtype=np.float64)[:, None], t)[:, 0], 0.0, 1.0)
    sway = smooth_noise(rng, n_frames, (len(CHANNELS),), _SWAY_SIGMA_S * frame_rate)
    curves = curves + _per_channel(_SWAY_DEG, _SWAY_M) * sway
    return {c: curves[:, i] for i, c in enumerate(CHANNELS)}, tags
