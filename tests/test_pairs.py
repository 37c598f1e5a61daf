"""Joint-pair features of SkeletonNormalizer and their use by the offset forests."""

import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.ensemble import ExtraTreesRegressor
from sklearn.pipeline import make_pipeline

from skpose import (
    AZURE32,
    DEFAULT_JOINT_PAIRS,
    KINECT20,
    KINECT25,
    CascadeRegressor,
    OffsetForestRegressor,
    Skeleton,
    SkeletonNormalizer,
    TemporalSmoother,
    flatten_skeleton,
    mirror_skeletons,
    skeleton_scale,
)
from skpose._forest import fold_estimator
from skpose._pairs import AUTO_PAIRS_MIN_ROWS
from skpose.datasets import make_swings
from skpose.metrics import mean_sum_joint_error


@pytest.fixture(scope="module")
def swings():
    return make_swings(n_sequences=4, random_state=0)


def _pair_block(norm, X):
    """The joint-pair columns of the first skeleton: (n, n_pairs, 3) vectors and (n, n_pairs) lengths."""
    H = norm.transform(X)
    n_pairs = len(norm.pair_index_)
    start = 3 * (KINECT20.n_joints - 1) + KINECT20.n_joints
    block = H[:, start:start + 4 * n_pairs]
    return block[:, :3 * n_pairs].reshape(len(X), n_pairs, 3), block[:, 3 * n_pairs:]


def test_the_columns_are_the_vector_between_the_joints_and_its_length_over_lambda(swings):
    norm = SkeletonNormalizer(joint_pairs=[("HandLeft", "HandRight"), ("Head", "FootLeft")]).fit(swings.X)
    vec, length = _pair_block(norm, swings.X)
    P = swings.X[:, :60].reshape(-1, 20, 3)
    lam = skeleton_scale(swings.X)
    expected = (P[:, KINECT20.index("HandRight")] - P[:, KINECT20.index("HandLeft")]) / lam[:, None]
    np.testing.assert_allclose(vec[:, 0], expected, rtol=1e-12)
    np.testing.assert_allclose(length, np.linalg.norm(vec, axis=2), rtol=1e-12)
    assert norm.get_feature_names_out()[77:].tolist() == [
        "HandLeft-HandRight_dx", "HandLeft-HandRight_dy", "HandLeft-HandRight_dz",
        "Head-FootLeft_dx", "Head-FootLeft_dy", "Head-FootLeft_dz", "HandLeft-HandRight_dist", "Head-FootLeft_dist",
    ]


def test_the_columns_keep_the_translation_and_scale_invariance_of_h(swings):
    norm = SkeletonNormalizer(joint_pairs=True).fit(swings.X)
    moved = swings.X.copy()
    moved[:, :60] = 1.7 * moved[:, :60] + np.tile([0.4, -0.2, 1.0], 20)
    np.testing.assert_allclose(norm.transform(moved), norm.transform(swings.X), atol=1e-12)


def test_true_means_the_default_pairs_and_every_skeleton_of_a_cascade_row_gets_them(swings):
    norm = SkeletonNormalizer(joint_pairs=True).fit(swings.X)
    assert [tuple(KINECT20.joint_names[j] for j in pair) for pair in norm.pair_index_] == list(DEFAULT_JOINT_PAIRS)
    assert norm.transform(swings.X).shape[1] == 77 + 44
    with_ref = np.hstack([swings.X, swings.y])  # a cascade layer's row: input, confidences, reference
    norm = SkeletonNormalizer(joint_pairs=True).fit(with_ref)
    names = norm.get_feature_names_out()
    assert len(names) == norm.transform(with_ref).shape[1] == 77 + 57 + 88
    assert names[-1] == "ref1_HandRight-ShoulderCenter_dist"
    # the reference's pairs are the reference's joints over the input's lambda
    ref = norm.transform(with_ref)[:, -44:]
    own = SkeletonNormalizer(joint_pairs=True).fit(swings.y).transform(swings.y)[:, -44:]
    ratio = skeleton_scale(swings.y) / skeleton_scale(swings.X)
    np.testing.assert_allclose(ref, own * ratio[:, None], rtol=1e-10)


def test_the_default_pairs_are_closed_under_mirroring(swings):
    # a mirror image's pairs are the original's, left and right swapped: its lengths are a permutation
    norm = SkeletonNormalizer(joint_pairs=True).fit(swings.X)
    _, length = _pair_block(norm, swings.X)
    _, image = _pair_block(norm, mirror_skeletons(swings.X))
    swap = KINECT20.mirror_index
    pairs = [tuple(sorted(p)) for p in norm.pair_index_]
    order = [pairs.index(tuple(sorted(swap[p]))) for p in norm.pair_index_]
    np.testing.assert_allclose(image, length[:, order], rtol=1e-12)


