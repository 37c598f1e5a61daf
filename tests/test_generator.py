"""The procedural action generator: make_swings, load_paper_splits and Camera."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skpose import KINECT20
from skpose.datasets import Camera, load_paper_splits, make_swings
from skpose.metrics import bone_length_cv
from skpose.datasets._splits import PAPER_PROTOCOL

J = KINECT20.index


@pytest.fixture(scope="module")
def golf():
    return make_swings(16, from_standing=0.0, random_state=7)


@pytest.fixture(scope="module")
def throw():
    return make_swings(4, "throw", hold_before=0.3, hold_after=0.3, random_state=3)


def _sequences(data):
    for g in np.unique(data.groups):
        yield g, np.flatnonzero(data.groups == g)


def _world(data, g, rows):
    """Ground truth of sequence ``g`` back in the person's frame (floor y = 0, facing -z)."""
    return data.cameras[g].from_sensor(data.y[rows].reshape(-1, 20, 3))


def _frame_at_tag(data, rows, tag):
    return rows[np.argmin(np.abs(data.tags[rows] - tag))]


# -- determinism, shapes ----------------------------------------------------------


def test_same_seed_same_bits_other_seed_other_data():
    a = make_swings(2, hold_before=0.2, hold_after=0.2, random_state=5)
    b = make_swings(2, hold_before=0.2, hold_after=0.2, random_state=5)
    c = make_swings(2, hold_before=0.2, hold_after=0.2, random_state=6)
    for key in ("X", "y", "tags", "groups", "view_angle", "subject"):
        assert np.array_equal(a[key], b[key]), key
    assert a.cameras == b.cameras
    assert a.X.shape != c.X.shape or not np.allclose(a.X, c.X)


def test_numpy_generator_is_accepted_and_deterministic():
    a = make_swings(1, hold_before=0.1, hold_after=0.1, random_state=np.random.default_rng(1))
    b = make_swings(1, hold_before=0.1, hold_after=0.1, random_state=np.random.default_rng(1))
    assert np.array_equal(a.X, b.X)


def test_bunch_layout_and_dtypes(golf):
    n = golf.X.shape[0]
    assert golf.X.shape == (n, 80) and golf.X.dtype == np.float64
    assert golf.y.shape == (n, 60) and golf.y.dtype == np.float64
    for key in ("tags", "groups", "subject", "view_angle", "left_handed", "frame"):
        assert golf[key].shape == (n,), key
    assert golf.groups.dtype.kind == "i" and golf.subject.dtype.kind == "i"
    assert np.all(np.isfinite(golf.X)) and np.all(np.isfinite(golf.y))
    assert set(np.unique(golf.X[:, 60:])) <= {0.0, 1.0}
    assert len(golf.cameras) == 16 and all(isinstance(c, Camera) for c in golf.cameras)
    assert golf.frame_rate == 30.0 and golf.action == "golf"
    assert golf.joint_names == KINECT20.joint_names
    assert "golf" in golf.DESCR
    for g, rows in _sequences(golf):
        assert np.array_equal(golf.frame[rows], np.arange(len(rows)))  # time order
        assert len(np.unique(golf.view_angle[rows])) == 1
        assert golf.view_angle[rows][0] == golf.cameras[g].view_angle


def test_adding_sequences_keeps_the_earlier_ones():
    small = make_swings(2, n_subjects=1, hold_before=0.2, hold_after=0.2, random_state=4)
    big = make_swings(3, n_subjects=1, hold_before=0.2, hold_after=0.2, random_state=4)
    rows = small.groups == 0
    assert np.array_equal(small.X[rows], big.X[big.groups == 0])


# -- the body model ----------------------------------------------------------------


def test_ground_truth_is_a_rigid_body(golf):
    assert bone_length_cv(golf.y, golf.groups) < 1e-12
    bones = KINECT20.bones
    parents = KINECT20.parent_index[bones]
    for g, rows in _sequences(golf):
        Y = golf.y[rows].reshape(-1, 20, 3)
        length = np.linalg.norm(Y[:, bones] - Y[:, parents], axis=-1)
        assert np.ptp(length, axis=0).max() < 1e-9


