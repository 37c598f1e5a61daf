"""The Kinect v1 error simulator: occlusion, systematic and view-dependent error, calibration."""

import numpy as np
import pytest

from skpose import KINECT20, unflatten_skeleton
from skpose.datasets import Camera, make_swings, simulate_kinect
from skpose.metrics import bone_length_cv, per_joint_error

J = KINECT20.index
# The template standing on the floor (its feet 4 cm above it, like the generator's).
STANDING = KINECT20.template + np.array([0.0, 0.04 - KINECT20.template[:, 1].min(), 0.0])


def _still(n=60, pose=STANDING):
    return np.repeat(pose[None], n, axis=0)


@pytest.fixture(scope="module")
def sample():
    """A sample large enough for calibration checks (about 8,000 frames)."""
    return make_swings(40, random_state=2024)


@pytest.fixture(scope="module")
def one_swing():
    """One golf swing's ground truth in the world frame, to film from several views."""
    data = make_swings(1, hold_before=0.5, hold_after=0.5, view_range=(0, 0), random_state=3)
    return data.cameras[0].from_sensor(data.y.reshape(-1, 20, 3))


# -- interface ---------------------------------------------------------------------


def test_output_layout_and_determinism():
    gt = _still(20)
    a = simulate_kinect(gt, Camera(), random_state=1)
    b = simulate_kinect(gt.reshape(20, 60), Camera(), random_state=1)
    c = simulate_kinect(gt, Camera(), random_state=2)
    assert a.shape == (20, 80) and a.dtype == np.float64
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert set(np.unique(a[:, 60:])) <= {0.0, 1.0}


def test_a_recording_does_not_depend_on_the_others(one_swing):
    n = len(one_swing)
    both = simulate_kinect(
        np.concatenate([one_swing, one_swing]), [Camera(0.0), Camera(90.0)],
        groups=np.repeat([0, 1], n), random_state=5,
    )
    alone = simulate_kinect(one_swing, Camera(0.0), random_state=5)
    assert np.array_equal(both[:n], alone)
    assert not np.allclose(both[n:, :60], both[:n, :60])


def test_sensor_space_input_without_camera():
    cam = Camera(view_angle=30.0, distance=2.8)
    gt = _still(30)
    X = simulate_kinect(cam.to_sensor(gt), None, random_state=0)
    err = per_joint_error(cam.to_sensor(gt), X)
    assert X.shape == (30, 80) and err.mean() < 0.15


@pytest.mark.parametrize(
    "gt, camera, kwargs, error, match",
    [
        (np.zeros((5, 59)), Camera(), {}, ValueError, "columns"),
        (np.zeros((5, 19, 3)), Camera(), {}, ValueError, "shape"),
        (np.full((5, 20, 3), np.nan), Camera(), {}, ValueError, "NaN"),
        (np.zeros((0, 20, 3)), Camera(), {}, ValueError, "empty"),
        (STANDING[None], "kinect", {}, TypeError, "Camera"),
        (_still(4), [Camera(), Camera()], {}, ValueError, "one camera per sequence"),
        (_still(4), Camera(), {"frame_rate": -30}, ValueError, "frame_rate"),
        (_still(4), Camera(), {"groups": [0, 1]}, ValueError, "groups"),
        (_still(4) + np.array([0, 0, -9.0]), Camera(), {}, ValueError, "behind the sensor"),
    ],
)
def test_bad_input_is_named(gt, camera, kwargs, error, match):
    with pytest.raises(error, match=match):
        simulate_kinect(gt, camera, **kwargs)


# -- occlusion ---------------------------------------------------------------------


def test_joints_behind_the_body_are_inferred():
    side = unflatten_skeleton(simulate_kinect(_still(30), Camera(view_angle=90.0), random_state=0))[1]
    # Right side toward the sensor: the left arm and shoulder are behind the trunk.
    for name in ("ShoulderLeft", "ElbowLeft"):
        assert np.all(side[:, J(name)] == 0), name
    for name in ("ShoulderRight", "ElbowRight", "Head"):
        assert np.all(side[:, J(name)] == 1), name
    front = unflatten_skeleton(simulate_kinect(_still(30), Camera(view_angle=0.0), random_state=0))[1]
    upper = [J(n) for n in KINECT20.joint_names if not n.startswith(("Foot", "Ankle"))]
    assert np.all(front[:, upper] == 1)


