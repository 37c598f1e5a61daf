"""Today's trackers: the Kinect v2 (25 joints) and Azure Kinect (32 joints) skeletons."""

import numpy as np
import pytest

from skpose import AZURE32, KINECT20, KINECT25, get_skeleton, skeleton_scale
from skpose._missing import impute_missing_joints
from skpose.datasets import KINECT_V2_JOINT_ORDER

# The Kinect SDK 2.0 BodyBasics sample's bones, (parent, child), in the SDK's JointType names.
KINECT_V2_BONES = [
    ("SpineBase", "SpineMid"), ("SpineMid", "SpineShoulder"), ("SpineShoulder", "Neck"), ("Neck", "Head"),
    ("SpineShoulder", "ShoulderLeft"), ("ShoulderLeft", "ElbowLeft"), ("ElbowLeft", "WristLeft"),
    ("WristLeft", "HandLeft"), ("HandLeft", "HandTipLeft"), ("WristLeft", "ThumbLeft"),
    ("SpineShoulder", "ShoulderRight"), ("ShoulderRight", "ElbowRight"), ("ElbowRight", "WristRight"),
    ("WristRight", "HandRight"), ("HandRight", "HandTipRight"), ("WristRight", "ThumbRight"),
    ("SpineBase", "HipLeft"), ("HipLeft", "KneeLeft"), ("KneeLeft", "AnkleLeft"), ("AnkleLeft", "FootLeft"),
    ("SpineBase", "HipRight"), ("HipRight", "KneeRight"), ("KneeRight", "AnkleRight"), ("AnkleRight", "FootRight"),
]  # fmt: skip

# The Azure Kinect body-joints documentation: index, joint, parent (k4abt_joint_id_t order).
AZURE_TABLE = """
0 PELVIS -
1 SPINE_NAVEL PELVIS
2 SPINE_CHEST SPINE_NAVEL
3 NECK SPINE_CHEST
4 CLAVICLE_LEFT SPINE_CHEST
5 SHOULDER_LEFT CLAVICLE_LEFT
6 ELBOW_LEFT SHOULDER_LEFT
7 WRIST_LEFT ELBOW_LEFT
8 HAND_LEFT WRIST_LEFT
9 HANDTIP_LEFT HAND_LEFT
10 THUMB_LEFT WRIST_LEFT
11 CLAVICLE_RIGHT SPINE_CHEST
12 SHOULDER_RIGHT CLAVICLE_RIGHT
13 ELBOW_RIGHT SHOULDER_RIGHT
14 WRIST_RIGHT ELBOW_RIGHT
15 HAND_RIGHT WRIST_RIGHT
16 HANDTIP_RIGHT HAND_RIGHT
17 THUMB_RIGHT WRIST_RIGHT
18 HIP_LEFT PELVIS
19 KNEE_LEFT HIP_LEFT
20 ANKLE_LEFT KNEE_LEFT
21 FOOT_LEFT ANKLE_LEFT
22 HIP_RIGHT PELVIS
23 KNEE_RIGHT HIP_RIGHT
24 ANKLE_RIGHT KNEE_RIGHT
25 FOOT_RIGHT ANKLE_RIGHT
26 HEAD NECK
27 NOSE HEAD
28 EYE_LEFT HEAD
29 EAR_LEFT HEAD
30 EYE_RIGHT HEAD
31 EAR_RIGHT HEAD
"""


def test_registered_by_name():
    assert get_skeleton("kinect25") is KINECT25 and get_skeleton("azure32") is AZURE32
    assert (KINECT25.n_joints, AZURE32.n_joints) == (25, 32)


def test_kinect25_joints_and_parents_follow_the_sdk():
    assert sorted(KINECT25.joint_names) == sorted(KINECT_V2_JOINT_ORDER)
    bones = {(KINECT25.joint_names[KINECT25.parents[j]], KINECT25.joint_names[j]) for j in KINECT25.bones}
    assert bones == set(KINECT_V2_BONES)
    # the only joint out of the SDK's order is SpineShoulder, moved before its children
    assert [n for n in KINECT25.joint_names if n != "SpineShoulder"] == [
        n for n in KINECT_V2_JOINT_ORDER if n != "SpineShoulder"
    ]