@pytest.mark.parametrize("sk", [KINECT25, AZURE32], ids=lambda s: s.name)
def test_the_default_pairs_are_found_in_the_other_trackers_names(sk):
    X = flatten_skeleton(sk.template[None] + [0.0, 0.0, 2.5], np.ones((1, sk.n_joints)))
    for value in (True, "auto"):
        norm = SkeletonNormalizer(skeleton=sk, joint_pairs=value).fit(X)
        assert len(norm.pair_index_) == len(DEFAULT_JOINT_PAIRS)
    names = [sk.joint_names[j] for j in norm.pair_index_.ravel()]
    assert ("SpineBase" if sk is KINECT25 else "PELVIS") in names


def test_a_custom_skeleton_gets_no_default_pairs_with_auto_and_a_clear_error_with_true():
    template = np.array([[0, 0, 0], [0.1, 0.5, 0], [-0.1, 0.5, 0]], dtype=float)
    sk = Skeleton("tripod", ["root", "aLeft", "aRight"], [-1, 0, 0], template, ["aLeft", "aRight"])
    X = np.tile(template.ravel(), (3, 1)) + [0.0, 0.0, 2.0] * 3
    assert SkeletonNormalizer(skeleton=sk, joint_pairs="auto").fit(X).transform(X).shape == (3, 6 + 3)
    with pytest.raises(ValueError, match="no joint 'HandLeft'.*pass the pairs by name"):
        SkeletonNormalizer(skeleton=sk, joint_pairs=True).fit(X)
    norm = SkeletonNormalizer(skeleton=sk, joint_pairs=[("aLeft", "aRight")]).fit(X)
    np.testing.assert_allclose(norm.transform(X)[:, -1], 0.2 / skeleton_scale(X, skeleton=sk), rtol=1e-12)


@pytest.mark.parametrize(
    "value, match",
    [
        ([("HandLeft", "Hand")], "no joint 'Hand'"),
        ([("HandLeft", "HandLeft")], "pairs a joint with itself"),
        ([("HandLeft", "HandRight", "Head")], "name pairs"),
        (["HandLeft"], "name pairs"),
        ([(3, 4)], "name pairs"),
        ([3], "name pairs"),
        ([], "joint_pairs must be"),
    ],
)
def test_bad_pairs_are_named(swings, value, match):
    with pytest.raises(ValueError, match=match):
        SkeletonNormalizer(joint_pairs=value).fit(swings.X)


def test_a_bad_value_type_is_refused_by_the_parameter_check(swings):
    with pytest.raises(ValueError, match="joint_pairs"):
        SkeletonNormalizer(joint_pairs="all").fit(swings.X)
    with pytest.raises(ValueError, match="joint_pairs"):
        OffsetForestRegressor(3, joint_pairs=3).fit(swings.X, swings.y)


def test_auto_uses_the_pairs_from_enough_training_rows_on(swings):
    assert len(swings.X) < AUTO_PAIRS_MIN_ROWS <= 3 * len(swings.X)
    few = OffsetForestRegressor(3, random_state=0).fit(swings.X, swings.y)
    assert few.get_params()["joint_pairs"] == "auto" and len(few.normalizer_.pair_index_) == 0
    assert few.forest_.n_features_in_ == 77
    X, y = np.vstack([swings.X] * 3), np.vstack([swings.y] * 3)
    many = OffsetForestRegressor(3, random_state=0).fit(X, y)
    assert len(many.normalizer_.pair_index_) == len(DEFAULT_JOINT_PAIRS)
    # the rows are counted before their mirror images
    assert len(OffsetForestRegressor(3, mirror=False).fit(X, y).normalizer_.pair_index_) == len(DEFAULT_JOINT_PAIRS)
    assert len(OffsetForestRegressor(3, joint_pairs=True).fit(swings.X, swings.y).normalizer_.pair_index_) == 11


def test_the_forest_splits_on_the_pairs_and_clones_with_the_choice(swings):
    model = OffsetForestRegressor(5, joint_pairs=True, random_state=0).fit(swings.X, swings.y)
    assert model.forest_.n_features_in_ == 77 + 44
    names = model.normalizer_.get_feature_names_out()
    assert model.feature_importances_[names.tolist().index("HandLeft-HandRight_dist")] > 0
    plain = clone(model).set_params(joint_pairs=False).fit(swings.X, swings.y)
    assert plain.forest_.n_features_in_ == 77
    cascade = CascadeRegressor(OffsetForestRegressor(5, joint_pairs=True, random_state=0)).fit(swings.X, swings.y)
    assert cascade.estimators_[1].forest_.n_features_in_ == 77 + 57 + 88


