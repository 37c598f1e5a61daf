"""The rig: named joint-angle channels -> bone rotations -> 20 joint positions.

Channels are what the keyframe tables speak: degrees for angles and metres
(for a 1.75 m person, scaled with the subject) for positions. Side channels
(``l_*``, ``r_*``) are anatomical, so the same value means the same movement
on either side: ``sh_plane > 0`` brings an arm toward the midline on both.

* Pelvis and trunk: ``pelvis_turn`` > 0 turns the pelvis to the person's
  right and ``trunk_turn`` the chest further (the shoulder turn is their sum),
  ``pelvis_tilt`` and ``trunk_flex`` > 0 bend forward (the spine's lean is
  their sum), ``*_side`` > 0 bend toward the right.
* Arms: the clavicle (``clav_elev`` up, ``clav_prot`` forward), the shoulder
  as plane of elevation / elevation / axial rotation (``sh_plane`` toward the
  midline, ``sh_elev`` away from hanging, ``sh_rot`` internal rotation, after
  the ISB convention), ``elbow`` flexion, ``wrist_flex`` and ``wrist_dev``.
* Legs are placed by inverse kinematics from planted feet: ``foot_x`` (outward),
  ``foot_z`` (forward), ``foot_y`` (lift), ``toe_out``, ``heel`` (heel raised
  over the toe), ``knee`` flexion and ``knee_out`` (knee pointing outward).
  The pelvis height follows from the stance and the knee flexion, so feet stay
  on the floor.
* ``pelvis_x`` (to the right) and ``pelvis_back`` move the pelvis over the stance.

A golf grip (``grip=True``) drives the trail arm by inverse kinematics so that
its hand holds the club just below the lead hand, which keeps the two hands
together through the swing the way a real grip does.
"""

from __future__ import annotations

import numpy as np

from ._body import _J, forward_kinematics, two_bone_ik
from ._rotations import mirrored, rot_x, rot_y, rot_z, unit

_CENTRAL = (
    "pelvis_turn", "pelvis_tilt", "pelvis_side", "pelvis_x", "pelvis_back",
    "trunk_flex", "trunk_side", "trunk_turn", "neck_flex", "neck_side",
)
_SIDED = (
    "clav_elev", "clav_prot", "sh_plane", "sh_elev", "sh_rot", "elbow", "wrist_flex", "wrist_dev",
    "foot_x", "foot_z", "foot_y", "toe_out", "heel", "knee", "knee_out",
)
CHANNELS = _CENTRAL + tuple(f"{s}_{c}" for s in "lr" for c in _SIDED)

# Metre-valued channels, given for the 1.75 m template and scaled per subject.
LENGTH_CHANNELS = frozenset(
    ["pelvis_x", "pelvis_back"] + [f"{s}_{c}" for s in "lr" for c in ("foot_x", "foot_z", "foot_y")]
)

_GRIP_GAP = 0.09  # mid-palm to mid-palm along the shaft, lead hand above the trail hand
_SIDES = (("l", "Left", True), ("r", "Right", False))


def _side(R, is_left):
    return mirrored(R) if is_left else R


def _arm_rotations(ch, s, is_left):
    """Clavicle, shoulder, elbow and wrist rotations of one arm (right-side formulas, mirrored)."""
    clav = rot_y(ch[f"{s}_clav_prot"]) @ rot_z(ch[f"{s}_clav_elev"])
    shoulder = rot_y(ch[f"{s}_sh_plane"]) @ rot_x(ch[f"{s}_sh_elev"]) @ rot_y(ch[f"{s}_sh_rot"])
    elbow = rot_x(ch[f"{s}_elbow"])
    wrist = rot_x(ch[f"{s}_wrist_flex"]) @ rot_z(ch[f"{s}_wrist_dev"])
    return [_side(R, is_left) for R in (clav, shoulder, elbow, wrist)]