def test_body_sizes_follow_stature():
    data = make_swings(12, n_subjects=12, hold_before=0.0, hold_after=0.0, random_state=8)
    assert np.all((data.heights >= 1.50) & (data.heights <= 1.95)) and np.ptp(data.heights) > 0.2
    assert len(np.unique(data.subject)) == 12
    shin = []
    for g, rows in _sequences(data):
        Y = data.y[rows].reshape(-1, 20, 3)
        shin.append(np.linalg.norm(Y[0, J("KneeLeft")] - Y[0, J("AnkleLeft")]))
    ratio = np.array(shin) / data.heights
    # Segment proportions vary a little between people (a few per cent), statures a lot.
    assert 0.005 < np.std(ratio) / np.mean(ratio) < 0.06


def test_feet_stay_planted_through_a_golf_swing(golf):
    for g, rows in _sequences(golf):
        W = _world(golf, g, rows)
        lead = J("FootRight") if golf.left_handed[rows][0] else J("FootLeft")
        assert np.ptp(W[:, lead], axis=0).max() < 0.02
        assert np.all(np.abs(W[:, [J("FootLeft"), J("FootRight")], 1] - W[0, J("FootLeft"), 1]) < 0.02)


# -- tags and phases ---------------------------------------------------------------


def test_tags_rise_monotonically_from_address_to_finish(golf):
    for g, rows in _sequences(golf):
        tags = golf.tags[rows]
        assert tags[0] == 0.0 and tags[-1] == 1.0
        assert np.all(np.diff(tags) >= 0)
        assert np.all((tags >= 0) & (tags <= 1))
    assert golf.keyframes["front swing"] == pytest.approx(0.95)
    assert list(golf.keyframes) == [
        "stand", "address", "takeaway", "top", "downswing", "impact", "front swing", "finish", "relax"
    ]


def test_takes_from_standing_start_and_end_upright():
    data = make_swings(6, from_standing=1.0, hold_before=0.3, hold_after=0.3, random_state=4)
    for g, rows in _sequences(data):
        W = _world(data, g, rows)
        for k in (0, -1):  # arms hanging beside the thighs, trunk upright, tags 0 and 1
            hands = W[k, [J("HandLeft"), J("HandRight")]]
            assert np.all(hands[:, 1] < W[k, J("HipCenter"), 1] - 0.1)
            trunk = W[k, J("ShoulderCenter")] - W[k, J("HipCenter")]
            assert trunk[1] > 0.95 * np.linalg.norm(trunk)
        assert data.tags[rows][0] == 0.0 and data.tags[rows][-1] == 1.0
    # Without the approach a take starts at the address: the hands held in front.
    address = make_swings(6, from_standing=0.0, hold_before=0.3, hold_after=0.3, random_state=4)
    ahead = {}
    for name, d in (("stand", data), ("address", address)):
        ahead[name] = np.mean([
            _world(d, g, rows)[0, J("HipCenter"), 2] - _world(d, g, rows)[0, [J("HandLeft"), J("HandRight")], 2].mean()
            for g, rows in _sequences(d)
        ])
    assert ahead["address"] > ahead["stand"] + 0.05


