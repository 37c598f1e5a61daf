"""Argument checks shared by the public generators, with errors that name the argument."""

from __future__ import annotations

import numbers

import numpy as np

from ._golf import GOLF
from ._throw import THROW

ACTIONS = {"golf": GOLF, "throw": THROW}


def check_count(value, name, minimum=1):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}.")
    if value < minimum:
        raise ValueError(f"{name} must be at least {minimum}, got {value}.")
    return int(value)


def check_range(value, name, low=-np.inf, high=np.inf):
    """A ``(lo, hi)`` pair, or one number meaning ``(v, v)``, inside ``[low, high]``."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        value = (value, value)
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number or a (low, high) pair, got {value!r}.") from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi or lo < low or hi > high:
        raise ValueError(f"{name} must satisfy {low} <= low <= high <= {high}, got ({lo}, {hi}).")
    return lo, hi


def check_share(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 <= value <= 1:
        raise ValueError(f"{name} must be a share in [0, 1], got {value!r}.")
    return float(value)


def check_action(action):
    if not isinstance(action, str) or action not in ACTIONS:
        raise ValueError(f"Unknown action {action!r}; choose one of {sorted(ACTIONS)}.")
    return ACTIONS[action]


def check_frame_rate(frame_rate):
    if isinstance(frame_rate, bool) or not isinstance(frame_rate, numbers.Real) or not frame_rate > 0:
        raise ValueError(f"frame_rate must be a positive number, got {frame_rate!r}.")
    return float(frame_rate)
