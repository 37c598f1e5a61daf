"""Tracker profiles of the simulator and the gap report against real trackers."""

import dataclasses

import numpy as np
import pytest

from helpers import shared_data
from skpose import KINECT20
from skpose.datasets import (
    TRACKERS,
    Camera,
    TrackerProfile,
    camera_tilt,
    level_sensor,
    load_paper_splits,
    make_swings,
    read_kinect_sdk_text,
    read_msr_action3d,
    read_utkinect_labels,
    simulate_kinect,
    tracker_gap,
    tracker_geometry,
)
from skpose.datasets._trackers import check_tracker
from skpose.metrics import bone_length_cv

J = KINECT20.index
STANDING = KINECT20.template + np.array([0.0, 0.04 - KINECT20.template[:, 1].min(), 0.0])


@pytest.fixture(scope="module")
def standing():
    """The template standing, filmed from the front by both trackers."""
    gt = np.repeat(STANDING[None], 60, axis=0)
    cam = Camera(view_angle=0.0, distance=2.6, height=1.0)
    return {name: simulate_kinect(gt, cam, tracker=name, random_state=0) for name in TRACKERS}


@pytest.fixture(scope="module")
def swings():
    return {
        name: make_swings(3, tracker=name, view_range=(-20, 20), hold_before=0.3, hold_after=0.3, random_state=1)
        for name in TRACKERS
    }


# -- the profiles ------------------------------------------------------------------


def test_default_profile_and_registry():
    assert sorted(TRACKERS) == ["kinect-sdk-v1", "msr-action3d"]
    gt = np.repeat(STANDING[None], 5, axis=0)
    default = simulate_kinect(gt, Camera(), random_state=3)
    assert np.array_equal(default, simulate_kinect(gt, Camera(), tracker="kinect-sdk-v1", random_state=3))
    assert np.array_equal(default, simulate_kinect(gt, Camera(), tracker=TRACKERS["kinect-sdk-v1"], random_state=3))
    assert make_swings(1, hold_before=0.1, hold_after=0.1, random_state=0).tracker == "kinect-sdk-v1"
    assert load_paper_splits(scale=0.03, tracker="msr-action3d").tracker == "msr-action3d"


def test_profiles_differ_where_calibrated(standing):
    sdk, msr = (tracker_geometry(standing[name]) for name in ("kinect-sdk-v1", "msr-action3d"))
    # Kinect SDK v1 (UTKinect): hips 14-15 cm apart, the hip centre 7 cm above them.
    assert 0.12 < sdk["hip width"] < 0.17
    assert 0.05 < sdk["hip centre above hips"] < 0.09
    assert abs(sdk["hip centre behind hips"]) < 0.02
    # MSR Action3D: hips about 37 cm apart, the hip centre 10-12 cm behind them and
    # the shoulder centre 9-10 cm in front of the shoulders.
    assert 0.32 < msr["hip width"] < 0.42
    assert 0.08 < msr["hip centre behind hips"] < 0.14
    assert -0.13 < msr["shoulder centre behind shoulders"] < -0.07


def test_confidences_follow_the_profile(swings):
    sdk, msr = swings["kinect-sdk-v1"].X[:, 60:], swings["msr-action3d"].X[:, 60:]
    assert set(np.unique(sdk)) <= {0.0, 1.0}
    fractional = (msr > 0) & (msr < 1)
    assert 0.05 < fractional.mean() < 0.4  # MSR Action3D: 18 % fractional
    # The MSR tracker's derived trunk joints and its feet are almost never confident.
    for name in ("Spine", "ShoulderCenter", "FootLeft", "FootRight"):
        assert msr[:, J(name)].mean() < 0.2
    assert msr[:, J("KneeLeft")].mean() > 0.8


def test_msr_tracker_holds_its_bones(swings):
    cv = {name: bone_length_cv(d.X, d.groups, average=False).mean(axis=0) for name, d in swings.items()}
    bones = [KINECT20.joint_names[j] for j in KINECT20.bones]
    held = [bones.index(b) for b in ("ShoulderCenter", "ShoulderLeft", "HipLeft", "AnkleLeft", "FootLeft")]
    assert np.all(cv["msr-action3d"][held] < 0.005)
    assert cv["msr-action3d"].mean() < 0.5 * cv["kinect-sdk-v1"].mean()


def test_takes_of_one_person_share_their_offsets():
    """A performer's takes are tracked alike: their mean errors agree more than two people's."""
    data = make_swings(4, n_subjects=2, view_range=(0, 0), distance_range=(2.5, 2.5),
                       camera_height_range=(1.0, 1.0), hold_before=1.0, hold_after=0.2, random_state=5)
    first = []  # mean error of the held address, per take
    for g in range(4):
        rows = np.flatnonzero(data.groups == g)[:20]
        first.append((data.X[rows, :60] - data.y[rows]).mean(axis=0))
    same = np.linalg.norm(first[0] - first[1]) + np.linalg.norm(first[2] - first[3])
    other = np.linalg.norm(first[0] - first[2]) + np.linalg.norm(first[1] - first[3])
    assert same < other