def test_poses_match_their_tags(golf):
    """Address hands low in front, top hands high on the trail side, front swing toward the target."""
    for g, rows in _sequences(golf):
        side = -1.0 if golf.left_handed[rows][0] else 1.0  # +1: right-handed, target at -x
        W = _world(golf, g, rows)
        hands = 0.5 * (W[:, J("HandLeft")] + W[:, J("HandRight")])
        hip = W[:, J("HipCenter")]
        at = {tag: np.searchsorted(rows, _frame_at_tag(golf, rows, tag)) for tag in (0.0, 0.5, 0.95)}
        k = at[0.0]
        assert hands[k, 1] < hip[k, 1] - 0.1 and hands[k, 2] < hip[k, 2]
        k = at[0.5]  # a half swing lifts the hands to the hips' height, a full one over the shoulder
        assert hands[k, 1] > hands[at[0.0], 1] + 0.2 and side * (hands[k, 0] - hip[k, 0]) > 0.1
        k = at[0.95]
        assert side * (hands[k, 0] - hip[k, 0]) < -0.2  # toward the target
        k = len(rows) - 1  # the held finish (no relaxation in this fixture): hands up, over the
        assert hands[k, 1] > hands[at[0.0], 1] + 0.2  # chest after a full swing, lower when mimed


def test_paper_variation_is_golfers_with_a_club():
    """variation="paper": a driver swing from a deep address with the hands together, every golfer."""
    kwargs = dict(n_subjects=10, from_standing=0.0, hold_before=0.3, hold_after=0.3, random_state=6)
    data = make_swings(10, variation="paper", **kwargs)
    wide = make_swings(10, **kwargs)
    lean = {}
    for name, d in (("paper", data), ("wide", wide)):
        values = []
        for g, rows in _sequences(d):
            W = _world(d, g, rows)
            trunk = W[0, J("ShoulderCenter")] - W[0, J("HipCenter")]
            values.append(np.degrees(np.arccos(trunk[1] / np.linalg.norm(trunk))))
            if name == "paper":  # the hands hold one club
                assert np.linalg.norm(W[0, J("HandLeft")] - W[0, J("HandRight")]) < 0.15
        lean[name] = np.array(values)
    assert lean["paper"].min() > 25  # a golfer's address over the ball
    assert np.std(lean["wide"]) > 2 * np.std(lean["paper"])


def test_swing_tempo_and_holds():
    data = make_swings(12, hold_before=1.0, hold_after=0.5, from_standing=0.0, random_state=2)
    for g, rows in _sequences(data):
        tags = data.tags[rows]
        assert np.sum(tags == 0.0) == 31  # 1 s of address plus the address keyframe itself
        assert abs(np.sum(tags == 1.0) - 16) <= 1
        swing = np.sum((tags > 0) & (tags < 1)) + 1
        assert 1.0 * 30 * 0.9 <= swing <= 3.0 * 30 * 1.1
        backswing = np.sum((tags > 0) & (tags < 0.5))
        downswing = np.sum((tags >= 0.5) & (tags < 0.8))
        assert 2.0 <= backswing / downswing <= 4.5


def test_golfers_of_both_hands_are_mirrored(golf):
    assert set(golf.left_handed.tolist()) == {True, False}
    for g, rows in _sequences(golf):
        # The subject's handedness does not change between takes.
        assert len(set(golf.left_handed[golf.subject == golf.subject[rows][0]].tolist())) == 1


# -- camera placement --------------------------------------------------------------


def test_view_angles_and_distances_span_the_paper_ranges():
    data = make_swings(40, hold_before=0.1, hold_after=0.1, random_state=1)
    views = np.array([c.view_angle for c in data.cameras])
    assert np.all(np.abs(views) <= 120) and np.ptp(views) > 180
    dist = np.array([c.distance for c in data.cameras])
    assert np.all((dist >= 2.0) & (dist <= 3.5))
    # the sensors look down as the real ones do, from the height that frames the person
    tilts = np.array([c.tilt for c in data.cameras])
    assert np.all((tilts >= -13) & (tilts <= -5)) and np.ptp(tilts) > 5
    heights = np.array([c.height for c in data.cameras])
    aim = heights + dist * np.tan(np.radians(tilts))  # where the sensor's axis meets the person
    assert np.all(np.abs(aim - 0.55 * data.heights) < 0.2)
    assert 1.1 < np.median(heights) < 1.7