def pose(body, ch, grip=False):
    """Joint positions of ``body`` for every frame of the channel curves.

    Parameters
    ----------
    body : Body
    ch : dict of str -> ndarray of shape (n,)
        Every name in :data:`CHANNELS`.
    grip : bool, default=False
        Right-handed golf grip: the right arm follows the left hand.

    Returns
    -------
    positions : ndarray of shape (n, 20, 3)
        World frame: floor at y = 0, stance centre at the origin, facing -z.
    """
    sc = body.scale
    ch = {k: (v * sc if k in LENGTH_CHANNELS else v) for k, v in ch.items()}
    n = ch["pelvis_turn"].shape[0]
    R = np.broadcast_to(np.eye(3), (n, 20, 3, 3)).copy()
    # Both the pelvis and the thorax turn about their own forward-tilted axes,
    # so the spine keeps its angle to the floor while the shoulders wind up
    # (the golfer's "maintained spine angle"); flexion and side bend of the
    # thorax are therefore given in the stance frame, not the turned pelvis frame.
    pelvis = rot_x(-ch["pelvis_tilt"]) @ rot_z(-ch["pelvis_side"]) @ rot_y(-ch["pelvis_turn"])
    thorax = (
        rot_x(-(ch["pelvis_tilt"] + ch["trunk_flex"]))
        @ rot_z(-ch["trunk_side"])
        @ rot_y(-(ch["pelvis_turn"] + ch["trunk_turn"]))
    )
    R[:, 0] = pelvis
    R[:, _J["ShoulderCenter"]] = np.swapaxes(pelvis, -1, -2) @ thorax
    R[:, _J["Head"]] = rot_x(-ch["neck_flex"]) @ rot_z(-ch["neck_side"])
    for s, name, is_left in _SIDES:
        bones = (f"Shoulder{name}", f"Elbow{name}", f"Wrist{name}", f"Hand{name}")
        for bone, rot in zip(bones, _arm_rotations(ch, s, is_left)):
            R[:, _J[bone]] = rot

    feet, ankles, knee_dirs = {}, {}, {}
    for s, name, is_left in _SIDES:
        sign = -1.0 if is_left else 1.0
        feet[s] = np.stack(
            [sign * ch[f"{s}_foot_x"], body.foot_height + ch[f"{s}_foot_y"], -ch[f"{s}_foot_z"]], axis=-1
        )
        heel = np.maximum(ch[f"{s}_heel"], 0.0)  # a heel cannot sink into the floor
        foot_rot = _side(rot_y(-ch[f"{s}_toe_out"]) @ rot_x(-heel), is_left)
        ankles[s] = feet[s] - foot_rot @ body.offsets[_J[f"Foot{name}"]]
        knee_yaw = 0.5 * ch["pelvis_turn"] + sign * (0.5 * ch[f"{s}_toe_out"] + ch[f"{s}_knee_out"])
        knee_dirs[s] = rot_y(-knee_yaw) @ np.array([0.0, -0.15, -1.0])

    # Pelvis height: as high as both legs allow at their knee flexion, so the
    # feet stay planted and neither leg is stretched past full extension.
    root_xz = np.stack([ch["pelvis_x"], np.zeros(n), ch["pelvis_back"]], axis=-1)
    heights = []
    for s, name, _ in _SIDES:
        l1, l2 = body.length(f"Knee{name}"), body.length(f"Ankle{name}")
        reach = np.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * np.cos(np.deg2rad(ch[f"{s}_knee"])))
        hip = root_xz + R[:, 0] @ body.offsets[_J[f"Hip{name}"]]
        horizontal = np.hypot(hip[:, 0] - ankles[s][:, 0], hip[:, 2] - ankles[s][:, 2])
        vertical = np.sqrt(np.clip(reach**2 - horizontal**2, 1e-4, None))
        heights.append(ankles[s][:, 1] + vertical - hip[:, 1])
    root = root_xz + np.stack([np.zeros(n), np.minimum(*heights), np.zeros(n)], axis=-1)

    pos, glob = forward_kinematics(body, root, R)
    for s, name, _ in _SIDES:
        knee, ankle = two_bone_ik(
            pos[:, _J[f"Hip{name}"]], ankles[s], body.length(f"Knee{name}"),
            body.length(f"Ankle{name}"), knee_dirs[s],
        )
        pos[:, _J[f"Knee{name}"]] = knee
        pos[:, _J[f"Ankle{name}"]] = ankle
        pos[:, _J[f"Foot{name}"]] = ankle + (feet[s] - ankles[s])
    if grip:
        _trail_hand_on_grip(body, pos, glob)
    return pos


def _trail_hand_on_grip(body, pos, glob):
    """Right arm by IK so that the right hand sits on the shaft below the left hand."""
    shaft = unit(pos[:, _J["HandLeft"]] - pos[:, _J["WristLeft"]])
    hand_target = pos[:, _J["HandLeft"]] + _GRIP_GAP * body.scale * shaft
    l_hand = body.length("HandRight")
    wrist_target = hand_target - l_hand * shaft
    # The trail elbow points to the ground (a "flying" elbow is a swing fault)
    # and a little out and back from the chest.
    pole = unit(glob[:, _J["ShoulderCenter"]] @ np.array([0.3, -0.3, 0.4]) + np.array([0.0, -1.0, 0.0]))
    elbow, wrist = two_bone_ik(
        pos[:, _J["ShoulderRight"]], wrist_target, body.length("ElbowRight"),
        body.length("WristRight"), pole,
    )
    pos[:, _J["ElbowRight"]] = elbow
    pos[:, _J["WristRight"]] = wrist
    pos[:, _J["HandRight"]] = wrist + l_hand * shaft
