"""OffsetRegressor, OffsetForestRegressor, NearestExemplarRegressor and the candidates."""

import numpy as np
import pytest
from scipy.special import logsumexp
from sklearn.ensemble import ExtraTreesRegressor, RandomForestRegressor
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import GridSearchCV, GroupKFold
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.svm import SVR
from sklearn.multioutput import MultiOutputRegressor

from helpers import toy_skeletons
from skpose import (
    baselines,
    NearestExemplarRegressor,
    OffsetForestRegressor,
    OffsetRegressor,
    SkeletonNormalizer,
    candidates,
    skeleton_scale,
)
from skpose.metrics import mean_sum_joint_error

X, Y, TAGS, G = toy_skeletons(n_frames=40, n_sequences=6, random_state=11)
TRAIN, TEST = G < 4, G >= 4


def _knn(k=1):
    return make_pipeline(SkeletonNormalizer(), KNeighborsRegressor(k))


def test_offset_target_is_eq3_and_prediction_eq6():
    model = OffsetRegressor(_knn()).fit(X, Y)
    np.testing.assert_allclose(model.predict(X), Y, atol=1e-12)  # D of itself: CT = GT
    lam = skeleton_scale(X)
    D = (Y - X[:, :60]) / lam[:, None]
    np.testing.assert_allclose(model.regressor_[-1]._y, D, atol=1e-12)


def test_absolute_target_is_rfra():
    model = OffsetRegressor(_knn(), target="absolute").fit(X, Y)
    gt = Y.reshape(-1, 20, 3)
    st = X[:, :60].reshape(-1, 20, 3)
    expected = st[:, :1] + (skeleton_scale(X) / skeleton_scale(Y))[:, None, None] * (gt - gt[:, :1])
    np.testing.assert_allclose(model.predict(X), expected.reshape(-1, 60), atol=1e-12)
    assert np.allclose(model.regressor_[-1]._y.reshape(-1, 20, 3)[:, 0], 0)


def test_ksys_rescales_the_neighbours_truth_to_the_query():
    model = NearestExemplarRegressor().fit(X[TRAIN], Y[TRAIN])
    # a query that is a training skeleton scaled by 1.3 and moved: same H(ST), so the
    # neighbour is that skeleton; its GT comes back scaled by 1.3 at the query's hip
    i = 17
    st = X[i, :60].reshape(20, 3)
    moved = 1.3 * (st - st[0]) + st[0] + np.array([0.5, 0.0, 1.0])
    q = np.r_[moved.ravel(), X[i, 60:]][None]
    gt = Y[i].reshape(20, 3)
    expected = moved[0] + 1.3 * (gt - gt[0])
    np.testing.assert_allclose(model.predict(q).reshape(20, 3), expected, atol=1e-9)


def test_forest_beats_input_and_ksys_on_held_out_sequences():
    rfr = OffsetForestRegressor(n_estimators=30, random_state=0).fit(X[TRAIN], Y[TRAIN])
    ksys = NearestExemplarRegressor().fit(X[TRAIN], Y[TRAIN])
    e_in = mean_sum_joint_error(Y[TEST], X[TEST, :60])
    e_rfr = mean_sum_joint_error(Y[TEST], rfr.predict(X[TEST]))
    e_ksys = mean_sum_joint_error(Y[TEST], ksys.predict(X[TEST]))
    assert e_rfr < e_in and e_rfr < e_ksys


