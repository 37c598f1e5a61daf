"""The box-lift action: tags, styles, planted feet, hands on the box."""

import numpy as np
import pytest

from skpose import KINECT20
from skpose.datasets import make_swings
from skpose.datasets._actions import ACTIONS
from skpose.datasets._lift import NAMES

J = KINECT20.index
GRASP = 0.35


@pytest.fixture(scope="module")
def lifts():
    return make_swings(12, "lift", hold_before=0.3, hold_after=0.3, random_state=11)


def _takes(data):
    for g in np.unique(data.groups):
        rows = np.flatnonzero(data.groups == g)
        yield rows, data.cameras[g].from_sensor(data.y[rows].reshape(-1, 20, 3))


def _knee_flexion(W, k, side):
    a = W[k, J(f"Hip{side}")] - W[k, J(f"Knee{side}")]
    b = W[k, J(f"Ankle{side}")] - W[k, J(f"Knee{side}")]
    return 180.0 - np.degrees(np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b)))


def test_lift_is_registered_with_its_keyframes(lifts):
    assert "lift" in ACTIONS and lifts.action == "lift"
    assert list(lifts.keyframes) == list(NAMES) == ["stand", "reach", "grasp", "lift-off", "rise", "hold"]
    assert lifts.keyframes["grasp"] == GRASP
    with pytest.raises(ValueError, match="lift"):
        make_swings(1, "lifting")


def test_tags_rise_monotonically_through_the_lift(lifts):
    for rows, _ in _takes(lifts):
        tags = lifts.tags[rows]
        assert tags[0] == 0.0 and tags[-1] == 1.0 and np.all(np.diff(tags) >= 0)


def test_feet_stay_planted(lifts):
    for _, W in _takes(lifts):
        feet = W[:, [J("FootLeft"), J("FootRight"), J("AnkleLeft"), J("AnkleRight")]]
        assert np.ptp(feet, axis=0).max() < 1e-9


def test_both_hands_hold_the_box_from_the_grasp(lifts):
    """Symmetric about the midline, at one height, a box width (0.3-0.4 m) apart, floor to waist."""
    for rows, W in _takes(lifts):
        held = lifts.tags[rows] >= GRASP
        left, right = W[held, J("HandLeft")], W[held, J("HandRight")]
        gap = np.linalg.norm(left - right, axis=-1)
        assert 0.29 < gap.min() and gap.max() < 0.41 and np.ptp(gap) < 0.02
        assert np.abs(left[:, 0] + right[:, 0]).max() < 0.03  # the box is centred on the stance
        assert np.abs(left[:, 1] - right[:, 1]).max() < 0.02
        assert left[0, 1] < 0.35  # the grasp: the handles a box's height above the floor
        assert 0.65 < left[-1, 1] < 1.15  # the destination: at the waist
        assert np.all(left[:, 2] < W[held, J("AnkleLeft"), 2])  # in front of the feet


def test_stoop_and_squat_styles(lifts):
    flexion, lean = [], []
    for rows, W in _takes(lifts):
        k = np.argmin(np.abs(lifts.tags[rows] - GRASP))
        flexion.append(np.mean([_knee_flexion(W, k, s) for s in ("Left", "Right")]))
        trunk = W[k, J("ShoulderCenter")] - W[k, J("HipCenter")]
        lean.append(np.degrees(np.arccos(trunk[1] / np.linalg.norm(trunk))))
    flexion, lean = np.array(flexion), np.array(lean)
    stoop, squat = flexion < 50, flexion > 90
    assert stoop.any() and squat.any()
    # A stoop bends the trunk further than a squat does.
    assert lean[stoop].mean() > lean[squat].mean() + 20
