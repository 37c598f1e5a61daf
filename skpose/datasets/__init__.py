"""Data for skpose: a golf-swing / throw generator with a Kinect v1 error simulator,
the paper's splits, readers for real recordings and writers for corrected ones.
Everything returns :class:`sklearn.utils.Bunch` objects in the layout of
``docs/data-format.rst``.

One module per source, as in :mod:`sklearn.datasets`:

* generated data: :func:`make_swings` (``_generator``), :func:`simulate_kinect`
  (``_kinect``) with its :data:`TRACKERS` profiles (``_trackers``),
  :func:`load_paper_splits` (``_splits``), :class:`Camera` (``_camera``);
* how far generated tracker output is from a real tracker's: :func:`tracker_gap`,
  :func:`tracker_geometry` (``_gap``); a real sensor's tilt from its recordings and the same
  frames seen level: :func:`camera_tilt`, :func:`level_sensor` (``_level``);
* tracker text files: :func:`read_msr_action3d`, :func:`read_kinect_sdk_text`,
  :func:`write_kinect_sdk_text`, :func:`read_utkinect_labels` (``_tracker_text``),
  :func:`read_kinect_v2_text` (``_kinect_v2``);
* Azure Kinect body tracking: :func:`read_azure_kinect_json` (``_azure``);
* skeleton CSV files: :func:`read_csv`, :func:`write_csv` (``_csv``);
* any recording, format by name or content: :func:`read_recording` (``_recordings``);
* training sets for ``skpose fit``: :func:`save_training_data`,
  :func:`load_training_data` (``_training``);
* motion capture: :func:`read_c3d`, :func:`read_bvh`, :func:`gears_joint_centers`
  (``_mocap``);
* pairing a tracker recording with motion capture of the same motion:
  :func:`pair_recordings`, :func:`default_joint_map`, :class:`PairingReport`
  (``_pairing``, with ``_clock`` and ``_rigid``);
* sensor placement and resampling: :func:`to_sensor_space`, :func:`resample`
  (``_placement``).
"""

from ._azure import AZURE_CONFIDENCE_LEVELS, read_azure_kinect_json
from ._camera import Camera
from ._csv import read_csv, write_csv
from ._gap import tracker_gap, tracker_geometry
from ._generator import make_swings
from ._kinect import simulate_kinect
from ._level import camera_tilt, level_sensor
from ._kinect_v2 import KINECT_V2_JOINT_ORDER, read_kinect_v2_text
from ._mocap import CMU_JOINT_MAP, GEARS_REQUIRED_MARKERS, gears_joint_centers, read_bvh, read_c3d
from ._pairing import PairingReport, default_joint_map, pair_recordings
from ._placement import resample, to_sensor_space
from ._recordings import READERS, read_recording
from ._splits import load_paper_splits
from ._tracker_text import (
    MSR_JOINT_ORDER,
    read_kinect_sdk_text,
    read_msr_action3d,
    read_utkinect_labels,
    write_kinect_sdk_text,
)
from ._trackers import TRACKERS, TrackerProfile
from ._training import TRAINING_DATA_VERSION, load_training_data, save_training_data

__all__ = [
    "AZURE_CONFIDENCE_LEVELS",
    "CMU_JOINT_MAP",
    "Camera",
    "camera_tilt",
    "GEARS_REQUIRED_MARKERS",
    "KINECT_V2_JOINT_ORDER",
    "MSR_JOINT_ORDER",
    "READERS",
    "TRAINING_DATA_VERSION",
    "PairingReport",
    "default_joint_map",
    "gears_joint_centers",
    "load_paper_splits",
    "level_sensor",
    "load_training_data",
    "make_swings",
    "pair_recordings",
    "read_azure_kinect_json",
    "read_bvh",
    "read_c3d",
    "read_csv",
    "read_kinect_sdk_text",
    "read_kinect_v2_text",
    "read_msr_action3d",
    "read_recording",
    "read_utkinect_labels",
    "resample",
    "save_training_data",
    "simulate_kinect",
    "to_sensor_space",
    "tracker_gap",
    "tracker_geometry",
    "TRACKERS",
    "TrackerProfile",
    "write_csv",
    "write_kinect_sdk_text",
]
