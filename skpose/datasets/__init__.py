"""Data for skpose: a golf-swing / throw generator with a Kinect v1 error simulator,
the paper's splits, and readers for real recordings. Everything returns
:class:`sklearn.utils.Bunch` objects in the layout of ``docs/data-format.rst``.

One module per source, as in :mod:`sklearn.datasets`:

* generated data: :func:`make_swings` (``_generator``), :func:`simulate_kinect`
  (``_kinect``) with its :data:`TRACKERS` profiles (``_trackers``),
  :func:`load_paper_splits` (``_splits``), :class:`Camera` (``_camera``);
* how far generated tracker output is from a real tracker's: :func:`tracker_gap`,
  :func:`tracker_geometry` (``_gap``);
* tracker text files: :func:`read_msr_action3d`, :func:`read_kinect_sdk_text`,
  :func:`read_utkinect_labels` (``_tracker_text``);
* motion capture: :func:`read_c3d`, :func:`read_bvh`, :func:`gears_joint_centers`
  (``_mocap``);
* sensor placement and resampling: :func:`to_sensor_space`, :func:`resample`
  (``_placement``).
"""

from ._camera import Camera
from ._gap import tracker_gap, tracker_geometry
from ._generator import make_swings
from ._kinect import simulate_kinect
from ._mocap import CMU_JOINT_MAP, GEARS_REQUIRED_MARKERS, gears_joint_centers, read_bvh, read_c3d
from ._placement import resample, to_sensor_space
from ._splits import load_paper_splits
from ._tracker_text import MSR_JOINT_ORDER, read_kinect_sdk_text, read_msr_action3d, read_utkinect_labels
from ._trackers import TRACKERS, TrackerProfile

__all__ = [
    "CMU_JOINT_MAP",
    "Camera",
    "GEARS_REQUIRED_MARKERS",
    "MSR_JOINT_ORDER",
    "gears_joint_centers",
    "load_paper_splits",
    "make_swings",
    "read_bvh",
    "read_c3d",
    "read_kinect_sdk_text",
    "read_msr_action3d",
    "read_utkinect_labels",
    "resample",
    "simulate_kinect",
    "to_sensor_space",
    "tracker_gap",
    "tracker_geometry",
    "TRACKERS",
    "TrackerProfile",
]
