"""PoseTagRegressor (one forest for skeleton and tag) and TemporalSmoother over both."""

import numpy as np
import pytest
from sklearn.base import clone

from helpers import toy_skeletons
from skpose import CascadeRegressor, OffsetForestRegressor, PoseTagRegressor, TemporalSmoother, skeleton_scale
from skpose.datasets import make_swings
from skpose.metrics import mean_sum_joint_error, tag_rms_error

X, Y, TAGS, G = toy_skeletons(n_frames=30, n_sequences=6, random_state=5)
YT = np.column_stack([Y, TAGS])


@pytest.fixture(scope="module")
def joint():
    return PoseTagRegressor(n_estimators=8, random_state=0).fit(X, YT)


@pytest.fixture(scope="module")
def joint_rfrt():
    model = PoseTagRegressor(n_estimators=8, random_state=0)
    return TemporalSmoother(model, bandwidth=0.3, tag_bandwidth=0.1).fit(X, YT, groups=G)


def test_shapes_and_bounds(joint):
    pred = joint.predict(X)
    assert pred.shape == (len(X), 61) and joint.tag_index_ == 60
    assert pred[:, 60].min() >= 0.0 and pred[:, 60].max() <= 1.0
    values, scale = joint.predict_candidates(X[:4])
    assert values.shape == (4, 8, 61) and scale.shape == (4,)
    np.testing.assert_allclose(values.mean(axis=1), pred[:4], atol=1e-5)


def test_skeleton_part_is_an_offset_forest_when_the_tag_barely_weighs():
    """With a negligible tag weight the splits are the offset forest's (up to near-ties of impurity)."""
    alone = OffsetForestRegressor(n_estimators=5, random_state=0, mirror=False).fit(X, Y).predict(X)
    joint = PoseTagRegressor(n_estimators=5, random_state=0, tag_weight=1e-9).fit(X, YT).predict(X)
    same = np.all(np.isclose(joint[:, :60], alone, rtol=0, atol=1e-9), axis=1)
    assert same.mean() > 0.95
    assert mean_sum_joint_error(Y, joint[:, :60]) == pytest.approx(mean_sum_joint_error(Y, alone), rel=1e-2)