def test_camera_tilt_and_height_parameters():
    kw = dict(hold_before=0.1, hold_after=0.1, random_state=2)
    level = make_swings(8, camera_tilt_range=(0, 0), **kw)
    assert all(c.tilt == 0 for c in level.cameras)
    assert np.allclose([c.height for c in level.cameras], 0.55 * level.heights, atol=0.2)
    aimed = make_swings(8, camera_tilt_range=None, camera_height_range=(0.7, 1.3), **kw)
    assert all(0.7 <= c.height <= 1.3 and abs(c.tilt) < 15 for c in aimed.cameras)
    both = make_swings(8, camera_tilt_range=(-3, -2), camera_height_range=(2.0, 2.1), **kw)
    assert all(-3 <= c.tilt <= -2 and 2.0 <= c.height <= 2.1 for c in both.cameras)
    with pytest.raises(ValueError, match="camera_height_range or camera_tilt_range"):
        make_swings(2, camera_tilt_range=None, **kw)
    with pytest.raises(ValueError, match="camera_tilt_range"):
        make_swings(2, camera_tilt_range=(-70, 0), **kw)


def test_view_range_is_respected():
    data = make_swings(6, view_range=(10, 20), hold_before=0.1, hold_after=0.1, random_state=0)
    assert np.all((data.view_angle >= 10) & (data.view_angle <= 20))


def test_camera_sign_convention():
    """Frontal: the person's left hand has the smaller x; +90: the right side is nearer."""
    T = KINECT20.template + np.array([0.0, 1.0, 0.0])
    front = Camera(view_angle=0.0).to_sensor(T)
    assert front[J("HandLeft"), 0] < front[J("HandRight"), 0]
    assert np.all(front[:, 2] > 2.0)
    right = Camera(view_angle=90.0).to_sensor(T)
    assert right[J("ShoulderRight"), 2] < right[J("ShoulderLeft"), 2]
    left = Camera(view_angle=-90.0).to_sensor(T)
    assert left[J("ShoulderLeft"), 2] < left[J("ShoulderRight"), 2]


@settings(max_examples=40, deadline=None)
@given(
    view=st.floats(-180, 180), distance=st.floats(0.5, 6), height=st.floats(0, 2.5),
    tilt=st.floats(-30, 30), lateral=st.floats(-1, 1),
    point=st.tuples(st.floats(-2, 2), st.floats(0, 2.5), st.floats(-2, 2)),
)
def test_camera_round_trip_and_floor(view, distance, height, tilt, lateral, point):
    cam = Camera(view, distance, height, tilt, lateral)
    p = np.array([point])
    s = cam.to_sensor(p)
    assert np.allclose(cam.from_sensor(s), p, atol=1e-9)
    normal, offset = cam.floor
    assert s[0] @ normal + offset == pytest.approx(point[1], abs=1e-9)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"distance": 0.0}, ValueError),
        ({"distance": -1.0}, ValueError),
        ({"tilt": 95.0}, ValueError),
        ({"view_angle": float("nan")}, ValueError),
        ({"height": "1.0"}, TypeError),
    ],
)
def test_camera_rejects_bad_values(kwargs, error):
    with pytest.raises(error, match=next(iter(kwargs))):
        Camera(**kwargs)


# -- the throw ---------------------------------------------------------------------


def test_throw_action(throw):
    assert throw.action == "throw" and throw.X.shape[1] == 80
    assert bone_length_cv(throw.y, throw.groups) < 1e-12
    assert list(throw.keyframes) == ["ready", "wind-up", "stride", "release", "follow-through", "finish"]
    for g, rows in _sequences(throw):
        tags = throw.tags[rows]
        assert tags[0] == 0 and tags[-1] == 1 and np.all(np.diff(tags) >= 0)
        W = _world(throw, g, rows)
        arm = "Left" if throw.left_handed[rows][0] else "Right"
        k = np.searchsorted(rows, _frame_at_tag(throw, rows, 0.75))
        # The ball leaves the hand above the head, in front of the body.
        assert W[k, J(f"Hand{arm}"), 1] > W[k, J("Head"), 1]
        assert W[k, J(f"Hand{arm}"), 2] < W[k, J("ShoulderCenter"), 2]
        # The front foot strides toward the target.
        front = "Right" if arm == "Left" else "Left"
        assert W[-1, J(f"Foot{front}"), 2] < W[0, J(f"Foot{front}"), 2] - 0.2