def test_profiles_are_validated():
    with pytest.raises(ValueError, match=r"kinect-sdk-v1.*msr-action3d"):
        check_tracker("kinect2")
    with pytest.raises(ValueError, match="Unknown tracker"):
        simulate_kinect(np.repeat(STANDING[None], 2, axis=0), Camera(), tracker="openni")
    base = TRACKERS["kinect-sdk-v1"]
    with pytest.raises(ValueError, match="confidence"):
        dataclasses.replace(base, confidence="fuzzy")
    with pytest.raises(ValueError, match="frames"):
        dataclasses.replace(base, offsets={"elbow": {"HandLeft": (0, 0, 0)}})
    custom = dataclasses.replace(base, name="no-definitions", offsets={}, depth_bias={})
    assert isinstance(custom, TrackerProfile)
    out = simulate_kinect(np.repeat(STANDING[None], 3, axis=0), Camera(), tracker=custom, random_state=0)
    assert out.shape == (3, 80)


# -- the gap report on known input -------------------------------------------------


def _rows(frames):
    return np.asarray(frames).reshape(len(frames), -1)


def test_gap_of_a_set_with_itself_is_zero():
    rng = np.random.default_rng(0)
    frames = KINECT20.template + 0.02 * rng.standard_normal((40, 20, 3))
    groups = np.repeat([0, 1], 20)
    gap = tracker_gap(frames[:20], frames, generated_groups=groups)
    assert gap.nn_real == 0.0 and gap.n_real == 20 and gap.n_generated == 40
    np.testing.assert_allclose(gap.angle_gap, 0.0, atol=1e-5)
    np.testing.assert_array_equal(gap.nearest, np.arange(20))
    assert gap.nn_generated > 0 and gap.nn_ratio == 0.0
    np.testing.assert_allclose(gap.cv_real, gap.cv_generated[:], rtol=0.6)