def test_candidates_average_to_the_prediction():
    rfr = OffsetForestRegressor(n_estimators=12, random_state=0).fit(X, Y)
    values, scale = rfr.predict_candidates(X[:9])
    assert values.shape == (9, 12, 60) and scale.shape == (9,)
    np.testing.assert_allclose(values.mean(axis=1), rfr.predict(X[:9]), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(scale, skeleton_scale(X[:9]))
    assert rfr.leaf_table_.values.dtype == np.float32 and rfr.leaf_table_.values.flags.c_contiguous
    # the table reproduces scikit-learn's own forest
    F = rfr.normalizer_.transform(X[:9])
    np.testing.assert_allclose(rfr.leaf_table_.mean(F), rfr.forest_.predict(F), rtol=1e-6, atol=1e-7)


def test_log_density_is_eq5_and_stable():
    rfr = OffsetForestRegressor(n_estimators=10, random_state=0).fit(X, Y)
    values, scale = rfr.predict_candidates(X[:4])
    q = Y[:4]
    for h in (0.001, 0.01, 0.5):
        # Eq. 5 with D = (y - ST) / lambda: the world-space offset over lambda * h
        D = (q[:, None] - values) / (scale[:, None, None] * h)
        expected = logsumexp(-np.sum(D**2, axis=-1), axis=1) - np.log(10)
        lp = rfr.log_density(X[:4], q, h)
        assert np.all(np.isfinite(lp))
        np.testing.assert_allclose(lp, expected, rtol=1e-10)
    assert rfr.log_density(X[:4], np.stack([q, q + 0.1], axis=1), 0.01).shape == (4, 2)


def test_candidates_of_plain_scikit_learn_models():
    F = SkeletonNormalizer().fit_transform(X)
    for model in (
        RandomForestRegressor(n_estimators=6, random_state=0).fit(F, TAGS),
        ExtraTreesRegressor(n_estimators=6, random_state=0).fit(F, TAGS),
    ):
        values, scale = candidates(model, F[:5])
        assert values.shape == (5, 6) and np.all(scale == 1)
        np.testing.assert_allclose(values.mean(1), model.predict(F[:5]), atol=1e-6)
        values, _ = candidates(FrozenEstimator(model), F[:5])
        assert values.shape == (5, 6)
    knn = _knn(4).fit(X, TAGS)
    values, _ = candidates(knn, X[:3])
    assert values.shape == (3, 4)
    np.testing.assert_allclose(values.mean(1), knn.predict(X[:3]))
    multi = RandomForestRegressor(n_estimators=3, random_state=0).fit(F, Y)
    assert candidates(multi, F[:2]).values.shape == (2, 3, 60)
    with pytest.raises(TypeError, match="does not provide candidates"):
        candidates(SVR().fit(F, TAGS), F[:2])


def test_regressor_without_candidates_has_one():
    svr = OffsetRegressor(make_pipeline(SkeletonNormalizer(), MultiOutputRegressor(SVR()))).fit(X[:60], Y[:60])
    values, _ = svr.predict_candidates(X[:3])
    assert values.shape == (3, 1, 60)
    np.testing.assert_allclose(values[:, 0], svr.predict(X[:3]))


def test_grid_search_over_sequences():
    search = GridSearchCV(
        OffsetForestRegressor(n_estimators=5, random_state=0),
        {"min_samples_leaf": [2, 10]},
        cv=GroupKFold(3),
        scoring="neg_mean_squared_error",
    ).fit(X, Y, groups=G)
    assert search.best_params_["min_samples_leaf"] in (2, 10)
    pipe = make_pipeline(OffsetForestRegressor(n_estimators=5, random_state=0)).fit(X, Y)
    assert pipe.predict(X[:2]).shape == (2, 60)
    assert OffsetForestRegressor().set_params(n_estimators=7).get_params()["n_estimators"] == 7


def test_fit_errors():
    with pytest.raises(ValueError, match=r"y has shape \(10, 59\)"):
        OffsetForestRegressor(n_estimators=2).fit(X[:10], Y[:10, :59])
    bad = X[:10].copy()
    bad[3, :60] = np.tile(bad[3, :3], 20)  # all joints at one point: lambda(ST) = 0
    with pytest.raises(ValueError, match="zero scale.*row 3"):
        OffsetForestRegressor(n_estimators=2).fit(bad, Y[:10])
    model = OffsetForestRegressor(n_estimators=2, random_state=0).fit(X, Y)
    out = model.predict(bad)
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(out[3], bad[3, :60])  # no scale, no correction


def test_extra_trees_ensemble_fills_the_same_leaf_table():
    et = OffsetForestRegressor(n_estimators=8, ensemble="extra-trees", bootstrap=None, random_state=0).fit(X, Y)
    assert isinstance(et.forest_, ExtraTreesRegressor) and et.forest_.bootstrap is False
    F = et.normalizer_.transform(X[:7])
    np.testing.assert_allclose(et.leaf_table_.mean(F), et.forest_.predict(F), rtol=1e-6, atol=1e-7)
    values, _ = et.predict_candidates(X[:7])
    np.testing.assert_allclose(values.mean(axis=1), et.predict(X[:7]), rtol=1e-6, atol=1e-6)
    rf = OffsetForestRegressor(n_estimators=8, ensemble="random-forest", random_state=0).fit(X, Y)
    assert isinstance(rf.forest_, RandomForestRegressor) and rf.forest_.bootstrap is True
    # the default is extra-trees on bootstrap samples (docs/results.rst, "Ensemble")
    default = OffsetForestRegressor(n_estimators=8, random_state=0).fit(X, Y)
    assert isinstance(default.forest_, ExtraTreesRegressor) and default.forest_.bootstrap is True
    bagged = OffsetForestRegressor(n_estimators=8, ensemble="extra-trees", bootstrap=True, random_state=0).fit(X, Y)
    np.testing.assert_array_equal(default.predict(X[:7]), bagged.predict(X[:7]))
    assert not np.array_equal(default.predict(X[:7]), et.predict(X[:7]))
    # the tagger keeps the paper's forest: its tags follow the real golf swings better
    assert isinstance(baselines.rfr_tagger(4)[-1], RandomForestRegressor)
    assert isinstance(baselines.rfr_tagger(4, ensemble="extra-trees")[-1], ExtraTreesRegressor)
    assert isinstance(baselines.rfr_regressor(4).fit(X, Y).forest_, RandomForestRegressor)
    assert not np.allclose(et.predict(X[:7]), rf.predict(X[:7]))
    # a held-out gain, not just a different forest
    held = OffsetForestRegressor(n_estimators=20, ensemble="extra-trees", random_state=0).fit(X[TRAIN], Y[TRAIN])
    assert mean_sum_joint_error(Y[TEST], held.predict(X[TEST])) < mean_sum_joint_error(Y[TEST], X[TEST, :60])
    with pytest.raises(ValueError, match="'ensemble' parameter"):
        OffsetForestRegressor(ensemble="boosting").fit(X, Y)
    with pytest.raises(ValueError, match="ensemble must be"):
        baselines.rfr_tagger(ensemble="boosting")
    tagger = baselines.rfr_tagger(4, ensemble="extra-trees", random_state=0).fit(X, TAGS)
    assert isinstance(tagger[-1], ExtraTreesRegressor)
    assert candidates(tagger, X[:3]).values.shape == (3, 4)


def test_feature_importances_name_the_features():
    model = OffsetForestRegressor(n_estimators=5, random_state=0).fit(X, Y)
    assert model.feature_importances_.shape == (77,)
    assert len(model.normalizer_.get_feature_names_out()) == 77


def test_sensor_features_reach_the_forest():
    model = OffsetForestRegressor(n_estimators=5, sensor_features=["distance", "facing"], random_state=0).fit(X, Y)
    names = model.normalizer_.get_feature_names_out()
    assert model.feature_importances_.shape == (80,) and names[-3:].tolist() == [
        "sensor_distance", "facing_sin", "facing_cos"]
    assert model.get_params()["sensor_features"] == ["distance", "facing"]
    moved = X[:5].copy()
    moved[:, :60] += np.tile([0.0, 0.0, 3.0], 20)  # 3 m further: the same H(ST), another distance
    plain = OffsetForestRegressor(n_estimators=5, random_state=0).fit(X, Y)
    np.testing.assert_allclose(plain.predict(moved) - moved[:, :60], plain.predict(X[:5]) - X[:5, :60], atol=1e-9)
    assert model.forest_.n_features_in_ == 80
    np.testing.assert_allclose(model.normalizer_.transform(moved)[:, -3] - model.normalizer_.transform(X[:5])[:, -3],
                               3.0, atol=0.5)