# -- bad input ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"action": "tennis"}, ValueError, "tennis"),
        ({"n_sequences": 0}, ValueError, "n_sequences"),
        ({"n_sequences": 2.5}, TypeError, "n_sequences"),
        ({"n_sequences": 2, "n_subjects": 3}, ValueError, "n_subjects"),
        ({"left_handed": 1.5}, ValueError, "left_handed"),
        ({"hold_before": (3.0, 1.0)}, ValueError, "hold_before"),
        ({"view_range": (-200.0, 0.0)}, ValueError, "view_range"),
        ({"distance_range": "far"}, TypeError, "distance_range"),
        ({"frame_rate": 0}, ValueError, "frame_rate"),
        ({"from_standing": 2.0}, ValueError, "from_standing"),
        ({"variation": "narrow"}, ValueError, "variation"),
        ({"tracker": "kinect-v9"}, ValueError, "kinect-sdk-v1.*msr-action3d"),
        ({"tracker": 3}, TypeError, "tracker"),
    ],
)
def test_make_swings_rejects_bad_input(kwargs, error, match):
    with pytest.raises(error, match=match):
        make_swings(**kwargs)


# -- the paper protocol ------------------------------------------------------------


def test_paper_splits_match_the_paper_counts():
    splits = load_paper_splits(random_state=0)
    for part, spec in PAPER_PROTOCOL.items():
        bunch = splits[part]
        for subset in ("train", "test"):
            n_seq, n_frames = spec[subset]
            assert len(np.unique(bunch[f"groups_{subset}"])) == n_seq
            assert bunch[f"X_{subset}"].shape == (n_frames, 80)
            assert bunch[f"y_{subset}"].shape == (n_frames, 60)
            assert bunch[f"tags_{subset}"].shape == (n_frames,)
        assert not set(bunch.groups_train) & set(bunch.groups_test)
        assert not set(bunch.subject_train) & set(bunch.subject_test)
    assert not set(splits.correction.subject_test) & set(splits.tagging.subject_test)
    assert splits.correction.X_train.shape[0] + splits.correction.X_test.shape[0] == 15815
    assert splits.tagging.X_train.shape[0] + splits.tagging.X_test.shape[0] == 15912


def test_small_paper_splits_keep_the_average_lengths():
    splits = load_paper_splits(scale=0.1, random_state=1)
    c, t = splits.correction, splits.tagging
    assert len(np.unique(c.groups_train)) == 2 and len(np.unique(c.groups_test)) == 6
    assert c.X_train.shape[0] == round(3720 * 2 / 19)
    assert t.X_test.shape[0] == round(12846 * 15 / 148)
    per_seq = t.X_test.shape[0] / 15
    assert 70 < per_seq < 100  # the tagging set has short holds
    for part in (c, t):
        for subset in ("train", "test"):
            tags, groups = part[f"tags_{subset}"], part[f"groups_{subset}"]
            for g in np.unique(groups):
                assert np.all(np.diff(tags[groups == g]) >= 0)


def test_paper_splits_reject_bad_input():
    with pytest.raises(ValueError, match="scale"):
        load_paper_splits(scale=0)
    with pytest.raises(ValueError, match="frisbee"):
        load_paper_splits(action="frisbee", scale=0.05)
    with pytest.raises(ValueError, match="msr-action3d"):
        load_paper_splits(tracker="msr", scale=0.05)


def test_paper_splits_of_throws():
    splits = load_paper_splits(scale=0.05, action="throw", random_state=0)
    assert splits.action == "throw"
    assert splits.tagging.X_train.shape[1] == 80
