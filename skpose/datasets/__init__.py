"""Data for skpose: a golf-swing / throw generator with a Kinect v1 error simulator,
the paper's splits, and readers for real recordings. Everything returns
:class:`sklearn.utils.Bunch` objects in the layout of ``docs/data-format.rst``.
"""

from . import _generator, _readers
from ._generator import *  # noqa: F401,F403
from ._readers import *  # noqa: F401,F403

__all__ = [*_generator.__all__, *_readers.__all__]
