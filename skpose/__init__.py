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
* Joints follow the Kinect SDK v1 order (see :data:`KINECT20`); other trackers
  are other skeletons (:data:`KINECT25`, :data:`AZURE32`) with ``3 J`` /
  ``4 J`` columns.
* Forgiving input: ``(n, J, 3)`` / ``(n, J, 4)`` arrays, ``3 J`` columns after
  fitting on ``4 J`` and back, a joint at (0, 0, 0) untracked, a frame of
  zeros lost (``_validation``, one place for every estimator).

See ``docs/data-format.rst`` for the full description.

Module structure
----------------
The method, step by step (paper section and equations -> module):

* skeleton model, template, stable joints J_S (Sec. 3.2, Fig. 3a) -> ``_skeleton``;
  today's trackers (Kinect v2, Azure Kinect) -> ``_trackers``
* robust scale lambda(ST) (Eq. 1-2) -> ``_scale``
* features H(ST), ``SkeletonNormalizer`` (Sec. 3.2) -> ``_normalizer``; the
  joint-pair features beside them (hands to each other and to the trunk) -> ``_pairs``
* offsets D = (GT - ST) / lambda and CT = ST + lambda f (Eq. 3, 6), the RFRA and
  K-SYS targets -> ``_targets``; the offset meta-estimator -> ``_offset``;
  one forest for the skeleton and the tag (Eq. 3-6 with 16) -> ``_posetag``
* the random forest RFR and its leaf table (Sec. 3.3.2, Eq. 4) -> ``_forest``,
  ``_leaves``; compact pickles -> ``_compact``; the mirror images it also learns
  from (left and right swapped) -> ``_mirror``
* per-tree candidates and their kernel density P(D) (Eq. 5, 16) -> ``_candidates``,
  ``_density``
* the cascade RFRC (Eq. 7-12) -> ``_cascade``; a corrector adapted to one person
  from a few paired frames (an offset) or tracked frames (bone lengths) -> ``_calibrate``;
  bone lengths, their projection and running estimate -> ``_bones``
* the temporal energy (Eq. 13-18) and its minimisers -> ``_energy`` (numpy
  reference) and ``_kernels`` (compiled twin, module-level so numba's cache
  finds it; loaded lazily through ``_fastpath``); the model RFRT / RFRCT ->
  ``_temporal``; batch and streaming of every causal model -> ``_causal``
* the paper's baselines: K-SYS -> ``_nearest``, LR -> ``_logistic``, the
  factories -> ``baselines``; classic filters (One Euro, Kinect SDK Holt) -> ``_filters``
* metrics (Sec. 4.1.1, 4.2.1) -> ``metrics``; figures -> ``plotting``
* model files others can load safely (skops) -> ``_persist``, with the state
  kept out of files (``_state``) and the trees saved as checked arrays
  (``_compact``); ONNX graphs for other runtimes -> ``export``
* data: generator, simulator, paper splits, readers and writers -> ``datasets``
* the command line (``skpose demo|fit|correct|info``, ``python -m skpose``) ->
  ``_cli`` (parser, commands, exit status), ``_correct`` (a recording corrected
  frame by frame), ``_demo``, ``_progress``; model files -> ``_model_file``

Support modules: row layout and input checks (``_validation``), missing joints
(``_missing``), folds over sequences and out-of-fold predictions (``_folds``),
argument rules (``_params``), shared docstring text (``_docs``),
batch-independent reductions (``_reduce``), versions (``_info``), optional
dependencies imported on use (``_optional``), the compiled kernels' loader
(``_fastpath``).

Where to change what:

* a new skeleton (another tracker's joints): a :class:`Skeleton` in ``_trackers``
  (names, parents before children, a symmetric template, stable joints),
  registered by name; nothing else is per-skeleton (the imputation's yaw
  comes from the template's mirror pairs).
* a new input rule (what estimators accept): ``_validation``, the
  "forgiving input" section, and its line on ``docs/data-format.rst``.
* a new temporal energy term: the checklist in the docstring of ``_energy``
  (the term and its majoriser there, its twin in ``_kernels``, the state it
  needs in ``_temporal``, tests).
* a new reader: a module per source in ``datasets`` returning the Bunch layout
  of ``docs/data-format.rst`` (errors through ``datasets/_read_text.file_error``),
  exported from ``datasets/__init__`` and listed in ``docs/readers.rst``; a
  tracker format also goes into ``datasets/_recordings.READERS`` (then
  ``skpose correct`` reads it).
* a new baseline: a factory in ``baselines`` built from skpose and scikit-learn
  parts, added to ``SKELETON_BASELINES`` or ``TAG_BASELINES``; a new estimator
  class is picked up by ``tests/test_common.py`` once exported here.
"""

from ._candidates import Candidates, candidates
from ._calibrate import PersonCalibration
from ._cascade import CascadeRegressor
from ._filters import HoltFilter, OneEuroFilter
from ._info import show_versions
from ._forest import OffsetForestRegressor
from ._leaves import LeafTable
from ._mirror import mirror_skeletons
from ._nearest import NearestExemplarRegressor
from ._normalizer import SkeletonNormalizer, bone_directions
from ._pairs import DEFAULT_JOINT_PAIRS
from ._offset import OffsetRegressor
from ._posetag import PoseTagRegressor
from ._persist import load, save, trusted_types
from ._causal import CausalStream, SequenceRoutingWarning
from ._model_file import load_model, save_model
from ._temporal import TemporalSmoother
from ._scale import skeleton_scale
from ._skeleton import KINECT20, Skeleton, get_skeleton, register_skeleton
from ._trackers import AZURE32, KINECT25
from ._validation import flatten_skeleton, unflatten_skeleton
from . import metrics

__version__ = "0.1.0"

# Imported on first access (PEP 562): the generator needs scipy.signal and the
# baselines more of scikit-learn, which ``import skpose`` should not pay for.
_LAZY_SUBMODULES = ("baselines", "datasets", "export", "plotting")


def __getattr__(name):
    if name in _LAZY_SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY_SUBMODULES))


__all__ = [
    "AZURE32",
    "Candidates",
    "CausalStream",
    "CascadeRegressor",
    "DEFAULT_JOINT_PAIRS",
    "HoltFilter",
    "KINECT20",
    "KINECT25",
    "LeafTable",
    "NearestExemplarRegressor",
    "OffsetForestRegressor",
    "PersonCalibration",
    "PoseTagRegressor",
    "OneEuroFilter",
    "OffsetRegressor",
    "SequenceRoutingWarning",
    "TemporalSmoother",
    "Skeleton",
    "SkeletonNormalizer",
    "baselines",
    "bone_directions",
    "candidates",
    "datasets",
    "flatten_skeleton",
    "get_skeleton",
    "load",
    "load_model",
    "metrics",
    "mirror_skeletons",
    "register_skeleton",
    "save",
    "save_model",
    "show_versions",
    "skeleton_scale",
    "trusted_types",
    "unflatten_skeleton",
]
