"""Docstring text that many functions and estimators share, written once.

A docstring line holding only ``%(name)s`` is replaced by the entry ``name``
of :data:`SHARED`, indented like the placeholder, by :func:`fill_doc`.
"""

from __future__ import annotations

import re

__all__ = ["SHARED", "fill_doc"]

SHARED = {
    "skeleton": """\
skeleton : str or Skeleton, default="kinect20"
    The joint layout of the rows: a registered name (``"kinect20"``, the
    Kinect SDK v1's 20 joints; ``"kinect25"``, Kinect v2; ``"azure32"``,
    Azure Kinect; or any name given to :func:`~skpose.register_skeleton`)
    or a :class:`~skpose.Skeleton`. A row holds ``3 J`` joint positions,
    optionally followed by ``J`` confidences; ``(n, J, 3)`` and ``(n, J, 4)``
    arrays work too (see :doc:`/data-format`).""",
    "motion_pair": """\
y_true, y_pred : array-like of shape (n_frames,), (n_frames, 3 J) or (n_frames, J, 3)
    Tags or skeletons. NaN in ``y_true`` marks a joint without ground
    truth, which is skipped.""",
}

_PLACEHOLDER = re.compile(r"^(?P<indent>[ \t]*)%\((?P<name>\w+)\)s[ \t]*$", re.MULTILINE)


def _indented(match):
    text = SHARED[match.group("name")]
    return "\n".join(match.group("indent") + line if line else line for line in text.split("\n"))


def fill_doc(obj):
    """Decorator filling the shared entries into ``obj.__doc__``; returns ``obj``."""
    if obj.__doc__:
        obj.__doc__ = _PLACEHOLDER.sub(_indented, obj.__doc__)
    return obj
