"""skpose: exemplar-based pose correction and tagging for depth-camera skeletons.

A scikit-learn compatible implementation of Shen et al., "Exemplar-Based Human
Action Pose Correction and Tagging" (CVPR 2012).

Data convention
---------------
* A skeleton frame is one row. ``X`` has shape ``(n_frames, 80)``: columns
  0-59 are the 20 joint positions in metres, joint-major (``x0, y0, z0, x1,
  ...``), columns 60-79 the per-joint confidences in [0, 1] (1 tracked,
  0 inferred). A 60-column ``X`` means "all joints tracked".
* Coordinates are Kinect skeleton space: metres, origin at the sensor, y up,
  z from the sensor into the scene, x toward the sensor's left (right-handed).
* Ground truth ``y`` for correction has shape ``(n_frames, 60)``; tags have
  shape ``(n_frames,)`` with values in [0, 1].
* ``groups`` gives one sequence id per row; within a sequence rows are in
  time order.
* Joints follow the Kinect SDK v1 order (see :data:`KINECT20`).

See ``docs/data-format.rst`` for the full description.
"""

from ._candidates import Candidates, candidates
from ._cascade import CascadeRegressor
from ._filters import HoltFilter, OneEuroFilter
from ._forest import OffsetForestRegressor
from ._leaves import LeafTable
from ._nearest import NearestExemplarRegressor
from ._normalizer import SkeletonNormalizer, bone_directions
from ._offset import OffsetRegressor
from ._causal import CausalStream
from ._temporal import TemporalSmoother
from ._scale import skeleton_scale
from ._skeleton import KINECT20, Skeleton, get_skeleton, register_skeleton
from ._validation import flatten_skeleton, unflatten_skeleton
from . import baselines, datasets, metrics

__version__ = "0.1.0"

__all__ = [
    "Candidates",
    "CausalStream",
    "CascadeRegressor",
    "HoltFilter",
    "KINECT20",
    "LeafTable",
    "NearestExemplarRegressor",
    "OffsetForestRegressor",
    "OneEuroFilter",
    "OffsetRegressor",
    "TemporalSmoother",
    "Skeleton",
    "SkeletonNormalizer",
    "baselines",
    "bone_directions",
    "candidates",
    "datasets",
    "flatten_skeleton",
    "get_skeleton",
    "metrics",
    "register_skeleton",
    "skeleton_scale",
    "unflatten_skeleton",
]
