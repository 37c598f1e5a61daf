"""Skeletons of today's trackers: Kinect v2 (25 joints) and Azure Kinect Body Tracking (32 joints).

Both templates are the body of :data:`~skpose.KINECT20`'s template (a 1.75 m
adult after Winter's stature fractions, facing the sensor, left side at -x)
with each tracker's own joints placed on it:

* the hip joints of both trackers sit at the height of their root (Kinect v2
  SpineBase, Azure PELVIS), where the Kinect SDK v1 puts HipCenter 6 cm above
  them; the templates' origin is the mid-hip point;
* Kinect v2 trunk joints at the heights the SDK 2.0 tracker gives them in the
  KERAAL sample recordings (medians over their 583 frames, scaled by the
  ratio of the template's leg to the recorded one): SpineMid 0.29 m,
  SpineShoulder 0.51 m, Neck 0.58 m and Head 0.72 m above the hips;
* Azure trunk and face joints where the SDK's joint diagram puts them
  (learn.microsoft.com/azure/kinect-dk/body-joints): navel and chest on the
  spine, the clavicles beside the neck's base, nose, eyes and ears around the
  head joint;
* hand tips at the whole hand length from the wrist (0.108 H, Winter 2009),
  thumbs 0.06 H from the wrist, pointing down, forward and inward.

Parents follow the SDKs: the Kinect v2 BodyBasics sample's bones (thumbs hang
from the wrists) and the Azure Kinect joint hierarchy table (face joints hang
from HEAD). Skeleton columns must list parents before children; Azure's enum
order already does, Kinect v2's does not (SpineShoulder, joint 20 of the
SDK's ``JointType``, is the parent of Neck and the shoulders), so KINECT25
moves SpineShoulder to column 2 and readers map the SDK order to it by name
(:data:`skpose.datasets.KINECT_V2_JOINT_ORDER`).
"""

from __future__ import annotations

import numpy as np

from ._skeleton import KINECT20, Skeleton, register_skeleton

__all__ = ["KINECT25", "AZURE32"]

_H = 1.75
_FORWARD = np.array([0.0, 0.0, -1.0])  # the template faces the sensor


def _body():
    """KINECT20's template joints, moved up so that the hip joints are at y = 0."""
    hip_level = KINECT20.template[KINECT20.index("HipLeft"), 1]
    return {name: pos - np.array([0.0, hip_level, 0.0]) for name, pos in zip(KINECT20.joint_names, KINECT20.template)}


def _hand_ends(body, side):
    """(hand tip, thumb) of one side, from its wrist and hand joints."""
    wrist, hand = body[f"Wrist{side}"], body[f"Hand{side}"]
    down = (hand - wrist) / np.linalg.norm(hand - wrist)
    inward = np.array([1.0 if side == "Left" else -1.0, 0.0, 0.0])
    thumb = 0.8 * down + 0.5 * _FORWARD + 0.3 * inward
    return wrist + 0.108 * _H * down, wrist + 0.06 * _H * thumb / np.linalg.norm(thumb)


def _limbs(body, naming):
    """Arm and leg joints of both sides under the tracker's names: ``naming(kinect20_name)``."""
    joints = {}
    for side in ("Left", "Right"):
        for part in ("Shoulder", "Elbow", "Wrist", "Hand", "Hip", "Knee", "Ankle", "Foot"):
            joints[naming(part, side)] = body[f"{part}{side}"]
        joints[naming("HandTip", side)], joints[naming("Thumb", side)] = _hand_ends(body, side)
    return joints


def _on_axis(**heights):
    return {name: np.array([0.0, y, 0.0]) for name, y in heights.items()}


_KINECT25_NAMES = (
    "SpineBase", "SpineMid", "SpineShoulder", "Neck", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)  # fmt: skip


def _kinect25_template():
    body = _body()
    joints = _on_axis(SpineBase=0.0, SpineMid=0.29, SpineShoulder=0.51, Neck=0.58, Head=0.72)
    joints.update(_limbs(body, lambda part, side: part + side))
    return np.array([joints[name] for name in _KINECT25_NAMES])