def test_nan_ground_truth_is_learnt_from_the_known_rows():
    y = YT.copy()
    y[: len(y) // 2, 3:6] = np.nan  # joint 1 known in half of the rows
    y[:, 9:12] = np.nan  # joint 3 never known: the tracker's position
    model = PoseTagRegressor(n_estimators=5, random_state=0).fit(X, y)
    pred = model.predict(X)
    assert np.all(np.isfinite(pred))
    np.testing.assert_array_equal(pred[:, 9:12], X[:, 9:12])
    assert model.unknown_joints_[3] and not model.unknown_joints_[1]


def test_bad_targets_are_refused_by_name():
    with pytest.raises(ValueError, match=r"expects \(n_samples, 61\).*then the tag"):
        PoseTagRegressor(n_estimators=2).fit(X, Y)
    bad = YT.copy()
    bad[0, 60] = 1.5
    with pytest.raises(ValueError, match="tag .* in \\[0, 1\\]"):
        PoseTagRegressor(n_estimators=2).fit(X, bad)
    bad[0, 60] = np.nan
    with pytest.raises(ValueError, match="tag .* finite"):
        PoseTagRegressor(n_estimators=2).fit(X, bad)
    with pytest.raises(TypeError, match="skeletons only.*tag_feature=True"):
        CascadeRegressor(PoseTagRegressor(n_estimators=2)).fit(X, YT)
    with pytest.raises(ValueError, match="bounds=.*use bounds=None"):
        TemporalSmoother(PoseTagRegressor(n_estimators=2), bounds=(0, 1), bandwidth=0.3).fit(X, YT, groups=G)


def test_clone_and_params():
    model = PoseTagRegressor(n_estimators=3, tag_weight=2.0, tag_feature=True, cv=2, random_state=1)
    params = clone(model).get_params()
    assert params["tag_weight"] == 2.0 and params["tag_feature"] and params["cv"] == 2
    assert params["n_estimators"] == 3 and params["random_state"] == 1
    fitted = model.fit(X, YT, groups=G)
    assert fitted.tag_weight_ == 2.0 and fitted.tagger_ is not None
    assert not hasattr(clone(fitted), "forest_")


def test_balanced_weight_equalises_the_variances():
    # the tag's variance after weighting is the summed variance of the offsets D (Eq. 3)
    joint = PoseTagRegressor(n_estimators=2, tag_weight="balanced", random_state=0).fit(X, YT)
    offsets = (Y - X[:, :60]) / skeleton_scale(X)[:, None]
    assert joint.tag_weight_**2 * np.var(TAGS) == pytest.approx(np.sum(np.var(offsets, axis=0)), rel=1e-9)


def test_tag_feature_is_one_more_split_feature():
    model = PoseTagRegressor(n_estimators=5, random_state=0, tag_feature=True, cv=3).fit(X, YT, groups=G)
    plain = PoseTagRegressor(n_estimators=5, random_state=0).fit(X, YT)
    assert model.forest_.n_features_in_ == plain.forest_.n_features_in_ + 1
    assert plain.tagger_ is None and model.tagger_.n_features_in_ == plain.forest_.n_features_in_
    pred = model.predict(X)
    assert pred.shape == (len(X), 61) and np.all(np.isfinite(pred))
    assert not np.allclose(pred, plain.predict(X))


def test_joint_model_beats_the_input_and_a_constant_tag():
    """Behaviour: on generated swings the skeleton improves on ST and the tag on its training mean."""
    train = make_swings(n_sequences=8, random_state=0)
    test = make_swings(n_sequences=4, random_state=1)
    y = np.column_stack([train.y, train.tags])
    model = PoseTagRegressor(n_estimators=20, random_state=0).fit(train.X, y)
    pred = model.predict(test.X)
    assert mean_sum_joint_error(test.y, pred[:, :60]) < 0.9 * mean_sum_joint_error(test.y, test.X[:, :60])
    constant = np.full(len(test.tags), train.tags.mean())
    assert tag_rms_error(test.tags, pred[:, 60]) < 0.9 * tag_rms_error(test.tags, constant)


def test_stream_equals_predict(joint_rfrt):
    out = joint_rfrt.predict(X, groups=G)
    assert out.shape == (len(X), 61) and out[:, 60].min() >= 0.0 and out[:, 60].max() <= 1.0
    for g in (0, 3):
        rows = np.flatnonzero(G == g)
        live = joint_rfrt.stream()
        assert np.array_equal(np.array([live.update(x) for x in X[rows]]), out[rows])


def test_first_frame_is_the_joint_mean(joint_rfrt):
    rows = np.flatnonzero(G == G[0])
    out = joint_rfrt.predict(X[rows], groups=G[rows])
    np.testing.assert_allclose(out[0], joint_rfrt.estimator_.predict(X[rows[:1]])[0], atol=1e-6)


@pytest.mark.parametrize("prior", ["paper", "velocity"])
def test_numpy_and_compiled_minimisers_agree(joint_rfrt, monkeypatch, prior):
    pytest.importorskip("numba")
    model = clone(joint_rfrt).set_params(prior=prior).fit(X, YT, groups=G)
    compiled = model.predict(X, groups=G)
    monkeypatch.setenv("SKPOSE_DISABLE_NUMBA", "1")
    reference = model.predict(X, groups=G)
    # the twins stop when a step is below tol * sigma; reassociated sums can stop them one step apart
    np.testing.assert_allclose(compiled, reference, rtol=0, atol=1e-6)


def test_tag_bandwidth_sets_the_tag_kernel(joint_rfrt):
    """The tag column is scaled into pose units so that one isotropic kernel is the product kernel."""
    C, scale = joint_rfrt._candidates(X[:5])
    Cw, inv_s2, factor = joint_rfrt._prepare(X[:5])
    sigma = 1.0 / np.sqrt(inv_s2)
    np.testing.assert_allclose(factor, sigma / 0.1)
    np.testing.assert_allclose(Cw[:, :, 60] / factor[:, None], C[:, :, 60])
    np.testing.assert_array_equal(Cw[:, :, :60], C[:, :, :60])


def test_offline_and_held_bone_lengths_keep_the_tag():
    model = TemporalSmoother(
        PoseTagRegressor(n_estimators=5, random_state=0), bandwidth=0.3, mode="offline", bone_lengths="sequence"
    ).fit(X, YT, groups=G)
    out = model.predict(X, groups=G)
    assert out.shape == (len(X), 61) and out[:, 60].min() >= 0.0 and out[:, 60].max() <= 1.0
    causal = clone(model).set_params(mode="causal", bone_lengths="free").fit(X, YT, groups=G)
    for g in np.unique(G):
        rows = G == g
        # the offline energy is never above the causal solution's (with free bones)
        free = clone(model).set_params(bone_lengths="free").fit(X, YT, groups=G)
        assert free.sequence_energy(X[rows], free.predict(X[rows], groups=G[rows]))[0] <= (
            causal.sequence_energy(X[rows], causal.predict(X[rows], groups=G[rows]))[0] + 1e-9
        )
        break


def test_auto_bandwidth_works_on_the_joint_model():
    model = TemporalSmoother(PoseTagRegressor(n_estimators=5, random_state=0)).fit(X, YT, groups=G)
    assert model.bandwidth_ > 0 and 0 < model.alpha_ <= 1
    assert model.predict(X, groups=G).shape == (len(X), 61)


def test_persistence_and_export(joint_rfrt):
    import pickle

    out = joint_rfrt.predict(X, groups=G)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(joint_rfrt)).predict(X, groups=G), out)
    pytest.importorskip("onnx")
    from skpose.export import to_onnx

    with pytest.raises(NotImplementedError, match="does not export PoseTagRegressor"):
        to_onnx(joint_rfrt)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_bounds_per_column_and_per_frame_equal_scalar_bounds(backend):
    """The joint model's (n, d) bounds are the scalar box of a tagger when every entry is the same."""
    if backend == "compiled":
        pytest.importorskip("numba")
    from skpose._energy import minimize_frames

    rng = np.random.default_rng(0)
    C = rng.uniform(-0.2, 1.2, size=(6, 7, 3))
    prior = rng.uniform(0, 1, size=(6, 3))
    inv_s2 = np.full(6, 1 / 0.05**2)
    scalar = minimize_frames(C, inv_s2, prior, 0.5, (0.0, 1.0), backend=backend)
    for bounds in ((np.zeros(3), np.ones(3)), (np.zeros((6, 3)), np.ones((6, 3)))):
        np.testing.assert_array_equal(minimize_frames(C, inv_s2, prior, 0.5, bounds, backend=backend), scalar)
    # a column with infinite bounds is free: candidates beyond 1 pull it there, the others stay boxed
    C[:, :, 0] += 2.0
    prior[:, 0] += 2.0
    free = minimize_frames(C, inv_s2, prior, 0.5, (np.array([-np.inf, 0, 0]), np.array([np.inf, 1, 1])),
                           backend=backend)
    assert free[:, 0].min() > 1 and free[:, 1:].min() >= 0 and free[:, 1:].max() <= 1