def test_azure32_order_and_parents_follow_the_documentation():
    rows = [line.split() for line in AZURE_TABLE.strip().splitlines()]
    assert list(AZURE32.joint_names) == [name for _, name, _ in rows]
    assert [AZURE32.joint_names[p] if p >= 0 else "-" for p in AZURE32.parents] == [parent for *_, parent in rows]


@pytest.mark.parametrize("sk", [KINECT25, AZURE32], ids=lambda s: s.name)
def test_templates_are_the_kinect20_body(sk):
    T = sk.template
    # mirror symmetric, left at -x, facing the sensor (feet forward at -z)
    assert len(sk.mirror_pairs) >= 2
    left, right = sk.mirror_pairs[0]
    assert "LEFT" in sk.joint_names[left].upper() and T[left, 0] < 0
    # the same legs and arms as KINECT20's 1.75 m template
    k20 = dict(zip(KINECT20.joint_names[1:], KINECT20.template_bone_lengths))
    lengths = dict(zip(sk.joint_names[1:], sk.template_bone_lengths))
    for k20_name in ("KneeLeft", "AnkleLeft", "ElbowRight", "WristRight"):
        name = k20_name if sk is KINECT25 else k20_name.replace("Left", "_LEFT").replace("Right", "_RIGHT").upper()
        assert lengths[name] == pytest.approx(k20[k20_name], abs=1e-9)
    assert 1.55 < T[:, 1].max() - T[:, 1].min() < 1.7  # feet to head joint, as KINECT20
    assert skeleton_scale(1.2 * T[None] + [0.0, 0.0, 2.5], sk)[0] == pytest.approx(1.2)


@pytest.mark.parametrize("sk", [KINECT25, AZURE32], ids=lambda s: s.name)
def test_missing_joints_follow_the_yaw_on_other_skeletons(sk):
    """The imputation turns the template by the hips' yaw, found from the skeleton, not from names."""
    a = np.deg2rad(50.0)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    pose = 1.1 * sk.template @ R.T + [0.2, 0.1, 2.6]
    X = np.hstack([pose.reshape(1, -1), np.ones((1, sk.n_joints))])
    hand = sk.index("HandTipLeft" if sk is KINECT25 else "HANDTIP_LEFT")
    X[0, 3 * hand : 3 * hand + 3] = np.nan
    out = impute_missing_joints(X, sk)
    np.testing.assert_allclose(out[0, 3 * hand : 3 * hand + 3], pose[hand], atol=1e-9)
    assert out[0, sk.n_position_columns + hand] == 0.0


def test_kinect25_template_matches_real_kinect_v2_proportions():
    """Against the KERAAL Kinect v2 recordings: bone-length ratios to the shank within 25 %."""
    from helpers import shared_data
    from skpose.datasets import read_kinect_v2_text

    files = sorted(shared_data("keraal").glob("G3-Kinect-*.txt"))
    X = np.vstack([read_kinect_v2_text(f).X for f in files])
    pos = X[:, :75].reshape(-1, 25, 3)
    sk = KINECT25
    lengths = np.median(np.linalg.norm(pos[:, sk.bones] - pos[:, sk.parent_index[sk.bones]], axis=-1), axis=0)
    shank = sk.index("AnkleLeft") - 1
    ratio = (lengths / lengths[shank]) / (sk.template_bone_lengths / sk.template_bone_lengths[shank])
    trunk = [sk.index(n) - 1 for n in ("SpineMid", "SpineShoulder", "Neck", "Head", "KneeLeft", "ElbowLeft")]
    assert np.all(np.abs(ratio[trunk] - 1) < 0.25), dict(zip(np.array(sk.joint_names)[np.array(trunk) + 1], ratio[trunk]))