#: Kinect for Windows SDK 2.0 (Kinect v2), 25 joints; SpineShoulder moved before its children.
KINECT25 = Skeleton(
    name="kinect25",
    joint_names=_KINECT25_NAMES,
    parents=(-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19, 8, 7, 12, 11),
    template=_kinect25_template(),
    stable_joints=(
        "SpineMid", "SpineShoulder", "Head",
        "HipLeft", "HipRight", "KneeLeft", "KneeRight", "AnkleLeft", "AnkleRight",
    ),  # fmt: skip
    template_source=(
        "KINECT20's body (Winter 2009 fractions, 1.75 m); trunk heights after the Kinect SDK 2.0 "
        "tracker (KERAAL sample medians); hand tips and thumbs from Winter's hand length."
    ),
)

_AZURE32_NAMES = (
    "PELVIS", "SPINE_NAVEL", "SPINE_CHEST", "NECK",
    "CLAVICLE_LEFT", "SHOULDER_LEFT", "ELBOW_LEFT", "WRIST_LEFT", "HAND_LEFT", "HANDTIP_LEFT", "THUMB_LEFT",
    "CLAVICLE_RIGHT", "SHOULDER_RIGHT", "ELBOW_RIGHT", "WRIST_RIGHT", "HAND_RIGHT", "HANDTIP_RIGHT", "THUMB_RIGHT",
    "HIP_LEFT", "KNEE_LEFT", "ANKLE_LEFT", "FOOT_LEFT",
    "HIP_RIGHT", "KNEE_RIGHT", "ANKLE_RIGHT", "FOOT_RIGHT",
    "HEAD", "NOSE", "EYE_LEFT", "EAR_LEFT", "EYE_RIGHT", "EAR_RIGHT",
)  # fmt: skip


def _azure_name(part, side):
    return f"{part.upper()}_{side.upper()}"


def _azure32_template():
    body = _body()
    joints = _on_axis(PELVIS=0.0, SPINE_NAVEL=0.20, SPINE_CHEST=0.37, NECK=0.55, HEAD=0.70)
    joints.update(_limbs(body, _azure_name))
    head = joints["HEAD"]
    joints["NOSE"] = head + np.array([0.0, -0.01, -0.10])
    for side, sx in (("LEFT", -1.0), ("RIGHT", 1.0)):
        joints[f"CLAVICLE_{side}"] = np.array([sx * 0.04, 0.50, 0.0])
        joints[f"EYE_{side}"] = head + np.array([sx * 0.032, 0.03, -0.08])
        joints[f"EAR_{side}"] = head + np.array([sx * 0.075, 0.01, 0.0])
    return np.array([joints[name] for name in _AZURE32_NAMES])


def _azure32_parents():
    """Parent indices from the joint hierarchy table of the Azure Kinect documentation."""
    parent = {
        "SPINE_NAVEL": "PELVIS", "SPINE_CHEST": "SPINE_NAVEL", "NECK": "SPINE_CHEST", "HEAD": "NECK",
        "NOSE": "HEAD", "EYE_LEFT": "HEAD", "EAR_LEFT": "HEAD", "EYE_RIGHT": "HEAD", "EAR_RIGHT": "HEAD",
    }  # fmt: skip
    for s in ("LEFT", "RIGHT"):
        chain = ("SPINE_CHEST", f"CLAVICLE_{s}", f"SHOULDER_{s}", f"ELBOW_{s}", f"WRIST_{s}", f"HAND_{s}", f"HANDTIP_{s}")
        parent.update(zip(chain[1:], chain[:-1]))
        parent[f"THUMB_{s}"] = f"WRIST_{s}"
        leg = ("PELVIS", f"HIP_{s}", f"KNEE_{s}", f"ANKLE_{s}", f"FOOT_{s}")
        parent.update(zip(leg[1:], leg[:-1]))
    return [-1] + [_AZURE32_NAMES.index(parent[name]) for name in _AZURE32_NAMES[1:]]


#: Azure Kinect Body Tracking SDK, 32 joints in the SDK's ``k4abt_joint_id_t`` order.
AZURE32 = Skeleton(
    name="azure32",
    joint_names=_AZURE32_NAMES,
    parents=_azure32_parents(),
    template=_azure32_template(),
    stable_joints=(
        "SPINE_NAVEL", "SPINE_CHEST", "NECK", "HEAD",
        "HIP_LEFT", "HIP_RIGHT", "KNEE_LEFT", "KNEE_RIGHT", "ANKLE_LEFT", "ANKLE_RIGHT",
    ),  # fmt: skip
    template_source=(
        "KINECT20's body (Winter 2009 fractions, 1.75 m); trunk and face joints after the Azure Kinect "
        "body-joints diagram; hand tips and thumbs from Winter's hand length."
    ),
)

register_skeleton(KINECT25)
register_skeleton(AZURE32)
