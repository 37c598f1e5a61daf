"""The actions the generator can perform, by name.

Each action is an :class:`~skpose.datasets._keyframes.Action` (keyframed
joint-angle curves with their tags) defined in a module of its own; this
registry is the one place that lists them.
"""

from __future__ import annotations

from ._golf import GOLF
from ._lift import LIFT
from ._throw import THROW

__all__ = ["ACTIONS", "check_action"]

ACTIONS = {"golf": GOLF, "throw": THROW, "lift": LIFT}


def check_action(action):
    """The :class:`Action` named ``action``; a ValueError lists the known names."""
    if not isinstance(action, str) or action not in ACTIONS:
        raise ValueError(f"Unknown action {action!r}; choose one of {sorted(ACTIONS)}.")
    return ACTIONS[action]