def test_hidden_hand_is_pulled_onto_the_occluding_surface():
    pose = STANDING.copy()
    # Left hand behind the lower back, seen from the front: hidden by the trunk.
    pose[J("WristLeft")] = pose[J("HipCenter")] + np.array([-0.02, 0.10, 0.16])
    pose[J("HandLeft")] = pose[J("HipCenter")] + np.array([0.0, 0.05, 0.20])
    cam = Camera(view_angle=0.0, distance=2.5)
    X = simulate_kinect(_still(150, pose), cam, random_state=0)
    est, conf = unflatten_skeleton(X)
    truth = cam.to_sensor(pose)
    hand = J("HandLeft")
    assert np.all(conf[:, hand] == 0)
    # Reported on the front of the trunk it hides behind: in front of the hip
    # centre although it is 20 cm behind it, and within the trunk's outline
    # (drifting while hidden, so not in every frame).
    assert np.median(est[:, hand, 2]) < truth[hand, 2] - 0.15
    assert np.median(est[:, hand, 2]) < truth[J("HipCenter"), 2]
    assert np.median(np.abs(est[:, hand, 0] - truth[J("HipCenter"), 0])) < 0.25


def test_inferred_joints_drift_smoothly(sample):
    est = sample.X[:, :60].reshape(-1, 20, 3)
    err = est - sample.y.reshape(-1, 20, 3)
    conf = sample.X[:, 60:]
    same = sample.groups[1:] == sample.groups[:-1]
    both_inferred = (conf[1:] == 0) & (conf[:-1] == 0) & same[:, None]
    hidden_joints = both_inferred & ~np.isin(np.arange(20), [J("FootLeft"), J("FootRight")])
    step = np.linalg.norm(err[1:] - err[:-1], axis=-1)[hidden_joints]
    size = np.linalg.norm(err[1:], axis=-1)[hidden_joints]
    assert size.mean() > 0.15
    assert np.median(step) < 0.2 * np.median(size)


def test_hands_merge_in_a_grip(sample):
    est = sample.X[:, :60].reshape(-1, 20, 3)
    gt = sample.y.reshape(-1, 20, 3)
    gap_gt = np.linalg.norm(gt[:, J("HandLeft")] - gt[:, J("HandRight")], axis=-1)
    gap_st = np.linalg.norm(est[:, J("HandLeft")] - est[:, J("HandRight")], axis=-1)
    grip = gap_gt < 0.11
    assert grip.mean() > 0.2  # golfers with a club grip hold their hands together
    assert np.median(gap_gt[grip]) > 0.06
    assert np.median(gap_st[grip]) < 0.4 * np.median(gap_gt[grip])


def test_far_hand_takes_the_near_hands_place_in_side_views(one_swing):
    """In a side view the merged blob is the near hand: the far hand's label lands on it."""
    cam = Camera(view_angle=90.0)
    est = unflatten_skeleton(simulate_kinect(one_swing, cam, random_state=0))[0]
    gt = cam.to_sensor(one_swing)
    near = np.where(gt[:, J("HandRight"), 2] < gt[:, J("HandLeft"), 2], J("HandRight"), J("HandLeft"))
    far = np.where(near == J("HandRight"), J("HandLeft"), J("HandRight"))
    rows = np.arange(len(gt))
    grip = np.linalg.norm(gt[:, J("HandLeft")] - gt[:, J("HandRight")], axis=-1) < 0.11
    to_near = np.linalg.norm(est[rows, far] - gt[rows, near], axis=-1)[grip]
    to_own = np.linalg.norm(est[rows, far] - gt[rows, far], axis=-1)[grip]
    assert np.median(to_near) < np.median(to_own)


# -- systematic, view-dependent error -----------------------------------------------


def test_frontal_views_are_more_accurate_than_side_views(one_swing):
    errors = {}
    for view in (0.0, 30.0, 90.0, -90.0, 110.0):
        cam = Camera(view_angle=view, distance=2.8, height=1.0)
        errors[view] = per_joint_error(cam.to_sensor(one_swing), simulate_kinect(one_swing, cam, random_state=1)).mean()
    assert errors[0.0] < min(errors[90.0], errors[-90.0], errors[110.0]) / 1.4
    assert errors[0.0] < 0.11


def test_frontal_under_and_side_over_the_mean_on_a_sample(sample):
    err = per_joint_error(sample.y, sample.X).mean(axis=1)
    view = np.abs(sample.view_angle)
    frontal, side = err[view < 30].mean(), err[(view > 60)].mean()
    assert frontal < 0.85 * err.mean() < side / 1.1


def test_mean_per_joint_error_is_calibrated(sample):
    """About 13 cm per joint over +/-120 degree views: the paper's 11.5 cm (msJE 2.3 m)
    plus the Kinect SDK v1's own joint definitions (UTKinect)."""
    err = per_joint_error(sample.y, sample.X)
    assert 0.10 <= err.mean() <= 0.16
    assert 2.0 <= err.sum(axis=1).mean() <= 3.2


