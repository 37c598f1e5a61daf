import numpy as np
import pytest
from sklearn.model_selection import GroupKFold
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline

from helpers import toy_skeletons
from skpose import CascadeRegressor, OffsetForestRegressor, OffsetRegressor, SkeletonNormalizer

X, Y, TAGS, G = toy_skeletons(n_frames=30, n_sequences=6, random_state=2)


def _forest():
    return OffsetForestRegressor(n_estimators=8, random_state=0)


def test_one_layer_is_the_base_estimator():
    a = CascadeRegressor(_forest(), n_layers=1).fit(X, Y).predict(X)
    b = _forest().fit(X, Y).predict(X)
    np.testing.assert_array_equal(a, b)


def test_layers_add_offsets_eq12():
    model = CascadeRegressor(_forest(), n_layers=3).fit(X, Y)
    stages = list(model.staged_predict(X[:5]))
    assert len(stages) == 3
    np.testing.assert_array_equal(stages[-1], model.predict(X[:5]))
    # layer 2 sees (ST, CT^(1)) and adds lambda(ST) * f^(1) to CT^(1) (Eq. 11)
    lam = model.estimators_[0].predict_candidates(X[:5]).scale
    layer2_in = np.hstack([X[:5], stages[0]])
    f1 = model.estimators_[1].leaf_table_.mean(
        model.estimators_[1].normalizer_.transform(layer2_in)
    )
    np.testing.assert_allclose(stages[1], stages[0] + lam[:, None] * f1, atol=1e-12)
    assert model.estimators_[1].n_features_in_ == 140


def test_candidates_sit_on_the_previous_layers():
    model = CascadeRegressor(_forest()).fit(X, Y)
    values, scale = model.predict_candidates(X[:4])
    assert values.shape == (4, 8, 60)
    np.testing.assert_allclose(values.mean(axis=1), model.predict(X[:4]), atol=1e-6)


def test_out_of_fold_training_keeps_sequences_whole():
    seen = []

    class Spy(GroupKFold):
        def split(self, X, y=None, groups=None):
            for train, test in super().split(X, y, groups):
                seen.append(np.unique(groups[test]))
                yield train, test

    CascadeRegressor(_forest(), cv=Spy(3), check_layers=False).fit(X, Y, groups=G)
    assert len(seen) == 3 and sorted(np.concatenate(seen).tolist()) == list(range(6))
    in_sample = CascadeRegressor(_forest()).fit(X, Y)
    oof = CascadeRegressor(_forest(), cv=3, check_layers=False).fit(X, Y, groups=G)
    # in-sample layer-0 outputs are too good, so layer 1 learns smaller offsets
    # than test data will need (1.5x smaller on this toy data)
    size = lambda m: np.abs(m.estimators_[1].leaf_table_.values).mean()
    assert size(oof) > 1.2 * size(in_sample)


def test_any_offset_estimator_can_be_a_layer():
    knn = OffsetRegressor(make_pipeline(SkeletonNormalizer(), KNeighborsRegressor(3)))
    assert CascadeRegressor(knn).fit(X, Y).predict(X[:2]).shape == (2, 60)
    with pytest.raises(TypeError, match="offset estimators"):
        CascadeRegressor(KNeighborsRegressor()).fit(X, Y)


def test_learning_rate_shrinks_later_corrections():
    full = CascadeRegressor(_forest()).fit(X, Y)
    half = CascadeRegressor(_forest(), learning_rate=0.5).fit(X, Y)
    s_full = list(full.staged_predict(X[:6]))
    s_half = list(half.staged_predict(X[:6]))
    np.testing.assert_array_equal(s_full[0], s_half[0])
    # in-sample training sees the same layer-0 output, so layer 1 is the same model
    np.testing.assert_allclose(s_half[1], s_half[0] + 0.5 * (s_full[1] - s_full[0]), atol=1e-12)
    values, _ = half.predict_candidates(X[:6])
    np.testing.assert_allclose(values.mean(axis=1), half.predict(X[:6]), atol=1e-6)


def test_check_layers_keeps_only_layers_that_help_out_of_fold():
    from skpose._cascade import _mean_joint_error

    checked = CascadeRegressor(_forest(), n_layers=3, cv=3).fit(X, Y, groups=G)
    free = CascadeRegressor(_forest(), n_layers=3, cv=3, check_layers=False).fit(X, Y, groups=G)
    # the errors are those of the same cascade fitted without the first fold, scored on it
    train, held = next(GroupKFold(3).split(X, Y, G))
    probe = CascadeRegressor(_forest(), n_layers=3, cv=3, check_layers=False).fit(X[train], Y[train], groups=G[train])
    expected = [_mean_joint_error(Y[held], p) for p in probe.staged_predict(X[held])]
    np.testing.assert_allclose(checked.layer_errors_, expected)
    kept = len(checked.estimators_)
    errors = checked.layer_errors_
    assert np.all(np.diff(errors[:kept]) < 0) and (kept == 3 or errors[kept] >= errors[kept - 1])
    assert kept < 3  # toy targets: the residual after a layer is mostly noise
    # the kept layers are the unchecked cascade's first ones
    for a, b in zip(checked.staged_predict(X[:5]), free.staged_predict(X[:5])):
        np.testing.assert_array_equal(a, b)
    assert len(free.estimators_) == 3 and free.layer_errors_ is None
    # without cv nothing is judged
    in_sample = CascadeRegressor(_forest()).fit(X, Y)
    assert in_sample.layer_errors_ is None and len(in_sample.estimators_) == 2


def test_check_layers_keeps_a_layer_that_helps():
    # a layer of stumps leaves a smooth, learnable residual for the next
    stump = OffsetForestRegressor(n_estimators=8, max_depth=1, random_state=0)
    Xb, Yb, _, Gb = toy_skeletons(n_frames=40, n_sequences=9, random_state=5)
    model = CascadeRegressor(stump, n_layers=3, cv=3).fit(Xb, Yb, groups=Gb)
    assert len(model.estimators_) >= 2 and model.layer_errors_[1] < model.layer_errors_[0]


def test_check_layers_probe_works_when_the_splitter_wants_more_sequences_than_are_left():
    # two sequences, GroupKFold(2): the probe trains on one sequence, where no GroupKFold(2)
    # exists, so it splits that sequence in time instead of failing
    two = G < 2
    model = CascadeRegressor(_forest(), cv=GroupKFold(2)).fit(X[two], Y[two], groups=G[two])
    assert model.layer_errors_.shape == (2,) and 1 <= len(model.estimators_) <= 2
    listed = CascadeRegressor(_forest(), cv=list(GroupKFold(2).split(X[two], Y[two], G[two])))
    assert listed.fit(X[two], Y[two], groups=G[two]).layer_errors_.shape == (2,)
