"""Rigid-segment body model on the KINECT20 skeleton: subject sizes, forward and inverse kinematics.

A subject is the template scaled to a stature with small per-segment
proportion changes; the motion is a set of bone rotations. Bones keep their
length in every frame by construction, which is what makes the ground truth
rigid while the simulated tracker output is not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._skeleton import KINECT20
from ._rotations import unit

_SK = KINECT20
_TEMPLATE_HEIGHT = 1.75
_J = {name: i for i, name in enumerate(_SK.joint_names)}

# Segments whose proportions vary together between people (left and right alike).
_SEGMENTS = {
    "trunk": ("Spine", "ShoulderCenter"),
    "neck": ("Head",),
    "shoulder_width": ("ShoulderLeft", "ShoulderRight"),
    "upper_arm": ("ElbowLeft", "ElbowRight"),
    "forearm": ("WristLeft", "WristRight"),
    "hand": ("HandLeft", "HandRight"),
    "hip_width": ("HipLeft", "HipRight"),
    "thigh": ("KneeLeft", "KneeRight"),
    "shin": ("AnkleLeft", "AnkleRight"),
    "foot": ("FootLeft", "FootRight"),
}


@dataclass(frozen=True)
class Body:
    """One subject's skeleton at rest, in the body frame (x right, y up, facing -z).

    Attributes
    ----------
    height : float
        Stature in metres.
    offsets : ndarray of shape (20, 3)
        Rest vector from each joint's parent to the joint (zero for the root).
    """

    height: float
    offsets: np.ndarray

    @property
    def scale(self):
        """Stature relative to the 1.75 m template."""
        return self.height / _TEMPLATE_HEIGHT

    def length(self, joint):
        """Length of the bone ending at ``joint`` (a name)."""
        return float(np.linalg.norm(self.offsets[_J[joint]]))

    @property
    def foot_height(self):
        """Height of the Kinect foot joint above the floor when the sole is flat."""
        return 0.04 * self.scale


def make_body(height, proportions=None):
    """Template scaled to ``height`` metres; ``proportions`` maps segment -> factor."""
    parents = _SK.parent_index
    offsets = _SK.template - _SK.template[np.maximum(parents, 0)]
    offsets[0] = 0.0
    offsets = offsets * (height / _TEMPLATE_HEIGHT)
    for segment, factor in (proportions or {}).items():
        for joint in _SEGMENTS[segment]:
            offsets[_J[joint]] *= factor
    offsets.setflags(write=False)
    return Body(float(height), offsets)


# Spread of each segment group's length relative to stature between people.
_PROPORTION_JITTER = 0.03


def sample_body(rng, height_range):
    """A random subject: uniform stature, each segment's proportion jittered by ~3 %."""
    height = rng.uniform(*height_range)
    factors = np.clip(1.0 + _PROPORTION_JITTER * rng.standard_normal(len(_SEGMENTS)), 0.9, 1.1)
    return make_body(height, dict(zip(_SEGMENTS, factors)))


def forward_kinematics(body, root_position, rotations):
    """Joint positions from bone rotations.

    Parameters
    ----------
    body : Body
    root_position : ndarray of shape (n, 3)
        HipCenter in the world frame.
    rotations : ndarray of shape (n, 20, 3, 3)
        ``rotations[:, 0]`` is the pelvis orientation; ``rotations[:, j]``
        turns the bone from ``parent[j]`` to ``j`` (and everything below it)
        relative to the parent bone.

    Returns
    -------
    positions : ndarray of shape (n, 20, 3)
    """
    n = root_position.shape[0]
    parents = _SK.parent_index
    glob = np.empty((n, _SK.n_joints, 3, 3))
    pos = np.empty((n, _SK.n_joints, 3))
    glob[:, 0] = rotations[:, 0]
    pos[:, 0] = root_position
    for j in range(1, _SK.n_joints):
        p = parents[j]
        glob[:, j] = glob[:, p] @ rotations[:, j]
        pos[:, j] = pos[:, p] + glob[:, j] @ body.offsets[j]
    return pos, glob


def two_bone_ik(root, target, l1, l2, pole):
    """Place the middle joint of a two-bone chain (hip-knee-ankle, shoulder-elbow-wrist).

    The chain is bent in the plane spanned by root->target and ``pole``; a
    target out of reach is approached along the same line and the end lands
    at full reach, so both bones keep their lengths exactly.

    Parameters
    ----------
    root, target, pole : ndarray of shape (n, 3)
    l1, l2 : float
        Lengths of the first and second bone.

    Returns
    -------
    middle, end : ndarray of shape (n, 3)
    """
    axis = target - root
    d = np.linalg.norm(axis, axis=-1, keepdims=True)
    u = unit(axis)
    d = np.clip(d, abs(l1 - l2) + 1e-6, l1 + l2 - 1e-9)
    cos_a = (l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)
    sin_a = np.sqrt(np.clip(1.0 - cos_a * cos_a, 0.0, None))
    v = unit(pole - np.sum(pole * u, axis=-1, keepdims=True) * u)
    middle = root + l1 * (cos_a * u + sin_a * v)
    end = root + d * u
    return middle, end
