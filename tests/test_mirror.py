"""Mirror images of skeleton rows and the offset regressors' mirror augmentation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone

from skpose import (
    AZURE32,
    KINECT20,
    KINECT25,
    CascadeRegressor,
    OffsetForestRegressor,
    PoseTagRegressor,
    Skeleton,
    mirror_skeletons,
)
from skpose.datasets import make_swings
from skpose.metrics import mean_sum_joint_error, tag_rms_error


@pytest.fixture(scope="module")
def swings():
    return make_swings(n_sequences=4, random_state=0)


def _swapped(name):
    for a, b in (("Left", "Right"), ("LEFT", "RIGHT")):
        if a in name:
            return name.replace(a, b)
        if b in name:
            return name.replace(b, a)
    return name


@pytest.mark.parametrize("sk", [KINECT20, KINECT25, AZURE32], ids=lambda s: s.name)
def test_mirror_index_swaps_left_and_right_by_name(sk):
    image = sk.mirror_index
    assert sorted(image) == list(range(sk.n_joints))
    np.testing.assert_array_equal(image[image], np.arange(sk.n_joints))
    for j, k in enumerate(image):
        assert sk.joint_names[k] == _swapped(sk.joint_names[j])


def test_an_asymmetric_template_has_no_mirror_image_and_refuses_to_be_mirrored():
    template = np.array([[0, 0, 0], [0.1, 0.5, 0], [0.1, 1.0, 0]], dtype=float)
    sk = Skeleton("lopsided", ["root", "a", "b"], [-1, 0, 1], template, ["a"])
    assert sk.mirror_index is None
    with pytest.raises(ValueError, match="'lopsided' has no mirror image"):
        mirror_skeletons(np.zeros((2, 9)), skeleton=sk)
    rng = np.random.default_rng(0)
    X = template.ravel() + 0.01 * rng.standard_normal((30, 9))
    y = template.ravel() + 0.01 * rng.standard_normal((30, 9))
    with pytest.raises(ValueError, match="mirror=False"):
        OffsetForestRegressor(3, skeleton=sk).fit(X, y)
    assert OffsetForestRegressor(3, skeleton=sk, mirror=False).fit(X, y).predict(X).shape == (30, 9)


# positions; with confidences; with one and two reference skeletons (cascade layers)
@settings(max_examples=25, deadline=None)
@given(st.integers(1, 5), st.sampled_from([60, 80, 140, 200]), st.integers(0, 2**32 - 1))
def test_mirroring_twice_gives_the_rows_back(n, width, seed):
    X = np.random.default_rng(seed).normal(size=(n, width))
    once = mirror_skeletons(X)
    assert not np.array_equal(once, X)
    np.testing.assert_array_equal(mirror_skeletons(once), X)


def test_positions_are_reflected_and_moved_to_the_other_side_with_their_confidences(swings):
    X = swings.X[:5]
    reference = swings.y[:5]
    rows = np.hstack([X, reference])  # a cascade layer's input: a reference skeleton after the confidences
    image = mirror_skeletons(rows)
    left, right = KINECT20.index("WristLeft"), KINECT20.index("WristRight")
    for start in (0, 80):
        P, Q = rows[:, start:start + 60].reshape(5, 20, 3), image[:, start:start + 60].reshape(5, 20, 3)
        np.testing.assert_array_equal(Q[:, right], P[:, left] * [-1, 1, 1])
        np.testing.assert_array_equal(Q[:, 0], P[:, 0] * [-1, 1, 1])  # the hip centre stays the hip centre
    np.testing.assert_array_equal(image[:, 60 + right], rows[:, 60 + left])


def test_nan_moves_with_its_joint(swings):
    y = swings.y[:3].copy()
    left = KINECT20.index("KneeLeft")
    y[:, 3 * left:3 * left + 3] = np.nan
    image = mirror_skeletons(y)
    unknown = np.isnan(image).reshape(3, 20, 3).all(axis=2).all(axis=0)
    assert np.flatnonzero(unknown).tolist() == [KINECT20.index("KneeRight")]


@pytest.mark.parametrize("bad, match", [
    (np.zeros(60), "2-D array"),
    (np.zeros((2, 61)), "61 columns"),
])
def test_bad_rows_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        mirror_skeletons(bad)


def test_mirror_true_is_the_forest_grown_on_the_rows_and_their_images(swings):
    X, y = swings.X, swings.y
    mirrored = OffsetForestRegressor(5, random_state=0).fit(X, y)
    by_hand = OffsetForestRegressor(5, random_state=0, mirror=False).fit(
        np.vstack([X, mirror_skeletons(X)]), np.vstack([y, mirror_skeletons(y)]))
    np.testing.assert_array_equal(mirrored.predict(X[:50]), by_hand.predict(X[:50]))
    assert mirrored.n_features_in_ == X.shape[1]
    plain = OffsetForestRegressor(5, random_state=0, mirror=False).fit(X, y)
    assert not np.array_equal(plain.predict(X[:50]), mirrored.predict(X[:50]))


def test_mirror_images_teach_a_joint_known_on_one_side_only(swings):
    X, y = swings.X, swings.y.copy()
    left = KINECT20.index("WristLeft")
    y[:, 3 * left:3 * left + 3] = np.nan
    plain = OffsetForestRegressor(5, random_state=0, mirror=False).fit(X, y)
    mirrored = OffsetForestRegressor(5, random_state=0).fit(X, y)
    assert plain.unknown_joints_[left] and not mirrored.unknown_joints_[left]
    # without images the joint is the tracker's; with them it is corrected like its twin
    np.testing.assert_array_equal(plain.predict(X[:20])[:, 3 * left:3 * left + 3], X[:20, 3 * left:3 * left + 3])
    err = lambda P: np.linalg.norm((P - swings.y[:, 3 * left:3 * left + 3]), axis=1).mean()  # noqa: E731
    assert err(mirrored.predict(X)[:, 3 * left:3 * left + 3]) < err(X[:, 3 * left:3 * left + 3])


def test_a_cascade_mirrors_every_layer_with_its_references(swings):
    X, y = swings.X, swings.y
    cascade = CascadeRegressor(OffsetForestRegressor(4, random_state=0), n_layers=2).fit(X, y)
    layer = cascade.estimators_[-1]
    assert layer.mirror and layer.n_features_in_ == X.shape[1] + 60
    assert np.isfinite(cascade.predict(X[:10])).all()


def test_pose_and_tag_images_keep_the_tag_and_their_sequence(swings):
    X, y = swings.X, np.column_stack([swings.y, swings.tags])
    model = PoseTagRegressor(4, tag_feature=True, mirror=True, random_state=0).fit(X, y, groups=swings.groups)
    by_hand = PoseTagRegressor(4, tag_feature=True, mirror=False, random_state=0).fit(
        np.vstack([X, mirror_skeletons(X)]),
        np.vstack([y, np.column_stack([mirror_skeletons(swings.y), swings.tags])]),
        groups=np.concatenate([swings.groups, swings.groups]))
    np.testing.assert_array_equal(model.predict(X[:30]), by_hand.predict(X[:30]))


def test_mirror_is_a_parameter_and_clones(swings):
    model = OffsetForestRegressor(3, mirror=False)
    assert clone(model).get_params()["mirror"] is False
    assert CascadeRegressor(model).get_params()["estimator__mirror"] is False
    with pytest.raises(ValueError, match="mirror"):
        OffsetForestRegressor(3, mirror="yes").fit(swings.X, swings.y)


def test_mirror_images_teach_a_tag_the_wrong_stage():
    # why PoseTagRegressor leaves them off: a mirrored swing is another-handed swing
    train, test = make_swings(n_sequences=8, random_state=0), make_swings(n_sequences=4, random_state=1)
    y = np.column_stack([train.y, train.tags])
    rms = {mirror: tag_rms_error(test.tags, PoseTagRegressor(20, mirror=mirror, random_state=0)
                                 .fit(train.X, y).predict(test.X)[:, 60]) for mirror in (False, True)}
    constant = tag_rms_error(test.tags, np.full(len(test.tags), train.tags.mean()))
    assert rms[False] < 0.9 * constant < rms[True]


def test_mirror_images_lower_the_error_on_new_golfers():
    # the reason mirror=True is the default: the images are a second set of swings to learn from
    train, test = make_swings(n_sequences=8, random_state=0), make_swings(n_sequences=4, random_state=1)
    error = {mirror: np.mean([mean_sum_joint_error(test.y, OffsetForestRegressor(20, mirror=mirror, random_state=seed)
                                                   .fit(train.X, train.y).predict(test.X)) for seed in range(3)])
             for mirror in (False, True)}
    assert error[True] < 0.985 * error[False]