def test_a_file_from_before_the_pairs_loads_without_them(swings):
    model = OffsetForestRegressor(5, random_state=0, joint_pairs=False).fit(swings.X, swings.y)
    state = pickle.loads(pickle.dumps(model)).__getstate__()
    del state["joint_pairs"]
    norm_state = state["normalizer_"].__getstate__()
    del norm_state["joint_pairs"], norm_state["pair_index_"]
    old_norm = SkeletonNormalizer.__new__(SkeletonNormalizer)
    old_norm.__setstate__(norm_state)
    state["normalizer_"] = old_norm
    old = OffsetForestRegressor.__new__(OffsetForestRegressor)
    old.__setstate__(state)
    assert old.get_params()["joint_pairs"] is False and old_norm.get_params()["joint_pairs"] is False
    np.testing.assert_array_equal(old.predict(swings.X), model.predict(swings.X))


def test_the_pairs_lower_the_error_on_new_golfers_given_enough_swings():
    # the reason "auto" uses them: where the hands are relative to each other is what the
    # tracker's errors of a golf grip depend on, and a bone direction does not say it
    train, test = make_swings(n_sequences=16, random_state=0), make_swings(n_sequences=4, random_state=1)
    assert len(train.X) >= AUTO_PAIRS_MIN_ROWS
    error = {pairs: np.mean([mean_sum_joint_error(test.y, OffsetForestRegressor(20, joint_pairs=pairs, random_state=seed)
                                                  .fit(train.X, train.y).predict(test.X)) for seed in range(2)])
             for pairs in (False, True)}
    assert error[True] < 0.99 * error[False]


def test_a_model_with_pairs_round_trips_through_skops(swings, tmp_path):
    import skpose

    pytest.importorskip("skops.io")
    model = OffsetForestRegressor(3, joint_pairs=[("HandLeft", "HandRight")], random_state=0).fit(swings.X, swings.y)
    skpose.save(model, tmp_path / "pairs.skops")
    loaded = skpose.load(tmp_path / "pairs.skops")
    np.testing.assert_array_equal(loaded.normalizer_.pair_index_, model.normalizer_.pair_index_)
    np.testing.assert_array_equal(loaded.predict(swings.X), model.predict(swings.X))


def test_a_fold_standing_for_the_whole_fit_decides_auto_on_the_whole_fits_rows(swings):
    X, y = np.vstack([swings.X] * 3), np.vstack([swings.y] * 3)
    half = slice(0, len(X) // 2)
    assert len(X) // 2 < AUTO_PAIRS_MIN_ROWS <= len(X)
    model = OffsetForestRegressor(3, random_state=0)
    whole = clone(model).fit(X, y)
    alone = clone(model).fit(X[half], y[half])
    fold = fold_estimator(model, len(X)).fit(X[half], y[half])
    assert len(alone.normalizer_.pair_index_) == 0
    np.testing.assert_array_equal(fold.normalizer_.pair_index_, whole.normalizer_.pair_index_)
    assert fold_estimator(model, len(X) // 2).get_params()["joint_pairs"] is False


def test_fold_estimator_reaches_nested_forests_and_leaves_everything_else():
    nested = TemporalSmoother(CascadeRegressor(OffsetForestRegressor(3)))
    decided = fold_estimator(nested, AUTO_PAIRS_MIN_ROWS).get_params()["estimator__estimator__joint_pairs"]
    assert [tuple(p) for p in decided] == list(DEFAULT_JOINT_PAIRS)
    assert nested.get_params()["estimator__estimator__joint_pairs"] == "auto"  # a clone was changed, not it
    for fixed in (OffsetForestRegressor(3, joint_pairs=False), OffsetForestRegressor(3, joint_pairs=True)):
        assert fold_estimator(fixed, 10_000) is fixed
    tagger = make_pipeline(SkeletonNormalizer(joint_pairs="auto"), ExtraTreesRegressor(3))
    assert fold_estimator(tagger, 10) is tagger  # the normalizer's "auto" counts no rows
    template = np.array([[0, 0, 0], [0.1, 0.5, 0], [-0.1, 0.5, 0]], dtype=float)
    sk = Skeleton("tripod2", ["root", "aLeft", "aRight"], [-1, 0, 0], template, ["aLeft", "aRight"])
    assert fold_estimator(OffsetForestRegressor(3, skeleton=sk), 10_000).get_params()["joint_pairs"] is False
