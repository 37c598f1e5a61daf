"""The rig: named joint-angle channels -> bone rotations -> 20 joint positions.

Channels are what the keyframe tables speak: degrees for angles and metres
(for a 1.75 m person, scaled with the subject) for positions. Side channels
(``l_*``, ``r_*``) are anatomical, so the same value means the same movement
on either side: ``sh_plane > 0`` brings an arm toward the midline on both.

* Pelvis and trunk: ``pelvis_turn`` > 0 turns the pelvis to the person's
  right and ``trunk_turn`` the chest further (the shoulder turn is their sum),
  ``pelvis_tilt`` and ``trunk_flex`` > 0 bend forward (the spine's lean is
  their sum), ``*_side`` > 0 bend toward the right, ``neck_turn`` > 0 turns
  the head to the right relative to the chest.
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

Two grips drive arms by inverse kinematics instead of their angles, as far
as the ``hold`` channel says (0: the arm angles alone, 1: the hand on the
object), so a performer can reach for the object and let go of it:

* ``grip="club"`` (golf): the trail hand holds the club ``grip_gap`` below the
  lead hand along the shaft, which keeps the hands together through the swing
  the way a real grip does. A golfer who swings without a club may keep the
  hands apart as if holding a bar: ``grip_bar`` (0 to 1) turns the gap from
  the shaft toward the shoulder line, so the arms swing side by side.
* ``grip="box"`` (lifting): both hands go to the sides of a box of width
  ``box_width`` (metres, not scaled: an object) whose handles are ``box_y``
  above the floor and ``box_z`` in front of the stance centre, on the
  body's midline.
"""

from __future__ import annotations

import numpy as np

from ._body import _J, forward_kinematics, two_bone_ik
from ._rotations import mirrored, rot_x, rot_y, rot_z, unit

_CENTRAL = (
    "pelvis_turn", "pelvis_tilt", "pelvis_side", "pelvis_x", "pelvis_back",
    "trunk_flex", "trunk_side", "trunk_turn", "neck_flex", "neck_side", "neck_turn",
    "hold", "grip_gap", "grip_bar", "box_y", "box_z", "box_width",
)
_SIDED = (
    "clav_elev", "clav_prot", "sh_plane", "sh_elev", "sh_rot", "elbow", "wrist_flex", "wrist_dev",
    "foot_x", "foot_z", "foot_y", "toe_out", "heel", "knee", "knee_out",
)
CHANNELS = _CENTRAL + tuple(f"{s}_{c}" for s in "lr" for c in _SIDED)

# Metre-valued channels, given for the 1.75 m template and scaled per subject.
LENGTH_CHANNELS = frozenset(
    ["pelvis_x", "pelvis_back", "grip_gap", "box_y", "box_z"]
    + [f"{s}_{c}" for s in "lr" for c in ("foot_x", "foot_z", "foot_y")]
)
# Channels that neither sway nor get jittered: an object's size and how firmly it is held.
STILL_CHANNELS = frozenset(["hold", "grip_bar", "box_width"])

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