def test_error_is_systematic_not_white_noise(one_swing):
    """Two recordings of the same motion from the same place err in nearly the same way."""
    for view in (0.0, 90.0):
        cam = Camera(view_angle=view)
        gt = cam.to_sensor(one_swing).reshape(-1, 60)
        a, b = (simulate_kinect(one_swing, cam, random_state=s)[:, :60] - gt for s in (1, 2))
        # Frontal views keep less constant error since the legs lost their 9 cm depth bias (the
        # sensor's tilt, not the tracker's): 0.55 there on this swing, 0.87 in the side view.
        assert np.corrcoef(a.ravel(), b.ravel())[0, 1] > (0.5 if view == 0.0 else 0.7)
        # Each call films another person (its own per-person offsets), so not all of it; in the
        # frontal view the person's share is about as large as the shared part (real SDK: a
        # constant per-joint share of only 0.13, the marker study of issue 14).
        limit = 1.0 if view == 0.0 else 0.85
        assert np.linalg.norm(a - b, axis=1).mean() < limit * np.linalg.norm(a, axis=1).mean()


def test_still_pose_has_steady_offsets():
    """Tracker joint centres differ from motion capture's: the SDK's hip centre and ankles sit
    higher, its shoulders lower, its head ahead of the thorax. Its legs are not deeper: the 9 cm
    that once looked like it in UTKinect was that sensor's downward tilt."""
    cam = Camera(view_angle=0.0, distance=2.5)
    gt = cam.to_sensor(_still(200))
    bias = np.mean([
        (unflatten_skeleton(simulate_kinect(_still(200), cam, random_state=s))[0] - gt).mean(axis=0)
        for s in range(8)
    ], axis=0)
    assert bias[J("HipCenter"), 1] > 0.04
    assert np.all(bias[[J("ShoulderLeft"), J("ShoulderRight")], 1] < -0.02)
    assert bias[[J("AnkleLeft"), J("AnkleRight")], 1].mean() > 0.03
    assert bias[J("Head"), 2] < -0.04  # toward the sensor, which faces the person
    assert np.all(np.abs(bias[[J("KneeLeft"), J("KneeRight"), J("AnkleLeft"), J("AnkleRight")], 2]) < 0.03)


def test_depth_noise_grows_with_distance():
    spread = {}
    for distance in (2.0, 4.0):
        cam = Camera(view_angle=0.0, distance=distance, height=0.9)
        est = unflatten_skeleton(simulate_kinect(_still(400), cam, random_state=6))[0]
        # frame to frame: the tracker's slow wander does not grow with distance
        spread[distance] = np.diff(est[:, J("Spine"), 2]).std()
    assert spread[4.0] > 2.0 * spread[2.0]


def test_joints_out_of_view_are_inferred_and_clamped():
    cam = Camera(view_angle=0.0, distance=1.2, height=1.0)  # too close: head and feet out of view
    X = simulate_kinect(_still(10), cam, random_state=0)
    est, conf = unflatten_skeleton(X)
    assert np.all(conf[:, J("Head")] == 0) and np.all(conf[:, J("AnkleLeft")] == 0)
    # extrapolated a little past the edge, as real trackers do, but not without bound
    tan_v = np.tan(np.deg2rad(43.0 / 2 + 8.0))
    assert np.all(np.abs(est[..., 1]) <= tan_v * est[..., 2] + 1e-9)
    assert np.any(np.abs(est[..., 1]) > np.tan(np.deg2rad(43.0 / 2)) * est[..., 2])


# -- realism of the tracker output ---------------------------------------------------


def test_tracker_bones_wobble_like_real_kinect(sample):
    cv = bone_length_cv(sample.X, sample.groups, average=False).mean(axis=0)
    assert 0.08 < cv.mean() < 0.25  # Kinect SDK v1 on UTKinect: 0.15
    names = [KINECT20.joint_names[j] for j in KINECT20.bones]
    assert cv[names.index("HandLeft")] > cv[names.index("KneeLeft")]
    assert bone_length_cv(sample.y, sample.groups) < 1e-12


def test_confidence_rates(sample):
    conf = sample.X[:, 60:]
    assert 0.6 < conf.mean() < 0.95
    feet = conf[:, [J("FootLeft"), J("FootRight")]]
    assert feet.mean() < 0.1  # feet on the floor are inferred, as in MSR Action3D
    assert conf[:, J("Head")].mean() > 0.95
