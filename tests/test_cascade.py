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
    from skpose._folds import out_of_fold_predict, sequence_cv

    # toy targets: the residual after one layer is noise, which a second layer only fits
    checked = CascadeRegressor(_forest(), n_layers=3, cv=3).fit(X, Y, groups=G)
    free = CascadeRegressor(_forest(), n_layers=3, cv=3, check_layers=False).fit(X, Y, groups=G)
    first = _forest().fit(X, Y)
    oof = out_of_fold_predict(_forest(), X, Y, G, sequence_cv(3, G))
    assert checked.layer_errors_[0] == pytest.approx(_mean_joint_error(Y, oof))
    kept = len(checked.estimators_)
    assert len(free.estimators_) == 3 and len(checked.layer_errors_) == min(kept + 1, 3)
    errors = checked.layer_errors_
    assert np.all(np.diff(errors[:kept]) < 0)  # every kept layer lowered the out-of-fold error
    if kept < 3:
        assert errors[kept] >= errors[kept - 1]  # the first rejected layer did not
    assert kept == 1  # on this data the second layer does worse out of fold
    np.testing.assert_array_equal(checked.predict(X[:5]), first.predict(X[:5]))
    np.testing.assert_array_equal(free.estimators_[0].predict(X[:5]), first.predict(X[:5]))
    # without cv nothing is judged
    in_sample = CascadeRegressor(_forest()).fit(X, Y)
    assert in_sample.layer_errors_ is None and len(in_sample.estimators_) == 2