def pose(body, ch, grip=None):
    """Joint positions of ``body`` for every frame of the channel curves.

    Parameters
    ----------
    body : Body
    ch : dict of str -> ndarray of shape (n,)
        Every name in :data:`CHANNELS`.
    grip : {"club", "box"} or None, default=None
        ``"club"``: right-handed golf grip, the right arm follows the left
        hand; ``"box"``: both hands on the box (see the module docstring).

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
    R[:, _J["Head"]] = rot_y(-ch["neck_turn"]) @ rot_x(-ch["neck_flex"]) @ rot_z(-ch["neck_side"])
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
    if grip == "club":
        _trail_hand_on_grip(body, pos, glob, ch["grip_gap"], ch["grip_bar"], ch["hold"])
    elif grip == "box":
        _hands_on_box(body, pos, glob, ch)
    elif grip is not None:
        raise ValueError(f"Unknown grip {grip!r}; choose 'club', 'box' or None.")
    return pos


def _reach(body, pos, name, hand_target, hand_dir, pole):
    """One arm by two-bone IK so that its hand joint lands on ``hand_target``, pointing along ``hand_dir``."""
    l_hand = body.length(f"Hand{name}")
    elbow, wrist = two_bone_ik(
        pos[:, _J[f"Shoulder{name}"]], hand_target - l_hand * hand_dir, body.length(f"Elbow{name}"),
        body.length(f"Wrist{name}"), pole,
    )
    pos[:, _J[f"Elbow{name}"]] = elbow
    pos[:, _J[f"Wrist{name}"]] = wrist
    pos[:, _J[f"Hand{name}"]] = wrist + l_hand * hand_dir


def _trail_hand_on_grip(body, pos, glob, gap, bar, ch_hold):
    """Right arm by IK so that the right hand sits ``gap`` from the left hand, on the shaft or beside it."""
    shaft = unit(pos[:, _J["HandLeft"]] - pos[:, _J["WristLeft"]])
    across = unit(pos[:, _J["ShoulderRight"]] - pos[:, _J["ShoulderLeft"]])
    b = bar[:, None]
    hold = np.clip(ch_hold, 0.0, 1.0)[:, None]
    on_grip = pos[:, _J["HandLeft"]] + gap[:, None] * unit((1.0 - b) * shaft + b * across)
    hand_target = (1.0 - hold) * pos[:, _J["HandRight"]] + hold * on_grip
    # The trail elbow points to the ground (a "flying" elbow is a swing fault)
    # and a little out and back from the chest; arms side by side point theirs out.
    pole = unit(glob[:, _J["ShoulderCenter"]] @ np.array([0.3, -0.3, 0.4]) + np.array([0.0, -1.0, 0.0])
                + b * (glob[:, _J["ShoulderCenter"]] @ np.array([1.0, 0.0, 0.0])))
    reach_dir = unit(hand_target - pos[:, _J["ShoulderRight"]])
    _reach(body, pos, "Right", hand_target, unit((1.0 - b) * hold * shaft + (1.0 - (1.0 - b) * hold) * reach_dir),
           pole)


def _hands_on_box(body, pos, glob, ch):
    """Both arms by IK toward the handles of the box, blended by ``hold``.

    A box out of reach of either hand (short arms, a deep box) is held where
    both hands reach it: it is moved toward the shoulders until they do, so
    the hands stay on it, symmetric about the midline, at one height.
    """
    n = pos.shape[0]
    hold = np.clip(ch["hold"], 0.0, 1.0)[:, None]
    centre = np.stack([np.zeros(n), ch["box_y"], -ch["box_z"]], axis=-1)
    half = np.stack([0.5 * ch["box_width"], np.zeros(n), np.zeros(n)], axis=-1)
    reach = {name: body.length(f"Elbow{name}") + body.length(f"Wrist{name}") + body.length(f"Hand{name}")
             for _, name, _ in _SIDES}
    mid = 0.5 * (pos[:, _J["ShoulderLeft"]] + pos[:, _J["ShoulderRight"]])
    for _ in range(4):
        deficit = np.zeros(n)
        for _, name, is_left in _SIDES:
            handle = centre + (-half if is_left else half)
            far = np.linalg.norm(handle - pos[:, _J[f"Shoulder{name}"]], axis=-1) - 0.995 * reach[name]
            deficit = np.maximum(deficit, far)
        centre = centre + (np.maximum(deficit, 0.0) * (1.0 + 1e-3))[:, None] * unit(mid - centre)
    for _, name, is_left in _SIDES:
        handle = centre + (-half if is_left else half)
        target = (1.0 - hold) * pos[:, _J[f"Hand{name}"]] + hold * handle
        # Palms on the box's sides: the hand continues the line from the shoulder,
        # the elbow points out and back.
        sign = -1.0 if is_left else 1.0
        direction = unit(target - pos[:, _J[f"Shoulder{name}"]])
        pole = unit(glob[:, _J["ShoulderCenter"]] @ np.array([sign * 0.6, -0.4, 0.6]) + np.zeros((n, 3)))
        _reach(body, pos, name, target, direction, pole)