def test_gap_measures_a_known_bend():
    """The forearm turned by 30 degrees (the hand with it): those bones' gap is 30 degrees."""
    bent = KINECT20.template.copy()
    elbow, wrist = J("ElbowLeft"), J("WristLeft")
    forearm = bent[wrist] - bent[elbow]
    axis = np.cross(forearm, [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    turn = np.eye(3) + np.sin(np.radians(30)) * K + (1 - np.cos(np.radians(30))) * K @ K  # Rodrigues
    bent[wrist:wrist + 2] = bent[elbow] + (bent[wrist:wrist + 2] - bent[elbow]) @ turn.T
    generated = np.stack([KINECT20.template] * 4)
    generated[2:, :, 0] += 0.5  # a second performer, elsewhere in the room
    gap = tracker_gap(bent[None], generated, generated_groups=[0, 0, 1, 1])
    angles = dict(zip(gap.bones, gap.angle_gap))
    assert angles["WristLeft"] == pytest.approx(30.0, abs=1e-6)
    assert angles["HandLeft"] == pytest.approx(30.0, abs=1e-6)
    assert max(v for k, v in angles.items() if k not in ("WristLeft", "HandLeft")) < 1e-5
    assert gap.nn_real == pytest.approx(np.sqrt(2) * 2 * np.sin(np.radians(15)))  # two chords of 30 degrees
    assert gap.nn_generated == 0.0 and gap.nn_ratio == np.inf
    assert np.linalg.norm(forearm) == pytest.approx(gap.length_real[gap.bones.index("WristLeft")])


def test_gap_jitter_and_steadiness_on_known_motion():
    t = np.arange(30)[:, None, None]
    steady = KINECT20.template + 0.01 * t * np.array([1.0, 0.0, 0.0])  # constant velocity
    shaky = KINECT20.template + 0.005 * (-1.0) ** t * np.array([0.0, 1.0, 0.0])
    gap = tracker_gap(shaky, np.concatenate([steady, steady]), generated_groups=np.repeat([0, 1], 30))
    np.testing.assert_allclose(gap.jitter_generated, 0.0, atol=1e-12)
    np.testing.assert_allclose(gap.jitter_real, 0.02, atol=1e-12)  # |e - 2(-e) + e| = 4e
    np.testing.assert_allclose(gap.cv_generated, 0.0, atol=1e-12)  # a rigid motion
    assert gap.geometry_real["hip width"] == pytest.approx(0.17)
    assert gap.geometry_real["hip centre above hips"] == pytest.approx(0.06)


def test_gap_rejects_bad_input():
    frames = np.stack([KINECT20.template] * 4)
    with pytest.raises(ValueError, match="two performers"):
        tracker_gap(frames, frames, generated_groups=[0, 0, 0, 0])
    with pytest.raises(ValueError, match="groups has 3 entries"):
        tracker_gap(frames, frames, generated_groups=[0, 0, 1])
    with pytest.raises(ValueError, match="NaN"):
        bad = frames.copy()
        bad[0, 3, 1] = np.nan
        tracker_gap(bad, frames, generated_groups=[0, 0, 1, 1])
    with pytest.raises(ValueError, match="empty"):
        tracker_gap(frames[:0], frames, generated_groups=[0, 0, 1, 1])
    with pytest.raises(TypeError, match="generated_groups"):
        tracker_gap(frames, frames)


# -- the sensor's tilt ------------------------------------------------------------


@pytest.mark.parametrize("tilt", [-12.0, -4.0, 6.0])
def test_camera_tilt_recovers_a_simulated_sensor_and_levels_it(tilt):
    """Generated standing frames (tracker errors and all): the tilt within 2 degrees, then undone."""
    gt = np.repeat(STANDING[None], 60, axis=0)
    cam = Camera(distance=2.6, height=1.4, tilt=tilt)
    X = simulate_kinect(gt, cam, random_state=3)
    est = camera_tilt(X)
    assert abs(est.tilt - tilt) < 2.0 and abs(est.roll) < 2.0 and est.n_frames == 60
    level = level_sensor(X, est.tilt, est.roll)
    assert abs(camera_tilt(level).tilt) < 0.05  # medians of angles: not exactly 0
    assert np.array_equal(level[:, 60:], X[:, 60:])  # confidences untouched
    # a rotation: bone lengths kept
    assert np.allclose(bone_length_cv(level, average=False), bone_length_cv(X, average=False))


def test_camera_tilt_validates():
    with pytest.raises(ValueError, match="empty"):
        camera_tilt(np.zeros((0, 60)))
    X = np.repeat(STANDING[None], 3, axis=0).reshape(3, 60)
    with pytest.raises(ValueError, match="empty"):
        camera_tilt(X, frames=np.zeros(3, dtype=bool))
    X[:, 3 * J("Head"):3 * J("Head") + 3] = np.nan
    with pytest.raises(ValueError, match="missing in every frame"):
        camera_tilt(X)
    with pytest.raises(TypeError):
        level_sensor(X, "down")


# -- against the real recordings (skipped without ../shared/data) ------------------


def test_utkinect_sensor_looks_down():
    """Every UTKinect file: standing frames give a 7-11 degree downward tilt, as the walking track does."""
    folder = shared_data("utkinect")
    labels = read_utkinect_labels(folder / "actionLabel.txt")
    tilts = []
    for path in sorted(folder.glob("joints_*.txt")):
        data = read_kinect_sdk_text(path)
        keep = np.zeros(len(data.X), dtype=bool)
        for action in ("waveHands", "clapHands"):
            first, last = labels[data.sequence][action]
            keep |= (data.frame_ids >= first) & (data.frame_ids <= last)
        tilts.append(camera_tilt(data.X, frames=keep & data.tracked).tilt)
    assert len(tilts) == 20 and np.all((np.array(tilts) > -11) & (np.array(tilts) < -7))


def _real(reader, pattern, folder):
    rows = []
    for path in sorted(shared_data(folder).glob(pattern)):
        data = reader(path)
        rows.append(data.X[data.tracked])
    return np.concatenate(rows)


def test_sdk_profile_matches_utkinect_geometry():
    """Hip width, shoulder width and hip-centre height within 2 cm of UTKinect's."""
    real = tracker_geometry(_real(read_kinect_sdk_text, "joints_*.txt", "utkinect"))
    # The generated actions closest to UTKinect's: lifts and throws, views within 30 degrees.
    generated = tracker_geometry(np.concatenate([
        make_swings(4, action, view_range=(-30, 30), hold_before=0.3, hold_after=0.3, random_state=2).X
        for action in ("lift", "throw")
    ]))
    for name in ("hip width", "shoulder width", "hip centre above hips"):
        assert abs(generated[name] - real[name]) < 0.02, name


def test_msr_profile_matches_msr_golf_geometry():
    real = tracker_geometry(_real(read_msr_action3d, "a19_s0*_skeleton3D.txt", "msr_action3d"))
    generated = tracker_geometry(make_swings(4, tracker="msr-action3d", frame_rate=15, view_range=(-20, 20),
                                             random_state=2).X)
    for name in ("hip width", "hip centre behind hips"):
        assert abs(generated[name] - real[name]) < 0.04, name
    assert generated["shoulder centre behind shoulders"] < -0.03 and real["shoulder centre behind shoulders"] < -0.03
